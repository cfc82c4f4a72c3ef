//! `isoblob bench [--json] [--threads N]`: time per 60 Hz frame (all substeps, volume
//! preservation `controlled`) of the scaling scenes, field evaluations per second, state hash.

use anyhow::Result;
use clap::Args;
use isoblob_sim::scene::VolumeMode;
use isoblob_sim::{World, WorldOptions};
use serde::Serialize;

use crate::run::percentile;

#[derive(Args)]
pub struct BenchArgs {
    /// Print one JSON object last on stdout.
    #[arg(long)]
    pub json: bool,
    /// Worker threads (0: one per core).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Timed frames per scene (after as many untimed ones).
    #[arg(long, default_value_t = 120, value_parser = clap::value_parser!(u64).range(1..=100_000))]
    pub frames: u64,
    /// Only these scenes (comma-separated); default funnel-36-high, rain-250, rain-1000, rain-4000.
    #[arg(long)]
    pub scenes: Option<String>,
}

#[derive(Serialize)]
struct SceneResult {
    scene: String,
    frame_ms_median: f64,
    frame_ms_p99: f64,
    field_evals_per_s: f64,
    substeps_mean: f64,
    state_hash: String,
}

#[derive(Serialize)]
struct Report {
    threads: usize,
    scenes: Vec<SceneResult>,
}

pub fn bench(a: &BenchArgs) -> Result<()> {
    let names: Vec<String> = match &a.scenes {
        Some(list) => list.split(',').map(|s| s.trim().to_string()).collect(),
        None => ["funnel-36-high", "rain-250", "rain-1000", "rain-4000"].iter().map(|s| s.to_string()).collect(),
    };
    let mut results = Vec::new();
    let mut threads = 0;
    for name in &names {
        let mut scene = isoblob_sim::embedded::resolve(name)?;
        scene.volume.mode = VolumeMode::Controlled;
        let mut w = World::new(&scene, WorldOptions { threads: a.threads, seeds: None })?;
        threads = w.threads();
        for _ in 0..a.frames {
            w.step();
        }
        let (mut times, mut evals, mut subs) = (Vec::new(), 0u64, 0u64);
        for _ in 0..a.frames {
            let m = w.step();
            times.push(m.step_ms);
            evals += m.field_evals;
            subs += m.substeps as u64;
        }
        let total_s: f64 = times.iter().sum::<f64>() / 1e3;
        let r = SceneResult {
            scene: name.clone(),
            frame_ms_median: percentile(&mut times, 0.5),
            frame_ms_p99: percentile(&mut times, 0.99),
            field_evals_per_s: evals as f64 / total_s.max(1e-12),
            substeps_mean: subs as f64 / a.frames as f64,
            state_hash: format!("{:016x}", w.state_hash()),
        };
        if !a.json {
            println!(
                "{:<16} frame {:>8.3} ms median {:>8.3} ms p99  {:>6.2} substeps  {:>6.1} M field evaluations/s  state {}",
                r.scene, r.frame_ms_median, r.frame_ms_p99, r.substeps_mean, r.field_evals_per_s / 1e6, r.state_hash
            );
        }
        results.push(r);
    }
    if a.json {
        println!("{}", serde_json::to_string(&Report { threads, scenes: results })?);
    }
    Ok(())
}
