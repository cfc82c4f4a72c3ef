//! Section 3: numerical stability on stiff and extreme cases.

use std::fmt::Write as _;

use anyhow::Result;
use isoblob_sim::area::FieldProbe;
use isoblob_sim::kernel::MAX_SLOPE;
use isoblob_sim::material::{Blend, Material};
use isoblob_sim::obstacle::ObstacleSpec;
use isoblob_sim::scene::VolumeMode;
use isoblob_sim::{PrimitiveSpec, Scene, World, WorldOptions};

use super::util::{num, Budget, Out};
use crate::plot::{Panel, Series};

/// Pass/fail counts for the headline table.
pub struct Stability {
    pub markdown: String,
    pub passed: usize,
    pub cases: usize,
    /// Smallest `omega h` at which plain explicit integration blew up.
    pub explicit_blowup: Option<f64>,
    pub shipped_stable: bool,
}

/// What one case run reports.
struct Outcome {
    finite: bool,
    escaped: usize,
    area_error: f64,
    bulges_max: usize,
    extra: String,
    pass: bool,
}

fn mat(name: &str, density: f64, blend: Blend) -> Material {
    Material { name: name.into(), density, blend_self: blend, ..Material::default_water() }
}

fn prim(x: f64, y: f64, vx: f64, vy: f64, m: &str) -> PrimitiveSpec {
    PrimitiveSpec { pos: (x, y), vel: (vx, vy), radius: 80.0, material: Some(m.into()) }
}

fn boxed(materials: Vec<Material>, primitives: Vec<PrimitiveSpec>, mode: VolumeMode) -> Scene {
    let mut s = Scene { name: "case".into(), obstacles: vec![ObstacleSpec::Box], materials, primitives, ..Scene::default() };
    s.volume.mode = mode;
    s
}

/// Runs a scene, calling `watch` after every step; returns the common figures.
fn run_case(s: &Scene, steps: u64, mut watch: impl FnMut(&World)) -> Result<(World, bool, usize, f64, usize)> {
    let mut w = World::new(s, WorldOptions::default())?;
    let (mut err, mut bulges) = (0.0f64, 0usize);
    for _ in 0..steps {
        let m = w.step();
        err = err.max(m.area_error_max);
        bulges = bulges.max(m.bulges);
        watch(&w);
        if !w.is_finite() {
            break;
        }
    }
    let (finite, escaped) = (w.is_finite(), w.escaped());
    Ok((w, finite, escaped, err, bulges))
}

pub fn run(b: &Budget, out: &Out) -> Result<Stability> {
    let mut md = String::from("## 3. Stability on stiff and extreme cases\n\n");
    let (sweep_md, blowup, shipped_ok) = stiffness(b, out)?;
    md.push_str(&sweep_md);
    let mut cases: Vec<(String, Outcome)> = Vec::new();
    mass_ratios(b, out, &mut cases)?;
    impact(b, out, &mut cases)?;
    degenerate(b, out, &mut cases)?;
    violent(b, out, &mut cases)?;
    let mut table = String::from("| case | finite | escaped | largest area error | bulges (max) | detail | verdict |\n|---|---|---:|---:|---:|---|---|\n");
    let mut rows = Vec::new();
    for (name, o) in &cases {
        writeln!(table, "| {name} | {} | {} | {:.4} | {} | {} | {} |", o.finite, o.escaped, o.area_error, o.bulges_max, o.extra, if o.pass { "pass" } else { "FAIL" })?;
        rows.push(vec![name.replace(',', ";"), o.finite.to_string(), o.escaped.to_string(), num(o.area_error), o.bulges_max.to_string(), o.pass.to_string()]);
    }
    out.csv("stability_cases.csv", "case,finite,escaped,area_error_max,bulges_max,pass", &rows)?;
    write!(
        md,
        "### 3b-3e. Extreme cases\n\nEvery case runs {} steps in `controlled` mode unless it says otherwise. A case passes when the state stays finite, nothing escapes, and its own check (in the detail column) holds.\n\n![mass ratios](stability_mass.png)\n\n![impact](stability_impact.png)\n\n![degenerate](stability_degenerate.png)\n\n![violent](stability_violent.png)\n\n{table}\n",
        b.stability_steps
    )?;
    let passed = cases.iter().filter(|c| c.1.pass).count();
    Ok(Stability { markdown: md, passed: passed + shipped_ok as usize, cases: cases.len() + 1, explicit_blowup: blowup, shipped_stable: shipped_ok })
}

