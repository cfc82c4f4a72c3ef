//! `isoblob`: the desktop app and its headless subcommands.

mod experiment;
mod plot;
mod report;
mod run;
mod shot;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(name = "isoblob", version, about = "Soft objects as implicit surfaces: seeds, contact, bulges, influence graph")]
struct Cli {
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
        Some(Command::Scenes) => {
            for n in isoblob_sim::embedded::names() {
                println!("{n}");
            }
            Ok(())
        }
        None => {
            eprintln!("isoblob: the desktop window is not built yet; try `isoblob run drop-blob` or `isoblob --help`");
            Ok(())
        }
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
