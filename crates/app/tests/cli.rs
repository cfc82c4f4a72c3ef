//! Integration tests of the `isoblob` binary: bad input gets one clear line on stderr and exit
//! code 2 (never a panic), and `run` reports, exports and writes figures a reader can check.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

fn isoblob<S: AsRef<std::ffi::OsStr>>(args: &[S]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_isoblob")).args(args).output().expect("the isoblob binary starts")
}

/// A fresh, empty directory for one test, removed when the test passes (kept when it fails).
struct TempDir(PathBuf);

impl TempDir {
    fn new(test: &str) -> TempDir {
        let d = std::env::temp_dir().join(format!("isoblob-cli-{test}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).expect("create the test's temp dir");
        TempDir(d)
    }

    fn join(&self, name: &str) -> PathBuf {
        self.0.join(name)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

/// Writes `text` as `scene.ron` in `dir` and returns its path.
fn scene_file(dir: &TempDir, text: &str) -> PathBuf {
    let p = dir.join("scene.ron");
    std::fs::write(&p, text).expect("write the scene file");
    p
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// Checks that a run failed with a one-line `error: ...` on stderr, exit code 2 and no panic,
/// that the line contains every string of `needles`, and returns the line.
fn assert_bad_input(out: &Output, needles: &[&str]) -> String {
    let stderr = text(&out.stderr);
    let stdout = text(&out.stdout);
    assert!(!stderr.contains("panicked"), "the binary panicked:\n{stderr}");
    assert_eq!(out.status.code(), Some(2), "exit code; stderr:\n{stderr}");
    assert_eq!(stderr.lines().count(), 1, "the error must be one line, got:\n{stderr}");
    let line = stderr.trim_end_matches('\n');
    assert!(line.starts_with("error: "), "the error must start with 'error: ', got: {line}");
    for n in needles {
        assert!(line.contains(n), "the error must contain {n:?}, got: {line}");
    }
    assert!(stdout.is_empty(), "nothing on stdout for bad input, got:\n{stdout}");
    line.to_string()
}

fn run_ok(args: &[&str]) -> Output {
    let out = isoblob(args);
    let stderr = text(&out.stderr);
    assert!(out.status.success(), "isoblob {args:?} failed ({:?}):\n{stderr}", out.status.code());
    assert!(!stderr.contains("panicked"), "{stderr}");
    out
}

/// The summary `--json` prints as the last line of stdout.
fn summary(args: &[&str]) -> Value {
    let out = run_ok(args);
    let stdout = text(&out.stdout);
    let last = stdout.lines().last().unwrap_or_else(|| panic!("no stdout from {args:?}"));
    serde_json::from_str(last).unwrap_or_else(|e| panic!("the last stdout line is not JSON ({e}): {last}"))
}

fn state_hash(args: &[&str]) -> String {
    summary(args)["state_hash"].as_str().expect("state_hash is a string").to_string()
}

fn path_str(p: &Path) -> &str {
    p.to_str().expect("temp paths are UTF-8")
}

// ---------------------------------------------------------------- bad input

#[test]
fn missing_file() {
    let p = "/nonexistent/x.ron";
    let line = assert_bad_input(&isoblob(&["run", p, "--steps", "1"]), &[p, "cannot read"]);
    // The OS error appears once, not once from the message and again from its source.
    let os = std::fs::read_to_string(p).unwrap_err().to_string();
    assert_eq!(line.matches(os.as_str()).count(), 1, "the OS error {os:?} must appear exactly once: {line}");
}

#[test]
fn malformed_ron() {
    // Line 5: a second number where a comma must follow the first.
    let src = "// a scene with a syntax error on line 5\n\
               Scene(\n\
               \x20   name: \"broken\",\n\
               \x20   obstacles: [Box],\n\
               \x20   seeds: 60 60,\n\
               \x20   primitives: [(pos: (350, 420))],\n\
               )\n";
    let bad_line = src.lines().nth(4).unwrap();
    assert_eq!(bad_line, "    seeds: 60 60,");
    let col = bad_line.rfind("60").unwrap() + 1; // 1-based column of the second 60: 15
    assert_eq!(col, 15);
    let dir = TempDir::new("malformed_ron");
    let p = scene_file(&dir, src);
    let at = format!("{}:5:15:", path_str(&p));
    assert_bad_input(&isoblob(&["run", path_str(&p), "--steps", "1"]), &[&at, "comma"]);
}

#[test]
fn malformed_ron_unclosed_list() {
    // The list of primitives is never closed: the `]` of line 4 is missing, so the parser
    // meets `)` on line 5, column 1, where it expects the next element or `]`.
    let src = "Scene(\n    primitives: [\n        (pos: (350, 420)),\n        (pos: (200, 420)),\n)\n";
    let dir = TempDir::new("malformed_ron_unclosed_list");
    let p = scene_file(&dir, src);
    let at = format!("{}:5:1:", path_str(&p));
    assert_bad_input(&isoblob(&["run", path_str(&p), "--steps", "1"]), &[&at]);
}

#[test]
fn unknown_scene_name() {
    let name = "no-such-scene";
    let line = assert_bad_input(&isoblob(&["run", name, "--steps", "1"]), &["'no-such-scene'", "drop-blob"]);
    // Every embedded scene is listed.
    let scenes = text(&run_ok(&["scenes"]).stdout);
    assert!(scenes.lines().count() >= 3, "{scenes}");
    for s in scenes.lines() {
        assert!(line.contains(s), "the error must list the embedded scene {s}: {line}");
    }
}

#[test]
fn wrong_type_field() {
    let src = "Scene(\n  seeds: \"many\",\n  primitives: [(pos: (350, 420))],\n)\n";
    let dir = TempDir::new("wrong_type_field");
    let p = scene_file(&dir, src);
    // Line 2, column 10: the opening quote of "many".
    let at = format!("{}:2:10:", path_str(&p));
    assert_bad_input(&isoblob(&["run", path_str(&p), "--steps", "1"]), &[&at, "integer"]);
}

#[test]
fn unknown_field() {
    let src = "Scene(\n  seedz: 60,\n  primitives: [(pos: (350, 420))],\n)\n";
    let dir = TempDir::new("unknown_field");
    let p = scene_file(&dir, src);
    let line = assert_bad_input(&isoblob(&["run", path_str(&p), "--steps", "1"]), &[path_str(&p), ":2:", "seedz", "seeds"]);
    assert!(line.contains("expected one of"), "{line}");
}

#[test]
fn negative_radius() {
    let src = "Scene(\n  primitives: [(pos: (350, 420), radius: -5)],\n)\n";
    let dir = TempDir::new("negative_radius");
    let p = scene_file(&dir, src);
    let range = format!("{:?}", isoblob_sim::scene::RADIUS_RANGE);
    assert_eq!(range, "2.0..=2000.0");
    assert_bad_input(&isoblob(&["run", path_str(&p), "--steps", "1"]), &[path_str(&p), "primitives[0].radius", "-5", &range]);
}

#[test]
fn negative_radius_second_primitive() {
    let src = "Scene(\n  primitives: [(pos: (350, 420)), (pos: (200, 420), radius: -0.5)],\n)\n";
    let dir = TempDir::new("negative_radius_second_primitive");
    let p = scene_file(&dir, src);
    assert_bad_input(&isoblob(&["run", path_str(&p), "--steps", "1"]), &[path_str(&p), "primitives[1].radius", "-0.5", "2.0..=2000.0"]);
}

#[test]
fn zero_seeds_in_file() {
    let src = "Scene(\n  seeds: 0,\n  primitives: [(pos: (350, 420))],\n)\n";
    let dir = TempDir::new("zero_seeds_in_file");
    let p = scene_file(&dir, src);
    assert_bad_input(&isoblob(&["run", path_str(&p), "--steps", "1"]), &[path_str(&p), "seeds", " 0 ", "8..=720"]);
}

#[test]
fn zero_seeds_flag() {
    assert_bad_input(&isoblob(&["run", "drop-blob", "--seeds", "0", "--steps", "1"]), &["drop-blob", "seeds", " 0 ", "8..=720"]);
}

#[test]
fn too_many_seeds_flag() {
    assert_bad_input(&isoblob(&["run", "drop-blob", "--seeds", "721", "--steps", "1"]), &["seeds", "721", "8..=720"]);
}

#[test]
fn too_many_threads_flag() {
    // (100,000 asked for once panicked in the threads' set-up and left the pool waiting)
    assert_bad_input(&isoblob(&["run", "drop-blob", "--threads", "100000", "--steps", "1"]), &["drop-blob", "threads", "100000", "0..=256"]);
    assert_bad_input(&isoblob(&["bench", "--threads", "257", "--scenes", "drop-blob"]), &["drop-blob", "threads", "257", "0..=256"]);
}

#[test]
fn non_finite_position() {
    let src = "Scene(\n  primitives: [(pos: (inf, 3))],\n)\n";
    let dir = TempDir::new("non_finite_position");
    let p = scene_file(&dir, src);
    assert_bad_input(&isoblob(&["run", path_str(&p), "--steps", "1"]), &[path_str(&p), "primitives[0].pos", "inf", "finite"]);
}

#[test]
fn non_finite_nan_values() {
    // NaN fails every comparison; each must still be caught by its own field's check.
    for (field, entry, prim) in [
        ("primitives[0].pos", "", "pos: (NaN, 420)"),
        ("primitives[0].radius", "", "pos: (350, 420), radius: NaN"),
        ("primitives[0].vel", "", "pos: (350, 420), vel: (0, NaN)"),
        ("dt", "dt: NaN,", "pos: (350, 420)"),
        ("gravity", "gravity: (0, -inf),", "pos: (350, 420)"),
        ("size", "size: (NaN, 700),", "pos: (350, 420)"),
    ] {
        let src = format!("Scene(\n  {entry}\n  primitives: [({prim})],\n)\n");
        let dir = TempDir::new("non_finite_nan_values");
        let p = scene_file(&dir, &src);
        assert_bad_input(&isoblob(&["run", path_str(&p), "--steps", "1"]), &[path_str(&p), field]);
    }
}

#[test]
fn unknown_material() {
    let src = "Scene(\n  primitives: [(pos: (350, 420), material: \"lava\")],\n)\n";
    let dir = TempDir::new("unknown_material");
    let p = scene_file(&dir, src);
    assert_bad_input(&isoblob(&["run", path_str(&p), "--steps", "1"]), &[path_str(&p), "primitives[0].material", "'lava'", "water"]);
}

#[test]
fn position_outside_box() {
    let src = "Scene(\n  size: (700, 500),\n  primitives: [(pos: (350, 420)), (pos: (350, 501))],\n)\n";
    let dir = TempDir::new("position_outside_box");
    let p = scene_file(&dir, src);
    assert_bad_input(&isoblob(&["run", path_str(&p), "--steps", "1"]), &[path_str(&p), "primitives[1].pos", "outside the box", "500"]);
}

#[test]
fn unwritable_metrics_path() {
    let p = "/nonexistent-dir/m.csv";
    assert_bad_input(&isoblob(&["run", "drop-blob", "--steps", "2", "--metrics", p]), &[p, "metrics"]);
}

#[test]
fn unwritable_export_path() {
    let p = "/nonexistent-dir/state.json";
    assert_bad_input(&isoblob(&["run", "drop-blob", "--steps", "2", "--export-state", p]), &[p, "state"]);
}

// ---------------------------------------------------------------- figures

#[test]
fn json_summary() {
    let s = summary(&["run", "drop-blob", "--steps", "50", "--json"]);
    let o = s.as_object().expect("the summary is a JSON object");
    for k in [
        "scene",
        "steps",
        "primitives",
        "bulges",
        "objects",
        "step_ms_median",
        "step_ms_p99",
        "field_evals_per_seed_mean",
        "finite",
        "escaped",
        "state_hash",
    ] {
        assert!(o.contains_key(k), "the summary lacks {k}: {s}");
    }
    assert_eq!(s["scene"], "drop-blob");
    assert_eq!(s["steps"].as_u64(), Some(50));
    assert_eq!(s["primitives"].as_u64(), Some(1), "drop-blob has one primitive");
    assert!(s["bulges"].as_u64().is_some(), "bulges is a count: {s}");
    assert_eq!(s["objects"].as_u64(), Some(1), "drop-blob has one object");
    let median = s["step_ms_median"].as_f64().unwrap();
    let p99 = s["step_ms_p99"].as_f64().unwrap();
    assert!(median.is_finite() && median > 0.0, "step_ms_median {median}");
    assert!(p99.is_finite() && p99 >= median, "step_ms_p99 {p99} vs median {median}");
    let evals = s["field_evals_per_seed_mean"].as_f64().unwrap();
    // drop-blob's blob is alone (only the floor touches it): its seeds need no root finding
    assert!((0.0..1.0).contains(&evals), "field_evals_per_seed_mean {evals}");
    if let Some(max) = s["field_evals_per_seed_max"].as_u64() {
        assert!(evals <= max as f64, "mean {evals} above max {max}");
    }
    assert_eq!(s["finite"], Value::Bool(true));
    assert_eq!(s["escaped"].as_u64(), Some(0));
    let h = s["state_hash"].as_str().unwrap();
    assert_eq!(h.len(), 16, "state_hash {h:?}");
    assert!(h.chars().all(|c| c.is_ascii_hexdigit()), "state_hash {h:?}");
}

#[test]
fn export_state() {
    let d = TempDir::new("export_state");
    let f = d.join("state.json");
    run_ok(&["run", "drop-blob", "--steps", "50", "--export-state", path_str(&f)]);
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&f).expect("the state file exists")).expect("the state file is JSON");
    assert_eq!(v["iso"].as_f64(), Some(0.5));
    assert_eq!(v["step"].as_u64(), Some(50));
    let prims = v["primitives"].as_array().expect("primitives is an array");
    assert_eq!(prims.len(), 1, "drop-blob: one primitive, no bulges expected in free fall: {prims:?}");
    let objects = v["objects"].as_array().expect("objects is an array");
    assert_eq!(objects.len(), 1);
    let object_ids: Vec<u64> = objects.iter().map(|o| o["id"].as_u64().expect("object id")).collect();
    for p in prims {
        for k in ["id", "x", "y", "vx", "vy", "radius", "strength", "object", "material", "bulge_of"] {
            assert!(p.get(k).is_some(), "primitive lacks {k}: {p}");
        }
        assert!(p["id"].as_u64().is_some());
        for k in ["x", "y", "vx", "vy", "radius", "strength"] {
            assert!(p[k].as_f64().is_some_and(f64::is_finite), "{k} must be a finite number: {p}");
        }
        let (x, y) = (p["x"].as_f64().unwrap(), p["y"].as_f64().unwrap());
        assert!((0.0..=700.0).contains(&x) && (0.0..=700.0).contains(&y), "centre ({x}, {y}) outside the box");
        assert!(y < 420.0, "the blob falls: y {y} must be below its start 420");
        assert_eq!(p["radius"].as_f64(), Some(80.0));
        assert_eq!(p["material"], "water");
        assert_eq!(p["bulge_of"], Value::Null, "a body primitive has bulge_of null");
        let obj = p["object"].as_u64().expect("object id");
        assert!(object_ids.contains(&obj), "primitive's object {obj} is not among the objects {object_ids:?}");
    }
    let expected = std::f64::consts::PI * 40.0 * 40.0; // 5026.5: a lone blob's visible disc
    for o in objects {
        let area = o["area"].as_f64().expect("area is a number");
        assert!(area > 0.0, "area {area}");
        assert!((area - expected).abs() <= 0.10 * expected, "area {area} not within 10% of pi 40^2 = {expected}");
    }
}

#[test]
fn metrics_csv_rows() {
    let d = TempDir::new("metrics_csv_rows");
    let f = d.join("m.csv");
    let n = 37;
    run_ok(&["run", "drop-blob", "--steps", &n.to_string(), "--metrics", path_str(&f)]);
    let csv = std::fs::read_to_string(&f).expect("the metrics file exists");
    let mut lines = csv.lines();
    let header = lines.next().expect("a header line");
    assert!(header.starts_with("step,"), "header: {header}");
    let cols = header.split(',').count();
    assert!(cols > 5, "header: {header}");
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), n, "--steps {n} must write exactly {n} rows");
    for (k, row) in rows.iter().enumerate() {
        let fields: Vec<&str> = row.split(',').collect();
        assert_eq!(fields.len(), cols, "row {} has {} columns, the header {cols}: {row}", k + 1, fields.len());
        assert_eq!(fields[0].parse::<usize>().ok(), Some(k + 1), "row {} step column: {row}", k + 1);
        for x in &fields {
            assert!(x.parse::<f64>().is_ok_and(f64::is_finite), "not a finite number {x:?} in row {}: {row}", k + 1);
        }
    }
}

#[test]
fn same_run_same_hash() {
    let args = ["run", "funnel-18-high", "--steps", "100", "--json"];
    let a = state_hash(&args);
    let b = state_hash(&args);
    assert_eq!(a, b, "two identical runs must end in the same state");
    // ... and the hash does see the state: a different number of steps ends elsewhere.
    let c = state_hash(&["run", "funnel-18-high", "--steps", "99", "--json"]);
    assert_ne!(a, c, "99 and 100 steps gave the same state hash");
}

#[test]
fn threads_do_not_change_hash() {
    let one = state_hash(&["run", "funnel-18-high", "--steps", "100", "--threads", "1", "--json"]);
    let two = state_hash(&["run", "funnel-18-high", "--steps", "100", "--threads", "2", "--json"]);
    assert_eq!(one, two, "--threads 1 and --threads 2 must give the same state");
    let four = state_hash(&["run", "funnel-18-high", "--steps", "100", "--threads", "4", "--json"]);
    assert_eq!(one, four, "--threads 1 and --threads 4 must give the same state");
}

/// `run SCENE --steps 200` and `run SCENE --steps 100 --export-state s.json` then
/// `run s.json --steps 100` end on the same state hash.
#[test]
fn exported_state_continues_exactly() {
    let dir = std::env::temp_dir().join(format!("isoblob-cli-continue-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let state = dir.join("s.json");
    let hash = |out: &Output| -> String {
        let stdout = text(&out.stdout);
        let v: serde_json::Value = serde_json::from_str(stdout.lines().last().expect("a JSON line")).expect("JSON");
        v["state_hash"].as_str().expect("state_hash").to_string()
    };
    for (scene, extra) in [("drop-blob", vec![]), ("funnel-18-high", vec!["--volume", "controlled"])] {
        let mut a = vec!["run", scene, "--steps", "200", "--json"];
        a.extend(&extra);
        let straight = hash(&run_ok(&a));
        let mut b = vec!["run", scene, "--steps", "100", "--json", "--export-state", state.to_str().unwrap()];
        b.extend(&extra);
        run_ok(&b);
        let resumed = hash(&run_ok(&["run", state.to_str().unwrap(), "--steps", "100", "--json"]));
        assert_eq!(straight, resumed, "{scene}");
    }
    // a state file that is not one
    std::fs::write(&state, "{\"format\": 3}").unwrap();
    let out = isoblob(&["run", state.to_str().unwrap()]);
    assert_bad_input(&out, &["s.json"]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn time_step_out_of_range() {
    let dir = TempDir::new("time_step_out_of_range");
    let p = scene_file(&dir, "Scene(\n  dt: 5.0,\n  primitives: [(pos: (350, 420))],\n)\n");
    assert_bad_input(&isoblob(&["run", path_str(&p), "--steps", "1"]), &[path_str(&p), "dt", "5", "0.0001..=0.1"]);
}

#[test]
fn too_many_primitives() {
    let dir = TempDir::new("too_many_primitives");
    let n = isoblob_sim::scene::MAX_PRIMITIVES + 1;
    let mut src = String::from("Scene(\n  size: (10000, 10000),\n  primitives: [\n");
    for k in 0..n {
        src.push_str(&format!("    (pos: ({}, {})),\n", 50 + (k % 99) * 100, 50 + (k / 99) * 45));
    }
    src.push_str("  ],\n)\n");
    let p = scene_file(&dir, &src);
    assert_bad_input(&isoblob(&["run", path_str(&p), "--steps", "1"]), &[path_str(&p), "primitives", &format!("{n} primitives"), &format!("at most {}", isoblob_sim::scene::MAX_PRIMITIVES)]);
}

#[test]
fn pair_rule_with_an_unknown_material() {
    let dir = TempDir::new("pair_rule_with_an_unknown_material");
    let src = "Scene(\n  materials: [(name: \"oil\")],\n  rules: [(a: \"oil\", b: \"mercury\", blend: Never)],\n  primitives: [(pos: (350, 420))],\n)\n";
    let p = scene_file(&dir, src);
    assert_bad_input(&isoblob(&["run", path_str(&p), "--steps", "1"]), &[path_str(&p), "rules[0].b", "'mercury'", "oil"]);
}

#[test]
fn pressure_threshold_out_of_range() {
    let dir = TempDir::new("pressure_threshold_out_of_range");
    let src = "Scene(\n  materials: [(name: \"clay\", blend_self: UnderPressure(3.0))],\n  primitives: [(pos: (350, 420))],\n)\n";
    let p = scene_file(&dir, src);
    assert_bad_input(&isoblob(&["run", path_str(&p), "--steps", "1"]), &[path_str(&p), "blend_self", "UnderPressure(3)", "[0, 0.5]"]);
}

#[test]
fn the_app_refuses_an_unknown_overlay_before_opening_a_window() {
    // no DISPLAY is needed: the list is checked first
    let out = Command::new(env!("CARGO_BIN_EXE_isoblob")).args(["--overlays", "seeds,sparkles"]).env_remove("DISPLAY").env_remove("WAYLAND_DISPLAY").output().unwrap();
    assert_bad_input(&out, &["--overlays", "sparkles"]);
}