/// The resting height of a blob on the floor and the linearised contact stiffness there,
/// `k_eff = -dF/dy`, by central differences of the floor's reaction at prescribed heights.
fn rest_and_stiffness(kc: f64) -> Result<(f64, f64)> {
    let mut s = boxed(vec![Material::default_water()], vec![PrimitiveSpec::at(350.0, 40.0)], VolumeMode::Off);
    s.contact.stiffness = kc;
    let mut w = World::new(&s, WorldOptions::default())?;
    for _ in 0..400 {
        w.step();
    }
    let y = w.frame().primitives.pos[0].y;
    let force = |w: &mut World, y: f64| -> f64 {
        w.set_motion(0, glam::DVec2::new(350.0, y), glam::DVec2::ZERO);
        w.relax();
        w.frame().contacts.iter().map(|c| c.force.y).sum::<f64>()
    };
    let e = 1e-3;
    let k = (force(&mut w, y - e) - force(&mut w, y + e)) / (2.0 * e);
    Ok((y, k))
}

/// 3a: contact stiffness sweep across `omega h` from 0.1 to 10, plain explicit against shipped.
fn stiffness(b: &Budget, out: &Out) -> Result<(String, Option<f64>, bool)> {
    let h = 1.0 / 60.0;
    let count = if b.repeats <= 1 { 6 } else { 16 };
    let mut rows = Vec::new();
    let mut table = String::from("| k_c | omega h (measured) | omega h (bound) | plain explicit: amplitude growth | verdict | shipped: amplitude growth | substeps | verdict |\n|---:|---:|---:|---:|---|---:|---:|---|\n");
    let (mut plain_pts, mut shipped_pts) = (Vec::new(), Vec::new());
    let mut blowup: Option<f64> = None;
    let mut shipped_ok = true;
    for k in 0..count {
        // k_c log-spaced so that the measured omega h spans about 0.1 to 10
        let kc = 10f64.powf(1.5 + 6.0 * k as f64 / (count - 1) as f64);
        let (y_rest, k_eff) = rest_and_stiffness(kc)?;
        let wh = (k_eff.max(0.0) / 1.0).sqrt() * h;
        let wh_bound = (4.0 * MAX_SLOPE * kc).sqrt() * h;
        let mut cells = Vec::new();
        for plain in [true, false] {
            let mut s = boxed(vec![Material::default_water()], vec![PrimitiveSpec::at(350.0, y_rest + 0.5)], VolumeMode::Off);
            s.contact.stiffness = kc;
            s.contact.damping = 0.0;
            if plain {
                s.substeps = Some(1);
            }
            let (mut amp, mut subs, mut n) = (0.0f64, 0u64, 0u64);
            let (_, finite, escaped, _, _) = run_case(&s, b.stability_steps, |w| {
                let f = w.frame();
                let dy = (f.primitives.pos[0].y - y_rest).abs();
                amp = amp.max(if dy.is_finite() { dy } else { f64::INFINITY });
                subs += f.metrics.substeps as u64;
                n += 1;
            })?;
            let growth = amp / 0.5;
            let stable = finite && escaped == 0 && growth < 4.0;
            if plain && !stable && blowup.is_none_or(|x| wh < x) {
                blowup = Some(wh);
            }
            if !plain {
                shipped_ok &= stable;
            }
            let substeps = subs as f64 / n.max(1) as f64;
            rows.push(vec![num(kc), num(wh), num(wh_bound), if plain { "plain".into() } else { "shipped".into() }, stable.to_string(), num(growth), num(substeps)]);
            // min then max, not clamp: a NaN growth (a blow-up) plots at the top, not as NaN
            #[allow(clippy::manual_clamp)]
            let pt = (wh.max(1e-3).log10(), growth.min(1e30).max(1e-3).log10());
            if plain {
                plain_pts.push(pt);
            } else {
                shipped_pts.push(pt);
            }
            cells.push((growth, substeps, stable));
        }
        writeln!(
            table,
            "| {kc:.0} | {wh:.2} | {wh_bound:.2} | {:.3e} | {} | {:.2} | {:.1} | {} |",
            cells[0].0,
            if cells[0].2 { "stable" } else { "blows up" },
            cells[1].0,
            cells[1].1,
            if cells[1].2 { "stable" } else { "blows up" }
        )?;
    }
    out.csv("stiffness.csv", "contact_stiffness,omega_h,omega_h_bound,integrator,stable,amplitude_growth,substeps_mean", &rows)?;
    out.png(
        "stability_stiffness.png",
        800,
        520,
        &[Panel {
            title: "Contact stiffness sweep: oscillation growth against omega h".into(),
            x_label: "log10 omega h (measured stiffness, one 1/60 s step)".into(),
            y_label: "log10 largest amplitude / initial amplitude".into(),
            x_range: (-1.2, 1.2),
            y_range: (-0.5, 4.0),
            series: vec![
                Series { label: "plain explicit (1 step per frame)".into(), points: plain_pts, dashed: false },
                Series { label: "shipped (substeps from the bound)".into(), points: shipped_pts, dashed: false },
                Series { label: "omega h = 2".into(), points: vec![(2f64.log10(), -0.5), (2f64.log10(), 4.0)], dashed: true },
            ],
        }],
    )?;
    let md = format!(
        "### 3a. Contact stiffness sweep\n\nA blob resting on the floor, lifted by 0.5 and let go, contact damping off. For each contact stiffness `k_c` the linearised stiffness at rest `k_eff = -dF/dy` is measured by central differences of the floor's reaction, so omega = sqrt(k_eff / m); the bound the step uses, sqrt(4 MAX_SLOPE k_c / m), is listed beside it. Plain explicit integration (symplectic Euler, one step per frame) lets the oscillation grow without bound from omega h = {} on (the theory: 2); the shipped integrator, which takes its substeps from the bound, stays stable over the whole range: {}. ({} steps; an amplitude growing past 4 times the initial one counts as blowing up.)\n\n![stiffness](stability_stiffness.png)\n\n{table}\n",
        blowup.map_or("(never)".to_string(), |x| format!("{x:.2}")),
        if shipped_ok { "yes" } else { "NO" },
        b.stability_steps
    );
    Ok((md, blowup, shipped_ok))
}

