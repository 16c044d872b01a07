//! Welch's cross-spectral matrix of several channels, computed streaming (MODEL.md §7).
//!
//! Conventions are scipy.signal's `welch`/`csd` defaults but for the segment length: periodic
//! Hann window, 50 % overlap (step = nperseg − ⌊nperseg/2⌋), each segment's mean removed,
//! density scaling 1/(fs Σw²), one-sided (every bin but DC and, for even nperseg, Nyquist
//! doubled), mean over segments, S_ij = mean of conj(Xᵢ)·Xⱼ × scale. Samples after the last
//! whole segment are left out, as scipy does.
//!
//! **Memory bound.** For C channels and segment length N the estimator holds the ring buffer
//! (C·N f64), one spectrum per channel (C·(N/2+1) complex), the upper triangle of the matrix
//! (C(C+1)/2·(N/2+1) complex) and the FFT's scratch: O(C²·N), independent of the record's
//! length. For the job's 9 channels and N = 4096 that is about 1.9 MB.

use std::sync::Arc;

use realfft::num_complex::Complex64;
use realfft::{RealFftPlanner, RealToComplex};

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
    /// Ring buffer, channel-major: `ring[c * nperseg + slot]`.
    ring: Vec<f64>,
    /// Next slot to write; also the oldest sample once the ring is full.
    head: usize,
    seen: u64,
    fft: Arc<dyn RealToComplex<f64>>,
    segment: Vec<f64>,
    spectrum: Vec<Complex64>,
    scratch: Vec<Complex64>,
    /// Per channel, the current segment's spectrum split into real and imaginary parts, so
    /// that the accumulation loops vectorise.
    re: Vec<Vec<f64>>,
    im: Vec<Vec<f64>>,
    /// Upper-triangle sums of conj(Xᵢ)Xⱼ, pair p = (i, j ≥ i) in row order.
    sum_re: Vec<Vec<f64>>,
    sum_im: Vec<Vec<f64>>,
    segments: usize,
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
        let fft = RealFftPlanner::<f64>::new().plan_fft_forward(nperseg);
        let pairs = channels * (channels + 1) / 2;
        Self {
            channels,
            nperseg,
            step: nperseg - nperseg / 2,
            fs_hz,
            window: hann(nperseg),
            ring: vec![0.0; channels * nperseg],
            head: 0,
            seen: 0,
            segment: fft.make_input_vec(),
            spectrum: fft.make_output_vec(),
            scratch: fft.make_scratch_vec(),
            fft,
            re: vec![vec![0.0; bins]; channels],
            im: vec![vec![0.0; bins]; channels],
            sum_re: vec![vec![0.0; bins]; pairs],
            sum_im: vec![vec![0.0; bins]; pairs],
            segments: 0,
        }
    }

    pub fn channels(&self) -> usize {
        self.channels
    }

    /// Whether this estimator has the given shape (and so can be [`reset`](Self::reset) and
    /// reused instead of planned and allocated anew).
    pub fn fits(&self, channels: usize, nperseg: usize, fs_hz: f64) -> bool {
        self.channels == channels && self.nperseg == nperseg && self.fs_hz == fs_hz
    }

    /// Forgets every sample seen, keeping the FFT plan and the buffers.
    pub fn reset(&mut self) {
        self.head = 0;
        self.seen = 0;
        self.segments = 0;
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
            self.ring[c * self.nperseg + self.head] = x;
        }
        self.head += 1;
        if self.head == self.nperseg {
            self.head = 0;
        }
        self.seen += 1;
        let n = self.nperseg as u64;
        if self.seen >= n && (self.seen - n) % self.step as u64 == 0 {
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
        let head = self.head;
        for c in 0..self.channels {
            let ring = &self.ring[c * n..(c + 1) * n];
            // Oldest first: the ring from head to its end, then from its start to head.
            self.segment[..n - head].copy_from_slice(&ring[head..]);
            self.segment[n - head..].copy_from_slice(&ring[..head]);
            let mean = sum(&self.segment) / n as f64;
            for (x, w) in self.segment.iter_mut().zip(&self.window) {
                *x = (*x - mean) * w;
            }
            self.fft
                .process_with_scratch(&mut self.segment, &mut self.spectrum, &mut self.scratch)
                .expect("buffers made by the plan have its sizes");
            let (re, im) = (&mut self.re[c], &mut self.im[c]);
            for ((r, i), z) in re.iter_mut().zip(im.iter_mut()).zip(&self.spectrum) {
                *r = z.re;
                *i = z.im;
            }
        }
        accumulate(&self.re, &self.im, &mut self.sum_re, &mut self.sum_im);
        self.segments += 1;
    }

    /// The averaged, scaled matrix of the segments so far.
    pub fn finish(&self) -> CrossSpectra {
        let c = self.channels;
        let bins = self.nperseg / 2 + 1;
        let wsum: f64 = self.window.iter().map(|w| w * w).sum();
        let scale = 1.0 / (self.fs_hz * wsum);
        let averages = self.segments.max(1) as f64;
        let nyquist_doubled = self.nperseg % 2 == 1;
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
                    let z = Complex64::new(self.sum_re[p][k], self.sum_im[p][k]) * factor;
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

/// A sum of f64 in eight interleaved partial sums: a fixed order (so reproducible) that does
/// not wait on one addition's latency per element.
fn sum(x: &[f64]) -> f64 {
    let mut lanes = [0.0f64; 8];
    let chunks = x.chunks_exact(8);
    let rest = chunks.remainder();
    for c in chunks {
        for l in 0..8 {
            lanes[l] += c[l];
        }
    }
    let mut total = ((lanes[0] + lanes[4]) + (lanes[1] + lanes[5]))
        + ((lanes[2] + lanes[6]) + (lanes[3] + lanes[7]));
    for &r in rest {
        total += r;
    }
    total
}

type Spectra = [Vec<f64>];

/// sum_ij += conj(Xᵢ)·Xⱼ for every pair i ≤ j, over all bins; `re[channel][bin]`.
fn accumulate(re: &Spectra, im: &Spectra, sum_re: &mut [Vec<f64>], sum_im: &mut [Vec<f64>]) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU supports AVX-512F, checked just above.
            unsafe { accumulate_avx512(re, im, sum_re, sum_im) };
            return;
        }
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2, checked just above.
            unsafe { accumulate_avx2(re, im, sum_re, sum_im) };
            return;
        }
    }
    accumulate_portable(re, im, sum_re, sum_im);
}

