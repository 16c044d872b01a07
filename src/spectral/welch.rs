//! Welch's cross-spectral matrix of several channels, computed streaming (MODEL.md §7).
//!
//! Conventions are scipy.signal's `welch`/`csd` defaults but for the segment length: periodic
//! Hann window, 50 % overlap (step = nperseg − ⌊nperseg/2⌋), each segment's mean removed,
//! density scaling 1/(fs Σw²), one-sided (every bin but DC and, for even nperseg, Nyquist
//! doubled), mean over segments, S_ij = mean of conj(Xᵢ)·Xⱼ × scale. Samples after the last
//! whole segment are left out, as scipy does.
//!
//! **Where the time goes.** The sums of conj(Xᵢ)Xⱼ (C² numbers a bin: the C(C+1)/2 real parts
//! and the C(C−1)/2 imaginary parts off the diagonal) are too large for the L2 cache once a
//! batch's jobs each hold theirs, so adding a segment to them is limited by moving data — the
//! sums through L3, each block's spectra from L2 — not by the arithmetic. The estimator
//! therefore keeps the samples of [`BATCH`] segments and transforms them together, adding all
//! of them to the sums in one pass; the spectra of those segments live only during the pass, in
//! one buffer per thread that the estimators of a batch share, so it stays in L2 from one job's
//! pass to the next; and the sums are one array ordered block of bins by block, which the pass
//! reads straight through. The jobs of a batch that are driven by the same inputs (one
//! replicate of several designs, under common random numbers) hold, transform and sum those
//! inputs once ([`Common`]).
//!
//! **Memory bound.** For C channels and segment length N the estimator holds the samples of
//! the segments not yet transformed (C·(N + (BATCH − 1)·N/2) f64), the sums (C²·(N/2 + 1)
//! f64) and the FFT's buffers (3·N/2 complex); each thread holds one buffer of the spectra of
//! [`BATCH`] segments (2·BATCH·C·(N/2 + 1) f64): O(C²·N), independent of the record's length.
//! For the job's 9 channels and N = 4096 that is about 2.2 MB a job and 1.2 MB a thread, and
//! a batch fed together holds one more job's samples and sums in its [`Common`].

use std::cell::RefCell;
use std::sync::Arc;

use realfft::num_complex::Complex64;
use realfft::{RealFftPlanner, RealToComplex};
use rustfft::{Fft, FftPlanner};

/// The averaged one-sided cross-spectral density matrix, per frequency bin.
#[derive(Debug, Clone, PartialEq)]
pub struct CrossSpectra {
    pub channels: usize,
    pub nperseg: usize,
    /// Sampling frequency (Hz).
    pub fs_hz: f64,
    /// Number of segments averaged, n_d.
    pub averages: usize,
    /// `matrix[(bin * channels + i) * channels + j]` = S_ij (units² / Hz); Hermitian,
    /// S_ji = conj(S_ij).
    pub matrix: Vec<Complex64>,
}

impl CrossSpectra {
    /// Number of bins, N/2 + 1 (or fewer, when cut at a band's edge).
    pub fn bins(&self) -> usize {
        self.matrix.len() / (self.channels * self.channels)
    }

    /// Bin k's matrix, S_ij at `i * channels + j`.
    pub fn bin(&self, k: usize) -> &[Complex64] {
        let cc = self.channels * self.channels;
        &self.matrix[k * cc..][..cc]
    }

    /// Keeps bins 0 … n − 1.
    pub fn truncate_bins(&mut self, n: usize) {
        self.matrix.truncate(n * self.channels * self.channels);
    }

    /// Frequency of bin k (Hz).
    pub fn frequency_hz(&self, k: usize) -> f64 {
        k as f64 * self.fs_hz / self.nperseg as f64
    }

    /// S_ij at bin k.
    pub fn get(&self, k: usize, i: usize, j: usize) -> Complex64 {
        self.bin(k)[i * self.channels + j]
    }
}

/// The streaming estimator: fed one sample vector at a time, it transforms the segments
/// [`BATCH`] at a time as they complete and keeps only the running sums.
pub struct WelchMatrix {
    channels: usize,
    nperseg: usize,
    step: usize,
    fs_hz: f64,
    window: Vec<f64>,
    /// The samples from the start of the first segment not yet transformed.
    held: Held,
    /// The channels this estimator holds itself: all of them, but for those a batch's
    /// [`Common`] holds for every job.
    kept: Vec<bool>,
    transform: Transform,
    /// The sums of conj(Xᵢ)Xⱼ, block of bins by block ([`SumLayout`]).
    sums: Vec<f64>,
    layout: SumLayout,
    /// Segments added to the sums.
    segments: usize,
    /// Channel c has had a sample other than zero in a segment since the last reset. A channel
    /// that has not is neither transformed nor summed: its spectra are exactly zero, every
    /// product with them is a signed zero, and adding one to a sum that started at +0 leaves
    /// it unchanged, so the sums are the bits they would be (a still frame channel, the
    /// torque off, cost nothing).
    live: Vec<bool>,
    /// `live` as it was at the last transform.
    transformed: Vec<bool>,
}

impl std::fmt::Debug for WelchMatrix {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("WelchMatrix")
            .field("channels", &self.channels)
            .field("nperseg", &self.nperseg)
            .field("segments", &self.segments)
            .finish_non_exhaustive()
    }
}

/// The periodic Hann window of length n: w[k] = 0.5 − 0.5 cos(2πk/n).
pub fn hann(n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * k as f64 / n as f64).cos())
        .collect()
}

/// Samples held until their segments are transformed, channel by channel: channel c's
/// sample t at `samples[c * stride + t]`, for t < `filled`.
#[derive(Debug, Clone)]
struct Held {
    samples: Vec<f64>,
    /// `capacity` rounded up to whole cache lines, plus one line: with channels a power of
    /// two apart, every sample's stores would fall in one L1 set.
    stride: usize,
    /// Samples a channel holds when [`BATCH`] segments are complete: N + (BATCH − 1)·step.
    capacity: usize,
    filled: usize,
}

impl Held {
    fn new(channels: usize, nperseg: usize) -> Self {
        let capacity = nperseg + (BATCH - 1) * (nperseg - nperseg / 2);
        let stride = capacity.div_ceil(8) * 8 + 8;
        Self {
            samples: vec![0.0; channels * stride],
            stride,
            capacity,
            filled: 0,
        }
    }

    /// Channel c's `n` samples from `start`.
    fn column(&self, c: usize, start: usize, n: usize) -> &[f64] {
        &self.samples[c * self.stride + start..][..n]
    }

    /// Sets channel c's next sample.
    #[inline(always)]
    fn put(&mut self, c: usize, x: f64) {
        self.samples[c * self.stride + self.filled] = x;
    }

    /// Writes the next `n` samples of each of `channels`, `fill(c, row)` writing channel c's
    /// (`n` at most the room left); the caller moves `filled` on past them.
    #[inline(always)]
    fn put_run(&mut self, channels: &[usize], n: usize, fill: impl Fn(usize, &mut [f64])) {
        for &c in channels {
            fill(c, self.row_mut(c, n));
        }
    }

    /// Channel c's next `n` samples, to be written (`n` at most the room left).
    #[inline(always)]
    fn row_mut(&mut self, c: usize, n: usize) -> &mut [f64] {
        debug_assert!(self.filled + n <= self.capacity);
        &mut self.samples[c * self.stride + self.filled..][..n]
    }

    /// Moves on to the next sample; true when the segments held are complete.
    #[inline(always)]
    fn advance(&mut self) -> bool {
        self.filled += 1;
        self.filled == self.capacity
    }

    /// Drops the first `keep` samples of every channel, moving up the rest of those `held`
    /// says (the others' samples are not read again).
    fn drop_first(&mut self, keep: usize, held: &[bool]) {
        for c in (0..held.len()).filter(|&c| held[c]) {
            let row = c * self.stride;
            self.samples.copy_within(row + keep..row + self.filled, row);
        }
        self.filled -= keep;
    }
}

