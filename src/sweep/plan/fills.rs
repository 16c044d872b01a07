//! Whether a model fills a result column at all: a column the model can never fill (coherence
//! with spectral analysis off, a temperature without `[thermal]`) named as the objective of a
//! search or by the `[rank]` table is refused when the plan is made, before the first job,
//! rather than found empty in every row once the whole budget has run.

use super::Plan;
use crate::model::{Model, Problem};

/// Why `model` leaves `column` empty in every row, whatever the seed: `None` when it can fill
/// it (or the column is not one of the results', like a derived metric).
pub fn never_filled(model: &Model, column: &str) -> Option<&'static str> {
    let thermal = model.thermal();
    let coupled = thermal.is_some_and(|t| t.coupling.is_some());
    if column.starts_with("coh_rms_") && model.nperseg().is_none() {
        return Some("spectral analysis is off (`spectral.enabled = false`)");
    }
    match column {
        "temp_rise_max_k" | "temp_rise_mount1_k" | "temp_rise_mount2_k" | "temp_rise_mount3_k"
        | "temp_rise_mount4_k" | "temp_steady_max_c"
            if thermal.is_none() =>
        {
            Some("the model has no [thermal] table")
        }
        "temp_final_max_c"
        | "temp_final_mount1_k"
        | "temp_final_mount2_k"
        | "temp_final_mount3_k"
        | "temp_final_mount4_k"
            if thermal.is_none_or(|t| t.heat_capacity_j_k.is_none()) =>
        {
            Some("the model has no `thermal.heat_capacity`")
        }
        "f_z_hot_hz" | "stiffness_factor_min" | "damping_factor_min" if !coupled => {
            Some("the model has no [thermal.coupling] table")
        }
        "work_in_road_j" | "heat_suspension_j" if model.frame().vehicle().is_none() => {
            Some("the excitation is not of kind `vehicle`")
        }
        _ => None,
    }
}

/// The columns the sweep file judges by — the search's objective, `[rank]`'s `by`, limits and
/// temperature limit — each with the key that names it.
fn judged(plan: &Plan) -> Vec<(String, String)> {
    let file = &plan.file;
    let mut out = Vec::new();
    if let Some(o) = &file.optimize {
        let key = ["optimize.minimize", "optimize.maximize"]
            .into_iter()
            .find(|k| file.has_key(k))
            .unwrap_or("optimize.objective");
        out.push((key.to_string(), o.objective.clone()));
    }
    let rank = &file.rank;
    if let Some(by) = &rank.by {
        out.push(("rank.by".into(), by.clone()));
    }
    for l in &rank.limits {
        out.push((format!("rank.limits.{}", l.column), l.column.clone()));
    }
    if rank.max_temp_rise_k.is_some() {
        out.push(("rank.max_temp_rise_k".into(), "temp_rise_max_k".into()));
    }
    out
}

/// The problems of the columns the sweep file judges by that `model` (the plan's first
/// design, or the centre of a search's factors) never fills.
pub(super) fn unfilled(plan: &Plan, model: &Model) -> Vec<Problem> {
    judged(plan)
        .into_iter()
        .filter_map(|(key, column)| {
            let why = never_filled(model, &column)?;
            Some(Problem {
                place: plan.file.place(&key),
                message: format!(
                    "`{column}` would be empty in every job: {why}; enable what fills it in \
                     [set] or in the model, or judge by another column"
                ),
                key,
            })
        })
        .collect()
}
