//! Mount kinds (docs/physics.md §11): each mount's `kind` (`mounts.<n>.kind`, else
//! `mounts.kind`, else `kelvin`), a hydraulic mount's fluid key by key (`mounts.<n>.hydraulic`,
//! then `mounts.hydraulic`, then the default), and a Maxwell mount's branches per axis from the
//! most specific table that gives `branches` or `loss_factor` (`mounts.<n>.<axis>`,
//! `mounts.<n>`, `mounts.<axis>`, `mounts`).

use super::Checker;
use crate::model::MountElements;
use crate::model::file::{HydraulicFile, KindName, MountsFile, Prony};
use crate::physics::kinds::{
    AxisElement, Branch, Decoupler, Hydraulic, MAX_STATES, Maxwell, MountKind, fit_loss_factor,
};
use crate::physics::mounts::{KelvinLaw, Mount};

/// The band a loss factor holds over when the file gives none (Hz): a powertrain mount's,
/// from the road's body modes to the engine's orders.
const DEFAULT_BAND_HZ: [f64; 2] = [2.0, 100.0];

/// Each mount's kind and its elements along u, v, w, their rubber the Kelvin laws of `mounts`.
pub(super) fn check_kinds(
    c: &mut Checker,
    m: &MountsFile,
    mounts: &[Mount; 4],
) -> [MountElements; 4] {
    let elements = std::array::from_fn(|i| {
        let over = m.per_mount()[i].as_ref();
        let (name, kind_key) = match (over.and_then(|o| o.kind), m.kind) {
            (Some(k), _) => (k, format!("mounts.{}.kind", i + 1)),
            (None, Some(k)) => (k, "mounts.kind".to_string()),
            (None, None) => (KindName::Kelvin, "mounts.kind".to_string()),
        };
        let laws = mounts[i].axes;
        let (kind, axes) = match name {
            KindName::Kelvin => (MountKind::Kelvin, laws.map(AxisElement::Kelvin)),
            KindName::Maxwell => {
                let axes = std::array::from_fn(|j| maxwell_axis(c, m, (i, j), &kind_key, laws[j]));
                (MountKind::Maxwell, axes)
            }
            KindName::Hydraulic => {
                let fluid = hydraulic(c, m, i, laws[2]);
                let [u, v, _] = laws.map(AxisElement::Kelvin);
                (MountKind::Hydraulic, [u, v, AxisElement::Hydraulic(fluid)])
            }
        };
        MountElements {
            kind,
            kind_key,
            axes,
        }
    });
    unused_tables(c, m, &elements);
    elements
}

/// Warns of a hydraulic table on a mount of another kind: its keys change nothing (a sweep
/// axis over one would sweep nothing).
fn unused_tables(c: &mut Checker, m: &MountsFile, elements: &[MountElements; 4]) {
    let is_hydraulic = |i: usize| elements[i].kind == MountKind::Hydraulic;
    let mut unused = Vec::new();
    if m.hydraulic.is_some() && !(0..4).any(is_hydraulic) {
        unused.push(("mounts.hydraulic".to_string(), "no mount is".to_string()));
    }
    for (i, over) in m.per_mount().into_iter().enumerate() {
        if over.as_ref().is_some_and(|o| o.hydraulic.is_some()) && !is_hydraulic(i) {
            let kind = elements[i].kind.name();
            unused.push((
                format!("mounts.{}.hydraulic", i + 1),
                format!("mount {} is {kind}, not", i + 1),
            ));
        }
    }
    for (key, why) in unused {
        let w = (
            key,
            format!("{why} of kind hydraulic: these keys are not used (a warning)"),
        );
        if !c.implausible.contains(&w) {
            c.implausible.push(w);
        }
    }
}

const AXES: [&str; 3] = ["x", "y", "z"];

