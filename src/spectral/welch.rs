//! Welch's cross-spectral matrix of several channels, computed streaming (MODEL.md §7).
//!
//! Conventions are scipy.signal's `welch`/`csd` defaults but for the segment length: periodic
//! Hann window, 50 % overlap (step = nperseg − ⌊nperseg/2⌋), each segment's mean removed,
//! density scaling 1/(fs Σw²), one-sided (every bin but DC and, for even nperseg, Nyquist
//! doubled), mean over segments, S_ij = mean of conj(Xᵢ)·Xⱼ × scale. Samples after the last
//! whole segment are left out, as scipy does.
//!
//! **Memory bound.** For C channels and segment length N the estimator holds the ring buffer
//! (C·N f64), the spectra of the last [`BATCH`] segments (4·C·(N/2+1) complex), the upper
//! triangle of the matrix (C(C+1)/2·(N/2+1) complex) and the FFT's buffers (3·N/2 complex):
//! O(C²·N), independent of the record's length. For the job's 9 channels and N = 4096 that is
//! about 3.0 MB.

use std::mem::take;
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
    /// `matrix[bin][i * channels + j]` = S_ij (units² / Hz); Hermitian, S_ji = conj(S_ij).
    pub matrix: Vec<Vec<Complex64>>,
}

impl CrossSpectra {
    /// Number of bins, N/2 + 1.
    pub fn bins(&self) -> usize {
        self.matrix.len()
    }

    /// Frequency of bin k (Hz).
    pub fn frequency_hz(&self, k: usize) -> f64 {
        k as f64 * self.fs_hz / self.nperseg as f64
    }

    /// S_ij at bin k.
    pub fn get(&self, k: usize, i: usize, j: usize) -> Complex64 {
        self.matrix[k][i * self.channels + j]
    }
}

/// The streaming estimator: fed one sample vector at a time, it transforms each full segment
/// as it completes and keeps only the running sums.
pub struct WelchMatrix {
    channels: usize,
    nperseg: usize,
    step: usize,
    fs_hz: f64,
    window: Vec<f64>,
    /// Ring buffer, channel-major: `ring[c * stride + slot]`.
    ring: Vec<f64>,
    /// nperseg rounded up to whole cache lines, plus one line: with channels a power of two
    /// apart, every sample's stores would fall in one L1 set.
    stride: usize,
    /// Next slot to write; also the oldest sample once the ring is full.
    head: usize,
    /// Samples still to come before the next segment is complete.
    until_segment: usize,
    transform: Transform,
    /// The spectra of the last [`BATCH`] segments, split into real and imaginary parts so
    /// that the accumulation loops vectorise: segment s's channel c at `re[s * channels + c]`.
    re: Vec<Vec<f64>>,
    im: Vec<Vec<f64>>,
    /// Segments transformed but not yet in the sums.
    pending: usize,
    /// Upper-triangle sums of conj(Xᵢ)Xⱼ, pair p = (i, j ≥ i) in row order.
    sum_re: Vec<Vec<f64>>,
    sum_im: Vec<Vec<f64>>,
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

impl WelchMatrix {
    /// `channels` ≥ 1 series sampled at `fs_hz`, segments of `nperseg` ≥ 2 samples.
    pub fn new(channels: usize, nperseg: usize, fs_hz: f64) -> Self {
        assert!(channels >= 1 && nperseg >= 2, "validated by the caller");
        let bins = nperseg / 2 + 1;
        let pairs = channels * (channels + 1) / 2;
        let stride = nperseg.div_ceil(8) * 8 + 8;
        Self {
            channels,
            nperseg,
            step: nperseg - nperseg / 2,
            fs_hz,
            window: hann(nperseg),
            ring: vec![0.0; channels * stride],
            stride,
            head: 0,
            until_segment: nperseg,
            transform: Transform::new(nperseg),
            re: vec![vec![0.0; bins]; BATCH * channels],
            im: vec![vec![0.0; bins]; BATCH * channels],
            pending: 0,
            sum_re: vec![vec![0.0; bins]; pairs],
            sum_im: vec![vec![0.0; bins]; pairs],
            segments: 0,
            live: vec![false; channels],
            transformed: vec![false; channels],
        }
    }

    pub fn channels(&self) -> usize {
        self.channels
    }

    /// Forgets every sample seen, keeping the FFT plan and the buffers.
    pub fn reset(&mut self) {
        self.head = 0;
        self.until_segment = self.nperseg;
        self.segments = 0;
        self.pending = 0;
        self.live.fill(false);
        self.transformed.fill(false);
        for s in self.sum_re.iter_mut().chain(self.sum_im.iter_mut()) {
            s.fill(0.0);
        }
    }

