//! `characterize --plot`: a mount's dynamic stiffness |K*| and loss angle against frequency,
//! one line per amplitude, on a log frequency axis: the two pictures of a mount's datasheet.

use std::path::{Path, PathBuf};

use super::PlotError;
use super::marks::{Chart, Series};
use crate::physics::kinds::rig::Point;

/// `stiffness` (|K*|) and `loss-angle` against frequency from `points`, one line per
/// amplitude in the order met. `name` names the model, `about` the mount and axis.
pub fn characterize_pictures(
    dir: &Path,
    name: &str,
    about: &str,
    points: &[Point],
) -> Result<Vec<PathBuf>, PlotError> {
    let mut amplitudes: Vec<f64> = Vec::new();
    for p in points {
        if !amplitudes.contains(&p.amplitude_m) {
            amplitudes.push(p.amplitude_m);
        }
    }
    let lines = |value: fn(&Point) -> f64| -> Vec<Series> {
        amplitudes
            .iter()
            .enumerate()
            .map(|(i, &x)| {
                let line: Vec<(f64, f64)> = points
                    .iter()
                    .filter(|p| p.amplitude_m == x)
                    .map(|p| (p.frequency_hz, value(p)))
                    .collect();
                Series::line(format!("X = {} mm", x * 1e3), i, line)
            })
            .collect()
    };
    let mut written = Vec::new();
    let stiffness = Chart {
        title: format!("{name}: dynamic stiffness"),
        subtitle: format!("{about}; first harmonic of the force under X sin 2πft"),
        x_label: "frequency (Hz)".into(),
        y_label: "dynamic stiffness |K*| (N/m)".into(),
        log_x: true,
        series: lines(|p| p.stiffness_n_m),
        ..Chart::default()
    };
    written.extend(stiffness.write(dir, "stiffness")?);
    let angle = Chart {
        title: format!("{name}: loss angle"),
        subtitle: format!("{about}; arg K*, the phase of the force ahead of the deformation"),
        x_label: "frequency (Hz)".into(),
        y_label: "loss angle (°)".into(),
        log_x: true,
        series: lines(|p| p.loss_angle_deg),
        ..Chart::default()
    };
    written.extend(angle.write(dir, "loss-angle")?);
    Ok(written)
}