/// Mount `i`'s Maxwell element along axis `j` on `rubber`.
fn maxwell_axis(
    c: &mut Checker,
    m: &MountsFile,
    (i, j): (usize, usize),
    kind_key: &str,
    rubber: KelvinLaw,
) -> AxisElement {
    let over = m.per_mount()[i].as_ref();
    let axis = AXES[j];
    let mount_axis = over.and_then(|o| [&o.x, &o.y, &o.z][j].as_ref());
    let all_axis = [&m.x, &m.y, &m.z][j].as_ref();
    // The tables from the most specific, each with its key prefix.
    let mut tables: Vec<(Prony, String)> = Vec::new();
    if let Some(t) = mount_axis {
        tables.push((t.prony(), format!("mounts.{}.{axis}", i + 1)));
    }
    if let Some(o) = over {
        tables.push((o.prony(), format!("mounts.{}", i + 1)));
    }
    if let Some(t) = all_axis {
        tables.push((t.prony(), format!("mounts.{axis}")));
    }
    tables.push((m.prony(), "mounts".to_string()));
    let band = tables
        .iter()
        .find_map(|(p, at)| p.band_hz.map(|b| (b, format!("{at}.band_hz"))));
    let Some((given, at)) = tables
        .iter()
        .find(|(p, _)| p.branches.is_some() || p.loss_factor.is_some())
    else {
        c.fail(
            kind_key,
            "kind maxwell needs branches on every axis: give `branches = [[k, tau], …]` or \
             `loss_factor` (with `band_hz`) in `mounts`, `mounts.<axis>`, `mounts.<n>` or \
             `mounts.<n>.<axis>`",
        );
        return AxisElement::Maxwell(Maxwell::new(rubber, &[]));
    };
    let branches = match (given.branches, given.loss_factor) {
        (Some(_), Some(_)) => {
            c.fail(
                &format!("{at}.branches"),
                format!("give `{at}.branches` or `{at}.loss_factor`, not both"),
            );
            Vec::new()
        }
        (Some(list), None) => branch_list(c, &format!("{at}.branches"), list),
        (None, Some(eta)) => fitted(c, &format!("{at}.loss_factor"), eta, band, &rubber),
        (None, None) => unreachable!("found above"),
    };
    AxisElement::Maxwell(Maxwell::new(rubber, &branches))
}

/// `key`'s branches: 1 to [`MAX_STATES`] pairs [k > 0 (N/m), τ > 0 (s)].
fn branch_list(c: &mut Checker, key: &str, list: &[Vec<f64>]) -> Vec<Branch> {
    if list.is_empty() || list.len() > MAX_STATES {
        c.fail(
            key,
            format!(
                "expected 1 to {MAX_STATES} branches [k, tau], got {}",
                list.len()
            ),
        );
        return Vec::new();
    }
    let mut out = Vec::new();
    for (n, b) in list.iter().enumerate() {
        match b.as_slice() {
            &[k, tau] if k.is_finite() && k > 0.0 && tau.is_finite() && tau > 0.0 => {
                out.push(Branch {
                    stiffness_n_m: k,
                    tau_s: tau,
                })
            }
            _ => c.fail(
                key,
                format!(
                    "branch {}: expected [k, tau] with k > 0 (N/m) and tau > 0 (s), got {b:?}",
                    n + 1
                ),
            ),
        }
    }
    if out.len() == list.len() {
        out
    } else {
        Vec::new()
    }
}

/// Branches fitted to the loss factor of `key` over `band` (default [`DEFAULT_BAND_HZ`]).
fn fitted(
    c: &mut Checker,
    key: &str,
    eta: f64,
    band: Option<(&Vec<f64>, String)>,
    rubber: &KelvinLaw,
) -> Vec<Branch> {
    let eta = c.positive(key, eta);
    let band_hz = match band {
        None => DEFAULT_BAND_HZ,
        Some((b, band_key)) => match b.as_slice() {
            &[lo, hi] if lo.is_finite() && hi.is_finite() && lo > 0.0 && hi > lo => [lo, hi],
            _ => {
                c.fail(
                    &band_key,
                    format!("expected [f_lo, f_hi] with 0 < f_lo < f_hi (Hz), got {b:?}"),
                );
                return Vec::new();
            }
        },
    };
    if !(eta.is_finite() && eta > 0.0) {
        return Vec::new();
    }
    if rubber.c1 <= 0.0 {
        c.fail(
            key,
            "a loss factor needs the axis' c1 > 0: the branches scale with it",
        );
        return Vec::new();
    }
    match fit_loss_factor(rubber, eta, band_hz) {
        Ok(b) => b,
        Err(e) => {
            c.fail(key, e.to_string());
            Vec::new()
        }
    }
}

