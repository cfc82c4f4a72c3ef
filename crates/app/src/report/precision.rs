//! Section 1: work-precision, error against computational cost.

use std::fmt::Write as _;
use std::time::Instant;

use anyhow::Result;
use glam::DVec2;
use isoblob_sim::area::{monte_carlo_area, reference_area};
use isoblob_sim::obstacle::ObstacleSpec;
use isoblob_sim::root::Method;
use isoblob_sim::scene::VolumeMode;
use isoblob_sim::{PrimitiveSpec, Scene, World, WorldOptions};

use super::util::{loglog_slope, median, num, scene, world, Budget, Out};
use crate::plot::{Panel, Series};

pub struct Precision {
    pub markdown: String,
    pub integration_order: f64,
}

pub fn run(b: &Budget, out: &Out) -> Result<Precision> {
    let mut md = String::from("## 1. Work-precision\n\n");
    roots(b, out, &mut md)?;
    seeds(b, out, &mut md)?;
    monte_carlo(b, out, &mut md)?;
    let integration_order = integration(b, out, &mut md)?;
    volume(b, out, &mut md)?;
    Ok(Precision { markdown: md, integration_order })
}

fn log_series(label: &str, pts: &[(f64, f64)]) -> Series {
    Series { label: label.into(), points: pts.iter().filter(|p| p.0 > 0.0 && p.1 > 0.0).map(|p| (p.0.log10(), p.1.log10())).collect(), dashed: false }
}

fn range(series: &[Series]) -> ((f64, f64), (f64, f64)) {
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for s in series {
        for p in &s.points {
            x0 = x0.min(p.0);
            x1 = x1.max(p.0);
            y0 = y0.min(p.1);
            y1 = y1.max(p.1);
        }
    }
    if !x0.is_finite() {
        return ((0.0, 1.0), (0.0, 1.0));
    }
    let (dx, dy) = ((x1 - x0).max(0.1) * 0.08, (y1 - y0).max(0.1) * 0.08);
    ((x0 - dx, x1 + dx), (y0 - dy, y1 + dy))
}

fn panel(title: &str, x: &str, y: &str, series: Vec<Series>) -> Panel {
    let (xr, yr) = range(&series);
    Panel { title: title.into(), x_label: x.into(), y_label: y.into(), x_range: xr, y_range: yr, series }
}

/// 1a: seed migration, over root-finder method and tolerance, on `funnel-18-high`.
fn roots(b: &Budget, out: &Out, md: &mut String) -> Result<()> {
    let base = scene("funnel-18-high")?;
    let mut rows = Vec::new();
    let mut series = Vec::new();
    let mut table = String::from("| method | tolerance | ms per step | evaluations per seed | max residual | max position error |\n|---|---:|---:|---:|---:|---:|\n");
    for method in Method::ALL {
        let mut pts = Vec::new();
        for &tol in &b.tolerances {
            let mut s = base.clone();
            s.solver.root = method;
            s.solver.tolerance = tol;
            // the root finders as such: the step's tracking (safeguarded only) is off here
            s.solver.track = 0.0;
            let mut w = world(&s)?;
            let warm = (b.stability_steps / 2).max(10);
            for _ in 0..warm {
                w.step();
            }
            let (mut times, mut evals, mut migrations) = (Vec::new(), 0u64, 0u64);
            for _ in 0..(b.repeats as u64 * 20) {
                let m = w.step();
                times.push(m.step_ms);
                evals += m.field_evals;
                migrations += m.seed_migrations;
            }
            let step_ms = median(&mut times);
            w.relax();
            let res = w.seed_residuals();
            let res_max = res.iter().copied().fold(0.0, f64::max);
            let before: Vec<f64> = w.frame().seeds.iter().map(|s| s.t).collect();
            let mut tight = s.solver;
            tight.root = Method::Safeguarded;
            tight.tolerance = 1e-14;
            w.set_solver(tight);
            w.relax();
            let err = w.frame().seeds.iter().zip(&before).map(|(s, t)| (s.t - t).abs()).fold(0.0, f64::max);
            let epm = evals as f64 / migrations.max(1) as f64;
            rows.push(vec![method.name().into(), num(tol), num(step_ms), num(epm), num(res_max), num(err)]);
            writeln!(table, "| {} | {tol:.0e} | {step_ms:.3} | {epm:.2} | {res_max:.1e} | {err:.1e} |", method.name())?;
            pts.push((step_ms, err.max(1e-16)));
        }
        series.push(log_series(method.name(), &pts));
    }
    out.csv("root_finder.csv", "method,tolerance,step_ms,evals_per_seed,residual_max,position_error_max", &rows)?;
    out.png("precision_root.png", 800, 520, &[panel("Seed migration: error against time per step (funnel-18-high)", "log10 ms per step", "log10 max seed position error", series)])?;
    write!(md, "### 1a. Seed migration\n\n`funnel-18-high`, each method and tolerance run from the start; after the timed steps the seeds are migrated once more where they are, their residual `|G - Iso|` taken, and then migrated with the safeguarded method at 1e-14: the largest change is the position error. Tracking (`solver.track`: the step takes a Newton step shorter than 0.005 R without evaluating its end) is off in this table, so that each method converges to its tolerance; the shipped step uses it, with about a quarter fewer evaluations per seed.\n\n![root finder](precision_root.png)\n\n{table}\n")?;
    Ok(())
}