impl WelchMatrix {
    /// `channels` ≥ 1 series sampled at `fs_hz`, segments of `nperseg` ≥ 2 samples.
    pub fn new(channels: usize, nperseg: usize, fs_hz: f64) -> Self {
        assert!(channels >= 1 && nperseg >= 2, "validated by the caller");
        let layout = SumLayout::new(channels, nperseg / 2 + 1);
        Self {
            channels,
            nperseg,
            step: nperseg - nperseg / 2,
            fs_hz,
            window: hann(nperseg),
            held: Held::new(channels, nperseg),
            kept: vec![true; channels],
            transform: Transform::new(nperseg),
            sums: vec![0.0; layout.len()],
            layout,
            segments: 0,
            live: vec![false; channels],
            transformed: vec![false; channels],
        }
    }

    pub fn channels(&self) -> usize {
        self.channels
    }

    /// The segment length (samples).
    pub fn nperseg(&self) -> usize {
        self.nperseg
    }

    /// The sampling frequency (Hz).
    pub fn fs_hz(&self) -> f64 {
        self.fs_hz
    }

    /// Forgets every sample seen, keeping the FFT plan and the buffers.
    pub fn reset(&mut self) {
        self.held.filled = 0;
        self.segments = 0;
        self.kept.fill(true);
        self.live.fill(false);
        self.transformed.fill(false);
        self.sums.fill(0.0);
    }

    /// Segments completed so far.
    pub fn segments(&self) -> usize {
        self.segments + self.complete()
    }

    /// Whole segments among the samples not yet transformed.
    fn complete(&self) -> usize {
        let filled = self.held.filled;
        if filled < self.nperseg {
            0
        } else {
            (filled - self.nperseg) / self.step + 1
        }
    }

    /// Appends one sample of every channel.
    #[inline]
    pub fn push(&mut self, sample: &[f64]) {
        debug_assert_eq!(sample.len(), self.channels);
        for (c, &x) in sample.iter().enumerate() {
            self.held.put(c, x);
        }
        if self.held.advance() {
            self.flush();
        }
    }

    /// Appends a chunk of samples, `chunk[t][c]`.
    pub fn push_chunk<S: AsRef<[f64]>>(&mut self, chunk: &[S]) {
        for s in chunk {
            self.push(s.as_ref());
        }
    }

    /// Transforms the whole segments held and adds them to the sums, as
    /// [`finish`](Self::finish) does first.
    pub(crate) fn flush(&mut self) {
        flush_group(&mut [self], None);
    }

    /// The spectra of the segment starting at `start` into slot `slot` of `spectra`: of every
    /// live channel, or of those `mine` says. The channels this estimator does not keep are
    /// read from `common`.
    fn transform_segment(
        &mut self,
        start: usize,
        slot: usize,
        spectra: &mut [f64],
        mine: Option<&[bool]>,
        common: Option<&Held>,
    ) {
        let (n, lane, channels) = (self.nperseg, self.layout.lane, self.channels);
        let at = |s: usize, c: usize| (s * channels + c) * 2 * lane;
        let kept = &self.kept;
        let held = &self.held;
        let column = |c: usize| match common.filter(|_| !kept[c]) {
            Some(common) => common.column(c, start, n),
            None => held.column(c, start, n),
        };
        // A channel that came alive in this batch had no spectra in its earlier segments:
        // zeros, as its transforms would have been.
        for c in 0..channels {
            // Only a channel still asleep is looked at: the record holds the whole segment.
            if !self.live[c] {
                self.live[c] = column(c).iter().any(|&x| x != 0.0);
            }
            if self.live[c] && !self.transformed[c] {
                for s in 0..slot {
                    spectra[at(s, c)..][..2 * lane].fill(0.0);
                }
            }
        }
        self.transformed.copy_from_slice(&self.live);
        let bins = n / 2 + 1;
        for c in 0..channels {
            if !(self.live[c] && mine.is_none_or(|m| m[c])) {
                continue;
            }
            let (re, im) = spectra[at(slot, c)..][..2 * lane].split_at_mut(lane);
            self.transform
                .run(column(c), &self.window, &mut re[..bins], &mut im[..bins]);
        }
    }

    /// The averaged, scaled matrix of the segments so far (those still held are transformed
    /// and added first).
    pub fn finish(&mut self) -> CrossSpectra {
        self.flush();
        let c = self.channels;
        let bins = self.nperseg / 2 + 1;
        let mut matrix = vec![Complex64::new(0.0, 0.0); bins * c * c];
        let scale = self.density_scale();
        for (k, row) in matrix.chunks_exact_mut(c * c).enumerate() {
            self.bin(k, scale, row);
        }
        CrossSpectra {
            channels: c,
            nperseg: self.nperseg,
            fs_hz: self.fs_hz,
            averages: self.segments,
            matrix,
        }
    }

    /// [`finish`](Self::finish) a bin at a time, without the whole matrix: the segments still
    /// held are transformed and added, then `each(k, S)` sees bin k's matrix (S_ij at
    /// `i * channels + j`) for k < `bins`, the same numbers `finish` would hold. Returns the
    /// number of segments averaged.
    pub fn finish_by_bin(
        &mut self,
        bins: usize,
        mut each: impl FnMut(usize, &[Complex64]),
    ) -> usize {
        self.flush();
        let c = self.channels;
        let scale = self.density_scale();
        let mut row = vec![Complex64::new(0.0, 0.0); c * c];
        for k in 0..bins.min(self.nperseg / 2 + 1) {
            self.bin(k, scale, &mut row);
            each(k, &row);
        }
        self.segments
    }

    /// 1/(fs Σw²), the density scaling that [`bin`](Self::bin) takes.
    pub(crate) fn density_scale(&self) -> f64 {
        let wsum: f64 = self.window.iter().map(|w| w * w).sum();
        1.0 / (self.fs_hz * wsum)
    }

    /// The last column of [`bin`](Self::bin)'s matrix, S_iy for i = 0 … y (y the last
    /// channel), into `col`: the same numbers, without the rest.
    pub(crate) fn output_column(&self, k: usize, scale: f64, col: &mut [Complex64]) {
        let c = self.channels;
        let y = c - 1;
        let (sums, factor) = self.bin_sums(k, scale);
        let row_order = |i: usize| i * c - i * (i + 1) / 2 + y;
        for (i, z) in col.iter_mut().enumerate() {
            *z = sums(row_order(i)) * factor;
        }
        // The diagonal entry is written as conj(z) last in `bin`; kept so that the
        // column is `bin`'s bit for bit (only its real part is read).
        col[y] = col[y].conj();
    }

    /// Whether `other` has this estimator's inputs — every channel but the last — bit for
    /// bit: as many segments of the same length and rate, and the same sums of every pair of
    /// inputs, so that bin by bin the two matrices differ only in the last row and column.
    /// Both are read as they are: segments still held are not looked at.
    pub(crate) fn inputs_same(&self, other: &Self) -> bool {
        let inputs = (self.channels - 1) * (self.channels - 1);
        let same = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits());
        self.channels == other.channels
            && self.nperseg == other.nperseg
            && self.fs_hz.to_bits() == other.fs_hz.to_bits()
            && self.segments == other.segments
            && (0..self.layout.bins).step_by(BLOCK).all(|start| {
                let (block, width, _) = self.layout.block_of(start);
                let n = inputs * width;
                same(&self.sums[block..][..n], &other.sums[block..][..n])
            })
    }

    /// Pair p's sum at bin k (its imaginary part +0 on the diagonal), and the factor that
    /// averages and scales bin k: one-sided, `scale` the density scaling.
    fn bin_sums(&self, k: usize, scale: f64) -> (impl Fn(usize) -> Complex64 + '_, f64) {
        let bins = self.nperseg / 2 + 1;
        let averages = self.segments.max(1) as f64;
        let nyquist_doubled = self.nperseg % 2 == 1;
        let one_sided = if k == 0 || (k == bins - 1 && !nyquist_doubled) {
            1.0
        } else {
            2.0
        };
        let factor = scale * one_sided / averages;
        let (block, width, offset) = self.layout.block_of(k);
        let sums = &self.sums[block..];
        let layout = &self.layout;
        let pair = move |p: usize| {
            let re = sums[layout.re(p) * width + offset];
            let im = match layout.im(p) {
                Some(a) => sums[a * width + offset],
                // conj(Xᵢ)·Xᵢ has an imaginary part of ar·ai − ai·ar = +0 exactly.
                None => 0.0,
            };
            Complex64::new(re, im)
        };
        (pair, factor)
    }

    /// Bin k's averaged matrix, scaled by `scale` ([`density_scale`](Self::density_scale)),
    /// into `row` (S_ij at `i * channels + j`): [`finish`](Self::finish)'s bin k, of the
    /// segments transformed so far ([`flush`](Self::flush)).
    pub(crate) fn bin(&self, k: usize, scale: f64, row: &mut [Complex64]) {
        let c = self.channels;
        let (sums, factor) = self.bin_sums(k, scale);
        let mut p = 0;
        for i in 0..c {
            for j in i..c {
                let z = sums(p) * factor;
                row[i * c + j] = z;
                row[j * c + i] = z.conj();
                p += 1;
            }
        }
    }
}

