//! `mountsweep characterize`: one mount element alone on a simulated dynamic-stiffness rig
//! (docs/physics.md §11), its |K*| and loss angle over frequency and amplitude, as a table, JSON
//! (docs/schema.md) or CSV, and the two datasheet pictures.

use std::path::PathBuf;

use mountsweep::physics::AXES;
use mountsweep::physics::kinds::rig::{self, Point};
use mountsweep::physics::kinds::{AxisElement, Element};

use super::Failure;

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    model: super::simulate::ModelArgs,
    /// The mount to test, 1–4.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u8).range(1..=4))]
    mount: u8,
    /// The mount's own axis driven (u, v, w written x, y, z; a hydraulic mount's fluid is on z).
    #[arg(long, value_enum, default_value_t = Axis::Z)]
    axis: Axis,
    /// Frequencies (Hz): a list `5,10,20`, or `LO:HI:N`, N frequencies evenly spaced on a log
    /// axis from LO to HI.
    #[arg(long = "freq-hz", value_name = "LIST|LO:HI:N", default_value = "1:200:50",
          value_parser = frequencies, allow_hyphen_values = true)]
    freq_hz: List,
    /// Amplitudes X of the drive X sin 2πft (m), a list.
    #[arg(long = "amplitude-m", value_name = "LIST", default_value = "5e-5,5e-4,2e-3",
          value_parser = amplitudes, allow_hyphen_values = true)]
    amplitude_m: List,
    /// Print one JSON object on stdout instead of the table.
    #[arg(long, conflicts_with = "csv")]
    json: bool,
    /// Print CSV on stdout instead of the table.
    #[arg(long)]
    csv: bool,
    /// Draw |K*| and the loss angle against frequency (PNG and SVG) into this folder.
    #[arg(long, value_name = "DIR")]
    plot: Option<PathBuf>,
}

/// A mount's local axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum Axis {
    X,
    Y,
    Z,
}

/// Numbers from the command line, each finite and > 0.
#[derive(Debug, Clone, PartialEq)]
pub struct List(Vec<f64>);

/// `a,b,c`: finite positive numbers.
fn amplitudes(text: &str) -> Result<List, String> {
    let values: Result<Vec<f64>, String> = text
        .split(',')
        .map(|p| {
            let p = p.trim();
            match p.parse::<f64>() {
                Ok(x) if x.is_finite() && x > 0.0 => Ok(x),
                _ => Err(format!("`{p}` is not a number > 0")),
            }
        })
        .collect();
    values.map(List)
}

/// `a,b,c` or `LO:HI:N` (N ≥ 2 frequencies evenly spaced on a log axis, or LO alone for N = 1).
fn frequencies(text: &str) -> Result<List, String> {
    let parts: Vec<&str> = text.split(':').collect();
    match parts.as_slice() {
        [_] => amplitudes(text),
        [lo, hi, n] => {
            let List(ends) = amplitudes(&format!("{lo},{hi}"))?;
            let n: usize = n
                .trim()
                .parse()
                .ok()
                .filter(|&n| n >= 1)
                .ok_or_else(|| format!("`{n}` is not a count ≥ 1"))?;
            if ends[1] < ends[0] {
                return Err(format!("LO {} above HI {}", ends[0], ends[1]));
            }
            let ratio = ends[1] / ends[0];
            Ok(List(if n == 1 {
                vec![ends[0]]
            } else {
                (0..n)
                    .map(|i| ends[0] * ratio.powf(i as f64 / (n - 1) as f64))
                    .collect()
            }))
        }
        _ => Err("expected a list `5,10,20` or `LO:HI:N`".into()),
    }
}

/// One line of the JSON and CSV: a point with the exact K* beside it for a linear element.
#[derive(Debug, serde::Serialize)]
struct Row {
    frequency_hz: f64,
    amplitude_m: f64,
    stiffness_n_m: f64,
    loss_angle_deg: f64,
    energy_per_cycle_j: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    exact_stiffness_n_m: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    exact_loss_angle_deg: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    exact_energy_per_cycle_j: Option<f64>,
}

/// The JSON report of docs/schema.md.
#[derive(Debug, serde::Serialize)]
struct Report {
    mount: u8,
    axis: &'static str,
    kind: &'static str,
    /// Whether the element is linear, so that the exact K* is its answer.
    linear: bool,
    /// The static deformation d_s the test drives about (m): the mount's with `[statics]`,
    /// else 0.
    static_deformation_m: f64,
    points: Vec<Row>,
}

