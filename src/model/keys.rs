//! Dotted parameter keys (`mounts.1.z.k1`): the list of valid ones, nearest-key hints for a
//! typo, setting a key in a TOML tree, and finding the line a key stands on in a file.
//!
//! The same keys serve `--set`, model files and sweep axes (docs/schema.md), so they live here
//! once.

use std::collections::BTreeMap;
use std::sync::OnceLock;

use toml::{Table, Value};

use super::file::{
    Coefficients, FrameFile, HydraulicFile, KindName, ModelFile, MountOverride, MountsFile,
    PerMount, ThermalFile,
};

/// Every valid leaf key of a model file, sorted.
pub fn valid_keys() -> &'static [String] {
    static KEYS: OnceLock<Vec<String>> = OnceLock::new();
    KEYS.get_or_init(|| {
        let mut keys = Vec::new();
        let full = Value::try_from(full_example()).expect("the model tree serialises to TOML");
        leaves("", &full, &mut keys);
        keys.sort();
        keys
    })
}

/// Whether `key` names a value in a model file (a leaf, not a table).
pub fn is_valid_key(key: &str) -> bool {
    valid_keys()
        .binary_search_by(|k| k.as_str().cmp(key))
        .is_ok()
}

/// Up to three valid keys nearest to `key`, best first, for "did you mean" hints.
pub fn nearest_keys(key: &str) -> Vec<&'static str> {
    let mut scored: Vec<(f64, &str)> = valid_keys()
        .iter()
        .map(|k| (strsim::jaro_winkler(key, k), k.as_str()))
        .collect();
    scored.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(b.1)));
    scored.into_iter().take(3).map(|(_, k)| k).collect()
}

/// The problem text for an unknown key, with the nearest valid ones.
pub fn unknown_key_problem(key: &str) -> String {
    let hints: Vec<String> = nearest_keys(key)
        .into_iter()
        .map(|k| format!("`{k}`"))
        .collect();
    format!(
        "unknown key; the nearest valid keys are {}",
        hints.join(", ")
    )
}

/// A coefficient table with every coefficient, Maxwell and stop key present.
fn every_coefficient() -> Coefficients {
    Coefficients {
        c1: Some(0.0),
        c2: Some(0.0),
        c3: Some(0.0),
        k1: Some(0.0),
        k2: Some(0.0),
        branches: Some(vec![]),
        loss_factor: Some(0.0),
        band_hz: Some(vec![]),
        gap_m: Some(0.0),
        stop_c1: Some(0.0),
        stop_k1: Some(0.0),
    }
}

/// A hydraulic table with every key present.
fn every_fluid_key() -> HydraulicFile {
    HydraulicFile {
        piston_area_m2: Some(0.0),
        upper_compliance_m5_n: Some(0.0),
        lower_compliance_m5_n: Some(0.0),
        track_inertia_kg_m4: Some(0.0),
        track_resistance_n_s_m5: Some(0.0),
        track_resistance_quadratic_n_s2_m8: Some(0.0),
        decoupler_gap_m: Some(0.0),
        decoupler_area_m2: Some(0.0),
        decoupler_inertia_kg_m4: Some(0.0),
        decoupler_resistance_n_s_m5: Some(0.0),
        decoupler_stop_stiffness_n_m5: Some(0.0),
    }
}