/// What the estimators of a batch's jobs have in common: the channels that have been the same,
/// bit for bit, in every job since the reset — their samples, held once for all of them —
/// and the sums of the pairs of those channels, kept once too.
///
/// Under common random numbers (the sweep's default seed scope) the jobs of a batch that share
/// a replicate are driven by the same frame motion, engine force and torque: only the heat
/// flux differs. Their samples of the shared channels, the spectra and every sum of two of
/// them are then the same numbers in every job, so [`hold_chunk`] stores them once and
/// [`flush_together`] transforms and adds them once. A channel that stops being the same is
/// handed to every job at once ([`Common::hand_over`]), with the samples held so far; each
/// job's sums of the shared pairs are handed to it by [`Common::settle`] before it is read,
/// and until then stay +0 in the job's own sums.
#[derive(Debug)]
pub struct Common {
    /// Channel c has been the same in every job fed since the reset; its samples are here.
    same: Vec<bool>,
    /// Channels found different at this sample, still to be handed over.
    parted: Vec<bool>,
    /// The channels still the same (those `same` says), and the others, which every job
    /// keeps itself.
    alike: Vec<usize>,
    kept: Vec<usize>,
    held: Held,
    /// The channels whose pairs are summed here, fixed at the first flush; none once the
    /// sharing of sums has ended.
    shared: Vec<bool>,
    started: bool,
    sums: Vec<f64>,
    layout: SumLayout,
}

impl Common {
    /// For estimators of `channels` channels and segments of `nperseg`.
    pub fn new(channels: usize, nperseg: usize) -> Self {
        let layout = SumLayout::new(channels, nperseg / 2 + 1);
        Self {
            same: vec![true; channels],
            parted: vec![false; channels],
            alike: (0..channels).collect(),
            kept: Vec::new(),
            held: Held::new(channels, nperseg),
            shared: vec![false; channels],
            started: false,
            sums: vec![0.0; layout.len()],
            layout,
        }
    }

    fn sharing(&self) -> bool {
        self.shared.iter().any(|&s| s)
    }

    /// Gives `w` the samples held of the channels just found different, which it keeps from
    /// now on.
    fn hand_over(&self, w: &mut WelchMatrix) {
        for c in (0..self.same.len()).filter(|&c| self.parted[c]) {
            let filled = self.held.filled;
            w.held.samples[c * w.held.stride..][..filled]
                .copy_from_slice(&self.held.samples[c * self.held.stride..][..filled]);
            w.kept[c] = true;
        }
    }

    /// Hands every estimator of `group` its sums of the shared pairs and ends the sharing of
    /// sums: before a shared channel stops being the same, and before the estimators are
    /// read. Their own sums of those pairs were never added to, so copying is exact.
    pub fn settle(&mut self, group: &mut [&mut WelchMatrix]) {
        if self.sharing() {
            let pairs = pair_mask(self.same.len(), |i, j| self.shared[i] && self.shared[j]);
            for w in group.iter_mut() {
                self.layout.copy_pairs(&pairs, &self.sums, &mut w.sums);
            }
        }
        self.shared.fill(false);
        self.started = true;
    }
}

/// Feeds the estimators of a batch's jobs one sample each, `flat[c * lanes + i]` channel c of
/// lane i (`estimators[i]`; a lane without an estimator is not fed, and `estimators` may be
/// shorter than `lanes` ≤ 64), holding what every job has the same in `common`; true when
/// their segments are complete and [`flush_together`] is due, before the next sample.
#[inline(always)]
fn hold_together<E>(
    estimators: &mut [Option<E>],
    welch: impl Fn(&mut E) -> &mut WelchMatrix,
    flat: &[f64],
    lanes: usize,
    common: &mut Common,
) -> bool {
    debug_assert!(estimators.len() <= lanes && lanes <= 64);
    let fed = fed_lanes(estimators);
    if fed == 0 {
        return false;
    }
    let first = fed.trailing_zeros() as usize;
    let channels = common.same.len();
    let mut parted = false;
    for &c in &common.alike {
        if lanes_equal(&flat[c * lanes..][..estimators.len()], first) & fed != fed {
            common.same[c] = false;
            common.parted[c] = true;
            parted = true;
        }
    }
    if parted {
        for e in estimators.iter_mut().flatten() {
            common.hand_over(welch(e));
        }
        common.parted.fill(false);
        common.alike = (0..channels).filter(|&c| common.same[c]).collect();
        common.kept = (0..channels).filter(|&c| !common.same[c]).collect();
    }
    for &c in &common.alike {
        common.held.put(c, flat[c * lanes + first]);
    }
    common.held.advance();
    // Every estimator fed here keeps the same channels: those no longer the same.
    let mut full = false;
    for (i, e) in estimators.iter_mut().enumerate() {
        if let Some(e) = e {
            let w = welch(e);
            debug_assert!(w.kept.iter().zip(&common.same).all(|(k, s)| k != s));
            for &c in &common.kept {
                w.held.put(c, flat[c * lanes + i]);
            }
            full |= w.held.advance();
        }
    }
    full
}

/// [`hold_together`] for a run of samples: `chunk[t * width..][..width]` is sample t, laid out
/// as `flat` is there (width = channels · lanes). The estimators are flushed together
/// whenever their segments are complete, so that afterwards they hold what feeding the samples
/// one at a time would have left. The samples are copied channel by channel, a run at a time,
/// rather than scattered over the channels' rows as each one comes.
#[inline(always)]
pub fn hold_chunk<E>(
    estimators: &mut [Option<E>],
    welch: impl Fn(&mut E) -> &mut WelchMatrix,
    chunk: &[f64],
    lanes: usize,
    common: &mut Common,
) {
    let width = common.same.len() * lanes;
    debug_assert!(estimators.len() <= lanes && lanes <= 64 && chunk.len().is_multiple_of(width));
    let fed = fed_lanes(estimators);
    if fed == 0 {
        return;
    }
    let first = fed.trailing_zeros() as usize;
    let sample = |t: usize| &chunk[t * width..][..width];
    let samples = chunk.len() / width;
    let fed_bits: [u64; 64] = std::array::from_fn(|i| 0u64.wrapping_sub((fed >> i) & 1));
    let fed_bits = &fed_bits[..lanes];
    let rows = Rows {
        width,
        lanes,
        first,
        fed: fed_bits,
    };
    let mut t = 0;
    while t < samples {
        let end = samples.min(t + common.held.capacity - common.held.filled);
        let alike = &common.alike;
        let stretch = &chunk[t * width..end * width];
        // With 8 lanes of the job's nine channels, every channel is copied as it is tested:
        // the copies of the shared channels' samples found the same are the ones put_run
        // would make, and the rest (of the channels the jobs keep, and from a sample that
        // parts) are never read.
        let copied = match (lanes, &common.same[..]) {
            (8, same) if same.len() == CHANNELS_COPIED => {
                let same: &[bool; CHANNELS_COPIED] = same.try_into().expect("the length matched");
                let fed: &[u64; 8] = rows.fed.try_into().expect("a mask for every lane");
                Some(copy_and_compare(
                    stretch,
                    first,
                    fed,
                    same,
                    &mut common.held,
                ))
            }
            _ => None,
        };
        let run = if copied.unwrap_or_else(|| rows.same_throughout(stretch, alike)) {
            end - t
        } else {
            (t..end)
                .take_while(|&u| rows.same_throughout(sample(u), alike))
                .count()
        };
        if run == 0 {
            // Sample t parts a channel: it is handed over as one sample would be.
            hold_together(estimators, &welch, sample(t), lanes, common);
            t += 1;
        } else {
            let rows = &chunk[t * width..(t + run) * width];
            if copied.is_none() {
                common.held.put_run(&common.alike, run, |c, to| {
                    for (x, row) in to.iter_mut().zip(rows.chunks_exact(width)) {
                        *x = row[c * lanes + first];
                    }
                });
            }
            for &c in &common.kept {
                let at = c * lanes;
                match lanes {
                    8 => hand_lanes::<E, 8>(estimators, &welch, rows, width, c, at),
                    4 => hand_lanes::<E, 4>(estimators, &welch, rows, width, c, at),
                    2 => hand_lanes::<E, 2>(estimators, &welch, rows, width, c, at),
                    _ => {
                        for (i, e) in estimators.iter_mut().enumerate() {
                            if let Some(e) = e {
                                let to = welch(e).held.row_mut(c, run);
                                for (x, row) in to.iter_mut().zip(rows.chunks_exact(width)) {
                                    *x = row[at + i];
                                }
                            }
                        }
                    }
                }
            }
            for e in estimators.iter_mut().flatten() {
                welch(e).held.filled += run;
            }
            common.held.filled += run;
            t += run;
        }
        if common.held.filled == common.held.capacity {
            let mut group: Vec<&mut WelchMatrix> =
                estimators.iter_mut().flatten().map(&welch).collect();
            flush_together(&mut group, common);
        }
    }
}

