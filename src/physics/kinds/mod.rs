//! Mount kinds (docs/physics.md §11): what a mount does along one of its local axes, as an
//! element that maps the deformation d(t) (m) and its rate v(t) (m/s), with the element's own
//! internal states, to a force (N), the power it dissipates (W) and the energy it stores (J).
//!
//! - [`Kelvin`](crate::physics::mounts::KelvinLaw): the paper's law, no states.
//! - [`Maxwell`]: rubber whose loss is spread over frequency, the Kelvin law plus Prony
//!   branches, one internal force each.
//! - [`Hydraulic`]: the Kelvin law of its rubber plus a fluid column between two chambers
//!   through an inertia track, with an optional decoupler plate.
//!
//! An element is written once over [`Real`], as the step is, so that the time integration can
//! carry its states in the RK4 state vector of one job or of a batch: the states are a fixed
//! array ([`States`]), their rates a pure function of (d, v, states), and force, dissipation and
//! stored energy pure functions too. Each kind also has its exact linear complex stiffness
//! K*(ω) as a plain function on `f64` ([`kelvin_stiffness`], [`Maxwell::complex_stiffness`],
//! [`Hydraulic::complex_stiffness`]) for the frequency-domain code.

mod hydraulic;
mod kelvin;
mod maxwell;
pub mod rig;

pub use hydraulic::{Decoupler, Hydraulic};
pub use kelvin::kelvin_stiffness;
pub use maxwell::{Branch, FitError, Maxwell, fit_loss_factor};

use realfft::num_complex::Complex64;

use crate::physics::mounts::KelvinLaw;
use crate::simd::Real;

/// Most internal states an element along one axis carries: eight Maxwell branches, or the
/// hydraulic mount's five (p₁, p₂, Q, Q_d, V_d).
pub const MAX_STATES: usize = 8;

/// An element's internal states, the first [`Element::states`] of them in use (the rest 0).
pub type States<V> = [V; MAX_STATES];

/// The power an element dissipates, split by where the heat appears (W).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Dissipation<V = f64> {
    /// In the rubber: k₁v² + k₂|v|³ and the Maxwell branches' Fⱼ²/(kⱼτⱼ).
    pub rubber_w: V,
    /// In the fluid of a hydraulic mount: R_t Q² + R_q|Q|³ + R_d Q_d².
    pub fluid_w: V,
}

impl<V: Real> Dissipation<V> {
    /// Rubber and fluid together (W).
    #[inline(always)]
    pub fn total(&self) -> V {
        self.rubber_w + self.fluid_w
    }
}

/// One mount axis' element: its states' rates and what it answers with at deformation `d` (m)
/// and rate `v` (m/s). The work the drive puts in, ∫F v dt, equals the dissipated energy plus
/// the change of the stored energy exactly (each implementation's tests check it).
pub trait Element<V: Real> {
    /// How many internal states it carries (≤ [`MAX_STATES`]).
    fn states(&self) -> usize;
    /// ṡ, the rate of each internal state.
    fn rates(&self, d: V, v: V, s: &States<V>) -> States<V>;
    /// The force on the mount's axis (N), positive resisting positive deformation.
    fn force(&self, d: V, v: V, s: &States<V>) -> V;
    /// The power dissipated (W).
    fn dissipation(&self, d: V, v: V, s: &States<V>) -> Dissipation<V>;
    /// The energy stored in the rubber's elasticity and the internal states (J).
    fn stored_energy(&self, d: V, s: &States<V>) -> V;
}

/// The kind of a mount (the model file's `mounts.<n>.kind`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MountKind {
    /// The paper's Kelvin law on every axis (default).
    #[default]
    Kelvin,
    /// Prony branches on every axis.
    Maxwell,
    /// A fluid column along the mount's w axis (local z), Kelvin rubber on u and v.
    Hydraulic,
}

