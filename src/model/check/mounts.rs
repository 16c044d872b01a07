//! `[mounts]`: four positions, each mount's orientation (`mounts.1.angles_deg`, else
//! `mounts.angles_deg`) and, for every mount and axis, the Kelvin coefficients of the most
//! specific table that gives them (`mounts.1.z`, `mounts.1`, `mounts.z`, `mounts`); the travel
//! limits (`gap_m`, `stop_c1`, `stop_k1`) are looked up the same way.

use super::Checker;
use crate::model::file::{Coefficients, MountOverride, MountsFile};
use crate::physics::mounts::{KelvinLaw, Mount, Stop, rotation};

/// The four mounts, each axis' law resolved and checked against the key that gave it.
pub(super) fn check_mounts(c: &mut Checker, m: &MountsFile) -> [Mount; 4] {
    let law_default = KelvinLaw {
        c1: 0.0,
        c2: 0.0,
        c3: 0.0,
        k1: 0.0,
        k2: 0.0,
    };
    let mut mounts = [Mount {
        position_m: [0.0; 3],
        axes: [law_default; 3],
        rotation: None,
        stops: [None; 3],
        preload: None,
    }; 4];
    check_positions(c, &m.positions, &mut mounts);
    let per_axis = [&m.x, &m.y, &m.z];
    for (i, over) in m.per_mount().into_iter().enumerate() {
        mounts[i].rotation = check_angles(c, m, over, i);
        for (j, axis) in ["x", "y", "z"].into_iter().enumerate() {
            // The most specific table that gives a coefficient wins.
            let pick = |name: &str, top: f64| -> (f64, String) {
                let mount_axis = over.as_ref().and_then(|o: &MountOverride| {
                    [&o.x, &o.y, &o.z][j].as_ref().and_then(|c| field(c, name))
                });
                let mount_all = over.as_ref().and_then(|o| field_mount(o, name));
                let axis_all = per_axis[j].as_ref().and_then(|c| field(c, name));
                if let Some(v) = mount_axis {
                    (v, format!("mounts.{}.{axis}.{name}", i + 1))
                } else if let Some(v) = mount_all {
                    (v, format!("mounts.{}.{name}", i + 1))
                } else if let Some(v) = axis_all {
                    (v, format!("mounts.{axis}.{name}"))
                } else {
                    (top, format!("mounts.{name}"))
                }
            };
            let law = &mut mounts[i].axes[j];
            let (v, key) = pick("c1", m.c1);
            law.c1 = c.non_negative(&key, v);
            c.plausible("c1", &key, v);
            let (v, key) = pick("c2", m.c2);
            law.c2 = c.finite(&key, v);
            let (v, key) = pick("c3", m.c3);
            law.c3 = c.non_negative(&key, v);
            let (v, key) = pick("k1", m.k1);
            law.k1 = c.non_negative(&key, v);
            c.plausible("k1", &key, v);
            let (v, key) = pick("k2", m.k2);
            law.k2 = c.non_negative(&key, v);
        }
    }
    let stops = check_stops(c, m);
    for (mount, stops) in mounts.iter_mut().zip(stops) {
        mount.stops = stops;
    }
    mounts
}

/// The stop parameters, each resolved like a coefficient.
const STOP_KEYS: [&str; 3] = ["gap_m", "stop_c1", "stop_k1"];

/// `name` of the most specific table of mount `i`, axis `j` that gives it, with its key.
fn pick_stop(m: &MountsFile, i: usize, j: usize, name: &str) -> Option<(f64, String)> {
    let axis = ["x", "y", "z"][j];
    let over = m.per_mount()[i].as_ref();
    let mount_axis = over.and_then(|o| [&o.x, &o.y, &o.z][j].as_ref().and_then(|c| field(c, name)));
    let mount_all = over.and_then(|o| field_mount(o, name));
    let axis_all = [&m.x, &m.y, &m.z][j].as_ref().and_then(|c| field(c, name));
    let top = match name {
        "gap_m" => m.gap_m,
        "stop_c1" => m.stop_c1,
        _ => m.stop_k1,
    };
    // The key is written only for the table that gives the value: this runs for every axis
    // of every mount of every design a plan checks.
    if let Some(v) = mount_axis {
        Some((v, format!("mounts.{}.{axis}.{name}", i + 1)))
    } else if let Some(v) = mount_all {
        Some((v, format!("mounts.{}.{name}", i + 1)))
    } else if let Some(v) = axis_all {
        Some((v, format!("mounts.{axis}.{name}")))
    } else {
        top.map(|v| (v, format!("mounts.{name}")))
    }
}

