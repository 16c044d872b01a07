//! One batch of a sweep's jobs on one pool thread: the designs' checked models, kept from
//! batch to batch, the jobs side by side in SIMD lanes, and a row for every job whatever
//! happened to it (an invalid model or a panic is an `error` row).

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::time::Instant;

use super::clock::OwnTime;

use crate::job::{self, JobOptions, Workspace};
use crate::model::Model;
use crate::sweep::plan::{JobSpec, Plan};
use crate::sweep::row::JobRow;

/// What a pool thread keeps from batch to batch: its spectral estimators, and the checked
/// models of the designs it ran last — a sweep's batches follow one another through the
/// replicates of the same designs, so its next batch mostly needs the same ones.
#[derive(Debug, Default)]
pub struct Worker {
    workspace: Workspace,
    models: Vec<(String, Result<Model, String>)>,
}

impl Worker {
    /// Checked models kept: those of two batches.
    const MODELS: usize = 16;
}

/// The rows of a batch of jobs, and the CPU time of their physics.
#[derive(Debug)]
pub struct Batch {
    /// A row per job, in the order the jobs were given.
    pub rows: Vec<JobRow>,
    /// The batch's thread's CPU time in the jobs' integration, observers and results (s;
    /// None where the thread's clock cannot be read).
    pub physics_cpu_s: Option<f64>,
}

/// Runs jobs of the plan together ([`job::run_jobs`]: jobs of one shape side by side in SIMD
/// lanes), each design's model checked once while the worker keeps it; an invalid model
/// becomes an `error` row, and a panic makes every job of the batch that panicked an `error`
/// row. Rows in the order of `specs`.
pub fn run_jobs(plan: &Plan, specs: &[JobSpec], worker: &mut Worker) -> Batch {
    let started = Instant::now();
    // Least recently used first: a design of this batch is moved to the end, or added there.
    for spec in specs {
        let entry = match worker.models.iter().position(|(d, _)| *d == spec.design_id) {
            Some(i) => worker.models.remove(i),
            None => (
                spec.design_id.clone(),
                plan.model(spec).map_err(|e| e.to_string()),
            ),
        };
        worker.models.push(entry);
    }
    let surplus = worker
        .models
        .len()
        .saturating_sub(Worker::MODELS.max(specs.len()));
    worker.models.drain(..surplus);
    let Worker { workspace, models } = worker;
    let model_of = |spec: &JobSpec| {
        &models
            .iter()
            .find(|(d, _)| *d == spec.design_id)
            .expect("a model per design")
            .1
    };
    let runnable: Vec<(&Model, u64)> = specs
        .iter()
        .filter_map(|spec| model_of(spec).as_ref().ok().map(|m| (m, spec.seed)))
        .collect();
    let physics = OwnTime::start();
    let outcome = catch_unwind(AssertUnwindSafe(|| {
        job::run_jobs(&runnable, JobOptions::default(), workspace)
    }));
    let physics_cpu_s = physics.cpu_s();
    let elapsed = started.elapsed().as_secs_f64() / specs.len().max(1) as f64;
    let mut results = match outcome {
        Ok(results) => results.into_iter().map(Ok).collect::<Vec<_>>(),
        Err(panic) => {
            // The workspace may hold an estimator the panic left half-updated.
            *workspace = Workspace::default();
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".to_string());
            vec![Err(format!("the job panicked: {what}")); runnable.len()]
        }
    }
    .into_iter();
    let rows = specs
        .iter()
        .map(|spec| match model_of(spec) {
            Err(e) => JobRow::from_error(spec, e.clone(), 0.0),
            Ok(_) => match results.next().expect("a result per runnable job") {
                Ok(result) => JobRow::from_result(spec, &result),
                Err(e) => JobRow::from_error(spec, e, elapsed),
            },
        })
        .collect();
    Batch {
        rows,
        physics_cpu_s,
    }
}