/// The channels of the batches [`copy_and_compare`] is compiled for: a job's.
const CHANNELS_COPIED: usize = super::CHANNELS;

/// For a run of samples of L lanes and C channels laid out as [`hold_chunk`]'s, copies lane
/// `first` of every channel into `held`'s rows from the sample it holds next (not moving it
/// on: room for the run is the caller's to check), and says whether each channel `same` says
/// is the same in every lane `fed` says (all bits set) as in lane `first`, bit for bit,
/// throughout. One pass with every channel's difference in a register of its own, masked
/// once at the end.
#[inline(always)]
fn copy_and_compare<const L: usize, const C: usize>(
    samples: &[f64],
    first: usize,
    fed: &[u64; L],
    same: &[bool; C],
    held: &mut Held,
) -> bool {
    let n = samples.len() / (L * C);
    let (start, stride) = (held.filled, held.stride);
    debug_assert!(start + n <= held.capacity && held.samples.len() >= C * stride);
    let mut rows = held.samples.chunks_exact_mut(stride);
    let to: [&mut [f64]; C] = std::array::from_fn(|_| {
        &mut rows.next().expect("a row for every channel")[start..start + n]
    });
    let mut differ = [[0u64; L]; C];
    for (t, flat) in samples.chunks_exact(L * C).enumerate() {
        for c in 0..C {
            let row: &[f64; L] = flat[c * L..][..L].try_into().expect("L lanes");
            let reference = row[first];
            to[c][t] = reference;
            for i in 0..L {
                differ[c][i] |= row[i].to_bits() ^ reference.to_bits();
            }
        }
    }
    (0..C).all(|c| !same[c] || (0..L).all(|i| differ[c][i] & fed[i] == 0))
}

/// Feeds each estimator of a batch its own lane of a run of samples laid out as
/// [`hold_chunk`]'s (`chunk[t * width..][..width]` sample t, channel c of lane i at
/// `c * lanes + i`), a channel's run at a time, flushing each whenever its segments are
/// complete: for estimators that share nothing, each as [`WelchMatrix::push`] would be fed.
#[inline(always)]
pub fn hold_each<E>(
    estimators: &mut [Option<E>],
    welch: impl Fn(&mut E) -> &mut WelchMatrix,
    chunk: &[f64],
    lanes: usize,
) {
    for (i, e) in estimators.iter_mut().enumerate() {
        let Some(e) = e else {
            continue;
        };
        let w = welch(e);
        let width = w.channels * lanes;
        let samples = chunk.len() / width;
        let mut t = 0;
        while t < samples {
            let run = (samples - t).min(w.held.capacity - w.held.filled);
            let rows = &chunk[t * width..(t + run) * width];
            for c in 0..w.channels {
                let to = w.held.row_mut(c, run);
                for (x, row) in to.iter_mut().zip(rows.chunks_exact(width)) {
                    *x = row[c * lanes + i];
                }
            }
            w.held.filled += run;
            t += run;
            if w.held.filled == w.held.capacity {
                w.flush();
            }
        }
    }
}

/// Copies channel c of every lane with an estimator (`rows[k * width + at + i]`, sample k of
/// lane i) into that estimator's row of c, L samples of L lanes at a time: the block read as
/// L rows and written as L columns, rather than each sample read from a row of its own.
#[inline(always)]
fn hand_lanes<E, const L: usize>(
    estimators: &mut [Option<E>],
    welch: &impl Fn(&mut E) -> &mut WelchMatrix,
    rows: &[f64],
    width: usize,
    c: usize,
    at: usize,
) {
    let run = rows.len() / width;
    let mut to: [Option<&mut [f64]>; L] = std::array::from_fn(|_| None);
    for (to, e) in to.iter_mut().zip(estimators.iter_mut()) {
        *to = e.as_mut().map(|e| welch(e).held.row_mut(c, run));
    }
    let whole = run / L * L;
    for k in (0..whole).step_by(L) {
        let block: [[f64; L]; L] = std::array::from_fn(|u| {
            rows[(k + u) * width + at..][..L]
                .try_into()
                .expect("L lanes")
        });
        for (i, to) in to.iter_mut().enumerate() {
            if let Some(to) = to {
                let column: [f64; L] = std::array::from_fn(|u| block[u][i]);
                to[k..k + L].copy_from_slice(&column);
            }
        }
    }
    for (i, to) in to.iter_mut().enumerate() {
        if let Some(to) = to {
            for k in whole..run {
                to[k] = rows[k * width + at + i];
            }
        }
    }
}

/// How the samples of a batch are laid out ([`hold_together`]'s `flat`, `width` long), and
/// which lanes are fed: `fed[i]` all bits set for those, no bits for the others (and for the
/// lanes without an estimator, up to `lanes`).
struct Rows<'a> {
    width: usize,
    lanes: usize,
    first: usize,
    fed: &'a [u64],
}

impl Rows<'_> {
    /// Whether each of the channels `alike` is the same in every lane fed as in lane `first`,
    /// in every sample of `samples`: a test without branches, the bits of each lane's
    /// difference from the first's or-ed together.
    #[inline(always)]
    fn same_throughout(&self, samples: &[f64], alike: &[usize]) -> bool {
        match self.lanes {
            8 => self.same_in::<8>(samples, alike),
            4 => self.same_in::<4>(samples, alike),
            2 => self.same_in::<2>(samples, alike),
            _ => {
                let mut differ = 0u64;
                for flat in samples.chunks_exact(self.width) {
                    for &c in alike {
                        let row = &flat[c * self.lanes..][..self.lanes];
                        let reference = row[self.first].to_bits();
                        for (x, m) in row.iter().zip(self.fed) {
                            differ |= (x.to_bits() ^ reference) & m;
                        }
                    }
                }
                differ == 0
            }
        }
    }

    /// [`same_throughout`](Self::same_throughout) for L lanes, a difference kept for each.
    #[inline(always)]
    fn same_in<const L: usize>(&self, samples: &[f64], alike: &[usize]) -> bool {
        let fed: &[u64; L] = self.fed.try_into().expect("a mask for every lane");
        let mut differ = [0u64; L];
        for flat in samples.chunks_exact(self.width) {
            for &c in alike {
                let row: &[f64; L] = flat[c * L..][..L].try_into().expect("L lanes");
                let reference = row[self.first].to_bits();
                for i in 0..L {
                    differ[i] |= (row[i].to_bits() ^ reference) & fed[i];
                }
            }
        }
        differ.iter().all(|&d| d == 0)
    }
}

