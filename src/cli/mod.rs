//! The command line: clap types, one file per command, and the two kinds of failure.

use clap::{Parser, Subcommand};

/// `print!` to stdout, returning from the command when stdout is closed (`| head`): a closed
/// pipe ends the command quietly, with exit status 0, as in ripgrep.
macro_rules! out {
    ($($arg:tt)*) => {
        $crate::cli::stdout(format_args!($($arg)*))?
    };
}

/// `println!` to stdout, as [`out!`].
macro_rules! outln {
    ($($arg:tt)*) => {
        $crate::cli::stdout(format_args!("{}\n", format_args!($($arg)*)))?
    };
}

/// `eprintln!` that ignores a closed stderr: diagnostics never stop a command.
macro_rules! note {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($arg)*);
    }};
}

mod analyze;
mod characterize;
mod cluster;
mod optimize;
mod orders;
mod rank;
mod sensitivity;
mod show;
mod simulate;
mod sweep;

/// How much heat a truck's powertrain mounts take from vibration.
#[derive(Debug, Parser)]
#[command(name = "mountsweep", version, about, max_term_width = 100)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run one job: the powertrain on its four mounts, and the heat they take.
    Simulate(simulate::Args),
    /// Partial coherence of measured signals: which input drives the output.
    Analyze(analyze::Args),
    /// Engine orders against speed: the linearised powertrain's transmitted force, motion,
    /// heat and isolation per order (peak amplitudes).
    Orders(orders::Args),
    /// Count a sweep's jobs and estimate its CPU time.
    Plan(sweep::PlanArgs),
    /// Run a sweep on all cores into one Parquet table; resumes by default.
    Run(sweep::RunArgs),
    /// Rank the designs of a results table: replicate statistics, limits, Pareto front.
    ///
    /// Scenario keys (`--scenario KEY`, or `[rank] scenarios` of the --sweep file) are swept
    /// keys that are operating conditions, not design choices: a design is then a combination
    /// of the other swept keys, its metrics per replicate the aggregate over its scenarios
    /// (--aggregate mean, weighted with `[rank] weights`, or worst), and it is feasible only if
    /// every limit holds in every scenario. `sensitivity` and `optimize` do not accept scenario
    /// keys yet.
    Rank(rank::Args),
    /// The best design within the limits: a search over the sweep file's factors.
    Optimize(optimize::Args),
    /// Which factors of a sampled sweep drive a metric: Sobol' indices or Morris effects.
    Sensitivity(sensitivity::Args),
    /// Merge shard tables and parts of one sweep into one table, reporting what is missing.
    Merge(cluster::MergeArgs),
    /// Print a Slurm job-array script (and its merge job) for a sharded sweep.
    Slurm(cluster::SlurmArgs),
    /// What a results table holds: its plan, rows, model and sweep file
    Show(show::Args),
    /// One mount alone on a dynamic-stiffness rig: |K*| and loss angle over frequency and
    /// amplitude.
    Characterize(characterize::Args),
}

/// Why a command failed, and so its exit status.
#[derive(Debug)]
pub enum Failure {
    /// Bad input or usage: exit 2, nothing written.
    BadInput(anyhow::Error),
    /// A run that could not finish (I/O): exit 1.
    Failed(anyhow::Error),
    /// Stdout was closed by its reader (`| head`): nothing more to say, exit 0.
    Closed,
}

/// A results table read whole and checked for a command that looks at it (`rank`, `show`),
/// its rows that repeat another at the same place told on stderr; a missing, unreadable or
/// damaged file is bad input.
pub fn read_table(path: &std::path::Path) -> Result<mountsweep::sweep::store::Frame, Failure> {
    use mountsweep::sweep::store::{self, StoreError};
    let frame = store::read_frame(path).map_err(|e| match e {
        StoreError::Io { path, source } => {
            Failure::BadInput(anyhow::anyhow!("cannot read {}: {source}", path.display()))
        }
        other => Failure::BadInput(other.into()),
    })?;
    if frame.duplicates > 0 {
        note!(
            "note: {}: {} rows repeat another row of the same job at the same place, and are \
             counted once",
            path.display(),
            frame.duplicates
        );
    }
    Ok(frame)
}

/// Writes to stdout and flushes, so a closed pipe is seen here and ends the command quietly.
pub fn stdout(args: std::fmt::Arguments<'_>) -> Result<(), Failure> {
    use std::io::Write as _;
    let mut s = std::io::stdout().lock();
    match s.write_fmt(args).and_then(|()| s.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Err(Failure::Closed),
        Err(e) => Err(Failure::Failed(anyhow::anyhow!(
            "cannot write to stdout: {e}"
        ))),
    }
}

impl Failure {
    pub fn code(&self) -> u8 {
        match self {
            Failure::BadInput(_) => 2,
            Failure::Failed(_) => 1,
            Failure::Closed => 0,
        }
    }

    /// The error as lines for stderr, each cause once: a cause whose text the message
    /// already holds is not repeated.
    pub fn message(&self) -> String {
        let e = match self {
            Failure::BadInput(e) | Failure::Failed(e) => e,
            Failure::Closed => return String::new(),
        };
        let mut text = e.to_string();
        for cause in e.chain().skip(1) {
            let cause = cause.to_string();
            if !text.contains(&cause) {
                text.push_str(&format!("\n  caused by: {cause}"));
            }
        }
        text
    }
}

impl From<mountsweep::model::ModelError> for Failure {
    fn from(e: mountsweep::model::ModelError) -> Self {
        Failure::BadInput(e.into())
    }
}

/// A folder for pictures: made when missing; bad input when it is a file.
pub fn plot_folder(dir: &std::path::Path) -> Result<(), Failure> {
    if dir.exists() && !dir.is_dir() {
        return Err(Failure::BadInput(anyhow::anyhow!(
            "--plot {}: not a folder",
            dir.display()
        )));
    }
    std::fs::create_dir_all(dir)
        .map_err(|e| Failure::Failed(anyhow::anyhow!("cannot make folder {}: {e}", dir.display())))
}

pub fn run(cli: Cli) -> Result<(), Failure> {
    match cli.command {
        Command::Simulate(args) => simulate::run(args),
        Command::Analyze(args) => analyze::run(args),
        Command::Orders(args) => orders::run(args),
        Command::Plan(args) => sweep::plan(args),
        Command::Run(args) => sweep::run(args),
        Command::Rank(args) => rank::run(args),
        Command::Sensitivity(args) => sensitivity::run(args),
        Command::Optimize(args) => optimize::run(args),
        Command::Merge(args) => cluster::merge(args),
        Command::Slurm(args) => cluster::slurm(args),
        Command::Show(args) => show::run(args),
        Command::Characterize(args) => characterize::run(args),
    }
}