/// A model tree with every optional part present, so that its leaves are all the valid keys.
fn full_example() -> ModelFile {
    let all = every_coefficient();
    let fluid = every_fluid_key();
    let mount = MountOverride {
        c1: Some(0.0),
        c2: Some(0.0),
        c3: Some(0.0),
        k1: Some(0.0),
        k2: Some(0.0),
        angles_deg: Some(vec![0.0; 3]),
        alpha_deg: Some(0.0),
        beta_deg: Some(0.0),
        gamma_deg: Some(0.0),
        kind: Some(KindName::Kelvin),
        hydraulic: Some(fluid.clone()),
        branches: Some(vec![]),
        loss_factor: Some(0.0),
        band_hz: Some(vec![]),
        gap_m: Some(0.0),
        stop_c1: Some(0.0),
        stop_k1: Some(0.0),
        x: Some(all.clone()),
        y: Some(all.clone()),
        z: Some(all.clone()),
    };
    let (engine, torque) = full_engine();
    ModelFile {
        mounts: MountsFile {
            angles_deg: Some(vec![0.0; 3]),
            alpha_deg: Some(0.0),
            beta_deg: Some(0.0),
            gamma_deg: Some(0.0),
            kind: Some(KindName::Kelvin),
            hydraulic: Some(fluid),
            branches: Some(vec![]),
            loss_factor: Some(0.0),
            band_hz: Some(vec![]),
            gap_m: Some(0.0),
            stop_c1: Some(0.0),
            stop_k1: Some(0.0),
            x: Some(all.clone()),
            y: Some(all.clone()),
            z: Some(all),
            m1: Some(mount.clone()),
            m2: Some(mount.clone()),
            m3: Some(mount.clone()),
            m4: Some(mount),
            ..MountsFile::default()
        },
        excitation: full_excitation(),
        engine,
        torque,
        thermal: Some(ThermalFile {
            alpha: PerMount::All(0.0),
            area: PerMount::All(0.0),
            heat_capacity: Some(PerMount::All(0.0)),
            ambient_c: Some(0.0),
            coupling: Some(super::file::CouplingFile {
                stiffness_per_k: Some(0.0),
                damping_law: Some(super::file::DampingLawName::Linear),
                damping_per_k: Some(0.0),
                wlf_c1: Some(0.0),
                wlf_c2_k: Some(0.0),
                wlf_reference_c: Some(0.0),
                activation_energy_j_per_mol: Some(0.0),
                reference_c: Some(0.0),
                floor: Some(0.0),
            }),
        }),
        spectral: super::file::SpectralFile {
            band_hz: Some(0.0),
            ..super::file::SpectralFile::default()
        },
        statics: Some(super::file::StaticsFile::default()),
        ..ModelFile::default()
    }
}

/// The `[excitation]` table with every optional key of every frame motion present.
fn full_excitation() -> super::file::ExcitationFile {
    super::file::ExcitationFile {
        frame: FrameFile {
            amplitudes: Some(vec![0.0; 6]),
            sample_interval: Some(0.0),
            frequencies_hz: Some(vec![0.0; 6]),
            phases_rad: Some(vec![0.0; 6]),
            psd: Some(super::file::PsdFile {
                x0: Some(vec![]),
                y0: Some(vec![]),
                z0: Some(vec![]),
                roll0: Some(vec![]),
                pitch0: Some(vec![]),
                yaw0: Some(vec![]),
                band_hz: Some(vec![]),
            }),
            road: Some(super::file::RoadFile {
                class: Some(String::new()),
                gd_n0: Some(0.0),
                band_hz: Some(vec![]),
                frame_mass_kg: Some(0.0),
                frame_inertia: Some(vec![]),
                frame_position_m: Some(0.0),
                ..super::file::RoadFile::default()
            }),
            file: Some(super::file::SignalFile {
                path: Some(String::new()),
                ..super::file::SignalFile::default()
            }),
            ..FrameFile::default()
        },
    }
}

/// The `[engine]` and `[torque]` tables with every optional key present.
fn full_engine() -> (super::file::EngineFile, super::file::TorqueFile) {
    let engine = super::file::EngineFile {
        crank_axis: Some(vec![0.0; 3]),
        cylinders: Some(4),
        strokes: Some(4),
        ..super::file::EngineFile::default()
    };
    let torque = super::file::TorqueFile {
        firing_amplitude_nm: Some(0.0),
        firing_phase_rad: Some(0.0),
        harmonics: Some(vec![]),
        ..super::file::TorqueFile::default()
    };
    (engine, torque)
}

fn leaves(prefix: &str, value: &Value, out: &mut Vec<String>) {
    match value {
        Value::Table(t) => {
            for (k, v) in t {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                leaves(&key, v, out);
            }
        }
        _ => out.push(prefix.to_string()),
    }
}

/// Every leaf key present in a TOML tree, as dotted paths (arrays are leaves).
pub fn present_keys(table: &Table) -> Vec<String> {
    let mut out = Vec::new();
    for (k, v) in table {
        leaves(k, v, &mut out);
    }
    out
}

