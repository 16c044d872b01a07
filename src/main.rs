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
            use std::io::Write as _;
            let mut stderr = std::io::stderr().lock();
            for line in failure.message().lines() {
                let _ = writeln!(stderr, "error: {line}");
            }
            ExitCode::from(failure.code())
        }
    }
}
