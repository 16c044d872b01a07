//! The executor: runs a plan's pending jobs on a rayon pool of an explicit size, progress
//! reported to the caller for the whole sweep, each finished job written to a part file as
//! soon as it arrives, and the consolidated table at the end.
//!
//! A run goes through four phases, one file each: the job keys, a design met twice run once
//! ([`keys`]); what the output already holds ([`resume`]); the pending jobs fanned out over
//! the pool and their rows written to parts as they finish ([`writer`]); and the table
//! ([`consolidate`]).
//!
//! Parallelism is over batches of jobs, never inside one: each thread advances up to one SIMD
//! width of jobs side by side ([`crate::job::run_batch`]), whose numbers are the single job's
//! bit for bit. Results are collected by plan index, so every column but `elapsed_s` is the
//! same whatever the thread count and batch width. A job's `elapsed_s` is its batch's wall time
//! divided by the batch's jobs.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use super::plan::{JobSpec, Plan};
use super::row::JobRow;
use super::store::{self, StoreError, TableMeta};
use crate::simd::Simd;

mod clock;
mod consolidate;
mod jobs;
mod keys;
mod resume;
mod writer;

pub use jobs::{Batch, Worker, run_jobs};

/// The longest a finished job waits for others to share its part file.
pub const PART_INTERVAL: Duration = Duration::from_millis(250);

/// The most worker threads a run takes (`--threads`): beyond, a pool spends its time spawning
/// threads, not running jobs.
pub const MAX_THREADS: usize = 1024;

/// Jobs per batch for `jobs` jobs on `threads` threads: as many side by side as the CPU has
/// lanes, but no fewer batches than threads.
pub fn batch_size(jobs: usize, threads: usize) -> usize {
    jobs.div_ceil(threads.max(1)).clamp(1, Simd::best().lanes())
}

/// How far a run is: what [`RunOptions::progress`] is told as its jobs finish.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Progress {
    /// Jobs this run runs: those of its share not already in the output.
    pub total: u64,
    /// Jobs finished and written to a part so far.
    pub done: u64,
    /// Of those, the jobs that failed (status other than ok).
    pub failed: u64,
    /// Whether this is the last report: the run's jobs are over (every one ran, or the run
    /// stopped), and only the table is left to write.
    pub last: bool,
}

/// A receiver of [`Progress`] reports, called on the thread that called [`run`]: once before
/// the first job (none done), after each part is written, about every second while no job
/// finishes, and once last.
pub type ProgressFn = Arc<dyn Fn(Progress) + Send + Sync>;

/// How to run a sweep. [`RunOptions::new`] gives the defaults; the fields say them too.
#[derive(Clone)]
pub struct RunOptions {
    /// The consolidated table; parts go beside it.
    pub out: PathBuf,
    /// Worker threads, at least 1 (default: the cores available).
    pub threads: usize,
    /// Ignore and remove what the output already holds (default: false, resume).
    pub fresh: bool,
    /// Stop once this many jobs of this run have failed (status other than ok; default: none).
    pub max_fails: Option<u64>,
    /// Run only the plan indices i with i mod N = K: `(K, N)` (default: all).
    pub shard: Option<(u64, u64)>,
    /// Set by a signal handler (SIGTERM: preemption, a time limit): finish the jobs in flight,
    /// write them, and stop (default: none).
    pub interrupt: Option<Arc<AtomicBool>>,
    /// Told how far the run is (default: none; the library draws nothing itself).
    pub progress: Option<ProgressFn>,
}

impl std::fmt::Debug for RunOptions {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RunOptions")
            .field("out", &self.out)
            .field("threads", &self.threads)
            .field("fresh", &self.fresh)
            .field("max_fails", &self.max_fails)
            .field("shard", &self.shard)
            .field("interrupt", &self.interrupt)
            .field("progress", &self.progress.as_ref().map(|_| "a callback"))
            .finish()
    }
}

