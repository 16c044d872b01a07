//! Spectral analysis (MODEL.md §7, paper eqs 42–44): which input drives the heat flux.
//!
//! [`welch`] estimates the cross-spectral matrix of the inputs and the output while a job runs;
//! [`conditioning`] removes the inputs from one another in order and reduces the partial
//! coherences to min, max and RMS; [`HeatCoherence`] is the job's observer that ties them to the
//! model's channels.

pub mod conditioning;
pub mod welch;

pub use conditioning::{CoherenceSummary, Conditioning, Reduction, condition};
pub use welch::{CrossSpectra, WelchMatrix, analysis_bytes, welch_record};

use crate::integrate::{Observer, Sample};
use crate::lanes::Real;

/// The job's inputs in conditioning order (CONTRACT.md), the output (the heat flux P) after.
pub const INPUTS: [&str; 8] = [
    "x0", "y0", "z0", "roll0", "pitch0", "yaw0", "f_in", "torque",
];

/// The observer that feeds x₀ … ψ₀, F_in, M and P at every tₙ into a Welch matrix.
#[derive(Debug)]
pub struct HeatCoherence {
    welch: WelchMatrix,
}

impl HeatCoherence {
    /// Segments of `nperseg` samples of a job with step `dt_s`.
    pub fn new(nperseg: usize, dt_s: f64) -> Self {
        Self {
            welch: WelchMatrix::new(INPUTS.len() + 1, nperseg, 1.0 / dt_s),
        }
    }

    /// Like [`new`](Self::new), but reusing the estimator of an earlier job when it has the
    /// same shape: its FFT plan and its 2.5 MB of buffers, which a sweep would otherwise
    /// plan and allocate (and fault in) for every job.
    pub fn reuse(earlier: Option<Self>, nperseg: usize, dt_s: f64) -> Self {
        match earlier {
            Some(mut c) if c.welch.fits(INPUTS.len() + 1, nperseg, 1.0 / dt_s) => {
                c.welch.reset();
                c
            }
            _ => Self::new(nperseg, dt_s),
        }
    }

    /// The cross-spectral matrix of what was seen.
    pub fn spectra(&self) -> CrossSpectra {
        self.welch.finish()
    }

    /// The conditioned spectra, bin by bin (for pictures of γ²(f)).
    pub fn conditioning(&self) -> Conditioning {
        condition(&self.welch.finish())
    }

    /// The partial and multiple coherences of the heat flux with the eight inputs.
    pub fn summary(&self) -> CoherenceSummary {
        let s = self.welch.finish();
        condition(&s).summary(&INPUTS, s.nperseg, s.averages)
    }
}

impl HeatCoherence {
    /// Feeds lane `lane` of a (batch's) sample.
    #[inline(always)]
    pub fn observe_lane<V: Real>(&mut self, s: &Sample<'_, V>, lane: usize) {
        let q0 = &s.frame.q0;
        self.welch.push(&[
            q0[0].lane(lane),
            q0[1].lane(lane),
            q0[2].lane(lane),
            q0[3].lane(lane),
            q0[4].lane(lane),
            q0[5].lane(lane),
            s.loads.f_in_n.lane(lane),
            s.loads.torque_nm.lane(lane),
            s.rates.power_w.lane(lane),
        ]);
    }
}

impl Observer for HeatCoherence {
    #[inline(always)]
    fn observe(&mut self, s: &Sample<'_>) {
        self.observe_lane(s, 0);
    }
}
