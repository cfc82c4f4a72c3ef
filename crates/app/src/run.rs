//! `isoblob run SCENE`: steps a scene headless and prints its figures.

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use isoblob_sim::{World, WorldOptions};
use serde::Serialize;

#[derive(Args)]
pub struct RunArgs {
    /// An embedded scene name (see `isoblob scenes`), a path to a .ron scene file, or a .json
    /// state file (written by --export-state or the app's Save) to continue from.
    pub scene: String,
    /// Steps (frames of the scene's dt) to run.
    #[arg(long, default_value_t = 600)]
    pub steps: u64,
    /// Seeds per primitive (8..=720), overriding the scene's.
    #[arg(long)]
    pub seeds: Option<u32>,
    /// Volume preservation mode, overriding the scene's.
    #[arg(long, value_enum)]
    pub volume: Option<crate::experiment::Volume>,
    /// Worker threads (0: one per core).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Print one JSON object with the summary as the last line of stdout.
    #[arg(long)]
    pub json: bool,
    /// Write the final state as JSON to this file.
    #[arg(long, value_name = "FILE")]
    pub export_state: Option<PathBuf>,
    /// Write one CSV row of metrics per step to this file.
    #[arg(long, value_name = "FILE.csv")]
    pub metrics: Option<PathBuf>,
}

#[derive(Serialize)]
struct Summary {
    scene: String,
    steps: u64,
    primitives: usize,
    bulges: usize,
    objects: usize,
    threads: usize,
    step_ms_median: f64,
    step_ms_p99: f64,
    substeps_mean: f64,
    field_evals_per_seed_mean: f64,
    field_evals_per_seed_max: u32,
    volume: &'static str,
    area_error_max: f64,
    bulges_max: usize,
    finite: bool,
    escaped: usize,
    state_hash: String,
}

const CSV_HEADER: &str = "step,substeps,step_ms,neighbours_ms,migrate_ms,forces_ms,cohesion_ms,influence_ms,integrate_ms,boundary_ms,volume_ms,field_evals,evals_per_seed_mean,evals_per_seed_max,objects,contacts,squashed_seeds,fusions,splits,kinetic_energy,area_total,bulges,area_error_max,seeds_kept,neighbour_rebuilds,bound_stiffness,bound_damping,bound_cfl,solve_iterations,bulges_held,update_ms,update_evals,new_bulge_evals,correction_evals,correction_passes,held_bodies";

