//! A run's third phase: the pending jobs fanned out in batches over a pool of the run's
//! threads, and their rows written to part files on the calling thread as they arrive, so
//! that a finished job is on disk within [`PART_INTERVAL`] (plus the write) whatever ends the
//! run after it.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Mutex, mpsc};
use std::time::{Duration, Instant};

use rayon::prelude::*;

use super::clock::OwnTime;
use super::jobs::{Batch, Worker, run_jobs};
use super::{MAX_THREADS, PART_INTERVAL, Progress, RunError, RunOptions, Source, index_of};
use super::{batch_size, thread_pool};
use crate::sweep::file::SeedScope;
use crate::sweep::plan::JobSpec;
use crate::sweep::row::JobRow;
use crate::sweep::store::{self, StoreError, TableMeta};

/// What the jobs of a run did.
#[derive(Debug)]
pub(super) struct Ran {
    /// Jobs run and written.
    pub(super) ran: u64,
    /// Of them, those that failed.
    pub(super) failed: u64,
    /// Sum of their own wall times (s).
    pub(super) compute_s: f64,
    /// The CPU time of their physics, every batch's by its thread's clock (s; None where
    /// a thread's clock cannot be read).
    pub(super) physics_cpu_s: Option<f64>,
    /// The writing thread's own time for the parts (s).
    pub(super) engine_s: f64,
}

impl Default for Ran {
    fn default() -> Self {
        Ran {
            ran: 0,
            failed: 0,
            compute_s: 0.0,
            physics_cpu_s: Some(0.0),
            engine_s: 0.0,
        }
    }
}

impl Ran {
    /// Counts the jobs of `rows`, just written.
    fn count(&mut self, rows: &[JobRow]) {
        for row in rows {
            self.ran += 1;
            self.compute_s += row.elapsed_s;
            if row.failed() {
                self.failed += 1;
            }
        }
    }
}

/// Runs the `pending` jobs of the source, adds their rows to `rows` and the parts written to
/// `written_parts`, and reports progress to the options' receiver.
pub(super) fn run_pending(
    source: &Source<'_>,
    options: &RunOptions,
    mut pending: Vec<u64>,
    meta: &TableMeta,
    param_keys: &[String],
    rows: &mut Vec<JobRow>,
    written_parts: &mut Vec<PathBuf>,
) -> Result<Ran, RunError> {
    let parts = store::parts_dir(&options.out);
    std::fs::create_dir_all(&parts).map_err(|source| StoreError::Io {
        path: parts.clone(),
        source,
    })?;
    // No more threads than jobs: the others would only be spawned and wait.
    let threads = options.threads.clamp(1, MAX_THREADS).min(pending.len());
    let pool = thread_pool(threads)?;
    let total = pending.len() as u64;
    let mut ran = Ran::default();
    let report = |ran: &Ran, last: bool| {
        options.report(Progress {
            total,
            done: ran.ran,
            failed: ran.failed,
            last,
        })
    };
    report(&ran, false);
    let batch = batch_size(pending.len(), threads);
    if source.plan.file.seed_scope == SeedScope::Common {
        batch_by_replicate(source, &mut pending, batch);
    }
    let (tx, rx) = mpsc::channel::<Batch>();
    let stop = AtomicBool::new(false);
    let mut writer = PartWriter {
        dir: parts,
        run_id: run_id(),
        seq: 0,
        meta,
        param_keys,
    };
    let result: Result<(), RunError> = std::thread::scope(|scope| {
        let (stop, pending) = (&stop, &pending);
        scope.spawn(move || {
            pool.install(|| fan_out(source, options, pending, batch, threads, tx, stop));
        });
        let mut last_part = Instant::now() - PART_INTERVAL;
        loop {
            let first = match rx.recv_timeout(Duration::from_secs(1)) {
                Ok(batch) => batch,
                Err(mpsc::RecvTimeoutError::Timeout) => {
                    if options.interrupted() {
                        stop.store(true, Ordering::Relaxed);
                    }
                    report(&ran, false);
                    continue;
                }
                Err(mpsc::RecvTimeoutError::Disconnected) => break,
            };
            let (batch, physics_cpu_s) = gather(&rx, first, last_part + PART_INTERVAL);
            ran.physics_cpu_s = ran.physics_cpu_s.zip(physics_cpu_s).map(|(a, b)| a + b);
            let t = OwnTime::start();
            match writer.write(&batch) {
                Ok(part) => written_parts.push(part),
                Err(e) => {
                    stop.store(true, Ordering::Relaxed);
                    return Err(e.into());
                }
            }
            last_part = Instant::now();
            ran.engine_s += t.elapsed_s();
            ran.count(&batch);
            rows.extend(batch);
            if options.max_fails.is_some_and(|m| ran.failed >= m) {
                stop.store(true, Ordering::Relaxed);
            }
            report(&ran, false);
        }
        Ok(())
    });
    report(&ran, true);
    result?;
    Ok(ran)
}

