//! Labels in words: a result column as a quantity with its unit, a swept key as an axis
//! title, a setting as `key = value unit`.

use crate::format::short;

/// A result column's quantity in words with its unit: `heat_j` → "heat (J)".
pub fn quantity(column: &str) -> String {
    let unit = unit_of(column);
    if unit.is_empty() {
        words(column)
    } else {
        format!("{} ({unit})", words(column))
    }
}

/// The unit of a result column (or of a derived quantity, by its name's suffix).
pub(super) fn unit_of(column: &str) -> &'static str {
    crate::sweep::result_column(column)
        .map(|c| c.unit)
        .filter(|u| !u.is_empty())
        .unwrap_or_else(|| crate::rank::unit(column))
}

/// A result column (or one of `rank`'s derived quantities) in words, without its unit.
pub fn words(column: &str) -> String {
    let known = [
        ("heat_j", "heat"),
        ("work_total_j", "work into the mounts"),
        ("flux_mean_w", "mean heat flux"),
        ("flux_rms_w", "heat flux RMS"),
        ("flux_max_w", "largest heat flux"),
        ("flux_min_w", "smallest heat flux"),
        ("f_z_hz", "vertical natural frequency"),
        ("force_rms_n", "transmitted force RMS"),
        ("force_rms_x_n", "transmitted force RMS, x"),
        ("force_rms_y_n", "transmitted force RMS, y"),
        ("force_rms_z_n", "transmitted force RMS, z"),
        ("deform_peak_xy_m", "horizontal peak deformation"),
        ("deform_peak_max_m", "largest peak deformation"),
        ("deform_peak_x_m", "peak deformation, x"),
        ("deform_peak_y_m", "peak deformation, y"),
        ("deform_peak_z_m", "peak deformation, z"),
        ("temp_rise_max_k", "largest steady temperature rise"),
    ];
    if let Some((_, w)) = known.iter().find(|(c, _)| *c == column) {
        return (*w).to_string();
    }
    let stem = ["_j", "_w", "_hz", "_m", "_n", "_k", "_s", "_pct", "_deg"]
        .iter()
        .find_map(|s| column.strip_suffix(s))
        .unwrap_or(column);
    stem.replace('_', " ")
}

/// A swept key as an axis title: what it is, the key, its unit (`mounts.z.c1` → "linear
/// stiffness mounts.z.c1 (N/m)").
pub fn key_label(key: &str) -> String {
    let leaf = key.rsplit('.').next().unwrap_or(key);
    // Words only where the key's last part does not say it.
    let what = match leaf {
        "c1" => "linear stiffness ",
        "c2" => "quadratic stiffness ",
        "c3" => "cubic stiffness ",
        "k1" => "linear damping ",
        "k2" => "quadratic damping ",
        "area" => "convection area ",
        "alpha" => "heat-transfer coefficient ",
        _ => "",
    };
    match crate::model::keys::unit(key) {
        "" => format!("{what}{key}"),
        u => format!("{what}{key} ({u})"),
    }
}

/// `key = value unit` with the value rounded, for legends and subtitles.
pub fn setting(key: &str, value: f64) -> String {
    match crate::model::keys::unit(key) {
        "" => format!("{key} = {}", short(value, 4)),
        u => format!("{key} = {} {u}", short(value, 4)),
    }
}