/// The lanes with an estimator, a bit each.
fn fed_lanes<E>(estimators: &[Option<E>]) -> u64 {
    estimators
        .iter()
        .enumerate()
        .fold(0u64, |m, (i, e)| m | (u64::from(e.is_some()) << i))
}

/// The lanes of `row` whose value is `row[first]`'s bit for bit, a bit each.
#[inline(always)]
fn lanes_equal(row: &[f64], first: usize) -> u64 {
    let reference = row[first].to_bits();
    row.iter().enumerate().fold(0u64, |m, (i, x)| {
        m | (u64::from(x.to_bits() == reference) << i)
    })
}

/// Makes `w` one of the estimators fed by [`hold_chunk`] with `common`, before the first
/// sample: it keeps none of the channels that are (so far) the same in every job.
pub fn enlist(w: &mut WelchMatrix, common: &Common) {
    for (kept, same) in w.kept.iter_mut().zip(&common.same) {
        *kept = !same;
    }
}

/// Flushes the estimators of a batch's jobs, fed by [`hold_chunk`]: each transforms its
/// segments and adds them to its sums as [`WelchMatrix::finish`] would, but the channels all
/// of them share ([`Common`]) are transformed once, in the first, and their pairs added once,
/// to `common`.
pub fn flush_together(group: &mut [&mut WelchMatrix], common: &mut Common) {
    if !common.started {
        common.started = true;
        if group.len() > 1 {
            common.shared.copy_from_slice(&common.same);
        }
    }
    if common
        .shared
        .iter()
        .zip(&common.same)
        .any(|(&s, &m)| s && !m)
    {
        common.settle(group);
    }
    flush_group(group, Some(common));
}

/// [`flush_together`], or one estimator's flush without a `common`.
fn flush_group(group: &mut [&mut WelchMatrix], mut common: Option<&mut Common>) {
    let Some(first) = group.first() else {
        return;
    };
    let complete = first.complete();
    if complete == 0 {
        return;
    }
    let (channels, lane, step) = (first.channels, first.layout.lane, first.step);
    debug_assert!(
        group
            .iter()
            .all(|w| w.complete() == complete && w.channels == channels)
    );
    let shared: Vec<bool> = match &common {
        Some(c) => c.shared.clone(),
        None => vec![false; channels],
    };
    let private: Vec<bool> = shared.iter().map(|&s| !s).collect();
    SPECTRA.with_borrow_mut(|spectra| {
        let needed = BATCH * channels * 2 * lane;
        if spectra.len() < needed {
            spectra.resize(needed, 0.0);
        }
        let mut from = 0;
        while from < complete {
            let count = BATCH.min(complete - from);
            for (n, w) in group.iter_mut().enumerate() {
                // The first estimator transforms the shared channels for all of them: the
                // others' are the same numbers, and stay in their slots.
                let mine = (n > 0).then_some(private.as_slice());
                let held = common.as_deref().map(|c| &c.held);
                for s in 0..count {
                    w.transform_segment((from + s) * step, s, spectra, mine, held);
                }
                let live = &w.transformed;
                if let Some(c) = common.as_deref_mut().filter(|c| n == 0 && c.sharing()) {
                    let both = pair_mask(channels, |i, j| {
                        live[i] && live[j] && shared[i] && shared[j]
                    });
                    let pending = Pending {
                        spectra,
                        lane,
                        channels,
                        segments: count,
                        wanted: &both,
                    };
                    accumulate(&pending, &c.layout, &mut c.sums);
                }
                let own = pair_mask(channels, |i, j| {
                    live[i] && live[j] && !(shared[i] && shared[j])
                });
                let pending = Pending {
                    spectra,
                    lane,
                    channels,
                    segments: count,
                    wanted: &own,
                };
                accumulate(&pending, &w.layout, &mut w.sums);
            }
            from += count;
        }
    });
    let keep = complete * step;
    for w in group.iter_mut() {
        w.segments += complete;
        w.held.drop_first(keep, &w.kept);
    }
    if let Some(c) = common {
        c.held.drop_first(keep, &c.same);
    }
}

/// `wanted(i, j)` for every pair i ≤ j, in row order.
fn pair_mask(channels: usize, wanted: impl Fn(usize, usize) -> bool) -> Vec<bool> {
    (0..channels)
        .flat_map(|i| (i..channels).map(move |j| (i, j)))
        .map(|(i, j)| wanted(i, j))
        .collect()
}

/// One segment's real FFT, from its samples to the split spectrum.
///
/// Even lengths (every power of two) take realfft's own route — the N/2-point complex FFT of
/// the samples read in pairs, then its twiddle pass — with that pass written here so that it
/// writes the split real and imaginary arrays the accumulation reads, in vectorisable loops,
/// instead of interleaved numbers copied apart afterwards. The operations are realfft's, one
/// for one, so the spectrum is its bit for bit. Odd lengths go through realfft itself.
enum Transform {
    Even {
        fft: Arc<dyn Fft<f64>>,
        /// 0.5·e^(−2πik/N) for k = 1 … ⌈N/4⌉ − 1, as realfft makes them.
        twiddles_re: Vec<f64>,
        twiddles_im: Vec<f64>,
        /// The windowed segment, sample 2m in `.re` and 2m + 1 in `.im`.
        pairs: Vec<Complex64>,
        output: Vec<Complex64>,
        scratch: Vec<Complex64>,
    },
    Odd {
        fft: Arc<dyn RealToComplex<f64>>,
        segment: Vec<f64>,
        output: Vec<Complex64>,
        scratch: Vec<Complex64>,
    },
}

impl Transform {
    fn new(n: usize) -> Self {
        if n % 2 == 1 {
            let fft = RealFftPlanner::<f64>::new().plan_fft_forward(n);
            return Self::Odd {
                segment: fft.make_input_vec(),
                output: fft.make_output_vec(),
                scratch: fft.make_scratch_vec(),
                fft,
            };
        }
        let half = n / 2;
        let fft = FftPlanner::<f64>::new().plan_fft_forward(half);
        let count = if n.is_multiple_of(4) {
            n / 4
        } else {
            n / 4 + 1
        };
        // realfft's compute_twiddle, then its scaling by one half.
        let angle = |k: usize| -2f64 * std::f64::consts::PI / n as f64 * k as f64;
        let zero = Complex64::new(0.0, 0.0);
        Self::Even {
            twiddles_re: (1..count).map(|k| angle(k).cos() * 0.5).collect(),
            twiddles_im: (1..count).map(|k| angle(k).sin() * 0.5).collect(),
            pairs: vec![zero; half],
            output: vec![zero; half],
            scratch: vec![zero; fft.get_outofplace_scratch_len()],
            fft,
        }
    }

    /// The spectrum of `segment`, its mean removed and windowed, into `re`, `im` (N/2 + 1
    /// bins each).
    fn run(&mut self, segment: &[f64], window: &[f64], re: &mut [f64], im: &mut [f64]) {
        #[cfg(target_arch = "x86_64")]
        {
            if std::is_x86_feature_detected!("avx512f") {
                // SAFETY: the CPU supports AVX-512F, checked just above.
                unsafe { self.run_avx512(segment, window, re, im) };
                return;
            }
        }
        self.run_portable(segment, window, re, im);
    }

    /// The same passes compiled for AVX-512F (no FMA: the same bits); the FFT picks its own.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    unsafe fn run_avx512(
        &mut self,
        segment: &[f64],
        window: &[f64],
        re: &mut [f64],
        im: &mut [f64],
    ) {
        self.run_portable(segment, window, re, im);
    }

    #[inline(always)]
    fn run_portable(&mut self, segment: &[f64], window: &[f64], re: &mut [f64], im: &mut [f64]) {
        match self {
            Self::Even {
                fft,
                twiddles_re,
                twiddles_im,
                pairs,
                output,
                scratch,
            } => {
                window_into(segment, window, as_reals(pairs));
                fft.process_outofplace_with_scratch(pairs, output, scratch);
                untangle(output, twiddles_re, twiddles_im, re, im);
            }
            Self::Odd {
                fft,
                segment: windowed,
                output,
                scratch,
            } => {
                window_into(segment, window, windowed);
                fft.process_with_scratch(windowed, output, scratch)
                    .expect("buffers made by the plan have its sizes");
                for ((r, i), z) in re.iter_mut().zip(im.iter_mut()).zip(output.iter()) {
                    *r = z.re;
                    *i = z.im;
                }
            }
        }
    }
}

