//! The dynamic-stiffness test a mount rig runs (docs/physics.md §11): one element alone, its
//! deformation driven d = d_s + X sin ωt about its static position d_s, integrated with RK4
//! until it has settled, then the first Fourier coefficient F₁ of its force over whole
//! cycles: |K*| = |F₁|/X, the loss angle arg(F₁/X), and the work per cycle ∮F dd.
//!
//! The rule, one (X, f) at a time:
//! - the step: a whole number N of steps per cycle, N ≥ [`MIN_STEPS_PER_CYCLE`], and h · r ≤
//!   [`MAX_STEP_RATE`] for the element's fastest rate r (RK4 is stable to h r ≈ 2.8, but at
//!   h r = 1 it takes 1 % of a fast oscillation's energy a step, at 0.5 a fortieth of that:
//!   the decoupler's stops ring at that rate when the plate strikes them);
//! - settling: whole cycles lasting at least [`SETTLE_TIMES`] times the slowest decay time of
//!   the element's states (a transient then has e⁻¹⁰ of its start left), at least
//!   [`MIN_SETTLE_CYCLES`], at most [`MAX_SETTLE_CYCLES`];
//! - measuring: [`MEASURE_CYCLES`] whole cycles; F₁ by the trapezoid rule on the N samples a
//!   cycle (exact for a periodic force's harmonics below N/2), ∮F dd and the heat as integrals
//!   carried by the same RK4 step.
//!
//! The drive and its rate are exact functions of time, taken from a table of sin and cos at
//! the half steps of one cycle.

use std::f64::consts::PI;

use super::{AxisElement, Element, MAX_STATES, States};

/// Fewest steps per cycle.
pub const MIN_STEPS_PER_CYCLE: usize = 256;
/// Largest step times the element's fastest rate.
pub const MAX_STEP_RATE: f64 = 0.5;
/// Settling lasts this many slowest decay times…
pub const SETTLE_TIMES: f64 = 10.0;
/// …and at least this many cycles…
pub const MIN_SETTLE_CYCLES: usize = 3;
/// …and at most this many.
pub const MAX_SETTLE_CYCLES: usize = 4000;
/// Cycles averaged once settled.
pub const MEASURE_CYCLES: usize = 2;

/// One test point: the drive and what the element answered.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point {
    /// Drive frequency f (Hz).
    pub frequency_hz: f64,
    /// Drive amplitude X (m).
    pub amplitude_m: f64,
    /// |K*| = |F₁|/X (N/m).
    pub stiffness_n_m: f64,
    /// arg(F₁/X) (°).
    pub loss_angle_deg: f64,
    /// ∮F dd, the work the drive does per cycle (J).
    pub energy_per_cycle_j: f64,
    /// The heat per cycle, rubber and fluid (J); equals the work once settled.
    pub heat_per_cycle_j: f64,
    /// Steps per cycle used.
    pub steps_per_cycle: usize,
    /// Cycles run before measuring.
    pub settle_cycles: usize,
}

/// Runs the test of `element` at `frequency_hz` and `amplitude_m` (both > 0) about the static
/// deformation `static_m`.
pub fn test_point(
    element: &AxisElement,
    static_m: f64,
    frequency_hz: f64,
    amplitude_m: f64,
) -> Point {
    let omega = 2.0 * PI * frequency_hz;
    let period = 1.0 / frequency_hz;
    let rate = element.fastest_rate(amplitude_m, omega);
    let n = MIN_STEPS_PER_CYCLE.max((period * rate / MAX_STEP_RATE).ceil() as usize);
    let settle = (SETTLE_TIMES * element.slowest_time_s() / period).ceil();
    let settle = (settle.min(MAX_SETTLE_CYCLES as f64) as usize).max(MIN_SETTLE_CYCLES);
    let drive = Drive::new(static_m, amplitude_m, omega, n);
    // One match here, so that the step loop is compiled for the kind.
    let (a, b, work, heat) = match element {
        AxisElement::Kelvin(e) => settle_and_measure(e, &drive, settle),
        AxisElement::Maxwell(e) => settle_and_measure(e, &drive, settle),
        AxisElement::Hydraulic(e) => settle_and_measure(e, &drive, settle),
    };
    Point {
        frequency_hz,
        amplitude_m,
        stiffness_n_m: a.hypot(b) / amplitude_m,
        loss_angle_deg: b.atan2(a).to_degrees(),
        energy_per_cycle_j: work / MEASURE_CYCLES as f64,
        heat_per_cycle_j: heat / MEASURE_CYCLES as f64,
        steps_per_cycle: n,
        settle_cycles: settle,
    }
}

