//! The one observer set of a batch: the flux and motion statistics of every lane side by side,
//! a spectral estimator per job, and — on the scalar path — the trace and the curves.

use crate::job::stats::{Curves, FluxStats, MotionStats, SnubStats};
use crate::job::trace::Trace;
use crate::simd::{Real, dispatch};
use crate::spectral::welch::{Common, WelchMatrix, enlist, flush_together, hold_chunk, hold_each};
use crate::spectral::{
    CHANNELS, CoherenceSummary, Conditioning, Decimator, HeatCoherence, Scratch,
};
use crate::step::{Observer, Outcome, Sample, Status};

use super::JobOptions;

/// What a batch records of each lane: the statistics side by side, a spectral estimator per
/// real job, and the statistics of each retired lane as they were when it stopped.
pub(super) struct Observers<V> {
    flux: FluxStats<V>,
    motion: MotionStats<V>,
    /// With stops on some mount: how they were hit.
    snub: Option<SnubStats<V>>,
    spectral: Vec<Option<HeatCoherence>>,
    /// When every job's analysis is decimated alike: one anti-alias filter for all lanes, fed
    /// whole vectors (channel c of lane i at `c * LANES + i`), so that a group of the filter's
    /// multiply-adds is one channel of eight jobs rather than eight channels and a half-empty
    /// group of one.
    shared: Option<(Decimator, Vec<f64>)>,
    /// The samples gathered for the estimators, on the batched path when each estimator is
    /// fed the batch's samples as they are or through `shared`; with what their jobs have in
    /// common when the estimators are alike and more than one, fed through it and flushed
    /// together.
    gathered: Option<Gathered>,
    /// Estimators of lanes that stopped (a diverged job has no spectra).
    parked: Vec<HeatCoherence>,
    /// The spectra of a flush, lent by the thread's workspace for the batch.
    scratch: Scratch,
    /// The coherence summary of each lane with an estimator, made for all of them together
    /// when the first lane is read.
    summaries: Option<Vec<Option<CoherenceSummary>>>,
    retired: Vec<Option<(FluxStats, MotionStats, Option<SnubStats>)>>,
    /// Of lane 0, on the scalar path.
    trace: Option<Trace>,
    curves: Option<Curves>,
}

/// What the observers saw of one job.
pub(super) struct Seen {
    pub flux: FluxStats,
    pub motion: MotionStats,
    /// With stops: how they were hit.
    pub snub: Option<SnubStats>,
    pub coherence: Option<CoherenceSummary>,
    /// γ²(f) and the bin frequencies (Hz), when curves were asked for.
    pub spectra: Option<(Vec<f64>, Conditioning)>,
    pub trace: Option<Trace>,
    pub curves: Option<Curves>,
}