/// The unit of a model key's value, for axis labels ("" when it has none).
pub fn unit(key: &str) -> &'static str {
    let leaf = key.rsplit('.').next().unwrap_or(key);
    match leaf {
        "c1" => "N/m",
        "c2" => "N/m²",
        "c3" => "N/m³",
        "k1" => "N s/m",
        "k2" => "N s²/m²",
        "mass" | "reciprocating_mass" => "kg",
        "inertia" | "products" => "kg m²",
        "speed_rpm" => "rpm",
        "crank_radius" | "divergence_limit" | "positions" | "force_point" | "gap_m" => "m",
        "stop_c1" => "N/m",
        "stop_k1" => "N s/m",
        "mounting_angle_deg" | "angles_deg" | "alpha_deg" | "beta_deg" | "gamma_deg" => "°",
        "engine_torque" | "firing_amplitude_nm" => "N m",
        "firing_phase_rad" => "rad",
        "harmonics" => "[[order, N m, rad]]",
        "amplitude" | "amplitudes" => "m or rad",
        "sample_interval" | "dt" => "s",
        "frequencies_hz" => "Hz",
        "phases_rad" => "rad",
        "alpha" => "W/(m² K)",
        "area" => "m²",
        "heat_capacity" => "J/K",
        "ambient_c" | "reference_c" | "wlf_reference_c" => "°C",
        "stiffness_per_k" | "damping_per_k" => "1/K",
        "wlf_c2_k" => "K",
        "activation_energy_j_per_mol" => "J/mol",
        "band_hz" => "Hz",
        "speed_kmh" => "km/h",
        "wheelbase_m" | "track_m" | "powertrain_position_m" => "m",
        "sprung_mass_kg" | "unsprung_mass_kg" => "kg",
        "tyre_stiffness" | "suspension_stiffness" => "N/m",
        "suspension_damping" => "N s/m",
        "gd_n0" => "m³",
        "highpass_hz" => "Hz",
        "x0" | "y0" | "z0" | "roll0" | "pitch0" | "yaw0" => "[[Hz, (m/s²)²/Hz or (rad/s²)²/Hz]]",
        "branches" => "[[N/m, s]]",
        "piston_area_m2" | "decoupler_area_m2" => "m²",
        "upper_compliance_m5_n" | "lower_compliance_m5_n" => "m⁵/N",
        "track_inertia_kg_m4" | "decoupler_inertia_kg_m4" => "kg/m⁴",
        "track_resistance_n_s_m5" | "decoupler_resistance_n_s_m5" => "N s/m⁵",
        "track_resistance_quadratic_n_s2_m8" => "N s²/m⁸",
        "decoupler_gap_m" => "m",
        "decoupler_stop_stiffness_n_m5" => "N/m⁵",
        _ => "",
    }
}

/// Why a `--set` or axis assignment could not be made.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum SetProblem {
    /// The key names no value of a model file.
    Unknown,
    /// The key passes through something that is not a table (e.g. `body.mass.x`).
    NotATable(String),
}

/// Sets the leaf `key` (dotted) of `table` to `value`, creating the tables on the way.
pub fn set_key(table: &mut Table, key: &str, value: Value) -> Result<(), SetProblem> {
    if !is_valid_key(key) {
        return Err(SetProblem::Unknown);
    }
    let parts: Vec<&str> = key.split('.').collect();
    let (leaf, path) = parts.split_last().expect("split yields at least one part");
    let mut here = table;
    let mut walked = String::new();
    for part in path {
        if !walked.is_empty() {
            walked.push('.');
        }
        walked.push_str(part);
        let entry = here
            .entry(part.to_string())
            .or_insert_with(|| Value::Table(Table::new()));
        here = match entry {
            Value::Table(t) => t,
            _ => return Err(SetProblem::NotATable(walked)),
        };
    }
    here.insert(leaf.to_string(), value);
    Ok(())
}

/// Parses the value of a `--set KEY=VALUE` as TOML; a bare word that is not TOML (`sine`)
/// is taken as a string, as a user typing it on a shell line means.
pub fn parse_value(text: &str) -> Result<Value, String> {
    let wrapped = format!("v = {text}");
    match wrapped.parse::<Table>() {
        Ok(mut t) => Ok(t.remove("v").expect("the wrapper defines v")),
        Err(e) => {
            let bare = !text.is_empty()
                && text
                    .chars()
                    .all(|c| c.is_alphanumeric() || c == '-' || c == '_');
            // A number TOML cannot hold (300 digits) stays a word too: the key's own check
            // then names what it expects.
            if bare {
                Ok(Value::String(text.to_string()))
            } else {
                Err(format!(
                    "`{}` is not a TOML value: {}",
                    crate::format::shortened(text),
                    e.message().trim()
                ))
            }
        }
    }
}

