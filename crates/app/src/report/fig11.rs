//! Section 4: the paper's Figure 11, the processor increase of volume preservation.

use std::fmt::Write as _;

use anyhow::Result;
use isoblob_sim::scene::VolumeMode;

use super::util::{median, num, scene, world, Budget, Out};
use crate::plot::write_bars;

pub struct Fig11 {
    pub markdown: String,
    /// Largest overhead (%) per mode: (paper, controlled).
    pub worst: (f64, f64),
}

/// The modes of Figure 11, in the order each repeat runs them.
const MODES: [VolumeMode; 3] = [VolumeMode::Off, VolumeMode::Paper, VolumeMode::Controlled];

/// Median step time of one scene in each of `MODES`: the median over `repeats` runs of each
/// run's median. A repeat runs the three modes one after the other, so that the machine's speed
/// drifting over minutes moves the three alike (until session 14 each mode ran its repeats in
/// a row, and a slow minute of the shared VM fell on one mode alone).
fn step_times(name: &str, b: &Budget) -> Result<[f64; 3]> {
    let mut runs: [Vec<f64>; 3] = Default::default();
    for _ in 0..b.repeats {
        for (mode, runs) in MODES.into_iter().zip(&mut runs) {
            let mut s = scene(name)?;
            s.volume.mode = mode;
            let mut w = world(&s)?;
            for _ in 0..b.fig11_steps / 2 {
                w.step();
            }
            let mut t: Vec<f64> = (0..b.fig11_steps).map(|_| w.step().step_ms).collect();
            runs.push(median(&mut t));
        }
    }
    Ok(runs.map(|mut r| median(&mut r)))
}

pub fn run(b: &Budget, out: &Out) -> Result<Fig11> {
    let mut rows = Vec::new();
    let mut table = String::from("| primitives | collisions | off ms | paper ms | controlled ms | paper overhead | controlled overhead |\n|---:|---|---:|---:|---:|---:|---:|\n");
    let mut cats = Vec::new();
    let (mut paper, mut controlled) = (Vec::new(), Vec::new());
    for n in [4, 18, 36] {
        for freq in ["low", "medium", "high"] {
            let name = format!("funnel-{n}-{freq}");
            let [off, p, c] = step_times(&name, b)?;
            let (po, co) = ((p / off - 1.0) * 100.0, (c / off - 1.0) * 100.0);
            rows.push(vec![n.to_string(), freq.into(), "paper".into(), num(po)]);
            rows.push(vec![n.to_string(), freq.into(), "controlled".into(), num(co)]);
            writeln!(table, "| {n} | {freq} | {off:.3} | {p:.3} | {c:.3} | {po:.0}% | {co:.0}% |")?;
            cats.push(format!("{n} {freq}"));
            paper.push(po);
            controlled.push(co);
        }
    }
    out.csv("fig11.csv", "primitives,frequency,mode,overhead_percent", &rows)?;
    write_bars(
        &out.dir.join("fig11.png"),
        1000,
        520,
        "Figure 11: processor increase of volume preservation",
        "% increase of time per step over off",
        &cats,
        &[("paper".into(), paper.clone()), ("controlled".into(), controlled.clone())],
        Some((90.0, "the paper's largest (about 90%)")),
    )?;
    let worst = (paper.iter().copied().fold(f64::NEG_INFINITY, f64::max), controlled.iter().copied().fold(f64::NEG_INFINITY, f64::max));
    let md = format!(
        "## 4. Figure 11 reproduced\n\nTime per step with volume preservation against without, for the nine funnel scenes, in one run: each figure is the median over {} runs of the median of {} steps (after {} untimed ones), each run taking `off`, `paper` and `controlled` one after the other. The paper's bars reach about 90%.\n\n![figure 11](fig11.png)\n\n{table}\n",
        b.repeats,
        b.fig11_steps,
        b.fig11_steps / 2
    );
    Ok(Fig11 { markdown: md, worst })
}
