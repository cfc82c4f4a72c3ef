//! The report's smallest case: every section present, every figure referenced exists, every
//! CSV has its columns and finite numbers.

use std::path::Path;
use std::process::Command;

fn csv(dir: &Path, name: &str, columns: &[&str]) -> Vec<Vec<String>> {
    let text = std::fs::read_to_string(dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
    assert_eq!(header, columns, "{name}: columns");
    let rows: Vec<Vec<String>> = lines.map(|l| l.split(',').map(String::from).collect()).collect();
    assert!(!rows.is_empty(), "{name}: no rows");
    for r in &rows {
        assert_eq!(r.len(), columns.len(), "{name}: {r:?}");
        for cell in r {
            if let Ok(x) = cell.parse::<f64>() {
                assert!(x.is_finite(), "{name}: a non-finite value in {r:?}");
            }
        }
    }
    rows
}

#[test]
fn the_smallest_report_writes_every_section_figure_and_csv() {
    let dir = std::env::temp_dir().join(format!("isoblob-report-{}", std::process::id()));
    let out = Command::new(env!("CARGO_BIN_EXE_isoblob")).args(["report", "--tiny", "--out"]).arg(&dir).output().expect("run isoblob");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let md = std::fs::read_to_string(dir.join("report.md")).expect("report.md");
    for section in ["## 1. Work-precision", "## 2. Error against simulated time", "## 3. Stability", "## 4. Figure 11 reproduced", "## 5. Cost growth", "| headline | figure |"] {
        assert!(md.contains(section), "missing {section}");
    }
    let mut figures = 0;
    for part in md.split("](").skip(1) {
        let name = &part[..part.find(')').expect("a closing parenthesis")];
        assert!(dir.join(name).is_file(), "figure {name} is referenced but missing");
        figures += 1;
    }
    assert!(figures >= 12, "{figures} figures");
    csv(&dir, "root_finder.csv", &["method", "tolerance", "step_ms", "evals_per_seed", "residual_max", "position_error_max"]);
    csv(&dir, "seeds.csv", &["case", "seeds", "area_error", "shape_error", "relax_ms"]);
    csv(&dir, "monte_carlo.csv", &["samples", "rel_error_rms", "std_error_mean", "time_ms"]);
    csv(&dir, "integration.csv", &["case", "substeps", "h", "error_max", "step_ms"]);
    csv(&dir, "volume_cost.csv", &["mode", "tolerance", "step_ms", "area_error_max"]);
    csv(&dir, "long_run.csv", &["scene", "mode", "step", "time", "area_error_max", "kinetic_energy", "energy"]);
    csv(&dir, "stiffness.csv", &["contact_stiffness", "omega_h", "omega_h_bound", "integrator", "stable", "amplitude_growth", "substeps_mean"]);
    csv(&dir, "stability_cases.csv", &["case", "finite", "escaped", "area_error_max", "bulges_max", "pass"]);
    let fig11 = csv(&dir, "fig11.csv", &["primitives", "frequency", "mode", "overhead_percent"]);
    assert_eq!(fig11.len(), 18, "nine scenes, two modes");
    csv(&dir, "scaling.csv", &["primitives", "box_side", "off_ms", "controlled_ms"]);
    let _ = std::fs::remove_dir_all(&dir);
}