/// 3b: mass ratios up to 1000:1 in a stack, and a heavy pile on one blob.
fn mass_ratios(b: &Budget, out: &Out, cases: &mut Vec<(String, Outcome)>) -> Result<()> {
    let mut series = Vec::new();
    for ratio in [1.0, 10.0, 100.0, 1000.0] {
        let mut s = boxed(
            vec![mat("light", 1.0, Blend::Never), mat("heavy", ratio, Blend::Never)],
            vec![prim(350.0, 40.0, 0.0, 0.0, "light"), prim(350.0, 125.0, 0.0, 0.0, "light"), prim(350.0, 210.0, 0.0, 0.0, "heavy")],
            VolumeMode::Controlled,
        );
        s.obstacles.push(ObstacleSpec::Segment((306.0, 0.0), (306.0, 400.0)));
        s.obstacles.push(ObstacleSpec::Segment((394.0, 0.0), (394.0, 400.0)));
        let mut pts = Vec::new();
        let mut min_t = f64::INFINITY;
        let mut ordered = true;
        let mut k = 0;
        let (_, finite, escaped, err, bulges) = run_case(&s, b.stability_steps, |w| {
            let f = w.frame();
            let t = f.seeds_of(0).iter().map(|s| s.t).fold(f64::INFINITY, f64::min) / 40.0;
            min_t = min_t.min(t);
            let y = &f.primitives.pos;
            ordered &= y[0].y < y[1].y && y[1].y < y[2].y;
            k += 1;
            pts.push((k as f64 / 60.0, t));
        })?;
        let pass = finite && escaped == 0 && ordered;
        cases.push((format!("stack, top {ratio}:1"), Outcome { finite, escaped, area_error: err, bulges_max: bulges, extra: format!("order kept {ordered}; bottom squashed to {min_t:.2} r"), pass }));
        series.push(Series { label: format!("top {ratio}:1"), points: pts, dashed: false });
    }
    // heavy pile: 35 dense blobs poured through a V into a well onto one light blob
    let mut prims = vec![prim(350.0, 40.0, 0.0, 0.0, "light")];
    let mut k = 0;
    'rows: for row in 0..8 {
        for col in 0..8 {
            if k == 35 {
                break 'rows;
            }
            let y = 650.0 - 82.0 * row as f64;
            let x = 60.0 + 82.0 * col as f64 + if row % 2 == 1 { 41.0 } else { 0.0 };
            let half = 44.0 + (y - 300.0) * (306.0 / 340.0);
            if y < 340.0 || (x - 350.0).abs() > half - 50.0 {
                continue;
            }
            prims.push(prim(x, y, 0.0, 0.0, "heavy"));
            k += 1;
        }
    }
    let mut s = boxed(vec![mat("light", 1.0, Blend::Never), mat("heavy", 10.0, Blend::Never)], prims, VolumeMode::Controlled);
    s.obstacles.extend([
        ObstacleSpec::Segment((306.0, 0.0), (306.0, 300.0)),
        ObstacleSpec::Segment((394.0, 0.0), (394.0, 300.0)),
        ObstacleSpec::Segment((0.0, 640.0), (306.0, 300.0)),
        ObstacleSpec::Segment((700.0, 640.0), (394.0, 300.0)),
    ]);
    let count = s.primitives.len();
    let mut pts = Vec::new();
    let mut min_t = f64::INFINITY;
    let mut k = 0;
    let (_, finite, escaped, err, bulges) = run_case(&s, b.stability_steps * 2, |w| {
        let t = w.frame().seeds_of(0).iter().map(|s| s.t).fold(f64::INFINITY, f64::min) / 40.0;
        min_t = min_t.min(t);
        k += 1;
        pts.push((k as f64 / 60.0, t));
    })?;
    cases.push((format!("heavy pile of {} on one blob", count - 1), Outcome { finite, escaped, area_error: err, bulges_max: bulges, extra: format!("bottom squashed to {min_t:.2} r"), pass: finite && escaped == 0 }));
    series.push(Series { label: format!("pile of {}", count - 1), points: pts, dashed: false });
    let t_end = b.stability_steps as f64 * 2.0 / 60.0;
    out.png("stability_mass.png", 800, 520, &[Panel { title: "Mass ratios: the bottom blob's smallest seed distance".into(), x_label: "time (s)".into(), y_label: "smallest seed distance / radius".into(), x_range: (0.0, t_end), y_range: (0.0, 1.1), series }])?;
    Ok(())
}

