//! `[engine]` and `[torque]`: the engine's second-order inertial force (a constant speed or a
//! run-up), the drive-torque reaction and the firing-torque pulsation.

use super::Checker;
use crate::model::file::{EngineFile, Speed, TorqueFile};
use crate::physics::engine::{
    DriveTorque, FiringTorque, InertialForce, TorqueHarmonic, firing_order,
};

/// The inline engines whose free inertial forces are written down (docs/physics.md §12).
const CYLINDERS: [u32; 2] = [4, 6];

/// The inertial force when `[engine]` is enabled and the engine has a free one (an inline
/// four; an inline six has none); a run-up spans `duration_s` (s).
pub(super) fn check_engine(
    c: &mut Checker,
    e: &EngineFile,
    duration_s: f64,
) -> Option<InertialForce> {
    let (cylinders, _) = check_layout(c, e);
    let (from, to) = speeds(c, e);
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
    // An inline six's first and second orders balance: it has no free force.
    (e.enabled && cylinders == 4).then(|| {
        let f = InertialForce::new(from, mass, radius, ratio, point, angle.to_radians());
        if to == from {
            f
        } else {
            f.ramp_to(to, duration_s)
        }
    })
}

/// `engine.cylinders` and `engine.strokes` (default: 4 and 4, the paper's engine).
fn check_layout(c: &mut Checker, e: &EngineFile) -> (u32, u32) {
    let cylinders = e.cylinders.unwrap_or(4);
    if !CYLINDERS.contains(&cylinders) {
        c.fail(
            "engine.cylinders",
            format!(
                "expected 4 or 6 (an inline four or six; other layouts' free forces are not \
                 modelled), got {cylinders}"
            ),
        );
    }
    let strokes = e.strokes.unwrap_or(4);
    if strokes != 2 && strokes != 4 {
        c.fail("engine.strokes", format!("expected 2 or 4, got {strokes}"));
    }
    (cylinders, strokes)
}

