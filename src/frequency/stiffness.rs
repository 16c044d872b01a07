//! The complex dynamic stiffness K*(ω) of a mount along each of its own axes: the force
//! F̂ = K*(ω) D̂ a linear mount answers a harmonic deformation d(t) = Re(D̂ e^{iωt}) with
//! (docs/physics.md §12). Re K* is the storage stiffness, Im K* the loss stiffness; a cycle
//! dissipates π Im K* |D̂|², so the mean power is ½ ω Im K* |D̂|².
//!
//! A mount kind is one variant of [`AxisStiffness`] with its closed form in [`AxisStiffness::at`];
//! the response ([`super::response`]) only ever asks for K*(ω), so a kind with internal states
//! (Maxwell branches, a hydraulic chamber) enters as its own variant and nothing else changes.

use super::Complex;
use crate::physics::kinds::AxisElement;
use crate::physics::mounts::{KelvinLaw, Mount};

/// K*(ω) of one mount along one of its local axes, linearised about zero deformation.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum AxisStiffness {
    /// The Kelvin law of docs/physics.md §2, linear part: K*(ω) = c₁ + iωk₁.
    Kelvin {
        /// Linear stiffness c₁ (N/m).
        c1_n_m: f64,
        /// Linear damping k₁ (N s/m).
        k1_n_s_m: f64,
    },
    /// A mount element with internal states (docs/physics.md §11), by its exact linear K*:
    /// a Maxwell rubber's branches, a hydraulic mount's chambers and track with the decoupler
    /// locked; c₂, c₃, k₂ and a quadratic track loss have no first-order term.
    Element(Box<AxisElement>),
}

impl AxisStiffness {
    /// The linear part of a Kelvin law about zero deformation: c₂d² + c₃d³ and k₂v|v| have no
    /// first-order term there.
    pub fn kelvin(law: &KelvinLaw) -> Self {
        AxisStiffness::Kelvin {
            c1_n_m: law.c1,
            k1_n_s_m: law.k1,
        }
    }

    /// K*(ω) (N/m) at the angular frequency `omega_rad_s` (rad/s).
    pub fn at(&self, omega_rad_s: f64) -> Complex {
        match *self {
            AxisStiffness::Kelvin { c1_n_m, k1_n_s_m } => {
                Complex::new(c1_n_m, omega_rad_s * k1_n_s_m)
            }
            AxisStiffness::Element(ref element) => element.complex_stiffness(omega_rad_s),
        }
    }
}

/// K*(ω) of `mount` along its local axes u, v, w, a Kelvin mount's, linearised about its
/// static deformation d_s where it has one (docs/physics.md §13): c₁ + 2c₂d_s + 3c₃d_s².
pub fn of_mount(mount: &Mount) -> [AxisStiffness; 3] {
    std::array::from_fn(|j| {
        let law = &mount.axes[j];
        match &mount.preload {
            None => AxisStiffness::kelvin(law),
            Some(p) => {
                let d = p.deformation_m[j];
                AxisStiffness::Kelvin {
                    c1_n_m: law.c1 + 2.0 * law.c2 * d + 3.0 * law.c3 * d * d,
                    k1_n_s_m: law.k1,
                }
            }
        }
    })
}

/// K*(ω) of an axis element of any kind: a Kelvin element as [`AxisStiffness::Kelvin`], so
/// that a Kelvin model's response is the one [`of_mount`] gives.
pub fn of_element(element: &AxisElement) -> AxisStiffness {
    match element {
        AxisElement::Kelvin(law) => AxisStiffness::kelvin(law),
        other => AxisStiffness::Element(Box::new(other.clone())),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kelvin_loss_stiffness_grows_with_frequency() {
        let law = KelvinLaw {
            c1: 1.2e6,
            c2: 2.5e5,
            c3: 6.0e4,
            k1: 620.0,
            k2: 1.0,
        };
        let k = AxisStiffness::kelvin(&law).at(100.0);
        assert_eq!(k, Complex::new(1.2e6, 62_000.0));
    }
}