/// 3c: a blob at 20,000 units/s into the floor and into a funnel wall: no tunnelling.
fn impact(b: &Budget, out: &Out, cases: &mut Vec<(String, Outcome)>) -> Result<()> {
    let mut series = Vec::new();
    for (name, vel) in [("20,000 units/s into the floor", (0.0, -20_000.0)), ("20,000 units/s into a funnel wall", (10_000.0, -17_320.0))] {
        let mut s = boxed(vec![Material::default_water()], vec![PrimitiveSpec { pos: (100.0, 620.0), vel, radius: 80.0, material: None }], VolumeMode::Controlled);
        s.obstacles.push(ObstacleSpec::Funnel(Default::default()));
        let wall = isoblob_sim::obstacle::Funnel::default();
        let (a, c) = (glam::DVec2::new(wall.mouth.0, wall.mouth_y), glam::DVec2::new(wall.throat.0, wall.throat_y));
        let side0 = (c - a).perp_dot(glam::DVec2::new(100.0, 620.0) - a).signum();
        let mut crossed = false;
        let mut pts = Vec::new();
        let mut k = 0;
        let (_, finite, escaped, err, bulges) = run_case(&s, b.stability_steps, |w| {
            let p = w.frame().primitives.pos[0];
            let along = (p - a).dot(c - a) / (c - a).length_squared();
            if (0.0..=1.0).contains(&along) && (c - a).perp_dot(p - a).signum() != side0 && (c - a).perp_dot(p - a).abs() > 1e-9 {
                crossed = true;
            }
            k += 1;
            pts.push((k as f64 / 60.0, p.y));
        })?;
        let pass = finite && escaped == 0 && !crossed;
        cases.push((name.into(), Outcome { finite, escaped, area_error: err, bulges_max: bulges, extra: format!("crossed the funnel wall {crossed}"), pass }));
        series.push(Series { label: name.into(), points: pts, dashed: false });
    }
    let t_end = b.stability_steps as f64 / 60.0;
    out.png("stability_impact.png", 800, 520, &[Panel { title: "High-speed impact: centre height".into(), x_label: "time (s)".into(), y_label: "centre height".into(), x_range: (0.0, t_end), y_range: (0.0, 700.0), series }])?;
    Ok(())
}