/// Each mount's stops: a stop on an axis where a gap > 0 and a stiffness > 0 both reach it,
/// `None` for a mount with none. A key that gives a gap, a stiffness or a damping and reaches
/// no axis where the stop is complete is refused: a stop needs both.
fn check_stops(c: &mut Checker, m: &MountsFile) -> [[Option<Stop>; 3]; 4] {
    // Per key that gave a value > 0: whether some axis it reached has a complete stop.
    let mut reached: Vec<(String, &str, bool)> = Vec::new();
    let mut out = [[None; 3]; 4];
    for (i, stops) in out.iter_mut().enumerate() {
        for (j, stop) in stops.iter_mut().enumerate() {
            let [gap, c1, k1] = STOP_KEYS.map(|name| {
                pick_stop(m, i, j, name).map(|(v, key)| (c.non_negative(&key, v), key))
            });
            let value = |p: &Option<(f64, String)>| p.as_ref().map_or(0.0, |(v, _)| *v);
            // A value refused on its own (negative, not finite) is not also missing.
            let complete = value(&gap) != 0.0 && value(&c1) != 0.0;
            for (p, name) in [(&gap, "gap_m"), (&c1, "stop_c1"), (&k1, "stop_k1")] {
                if let Some((v, key)) = p
                    && *v > 0.0
                {
                    match reached.iter_mut().find(|(k, _, _)| k == key) {
                        Some(r) => r.2 |= complete,
                        None => reached.push((key.clone(), name, complete)),
                    }
                }
            }
            let valid = |x: f64| x > 0.0 && x.is_finite();
            if valid(value(&gap)) && valid(value(&c1)) && value(&k1) >= 0.0 {
                *stop = Some(Stop::new(value(&gap), value(&c1), value(&k1)));
            }
        }
    }
    for (key, name, _) in reached.into_iter().filter(|r| !r.2) {
        let needs = match name {
            "gap_m" => "a stop stiffness: give `stop_c1` (N/m) a value > 0 for it".to_string(),
            "stop_c1" => "a gap: give `gap_m` (m) a value > 0 for it".to_string(),
            _ => "a stop: give `gap_m` (m) and `stop_c1` (N/m) values > 0 for it".to_string(),
        };
        c.fail(
            &key,
            format!("a travel limit needs {needs}, on the same mount and axis"),
        );
    }
    out
}

/// `mounts.positions`: four points of three finite numbers (m), into `mounts`.
fn check_positions(c: &mut Checker, positions: &[Vec<f64>], mounts: &mut [Mount; 4]) {
    let key = "mounts.positions";
    if positions.len() != 4 {
        c.fail(
            key,
            format!("expected 4 mount positions, got {}", positions.len()),
        );
        return;
    }
    for (i, p) in positions.iter().enumerate() {
        if p.len() != 3 {
            c.fail(
                key,
                format!(
                    "mount {}: expected [a, b, c] (3 numbers), got {}",
                    i + 1,
                    p.len()
                ),
            );
            continue;
        }
        for (k, &x) in p.iter().enumerate() {
            if !x.is_finite() {
                c.fail(
                    key,
                    format!("mount {}: expected a finite number, got {x}", i + 1),
                );
            }
            c.plausible(key, key, x);
            mounts[i].position_m[k] = x;
        }
    }
}

/// Mount `i`'s rotation: each angle from the most specific key that gives it
/// (`mounts.<i+1>.beta_deg`, then `mounts.<i+1>.angles_deg`, then `mounts.beta_deg`, then
/// `mounts.angles_deg`, else 0); `None` when all three are zero.
fn check_angles(
    c: &mut Checker,
    m: &MountsFile,
    over: &Option<MountOverride>,
    i: usize,
) -> Option<[[f64; 3]; 3]> {
    let own_key = format!("mounts.{}.angles_deg", i + 1);
    let own = over.as_ref().and_then(|o| o.angles_deg.as_ref());
    let own = own.and_then(|a| angle_vector(c, &own_key, a));
    let all = m.angles_deg.as_ref();
    let all = all.and_then(|a| angle_vector(c, "mounts.angles_deg", a));
    let mut angles = [0.0; 3];
    for (j, name) in ANGLES.into_iter().enumerate() {
        let own_one = over
            .as_ref()
            .and_then(|o| [o.alpha_deg, o.beta_deg, o.gamma_deg][j]);
        let all_one = [m.alpha_deg, m.beta_deg, m.gamma_deg][j];
        angles[j] = match (own_one, own, all_one, all) {
            (Some(v), ..) => c.finite(&format!("mounts.{}.{name}", i + 1), v),
            (None, Some(v), ..) => v[j],
            (None, None, Some(v), _) => c.finite(&format!("mounts.{name}"), v),
            (None, None, None, Some(v)) => v[j],
            (None, None, None, None) => 0.0,
        };
    }
    rotation(angles.map(|a| if a.is_finite() { a } else { 0.0 }))
}

