//! Running jobs: checked models and seeds in, results out — the one way every command runs
//! the physics.
//!
//! [`run_batch`] takes jobs of one [`Shape`] and advances them side by side, one per SIMD lane,
//! on the widest instruction set the CPU has ([`Simd`], chosen at run time: the same generic
//! step of [`crate::step`] compiled with AVX-512, AVX2 or the build's baseline); a batch
//! of one job, or one that keeps a trace or curves, runs on the scalar path. Lane i's numbers
//! equal job i run alone bit for bit, on every path. [`run_jobs`] groups jobs of any shapes
//! into such batches, and [`simulate`] is a batch of one.
//!
//! A [`Workspace`] holds what a thread keeps between batches (the spectral estimators, whose
//! FFT plans and buffers would otherwise be made for every job, and the scratch their flushes
//! share); it is passed in explicitly, one per thread (rayon's `for_each_init`), and never
//! changes a job's numbers.

pub mod assemble;
mod observers;
mod orders;
mod result;
pub(crate) mod stats;
pub mod trace;

use std::time::Instant;

use observers::Observers;
pub use orders::orders;
pub use result::{EnergyAudit, HotMounts, JobResult, TruckAudit, TruckModes};

pub use crate::job::stats::{Curves, FluxStats, MotionStats, SnubStats};
pub use crate::job::trace::{TRACE_COLUMNS, Trace};
use crate::model::Model;
use crate::physics::eom::Dynamics;
use crate::physics::excitation::{Frame, FrameMotion, FrameShape};
use crate::physics::modal::Modes;
use crate::physics::random::{LaneStreams, RandomStream};
use crate::physics::thermal::Heating;
use crate::physics::vehicle::{Chassis, Vehicle};
pub use crate::simd::Simd;
use crate::simd::{Lanes, Real, dispatch};
use crate::spectral::{HeatCoherence, Scratch};
pub use crate::step::{Divergence, HeatLedger, INPUTS, Status};
use crate::step::{Outcome, Run};

/// What a job is asked to record besides its result.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct JobOptions {
    /// Keep every K-th sample of the time series (`--trace-every`), or none.
    pub trace_every: Option<u64>,
    /// Keep thinned curves and the coherence spectra for pictures (`--plot`).
    pub curves: bool,
}

impl JobOptions {
    /// Whether the options ask for per-sample records, which only the scalar path keeps.
    fn records(&self) -> bool {
        self.trace_every.is_some() || self.curves
    }
}

/// What a thread keeps between batches: spectral estimators of earlier jobs, each reset before
/// reuse, so a job's numbers do not depend on what ran before it, and the scratch their
/// flushes transform segments in.
#[derive(Debug, Default)]
pub struct Workspace {
    estimators: Vec<HeatCoherence>,
    scratch: Scratch,
}

impl Workspace {
    /// At most one batch's worth of estimators is kept.
    const KEPT: usize = 8;

    /// A spectral estimator for a job of `model`, reused when one fits.
    fn estimator(&mut self, model: &Model) -> Option<HeatCoherence> {
        model
            .nperseg
            .map(|n| HeatCoherence::reuse(self.estimators.pop(), n, model.dt_s, model.band_hz))
    }

    fn keep(&mut self, estimators: impl IntoIterator<Item = HeatCoherence>, scratch: Scratch) {
        self.scratch = scratch;
        for c in estimators {
            if self.estimators.len() < Self::KEPT {
                self.estimators.push(c);
            }
        }
    }
}

/// What jobs must share to be advanced side by side: the step, the number of steps, the
/// frame's shape, and whether the engine, the torque, the heat capacities, the temperature
/// coupling, each mount's rotation and stops, and the static position are there (and the
/// firing torque's harmonics) — the branches of the step loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Shape {
    dt_bits: u64,
    steps: u64,
    frame: FrameShape,
    engine: bool,
    torque: bool,
    /// The firing torque's number of harmonics, when it acts.
    firing: Option<usize>,
    heating: bool,
    coupling: bool,
    /// Which mounts are inclined: an unrotated mount runs without any rotation arithmetic.
    oriented: [bool; 4],
    /// Which axes of which mounts have stops: an axis without runs without any stop
    /// arithmetic.
    stops: [[bool; 3]; 4],
    /// Whether the mounts are preloaded about a static position, and whether it holds the
    /// mean torque.
    statics: bool,
    held_torque: bool,
}

impl Shape {
    pub fn of(model: &Model) -> Self {
        Self {
            dt_bits: model.dt_s.to_bits(),
            steps: model.steps,
            frame: model.frame.shape(),
            engine: model.engine.is_some(),
            torque: model.torque.is_some(),
            firing: model.firing.as_ref().map(|f| f.harmonics.len()),
            heating: assemble::heating(model).is_some(),
            coupling: assemble::coupling(model).is_some(),
            oriented: model.mounts.map(|m| m.rotation.is_some()),
            stops: model.mounts.map(|m| m.stops.map(|s| s.is_some())),
            statics: model.statics.is_some(),
            held_torque: model.held_torque_nm.is_some(),
        }
    }
}

