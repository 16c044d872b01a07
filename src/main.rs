//! The `mountsweep` binary: parse the command line, run the command, report an error once.
//!
//! Exit status (CONTRACT.md): 0 done, 1 a run that could not finish, 2 bad input or usage.

use std::process::ExitCode;

use clap::Parser;

mod cli;

fn main() -> ExitCode {
    let args = cli::Cli::parse();
    match cli::run(args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(failure) => {
            for line in failure.message().lines() {
                eprintln!("error: {line}");
            }
            ExitCode::from(failure.code())
        }
    }
}
