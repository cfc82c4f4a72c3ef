//! What every report section shares: budgets, timing, CSV and figure output, fits.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{Context, Result};
use isoblob_sim::{Scene, World, WorldOptions};

use crate::plot::{write_png, Panel};

/// How much each section runs.
#[derive(Clone, Debug)]
pub struct Budget {
    pub name: &'static str,
    /// Steps of the long runs (section 2).
    pub long_steps: u64,
    /// Steps timed per scene and mode for Figure 11.
    pub fig11_steps: u64,
    /// Repeats of each timing (the median is reported).
    pub repeats: usize,
    /// Primitive counts of the cost-growth study.
    pub scaling: Vec<usize>,
    /// Monte Carlo sample counts.
    pub mc_samples: Vec<usize>,
    /// Root-finder tolerances.
    pub tolerances: Vec<f64>,
    /// Seeds per primitive.
    pub seed_counts: Vec<u32>,
    /// Steps of the stability cases.
    pub stability_steps: u64,
}

impl Budget {
    /// The smallest case, for the test of the report's output.
    pub fn tiny() -> Budget {
        Budget {
            name: "tiny",
            long_steps: 60,
            fig11_steps: 6,
            repeats: 1,
            scaling: vec![36, 100],
            mc_samples: vec![1000, 4000],
            tolerances: vec![1e-4, 1e-10],
            seed_counts: vec![12, 60],
            stability_steps: 40,
        }
    }

    /// `--quick`: under 5 minutes on 2 cores.
    pub fn quick() -> Budget {
        Budget {
            name: "quick",
            long_steps: 1500,
            fig11_steps: 120,
            repeats: 3,
            scaling: vec![36, 100, 250, 500, 1000],
            mc_samples: vec![1000, 4000, 20_000, 100_000],
            tolerances: vec![1e-2, 1e-4, 1e-6, 1e-8, 1e-10, 1e-12],
            seed_counts: vec![12, 24, 60, 120, 240, 480],
            stability_steps: 300,
        }
    }

    /// The full report: under 30 minutes on 2 cores.
    pub fn full() -> Budget {
        Budget {
            name: "full",
            long_steps: 10_000,
            fig11_steps: 600,
            repeats: 5,
            scaling: vec![36, 100, 250, 500, 1000, 2000, 4000],
            mc_samples: vec![1000, 4000, 20_000, 100_000, 1_000_000],
            tolerances: vec![1e-2, 1e-3, 1e-4, 1e-6, 1e-8, 1e-10, 1e-12],
            seed_counts: vec![12, 24, 36, 60, 120, 240, 480],
            stability_steps: 600,
        }
    }
}

/// Where a section writes.
pub struct Out<'a> {
    pub dir: &'a Path,
}

impl Out<'_> {
    /// Writes `name` (CSV) with a header and rows of already formatted cells.
    pub fn csv(&self, name: &str, header: &str, rows: &[Vec<String>]) -> Result<()> {
        let mut s = String::new();
        writeln!(s, "{header}")?;
        for r in rows {
            writeln!(s, "{}", r.join(","))?;
        }
        let p = self.dir.join(name);
        std::fs::write(&p, s).with_context(|| format!("{}: cannot write", p.display()))
    }

    pub fn png(&self, name: &str, width: u32, height: u32, panels: &[Panel]) -> Result<()> {
        write_png(&self.dir.join(name), width, height, panels)
    }
}

/// A number for a CSV cell.
pub fn num(x: f64) -> String {
    format!("{x:.6e}")
}

pub fn median(v: &mut [f64]) -> f64 {
    crate::run::percentile(v, 0.5)
}

/// Slope of the least-squares line through `(ln x, ln y)`.
pub fn loglog_slope(points: &[(f64, f64)]) -> f64 {
    let pts: Vec<(f64, f64)> = points.iter().filter(|p| p.0 > 0.0 && p.1 > 0.0).map(|p| (p.0.ln(), p.1.ln())).collect();
    let n = pts.len() as f64;
    if n < 2.0 {
        return f64::NAN;
    }
    let (mx, my) = (pts.iter().map(|p| p.0).sum::<f64>() / n, pts.iter().map(|p| p.1).sum::<f64>() / n);
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx) * (p.0 - mx)).sum();
    sxy / sxx
}

/// Builds a world; the report's scenes are all valid.
pub fn world(scene: &Scene) -> Result<World> {
    Ok(World::new(scene, WorldOptions::default())?)
}

/// An embedded scene by name.
pub fn scene(name: &str) -> Result<Scene> {
    isoblob_sim::embedded::embedded(name).ok_or_else(|| anyhow::anyhow!("no embedded scene {name}"))?.map_err(Into::into)
}
