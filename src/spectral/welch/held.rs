//! The samples of the segments not yet transformed, one row a channel.

use super::BATCH;

/// Samples held until their segments are transformed, channel by channel: channel c's
/// sample t at `samples[c * stride + t]`, for t < `filled`.
#[derive(Debug, Clone)]
pub(super) struct Held {
    pub(super) samples: Vec<f64>,
    /// `capacity` rounded up to whole cache lines, plus one line: with channels a power of
    /// two apart, every sample's stores would fall in one L1 set.
    pub(super) stride: usize,
    /// Samples a channel holds when [`BATCH`] segments are complete: N + (BATCH − 1)·step.
    pub(super) capacity: usize,
    pub(super) filled: usize,
}

impl Held {
    pub(super) fn new(channels: usize, nperseg: usize) -> Self {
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
    pub(super) fn column(&self, c: usize, start: usize, n: usize) -> &[f64] {
        &self.samples[c * self.stride + start..][..n]
    }

    /// Sets channel c's next sample.
    #[inline(always)]
    pub(super) fn put(&mut self, c: usize, x: f64) {
        self.samples[c * self.stride + self.filled] = x;
    }

    /// Writes the next `n` samples of each of `channels`, `fill(c, row)` writing channel c's
    /// (`n` at most the room left); the caller moves `filled` on past them.
    #[inline(always)]
    pub(super) fn put_run(
        &mut self,
        channels: &[usize],
        n: usize,
        fill: impl Fn(usize, &mut [f64]),
    ) {
        for &c in channels {
            fill(c, self.row_mut(c, n));
        }
    }

    /// Channel c's next `n` samples, to be written (`n` at most the room left).
    #[inline(always)]
    pub(super) fn row_mut(&mut self, c: usize, n: usize) -> &mut [f64] {
        debug_assert!(self.filled + n <= self.capacity);
        &mut self.samples[c * self.stride + self.filled..][..n]
    }

    /// Moves on to the next sample; true when the segments held are complete.
    #[inline(always)]
    pub(super) fn advance(&mut self) -> bool {
        self.filled += 1;
        self.filled == self.capacity
    }

    /// Drops the first `keep` samples of every channel, moving up the rest of those `held`
    /// says (the others' samples are not read again).
    pub(super) fn drop_first(&mut self, keep: usize, held: &[bool]) {
        for c in (0..held.len()).filter(|&c| held[c]) {
            let row = c * self.stride;
            self.samples.copy_within(row + keep..row + self.filled, row);
        }
        self.filled -= keep;
    }
}
