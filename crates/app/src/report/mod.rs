//! `isoblob report [--quick] --out DIR`: error against run time, stability on stiff and extreme
//! cases, the paper's Figure 11, and cost growth; `DIR/report.md`, its PNG figures (plotters
//! with an embedded font) and the CSV behind each figure. Every number is measured by the run.

mod drift;
mod fig11;
mod precision;
mod scaling;
mod stability;
pub mod util;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use clap::Args;

use util::{Budget, Out};

#[derive(Args)]
pub struct ReportArgs {
    /// The quick report (under 5 minutes on 2 cores); without it the full one (under 30).
    #[arg(long)]
    pub quick: bool,
    /// The smallest case (seconds), to check the report's output.
    #[arg(long, hide = true)]
    pub tiny: bool,
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

pub fn run(a: &ReportArgs) -> Result<()> {
    let b = if a.tiny { Budget::tiny() } else if a.quick { Budget::quick() } else { Budget::full() };
    write_report(&b, &a.out)
}

/// Runs every section with budget `b` and writes the report into `dir`.
pub fn write_report(b: &Budget, dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("{}: cannot create the directory", dir.display()))?;
    let out = Out { dir };
    let start = Instant::now();
    let p = precision::run(b, &out)?;
    let d = drift::run(b, &out)?;
    let s = stability::run(b, &out)?;
    let f = fig11::run(b, &out)?;
    let c = scaling::run(b, &out)?;
    let mut md = String::from("# isoblob report\n\n");
    writeln!(md, "The `{}` report, made by `isoblob report{}` in {:.0} s on {} threads. Every figure below is measured by this run.\n", b.name, if b.name == "quick" { " --quick" } else { "" }, start.elapsed().as_secs_f64(), rayon_threads())?;
    md.push_str(&headline(&p, &d, &s, &f, &c));
    for part in [&p.markdown, &d.markdown, &s.markdown, &f.markdown, &c.markdown] {
        md.push('\n');
        md.push_str(part);
    }
    let path = dir.join("report.md");
    std::fs::write(&path, md).with_context(|| format!("{}: cannot write", path.display()))?;
    println!("wrote {}", path.display());
    Ok(())
}

fn rayon_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// The headline table at the top of the report (the README repeats it).
fn headline(p: &precision::Precision, d: &drift::Drift, s: &stability::Stability, f: &fig11::Fig11, c: &scaling::Scaling) -> String {
    let mut t = String::from("| headline | figure |\n|---|---|\n");
    for (mode, e) in &d.worst {
        let _ = writeln!(t, "| largest area error over the long runs, {} | {:.2}% |", mode.name(), e * 100.0);
    }
    let _ = writeln!(t, "| stability cases passed | {} of {} |", s.passed, s.cases);
    let _ = writeln!(
        t,
        "| plain explicit integration blows up from omega h = | {} (shipped integrator stable over 0.1..10: {}) |",
        s.explicit_blowup.map_or("never".into(), |x| format!("{x:.2}")),
        if s.shipped_stable { "yes" } else { "no" }
    );
    let _ = writeln!(t, "| worst Figure 11 overhead, paper / controlled | {:.0}% / {:.0}% (the paper: about 90%) |", f.worst.0, f.worst.1);
    let _ = writeln!(t, "| cost exponent (time per step ~ N^k), off / controlled | {:.2} / {:.2} |", c.exponents.0, c.exponents.1);
    let _ = writeln!(t, "| order of convergence of the time integration (lowest fitted) | {:.2} |", p.integration_order);
    t
}