    /// Segments completed so far.
    pub fn segments(&self) -> usize {
        self.segments
    }

    /// Appends one sample of every channel.
    #[inline]
    pub fn push(&mut self, sample: &[f64]) {
        debug_assert_eq!(sample.len(), self.channels);
        for (c, &x) in sample.iter().enumerate() {
            self.ring[c * self.stride + self.head] = x;
        }
        self.head += 1;
        if self.head == self.nperseg {
            self.head = 0;
        }
        // A countdown rather than `seen % step`, which divided at every sample.
        self.until_segment -= 1;
        if self.until_segment == 0 {
            self.until_segment = self.step;
            self.transform_segment();
        }
    }

    /// Appends a chunk of samples, `chunk[t][c]`.
    pub fn push_chunk<S: AsRef<[f64]>>(&mut self, chunk: &[S]) {
        for s in chunk {
            self.push(s.as_ref());
        }
    }

    fn transform_segment(&mut self) {
        let n = self.nperseg;
        let slot = self.pending * self.channels;
        // A channel that came alive in this batch had no spectra in its earlier segments:
        // zeros, as its transforms would have been.
        for c in 0..self.channels {
            // Only a channel still asleep is looked at: the ring holds the whole segment.
            if !self.live[c] {
                self.live[c] = self.ring[c * self.stride..][..n].iter().any(|&x| x != 0.0);
            }
            if self.live[c] && !self.transformed[c] {
                for s in 0..self.pending {
                    self.re[s * self.channels + c].fill(0.0);
                    self.im[s * self.channels + c].fill(0.0);
                }
            }
        }
        self.transformed.copy_from_slice(&self.live);
        for c in (0..self.channels).filter(|&c| self.live[c]) {
            let ring = &self.ring[c * self.stride..][..n];
            // Oldest first: the ring from head to its end, then from its start to head.
            let (newer, older) = ring.split_at(self.head);
            let (re, im) = (&mut self.re[slot + c], &mut self.im[slot + c]);
            self.transform.run(older, newer, &self.window, re, im);
        }
        self.segments += 1;
        self.pending += 1;
        if self.pending == BATCH {
            // The sums are moved out for the pass so that `pending()` may borrow the rest.
            let (mut sum_re, mut sum_im) = (take(&mut self.sum_re), take(&mut self.sum_im));
            accumulate(&self.pending(), &mut sum_re, &mut sum_im);
            (self.sum_re, self.sum_im) = (sum_re, sum_im);
            self.pending = 0;
        }
    }

    fn pending(&self) -> Pending<'_> {
        Pending {
            re: &self.re,
            im: &self.im,
            channels: self.channels,
            segments: self.pending,
            live: &self.transformed,
        }
    }

    /// The averaged, scaled matrix of the segments so far.
    pub fn finish(&self) -> CrossSpectra {
        let c = self.channels;
        let bins = self.nperseg / 2 + 1;
        let wsum: f64 = self.window.iter().map(|w| w * w).sum();
        let scale = 1.0 / (self.fs_hz * wsum);
        let averages = self.segments.max(1) as f64;
        let nyquist_doubled = self.nperseg % 2 == 1;
        // The segments still waiting for a whole batch, added to a copy of the sums.
        let (mut sum_re, mut sum_im) = (self.sum_re.clone(), self.sum_im.clone());
        accumulate(&self.pending(), &mut sum_re, &mut sum_im);
        let mut matrix = vec![vec![Complex64::new(0.0, 0.0); c * c]; bins];
        for (k, row) in matrix.iter_mut().enumerate() {
            let one_sided = if k == 0 || (k == bins - 1 && !nyquist_doubled) {
                1.0
            } else {
                2.0
            };
            let factor = scale * one_sided / averages;
            let mut p = 0;
            for i in 0..c {
                for j in i..c {
                    let z = Complex64::new(sum_re[p][k], sum_im[p][k]) * factor;
                    row[i * c + j] = z;
                    row[j * c + i] = z.conj();
                    p += 1;
                }
            }
        }
        CrossSpectra {
            channels: c,
            nperseg: self.nperseg,
            fs_hz: self.fs_hz,
            averages: self.segments,
            matrix,
        }
    }
}