impl RunOptions {
    /// A run into `out` with the defaults: on every core available, resuming what `out`
    /// holds, the whole plan, no failure limit, no interrupt flag and no progress reports.
    pub fn new(out: impl Into<PathBuf>) -> Self {
        Self {
            out: out.into(),
            threads: std::thread::available_parallelism().map_or(1, |n| n.get()),
            fresh: false,
            max_fails: None,
            shard: None,
            interrupt: None,
            progress: None,
        }
    }

    /// On `threads` worker threads (at least 1).
    pub fn threads(mut self, threads: usize) -> Self {
        self.threads = threads;
        self
    }

    /// Removing what the output holds first (`true`) or resuming it (`false`).
    pub fn fresh(mut self, fresh: bool) -> Self {
        self.fresh = fresh;
        self
    }

    /// Stopping once `max_fails` jobs of the run have failed (None: never).
    pub fn max_fails(mut self, max_fails: Option<u64>) -> Self {
        self.max_fails = max_fails;
        self
    }

    /// Only shard `(K, N)` of the plan (None: all of it).
    pub fn shard(mut self, shard: Option<(u64, u64)>) -> Self {
        self.shard = shard;
        self
    }

    /// Finishing the jobs in flight and stopping once `flag` is set.
    pub fn interrupt(mut self, flag: Arc<AtomicBool>) -> Self {
        self.interrupt = Some(flag);
        self
    }

    /// Telling `report` how far the run is.
    pub fn progress(mut self, report: impl Fn(Progress) + Send + Sync + 'static) -> Self {
        self.progress = Some(Arc::new(report));
        self
    }

    /// Whether the interrupt flag is set.
    fn interrupted(&self) -> bool {
        self.interrupt
            .as_ref()
            .is_some_and(|f| f.load(Ordering::Relaxed))
    }

    /// Passes a report to the progress receiver, if there is one.
    fn report(&self, progress: Progress) {
        if let Some(report) = &self.progress {
            report(progress);
        }
    }
}

/// What a run did.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct RunSummary {
    pub out: PathBuf,
    /// Jobs of the plan this run is responsible for (its shard's, or all).
    pub jobs: u64,
    /// Jobs run now.
    pub ran: u64,
    /// Jobs already in the output (resumed).
    pub skipped: u64,
    /// Jobs of this run that failed (diverged or error).
    pub failed: u64,
    /// Failed jobs in the whole table.
    pub failed_total: u64,
    pub wall_s: f64,
    /// The CPU time of the jobs' physics (s): each batch's integration, observers and results
    /// by its thread's CPU clock (where the platform gives none, other than Linux with glibc:
    /// the sum of the jobs' own wall times).
    pub compute_s: f64,
    /// The CPU time of everything else the run did (s): the process's CPU time over the run
    /// less [`compute_s`](Self::compute_s) — the job keys, the models, the rows, the parts,
    /// reading what the output holds, the table, the threads' waits — so that the two add up
    /// to the process's CPU time. Without the CPU clocks: the wall time of the keys, the
    /// resume and the table, and the parts' writing.
    pub engine_s: f64,
    /// Rows reused from results of an earlier plan of the same model.
    pub reused_from_other_plans: usize,
    /// Rows kept from a table written before some result columns existed, and those columns
    /// (left empty in these rows).
    pub older_rows: usize,
    pub absent_columns: Vec<&'static str>,
    /// Whether the run ended before every job ran (the parts are kept for a resume).
    pub stopped_early: bool,
    /// Whether `--max-fails` was reached.
    pub too_many_failures: bool,
    /// Whether a signal stopped the run.
    pub interrupted: bool,
}

/// How a run ended, as its summary tells: whether the table is complete, and if not why.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Ending {
    /// Every job of the run is in the table.
    Done,
    /// A signal stopped the run before its last job; the finished jobs are kept in the parts.
    Interrupted,
    /// `--max-fails` was reached: after every job ran (the table is written), or before (the
    /// finished jobs are kept in the parts).
    TooManyFailures { every_job_ran: bool },
    /// The run ended with jobs not run, neither by a signal nor by `--max-fails`; the
    /// finished jobs are kept in the parts.
    StoppedEarly,
}

