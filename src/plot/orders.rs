//! `orders --plot`: the force the mounts pass to the frame against engine speed, one line per
//! order, with the speeds where an order meets a natural frequency marked.

use std::path::{Path, PathBuf};

use super::PlotError;
use super::colours::Colour;
use super::glyphs::Mark;
use super::marks::{Chart, Guide, Series};
use crate::frequency::orders::{OrderCurve, OrderReport};

/// `orders --plot`: the summed frame force √(Σ|F̂ⱼ|²) (peak, N) against rpm on a log axis
/// (`orders`), each order's resonances as big dots on its line and as vertical lines. `name`
/// names the model, `about` what was changed.
pub fn order_pictures(
    dir: &Path,
    name: &str,
    about: &str,
    report: &OrderReport,
) -> Result<Vec<PathBuf>, PlotError> {
    let mut series = Vec::new();
    let mut guides = Vec::new();
    for (i, curve) in report.orders.iter().enumerate() {
        let points: Vec<(f64, f64)> = curve
            .points
            .iter()
            .map(|p| (p.rpm, p.frame_force_total_n))
            .filter(|p| p.1 > 0.0)
            .collect();
        series.push(Series::line(
            format!("order {}", crate::format::short(curve.order, 4)),
            i,
            points,
        ));
        let dots = resonance_dots(curve);
        if !dots.is_empty() {
            series.push(Series::marks("", Mark::BigDots, Colour::Cycle(i), dots));
        }
        for r in &curve.resonances {
            guides.push(Guide {
                value: r.rpm,
                label: String::new(),
            });
        }
    }
    if let Some(first) = guides.first_mut() {
        first.label = "order × rpm/60 = a natural frequency (dots: on that order)".into();
    }
    let modes: Vec<String> = report
        .natural_frequencies_hz
        .iter()
        .map(|f| crate::format::short(*f, 3))
        .collect();
    let chart = Chart {
        title: format!("{name}: force transmitted to the frame by engine order"),
        subtitle: format!(
            "{about}linearised, peak amplitudes, engine loads only; natural frequencies {} Hz",
            modes.join(", ")
        ),
        x_label: "engine speed (rpm)".into(),
        y_label: "transmitted force √(ΣF̂²), peak (N)".into(),
        series,
        log_y: true,
        x_guides: guides,
        ..Chart::default()
    };
    chart.write(dir, "orders")
}

/// The curve's force at each of its resonances, interpolated between the sweep's speeds.
fn resonance_dots(curve: &OrderCurve) -> Vec<(f64, f64)> {
    curve
        .resonances
        .iter()
        .filter_map(|r| {
            let w = curve
                .points
                .windows(2)
                .find(|w| w[0].rpm <= r.rpm && r.rpm <= w[1].rpm)?;
            let (a, b) = (&w[0], &w[1]);
            let t = if b.rpm > a.rpm {
                (r.rpm - a.rpm) / (b.rpm - a.rpm)
            } else {
                0.0
            };
            let f = a.frame_force_total_n + t * (b.frame_force_total_n - a.frame_force_total_n);
            (f > 0.0).then_some((r.rpm, f))
        })
        .collect()
}
