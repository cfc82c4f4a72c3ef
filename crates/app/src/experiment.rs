//! `isoblob experiment press|drop|figure`: the paper's volume experiments (section 4.1,
//! Figure 10).

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::{Args, Subcommand, ValueEnum};
use isoblob_sim::experiment::{cut_disc_area, drop, press, DropPoint, Press, PressPoint};
use isoblob_sim::scene::VolumeMode;
use serde::Serialize;

use crate::plot::{write_png, Panel, Series};

/// Volume preservation mode, as a command-line value.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Volume {
    Off,
    Paper,
    Controlled,
}

impl From<Volume> for VolumeMode {
    fn from(v: Volume) -> VolumeMode {
        match v {
            Volume::Off => VolumeMode::Off,
            Volume::Paper => VolumeMode::Paper,
            Volume::Controlled => VolumeMode::Controlled,
        }
    }
}

#[derive(Subcommand)]
pub enum Experiment {
    /// Press one blob onto the floor, from touching to its centre on the floor line.
    Press(PressArgs),
    /// Drop one blob onto the floor under gravity.
    Drop(DropArgs),
    /// Run both for every mode; write volume.png, press.csv, drop.csv and volume.md into DIR.
    Figure(FigureArgs),
}

#[derive(Args)]
pub struct PressArgs {
    #[arg(long, value_enum, default_value = "off")]
    pub volume: Volume,
    /// Displacement intervals between 0 and 1 (at least 40).
    #[arg(long, default_value_t = 40, value_parser = clap::value_parser!(u32).range(40..=1000))]
    pub intervals: u32,
    /// Print a JSON list instead of a table.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args)]
pub struct DropArgs {
    #[arg(long, value_enum, default_value = "off")]
    pub volume: Volume,
    /// Steps (frames of 1/60 s) to simulate.
    #[arg(long, default_value_t = 300, value_parser = clap::value_parser!(u64).range(1..=100_000))]
    pub steps: u64,
    /// Measure the area by the reference quadrature every K steps.
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u64).range(1..=100_000))]
    pub every: u64,
    /// Height of the blob's centre at the start.
    #[arg(long, default_value_t = 300.0)]
    pub height: f64,
    #[arg(long)]
    pub json: bool,
}

#[derive(Args)]
pub struct FigureArgs {
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

#[derive(Serialize)]
struct PressJson {
    displacement: f64,
    area_fraction: f64,
    area_fraction_mc: f64,
    bulges: usize,
}

#[derive(Serialize)]
struct DropJson<'a> {
    volume: &'static str,
    max_deviation: f64,
    points: &'a [DropPoint],
}

pub fn run(e: &Experiment) -> Result<()> {
    match e {
        Experiment::Press(a) => {
            let pts = press(Press { mode: a.volume.into(), intervals: a.intervals as usize, ..Default::default() });
            if a.json {
                let list: Vec<PressJson> = pts
                    .iter()
                    .map(|p| PressJson { displacement: p.displacement, area_fraction: p.area_fraction, area_fraction_mc: p.area_fraction_mc, bulges: p.bulges })
                    .collect();
                println!("{}", serde_json::to_string(&list)?);
            } else {
                println!("displacement  area (reference)  area (Monte Carlo, 20000)  no preservation  bulges");
                for p in &pts {
                    println!(
                        "{:>12.3}  {:>16.5}  {:>16.5} ± {:.5}  {:>15.5}  {:>6}",
                        p.displacement, p.area_fraction, p.area_fraction_mc, p.area_fraction_mc_stderr, geometry(p.displacement), p.bulges
                    );
                }
            }
        }
        Experiment::Drop(a) => {
            if !(a.height.is_finite() && (45.0..=650.0).contains(&a.height)) {
                anyhow::bail!("--height: {} is out of range: the centre must start in [45, 650] (the blob's radius is 40, the box 700)", a.height);
            }
            let mode: VolumeMode = a.volume.into();
            let pts = drop(mode, a.height, a.steps, a.every);
            let dev = max_deviation(&pts);
            if a.json {
                println!("{}", serde_json::to_string(&DropJson { volume: mode.name(), max_deviation: dev, points: &pts })?);
            } else {
                println!("step  time (s)  centre height  area (reference)  bulges");
                for p in &pts {
                    println!("{:>4}  {:>8.3}  {:>13.2}  {:>16.5}  {:>6}", p.step, p.time, p.height, p.area_fraction, p.bulges);
                }
                println!("largest |area fraction - 1|: {dev:.5}");
            }
        }
        Experiment::Figure(a) => figure(&a.out)?,
    }
    Ok(())
}

fn geometry(d: f64) -> f64 {
    cut_disc_area(40.0, 40.0 * (1.0 - d)) / (std::f64::consts::PI * 1600.0)
}