impl RunSummary {
    /// How the run ended. A signal that arrives after the last job does not stop the run: the
    /// table is complete ([`RunSummary::signal_after_last_job`] says so).
    pub fn ending(&self) -> Ending {
        if self.interrupted && self.stopped_early {
            Ending::Interrupted
        } else if self.too_many_failures {
            Ending::TooManyFailures {
                every_job_ran: !self.stopped_early,
            }
        } else if self.stopped_early {
            Ending::StoppedEarly
        } else {
            Ending::Done
        }
    }

    /// Whether a signal arrived once every job had run, too late to stop any.
    pub fn signal_after_last_job(&self) -> bool {
        self.interrupted && !self.stopped_early
    }
}

/// Why a run could not finish (exit status 1), or found foreign results (exit status 2).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RunError {
    #[error(transparent)]
    Store(#[from] StoreError),
    #[error("cannot build a pool of {threads} threads: {message}")]
    Pool { threads: usize, message: String },
}

impl RunError {
    /// Whether the error is the user's input (exit status 2) rather than a failed run.
    pub fn is_bad_input(&self) -> bool {
        matches!(self, RunError::Store(e) if e.is_bad_input())
    }
}

/// The table place (plan index) of a source's job `id`.
fn index_of(source: &Source<'_>, id: u64) -> u64 {
    match source.listed {
        Some(l) => l[id as usize].index,
        None => source.k + id * source.n,
    }
}

/// The jobs a run is responsible for: its shard of the plan's, or a list made elsewhere (a
/// search's designs), each with its place in the table.
struct Source<'a> {
    plan: &'a Plan,
    listed: Option<&'a [JobSpec]>,
    /// Shard K of N: the plan indices i with i mod N = K.
    k: u64,
    n: u64,
}

impl Source<'_> {
    fn count(&self) -> u64 {
        match self.listed {
            Some(l) => l.len() as u64,
            None => self.plan.jobs().saturating_sub(self.k).div_ceil(self.n),
        }
    }

    /// The `id`-th job (0 ≤ id < count).
    fn spec(&self, id: u64) -> JobSpec {
        match self.listed {
            Some(l) => l[id as usize].clone(),
            None => self.plan.job(self.k + id * self.n),
        }
    }
}

/// A pool of `threads` threads for the run's parallel work.
fn thread_pool(threads: usize) -> Result<rayon::ThreadPool, RunError> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| RunError::Pool {
            threads,
            message: e.to_string(),
        })
}

/// Runs every job of `plan` not already in `options.out`, and writes the consolidated table.
pub fn run(plan: &Plan, options: &RunOptions) -> Result<RunSummary, RunError> {
    let (k, n) = options.shard.unwrap_or((0, 1));
    execute(
        &Source {
            plan,
            listed: None,
            k,
            n,
        },
        options,
    )
}

/// Runs the jobs `specs` of `plan` (designs no enumeration of the plan makes, like a search's)
/// not already in `options.out`, and writes the consolidated table of them. Each spec's
/// `index` is its place in the table.
pub fn run_specs(
    plan: &Plan,
    specs: &[JobSpec],
    options: &RunOptions,
) -> Result<RunSummary, RunError> {
    execute(
        &Source {
            plan,
            listed: Some(specs),
            k: 0,
            n: 1,
        },
        options,
    )
}