/// The numbers of a complex slice as re, im, re, im, ….
fn as_reals(z: &mut [Complex64]) -> &mut [f64] {
    // SAFETY: `Complex<f64>` is `#[repr(C)]` with fields `re`, `im`: two f64 with no padding,
    // so n of them are 2n f64 in that order (realfft reads its input the other way round).
    unsafe { std::slice::from_raw_parts_mut(z.as_mut_ptr().cast::<f64>(), 2 * z.len()) }
}

/// `out` = (x − mean)·w over the segment x, the mean being [`sum`] of x over its length.
#[inline(always)]
fn window_into(x: &[f64], window: &[f64], out: &mut [f64]) {
    let mean = sum(x) / x.len() as f64;
    for ((o, &x), &w) in out.iter_mut().zip(x).zip(window) {
        *o = (x - mean) * w;
    }
}

/// A sum of f64 in eight interleaved partial sums, x[t] in partial t mod 8: a fixed order (so
/// reproducible) that does not wait on one addition's latency per element.
#[inline(always)]
fn sum(x: &[f64]) -> f64 {
    let mut lanes = [0.0f64; 8];
    let chunks = x.chunks_exact(8);
    let rest = chunks.remainder();
    for chunk in chunks {
        let chunk: &[f64; 8] = chunk.try_into().expect("chunks of eight");
        lanes = std::array::from_fn(|i| lanes[i] + chunk[i]);
    }
    let mut total = ((lanes[0] + lanes[4]) + (lanes[1] + lanes[5]))
        + ((lanes[2] + lanes[6]) + (lanes[3] + lanes[7]));
    for &r in rest {
        total += r;
    }
    total
}

/// realfft's twiddle pass for even N, from the N/2-point complex FFT `z` of the samples in
/// pairs to bins 0 … N/2 written split: with Z = z[k], Z' = z[N/2 − k], s = Z + Z',
/// d = Z − Z', t = 0.5·e^(−2πik/N),
/// X[k] = (½s.re + s.im·t.re + d.re·t.im) + i(½d.im + s.im·t.im − d.re·t.re) and X[N/2 − k]
/// the same two terms subtracted the other way.
#[inline(always)]
fn untangle(z: &[Complex64], t_re: &[f64], t_im: &[f64], re: &mut [f64], im: &mut [f64]) {
    let half = z.len();
    re[0] = z[0].re + z[0].im;
    im[0] = 0.0;
    re[half] = z[0].re - z[0].im;
    im[half] = 0.0;
    let pairs = (half - 1) / 2;
    // Bin k and bin N/2 − k, for k = 1 … pairs. Eight at a time, as arrays: the high bins
    // run down while the low ones run up, which kept the compiler from vectorising a loop
    // over single bins.
    let bin = |out: Complex64, rev: Complex64, tr: f64, ti: f64| {
        let (sum_re, sum_im) = (out.re + rev.re, out.im + rev.im);
        let (diff_re, diff_im) = (out.re - rev.re, out.im - rev.im);
        let half_sum_re = 0.5 * sum_re;
        let half_diff_im = 0.5 * diff_im;
        let twiddled_re = sum_im * tr + diff_re * ti;
        let twiddled_im = sum_im * ti - diff_re * tr;
        (
            half_sum_re + twiddled_re,
            half_diff_im + twiddled_im,
            half_sum_re - twiddled_re,
            twiddled_im - half_diff_im,
        )
    };
    const W: usize = 8;
    let whole = pairs / W * W;
    for k in (1..=whole).step_by(W) {
        let h = half - k - (W - 1);
        let lo: &[Complex64; W] = z[k..k + W].try_into().expect("W bins");
        let hi: &[Complex64; W] = z[h..h + W].try_into().expect("W bins");
        let tr: &[f64; W] = t_re[k - 1..k - 1 + W].try_into().expect("W twiddles");
        let ti: &[f64; W] = t_im[k - 1..k - 1 + W].try_into().expect("W twiddles");
        let (mut lr, mut li, mut hr, mut hm) = ([0.0; W], [0.0; W], [0.0; W], [0.0; W]);
        for l in 0..W {
            let (a, b, c, d) = bin(lo[l], hi[W - 1 - l], tr[l], ti[l]);
            lr[l] = a;
            li[l] = b;
            hr[W - 1 - l] = c;
            hm[W - 1 - l] = d;
        }
        re[k..k + W].copy_from_slice(&lr);
        im[k..k + W].copy_from_slice(&li);
        re[h..h + W].copy_from_slice(&hr);
        im[h..h + W].copy_from_slice(&hm);
    }
    for k in whole + 1..=pairs {
        (re[k], im[k], re[half - k], im[half - k]) =
            bin(z[k], z[half - k], t_re[k - 1], t_im[k - 1]);
    }
    if half.is_multiple_of(2) {
        // The centre bin, N/4, pairs with itself.
        let centre = z[half / 2];
        re[half / 2] = centre.re;
        im[half / 2] = -centre.im;
    }
}

/// Segments transformed together and added to the sums in one pass: the pass is limited by
/// moving the sums through the cache, so doing it once per four segments quarters that, while
/// four segments' spectra (1.2 MB for the job's nine channels) still fit the L2 with the
/// block of sums being added to.
const BATCH: usize = 4;

/// Bins per block: a block's spectra (4 segments × 9 channels × 2 × 128 f64, 74 KB) stay in
/// L2, and each sum's block in L1, while all the pairs read them; each sum is loaded and
/// stored once per block.
const BLOCK: usize = 128;

thread_local! {
    /// The spectra of the segments of one [`WelchMatrix::flush`], segment s's channel c at
    /// `(s * channels + c) * 2 * lane` (real parts, then imaginary parts). A flush adds every
    /// one of them to its sums before it returns, so no estimator's spectra outlive it, and
    /// the estimators of a thread share the buffer: a batch's eight jobs, flushing in turn,
    /// find it in L2 rather than each fetching a buffer of its own.
    static SPECTRA: RefCell<Vec<f64>> = const { RefCell::new(Vec::new()) };
}

/// Where the sums are: the bins in blocks of [`BLOCK`] (the last one shorter), each block
/// holding C² arrays of its width. Pair p = (i, j ≥ i), numbered in row order, has its real
/// part, and off the diagonal its imaginary part right after it; the pairs are laid out
/// column by column (j, then i), so that the pairs of the last channel — the heat flux, all
/// that a job of a batch sharing its inputs adds itself — are one stretch of each block. The
/// diagonal's imaginary part, ar·ai − ai·ar, is +0 exactly and is not kept.
#[derive(Debug, Clone)]
struct SumLayout {
    bins: usize,
    arrays: usize,
    /// Length of one spectrum in the shared buffer: the bins rounded up to whole cache
    /// lines, plus one, so that the arrays a block reads do not share L1 sets.
    lane: usize,
    /// The array of pair p's real part.
    re: Vec<usize>,
    /// The array of pair p's imaginary part, right after its real part; none on the diagonal.
    im: Vec<Option<usize>>,
}

impl SumLayout {
    fn new(channels: usize, bins: usize) -> Self {
        let pairs = channels * (channels + 1) / 2;
        let (mut re, mut im) = (vec![0; pairs], vec![None; pairs]);
        let row_order = |i: usize, j: usize| i * channels - i * (i + 1) / 2 + j;
        let mut next = 0;
        for j in 0..channels {
            for i in 0..=j {
                let p = row_order(i, j);
                re[p] = next;
                im[p] = (i < j).then_some(next + 1);
                next += if i < j { 2 } else { 1 };
            }
        }
        Self {
            bins,
            arrays: channels * channels,
            lane: bins.div_ceil(8) * 8 + 8,
            re,
            im,
        }
    }

