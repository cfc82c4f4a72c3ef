//! `isoblob`: the desktop app and its headless subcommands.

mod bench;
mod experiment;
mod plot;
mod report;
mod run;
mod shot;

use std::process::ExitCode;

use clap::{Parser, Subcommand};
use isoblob_app::app;

#[derive(Parser)]
#[command(name = "isoblob", version, about = "Soft objects as implicit surfaces: seeds, contact, bulges, influence graph")]
#[command(args_conflicts_with_subcommands = true)]
struct Cli {
    /// With no subcommand: the scene the desktop app opens (an embedded name or a .ron path).
    #[arg(long, value_name = "SCENE", default_value = app::DEFAULT_SCENE)]
    scene: String,
    /// With no subcommand: the overlays the app starts with, comma-separated: seeds, axes,
    /// bulges, graph, heat (or all, none).
    #[arg(long, value_name = "LIST", default_value = "none")]
    overlays: String,
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scene headless and report figures.
    Run(run::RunArgs),
    /// Render a scene headless into a PNG with the app's renderer.
    Shot(shot::ShotArgs),
    /// The paper's volume experiments (Figure 10).
    #[command(subcommand)]
    Experiment(experiment::Experiment),
    /// Time per frame of the scaling scenes (volume preservation controlled).
    Bench(bench::BenchArgs),
    /// Write the report: work-precision, long runs, stability, Figure 11, cost growth.
    Report(report::ReportArgs),
    /// List the embedded scenes.
    Scenes,
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    let result = match cli.command {
        Some(Command::Run(args)) => run::run(&args),
        Some(Command::Shot(args)) => shot::shot(&args),
        Some(Command::Experiment(e)) => experiment::run(&e),
        Some(Command::Report(a)) => report::run(&a),
        Some(Command::Bench(a)) => bench::bench(&a),
        Some(Command::Scenes) => {
            use std::io::Write;
            let mut out = std::io::stdout().lock();
            // a closed pipe (`isoblob scenes | head`) ends the listing, it is not an error
            for n in isoblob_sim::embedded::names() {
                if writeln!(out, "{n}").is_err() {
                    break;
                }
            }
            Ok(())
        }
        None => isoblob_render::Overlays::parse(&cli.overlays)
            .map_err(|e| anyhow::anyhow!("--overlays: {e}"))
            .and_then(|o| app::launch(&cli.scene, o)),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", one_line(&e));
            ExitCode::from(2)
        }
    }
}

/// The error and its causes on one line, `outer: inner: ...`, leaving out a cause whose text
/// the message already ends with (an error that prints its source and also returns it from
/// `source()`, as `SceneError::Io` does, would otherwise show the OS error twice).
fn one_line(e: &anyhow::Error) -> String {
    let mut msg = e.to_string();
    for cause in e.chain().skip(1) {
        let c = cause.to_string();
        if !c.is_empty() && !msg.ends_with(&c) {
            msg.push_str(": ");
            msg.push_str(&c);
        }
    }
    msg
}