/// A run in its four phases: keys, resume, the jobs, the table.
fn execute(source: &Source<'_>, options: &RunOptions) -> Result<RunSummary, RunError> {
    let plan = source.plan;
    let started = Instant::now();
    let cpu_at_start = clock::process_cpu_s();
    let out = &options.out;
    let mut meta = TableMeta::of(plan, &format!("{}/{}", source.k, source.n));
    if source.listed.is_some() {
        meta.jobs = source.count();
    }
    let param_keys = plan.param_keys();

    let t = Instant::now();
    // One process writes an output at a time; what killed writers left is theirs no longer.
    let lock = store::lock_output(out)?;
    if lock.writable {
        store::remove_stale_temporaries_of(out);
    }
    // Round robin over the plan, so slow designs spread over the shards.
    let share = source.count();
    let keys = keys::job_keys(source, options.threads)?;
    let resume::Resumed {
        existing,
        pending,
        current,
    } = resume::resume(source, options, &lock, &keys, &meta)?;
    let mut engine_s = t.elapsed().as_secs_f64();

    let skipped = existing.rows.len() as u64;
    let mut rows: Vec<JobRow> = existing.rows.into_values().collect();
    let mut written_parts = existing.parts;
    let ran = if pending.is_empty() {
        writer::Ran::default()
    } else {
        let ran = writer::run_pending(
            source,
            options,
            pending,
            &meta,
            &param_keys,
            &mut rows,
            &mut written_parts,
        )?;
        engine_s += ran.engine_s;
        ran
    };

    let too_many_failures = options.max_fails.is_some_and(|m| ran.failed >= m);
    let stopped_early = (rows.len() + keys.copies.len()) < share as usize;
    if !stopped_early && !current {
        engine_s += consolidate::consolidate(
            source,
            &mut rows,
            &keys.copies,
            out,
            &param_keys,
            &meta,
            &written_parts,
        )?;
    }
    drop(lock);
    let (compute_s, engine_s) = match (cpu_at_start, clock::process_cpu_s(), ran.physics_cpu_s) {
        (Some(start), Some(end), Some(physics)) => (physics, (end - start - physics).max(0.0)),
        _ => (ran.compute_s, engine_s),
    };
    Ok(RunSummary {
        out: out.clone(),
        jobs: share,
        ran: ran.ran,
        skipped,
        failed: ran.failed,
        failed_total: rows.iter().filter(|r| r.failed()).count() as u64,
        wall_s: started.elapsed().as_secs_f64(),
        compute_s,
        engine_s,
        reused_from_other_plans: existing.reused_from_other_plans,
        older_rows: existing.older_rows,
        absent_columns: existing.absent_columns,
        stopped_early,
        too_many_failures,
        interrupted: options.interrupted(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn summary(interrupted: bool, stopped_early: bool, too_many_failures: bool) -> RunSummary {
        RunSummary {
            out: PathBuf::from("results/late.parquet"),
            jobs: 2,
            ran: if stopped_early { 1 } else { 2 },
            skipped: 0,
            failed: 0,
            failed_total: 0,
            wall_s: 0.1,
            compute_s: 0.1,
            engine_s: 0.01,
            reused_from_other_plans: 0,
            older_rows: 0,
            absent_columns: Vec::new(),
            stopped_early,
            too_many_failures,
            interrupted,
        }
    }

    /// A signal after the last job (the run's side: tests/sweep.rs) leaves a complete table;
    /// one before it stops the run, whatever else happened.
    #[test]
    fn a_signal_after_the_last_job_is_success() {
        let late = summary(true, false, false);
        assert_eq!(late.ending(), Ending::Done);
        assert!(late.signal_after_last_job());
        assert_eq!(summary(true, true, false).ending(), Ending::Interrupted);
        assert_eq!(summary(true, true, true).ending(), Ending::Interrupted);
        assert!(!summary(true, true, false).signal_after_last_job());
    }

    /// `--max-fails` says whether the table was written; a short run without a reason is
    /// stopped early; a full one is done.
    #[test]
    fn each_ending_from_its_flags() {
        let every = Ending::TooManyFailures {
            every_job_ran: true,
        };
        let some = Ending::TooManyFailures {
            every_job_ran: false,
        };
        assert_eq!(summary(false, false, true).ending(), every);
        assert_eq!(summary(false, true, true).ending(), some);
        assert_eq!(summary(true, false, true).ending(), every);
        assert_eq!(summary(false, true, false).ending(), Ending::StoppedEarly);
        assert_eq!(summary(false, false, false).ending(), Ending::Done);
    }
}