/// Mount `i`'s fluid along its w axis on the rubber `rubber`.
fn hydraulic(c: &mut Checker, m: &MountsFile, i: usize, rubber: KelvinLaw) -> Hydraulic {
    let own = m.per_mount()[i].as_ref().and_then(|o| o.hydraulic.as_ref());
    let all = m.hydraulic.as_ref();
    // A mount's own key, else everyone's, else the default; checked against the key that gave it.
    let mut pick = |get: fn(&HydraulicFile) -> Option<f64>, name: &str, default: f64, ok: Bound| {
        let (v, key) = match (own.and_then(get), all.and_then(get)) {
            (Some(v), _) => (v, format!("mounts.{}.hydraulic.{name}", i + 1)),
            (None, Some(v)) => (v, format!("mounts.hydraulic.{name}")),
            (None, None) => return default,
        };
        match ok {
            Bound::Positive => c.positive(&key, v),
            Bound::NonNegative => c.non_negative(&key, v),
        }
    };
    use Bound::{NonNegative, Positive};
    let piston_area = pick(|h| h.piston_area_m2, "piston_area_m2", 5e-3, Positive);
    // K(∞) = 2 c₁ unless told: the fluid's rate equal to the rubber's.
    let c1_default = if rubber.c1 > 0.0 {
        piston_area * piston_area / rubber.c1
    } else {
        2.08e-11
    };
    let upper = pick(
        |h| h.upper_compliance_m5_n,
        "upper_compliance_m5_n",
        c1_default,
        Positive,
    );
    let lower = pick(
        |h| h.lower_compliance_m5_n,
        "lower_compliance_m5_n",
        2e-9,
        Positive,
    );
    let track_inertia = pick(
        |h| h.track_inertia_kg_m4,
        "track_inertia_kg_m4",
        7.96e6,
        Positive,
    );
    let track_resistance = pick(
        |h| h.track_resistance_n_s_m5,
        "track_resistance_n_s_m5",
        4.2e8,
        Positive,
    );
    let quadratic = pick(
        |h| h.track_resistance_quadratic_n_s2_m8,
        "track_resistance_quadratic_n_s2_m8",
        0.0,
        NonNegative,
    );
    let gap = pick(|h| h.decoupler_gap_m, "decoupler_gap_m", 0.0, NonNegative);
    let area = pick(|h| h.decoupler_area_m2, "decoupler_area_m2", 1e-3, Positive);
    let inertia = pick(
        |h| h.decoupler_inertia_kg_m4,
        "decoupler_inertia_kg_m4",
        1e4,
        Positive,
    );
    let resistance = pick(
        |h| h.decoupler_resistance_n_s_m5,
        "decoupler_resistance_n_s_m5",
        8.8e6,
        Positive,
    );
    let stop = pick(
        |h| h.decoupler_stop_stiffness_n_m5,
        "decoupler_stop_stiffness_n_m5",
        100.0 / upper,
        Positive,
    );
    let decoupler = (gap > 0.0).then_some(Decoupler {
        gap_volume: gap * area,
        inertia,
        resistance,
        stop_stiffness: stop,
        stop_width: 0.1 * gap * area,
    });
    Hydraulic {
        rubber,
        piston_area,
        upper_compliance: upper,
        lower_compliance: lower,
        track_inertia,
        track_resistance,
        track_resistance_quadratic: quadratic,
        decoupler,
    }
}

/// What a hydraulic key must be.
#[derive(Clone, Copy)]
enum Bound {
    Positive,
    NonNegative,
}

#[cfg(test)]
mod tests {
    use super::super::testing::{fails_only, passes};
    use crate::physics::kinds::{AxisElement, MountKind};

    #[test]
    fn the_kind_is_kelvin_unless_told_and_a_mounts_own_wins() {
        let m = passes("");
        assert!(m.elements.iter().all(|e| e.kind == MountKind::Kelvin));
        assert_eq!(
            m.elements[0].axes[2],
            AxisElement::Kelvin(m.mounts[0].axes[2])
        );
        let m = passes("[mounts]\nkind = \"hydraulic\"\n[mounts.2]\nkind = \"kelvin\"");
        let kinds = m.elements.each_ref().map(|e| e.kind);
        assert_eq!(
            kinds,
            [
                MountKind::Hydraulic,
                MountKind::Kelvin,
                MountKind::Hydraulic,
                MountKind::Hydraulic
            ]
        );
        assert!(matches!(m.elements[0].axes[2], AxisElement::Hydraulic(_)));
        assert!(matches!(m.elements[0].axes[0], AxisElement::Kelvin(_)));
    }

