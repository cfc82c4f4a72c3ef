//! `isoblob`: the desktop app and its headless subcommands.

mod run;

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
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}