/// 3d: degenerate geometry.
fn degenerate(b: &Budget, out: &Out, cases: &mut Vec<(String, Outcome)>) -> Result<()> {
    let mut series = Vec::new();
    let mut specs: Vec<(&str, Scene)> = Vec::new();
    specs.push(("coincident blendable primitives", boxed(vec![mat("w", 1.0, Blend::Always)], vec![prim(350.0, 350.0, 0.0, 0.0, "w"), prim(350.0, 350.0, 0.0, 0.0, "w")], VolumeMode::Controlled)));
    specs.push(("coincident non-blending primitives", boxed(vec![mat("o", 1.0, Blend::Never)], vec![prim(350.0, 350.0, 0.0, 0.0, "o"), prim(350.0, 350.0, 0.0, 0.0, "o")], VolumeMode::Controlled)));
    specs.push(("a primitive exactly on a wall (seeds at t = 0)", boxed(vec![mat("w", 1.0, Blend::Always)], vec![prim(0.0, 300.0, 0.0, 0.0, "w")], VolumeMode::Controlled)));
    let mut slot = boxed(vec![mat("w", 1.0, Blend::Always)], vec![prim(350.0, 500.0, 0.0, 0.0, "w")], VolumeMode::Controlled);
    slot.obstacles.push(ObstacleSpec::Segment((349.0, 0.0), (349.0, 700.0)));
    slot.obstacles.push(ObstacleSpec::Segment((351.0, 0.0), (351.0, 700.0)));
    specs.push(("a blob in a slot 2 units wide", slot));
    let mut tiny = super::util::scene("funnel-18-high")?;
    tiny.volume.mode = VolumeMode::Controlled;
    tiny.volume.reach = 0.1;
    tiny.volume.placement = 0.1;
    specs.push(("tiny bulges (reach 0.1 R)", tiny));
    for (name, s) in specs {
        let mut pts = Vec::new();
        let mut k = 0;
        let (_, finite, escaped, err, bulges) = run_case(&s, b.stability_steps, |w| {
            k += 1;
            pts.push((k as f64 / 60.0, w.frame().metrics.area_error_max.max(1e-7).log10()));
        })?;
        cases.push((name.into(), Outcome { finite, escaped, area_error: err, bulges_max: bulges, extra: "-".into(), pass: finite && escaped == 0 }));
        series.push(Series { label: name.into(), points: pts, dashed: false });
    }
    // far outside the box at load: rejected with an error naming the field
    let far = boxed(vec![Material::default_water()], vec![PrimitiveSpec::at(5000.0, 350.0)], VolumeMode::Off);
    let msg = match World::new(&far, WorldOptions::default()) {
        Ok(_) => "accepted".to_string(),
        Err(e) => e.to_string(),
    };
    let rejected = msg.contains("primitives[0].pos") && msg.contains("outside the box");
    cases.push(("a primitive far outside the box at load".into(), Outcome { finite: true, escaped: 0, area_error: 0.0, bulges_max: 0, extra: format!("rejected: `{}`", msg.replace('|', "/")), pass: rejected }));
    let t_end = b.stability_steps as f64 / 60.0;
    out.png("stability_degenerate.png", 800, 520, &[Panel { title: "Degenerate geometry: largest area error".into(), x_label: "time (s)".into(), y_label: "log10 largest |area/rest - 1|".into(), x_range: (0.0, t_end), y_range: (-7.2, 0.5), series }])?;
    Ok(())
}

/// 3e: volume preservation under a violent collision: bounded bulges, none outside its parent.
fn violent(b: &Budget, out: &Out, cases: &mut Vec<(String, Outcome)>) -> Result<()> {
    let mut series = Vec::new();
    for mode in [VolumeMode::Paper, VolumeMode::Controlled] {
        let prims: Vec<PrimitiveSpec> = (0..8)
            .map(|k| {
                let a = k as f64 * std::f64::consts::TAU / 8.0;
                prim(350.0 + 200.0 * a.cos(), 350.0 + 200.0 * a.sin(), -3000.0 * a.cos(), -3000.0 * a.sin(), "a")
            })
            .collect();
        let mut s = boxed(vec![mat("a", 1.0, Blend::Never)], prims, mode);
        s.gravity = (0.0, 0.0);
        let (mut outside, mut total) = (0usize, 0usize);
        let mut pts = Vec::new();
        let mut k = 0;
        let (_, finite, escaped, err, bulges) = run_case(&s, b.stability_steps, |w| {
            let f = w.frame();
            let probe = FieldProbe::new(f);
            for bi in f.bodies..f.primitives.len() {
                total += 1;
                if !probe.inside(f.primitives.object[f.primitives.bulge_of[bi] as usize], f.primitives.pos[bi]) {
                    outside += 1;
                }
            }
            k += 1;
            pts.push((k as f64 / 60.0, (f.primitives.len() - f.bodies) as f64));
        })?;
        let bound = 8 * 8;
        let pass = finite && escaped == 0 && outside == 0 && bulges <= bound;
        cases.push((
            format!("violent collision, 8 blobs at 3,000 units/s, {}", mode.name()),
            Outcome { finite, escaped, area_error: err, bulges_max: bulges, extra: format!("{outside} of {total} bulges outside their parent; bound {bound}"), pass },
        ));
        series.push(Series { label: mode.name().into(), points: pts, dashed: false });
    }
    let t_end = b.stability_steps as f64 / 60.0;
    out.png("stability_violent.png", 800, 520, &[Panel { title: "Violent collision: bulge count".into(), x_label: "time (s)".into(), y_label: "bulges".into(), x_range: (0.0, t_end), y_range: (0.0, 70.0), series }])?;
    Ok(())
}
