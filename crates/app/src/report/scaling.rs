//! Section 5: cost growth with the primitive count, at constant density.

use std::fmt::Write as _;

use anyhow::Result;
use isoblob_sim::experiment::rain_scene;
use isoblob_sim::scene::VolumeMode;

use super::util::{loglog_slope, median, num, world, Budget, Out};
use crate::plot::{Panel, Series};

pub struct Scaling {
    pub markdown: String,
    /// Fitted exponents `k` of time per step ~ N^k: (off, controlled).
    pub exponents: (f64, f64),
}

pub fn run(b: &Budget, out: &Out) -> Result<Scaling> {
    let mut rows = Vec::new();
    let mut table = String::from("| primitives | box side | off ms | controlled ms |\n|---:|---:|---:|---:|\n");
    let (mut off_pts, mut ctl_pts) = (Vec::new(), Vec::new());
    let steps = (b.fig11_steps / 4).max(5);
    for &n in &b.scaling {
        let mut times = Vec::new();
        for mode in [VolumeMode::Off, VolumeMode::Controlled] {
            let mut s = rain_scene(n, 1);
            s.volume.mode = mode;
            let mut w = world(&s)?;
            for _ in 0..steps {
                w.step();
            }
            let mut t: Vec<f64> = (0..steps).map(|_| w.step().step_ms).collect();
            times.push(median(&mut t));
        }
        let side = 700.0 * (n as f64 / 36.0).sqrt();
        rows.push(vec![n.to_string(), num(side), num(times[0]), num(times[1])]);
        writeln!(table, "| {n} | {side:.0} | {:.3} | {:.3} |", times[0], times[1])?;
        off_pts.push((n as f64, times[0]));
        ctl_pts.push((n as f64, times[1]));
    }
    let exponents = (loglog_slope(&off_pts), loglog_slope(&ctl_pts));
    out.csv("scaling.csv", "primitives,box_side,off_ms,controlled_ms", &rows)?;
    let log = |p: &[(f64, f64)]| p.iter().filter(|q| q.1 > 0.0).map(|q| (q.0.log10(), q.1.log10())).collect::<Vec<_>>();
    let (x0, x1) = (off_pts[0].0.log10() - 0.1, off_pts[off_pts.len() - 1].0.log10() + 0.1);
    let ys: Vec<f64> = off_pts.iter().chain(&ctl_pts).filter(|q| q.1 > 0.0).map(|q| q.1.log10()).collect();
    let (y0, y1) = (ys.iter().copied().fold(f64::INFINITY, f64::min) - 0.2, ys.iter().copied().fold(f64::NEG_INFINITY, f64::max) + 0.2);
    out.png(
        "scaling.png",
        800,
        520,
        &[Panel {
            title: "Cost growth: time per step against primitives".into(),
            x_label: "log10 primitives".into(),
            y_label: "log10 ms per step".into(),
            x_range: (x0, x1),
            y_range: (y0, y1),
            series: vec![
                Series { label: format!("off (slope {:.2})", exponents.0), points: log(&off_pts), dashed: false },
                Series { label: format!("controlled (slope {:.2})", exponents.1), points: log(&ctl_pts), dashed: false },
            ],
        }],
    )?;
    let md = format!(
        "## 5. Cost growth\n\n`rain-N` scenes (blobs raining into a box scaled as 700 sqrt(N / 36) to keep the funnel scenes' density, half blendable water, half non-blending oil), median of {steps} steps after {steps} untimed ones, 2 threads. Fitted exponent of time per step against N: {:.2} off, {:.2} controlled (1 is linear).\n\n![scaling](scaling.png)\n\n{table}\n",
        exponents.0, exponents.1
    );
    Ok(Scaling { markdown: md, exponents })
}