impl MountKind {
    /// The name the model file uses.
    pub fn name(self) -> &'static str {
        match self {
            MountKind::Kelvin => "kelvin",
            MountKind::Maxwell => "maxwell",
            MountKind::Hydraulic => "hydraulic",
        }
    }
}

/// The element of one mount axis, any kind (one job's, in `f64`).
#[derive(Debug, Clone, PartialEq)]
pub enum AxisElement {
    Kelvin(KelvinLaw),
    Maxwell(Maxwell),
    Hydraulic(Hydraulic),
}

impl AxisElement {
    /// The element's kind.
    pub fn kind(&self) -> MountKind {
        match self {
            AxisElement::Kelvin(_) => MountKind::Kelvin,
            AxisElement::Maxwell(_) => MountKind::Maxwell,
            AxisElement::Hydraulic(_) => MountKind::Hydraulic,
        }
    }

    /// Whether the element is linear (c₂ = c₃ = k₂ = 0, no quadratic track loss, no
    /// decoupler): then [`complex_stiffness`](Self::complex_stiffness) is its exact answer.
    pub fn is_linear(&self) -> bool {
        let rubber = |l: &KelvinLaw| l.c2 == 0.0 && l.c3 == 0.0 && l.k2 == 0.0;
        match self {
            AxisElement::Kelvin(l) => rubber(l),
            AxisElement::Maxwell(m) => rubber(&m.rubber),
            AxisElement::Hydraulic(h) => {
                rubber(&h.rubber) && h.track_resistance_quadratic == 0.0 && h.decoupler.is_none()
            }
        }
    }

    /// K*(ω) of the element's linear part (N/m, complex) at `omega` (rad/s): c₂, c₃, k₂ and
    /// the quadratic track loss dropped, a decoupler locked.
    pub fn complex_stiffness(&self, omega: f64) -> Complex64 {
        match self {
            AxisElement::Kelvin(l) => kelvin_stiffness(l, omega),
            AxisElement::Maxwell(m) => m.complex_stiffness(omega),
            AxisElement::Hydraulic(h) => h.complex_stiffness(omega),
        }
    }

    /// The slowest decay time of the internal states (s), 0 without states; a neutral mode
    /// that moves no force (the decoupler plate's mean position) is left out.
    pub fn slowest_time_s(&self) -> f64 {
        match self {
            AxisElement::Kelvin(_) => 0.0,
            AxisElement::Maxwell(m) => m.slowest_time_s(),
            AxisElement::Hydraulic(h) => h.slowest_time_s(),
        }
    }

    /// An upper estimate of the fastest rate in the internal states (1/s) when driven at
    /// amplitude `amplitude_m` and `omega` (rad/s): the integrator's step is kept below its
    /// inverse.
    pub fn fastest_rate(&self, amplitude_m: f64, omega: f64) -> f64 {
        match self {
            AxisElement::Kelvin(_) => 0.0,
            AxisElement::Maxwell(m) => m.fastest_rate(),
            AxisElement::Hydraulic(h) => h.fastest_rate(amplitude_m, omega),
        }
    }
}

impl Element<f64> for AxisElement {
    fn states(&self) -> usize {
        match self {
            AxisElement::Kelvin(l) => l.states(),
            AxisElement::Maxwell(m) => m.states(),
            AxisElement::Hydraulic(h) => h.states(),
        }
    }

    #[inline(always)]
    fn rates(&self, d: f64, v: f64, s: &States<f64>) -> States<f64> {
        match self {
            AxisElement::Kelvin(l) => l.rates(d, v, s),
            AxisElement::Maxwell(m) => m.rates(d, v, s),
            AxisElement::Hydraulic(h) => h.rates(d, v, s),
        }
    }

    #[inline(always)]
    fn force(&self, d: f64, v: f64, s: &States<f64>) -> f64 {
        match self {
            AxisElement::Kelvin(l) => l.force(d, v, s),
            AxisElement::Maxwell(m) => m.force(d, v, s),
            AxisElement::Hydraulic(h) => h.force(d, v, s),
        }
    }