    fn len(&self) -> usize {
        self.arrays * self.bins
    }

    /// Bin k's block: where it starts, its width and k's place in it.
    fn block_of(&self, k: usize) -> (usize, usize, usize) {
        let start = k / BLOCK * BLOCK;
        (start * self.arrays, BLOCK.min(self.bins - start), k - start)
    }

    fn re(&self, pair: usize) -> usize {
        self.re[pair]
    }

    /// Copies the arrays of the pairs `wanted` says from `from` to `to`, every block.
    fn copy_pairs(&self, wanted: &[bool], from: &[f64], to: &mut [f64]) {
        for start in (0..self.bins).step_by(BLOCK) {
            let (block, width, _) = self.block_of(start);
            for (pair, _) in wanted.iter().enumerate().filter(|(_, w)| **w) {
                for a in std::iter::once(self.re(pair)).chain(self.im(pair)) {
                    let at = block + a * width;
                    to[at..at + width].copy_from_slice(&from[at..at + width]);
                }
            }
        }
    }

    /// The array of pair p's imaginary part; none on the diagonal.
    fn im(&self, pair: usize) -> Option<usize> {
        self.im[pair]
    }
}

/// The spectra of `segments` consecutive segments in the shared buffer.
struct Pending<'a> {
    spectra: &'a [f64],
    lane: usize,
    channels: usize,
    segments: usize,
    /// The pairs to add, in row order: those of two channels transformed, and of them those
    /// the sums at hand keep.
    wanted: &'a [bool],
}

impl Pending<'_> {
    /// Segment s's channel c, real parts (`part` 0) or imaginary (1), from bin `start` on.
    fn spectrum(&self, s: usize, c: usize, part: usize, start: usize) -> &[f64] {
        &self.spectra[((s * self.channels + c) * 2 + part) * self.lane + start..]
    }
}

/// sum_ij += conj(Xᵢ)·Xⱼ for every pair i ≤ j, over all bins and the pending segments in
/// order: each sum sees the same additions in the same order as when segments are added one
/// at a time.
fn accumulate(pending: &Pending<'_>, layout: &SumLayout, sums: &mut [f64]) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU supports AVX-512F, checked just above.
            unsafe { accumulate_avx512(pending, layout, sums) };
            return;
        }
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2, checked just above.
            unsafe { accumulate_avx2(pending, layout, sums) };
            return;
        }
    }
    accumulate_portable(pending, layout, sums);
}

/// The same loop compiled for AVX-512F, without FMA like the others.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn accumulate_avx512(p: &Pending<'_>, layout: &SumLayout, sums: &mut [f64]) {
    accumulate_portable(p, layout, sums);
}

/// The same loop compiled for AVX2. No FMA is enabled, so the results are the portable
/// path's bit for bit (LLVM does not contract a·b + c without it being asked to).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn accumulate_avx2(p: &Pending<'_>, layout: &SumLayout, sums: &mut [f64]) {
    accumulate_portable(p, layout, sums);
}

#[inline(always)]
fn accumulate_portable(p: &Pending<'_>, layout: &SumLayout, sums: &mut [f64]) {
    let whole = layout.bins / BLOCK;
    let size = BLOCK * layout.arrays;
    let (blocks, tail) = sums.split_at_mut(whole * size);
    for b in 0..whole {
        let (block, rest) = blocks[b * size..].split_at_mut(size);
        let next = (b + 1 < whole).then(|| &rest[..size]);
        if p.segments == BATCH {
            add_block::<BATCH>(p, 0, b * BLOCK, layout, block, next);
        } else {
            for s in 0..p.segments {
                add_block::<1>(p, s, b * BLOCK, layout, block, next.filter(|_| s == 0));
            }
        }
    }
    add_tail(p, whole * BLOCK, layout, tail);
}