/// One segment's real FFT, from the ring's two halves to the split spectrum.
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

    /// The spectrum of the segment `older` ++ `newer`, its mean removed and windowed, into
    /// `re`, `im` (N/2 + 1 bins each).
    fn run(
        &mut self,
        older: &[f64],
        newer: &[f64],
        window: &[f64],
        re: &mut [f64],
        im: &mut [f64],
    ) {
        match self {
            Self::Even {
                fft,
                twiddles_re,
                twiddles_im,
                pairs,
                output,
                scratch,
            } => {
                window_into(older, newer, window, as_reals(pairs));
                fft.process_outofplace_with_scratch(pairs, output, scratch);
                untangle(output, twiddles_re, twiddles_im, re, im);
            }
            Self::Odd {
                fft,
                segment,
                output,
                scratch,
            } => {
                window_into(older, newer, window, segment);
                fft.process_with_scratch(segment, output, scratch)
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

/// `out` = (x − mean)·w over the segment `older` ++ `newer`, the mean being
/// [`sum`] of the segment over its length.
fn window_into(older: &[f64], newer: &[f64], window: &[f64], out: &mut [f64]) {
    let n = out.len();
    let mean = if older.len().is_multiple_of(8) {
        sum_of_two(older, newer) / n as f64
    } else {
        out[..older.len()].copy_from_slice(older);
        out[older.len()..].copy_from_slice(newer);
        sum(out) / n as f64
    };
    let (w_old, w_new) = window.split_at(older.len());
    let (o_old, o_new) = out.split_at_mut(older.len());
    for ((o, &x), &w) in o_old.iter_mut().zip(older).zip(w_old) {
        *o = (x - mean) * w;
    }
    for ((o, &x), &w) in o_new.iter_mut().zip(newer).zip(w_new) {
        *o = (x - mean) * w;
    }
}

/// realfft's twiddle pass for even N, from the N/2-point complex FFT `z` of the samples in
/// pairs to bins 0 … N/2 written split: with Z = z[k], Z' = z[N/2 − k], s = Z + Z',
/// d = Z − Z', t = 0.5·e^(−2πik/N),
/// X[k] = (½s.re + s.im·t.re + d.re·t.im) + i(½d.im + s.im·t.im − d.re·t.re) and X[N/2 − k]
/// the same two terms subtracted the other way.
fn untangle(z: &[Complex64], t_re: &[f64], t_im: &[f64], re: &mut [f64], im: &mut [f64]) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU supports AVX-512F, checked just above.
            unsafe { untangle_avx512(z, t_re, t_im, re, im) };
            return;
        }
    }
    untangle_portable(z, t_re, t_im, re, im);
}

/// The same pass compiled for AVX-512F (no FMA: the same bits).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn untangle_avx512(
    z: &[Complex64],
    t_re: &[f64],
    t_im: &[f64],
    re: &mut [f64],
    im: &mut [f64],
) {
    untangle_portable(z, t_re, t_im, re, im);
}

#[inline(always)]
fn untangle_portable(z: &[Complex64], t_re: &[f64], t_im: &[f64], re: &mut [f64], im: &mut [f64]) {
    let half = z.len();
    re[0] = z[0].re + z[0].im;
    im[0] = 0.0;
    re[half] = z[0].re - z[0].im;
    im[half] = 0.0;
    let pairs = (half - 1) / 2;
    // k runs up over z[k] and the low bins while half − k runs down over z[half − k] and the
    // high bins: iterators rather than indices, which left a bounds check in every step.
    let (lo_re, hi_re) = re[1..half].split_at_mut(pairs);
    let (lo_im, hi_im) = im[1..half].split_at_mut(pairs);
    let skip = hi_re.len() - pairs;
    let low = z[1..=pairs].iter().zip(lo_re).zip(lo_im.iter_mut());
    let high = z[half - pairs..half]
        .iter()
        .rev()
        .zip(hi_re[skip..].iter_mut().rev())
        .zip(hi_im[skip..].iter_mut().rev());
    let twiddles = t_re[..pairs].iter().zip(&t_im[..pairs]);
    for (((out, r_lo), i_lo), (((rev, r_hi), i_hi), (&tr, &ti))) in low.zip(high.zip(twiddles)) {
        let (sum_re, sum_im) = (out.re + rev.re, out.im + rev.im);
        let (diff_re, diff_im) = (out.re - rev.re, out.im - rev.im);
        let half_sum_re = 0.5 * sum_re;
        let half_diff_im = 0.5 * diff_im;
        let twiddled_re = sum_im * tr + diff_re * ti;
        let twiddled_im = sum_im * ti - diff_re * tr;
        *r_lo = half_sum_re + twiddled_re;
        *i_lo = half_diff_im + twiddled_im;
        *r_hi = half_sum_re - twiddled_re;
        *i_hi = twiddled_im - half_diff_im;
    }
    if half.is_multiple_of(2) {
        // The centre bin, N/4, pairs with itself.
        let centre = z[half / 2];
        re[half / 2] = centre.re;
        im[half / 2] = -centre.im;
    }
}