/// The single-angle keys, α about x, β about y, γ about z (degrees).
const ANGLES: [&str; 3] = ["alpha_deg", "beta_deg", "gamma_deg"];

/// `key`'s [α, β, γ]: three finite angles (degrees), else a problem and `None`.
fn angle_vector(c: &mut Checker, key: &str, angles: &[f64]) -> Option<[f64; 3]> {
    let Ok(angles) = <[f64; 3]>::try_from(angles) else {
        c.fail(
            key,
            format!(
                "expected [α, β, γ] (3 angles in degrees), got {} numbers",
                angles.len()
            ),
        );
        return None;
    };
    if let Some(bad) = angles.iter().find(|a| !a.is_finite()) {
        c.fail(key, format!("expected finite angles, got {bad}"));
        return None;
    }
    Some(angles)
}

fn field(c: &Coefficients, name: &str) -> Option<f64> {
    match name {
        "c1" => c.c1,
        "c2" => c.c2,
        "c3" => c.c3,
        "k1" => c.k1,
        "k2" => c.k2,
        "gap_m" => c.gap_m,
        "stop_c1" => c.stop_c1,
        "stop_k1" => c.stop_k1,
        _ => unreachable!("coefficient names are c1 c2 c3 k1 k2 and the stop's"),
    }
}