pub fn run(args: &RunArgs) -> Result<()> {
    for (flag, p) in [("--export-state", &args.export_state), ("--metrics", &args.metrics)] {
        let Some(p) = p else { continue };
        let dir = p.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(std::path::Path::new("."));
        if !dir.is_dir() {
            anyhow::bail!("{flag} {}: the directory {} does not exist", p.display(), dir.display());
        }
    }
    if let Some(n) = args.seeds {
        if !isoblob_sim::scene::SEEDS_RANGE.contains(&n) {
            anyhow::bail!("{}: --seeds: {n} is out of range: allowed {:?}", args.scene, isoblob_sim::scene::SEEDS_RANGE);
        }
    }
    let options = WorldOptions { threads: args.threads, seeds: args.seeds };
    let mut world = if args.scene.ends_with(".json") {
        isoblob_sim::state_file::load_state_file_with(std::path::Path::new(&args.scene), options)?
    } else {
        let mut scene = isoblob_sim::embedded::resolve(&args.scene)?;
        if scene.name.is_empty() {
            scene.name = args.scene.clone();
        }
        if let Some(v) = args.volume {
            scene.volume.mode = v.into();
        }
        World::new(&scene, options)?
    };
    if let Some(v) = args.volume {
        world.set_volume_mode(v.into());
    }
    let scene_name = if world.scene().name.is_empty() { args.scene.clone() } else { world.scene().name.clone() };
    let mut csv = match &args.metrics {
        Some(p) => {
            let f = std::fs::File::create(p).with_context(|| format!("{}: cannot create the metrics file", p.display()))?;
            let mut w = std::io::BufWriter::new(f);
            writeln!(w, "{CSV_HEADER}")?;
            Some((p, w))
        }
        None => None,
    };
    let mut times = Vec::with_capacity(args.steps as usize);
    let (mut evals, mut migrations, mut evals_max, mut substeps) = (0u64, 0u64, 0u32, 0u64);
    let (mut area_error_max, mut bulges_max) = (world.frame().metrics.area_error_max, world.frame().metrics.bulges);
    for _ in 0..args.steps {
        let m = *world.step();
        times.push(m.step_ms);
        evals += m.field_evals;
        migrations += m.seed_migrations;
        evals_max = evals_max.max(m.evals_per_seed_max);
        substeps += m.substeps as u64;
        area_error_max = area_error_max.max(m.area_error_max);
        bulges_max = bulges_max.max(m.bulges);
        if let Some((p, w)) = csv.as_mut() {
            let area: f64 = world.frame().objects.iter().map(|o| o.area).sum();
            let ph = m.phase_ms;
            writeln!(
                w,
                "{},{},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{},{:.4},{},{},{},{},{},{},{:.6e},{:.6},{},{:.6},{},{},{},{},{},{},{},{:.4},{},{},{},{},{}",
                m.step, m.substeps, m.step_ms, ph.neighbours, ph.migrate, ph.forces, ph.cohesion, ph.influence, ph.integrate, ph.boundary, ph.volume,
                m.field_evals, m.evals_per_seed_mean, m.evals_per_seed_max, m.objects, m.contacts, m.squashed_seeds, m.fusions, m.splits,
                m.kinetic_energy, area, m.bulges, m.area_error_max, m.seeds_kept, m.neighbour_rebuilds, m.bounds.stiffness, m.bounds.damping, m.bounds.cfl, m.solve_iterations, m.bulges_held as u8,
                ph.update, m.update_evals, m.new_bulge_evals, m.correction_evals, m.correction_passes, m.held_bodies
            )
            .with_context(|| format!("{}: cannot write the metrics file", p.display()))?;
        }
    }
    if let Some((p, mut w)) = csv {
        w.flush().with_context(|| format!("{}: cannot write the metrics file", p.display()))?;
    }
    let frame = world.frame();
    let bulges = frame.primitives.len() - frame.bodies;
    let summary = Summary {
        scene: scene_name,
        steps: args.steps,
        primitives: frame.bodies,
        bulges,
        objects: frame.objects.len(),
        threads: world.threads(),
        step_ms_median: percentile(&mut times, 0.5),
        step_ms_p99: percentile(&mut times, 0.99),
        substeps_mean: if args.steps > 0 { substeps as f64 / args.steps as f64 } else { 0.0 },
        field_evals_per_seed_mean: if migrations > 0 { evals as f64 / migrations as f64 } else { 0.0 },
        field_evals_per_seed_max: evals_max,
        volume: world.volume_mode().name(),
        area_error_max,
        bulges_max,
        finite: world.is_finite(),
        escaped: world.escaped(),
        state_hash: format!("{:016x}", world.state_hash()),
    };
    if let Some(p) = &args.export_state {
        let mut state = world.save_state();
        // the exported area is the reference quadrature's (the saved objects are the world's,
        // in the frame's order, which `reference_areas` keeps)
        for (o, a) in state.objects.iter_mut().zip(world.reference_areas()) {
            o.area = a;
        }
        isoblob_sim::state_file::save_state_file(p, &state).with_context(|| format!("{}: cannot write the state file", p.display()))?;
    }
    if args.json {
        println!("{}", serde_json::to_string(&summary)?);
    } else {
        println!(
            "{}: {} steps, {} primitives, {} objects, step {:.3} ms median ({:.3} p99), {:.2} substeps, {:.2} field evaluations per seed (max {}), volume {}, area error max {:.4}, bulges max {}, finite {}, escaped {}, state {}",
            summary.scene, summary.steps, summary.primitives, summary.objects, summary.step_ms_median, summary.step_ms_p99,
            summary.substeps_mean, summary.field_evals_per_seed_mean, summary.field_evals_per_seed_max, summary.volume, summary.area_error_max,
            summary.bulges_max, summary.finite, summary.escaped, summary.state_hash
        );
    }
    Ok(())
}

/// The `q` quantile of `v` (nearest rank), 0 for an empty list.
pub fn percentile(v: &mut [f64], q: f64) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    let k = ((q * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1;
    v[k]
}
