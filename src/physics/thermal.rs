//! The lumped mount temperatures (MODEL.md §5 made transient): per mount
//! C·dT/dt = P_d,i(t) − α·S·(T − T_amb), T starting at T_amb, integrated as states of the same
//! RK4 step as the motion ([`crate::integrate`]).

use super::eom::Rates;
use crate::lanes::{Real, gather};
use crate::model::Model;

/// The thermal constants of every mount, of one job or of several side by side.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Heating<V = f64> {
    /// Cᵢ (J/K).
    pub capacity_j_k: [V; 4],
    /// αᵢSᵢ (W/K).
    pub conductance_w_k: [V; 4],
    /// T_amb (°C).
    pub ambient_c: V,
}

impl Heating {
    /// The lumped temperatures of `model`, when it gives heat capacities.
    pub fn of(model: &Model) -> Option<Heating> {
        model.thermal.as_ref().and_then(|th| {
            th.heat_capacity_j_k.map(|c| Heating {
                capacity_j_k: c,
                conductance_w_k: [0, 1, 2, 3].map(|i| th.alpha_w_m2k[i] * th.area_m2[i]),
                ambient_c: th.ambient_c,
            })
        })
    }
}

impl<V: Real> Heating<V> {
    /// The heating of several jobs, lane i from `jobs[i]` (padded with the last).
    pub fn side_by_side(jobs: &[Heating]) -> Self {
        let [ambient_c] = gather(jobs, |h: &Heating| [h.ambient_c]);
        Self {
            capacity_j_k: gather(jobs, |h: &Heating| h.capacity_j_k),
            conductance_w_k: gather(jobs, |h: &Heating| h.conductance_w_k),
            ambient_c,
        }
    }

    /// dT/dt (K/s) of every mount at temperatures `t` under the dissipated powers of `r`.
    #[inline(always)]
    pub fn rates(&self, t: &[V; 4], r: &Rates<V>) -> [V; 4] {
        let mut out = [V::splat(0.0); 4];
        for i in 0..4 {
            let d = &r.dissipation_w[i];
            let p = d[0] + d[1] + d[2];
            out[i] = (p - self.conductance_w_k[i] * (t[i] - self.ambient_c)) / self.capacity_j_k[i];
        }
        out
    }
}

/// Absolute zero on the Celsius scale (°C).
pub const ABSOLUTE_ZERO_C: f64 = -273.15;

/// The molar gas constant R (J/(mol K)).
pub const GAS_CONSTANT_J_MOL_K: f64 = 8.314_462_618;

/// How a mount's damping follows its temperature: the shift factor a(T)/a(T_ref)
/// (MODEL.md §9).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DampingLaw {
    /// a(T)/a(T_ref) = 1 + β_k (T − T_ref), β_k in 1/K.
    Linear { per_k: f64 },
    /// log₁₀ a(T) = −C₁ (T − T_s)/(C₂ + T − T_s), C₂ in K, T_s in °C.
    Wlf {
        c1: f64,
        c2_k: f64,
        reference_c: f64,
    },
    /// a(T) = exp(E_a/R · (1/T − 1/T_ref)), T in K.
    Arrhenius { activation_energy_j_per_mol: f64 },
}

impl DampingLaw {
    /// log₁₀ a(T) of the WLF law, or ln a(T) of the Arrhenius law, at `t_c` (°C): the part of
    /// the shift factor that depends on T alone.
    fn log_shift(&self, t_c: f64) -> f64 {
        match *self {
            DampingLaw::Linear { .. } => 0.0,
            DampingLaw::Wlf {
                c1,
                c2_k,
                reference_c,
            } => -c1 * (t_c - reference_c) / (c2_k + t_c - reference_c),
            DampingLaw::Arrhenius {
                activation_energy_j_per_mol: e,
            } => e / GAS_CONSTANT_J_MOL_K / (t_c - ABSOLUTE_ZERO_C),
        }
    }
}

/// Temperature-dependent mount coefficients (MODEL.md §9): every mount's c₁, c₂, c₃ and k₁, k₂
/// are its model values times a factor of its own temperature, evaluated at every RK4 stage.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coupling {
    /// β of the stiffness, c(T) = c_ref·(1 + β (T − T_ref)) (1/K).
    pub stiffness_per_k: f64,
    /// The law of the damping's shift factor a(T)/a(T_ref), with its constants.
    pub damping: DampingLaw,
    /// T_ref, the temperature at which the model's coefficients hold (°C).
    pub reference_c: f64,
    /// φ_min, the smallest factor a coefficient keeps.
    pub floor: f64,
}

/// The factors of one mount's coefficients at one temperature, and whether the floor held
/// either of them up.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Factors {
    /// c(T)/c_ref, at least the floor.
    pub stiffness: f64,
    /// k(T)/k_ref, at least the floor.
    pub damping: f64,
    /// Whether the stiffness law fell below the floor here (or was not a number).
    pub stiffness_floored: bool,
    /// Whether the damping law fell below the floor here (or was not a number).
    pub damping_floored: bool,
}

impl Coupling {
    /// The raw (unfloored) damping shift a(T)/a(T_ref) at `t_c` (°C).
    pub fn damping_shift(&self, t_c: f64) -> f64 {
        match self.damping {
            DampingLaw::Linear { per_k } => 1.0 + per_k * (t_c - self.reference_c),
            DampingLaw::Wlf { .. } => {
                10f64.powf(self.damping.log_shift(t_c) - self.damping.log_shift(self.reference_c))
            }
            DampingLaw::Arrhenius { .. } => {
                (self.damping.log_shift(t_c) - self.damping.log_shift(self.reference_c)).exp()
            }
        }
    }

    /// The raw (unfloored) stiffness factor 1 + β (T − T_ref) at `t_c` (°C).
    pub fn stiffness_shift(&self, t_c: f64) -> f64 {
        1.0 + self.stiffness_per_k * (t_c - self.reference_c)
    }

    /// The factors at `t_c` (°C), each at least the floor.
    #[inline(always)]
    pub fn factors(&self, t_c: f64) -> Factors {
        let s = self.stiffness_shift(t_c);
        let d = self.damping_shift(t_c);
        Factors {
            stiffness: s.max(self.floor),
            damping: d.max(self.floor),
            stiffness_floored: s < self.floor || s.is_nan(),
            damping_floored: d < self.floor || d.is_nan(),
        }
    }
}
