//! `[engine]` and `[torque]`: the engine's second-order inertial force (a constant speed or a
//! run-up) and the drive-torque reaction.

use super::Checker;
use crate::model::file::{EngineFile, Speed, TorqueFile};
use crate::physics::engine::{DriveTorque, InertialForce};

/// The inertial force when `[engine]` is enabled; a run-up spans `duration_s` (s).
pub(super) fn check_engine(
    c: &mut Checker,
    e: &EngineFile,
    duration_s: f64,
) -> Option<InertialForce> {
    let (from, to) = match &e.speed_rpm {
        Speed::Constant(n) => {
            let n = c.non_negative("engine.speed_rpm", *n);
            (n, n)
        }
        Speed::Ramp(v) => {
            let [a, b] = c.vector("engine.speed_rpm", v, |x| x >= 0.0, "a speed ≥ 0 rpm");
            (a, b)
        }
    };
    if e.enabled {
        for n in [from, to].into_iter().filter(|n| *n > 0.0) {
            c.plausible("engine.speed_rpm", "engine.speed_rpm", n);
        }
    }
    let mass = c.non_negative("engine.reciprocating_mass", e.reciprocating_mass);
    let radius = c.non_negative("engine.crank_radius", e.crank_radius);
    if e.enabled {
        c.plausible("engine.crank_radius", "engine.crank_radius", radius);
    }
    let ratio = c.non_negative("engine.rod_ratio", e.rod_ratio);
    let point = c.vector("engine.force_point", &e.force_point, |_| true, "a number");
    let angle = c.finite("engine.mounting_angle_deg", e.mounting_angle_deg);
    e.enabled.then(|| {
        let f = InertialForce::new(from, mass, radius, ratio, point, angle.to_radians());
        if to == from {
            f
        } else {
            f.ramp_to(to, duration_s)
        }
    })
}

/// `engine.crank_axis` as a unit vector: three finite numbers, not all zero (default: x).
pub(super) fn check_crank_axis(c: &mut Checker, e: &EngineFile) -> [f64; 3] {
    let Some(given) = &e.crank_axis else {
        return [1.0, 0.0, 0.0];
    };
    let key = "engine.crank_axis";
    let v: [f64; 3] = c.vector(key, given, f64::is_finite, "a finite number");
    let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
    if norm > 0.0 && norm.is_finite() {
        v.map(|x| x / norm)
    } else {
        if v.iter().all(|x| x.is_finite()) && given.len() == 3 {
            c.fail(key, "expected a direction, got [0, 0, 0]");
        }
        [1.0, 0.0, 0.0]
    }
}

/// The drive-torque reaction when `[torque]` is enabled.
pub(super) fn check_torque(c: &mut Checker, t: &TorqueFile) -> Option<DriveTorque> {
    let me = c.non_negative("torque.engine_torque", t.engine_torque);
    let i0 = c.non_negative("torque.final_drive", t.final_drive);
    let im = c.non_negative("torque.gear_ratio", t.gear_ratio);
    let modulation = c.number(
        "torque.modulation",
        t.modulation,
        |m| (0.0..=2.0).contains(&m),
        "a number from 0 to 2",
    );
    t.enabled.then_some(DriveTorque {
        mean_nm: me * i0 * im,
        modulation,
    })
}

#[cfg(test)]
mod tests {
    use super::super::testing::{fails_only, passes};

    #[test]
    fn the_crank_axis_is_a_direction_normalised() {
        assert_eq!(passes("").crank_axis, [1.0, 0.0, 0.0]);
        assert_eq!(
            passes("[engine]\ncrank_axis = [0, -2.0, 0]").crank_axis,
            [0.0, -1.0, 0.0]
        );
        fails_only(
            "[engine]\ncrank_axis = [0, 0, 0]",
            "model.toml:2: `engine.crank_axis`: expected a direction, got [0, 0, 0]",
        );
        fails_only(
            "[engine]\ncrank_axis = [1, 0]",
            "model.toml:2: `engine.crank_axis`: expected 3 numbers, got 2",
        );
        fails_only(
            "[engine]\ncrank_axis = [1, inf, 0]",
            "model.toml:2: `engine.crank_axis`: item 2: expected a finite number, got inf",
        );
    }

    #[test]
    fn the_speed_is_non_negative_constant_or_a_run_up() {
        passes("[engine]\nspeed_rpm = 0.0");
        fails_only(
            "[engine]\nspeed_rpm = -1.0",
            "model.toml:2: `engine.speed_rpm`: expected a finite number ≥ 0, got -1",
        );
        passes("[engine]\nspeed_rpm = [0.0, 2000.0]");
        fails_only(
            "[engine]\nspeed_rpm = [800.0, -1.0]",
            "model.toml:2: `engine.speed_rpm`: item 2: expected a speed ≥ 0 rpm, got -1",
        );
        fails_only(
            "[engine]\nspeed_rpm = [800.0]",
            "model.toml:2: `engine.speed_rpm`: expected 2 numbers, got 1",
        );
    }

    #[test]
    fn the_crank_train_is_non_negative() {
        for name in ["reciprocating_mass", "crank_radius", "rod_ratio"] {
            passes(&format!("[engine]\n{name} = 0.0"));
            fails_only(
                &format!("[engine]\n{name} = -1.0"),
                &format!("model.toml:2: `engine.{name}`: expected a finite number ≥ 0, got -1"),
            );
        }
    }

    #[test]
    fn the_force_point_and_angle_are_finite() {
        fails_only(
            "[engine]\nforce_point = [0.3, 0.0]",
            "model.toml:2: `engine.force_point`: expected 3 numbers, got 2",
        );
        fails_only(
            "[engine]\nforce_point = [0.3, nan, 0.1]",
            "model.toml:2: `engine.force_point`: item 2: expected a number, got NaN",
        );
        passes("[engine]\nmounting_angle_deg = -720.0");
        fails_only(
            "[engine]\nmounting_angle_deg = inf",
            "model.toml:2: `engine.mounting_angle_deg`: expected a finite number, got inf",
        );
    }

    #[test]
    fn the_torque_is_non_negative_and_its_modulation_from_0_to_2() {
        for name in ["engine_torque", "final_drive", "gear_ratio"] {
            passes(&format!("[torque]\n{name} = 0.0"));
            fails_only(
                &format!("[torque]\n{name} = -1.0"),
                &format!("model.toml:2: `torque.{name}`: expected a finite number ≥ 0, got -1"),
            );
        }
        passes("[torque]\nmodulation = 0.0");
        passes("[torque]\nmodulation = 2.0");
        for outside in ["-0.1", "2.1"] {
            fails_only(
                &format!("[torque]\nmodulation = {outside}"),
                &format!(
                    "model.toml:2: `torque.modulation`: expected a number from 0 to 2, got \
                     {outside}"
                ),
            );
        }
    }
}