/// Runs one job of `model` with the random stream seeded by `seed`, on the scalar path.
pub fn simulate(model: &Model, seed: u64, options: JobOptions) -> JobResult {
    run_batch_on(None, &[(model, seed)], options, &mut Workspace::default()).remove(0)
}

/// [`simulate`], its trace (with [`JobOptions::trace_every`]) written to `stream` in row
/// groups as the job runs rather than held in memory.
pub fn simulate_traced(
    model: &Model,
    seed: u64,
    options: JobOptions,
    stream: crate::job::trace::Stream,
) -> JobResult {
    let job = [(model, seed)];
    let mut workspace = Workspace::default();
    batch::<f64>(&job, options, Some(stream), &mut workspace, run_scalar).remove(0)
}

/// Runs `jobs` (model, seed) of any shapes: those of one [`Shape`] together in batches
/// ([`run_batch`]); results in the order of `jobs`.
pub fn run_jobs(
    jobs: &[(&Model, u64)],
    options: JobOptions,
    workspace: &mut Workspace,
) -> Vec<JobResult> {
    let mut groups: Vec<(Shape, Vec<usize>)> = Vec::new();
    for (i, (m, _)) in jobs.iter().enumerate() {
        let shape = Shape::of(m);
        match groups.iter_mut().find(|(s, _)| *s == shape) {
            Some((_, members)) => members.push(i),
            None => groups.push((shape, vec![i])),
        }
    }
    let mut results: Vec<Option<JobResult>> = (0..jobs.len()).map(|_| None).collect();
    for (_, members) in groups {
        let group: Vec<(&Model, u64)> = members.iter().map(|&i| jobs[i]).collect();
        for (i, r) in members
            .into_iter()
            .zip(run_batch(&group, options, workspace))
        {
            results[i] = Some(r);
        }
    }
    results
        .into_iter()
        .map(|r| r.expect("every job ran"))
        .collect()
}

/// Runs jobs of one [`Shape`] side by side on the narrowest SIMD path that holds them all, or
/// in batches of the widest; one job, or options that keep records, on the scalar path.
/// Results in the order of `jobs`.
///
/// # Panics
/// If the jobs do not share one [`Shape`].
pub fn run_batch(
    jobs: &[(&Model, u64)],
    options: JobOptions,
    workspace: &mut Workspace,
) -> Vec<JobResult> {
    let path = (jobs.len() > 1 && !options.records()).then(|| Simd::for_jobs(jobs.len()));
    run_batch_on(path, jobs, options, workspace)
}

/// [`run_batch`] on a given path: `None` is the scalar path, one job at a time; a SIMD path
/// runs batches of its width (the tests run every path the CPU has).
///
/// # Panics
/// If the CPU lacks `path`'s instructions, the jobs do not share one [`Shape`], or a SIMD path
/// is asked to keep records.
pub fn run_batch_on(
    path: Option<Simd>,
    jobs: &[(&Model, u64)],
    options: JobOptions,
    workspace: &mut Workspace,
) -> Vec<JobResult> {
    if let Some((first, _)) = jobs.first() {
        let shape = Shape::of(first);
        assert!(
            jobs.iter().all(|(m, _)| Shape::of(m) == shape),
            "a batch's jobs share their shape"
        );
    }
    let Some(simd) = path else {
        return jobs
            .iter()
            .flat_map(|job| {
                batch::<f64>(
                    std::slice::from_ref(job),
                    options,
                    None,
                    workspace,
                    run_scalar,
                )
            })
            .collect();
    };
    assert!(!options.records(), "records are kept on the scalar path");
    assert!(
        Simd::available().contains(&simd),
        "this CPU cannot run the {} path",
        simd.name()
    );
    let mut results = Vec::with_capacity(jobs.len());
    for chunk in jobs.chunks(simd.lanes()) {
        results.extend(match simd {
            Simd::Avx512 => batch(chunk, options, None, workspace, run_avx512),
            Simd::Avx2 => batch(chunk, options, None, workspace, run_avx2),
            Simd::Portable => batch(chunk, options, None, workspace, run_portable),
        });
    }
    results
}

/// The scalar job, with fused multiply-adds as one instruction where the CPU has them (the
/// same numbers either way: [`Real::mul_add`]).
/// The engine speed of `model` over its run, for the trace: its inertial force's crank, else
/// its firing torque's; None with neither.
fn engine_speed(model: &Model) -> Option<trace::EngineSpeed> {
    match (model.engine(), model.firing()) {
        (Some(e), _) => Some(trace::EngineSpeed::of_crank(e.crank_rad_s, e.accel_rad_s2)),
        (None, Some(f)) => Some(trace::EngineSpeed::of_crank(f.crank_rad_s, f.accel_rad_s2)),
        (None, None) => None,
    }
}

fn run_scalar(run: Run<f64>, obs: &mut Observers<f64>) -> Vec<Outcome> {
    dispatch!(fma: Run::integrate,
        (run: Run<f64>, obs: &mut Observers<f64>) -> Vec<Outcome>)
}

