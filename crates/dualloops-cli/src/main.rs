//! The `dualloops` command-line tool: see `CONTRACT.md` for the contract it keeps.

mod bench;
mod cli;
mod error;
mod field;
mod info;
mod input;
mod layout;
mod layout_files;
mod output;
mod progress;
mod view;

use std::process::ExitCode;

use clap::Parser;

use crate::cli::{Cli, Command};
use crate::error::CliError;

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    // A panic is a bug, never the user's fault: say so in one line, without a backtrace.
    std::panic::set_hook(Box::new(|info| {
        eprintln!("error: internal error ({info}); this is a bug in dualloops, please report it");
    }));
    match std::panic::catch_unwind(|| run(cli)) {
        Ok(Ok(())) => ExitCode::SUCCESS,
        Ok(Err(e)) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code())
        }
        Err(_) => ExitCode::from(1),
    }
}

fn run(cli: Cli) -> Result<(), CliError> {
    match cli.command {
        None => layout::run(&cli.layout),
        Some(Command::Layout(args)) => layout::run(&args),
        Some(Command::Info(args)) => info::run(&args),
        Some(Command::Field(args)) => field::run(&args),
        Some(Command::Bench(args)) => bench::run(&args),
    }
}