fn field_mount(o: &MountOverride, name: &str) -> Option<f64> {
    match name {
        "c1" => o.c1,
        "c2" => o.c2,
        "c3" => o.c3,
        "k1" => o.k1,
        "k2" => o.k2,
        "gap_m" => o.gap_m,
        "stop_c1" => o.stop_c1,
        "stop_k1" => o.stop_k1,
        _ => unreachable!("coefficient names are c1 c2 c3 k1 k2 and the stop's"),
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::{fails_only, passes};

    #[test]
    fn four_positions_of_three_finite_numbers() {
        fails_only(
            "[mounts]\npositions = [[0.5, 0.4, 0.1], [0.5, -0.4, 0.1], [-0.5, 0.4, 0.1]]",
            "model.toml:2: `mounts.positions`: expected 4 mount positions, got 3",
        );
        fails_only(
            "[mounts]\npositions = [[0.5, 0.4, 0.1], [0.5, -0.4], [-0.5, 0.4, 0.1], \
             [-0.5, -0.4, 0.1]]",
            "model.toml:2: `mounts.positions`: mount 2: expected [a, b, c] (3 numbers), got 2",
        );
        fails_only(
            "[mounts]\npositions = [[inf, 0.4, 0.1], [0.5, -0.4, 0.1], [-0.5, 0.4, 0.1], \
             [-0.5, -0.4, 0.1]]",
            "model.toml:2: `mounts.positions`: mount 1: expected a finite number, got inf",
        );
    }

    #[test]
    fn stiffness_and_damping_are_non_negative_c2_any_finite_number() {
        for name in ["c1", "c3", "k1", "k2"] {
            passes(&format!("[mounts]\n{name} = 0.0"));
            fails_only(
                &format!("[mounts]\n{name} = -1.0"),
                &format!("model.toml:2: `mounts.{name}`: expected a finite number ≥ 0, got -1"),
            );
        }
        passes("[mounts]\nc2 = -1e9");
        fails_only(
            "[mounts]\nc2 = nan",
            "model.toml:2: `mounts.c2`: expected a finite number, got NaN",
        );
    }

    #[test]
    fn angles_are_three_finite_degrees_the_mounts_own_over_all() {
        fails_only(
            "[mounts]\nangles_deg = [0.0, 30.0]",
            "model.toml:2: `mounts.angles_deg`: expected [α, β, γ] (3 angles in degrees), got 2 \
             numbers",
        );
        fails_only(
            "[mounts.3]\nangles_deg = [0.0, nan, 0.0]",
            "model.toml:2: `mounts.3.angles_deg`: expected finite angles, got NaN",
        );
        // Zero angles are no rotation at all; a mount's own angles win over everyone's.
        let m =
            passes("[mounts]\nangles_deg = [0.0, 0.0, 90.0]\n[mounts.2]\nangles_deg = [0, 0, 0]");
        assert_eq!(
            m.mounts[0].rotation,
            Some([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
        );
        assert_eq!(m.mounts[1].rotation, None);
        assert_eq!(m.mounts[2].rotation, m.mounts[0].rotation);
        assert_eq!(passes("").mounts.map(|m| m.rotation), [None; 4]);
    }

    #[test]
    fn a_single_angle_key_wins_over_the_vector_at_its_level() {
        // Mount 1: its own β over its own vector; mount 2: its vector over everyone's γ;
        // mount 3: everyone's γ over everyone's vector.
        let m = passes(
            "[mounts]\nangles_deg = [0, 0, 45]\ngamma_deg = 90.0\n\
             [mounts.1]\nangles_deg = [0, 30, 0]\nbeta_deg = 90.0\n\
             [mounts.2]\nangles_deg = [0, 0, 180]",
        );
        assert_eq!(
            m.mounts[0].rotation,
            Some([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
        );
        assert_eq!(
            m.mounts[1].rotation,
            Some([[-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]])
        );
        assert_eq!(
            m.mounts[2].rotation,
            Some([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
        );
        fails_only(
            "[mounts.4]\nalpha_deg = inf",
            "model.toml:2: `mounts.4.alpha_deg`: expected a finite number, got inf",
        );
    }

    #[test]
    fn a_stop_needs_a_gap_and_a_stiffness_on_the_same_axis() {
        use crate::physics::mounts::Stop;
        assert!(passes("").mounts.iter().all(|m| !m.has_stops()));
        // Everyone's stiffness, gaps on z only and on mount 2's x: stops exactly there.
        let m = passes(
            "[mounts]\nstop_c1 = 5e6\n[mounts.z]\ngap_m = 0.002\nstop_k1 = 300.0\n\
             [mounts.2.x]\ngap_m = 0.004",
        );
        let z = Some(Stop::new(0.002, 5e6, 300.0));
        assert_eq!(m.mounts[0].stops, [None, None, z]);
        assert_eq!(
            m.mounts[1].stops,
            [Some(Stop::new(0.004, 5e6, 0.0)), None, z]
        );
        // A gap of 0 is no stop: mount 3's own zero wins over everyone's gap.
        let m = passes("[mounts]\ngap_m = 0.002\nstop_c1 = 5e6\n[mounts.3]\ngap_m = 0.0");
        assert!(!m.mounts[2].has_stops() && m.mounts[3].has_stops());
        fails_only(
            "[mounts.1.y]\ngap_m = -0.001\nstop_c1 = 5e6",
            "model.toml:2: `mounts.1.y.gap_m`: expected a finite number ≥ 0, got -0.001",
        );
        fails_only(
            "[mounts.4]\nstop_c1 = 5e6",
            "model.toml:2: `mounts.4.stop_c1`: a travel limit needs a gap: give `gap_m` (m) a \
             value > 0 for it, on the same mount and axis",
        );
        fails_only(
            "[mounts.z]\ngap_m = 0.002",
            "model.toml:2: `mounts.z.gap_m`: a travel limit needs a stop stiffness: give \
             `stop_c1` (N/m) a value > 0 for it, on the same mount and axis",
        );
        fails_only(
            "[mounts]\nstop_k1 = 10.0",
            "model.toml:2: `mounts.stop_k1`: a travel limit needs a stop: give `gap_m` (m) and \
             `stop_c1` (N/m) values > 0 for it, on the same mount and axis",
        );
    }

    #[test]
    fn a_problem_is_named_at_the_most_specific_table_that_gives_it() {
        fails_only(
            "[mounts.2.z]\nk1 = -1.0",
            "model.toml:2: `mounts.2.z.k1`: expected a finite number ≥ 0, got -1",
        );
        fails_only(
            "[mounts.3]\nk2 = -1.0",
            "model.toml:2: `mounts.3.k2`: expected a finite number ≥ 0, got -1",
        );
        fails_only(
            "[mounts.x]\nc3 = -1.0",
            "model.toml:2: `mounts.x.c3`: expected a finite number ≥ 0, got -1",
        );
        // Mount 1 overrides the bad value; mounts 2–4 inherit it, reported once.
        fails_only(
            "[mounts]\nk1 = -1.0\n[mounts.1]\nk1 = 5.0",
            "model.toml:2: `mounts.k1`: expected a finite number ≥ 0, got -1",
        );
        let m = passes("[mounts]\nk1 = 5.0\n[mounts.1]\nk1 = 6.0\n[mounts.1.z]\nk1 = 7.0");
        assert_eq!(
            [
                m.mounts[0].axes[0].k1,
                m.mounts[0].axes[2].k1,
                m.mounts[1].axes[2].k1
            ],
            [6.0, 7.0, 5.0]
        );
    }
}