/// A blob pressed halfway onto the floor, and a blended pair, with `n` seeds.
fn sampled(n: u32) -> Result<Vec<(String, World)>> {
    let mut press = Scene { name: "pressed".into(), obstacles: vec![ObstacleSpec::Box], gravity: (0.0, 0.0), primitives: vec![PrimitiveSpec::at(350.0, 20.0)], ..Scene::default() };
    press.seeds = n;
    let mut pair = Scene { name: "pair".into(), gravity: (0.0, 0.0), primitives: vec![PrimitiveSpec::at(320.0, 350.0), PrimitiveSpec::at(380.0, 350.0)], ..Scene::default() };
    pair.seeds = n;
    Ok(vec![("pressed blob".into(), World::new(&press, WorldOptions::default())?), ("blended pair".into(), World::new(&pair, WorldOptions::default())?)])
}

/// Largest distance from a point of `reference` to the closed polygon `poly`.
fn shape_error(reference: &[DVec2], poly: &[DVec2]) -> f64 {
    reference
        .iter()
        .map(|p| {
            (0..poly.len())
                .map(|k| isoblob_sim::obstacle::point_segment_distance(*p, poly[k], poly[(k + 1) % poly.len()]))
                .fold(f64::INFINITY, f64::min)
        })
        .fold(0.0, f64::max)
}

/// 1b: seeds per primitive against the area and shape error of the seed polygon.
fn seeds(b: &Budget, out: &Out, md: &mut String) -> Result<()> {
    let reference: Vec<(f64, Vec<DVec2>)> = sampled(720)?
        .into_iter()
        .map(|(_, w)| {
            let f = w.frame();
            (reference_area(&f, f.objects[0].id), f.boundaries.points.clone())
        })
        .collect();
    let mut rows = Vec::new();
    let mut area_pts: Vec<Vec<(f64, f64)>> = vec![Vec::new(); 2];
    let mut shape_pts: Vec<Vec<(f64, f64)>> = vec![Vec::new(); 2];
    let mut table = String::from("| case | seeds | area error | shape error | ms per surface update |\n|---|---:|---:|---:|---:|\n");
    for &n in &b.seed_counts {
        for (c, (name, mut w)) in sampled(n)?.into_iter().enumerate() {
            let mut times: Vec<f64> = (0..b.repeats * 4).map(|_| w.relax().step_ms).collect();
            let f = w.frame();
            let err = (f.objects[0].area / reference[c].0 - 1.0).abs();
            let shape = shape_error(&reference[c].1, &f.boundaries.points);
            let t = median(&mut times);
            rows.push(vec![name.clone(), n.to_string(), num(err), num(shape), num(t)]);
            writeln!(table, "| {name} | {n} | {err:.1e} | {shape:.2e} | {t:.3} |")?;
            area_pts[c].push((n as f64, err.max(1e-12)));
            shape_pts[c].push((n as f64, shape.max(1e-12)));
        }
    }
    out.csv("seeds.csv", "case,seeds,area_error,shape_error,relax_ms", &rows)?;
    let names = ["pressed blob", "blended pair"];
    let mut series = Vec::new();
    for c in 0..2 {
        series.push(log_series(&format!("{} area", names[c]), &area_pts[c]));
        series.push(log_series(&format!("{} shape", names[c]), &shape_pts[c]));
    }
    let slope = loglog_slope(&shape_pts[1]);
    out.png("precision_seeds.png", 800, 520, &[panel("Surface sampling: error against seeds per primitive", "log10 seeds per primitive", "log10 relative area error / shape error (units)", series)])?;
    write!(md, "### 1b. Surface sampling\n\nThe seed estimate of the area and the seed polygon against the reference quadrature and a 720-seed contour (largest distance from it to the polygon). The shape error of the blended pair falls as seeds^{slope:.2} (a polygon's chord error is second order).\n\n![seeds](precision_seeds.png)\n\n{table}\n")?;
    Ok(())
}