fn max_deviation(pts: &[DropPoint]) -> f64 {
    pts.iter().map(|p| (p.area_fraction - 1.0).abs()).fold(0.0, f64::max)
}

/// Runs the press and the drop for every mode and writes the figure, the CSVs and a Markdown table.
fn figure(dir: &std::path::Path) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("{}: cannot create the directory", dir.display()))?;
    let mut presses: Vec<(VolumeMode, Vec<PressPoint>)> = Vec::new();
    let mut drops: Vec<(VolumeMode, Vec<DropPoint>)> = Vec::new();
    for mode in VolumeMode::ALL {
        presses.push((mode, press(Press { mode, ..Default::default() })));
        drops.push((mode, drop(mode, 300.0, 300, 2)));
    }
    let mut csv = String::from("mode,displacement,area_fraction,area_fraction_mc,area_fraction_mc_stderr,bulges\n");
    for (mode, pts) in &presses {
        for p in pts {
            writeln!(csv, "{},{},{:.6},{:.6},{:.6},{}", mode.name(), p.displacement, p.area_fraction, p.area_fraction_mc, p.area_fraction_mc_stderr, p.bulges)?;
        }
    }
    write(dir, "press.csv", &csv)?;
    let mut csv = String::from("mode,step,time,height,area_fraction,bulges\n");
    for (mode, pts) in &drops {
        for p in pts {
            writeln!(csv, "{},{},{:.6},{:.4},{:.6},{}", mode.name(), p.step, p.time, p.height, p.area_fraction, p.bulges)?;
        }
    }
    write(dir, "drop.csv", &csv)?;

    let mut press_series: Vec<Series> = presses
        .iter()
        .map(|(mode, pts)| Series { label: mode.name().into(), points: pts.iter().map(|p| (p.displacement, p.area_fraction)).collect(), dashed: false })
        .collect();
    press_series.push(Series { label: "circle cut by the floor".into(), points: (0..=100).map(|k| (k as f64 / 100.0, geometry(k as f64 / 100.0))).collect(), dashed: true });
    let drop_series: Vec<Series> = drops
        .iter()
        .map(|(mode, pts)| Series { label: mode.name().into(), points: pts.iter().map(|p| (p.time, p.area_fraction)).collect(), dashed: false })
        .collect();
    let t_end = drops[0].1.last().map_or(1.0, |p| p.time);
    write_png(
        &dir.join("volume.png"),
        1300,
        520,
        &[
            Panel {
                title: "Press (Figure 10): area against displacement".into(),
                x_label: "fraction of radius displaced".into(),
                y_label: "fraction of area (reference quadrature)".into(),
                x_range: (0.0, 1.0),
                y_range: (0.45, 1.1),
                series: press_series,
            },
            Panel {
                title: "Drop from height 300: area against time".into(),
                x_label: "time (s)".into(),
                y_label: "fraction of area (reference quadrature)".into(),
                x_range: (0.0, t_end),
                y_range: (0.92, 1.04),
                series: drop_series,
            },
        ],
    )?;

    let mut md = String::from("| displacement | off | paper | controlled | circle cut by the floor |\n|---:|---:|---:|---:|---:|\n");
    for k in (0..=40).step_by(4) {
        let d = k as f64 / 40.0;
        let at = |m: usize| presses[m].1.iter().find(|p| (p.displacement - d).abs() < 1e-9).map_or(f64::NAN, |p| p.area_fraction);
        writeln!(md, "| {d:.1} | {:.4} | {:.4} | {:.4} | {:.4} |", at(0), at(1), at(2), geometry(d))?;
    }
    md.push_str("\n| drop from 300 | off | paper | controlled |\n|---|---:|---:|---:|\n");
    let dev: Vec<f64> = drops.iter().map(|(_, p)| max_deviation(p)).collect();
    writeln!(md, "| largest \\|area fraction - 1\\| | {:.4} | {:.4} | {:.4} |", dev[0], dev[1], dev[2])?;
    let worst_press: Vec<f64> = presses
        .iter()
        .map(|(_, p)| p.iter().filter(|x| x.displacement <= 0.8 + 1e-9).map(|x| (x.area_fraction - 1.0).abs()).fold(0.0, f64::max))
        .collect();
    writeln!(md, "\n| press up to 0.8 | off | paper | controlled |\n|---|---:|---:|---:|\n| largest \\|area fraction - 1\\| | {:.4} | {:.4} | {:.4} |", worst_press[0], worst_press[1], worst_press[2])?;
    write(dir, "volume.md", &md)?;
    println!("wrote {}", dir.join("volume.png").display());
    Ok(())
}

fn write(dir: &std::path::Path, name: &str, text: &str) -> Result<()> {
    let p = dir.join(name);
    std::fs::write(&p, text).with_context(|| format!("{}: cannot write", p.display()))
}
