//! `[statics]`: the static position (docs/physics.md §13), solved once the mounts, the body and
//! the torque are checked, and refused naming the keys when the mounts cannot carry the load
//! within the travel.

use super::Checker;
use crate::model::file::{StaticTorque, StaticsFile};
use crate::physics::engine::DriveTorque;
use crate::physics::mounts::Mount;
use crate::physics::statics::{self, StaticPosition};

/// What the static position is solved from.
pub(super) struct Body<'a> {
    pub mass_kg: f64,
    pub mounts: &'a [Mount; 4],
    pub torque: Option<&'a DriveTorque>,
    pub crank_axis: [f64; 3],
    /// The travel, `solver.divergence_limit` (m).
    pub travel_m: f64,
}

/// The mounts preloaded at the static position, the position and the mean torque it holds,
/// when `[statics]` asks for one; the mounts as they are otherwise.
pub(super) fn resting(
    c: &mut Checker,
    s: Option<&StaticsFile>,
    body: Body<'_>,
) -> ([Mount; 4], Option<StaticPosition>, Option<[f64; 3]>) {
    let mounts = *body.mounts;
    match check_statics(c, s, body) {
        Some((at, held)) => (statics::preloaded(&mounts, &at), Some(at), held),
        None => (mounts, None, None),
    }
}

/// The static position and the mean torque it holds (N m about x, y, z), when `[statics]`
/// asks for gravity or the torque; `None` (today's model, about its static position) otherwise.
fn check_statics(
    c: &mut Checker,
    s: Option<&StaticsFile>,
    body: Body<'_>,
) -> Option<(StaticPosition, Option<[f64; 3]>)> {
    let s = s?;
    let held = match s.torque {
        StaticTorque::None => None,
        StaticTorque::Mean => match body.torque {
            Some(t) => Some(body.crank_axis.map(|n| -t.mean_nm * n)),
            None => {
                c.fail(
                    "statics.torque",
                    "\"mean\" holds the mean drive torque, but the torque is off \
                     (torque.enabled = false): set `statics.torque = \"none\"` or enable it",
                );
                return None;
            }
        },
    };
    if !s.gravity && held.is_none() {
        return None;
    }
    let load = statics::load(body.mass_kg, s.gravity, held.unwrap_or([0.0; 3]));
    match statics::solve(body.mounts, &load, body.travel_m) {
        Ok(position) => Some((position, held)),
        Err(why) => {
            let key = if s.gravity {
                "statics.gravity"
            } else {
                "statics.torque"
            };
            let carried = if s.gravity {
                "the weight (body.mass)"
            } else {
                ""
            };
            let torque = if held.is_some() {
                "the mean drive torque (torque.engine_torque, torque.final_drive, \
                 torque.gear_ratio)"
            } else {
                ""
            };
            let both = if !carried.is_empty() && !torque.is_empty() {
                " and "
            } else {
                ""
            };
            c.fail(
                key,
                format!(
                    "{why}: the mounts' elastic laws (mounts.c1, mounts.c2, mounts.c3 and \
                     their per-mount and per-axis keys) cannot hold {carried}{both}{torque} \
                     within the travel; stiffen them, lighten the load or turn `[statics]` off"
                ),
            );
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::{fails_only, passes};

    #[test]
    fn without_statics_there_is_no_static_position() {
        assert!(passes("").statics.is_none());
        assert!(passes("[statics]\ngravity = false").statics.is_none());
        assert!(passes("[statics]\ngravity = true").statics.is_some());
        let m = passes("[statics]\ntorque = \"mean\"");
        assert!(m.statics.is_some());
        assert_eq!(m.held_torque_nm, Some([-428.0 * 3.83, 0.0, 0.0]));
        // The mounts carry the static state their laws are evaluated about.
        assert!(m.mounts.iter().all(|m| m.preload.is_some()));
        assert!(passes("").mounts.iter().all(|m| m.preload.is_none()));
    }

    #[test]
    fn a_load_the_mounts_cannot_carry_is_refused_naming_the_keys() {
        fails_only(
            "[statics]\ngravity = true\n[mounts]\nc2 = 1e8\nc3 = 0.0",
            "model.toml:2: `statics.gravity`: no static equilibrium: after 14 Newton steps the \
             mounts' elastic forces still miss the load by 1.260e-1 of it: the mounts' elastic \
             laws (mounts.c1, mounts.c2, mounts.c3 and their per-mount and per-axis keys) \
             cannot hold the weight (body.mass) within the travel; stiffen them, lighten the \
             load or turn `[statics]` off",
        );
        fails_only(
            "[statics]\ntorque = \"mean\"\n[torque]\nenabled = false",
            "model.toml:2: `statics.torque`: \"mean\" holds the mean drive torque, but the \
             torque is off (torque.enabled = false): set `statics.torque = \"none\"` or enable \
             it",
        );
    }
}
