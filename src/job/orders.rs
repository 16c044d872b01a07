//! `mountsweep orders` as one library call: a checked model's powertrain linearised and swept
//! order by order ([`crate::frequency::orders`]), with what the linearisation leaves out of
//! that model said in the report's notes.

use crate::frequency::orders::{self, OrderReport, OrderRequest, OrdersError};
use crate::frequency::response::Linearised;
use crate::frequency::stiffness::{self, AxisStiffness};
use crate::job::assemble;
use crate::model::Model;
use crate::physics::excitation::FrameMotion;
use crate::physics::kinds::MountKind;

/// The order sweep of `model` over `request` (docs/physics.md §12).
pub fn orders(model: &Model, request: &OrderRequest) -> Result<OrderReport, OrdersError> {
    let powertrain = assemble::powertrain(model);
    // A Kelvin mount by its laws about the static position; another kind by its element.
    let axes: Vec<[AxisStiffness; 3]> = powertrain
        .mounts
        .iter()
        .enumerate()
        .map(|(i, mount)| match model.elements(i).kind {
            MountKind::Kelvin => stiffness::of_mount(mount),
            _ => model.elements(i).axes.each_ref().map(stiffness::of_element),
        })
        .collect();
    let linear = Linearised::with_axes(&powertrain, &axes);
    let mut report = orders::sweep_linearised(&powertrain, &linear, request)?;
    report.notes = notes(model);
    Ok(report)
}

/// What of `model` the order sweep does not take.
fn notes(model: &Model) -> Vec<String> {
    let mut notes = Vec::new();
    if !matches!(model.frame, FrameMotion::None) {
        notes.push(
            "the frame's motion is not an engine order and is not solved for: the loads are \
             the engine's, the frame stands still"
                .to_string(),
        );
    }
    let nonlinear = model
        .mounts
        .iter()
        .flat_map(|m| &m.axes)
        .any(|a| a.c2 != 0.0 || a.c3 != 0.0 || a.k2 != 0.0);
    if nonlinear {
        notes.push(
            "linearised about q = 0: the mounts' c2, c3 and k2 have no first-order term there \
             and do not enter (K* = c1 + iωk1)"
                .to_string(),
        );
    }
    let kinds: Vec<String> = (0..model.mounts.len())
        .filter(|&i| model.elements(i).kind != MountKind::Kelvin)
        .map(|i| format!("mount {} {}", i + 1, model.elements(i).kind.name()))
        .collect();
    if !kinds.is_empty() {
        notes.push(format!(
            "{}: each axis by its exact linear K* (docs/physics.md §11), a hydraulic mount's \
             decoupler locked (amplitudes beyond its gap) and its quadratic track loss left \
             out; the natural frequencies marked are those of the mounts' c1 alone",
            kinds.join(", ")
        ));
    }
    if model.torque.is_some_and(|t| t.mean_nm != 0.0) {
        notes.push(
            "the mean drive torque and its random modulation are not orders: only the torque \
             harmonics enter"
                .to_string(),
        );
    }
    notes
}
