//! One pass of the estimators of a batch: the segments held are transformed and added to the
//! sums.

use std::cell::RefCell;

use super::WelchMatrix;
use super::sums::{Pending, accumulate};
use super::together::Common;

/// Segments transformed together and added to the sums in one pass: the pass is limited by
/// moving the sums through the cache, so doing it once per four segments quarters that, while
/// four segments' spectra (1.2 MB for the job's nine channels) still fit the L2 with the
/// block of sums being added to.
pub(super) const BATCH: usize = 4;

thread_local! {
    /// The spectra of the segments of one [`WelchMatrix::flush`], segment s's channel c at
    /// `(s * channels + c) * 2 * lane` (real parts, then imaginary parts). A flush adds every
    /// one of them to its sums before it returns, so no estimator's spectra outlive it, and
    /// the estimators of a thread share the buffer: a batch's eight jobs, flushing in turn,
    /// find it in L2 rather than each fetching a buffer of its own.
    static SPECTRA: RefCell<Vec<f64>> = const { RefCell::new(Vec::new()) };
}

/// [`flush_together`](super::flush_together), or one estimator's flush without a `common`.
pub(super) fn flush_group(group: &mut [&mut WelchMatrix], mut common: Option<&mut Common>) {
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
pub(super) fn pair_mask(channels: usize, wanted: impl Fn(usize, usize) -> bool) -> Vec<bool> {
    (0..channels)
        .flat_map(|i| (i..channels).map(move |j| (i, j)))
        .map(|(i, j)| wanted(i, j))
        .collect()
}
