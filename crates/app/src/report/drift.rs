//! Section 2: error against simulated time, over long runs.

use std::fmt::Write as _;

use anyhow::Result;
use isoblob_sim::scene::VolumeMode;

use super::util::{num, scene, world, Budget, Out};
use crate::plot::{Panel, Series};

/// Largest area error per mode over the long runs, for the headline table.
pub struct Drift {
    pub markdown: String,
    pub worst: Vec<(VolumeMode, f64)>,
}

pub fn run(b: &Budget, out: &Out) -> Result<Drift> {
    let mut rows = Vec::new();
    let mut err_series = Vec::new();
    let mut energy_series = Vec::new();
    let mut table = String::from("| scene | mode | largest area error | first half | second half | verdict | energy start | energy end |\n|---|---|---:|---:|---:|---|---:|---:|\n");
    let mut worst: Vec<(VolumeMode, f64)> = VolumeMode::ALL.iter().map(|m| (*m, 0.0)).collect();
    let every = (b.long_steps / 400).max(1);
    for name in ["funnel-36-high", "drop-blob"] {
        for mode in VolumeMode::ALL {
            let mut s = scene(name)?;
            s.volume.mode = mode;
            let g = s.gravity;
            let mut w = world(&s)?;
            let energy = |w: &isoblob_sim::World, ke: f64| -> f64 {
                let f = w.frame();
                let p = f.primitives;
                ke + (0..f.bodies).map(|i| -p.mass[i] * (g.0 * p.pos[i].x + g.1 * p.pos[i].y)).sum::<f64>()
            };
            let e0 = energy(&w, w.frame().metrics.kinetic_energy);
            let (mut first, mut second, mut e_end) = (0.0f64, 0.0f64, e0);
            let (mut ep, mut erp) = (Vec::new(), Vec::new());
            for step in 1..=b.long_steps {
                let m = *w.step();
                if step <= b.long_steps / 2 {
                    first = first.max(m.area_error_max);
                } else {
                    second = second.max(m.area_error_max);
                }
                if step % every == 0 {
                    let e = energy(&w, m.kinetic_energy);
                    e_end = e;
                    let t = step as f64 / 60.0;
                    rows.push(vec![name.into(), mode.name().into(), step.to_string(), num(t), num(m.area_error_max), num(m.kinetic_energy), num(e)]);
                    ep.push((t, m.area_error_max.max(1e-7).log10()));
                    erp.push((t, e / e0.abs().max(1e-12)));
                }
            }
            let largest = first.max(second);
            let slot = worst.iter_mut().find(|x| x.0 == mode).expect("every mode");
            slot.1 = slot.1.max(largest);
            let verdict = if second <= 1.5 * first + 1e-3 { "bounded" } else { "grows" };
            writeln!(table, "| {name} | {} | {largest:.4} | {first:.4} | {second:.4} | {verdict} | {e0:.4e} | {e_end:.4e} |", mode.name())?;
            err_series.push(Series { label: format!("{name} {}", mode.name()), points: ep, dashed: false });
            energy_series.push(Series { label: format!("{name} {}", mode.name()), points: erp, dashed: false });
        }
    }
    out.csv("long_run.csv", "scene,mode,step,time,area_error_max,kinetic_energy,energy", &rows)?;
    let t_end = b.long_steps as f64 / 60.0;
    out.png(
        "long_run.png",
        1300,
        520,
        &[
            Panel { title: "Largest area error over time".into(), x_label: "simulated time (s)".into(), y_label: "log10 largest |area/rest - 1|".into(), x_range: (0.0, t_end), y_range: (-7.2, 0.2), series: err_series },
            Panel { title: "Energy over time (kinetic + potential), relative".into(), x_label: "simulated time (s)".into(), y_label: "energy / energy at start".into(), x_range: (0.0, t_end), y_range: (-0.2, 1.2), series: energy_series },
        ],
    )?;
    let md = format!(
        "## 2. Error against simulated time\n\n{} steps ({:.0} s) of `funnel-36-high` and `drop-blob` in each mode. Bounded means the second half's largest error is within 1.5 times the first half's (plus 0.001). Energy is kinetic plus gravitational; contact damping takes it down to the resting pile's.\n\n![long run](long_run.png)\n\n{table}\n",
        b.long_steps, t_end
    );
    Ok(Drift { markdown: md, worst })
}