/// `settle` cycles of `drive` from rest, then [`MEASURE_CYCLES`]: the first harmonic of the
/// force (a, b) in F ≈ a sin ωt + b cos ωt, and the work and the heat over the cycles measured.
fn settle_and_measure<E: Element<f64>>(
    element: &E,
    drive: &Drive,
    settle: usize,
) -> (f64, f64, f64, f64) {
    let n = drive.steps;
    let mut s = [0.0; MAX_STATES];
    for _ in 0..settle {
        for k in 0..n {
            drive.step::<E, false>(element, k, &mut s);
        }
    }
    let (mut sine, mut cosine, mut work, mut heat) = (0.0, 0.0, 0.0, 0.0);
    for _ in 0..MEASURE_CYCLES {
        for k in 0..n {
            let (d, v) = drive.at(2 * k);
            let f = element.force(d, v, &s);
            sine += f * drive.sin[2 * k];
            cosine += f * drive.cos[2 * k];
            let (w, q) = drive.step::<E, true>(element, k, &mut s);
            work += w;
            heat += q;
        }
    }
    // F ≈ a sin ωt + b cos ωt = Im((a + ib) e^{iωt}), and K* X = a + ib.
    let scale = 2.0 / (n * MEASURE_CYCLES) as f64;
    (sine * scale, cosine * scale, work, heat)
}

/// The drive d = d_s + X sin ωt, v = Xω cos ωt at the half steps of one cycle of N steps.
struct Drive {
    static_m: f64,
    amplitude_m: f64,
    omega: f64,
    /// The step (s).
    h: f64,
    /// Steps per cycle N.
    steps: usize,
    /// sin and cos of ωt at t = j h/2, j = 0 … 2N.
    sin: Vec<f64>,
    cos: Vec<f64>,
}

impl Drive {
    fn new(static_m: f64, amplitude_m: f64, omega: f64, steps: usize) -> Self {
        let (sin, cos) = (0..=2 * steps)
            .map(|j| (PI * j as f64 / steps as f64).sin_cos())
            .unzip();
        Drive {
            static_m,
            amplitude_m,
            omega,
            h: 2.0 * PI / (omega * steps as f64),
            steps,
            sin,
            cos,
        }
    }

    /// (d, v) at half step `j` of the cycle.
    #[inline(always)]
    fn at(&self, j: usize) -> (f64, f64) {
        (
            self.amplitude_m.mul_add(self.sin[j], self.static_m),
            self.amplitude_m * self.omega * self.cos[j],
        )
    }

    /// One RK4 step of the states from step `k` of the cycle; with `LEDGER`, returns the work
    /// ∫F v dt and the heat ∫P dt over it, integrated by the same stages (else zeros).
    #[inline(always)]
    fn step<E: Element<f64>, const LEDGER: bool>(
        &self,
        e: &E,
        k: usize,
        s: &mut States<f64>,
    ) -> (f64, f64) {
        let n = e.states();
        let h = self.h;
        let stage = |j: usize, s: &States<f64>| {
            let (d, v) = self.at(j);
            let rate = e.rates(d, v, s);
            if LEDGER {
                let work = e.force(d, v, s) * v;
                (rate, work, e.dissipation(d, v, s).total())
            } else {
                (rate, 0.0, 0.0)
            }
        };
        let along = |s: &States<f64>, r: &States<f64>, by: f64| {
            let mut out = *s;
            for i in 0..n {
                out[i] = r[i].mul_add(by, s[i]);
            }
            out
        };
        let (r1, w1, q1) = stage(2 * k, s);
        let (r2, w2, q2) = stage(2 * k + 1, &along(s, &r1, h / 2.0));
        let (r3, w3, q3) = stage(2 * k + 1, &along(s, &r2, h / 2.0));
        let (r4, w4, q4) = stage(2 * k + 2, &along(s, &r3, h));
        for i in 0..n {
            s[i] += h / 6.0 * (r1[i] + 2.0 * (r2[i] + r3[i]) + r4[i]);
        }
        (
            h / 6.0 * (w1 + 2.0 * (w2 + w3) + w4),
            h / 6.0 * (q1 + 2.0 * (q2 + q3) + q4),
        )
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// From rest, `cycles` of the drive at `amplitude_m` and 10 Hz: the work done equals the
    /// heat plus the energy stored at the end, to the integrator's accuracy.
    pub(crate) fn energy_closes(e: &AxisElement, amplitude_m: f64, cycles: f64) {
        let f = 10.0;
        // Fine enough that the decoupler's stops (h k_s-rate ≈ 0.07) are integrated closely.
        let n = 1 << 15;
        let drive = Drive::new(0.0, amplitude_m, 2.0 * PI * f, n);
        let mut s = [0.0; MAX_STATES];
        let (mut work, mut heat) = (0.0, 0.0);
        let steps = (cycles * n as f64) as usize;
        for i in 0..steps {
            let (w, q) = drive.step::<_, true>(e, i % n, &mut s);
            work += w;
            heat += q;
        }
        let (d, _) = drive.at(2 * (steps % n));
        let stored = e.stored_energy(d, &s);
        let scale = work.abs() + heat.abs() + stored.abs();
        assert!(heat > 0.0 && stored > 0.0, "{heat} {stored}");
        assert!(
            (work - heat - stored).abs() < 1e-7 * scale,
            "work {work}, heat {heat}, stored {stored}"
        );
    }
}