/// A sum of f64 in eight interleaved partial sums: a fixed order (so reproducible) that does
/// not wait on one addition's latency per element.
fn sum(x: &[f64]) -> f64 {
    sum_of_two(&[], x)
}

/// [`sum`] of `a` ++ `b` without joining them, for `a.len()` a multiple of eight (so that
/// every element lands in the partial sum it would have in the joined slice).
fn sum_of_two(a: &[f64], b: &[f64]) -> f64 {
    debug_assert_eq!(a.len() % 8, 0);
    let mut lanes = [0.0f64; 8];
    add_chunks(&mut lanes, a);
    let rest = add_chunks(&mut lanes, b);
    let mut total = combine(&lanes);
    for &r in rest {
        total += r;
    }
    total
}

/// Adds x's whole chunks of eight into `lanes`; returns what is left over.
fn add_chunks<'a>(lanes: &mut [f64; 8], x: &'a [f64]) -> &'a [f64] {
    let chunks = x.chunks_exact(8);
    let rest = chunks.remainder();
    for c in chunks {
        for l in 0..8 {
            lanes[l] += c[l];
        }
    }
    rest
}

fn combine(lanes: &[f64; 8]) -> f64 {
    ((lanes[0] + lanes[4]) + (lanes[1] + lanes[5]))
        + ((lanes[2] + lanes[6]) + (lanes[3] + lanes[7]))
}

/// Segments whose spectra are kept and added to the sums in one pass: the pass is limited by
/// moving the sums (45 pairs × 2049 bins × 16 bytes, 1.5 MB) through the cache, so doing it
/// once per four segments quarters that; in a batch of eight jobs, whose sums do not fit the
/// L2 together, four was faster than two, and eight no faster than four while holding more.
const BATCH: usize = 4;

/// Bins per block: a block's spectra (4 segments × 9 channels × 2 × 128 f64, 74 KB) stay in
/// L2, and each sum's block in L1, while all 45 pairs read them; each sum is loaded and
/// stored once per block.
const BLOCK: usize = 128;

/// The spectra of `segments` consecutive segments, segment s's channel c at
/// `re[s * channels + c]`.
struct Pending<'a> {
    re: &'a [Vec<f64>],
    im: &'a [Vec<f64>],
    channels: usize,
    segments: usize,
    /// The channels transformed; pairs with any other are left out.
    live: &'a [bool],
}

/// sum_ij += conj(Xᵢ)·Xⱼ for every pair i ≤ j, over all bins and the pending segments in
/// order: each sum sees the same additions in the same order as when segments are added one
/// at a time.
fn accumulate(pending: &Pending<'_>, sum_re: &mut [Vec<f64>], sum_im: &mut [Vec<f64>]) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU supports AVX-512F, checked just above.
            unsafe { accumulate_avx512(pending, sum_re, sum_im) };
            return;
        }
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2, checked just above.
            unsafe { accumulate_avx2(pending, sum_re, sum_im) };
            return;
        }
    }
    accumulate_portable(pending, sum_re, sum_im);
}

/// The same loop compiled for AVX-512F, without FMA like the others.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn accumulate_avx512(p: &Pending<'_>, sum_re: &mut [Vec<f64>], sum_im: &mut [Vec<f64>]) {
    accumulate_portable(p, sum_re, sum_im);
}

/// The same loop compiled for AVX2. No FMA is enabled, so the results are the portable
/// path's bit for bit (LLVM does not contract a·b + c without it being asked to).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn accumulate_avx2(p: &Pending<'_>, sum_re: &mut [Vec<f64>], sum_im: &mut [Vec<f64>]) {
    accumulate_portable(p, sum_re, sum_im);
}

#[inline(always)]
fn accumulate_portable(p: &Pending<'_>, sum_re: &mut [Vec<f64>], sum_im: &mut [Vec<f64>]) {
    if p.segments == BATCH {
        accumulate_segments::<BATCH>(p, 0, sum_re, sum_im);
    } else {
        for s in 0..p.segments {
            accumulate_segments::<1>(p, s, sum_re, sum_im);
        }
    }
}