/// The engine's speed at the start and at the end of the run (rpm).
fn speeds(c: &mut Checker, e: &EngineFile) -> (f64, f64) {
    match &e.speed_rpm {
        Speed::Constant(n) => {
            let n = c.non_negative("engine.speed_rpm", *n);
            (n, n)
        }
        Speed::Ramp(v) => {
            let [a, b] = c.vector("engine.speed_rpm", v, |x| x >= 0.0, "a speed ≥ 0 rpm");
            (a, b)
        }
    }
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

/// The firing-torque pulsation when `[torque]` is enabled and a harmonic has an amplitude:
/// `torque.firing_amplitude_nm` at the firing order of the engine's layout, and the rows of
/// `torque.harmonics`; it turns with the engine's speed (a run-up over `duration_s`, s).
pub(super) fn check_firing(
    c: &mut Checker,
    e: &EngineFile,
    t: &TorqueFile,
    duration_s: f64,
) -> Option<FiringTorque> {
    let mut harmonics = Vec::new();
    if let Some(amplitude) = t.firing_amplitude_nm {
        let amplitude = c.non_negative("torque.firing_amplitude_nm", amplitude);
        let phase = c.finite("torque.firing_phase_rad", t.firing_phase_rad.unwrap_or(0.0));
        let (cylinders, strokes) = (e.cylinders.unwrap_or(4), e.strokes.unwrap_or(4));
        harmonics.push(TorqueHarmonic {
            order: firing_order(cylinders, strokes),
            amplitude_nm: amplitude,
            phase_rad: phase,
        });
    } else if t.firing_phase_rad.is_some() {
        c.fail(
            "torque.firing_phase_rad",
            "a phase without `torque.firing_amplitude_nm`; give the amplitude too",
        );
    }
    for (i, row) in t.harmonics.iter().flatten().enumerate() {
        let key = "torque.harmonics";
        let at = format!("row {}", i + 1);
        if !(row.len() == 2 || row.len() == 3) || row.iter().any(|x| !x.is_finite()) {
            c.fail(
                key,
                format!(
                    "{at}: expected [order, amplitude N m] or [order, amplitude N m, phase \
                     rad] of finite numbers, got {row:?}"
                ),
            );
            continue;
        }
        if row[0] <= 0.0 || row[1] < 0.0 {
            c.fail(
                key,
                format!("{at}: expected an order > 0 and an amplitude ≥ 0 N m, got {row:?}"),
            );
            continue;
        }
        if harmonics.iter().any(|h: &TorqueHarmonic| h.order == row[0]) {
            c.fail(
                key,
                format!(
                    "{at}: order {} is given twice (a row, or the firing order of \
                     `torque.firing_amplitude_nm`); give each order once",
                    row[0]
                ),
            );
            continue;
        }
        harmonics.push(TorqueHarmonic {
            order: row[0],
            amplitude_nm: row[1],
            phase_rad: row.get(2).copied().unwrap_or(0.0),
        });
    }
    harmonics.retain(|h| h.amplitude_nm > 0.0);
    if !t.enabled || harmonics.is_empty() {
        return None;
    }
    let (from, to) = match &e.speed_rpm {
        Speed::Constant(n) => (*n, *n),
        Speed::Ramp(v) if v.len() == 2 => (v[0], v[1]),
        Speed::Ramp(_) => return None,
    };
    let f = FiringTorque::new(from, harmonics);
    Some(if to == from {
        f
    } else {
        f.ramp_to(to, duration_s)
    })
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
    fn the_layout_sets_the_free_force_and_the_firing_order() {
        let four = passes("[torque]\nfiring_amplitude_nm = 300.0");
        assert!(four.engine.is_some());
        let f = four.firing.expect("an amplitude gives a pulsation");
        assert_eq!(
            (f.harmonics[0].order, f.harmonics[0].amplitude_nm),
            (2.0, 300.0)
        );
        let six = passes("[engine]\ncylinders = 6\n[torque]\nfiring_amplitude_nm = 300.0");
        assert!(six.engine.is_none(), "an inline six has no free force");
        assert_eq!(six.firing.unwrap().harmonics[0].order, 3.0);
        let two =
            passes("[engine]\ncylinders = 6\nstrokes = 2\n[torque]\nfiring_amplitude_nm = 1.0");
        assert_eq!(two.firing.unwrap().harmonics[0].order, 6.0);
        // No amplitude, or the torque off: no pulsation, today's model.
        assert!(passes("").firing.is_none());
        assert!(
            passes("[torque]\nfiring_amplitude_nm = 0.0")
                .firing
                .is_none()
        );
        assert!(
            passes("[torque]\nenabled = false\nfiring_amplitude_nm = 5.0")
                .firing
                .is_none()
        );
        let table = passes("[torque]\nharmonics = [[1.5, 20.0], [3, 40.0, 0.5]]");
        let h = table.firing.unwrap().harmonics;
        assert_eq!((h.len(), h[1].order, h[1].phase_rad), (2, 3.0, 0.5));
    }

    #[test]
    fn bad_layouts_and_harmonics_name_their_key() {
        fails_only(
            "[engine]\ncylinders = 5",
            "model.toml:2: `engine.cylinders`: expected 4 or 6 (an inline four or six; other \
             layouts' free forces are not modelled), got 5",
        );
        fails_only(
            "[engine]\nstrokes = 3",
            "model.toml:2: `engine.strokes`: expected 2 or 4, got 3",
        );
        fails_only(
            "[torque]\nfiring_amplitude_nm = -1.0",
            "model.toml:2: `torque.firing_amplitude_nm`: expected a finite number ≥ 0, got -1",
        );
        fails_only(
            "[torque]\nharmonics = [[2.0]]",
            "model.toml:2: `torque.harmonics`: row 1: expected [order, amplitude N m] or \
             [order, amplitude N m, phase rad] of finite numbers, got [2.0]",
        );
        fails_only(
            "[torque]\nfiring_amplitude_nm = 3.0\nharmonics = [[2.0, 1.0]]",
            "model.toml:3: `torque.harmonics`: row 1: order 2 is given twice (a row, or the \
             firing order of `torque.firing_amplitude_nm`); give each order once",
        );
    }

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