/// 1c: Monte Carlo sample count against error and time.
fn monte_carlo(b: &Budget, out: &Out, md: &mut String) -> Result<()> {
    let (_, w) = sampled(60)?.into_iter().next().expect("two cases");
    let f = w.frame();
    let id = f.objects[0].id;
    let t0 = Instant::now();
    let reference = reference_area(&f, id);
    let ref_ms = t0.elapsed().as_secs_f64() * 1e3;
    let seed_err = (f.objects[0].area / reference - 1.0).abs();
    let mut rows = Vec::new();
    let mut pts = Vec::new();
    let mut table = String::from("| samples | RMS relative error | mean standard error | ms |\n|---:|---:|---:|---:|\n");
    let reps = (b.repeats * 3).max(3);
    for &n in &b.mc_samples {
        let (mut e2, mut se, mut times) = (0.0, 0.0, Vec::new());
        for r in 0..reps {
            let t = Instant::now();
            let (a, s) = monte_carlo_area(&f, id, n, 100 + r as u64);
            times.push(t.elapsed().as_secs_f64() * 1e3);
            e2 += (a / reference - 1.0).powi(2);
            se += s / reference;
        }
        let rms = (e2 / reps as f64).sqrt();
        let ms = median(&mut times);
        rows.push(vec![n.to_string(), num(rms), num(se / reps as f64), num(ms)]);
        writeln!(table, "| {n} | {rms:.2e} | {:.2e} | {ms:.1} |", se / reps as f64)?;
        pts.push((n as f64, rms));
    }
    rows.push(vec!["reference".into(), num(0.0), num(0.0), num(ref_ms)]);
    rows.push(vec!["seeds".into(), num(seed_err), num(0.0), num(0.0)]);
    out.csv("monte_carlo.csv", "samples,rel_error_rms,std_error_mean,time_ms", &rows)?;
    let x: Vec<f64> = pts.iter().map(|p| p.0).collect();
    let seed_line = Series {
        label: "seed estimate".into(),
        points: vec![(x[0].log10(), seed_err.max(1e-12).log10()), (x[x.len() - 1].log10(), seed_err.max(1e-12).log10())],
        dashed: true,
    };
    out.png("precision_mc.png", 800, 520, &[panel("Area measurement: Monte Carlo error against samples", "log10 samples", "log10 RMS relative error", vec![log_series("Monte Carlo", &pts), seed_line])])?;
    let slope = loglog_slope(&pts);
    write!(md, "### 1c. Area measurement\n\nA blob pressed halfway onto the floor: Monte Carlo in the bounding box against the reference quadrature ({ref_ms:.0} ms), {reps} generator seeds per count. The error falls as samples^{slope:.2} (the expected -0.5). At the paper's 20,000 samples it is about half a percent: enough to see a 7% loss, too coarse to check 1%; the per-step seed estimate is off by {seed_err:.1e} here at no cost.\n\n![monte carlo](precision_mc.png)\n\n{table}\n")?;
    Ok(())
}

