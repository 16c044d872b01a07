//! A checked [`Model`] taken apart into the parameter structs the physics takes: the powertrain
//! on its mounts, the lumped temperatures and the temperature coupling. The physics never
//! names the model; a job is assembled here.

use crate::model::Model;
use crate::physics::eom::{Dynamics, Powertrain};
use crate::physics::modal::{self, Modes};
use crate::physics::thermal::{Coupling, Heating};

/// The powertrain of `model`: its body, its mounts and its loads.
pub fn powertrain(model: &Model) -> Powertrain {
    Powertrain {
        mass_kg: model.mass_kg,
        inertia_kg_m2: model.inertia_kg_m2,
        mounts: model.mounts,
        engine: model.engine,
        torque: model.torque,
        firing: model.firing.clone(),
        crank_axis: model.crank_axis,
        statics: model.statics,
        held_torque_nm: model.held_torque_nm,
    }
}

/// The equations of motion of `model`, ready to evaluate.
pub fn dynamics(model: &Model) -> Dynamics {
    Dynamics::of(&powertrain(model))
}

/// The modes of `model`'s linearised powertrain ([`modal::modes`]).
pub fn modes(model: &Model) -> Modes {
    modal::modes(&powertrain(model))
}

/// The lumped temperatures of `model`, when it gives heat capacities.
pub fn heating(model: &Model) -> Option<Heating> {
    model.thermal.as_ref().and_then(|th| {
        th.heat_capacity_j_k.map(|c| Heating {
            capacity_j_k: c,
            conductance_w_k: [0, 1, 2, 3].map(|i| th.alpha_w_m2k[i] * th.area_m2[i]),
            ambient_c: th.ambient_c,
        })
    })
}

/// The temperature coupling of `model`'s mounts (docs/physics.md §9), when it has one.
pub fn coupling(model: &Model) -> Option<Coupling> {
    model.thermal.as_ref().and_then(|th| th.coupling)
}