/// Adds the S segments from `first` on, block by block of bins.
#[inline(always)]
fn accumulate_segments<const S: usize>(
    p: &Pending<'_>,
    first: usize,
    sum_re: &mut [Vec<f64>],
    sum_im: &mut [Vec<f64>],
) {
    let c = p.channels;
    let bins = sum_re[0].len();
    let at = |s: usize, ch: usize| (first + s) * c + ch;
    let whole = bins / BLOCK * BLOCK;
    let live = |ch: usize| p.live[ch];
    for start in (0..whole).step_by(BLOCK) {
        let mut pair = 0;
        for i in 0..c {
            if !live(i) {
                pair += c - i;
                continue;
            }
            let ar: [&[f64; BLOCK]; S] = std::array::from_fn(|s| fixed(&p.re[at(s, i)], start));
            let ai: [&[f64; BLOCK]; S] = std::array::from_fn(|s| fixed(&p.im[at(s, i)], start));
            for j in i..c {
                if !live(j) {
                    pair += 1;
                    continue;
                }
                let br: [&[f64; BLOCK]; S] = std::array::from_fn(|s| fixed(&p.re[at(s, j)], start));
                let bi: [&[f64; BLOCK]; S] = std::array::from_fn(|s| fixed(&p.im[at(s, j)], start));
                let sr = fixed_mut(&mut sum_re[pair], start);
                let si = fixed_mut(&mut sum_im[pair], start);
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
    // The bins after the last whole block (one, for a power-of-two nperseg).
    for k in whole..bins {
        let mut pair = 0;
        for i in 0..c {
            for j in i..c {
                if !(live(i) && live(j)) {
                    pair += 1;
                    continue;
                }
                for s in 0..S {
                    let (a, b) = (at(s, i), at(s, j));
                    let (ar, ai, br, bi) = (p.re[a][k], p.im[a][k], p.re[b][k], p.im[b][k]);
                    sum_re[pair][k] += ar * br + ai * bi;
                    sum_im[pair][k] += ar * bi - ai * br;
                }
                pair += 1;
            }
        }
    }
}

fn fixed(v: &[f64], start: usize) -> &[f64; BLOCK] {
    v[start..start + BLOCK].try_into().expect("a whole block")
}

fn fixed_mut(v: &mut [f64], start: usize) -> &mut [f64; BLOCK] {
    (&mut v[start..start + BLOCK])
        .try_into()
        .expect("a whole block")
}

/// The same estimate from a whole record held in memory, `record[c]` the series of channel c:
/// the reference the streaming estimator is tested against.
pub fn welch_record(record: &[Vec<f64>], nperseg: usize, fs_hz: f64) -> CrossSpectra {
    let mut w = WelchMatrix::new(record.len(), nperseg, fs_hz);
    let len = record.iter().map(Vec::len).min().unwrap_or(0);
    let step = w.step;
    let mut start = 0;
    while start + nperseg <= len {
        for (c, series) in record.iter().enumerate() {
            w.ring[c * w.stride..][..nperseg].copy_from_slice(&series[start..start + nperseg]);
        }
        w.head = 0;
        w.transform_segment();
        start += step;
    }
    w.finish()
}

/// About the bytes [`welch_record`] and then [`condition`](super::condition) take for
/// `channels` series at `nperseg`: the estimator's sums of the c(c+1)/2 pairs, the spectral
/// matrix and the conditioning's transfer functions (c² per bin each, the terms that grow with
/// columns²), and the buffers linear in c. Saturates rather than overflows, so a count that
/// could never be allocated still compares as too large.
pub fn analysis_bytes(channels: usize, nperseg: usize) -> u64 {
    let c = channels as u64;
    let bins = (nperseg / 2 + 1) as u64;
    let square = c.saturating_mul(c).saturating_mul(bins);
    let pairs = (c.saturating_mul(c.saturating_add(1)) / 2).saturating_mul(bins);
    let sums = pairs.saturating_mul(2 * 8);
    let matrix = square.saturating_mul(16);
    let transfer = square.saturating_mul(16);
    let linear = c
        .saturating_mul(bins)
        .saturating_mul((2 * BATCH as u64 + 4) * 8)
        .saturating_add(c.saturating_mul(nperseg as u64 + 16).saturating_mul(8));
    sums.saturating_add(matrix)
        .saturating_add(transfer)
        .saturating_add(linear)
}

#[cfg(test)]
mod tests {
    use super::*;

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
            for split in [0, n / 2, 3] {
                let mut transform = Transform::new(n);
                let (mut re, mut im) = (vec![0.0; n / 2 + 1], vec![0.0; n / 2 + 1]);
                transform.run(&x[..split], &x[split..], &window, &mut re, &mut im);
                for (k, z) in expected.iter().enumerate() {
                    assert_eq!(
                        re[k].to_bits(),
                        z.re.to_bits(),
                        "n {n} split {split} bin {k} re"
                    );
                    assert_eq!(
                        im[k].to_bits(),
                        z.im.to_bits(),
                        "n {n} split {split} bin {k} im"
                    );
                }
            }
        }
    }
}