/// 1d: substeps against the trajectory error, and the fitted order.
fn integration(b: &Budget, out: &Out, md: &mut String) -> Result<f64> {
    let cases: Vec<(&str, Scene, u64)> = vec![
        ("drop with impact", Scene { name: "drop".into(), obstacles: vec![ObstacleSpec::Box], primitives: vec![PrimitiveSpec::at(350.0, 200.0)], ..Scene::default() }, 90),
        (
            "cohesion oscillation",
            Scene { name: "pair".into(), gravity: (0.0, 0.0), primitives: vec![PrimitiveSpec::at(315.0, 350.0), PrimitiveSpec::at(385.0, 350.0)], ..Scene::default() },
            60,
        ),
    ];
    let subs: Vec<u32> = if b.repeats <= 1 { vec![2, 4, 8] } else { vec![2, 4, 8, 16, 32] };
    let reference_subs = 2 * 64;
    let mut rows = Vec::new();
    let mut series = Vec::new();
    let mut orders = Vec::new();
    let mut table = String::from("| case | substeps | max position error | ms per step |\n|---|---:|---:|---:|\n");
    for (name, base, steps) in &cases {
        let traj = |n: u32| -> Result<(Vec<DVec2>, f64)> {
            let mut s = base.clone();
            s.substeps = Some(n);
            let mut w = world(&s)?;
            let mut pts = Vec::new();
            let mut times = Vec::new();
            for _ in 0..*steps {
                times.push(w.step().step_ms);
                pts.push(w.frame().primitives.pos[0]);
            }
            Ok((pts, median(&mut times)))
        };
        let (reference, _) = traj(reference_subs)?;
        let mut pts = Vec::new();
        for &n in &subs {
            let (p, ms) = traj(n)?;
            let err = p.iter().zip(&reference).map(|(a, r)| (*a - *r).length()).fold(0.0, f64::max);
            rows.push(vec![name.to_string(), n.to_string(), num(1.0 / 60.0 / n as f64), num(err), num(ms)]);
            writeln!(table, "| {name} | {n} | {err:.2e} | {ms:.3} |")?;
            pts.push((n as f64, err.max(1e-14)));
        }
        orders.push((name.to_string(), -loglog_slope(&pts)));
        series.push(log_series(name, &pts));
    }
    out.csv("integration.csv", "case,substeps,h,error_max,step_ms", &rows)?;
    out.png("precision_integration.png", 800, 520, &[panel("Time integration: trajectory error against substeps", "log10 substeps per 1/60 s step", "log10 max position error (units)", series)])?;
    let order_text: Vec<String> = orders.iter().map(|(n, o)| format!("{n}: {o:.2}")).collect();
    write!(md, "### 1d. Time integration\n\nSymplectic Euler with a fixed number of substeps per frame against a reference at {reference_subs} substeps (64 times the coarsest), the largest distance between the trajectories of the first primitive. Fitted order of convergence: {}. The smooth cohesion oscillation shows the scheme's first order; the impact is not smooth (contact starts between substeps) and converges no faster.\n\n![integration](precision_integration.png)\n\n{table}\n", order_text.join("; "))?;
    Ok(orders.iter().map(|o| o.1).fold(f64::NAN, |a, b| if a.is_nan() { b } else { a.min(b) }))
}

/// 1e: area error against time per step for each volume mode (and controller tolerances).
fn volume(b: &Budget, out: &Out, md: &mut String) -> Result<()> {
    let base = scene("funnel-36-high")?;
    let mut rows = Vec::new();
    let mut table = String::from("| mode | tolerance | ms per step | largest area error |\n|---|---:|---:|---:|\n");
    let mut pts: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
    let steps = (b.fig11_steps * 2).max(20);
    let mut runs: Vec<(VolumeMode, f64)> = vec![(VolumeMode::Off, 0.0), (VolumeMode::Paper, 0.0)];
    for tol in [0.02, 0.005, 0.002, 0.0005] {
        runs.push((VolumeMode::Controlled, tol));
    }
    for (mode, tol) in runs {
        let mut s = base.clone();
        s.volume.mode = mode;
        if tol > 0.0 {
            s.volume.tolerance = tol;
        }
        let mut w = world(&s)?;
        for _ in 0..steps / 2 {
            w.step();
        }
        let (mut times, mut err) = (Vec::new(), 0.0f64);
        for _ in 0..steps {
            let m = w.step();
            times.push(m.step_ms);
            err = err.max(m.area_error_max);
        }
        let ms = median(&mut times);
        rows.push(vec![mode.name().into(), num(tol), num(ms), num(err)]);
        writeln!(table, "| {} | {} | {ms:.3} | {err:.4} |", mode.name(), if tol > 0.0 { format!("{tol}") } else { "-".into() })?;
        let label = if mode == VolumeMode::Controlled { "controlled (tolerance sweep)".to_string() } else { mode.name().to_string() };
        match pts.iter_mut().find(|p| p.0 == label) {
            Some(p) => p.1.push((ms, err.max(1e-6))),
            None => pts.push((label, vec![(ms, err.max(1e-6))])),
        }
    }
    out.csv("volume_cost.csv", "mode,tolerance,step_ms,area_error_max", &rows)?;
    let series: Vec<Series> = pts.iter().map(|(l, p)| log_series(l, p)).collect();
    out.png("precision_volume.png", 800, 520, &[panel("Volume preservation: area error against time per step (funnel-36-high)", "log10 ms per step", "log10 largest |area/rest - 1|", series)])?;
    write!(md, "### 1e. Volume preservation\n\n`funnel-36-high`, {steps} timed steps after {} untimed ones; the area error is the largest over objects and steps (seed estimate).\n\n![volume](precision_volume.png)\n\n{table}\n", steps / 2)?;
    Ok(())
}