/// The same loop compiled for AVX-512F, without FMA like the others.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn accumulate_avx512(
    re: &Spectra,
    im: &Spectra,
    sum_re: &mut [Vec<f64>],
    sum_im: &mut [Vec<f64>],
) {
    accumulate_portable(re, im, sum_re, sum_im);
}

/// The same loop compiled for AVX2. No FMA is enabled, so the results are the portable
/// path's bit for bit (LLVM does not contract a·b + c without it being asked to).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn accumulate_avx2(
    re: &Spectra,
    im: &Spectra,
    sum_re: &mut [Vec<f64>],
    sum_im: &mut [Vec<f64>],
) {
    accumulate_portable(re, im, sum_re, sum_im);
}

#[inline(always)]
fn accumulate_portable(
    re: &Spectra,
    im: &Spectra,
    sum_re: &mut [Vec<f64>],
    sum_im: &mut [Vec<f64>],
) {
    let c = re.len();
    let mut p = 0;
    for i in 0..c {
        for j in i..c {
            let n = sum_re[p].len();
            let (ar, ai, br, bi) = (&re[i][..n], &im[i][..n], &re[j][..n], &im[j][..n]);
            let (sr, si) = (&mut sum_re[p][..n], &mut sum_im[p][..n]);
            for k in 0..n {
                // conj(a)·b = (ar·br + ai·bi) + i(ar·bi − ai·br)
                sr[k] += ar[k] * br[k] + ai[k] * bi[k];
                si[k] += ar[k] * bi[k] - ai[k] * br[k];
            }
            p += 1;
        }
    }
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
            w.ring[c * nperseg..(c + 1) * nperseg].copy_from_slice(&series[start..start + nperseg]);
        }
        w.head = 0;
        w.transform_segment();
        start += step;
    }
    w.finish()
}