/// Eight lanes in 512-bit registers (the caller checked that the CPU has them).
fn run_avx512(run: Run<Lanes<8>>, obs: &mut Observers<Lanes<8>>) -> Vec<Outcome> {
    dispatch!(avx512: Run::integrate,
        (run: Run<Lanes<8>>, obs: &mut Observers<Lanes<8>>) -> Vec<Outcome>)
}

/// Four lanes in 256-bit registers (the caller checked that the CPU has them).
fn run_avx2(run: Run<Lanes<4>>, obs: &mut Observers<Lanes<4>>) -> Vec<Outcome> {
    dispatch!(avx2: Run::integrate,
        (run: Run<Lanes<4>>, obs: &mut Observers<Lanes<4>>) -> Vec<Outcome>)
}

/// Two lanes in the baseline instruction set, with fused multiply-adds as instructions where
/// the CPU has them (a batch of two jobs takes this path on any CPU).
fn run_portable(run: Run<Lanes<2>>, obs: &mut Observers<Lanes<2>>) -> Vec<Outcome> {
    dispatch!(fma: Run::integrate,
        (run: Run<Lanes<2>>, obs: &mut Observers<Lanes<2>>) -> Vec<Outcome>)
}

/// One batch of at most `V::LANES` jobs, padded with copies of the last, which are dropped.
fn batch<V: Real>(
    jobs: &[(&Model, u64)],
    options: JobOptions,
    stream: Option<crate::job::trace::Stream>,
    workspace: &mut Workspace,
    kernel: impl FnOnce(Run<V>, &mut Observers<V>) -> Vec<Outcome>,
) -> Vec<JobResult> {
    let started = Instant::now();
    let lane_job = |i: usize| jobs[i.min(jobs.len() - 1)];
    let dynamics: Vec<Dynamics> = jobs.iter().map(|(m, _)| assemble::dynamics(m)).collect();
    let motions: Vec<FrameMotion> = jobs.iter().map(|(m, _)| m.frame.clone()).collect();
    let heating: Vec<Heating> = jobs
        .iter()
        .filter_map(|(m, _)| assemble::heating(m))
        .collect();
    let trucks: Vec<Vehicle> = jobs
        .iter()
        .filter_map(|(m, _)| m.frame.vehicle().copied())
        .collect();
    let (model0, _) = jobs[0];
    let mut rngs: Vec<RandomStream> = (0..V::LANES)
        .map(|i| RandomStream::new(lane_job(i).1))
        .collect();
    let duration_s = model0.steps as f64 * model0.dt_s;
    let frame = Frame::side_by_side(&motions, model0.dt_s, duration_s, &mut rngs);
    let run = Run {
        dynamics: Dynamics::side_by_side(&dynamics),
        frame,
        streams: LaneStreams::new(rngs),
        divergence_limits_m: (0..V::LANES)
            .map(|i| lane_job(i).0.divergence_limit_m)
            .collect(),
        dt_s: model0.dt_s,
        steps: model0.steps,
        heating: (!heating.is_empty()).then(|| Heating::side_by_side(&heating)),
        coupling: assemble::coupling(model0).map(|_| {
            (0..V::LANES)
                .map(|i| {
                    assemble::coupling(lane_job(i).0).expect("a batch's jobs share their shape")
                })
                .collect()
        }),
        chassis: (!trucks.is_empty()).then(|| Chassis::side_by_side(&trucks)),
    };
    let estimators = jobs.iter().map(|(m, _)| workspace.estimator(m)).collect();
    // Jobs of one seed may share inputs (common random numbers); jobs of different seeds
    // part at their first sample, so feeding them together would only cost.
    let seeds_repeat = jobs
        .iter()
        .enumerate()
        .any(|(i, (_, s))| jobs[..i].iter().any(|(_, t)| t == s));
    let mut observers = Observers::new(
        V::LANES,
        model0.mounts.map(|m| m.has_stops()),
        estimators,
        std::mem::take(&mut workspace.scratch),
        seeds_repeat,
        model0.steps,
        options,
        stream,
        engine_speed(model0),
    );
    let outcomes = kernel(run, &mut observers);
    let per_job_s = started.elapsed().as_secs_f64() / jobs.len() as f64;
    // The modes depend on the model alone: once for the replicates of a design.
    let mut modes: Vec<(&Model, Modes)> = Vec::new();
    for &(model, _) in jobs {
        if !modes.iter().any(|(m, _)| std::ptr::eq(*m, model)) {
            modes.push((model, assemble::modes(model)));
        }
    }
    let results = jobs
        .iter()
        .enumerate()
        .map(|(i, &(model, seed))| {
            let seen = observers.of_lane(i, &outcomes[i]);
            let modes = modes
                .iter()
                .find(|(m, _)| std::ptr::eq(*m, model))
                .map(|(_, modes)| modes.clone())
                .expect("the modes of every model");
            result::finish(model, seed, &outcomes[i], seen, modes, per_job_s)
        })
        .collect();
    let (estimators, scratch) = observers.into_parts();
    workspace.keep(estimators, scratch);
    results
}