/// Asks for the cache lines of `x` ahead of their use.
#[inline(always)]
fn prefetch(x: &[f64]) {
    #[cfg(target_arch = "x86_64")]
    for line in x.chunks(8) {
        // SAFETY: a prefetch is a hint that never faults; the address is inside `x`.
        unsafe {
            std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(
                line.as_ptr().cast(),
            )
        };
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = x;
}

/// Adds the S segments from `first` on to the block of bins from `start`.
#[inline(always)]
///
/// The pairs a pass adds to are a few stretches of each block, too short for the hardware
/// prefetchers to find before they end: each pair's arrays in the `next` block are asked
/// for as the pair is added to in this one, spread over the pass rather than all at once
/// (a burst of them waits for the cache's line-fill buffers).
fn add_block<const S: usize>(
    p: &Pending<'_>,
    first: usize,
    start: usize,
    layout: &SumLayout,
    block: &mut [f64],
    next: Option<&[f64]>,
) {
    let ahead = |pair: usize| {
        if let Some(next) = next {
            let arrays = 1 + usize::from(layout.im(pair).is_some());
            prefetch(&next[layout.re(pair) * BLOCK..][..arrays * BLOCK]);
        }
    };
    let c = p.channels;
    let spectra = |ch: usize, part: usize| -> [&[f64; BLOCK]; S] {
        std::array::from_fn(|s| fixed(p.spectrum(first + s, ch, part, start)))
    };
    let mut pair = 0;
    for i in 0..c {
        let (ar, ai) = (spectra(i, 0), spectra(i, 1));
        if p.wanted[pair] {
            ahead(pair);
            let sr = fixed_mut(&mut block[layout.re(pair) * BLOCK..]);
            // conj(a)·a = ar·ar + ai·ai, real.
            for k in 0..BLOCK {
                let mut r = sr[k];
                for s in 0..S {
                    r += ar[s][k] * ar[s][k] + ai[s][k] * ai[s][k];
                }
                sr[k] = r;
            }
        }
        pair += 1;
        for j in i + 1..c {
            if !p.wanted[pair] {
                pair += 1;
                continue;
            }
            ahead(pair);
            let (br, bi) = (spectra(j, 0), spectra(j, 1));
            let im = layout.im(pair).expect("off the diagonal");
            let (low, high) = block.split_at_mut(im * BLOCK);
            let sr = fixed_mut(&mut low[layout.re(pair) * BLOCK..]);
            let si = fixed_mut(high);
            for k in 0..BLOCK {
                let (mut r, mut m) = (sr[k], si[k]);
                for s in 0..S {
                    // conj(a)·b = (ar·br + ai·bi) + i(ar·bi − ai·br)
                    r += ar[s][k] * br[s][k] + ai[s][k] * bi[s][k];
                    m += ar[s][k] * bi[s][k] - ai[s][k] * br[s][k];
                }
                sr[k] = r;
                si[k] = m;
            }
            pair += 1;
        }
    }
}

/// The bins after the last whole block (one, for a power-of-two nperseg), from `start`.
fn add_tail(p: &Pending<'_>, start: usize, layout: &SumLayout, tail: &mut [f64]) {
    let width = layout.bins - start;
    let c = p.channels;
    for k in 0..width {
        let mut pair = 0;
        for i in 0..c {
            for j in i..c {
                if !p.wanted[pair] {
                    pair += 1;
                    continue;
                }
                for s in 0..p.segments {
                    let ar = p.spectrum(s, i, 0, start + k)[0];
                    let ai = p.spectrum(s, i, 1, start + k)[0];
                    let br = p.spectrum(s, j, 0, start + k)[0];
                    let bi = p.spectrum(s, j, 1, start + k)[0];
                    tail[layout.re(pair) * width + k] += ar * br + ai * bi;
                    if let Some(im) = layout.im(pair) {
                        tail[im * width + k] += ar * bi - ai * br;
                    }
                }
                pair += 1;
            }
        }
    }
}

fn fixed(v: &[f64]) -> &[f64; BLOCK] {
    v[..BLOCK].try_into().expect("a whole block")
}

fn fixed_mut(v: &mut [f64]) -> &mut [f64; BLOCK] {
    (&mut v[..BLOCK]).try_into().expect("a whole block")
}

/// The same estimate from a whole record held in memory, `record[c]` the series of channel c:
/// the reference the streaming estimator is tested against.
pub fn welch_record(record: &[Vec<f64>], nperseg: usize, fs_hz: f64) -> CrossSpectra {
    let mut w = WelchMatrix::new(record.len(), nperseg, fs_hz);
    let len = record.iter().map(Vec::len).min().unwrap_or(0);
    let mut t = 0;
    while t < len {
        let held = &mut w.held;
        let take = (held.capacity - held.filled).min(len - t);
        for (c, series) in record.iter().enumerate() {
            let row = c * held.stride + held.filled;
            held.samples[row..row + take].copy_from_slice(&series[t..t + take]);
        }
        held.filled += take;
        t += take;
        if held.filled == held.capacity {
            w.flush();
        }
    }
    w.finish()
}

/// About the bytes [`welch_record`] and then [`condition`](super::condition) take for
/// `channels` series at `nperseg`: the estimator's sums (c² per bin), the spectral matrix and
/// the conditioning's transfer functions (c² per bin each, the terms that grow with
/// columns²), and the buffers linear in c. Saturates rather than overflows, so a count that
/// could never be allocated still compares as too large.
pub fn analysis_bytes(channels: usize, nperseg: usize) -> u64 {
    let c = channels as u64;
    let n = nperseg as u64;
    let bins = n / 2 + 1;
    let square = c.saturating_mul(c).saturating_mul(bins);
    let sums = square.saturating_mul(8);
    let matrix = square.saturating_mul(16);
    let transfer = square.saturating_mul(16);
    let held = n.saturating_add((BATCH as u64 - 1).saturating_mul(n - n / 2));
    let linear = c
        .saturating_mul(bins)
        .saturating_mul((2 * BATCH as u64 + 4) * 8)
        .saturating_add(c.saturating_mul(held.saturating_add(16)).saturating_mul(8));
    sums.saturating_add(matrix)
        .saturating_add(transfer)
        .saturating_add(linear)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Estimators of several jobs, held and flushed together with what they have in common,
    /// finish with the bits of each job's estimator fed alone: a channel the same in every
    /// job throughout, one the same until long after the first flush, one different, one
    /// still (zero) in every job, one coming alive late in one job; and a job that stops
    /// being fed partway (a diverged lane), the others going on without it.
    #[test]
    fn estimators_flushed_together_equal_each_alone() {
        let (channels, nperseg, len) = (5, 64, 6000);
        let value = |job: usize, c: usize, t: usize| -> f64 {
            let x = (t as f64 * 0.37 + c as f64).sin() + (t as f64 * 0.011).cos();
            match c {
                0 => x,
                1 if t < 5000 => x,
                1 => x + job as f64,
                2 => x * (1.0 + job as f64),
                3 => 0.0,
                _ if job == 1 && t < 3000 => 0.0,
                _ => x - job as f64,
            }
        };
        let stops = |job: usize| if job == 2 { 4000 } else { len };
        // Fed one sample at a time (`None`), or in chunks of so many samples.
        for (jobs, chunk) in
            (1..=4).flat_map(|j| [None, Some(1), Some(7), Some(64), Some(1000)].map(|c| (j, c)))
        {
            let alone: Vec<CrossSpectra> = (0..jobs)
                .map(|job| {
                    let mut w = WelchMatrix::new(channels, nperseg, 100.0);
                    for t in 0..stops(job) {
                        let sample: Vec<f64> = (0..channels).map(|c| value(job, c, t)).collect();
                        w.push(&sample);
                    }
                    w.finish()
                })
                .collect();
            let mut common = Common::new(channels, nperseg);
            let mut fed: Vec<Option<WelchMatrix>> = (0..jobs)
                .map(|_| {
                    let mut w = WelchMatrix::new(channels, nperseg, 100.0);
                    enlist(&mut w, &common);
                    Some(w)
                })
                .collect();
            let mut flat = vec![0.0; channels * jobs];
            let mut gathered: Vec<f64> = Vec::new();
            let mut parked = Vec::new();
            for t in 0..len {
                if (0..jobs).any(|job| t == stops(job)) {
                    hold_chunk(&mut fed, |w| w, &gathered, jobs, &mut common);
                    gathered.clear();
                }
                for (job, w) in fed.iter_mut().enumerate() {
                    if t == stops(job) {
                        parked.push(w.take());
                    }
                    for c in 0..channels {
                        flat[c * jobs + job] = value(job, c, t);
                    }
                }
                match chunk {
                    None => {
                        if hold_together(&mut fed, |w| w, &flat, jobs, &mut common) {
                            let mut group: Vec<&mut WelchMatrix> =
                                fed.iter_mut().flatten().collect();
                            flush_together(&mut group, &mut common);
                        }
                    }
                    Some(n) => {
                        gathered.extend_from_slice(&flat);
                        if gathered.len() == n * flat.len() {
                            hold_chunk(&mut fed, |w| w, &gathered, jobs, &mut common);
                            gathered.clear();
                        }
                    }
                }
            }
            hold_chunk(&mut fed, |w| w, &gathered, jobs, &mut common);
            let mut group: Vec<&mut WelchMatrix> = fed.iter_mut().flatten().collect();
            flush_together(&mut group, &mut common);
            common.settle(&mut group);
            for (job, w) in fed.iter_mut().enumerate() {
                if let Some(w) = w {
                    assert_eq!(w.finish(), alone[job], "{jobs} jobs, job {job}, {chunk:?}");
                }
            }
            assert_eq!(parked.len(), usize::from(jobs > 2));
        }
    }

    /// Bin by bin, the estimator hands over the matrix `finish` builds, bit for bit, and as
    /// many bins as asked for.
    #[test]
    fn the_matrix_bin_by_bin_is_the_whole_matrix() {
        for (nperseg, len) in [(64, 1000), (65, 777), (16, 8)] {
            let mut w = WelchMatrix::new(3, nperseg, 50.0);
            for t in 0..len {
                let x = t as f64;
                w.push(&[
                    (0.3 * x).sin(),
                    (0.07 * x).cos() + 0.5,
                    (0.3 * x).sin() * x.sqrt(),
                ]);
            }
            let whole = w.finish();
            let mut seen = Vec::new();
            let averages = w.finish_by_bin(whole.bins() - 2, |k, row| {
                assert_eq!(row, whole.bin(k), "nperseg {nperseg}, bin {k}");
                seen.push(k);
            });
            assert_eq!(averages, whole.averages);
            assert_eq!(seen, (0..whole.bins() - 2).collect::<Vec<_>>());
        }
    }

    /// The even-length route writes realfft's spectrum bit for bit: realfft itself, on the
    /// same windowed segment, is the reference; and its split at an odd ring position (where
    /// the mean is taken over a copy) changes nothing.
    #[test]
    fn even_transform_is_realfft_bit_for_bit() {
        let mut state = 0x2545_F491_4F6C_DD1Du64;
        for n in [16, 18, 30, 256, 4096] {
            let x: Vec<f64> = (0..n)
                .map(|_| {
                    state ^= state << 13;
                    state ^= state >> 7;
                    state ^= state << 17;
                    (state >> 11) as f64 / (1u64 << 53) as f64 + 3.0
                })
                .collect();
            let window = hann(n);
            let mean = sum(&x) / n as f64;
            let mut segment: Vec<f64> =
                x.iter().zip(&window).map(|(v, w)| (v - mean) * w).collect();
            let fft = RealFftPlanner::<f64>::new().plan_fft_forward(n);
            let mut expected = fft.make_output_vec();
            fft.process(&mut segment, &mut expected).unwrap();
            {
                let mut transform = Transform::new(n);
                let (mut re, mut im) = (vec![0.0; n / 2 + 1], vec![0.0; n / 2 + 1]);
                transform.run(&x, &window, &mut re, &mut im);
                for (k, z) in expected.iter().enumerate() {
                    assert_eq!(re[k].to_bits(), z.re.to_bits(), "n {n} bin {k} re");
                    assert_eq!(im[k].to_bits(), z.im.to_bits(), "n {n} bin {k} im");
                }
            }
        }
    }
}