/// Orders the `pending` jobs of a plan with common seeds replicate by replicate within groups
/// of `batch` designs. Replicate r of every design is driven by the same excitation: a batch
/// of one replicate of `batch` designs transforms and sums the inputs once for all its jobs
/// (`spectral::welch::Common`). The groups of designs stay together, replicate after
/// replicate, so that a thread's next batch is mostly the same designs.
fn batch_by_replicate(source: &Source<'_>, pending: &mut [u64], batch: usize) {
    let r = u64::from(source.plan.replicates());
    pending.sort_by_key(|&id| {
        let index = index_of(source, id);
        let (design, replicate) = (index / r, index % r);
        (design / batch as u64, replicate, design)
    });
}

/// Runs the `pending` jobs in batches of `batch` on the current pool (of `threads` threads),
/// each batch's rows sent on `tx`; no new batch starts once `stop` or the interrupt flag is
/// set.
fn fan_out(
    source: &Source<'_>,
    options: &RunOptions,
    pending: &[u64],
    batch: usize,
    threads: usize,
    tx: mpsc::Sender<Batch>,
    stop: &AtomicBool,
) {
    // One worker per pool thread, kept for the whole run: each thread's estimators serve all
    // its batches (rayon's `for_each_init` would make one per split).
    let workers: Vec<Mutex<Worker>> = (0..threads)
        .map(|_| Mutex::new(Worker::default()))
        .collect();
    let failures = AtomicU64::new(0);
    pending.par_chunks(batch).for_each_with(tx, |tx, indices| {
        if stop.load(Ordering::Relaxed) || options.interrupted() {
            return;
        }
        let specs: Vec<JobSpec> = indices.iter().map(|&i| source.spec(i)).collect();
        let thread = rayon::current_thread_index().expect("on the pool");
        let mut worker = workers[thread].lock().unwrap_or_else(|e| e.into_inner());
        let batch = run_jobs(source.plan, &specs, &mut worker);
        let failed = batch.rows.iter().filter(|r| r.failed()).count() as u64;
        if failed > 0 {
            let n = failures.fetch_add(failed, Ordering::Relaxed) + failed;
            if options.max_fails.is_some_and(|m| n >= m) {
                stop.store(true, Ordering::Relaxed);
            }
        }
        // The receiver only goes away on a write error, which ends the run.
        let _ = tx.send(batch);
    });
}

/// The rows of `first` and of the batches that arrive until `wait_until`, and of those already
/// waiting, with their physics' CPU time (None if a batch's was not read): rows that arrive
/// within [`PART_INTERVAL`] of the previous part join this one, so short jobs on many threads
/// do not cost one file each.
fn gather(
    rx: &mpsc::Receiver<Batch>,
    first: Batch,
    wait_until: Instant,
) -> (Vec<JobRow>, Option<f64>) {
    let mut physics_cpu_s = first.physics_cpu_s;
    let mut rows = first.rows;
    let mut add = |batch: Batch| {
        physics_cpu_s = physics_cpu_s.zip(batch.physics_cpu_s).map(|(a, b)| a + b);
        rows.extend(batch.rows);
    };
    while let Some(left) = wait_until.checked_duration_since(Instant::now()) {
        match rx.recv_timeout(left) {
            Ok(batch) => add(batch),
            Err(_) => break,
        }
    }
    for batch in rx.try_iter() {
        add(batch);
    }
    (rows, physics_cpu_s)
}

/// The name of a run's parts: the time and the process, so that runs never share one.
fn run_id() -> String {
    format!(
        "{}-{}",
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos()),
        std::process::id()
    )
}

/// Writes a run's parts, numbered in order.
struct PartWriter<'a> {
    dir: PathBuf,
    run_id: String,
    seq: u64,
    meta: &'a TableMeta,
    param_keys: &'a [String],
}

impl PartWriter<'_> {
    /// Writes `rows` as the next part and returns its path.
    fn write(&mut self, rows: &[JobRow]) -> Result<PathBuf, StoreError> {
        let part = self
            .dir
            .join(format!("part-{}-{:06}.parquet", self.run_id, self.seq));
        self.seq += 1;
        store::write_table(&part, rows, self.param_keys, self.meta, store::Kind::Part)?;
        Ok(part)
    }
}
