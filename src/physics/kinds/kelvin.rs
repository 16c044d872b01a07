//! The Kelvin law (docs/physics.md §2) as an [`Element`]: no internal states,
//! f = c₁d + c₂d² + c₃d³ + k₁v + k₂v|v|, K*(ω) = c₁ + iωk₁ for its linear part.

use realfft::num_complex::Complex64;

use super::{Dissipation, Element, MAX_STATES, States};
use crate::physics::mounts::KelvinLaw;
use crate::simd::{Real, gather};

/// The same law of several jobs, lane i from `laws[i]` (padded with the last).
pub fn kelvin_side_by_side<V: Real>(laws: &[KelvinLaw]) -> KelvinLaw<V> {
    let [c1, c2, c3, k1, k2] = gather(laws, |l: &KelvinLaw| [l.c1, l.c2, l.c3, l.k1, l.k2]);
    KelvinLaw { c1, c2, c3, k1, k2 }
}

/// K*(ω) = c₁ + iωk₁ (N/m) of a Kelvin law's linear part at `omega` (rad/s).
pub fn kelvin_stiffness(law: &KelvinLaw, omega: f64) -> Complex64 {
    Complex64::new(law.c1, omega * law.k1)
}

/// c₁d²/2 + c₂d³/3 + c₃d⁴/4 (J), the elastic energy at `d`, over [`Real`].
#[inline(always)]
pub(super) fn elastic_energy<V: Real>(law: &KelvinLaw<V>, d: V) -> V {
    let inner = (law.c3 * 0.25).mul_add(d, law.c2 * (1.0 / 3.0));
    d * d * inner.mul_add(d, law.c1 * 0.5)
}

impl<V: Real> Element<V> for KelvinLaw<V> {
    fn states(&self) -> usize {
        0
    }

    #[inline(always)]
    fn rates(&self, _d: V, _v: V, _s: &States<V>) -> States<V> {
        [V::default(); MAX_STATES]
    }

    #[inline(always)]
    fn force(&self, d: V, v: V, _s: &States<V>) -> V {
        self.elastic(d) + self.damping(v)
    }

    #[inline(always)]
    fn dissipation(&self, _d: V, v: V, _s: &States<V>) -> Dissipation<V> {
        Dissipation {
            rubber_w: self.damping(v) * v,
            fluid_w: V::default(),
        }
    }

    #[inline(always)]
    fn stored_energy(&self, d: V, _s: &States<V>) -> V {
        elastic_energy(self, d)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_stored_energy_is_that_of_the_scalar_law() {
        let law = KelvinLaw {
            c1: 1.2e6,
            c2: 2.5e5,
            c3: 6.0e4,
            k1: 620.0,
            k2: 1.0,
        };
        for d in [-0.004, 0.0, 0.003] {
            let e = Element::<f64>::stored_energy(&law, d, &[0.0; MAX_STATES]);
            assert!((e - law.elastic_energy(d)).abs() <= 1e-12 * e.abs().max(1e-12));
        }
        let p = Element::<f64>::dissipation(&law, 0.0, 0.2, &[0.0; MAX_STATES]);
        assert!((p.total() - (620.0 * 0.04 + 0.008)).abs() < 1e-12);
    }
}