impl<V: Real> Observers<V> {
    /// Observers for `lanes` lanes, with one estimator (or none) per job, flushing in
    /// `scratch`; `together`: the jobs may share inputs, so their estimators are fed together
    /// when they are alike; `stops`: which mounts have stops, whose hits are counted.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        lanes: usize,
        stops: [bool; 4],
        estimators: Vec<Option<HeatCoherence>>,
        scratch: Scratch,
        together: bool,
        steps: u64,
        options: JobOptions,
        stream: Option<crate::job::trace::Stream>,
        speed: Option<crate::job::trace::EngineSpeed>,
    ) -> Self {
        let scalar = lanes == 1;
        let first = estimators.first().and_then(Option::as_ref);
        let alike = estimators.iter().all(|e| {
            e.as_ref()
                .zip(first)
                .is_some_and(|(e, f)| e.band() == f.band() && e.fs_hz() == f.fs_hz())
        });
        let shared = first
            .filter(|_| !scalar && alike)
            .and_then(|f| f.decimator(lanes))
            .map(|d| (d, vec![0.0; CHANNELS * lanes]));
        // Estimators of one shape, more than one, each fed what it analyses (the batch's
        // filter's output when they decimate) are fed and flushed together.
        let mut real = estimators.iter().flatten();
        let together = real
            .next()
            .filter(|_| together)
            .filter(|f| {
                let others: Vec<_> = real.collect();
                !others.is_empty() && others.iter().all(|e| e.welch_alike(f))
            })
            .filter(|f| f.band().factor == 1 || shared.is_some())
            .map(|f| Common::new(CHANNELS, f.welch_nperseg()));
        let mut estimators = estimators;
        if let Some(common) = &together {
            for e in estimators.iter_mut().flatten() {
                enlist(e.welch_mut(), common);
            }
        }
        // Every estimator fed the batch's samples as they are, or all through `shared`.
        let any = estimators.iter().flatten().next().is_some();
        let undecimated = estimators.iter().flatten().all(|e| e.band().factor == 1);
        let batched = together.is_some() || shared.is_some() || undecimated;
        let gathered = (!scalar && any && batched).then(|| Gathered {
            common: together,
            chunk: vec![0.0; CHUNK * CHANNELS * lanes],
            samples: 0,
        });
        Self {
            flux: FluxStats::default(),
            motion: MotionStats::default(),
            snub: stops.contains(&true).then(|| SnubStats::new(stops)),
            spectral: estimators,
            shared,
            gathered,
            parked: Vec::new(),
            scratch,
            summaries: None,
            retired: vec![None; lanes],
            trace: options
                .trace_every
                .filter(|_| scalar)
                .map(|k| Trace::new(k, steps, stream, speed)),
            curves: (options.curves && scalar).then(|| Curves::new(steps, 4000)),
        }
    }

    /// What the observers saw of lane `i`'s job, which ended in `outcome`.
    pub fn of_lane(&mut self, i: usize, outcome: &Outcome) -> Seen {
        if let Some(mut gathered) = self.gathered.take() {
            gathered.drain(&mut self.spectral, &mut self.scratch);
            if let Some(common) = &mut gathered.common {
                let mut group = group(&mut self.spectral);
                flush_together(&mut group, common, &mut self.scratch);
                common.settle(&mut group);
            }
        }
        let summaries = self.summaries.get_or_insert_with(|| {
            let mut present: Vec<&mut HeatCoherence> = self.spectral.iter_mut().flatten().collect();
            let mut made = HeatCoherence::summaries(&mut present, &mut self.scratch).into_iter();
            self.spectral
                .iter()
                .map(|e| e.as_ref().and_then(|_| made.next()))
                .collect()
        });
        let finished = outcome.status == Status::Ok;
        let coherence = summaries[i].take().filter(|_| finished);
        let (flux, motion, snub) = self.retired[i].clone().unwrap_or_else(|| {
            let snub = self.snub.as_ref().map(|s| s.lane(i));
            (self.flux.lane(i), self.motion.lane(i), snub)
        });
        let estimator = self.spectral[i].as_mut().filter(|_| finished);
        let curves = if i == 0 { self.curves.take() } else { None };
        let scratch = &mut self.scratch;
        let spectra = estimator.filter(|_| curves.is_some()).map(|c| {
            let s = c.spectra(scratch);
            let freqs = (0..s.bins()).map(|k| s.frequency_hz(k)).collect();
            (freqs, c.conditioning(scratch))
        });
        Seen {
            flux,
            motion,
            snub,
            coherence,
            spectra,
            trace: if i == 0 { self.trace.take() } else { None },
            curves,
        }
    }

    /// Every estimator and the scratch, for the thread's workspace.
    pub fn into_parts(self) -> (impl Iterator<Item = HeatCoherence>, Scratch) {
        let estimators = self.spectral.into_iter().flatten().chain(self.parked);
        (estimators, self.scratch)
    }
}

