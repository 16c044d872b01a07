//! Several jobs of the same [`Shape`] advanced together, one per SIMD lane.
//!
//! A sweep's jobs share one structure and differ in parameters and seeds, so the step loop of
//! [`crate::integrate`] runs on [`Lanes<L>`] values: every RK4 stage, mount force, heat
//! integral and statistic of L jobs in one pass of vector instructions. The loop is the scalar
//! job's own code instantiated for lanes, so lane i's results equal [`job::run`]'s for job i
//! bit for bit (tested on every path the CPU has). The instruction set is chosen at run time
//! ([`Simd`]): the kernels below are the same generic loop compiled with AVX-512, AVX2 or the
//! build's baseline, and the build needs no `-C target-cpu`.

use std::time::Instant;

use crate::integrate::Heating;
use crate::integrate::{Observer, Outcome, Run, Sample};
use crate::job::{self, JobResult, Shape};
use crate::lanes::{Aligned, Lanes, Real, Simd, Width};
use crate::model::Model;
use crate::observe::{FluxStats, MotionStats};
use crate::physics::eom::Dynamics;
use crate::physics::excitation::{Frame, FrameMotion, RandomStream};
use crate::spectral::HeatCoherence;

/// What a batch records of each lane: the statistics side by side, a spectral estimator per
/// real job, and the statistics of each retired lane as they were when it stopped.
struct BatchObservers<V> {
    flux: FluxStats<V>,
    motion: MotionStats<V>,
    spectral: Vec<Option<HeatCoherence>>,
    retired: Vec<Option<(FluxStats, MotionStats)>>,
}

impl<V: Real> Observer<V> for BatchObservers<V> {
    #[inline(always)]
    fn observe(&mut self, s: &Sample<'_, V>) {
        self.flux.observe(s);
        self.motion.observe(s);
        for (i, c) in self.spectral.iter_mut().enumerate() {
            if let Some(c) = c {
                c.observe_lane(s, i);
            }
        }
    }

    fn retire(&mut self, lane: usize) {
        self.retired[lane] = Some((self.flux.lane(lane), self.motion.lane(lane)));
        // A diverged job has no spectra; its estimator stops taking samples.
        if let Some(c) = self.spectral[lane].take() {
            job::keep_estimator(c);
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn integrate_avx512(run: Run<Lanes<8>>, obs: &mut BatchObservers<Lanes<8>>) -> Vec<Outcome> {
    run.integrate(obs)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn integrate_avx2(run: Run<Lanes<4>>, obs: &mut BatchObservers<Lanes<4>>) -> Vec<Outcome> {
    run.integrate(obs)
}

fn integrate_portable(run: Run<Lanes<2>>, obs: &mut BatchObservers<Lanes<2>>) -> Vec<Outcome> {
    run.integrate(obs)
}

/// Runs `jobs` (model, seed): jobs of one [`Shape`] together, in batches of the narrowest SIMD
/// path that holds them all, or of the widest; results in the order of `jobs`.
pub fn run(jobs: &[(&Model, u64)]) -> Vec<JobResult> {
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
        let simd = Simd::for_jobs(group.len());
        for (i, r) in members.into_iter().zip(run_with(simd, &group)) {
            results[i] = Some(r);
        }
    }
    results
        .into_iter()
        .map(|r| r.expect("every job ran"))
        .collect()
}

/// Runs jobs of one [`Shape`] on a given path, in batches of its width (the tests run every
/// path the CPU has); results in the order of `jobs`.
///
/// # Panics
/// If the CPU lacks `simd`'s instructions, or the jobs do not share one [`Shape`].
pub fn run_with(simd: Simd, jobs: &[(&Model, u64)]) -> Vec<JobResult> {
    if let Some((first, _)) = jobs.first() {
        let shape = Shape::of(first);
        assert!(
            jobs.iter().all(|(m, _)| Shape::of(m) == shape),
            "a batch's jobs share their shape"
        );
    }
    assert!(
        Simd::available().contains(&simd),
        "this CPU cannot run the {} path",
        simd.name()
    );
    let mut results = Vec::with_capacity(jobs.len());
    for chunk in jobs.chunks(simd.lanes()) {
        results.extend(match simd {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: the CPU has AVX-512F (checked against `Simd::available` above).
            Simd::Avx512 => batch::<8>(chunk, |r, o| unsafe { integrate_avx512(r, o) }),
            #[cfg(target_arch = "x86_64")]
            // SAFETY: the CPU has AVX2 (checked above).
            Simd::Avx2 => batch::<4>(chunk, |r, o| unsafe { integrate_avx2(r, o) }),
            _ => batch::<2>(chunk, integrate_portable),
        });
    }
    results
}

/// One batch of at most L jobs, padded to L lanes with copies of the last, which are dropped.
fn batch<const L: usize>(
    jobs: &[(&Model, u64)],
    kernel: impl FnOnce(Run<Lanes<L>>, &mut BatchObservers<Lanes<L>>) -> Vec<Outcome>,
) -> Vec<JobResult>
where
    Width<L>: Aligned,
{
    let started = Instant::now();
    let lane_job = |i: usize| jobs[i.min(jobs.len() - 1)];
    let dynamics: Vec<Dynamics> = jobs.iter().map(|(m, _)| job::dynamics(m)).collect();
    let motions: Vec<FrameMotion> = jobs.iter().map(|(m, _)| m.frame.clone()).collect();
    let heating: Vec<Heating> = jobs.iter().filter_map(|(m, _)| job::heating(m)).collect();
    let (model0, _) = jobs[0];
    let mut rngs: Vec<RandomStream> = (0..L).map(|i| RandomStream::new(lane_job(i).1)).collect();
    let duration_s = model0.steps as f64 * model0.dt_s;
    let frame = Frame::side_by_side(&motions, model0.dt_s, duration_s, &mut rngs);
    let run = Run {
        dynamics: Dynamics::side_by_side(&dynamics),
        frame,
        rngs,
        divergence_limits_m: (0..L).map(|i| lane_job(i).0.divergence_limit_m).collect(),
        dt_s: model0.dt_s,
        steps: model0.steps,
        heating: (!heating.is_empty()).then(|| Heating::side_by_side(&heating)),
    };
    let mut observers = BatchObservers {
        flux: FluxStats::default(),
        motion: MotionStats::default(),
        spectral: (0..L)
            .map(|i| jobs.get(i).and_then(|(m, _)| job::spectral_estimator(m)))
            .collect(),
        retired: vec![None; L],
    };
    let outcomes = kernel(run, &mut observers);
    let per_job_s = started.elapsed().as_secs_f64() / jobs.len() as f64;
    jobs.iter()
        .enumerate()
        .map(|(i, &(model, seed))| {
            let (flux, motion) = observers.retired[i]
                .unwrap_or_else(|| (observers.flux.lane(i), observers.motion.lane(i)));
            let spectral = observers.spectral[i].take();
            job::finish(model, seed, &outcomes[i], flux, motion, spectral, per_job_s)
        })
        .collect()
}
