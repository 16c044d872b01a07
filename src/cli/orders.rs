//! `mountsweep orders`: the linearised powertrain's response to each engine order over a range
//! of speeds — a table per order, or the JSON or CSV of docs/schema.md, and a picture.

use std::fmt::Write as _;
use std::path::PathBuf;

use mountsweep::{OrderReport, OrderRequest, RpmGrid};

use super::Failure;

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    model: super::simulate::ModelArgs,
    /// Engine speeds: N speeds evenly from LO to HI rpm, both included.
    #[arg(long, value_name = "LO:HI:N")]
    rpm: String,
    /// The orders to report (default: every order the engine excites), e.g. --orders 2,3.
    #[arg(long, value_name = "ORDER,ORDER,...", value_delimiter = ',')]
    orders: Option<Vec<f64>>,
    /// Print the sweep as one JSON object on stdout (docs/schema.md).
    #[arg(long, conflicts_with = "csv")]
    json: bool,
    /// Print the sweep as CSV on stdout, one row per order and speed (docs/schema.md).
    #[arg(long)]
    csv: bool,
    /// Draw the transmitted force against speed (PNG and SVG) into this folder.
    #[arg(long, value_name = "DIR")]
    plot: Option<PathBuf>,
}

pub fn run(args: Args) -> Result<(), Failure> {
    let (source, name) = args.model.load()?;
    let model = source.build()?;
    let request = OrderRequest {
        rpm: RpmGrid::parse(&args.rpm).map_err(|e| Failure::BadInput(e.into()))?,
        orders: args.orders.clone(),
    };
    if let Some(dir) = &args.plot {
        super::plot_folder(dir)?;
    }
    let report = mountsweep::orders(&model, &request).map_err(|e| Failure::BadInput(e.into()))?;
    for n in &report.notes {
        note!("note: {n}");
    }
    let mut pictures = Vec::new();
    if let Some(dir) = &args.plot {
        let about = match args.model.sets.len() {
            0 => String::new(),
            _ => format!("with --set {}; ", args.model.sets.join(", ")),
        };
        pictures = mountsweep::plot::order_pictures(dir, &name, &about, &report)
            .map_err(|e| Failure::Failed(e.into()))?;
    }
    if args.json {
        let text = serde_json::to_string(&report).map_err(|e| Failure::Failed(e.into()))?;
        outln!("{text}");
    } else if args.csv {
        out!("{}", report.csv());
    } else {
        out!("{}", summary(&name, &report));
        for p in &pictures {
            outln!("picture: {}", p.display());
        }
    }
    Ok(())
}

/// A table per order: speed, frequency, the frame force and its axes, the heat, the isolation.
fn summary(name: &str, r: &OrderReport) -> String {
    let mut out = String::new();
    let modes: Vec<String> = r
        .natural_frequencies_hz
        .iter()
        .map(|f| format!("{f:.2}"))
        .collect();
    let _ = writeln!(
        out,
        "{name}: linearised, engine loads only, peak amplitudes (RMS = peak/√2)\n\
         natural frequencies (Hz): {}",
        modes.join(", ")
    );
    for curve in &r.orders {
        let sources: Vec<&str> = curve.sources.iter().map(|s| s.name()).collect();
        let _ = writeln!(
            out,
            "\norder {} ({})",
            mountsweep::format::short(curve.order, 6),
            sources.join(", ")
        );
        for res in &curve.resonances {
            let _ = writeln!(
                out,
                "  meets mode {} ({:.2} Hz) at {:.0} rpm",
                res.mode, res.natural_hz, res.rpm
            );
        }
        let _ = writeln!(
            out,
            "     rpm      f Hz   frame F N      Fx N       Fy N       Fz N     heat W  F isol.  M isol."
        );
        let ratio =
            |x: Option<f64>| x.map_or_else(|| "       -".to_string(), |x| format!("{x:>8.3}"));
        for p in &curve.points {
            let _ = writeln!(
                out,
                "{:>8.0}{:>10.2}{:>12.4e}{:>11.3e}{:>11.3e}{:>11.3e}{:>11.3e} {} {}",
                p.rpm,
                p.frequency_hz,
                p.frame_force_total_n,
                p.frame_force_n[0],
                p.frame_force_n[1],
                p.frame_force_n[2],
                p.power_w,
                ratio(p.force_isolation),
                ratio(p.moment_isolation)
            );
        }
    }
    out
}