    fn dissipation(&self, d: f64, v: f64, s: &States<f64>) -> Dissipation<f64> {
        match self {
            AxisElement::Kelvin(l) => l.dissipation(d, v, s),
            AxisElement::Maxwell(m) => m.dissipation(d, v, s),
            AxisElement::Hydraulic(h) => h.dissipation(d, v, s),
        }
    }

    fn stored_energy(&self, d: f64, s: &States<f64>) -> f64 {
        match self {
            AxisElement::Kelvin(l) => l.stored_energy(d, s),
            AxisElement::Maxwell(m) => m.stored_energy(d, s),
            AxisElement::Hydraulic(h) => h.stored_energy(d, s),
        }
    }
}

/// The smoothed ramp ρ(s) of a stop (docs/physics.md §11): 0 for s ≤ 0, s − w/2 for s ≥ w,
/// and between them w·(t⁶ − 3t⁵ + 5t⁴/2) with t = s/w, whose slope is the quintic smoothstep
/// 6t⁵ − 15t⁴ + 10t³: ρ has three continuous derivatives, so RK4 keeps its order through the
/// contact. Only min, max, products and sums: the same numbers in every lane.
#[inline(always)]
pub fn smooth_ramp<V: Real>(s: V, width: V) -> V {
    let t = (s / width).max(V::splat(0.0)).min(V::splat(1.0));
    let t2 = t * t;
    let poly = t2 * t2 * t.mul_add(t - V::splat(3.0), V::splat(2.5));
    width * poly + (s - width).max(V::splat(0.0))
}

/// ∫₀ˢ ρ, the energy of a unit-stiffness smoothed stop at penetration s: w²(t⁷/7 − t⁶/2 + t⁵/2)
/// up to w, then w²/7 + ((s − w/2)² − (w/2)²)/2.
#[inline(always)]
pub fn smooth_ramp_energy<V: Real>(s: V, width: V) -> V {
    let t = (s / width).max(V::splat(0.0)).min(V::splat(1.0));
    let t2 = t * t;
    let poly = t2 * t2 * t * t.mul_add(t * (1.0 / 7.0) - V::splat(0.5), V::splat(0.5));
    let beyond = s.max(width) - width * 0.5;
    let half = width * 0.5;
    width * width * poly + (beyond * beyond - half * half) * 0.5
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_smoothed_ramp_is_the_ramp_outside_its_width_and_its_energy_the_integral() {
        let w = 0.2;
        assert_eq!(smooth_ramp(-1.0, w), 0.0);
        assert_eq!(smooth_ramp(0.0, w), 0.0);
        assert!((smooth_ramp(1.0, w) - (1.0 - w / 2.0)).abs() < 1e-15);
        assert!((smooth_ramp(w, w) - w / 2.0).abs() < 1e-15);
        // Slope: the smoothstep, 1/2 at the middle; continuous at both ends.
        let h = 1e-7;
        let slope = |s: f64| (smooth_ramp(s + h, w) - smooth_ramp(s - h, w)) / (2.0 * h);
        assert!((slope(w / 2.0) - 0.5).abs() < 1e-6);
        assert!(slope(1e-6).abs() < 1e-6 && (slope(w - 1e-6) - 1.0).abs() < 1e-6);
        // The energy is the integral of the ramp (midpoint rule, independent of the closed form).
        for s in [-0.1, 0.05, 0.2, 0.7] {
            let n = 20_000;
            let step = s.max(0.0) / n as f64;
            let numeric: f64 = (0..n)
                .map(|i| smooth_ramp((i as f64 + 0.5) * step, w) * step)
                .sum();
            assert!((numeric - smooth_ramp_energy(s, w)).abs() < 1e-9, "{s}");
        }
    }
}
