//! `mountsweep orders` as one library call: a checked model's powertrain linearised and swept
//! order by order ([`crate::frequency::orders`]), with what the linearisation leaves out of
//! that model said in the report's notes.

use crate::frequency::orders::{self, OrderReport, OrderRequest, OrdersError};
use crate::job::assemble;
use crate::model::Model;
use crate::physics::excitation::FrameMotion;

/// The order sweep of `model` over `request` (docs/physics.md §12).
pub fn orders(model: &Model, request: &OrderRequest) -> Result<OrderReport, OrdersError> {
    let mut report = orders::sweep(&assemble::powertrain(model), request)?;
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
    if model.torque.is_some_and(|t| t.mean_nm != 0.0) {
        notes.push(
            "the mean drive torque and its random modulation are not orders: only the torque \
             harmonics enter"
                .to_string(),
        );
    }
    notes
}