    #[test]
    fn hydraulic_keys_are_positive_the_mounts_own_over_everyones() {
        fails_only(
            "[mounts]\nkind = \"hydraulic\"\n[mounts.hydraulic]\npiston_area_m2 = -1.0",
            "model.toml:4: `mounts.hydraulic.piston_area_m2`: expected a finite number > 0, got -1",
        );
        fails_only(
            "[mounts]\nkind = \"hydraulic\"\n[mounts.3.hydraulic]\ndecoupler_gap_m = nan",
            "model.toml:4: `mounts.3.hydraulic.decoupler_gap_m`: expected a finite number ≥ 0, got NaN",
        );
        let m = passes(
            "[mounts]\nkind = \"hydraulic\"\n[mounts.hydraulic]\ntrack_inertia_kg_m4 = 1e7\n\
             [mounts.1.hydraulic]\ntrack_inertia_kg_m4 = 2e7\ndecoupler_gap_m = 5e-4",
        );
        let fluid = |i: usize| match &m.elements[i].axes[2] {
            AxisElement::Hydraulic(h) => *h,
            other => panic!("{other:?}"),
        };
        assert_eq!(fluid(0).track_inertia, 2e7);
        assert_eq!(fluid(1).track_inertia, 1e7);
        assert!(fluid(0).decoupler.is_some() && fluid(1).decoupler.is_none());
        // C₁ by default gives the fluid the rubber's rate.
        assert!((fluid(1).piston_area.powi(2) / fluid(1).upper_compliance - 1.2e6).abs() < 1e-6);
    }

    #[test]
    fn a_hydraulic_table_no_mount_uses_is_warned_of() {
        assert_eq!(
            super::super::testing::implausible(
                "[mounts.hydraulic]\ntrack_inertia_kg_m4 = 1e7\n[mounts.2.hydraulic]\n\
                 decoupler_gap_m = 1e-3"
            ),
            [
                "model.toml:1: `mounts.hydraulic`: no mount is of kind hydraulic: these keys are \
                 not used (a warning)",
                "model.toml:3: `mounts.2.hydraulic`: mount 2 is kelvin, not of kind hydraulic: \
                 these keys are not used (a warning)"
            ]
        );
        assert!(
            super::super::testing::implausible(
                "[mounts.1]\nkind = \"hydraulic\"\n[mounts.hydraulic]\ntrack_inertia_kg_m4 = 1e7"
            )
            .is_empty()
        );
    }

    #[test]
    fn maxwell_branches_are_given_or_fitted_never_both() {
        fails_only(
            "[mounts]\nkind = \"maxwell\"",
            "model.toml:2: `mounts.kind`: kind maxwell needs branches on every axis: give \
             `branches = [[k, tau], …]` or `loss_factor` (with `band_hz`) in `mounts`, \
             `mounts.<axis>`, `mounts.<n>` or `mounts.<n>.<axis>`",
        );
        fails_only(
            "[mounts]\nkind = \"maxwell\"\nloss_factor = 0.1\nbranches = [[1e5, 0.01]]",
            "model.toml:4: `mounts.branches`: give `mounts.branches` or `mounts.loss_factor`, not both",
        );
        fails_only(
            "[mounts]\nkind = \"maxwell\"\nk1 = 0.0\nloss_factor = 0.1\n[mounts.2.z]\n\
             branches = [[1e5, -0.01]]",
            "model.toml:6: `mounts.2.z.branches`: branch 1: expected [k, tau] with k > 0 (N/m) \
             and tau > 0 (s), got [100000.0, -0.01]",
        );
        fails_only(
            "[mounts]\nkind = \"maxwell\"\nk1 = 0.0\nloss_factor = 0.1\nband_hz = [100.0, 2.0]",
            "model.toml:5: `mounts.band_hz`: expected [f_lo, f_hi] with 0 < f_lo < f_hi (Hz), got \
             [100.0, 2.0]",
        );
        fails_only(
            "[mounts]\nkind = \"maxwell\"\nloss_factor = 0.1\nk1 = 62000.0",
            "model.toml:3: `mounts.loss_factor`: k1 = 62000 N s/m gives a loss factor above 0.1 \
             in the band, or too steep for branches to hold it within 10 %; set k1 to 0 (the \
             branches give the loss)",
        );
        let m = passes(
            "[mounts]\nkind = \"maxwell\"\nk1 = 0.0\nloss_factor = 0.1\n\
             [mounts.1.z]\nbranches = [[1e5, 0.01], [2e5, 0.001]]",
        );
        let AxisElement::Maxwell(own) = &m.elements[0].axes[2] else {
            panic!()
        };
        assert_eq!(own.branches, 2);
        let AxisElement::Maxwell(fit) = &m.elements[1].axes[2] else {
            panic!()
        };
        assert_eq!(fit.branches, 3);
    }
}