impl<V: Real> Observer<V> for Observers<V> {
    #[inline(always)]
    fn observe(&mut self, s: &Sample<'_, V>) {
        self.flux.observe(s);
        self.motion.observe(s);
        if let Some(snub) = &mut self.snub {
            snub.observe(s);
        }
        if let Some(gathered) = &mut self.gathered {
            let width = CHANNELS * V::LANES;
            let slot = &mut gathered.chunk[gathered.samples * width..][..width];
            let stored = match &mut self.shared {
                Some((decimator, input)) => {
                    fill(input, s);
                    decimator
                        .push(input)
                        .map(|y| slot.copy_from_slice(y))
                        .is_some()
                }
                None => {
                    fill(slot, s);
                    true
                }
            };
            if stored {
                gathered.samples += 1;
                if gathered.samples == CHUNK {
                    gathered.drain(&mut self.spectral, &mut self.scratch);
                }
            }
        } else {
            // One job, or estimators each with a filter of its own.
            for (i, c) in self.spectral.iter_mut().enumerate() {
                if let Some(c) = c {
                    c.observe_lane(s, i, &mut self.scratch);
                }
            }
        }
        if let Some(t) = &mut self.trace {
            t.observe_lane(s, 0);
        }
        if let Some(c) = &mut self.curves {
            c.observe_lane(s, 0);
        }
    }

    fn retire(&mut self, lane: usize) {
        let snub = self.snub.as_ref().map(|s| s.lane(lane));
        self.retired[lane] = Some((self.flux.lane(lane), self.motion.lane(lane), snub));
        // A diverged job has no spectra; its estimator stops taking samples (those gathered
        // for it and not yet handed over are dropped with it). A lane that pads a partial
        // batch (a copy of its last job, diverging with it) has none.
        if let Some(c) = self.spectral.get_mut(lane).and_then(Option::take) {
            self.parked.push(c);
        }
    }
}

/// Samples of a batch gathered before they are handed to the estimators: a sample's channels
/// are stored as the step makes them, and copied into each estimator's rows a run at a time.
const CHUNK: usize = 32;

/// The samples not yet handed to the estimators, and what the estimators fed together
/// ([`hold_chunk`]) have in common; without it each is handed its own lane ([`hold_each`]).
struct Gathered {
    common: Option<Common>,
    /// Sample t's channel c of lane i at `(t * CHANNELS + c) * LANES + i`, for t < `samples`.
    chunk: Vec<f64>,
    samples: usize,
}

impl Gathered {
    /// Hands the samples gathered to the estimators, the copies and comparisons compiled for
    /// the widest vectors the CPU has (the same on every path).
    fn drain(&mut self, spectral: &mut [Option<HeatCoherence>], scratch: &mut Scratch) {
        let gathered = self;
        dispatch!(widest: Gathered::drain_portable,
            (gathered: &mut Gathered, spectral: &mut [Option<HeatCoherence>], scratch: &mut Scratch));
    }

    #[inline(always)]
    fn drain_portable(&mut self, spectral: &mut [Option<HeatCoherence>], scratch: &mut Scratch) {
        let lanes = self.chunk.len() / (CHUNK * CHANNELS);
        let gathered = &self.chunk[..self.samples * CHANNELS * lanes];
        let welch = HeatCoherence::welch_mut;
        match &mut self.common {
            Some(common) => hold_chunk(spectral, welch, gathered, lanes, common, scratch),
            None => hold_each(spectral, welch, gathered, lanes, scratch),
        }
        self.samples = 0;
    }
}

/// The batch's channels as whole vectors, channel c of lane i at `c * LANES + i`.
#[inline(always)]
fn fill<V: Real>(vectors: &mut [f64], s: &Sample<'_, V>) {
    for (c, v) in crate::spectral::channels(s).iter().enumerate() {
        for (i, x) in vectors[c * V::LANES..][..V::LANES].iter_mut().enumerate() {
            *x = v.lane(i);
        }
    }
}

/// The estimators still fed, in lane order.
fn group(spectral: &mut [Option<HeatCoherence>]) -> Vec<&mut WelchMatrix> {
    spectral
        .iter_mut()
        .flatten()
        .map(HeatCoherence::welch_mut)
        .collect()
}