impl Row {
    fn of(p: &Point, element: &AxisElement) -> Self {
        let exact = element.is_linear().then(|| {
            let k = element.complex_stiffness(2.0 * std::f64::consts::PI * p.frequency_hz);
            let x2 = p.amplitude_m * p.amplitude_m;
            (
                k.norm(),
                k.arg().to_degrees(),
                std::f64::consts::PI * x2 * k.im,
            )
        });
        Row {
            frequency_hz: p.frequency_hz,
            amplitude_m: p.amplitude_m,
            stiffness_n_m: p.stiffness_n_m,
            loss_angle_deg: p.loss_angle_deg,
            energy_per_cycle_j: p.energy_per_cycle_j,
            exact_stiffness_n_m: exact.map(|e| e.0),
            exact_loss_angle_deg: exact.map(|e| e.1),
            exact_energy_per_cycle_j: exact.map(|e| e.2),
        }
    }
}

pub fn run(args: Args) -> Result<(), Failure> {
    let (source, name) = args.model.load()?;
    let model = source.build()?;
    if let Some(dir) = &args.plot {
        super::plot_folder(dir)?;
    }
    let mount = usize::from(args.mount) - 1;
    let axis = args.axis as usize;
    let elements = model.elements(mount);
    let element = &elements.axes[axis];
    // With [statics] the rig drives the mount about its static deformation, as a rig preloads
    // a mount to its share of the weight.
    let static_m = model
        .statics()
        .map_or(0.0, |s| s.mounts[mount].deformation_m[axis]);
    // Amplitude by amplitude, each over the frequencies: the plot's lines.
    let points: Vec<Point> = args
        .amplitude_m
        .0
        .iter()
        .flat_map(|&x| {
            args.freq_hz
                .0
                .iter()
                .map(move |&f| rig::test_point(element, static_m, f, x))
        })
        .collect();
    let report = Report {
        mount: args.mount,
        axis: AXES[axis],
        kind: element.kind().name(),
        linear: element.is_linear(),
        static_deformation_m: static_m,
        points: points.iter().map(|p| Row::of(p, element)).collect(),
    };
    if let Some(dir) = &args.plot {
        let title = match args.model.sets.len() {
            0 => name.clone(),
            n => format!("{name} with {n} --set"),
        };
        let about = format!(
            "mount {} axis {}, {} ({} states)",
            args.mount,
            report.axis,
            report.kind,
            element.states()
        );
        mountsweep::plot::characterize_pictures(dir, &title, &about, &points)
            .map_err(|e| Failure::Failed(e.into()))?;
    }
    if args.json {
        let text = serde_json::to_string_pretty(&report).map_err(|e| Failure::Failed(e.into()))?;
        outln!("{text}");
    } else if args.csv {
        print_csv(&report)?;
    } else {
        print_table(&name, &report)?;
    }
    Ok(())
}

fn print_csv(r: &Report) -> Result<(), Failure> {
    let mut header = "frequency_hz,amplitude_m,stiffness_n_m,loss_angle_deg,energy_per_cycle_j";
    if r.linear {
        header = "frequency_hz,amplitude_m,stiffness_n_m,loss_angle_deg,energy_per_cycle_j,\
                  exact_stiffness_n_m,exact_loss_angle_deg,exact_energy_per_cycle_j";
    }
    outln!("{header}");
    for p in &r.points {
        out!(
            "{},{},{},{},{}",
            p.frequency_hz,
            p.amplitude_m,
            p.stiffness_n_m,
            p.loss_angle_deg,
            p.energy_per_cycle_j
        );
        if let (Some(k), Some(a), Some(e)) = (
            p.exact_stiffness_n_m,
            p.exact_loss_angle_deg,
            p.exact_energy_per_cycle_j,
        ) {
            out!(",{k},{a},{e}");
        }
        outln!("");
    }
    Ok(())
}

fn print_table(name: &str, r: &Report) -> Result<(), Failure> {
    outln!(
        "{name}: mount {} axis {}, {}{}{}",
        r.mount,
        r.axis,
        r.kind,
        if r.linear {
            " (linear: exact K* beside)"
        } else {
            ""
        },
        if r.static_deformation_m != 0.0 {
            format!(
                "; about its static deformation {:.4} mm",
                r.static_deformation_m * 1e3
            )
        } else {
            String::new()
        }
    );
    outln!(
        "{:>10} {:>10} {:>12} {:>9} {:>12}{}",
        "f (Hz)",
        "X (mm)",
        "|K*| (N/m)",
        "angle (°)",
        "∮F dx (J)",
        if r.linear {
            "  exact |K*|  exact (°)"
        } else {
            ""
        }
    );
    for p in &r.points {
        out!(
            "{:>10.3} {:>10.4} {:>12.5e} {:>9.3} {:>12.5e}",
            p.frequency_hz,
            p.amplitude_m * 1e3,
            p.stiffness_n_m,
            p.loss_angle_deg,
            p.energy_per_cycle_j
        );
        if let (Some(k), Some(a)) = (p.exact_stiffness_n_m, p.exact_loss_angle_deg) {
            out!("  {k:>11.5e} {a:>9.3}");
        }
        outln!("");
    }
    Ok(())
}
