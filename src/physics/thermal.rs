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