/// The 1-based line of every key (tables and leaves) in a TOML text, by dotted path.
pub fn key_lines(text: &str) -> BTreeMap<String, usize> {
    let mut out = BTreeMap::new();
    if let Ok(doc) = toml::de::DeTable::parse(text) {
        walk_lines(text, "", doc.get_ref(), &mut out);
    }
    out
}

fn walk_lines(
    text: &str,
    prefix: &str,
    table: &toml::de::DeTable<'_>,
    out: &mut BTreeMap<String, usize>,
) {
    for (k, v) in table.iter() {
        let key = if prefix.is_empty() {
            k.get_ref().to_string()
        } else {
            format!("{prefix}.{}", k.get_ref())
        };
        out.entry(key.clone())
            .or_insert_with(|| line_of(text, k.span().start));
        match v.get_ref() {
            toml::de::DeValue::Table(t) => walk_lines(text, &key, t, out),
            // Arrays of tables ([[axis]]) by index: `axis.0.key`.
            toml::de::DeValue::Array(items) => {
                for (i, item) in items.iter().enumerate() {
                    if let toml::de::DeValue::Table(t) = item.get_ref() {
                        let at = format!("{key}.{i}");
                        out.entry(at.clone())
                            .or_insert_with(|| line_of(text, item.span().start));
                        walk_lines(text, &at, t, out);
                    }
                }
            }
            _ => {}
        }
    }
}

/// The line of `key` in a [`key_lines`] map, or of the nearest table above it that stands
/// in the file (a key set by a `[mounts.1.z]` header has that header's line).
pub fn line_of_key(lines: &BTreeMap<String, usize>, key: &str) -> Option<usize> {
    let mut probe = key;
    loop {
        if let Some(l) = lines.get(probe) {
            return Some(*l);
        }
        probe = &probe[..probe.rfind('.')?];
    }
}

/// The 1-based line holding byte `offset` of `text`.
pub fn line_of(text: &str, offset: usize) -> usize {
    text.as_bytes()[..offset.min(text.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// The key whose value is a path to a signal file: relative to the file that gives it.
pub const SIGNAL_PATH_KEY: &str = "excitation.frame.file.path";

/// `value` with a relative path string made relative to `folder` (a path given in a model or
/// sweep file means a path beside that file).
pub fn beside(value: &Value, folder: &std::path::Path) -> Value {
    match value {
        Value::String(s)
            if std::path::Path::new(s).is_relative() && !folder.as_os_str().is_empty() =>
        {
            Value::String(folder.join(s).to_string_lossy().into_owned())
        }
        other => other.clone(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn contract_keys_are_valid() {
        for key in [
            "mounts.k1",
            "mounts.z.k1",
            "mounts.1.z.k1",
            "engine.speed_rpm",
            "excitation.frame.amplitude",
            "excitation.frame.amplitudes",
            "solver.dt",
            "solver.steps",
            "spectral.nperseg",
            "thermal.alpha",
            "body.products",
        ] {
            assert!(is_valid_key(key), "{key}");
        }
        assert!(!is_valid_key("mounts"));
        assert!(!is_valid_key("mounts.5.z.k1"));
    }

    #[test]
    fn typo_suggests_the_key_meant() {
        assert_eq!(nearest_keys("mounts.k11")[0], "mounts.k1");
        assert_eq!(nearest_keys("engine.speed")[0], "engine.speed_rpm");
    }

    #[test]
    fn set_creates_nested_tables() {
        let mut t = Table::new();
        set_key(&mut t, "mounts.1.z.k1", Value::Float(5.0)).unwrap();
        assert_eq!(t["mounts"]["1"]["z"]["k1"].as_float(), Some(5.0));
        assert_eq!(
            set_key(&mut t, "mounts.k", Value::Float(1.0)),
            Err(SetProblem::Unknown)
        );
    }

    #[test]
    fn values_parse_as_toml_or_bare_words() {
        assert_eq!(parse_value("3").unwrap(), Value::Integer(3));
        assert_eq!(parse_value("sine").unwrap(), Value::String("sine".into()));
        assert!(parse_value("[1, 2").is_err());
    }

    #[test]
    fn lines_of_keys() {
        let text = "[body]\nmass = 3\n\n[mounts.1.z]\nk1 = 2\n";
        let lines = key_lines(text);
        assert_eq!(lines["body.mass"], 2);
        assert_eq!(lines["mounts.1.z.k1"], 5);
    }
}
