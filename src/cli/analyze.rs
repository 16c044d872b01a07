//! `mountsweep analyze`: partial coherence of a user's own measured signals.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::anyhow;
use mountsweep::signals::Signals;
use mountsweep::spectral::{CoherenceSummary, condition, welch_record};

use super::Failure;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// CSV (a header row of names) or Parquet file: the inputs in conditioning order, the
    /// output last (or named by --output).
    signals: PathBuf,
    /// Sampling frequency (Hz).
    #[arg(long)]
    fs: f64,
    /// Welch segment length (samples, at least 16).
    #[arg(long, default_value_t = 4096)]
    nperseg: usize,
    /// The column that is the output; the other columns are the inputs, in file order.
    #[arg(long, value_name = "COLUMN")]
    output: Option<String>,
    /// Print the coherence object as JSON on stdout.
    #[arg(long)]
    json: bool,
}

pub fn run(args: Args) -> Result<(), Failure> {
    let bad = |m: String| Failure::BadInput(anyhow!(m));
    if !(args.fs.is_finite() && args.fs > 0.0) {
        return Err(bad(format!(
            "--fs: expected a sampling frequency > 0 Hz, got {}",
            args.fs
        )));
    }
    if args.nperseg < 16 {
        return Err(bad(format!(
            "--nperseg: expected at least 16 samples per segment, got {}",
            args.nperseg
        )));
    }
    let mut signals = Signals::read(&args.signals).map_err(|e| Failure::BadInput(e.into()))?;
    let file = args.signals.display();
    if let Some(name) = &args.output {
        if !signals.move_to_end(name) {
            return Err(bad(format!(
                "--output {name}: {file} has no such column; its columns are {}",
                signals.names.join(", ")
            )));
        }
    }
    if signals.names.len() < 2 {
        return Err(bad(format!(
            "{file}: expected at least two columns (one or more inputs and the output), got {}",
            signals.names.len()
        )));
    }
    if signals.len() < args.nperseg {
        return Err(bad(format!(
            "{file}: the record has {} samples, shorter than one segment of {}; pass \
             --nperseg with at most {} (and at least 16)",
            signals.len(),
            args.nperseg,
            signals.len()
        )));
    }
    let spectra = welch_record(&signals.columns, args.nperseg, args.fs);
    let inputs: Vec<&str> = signals.names[..signals.names.len() - 1]
        .iter()
        .map(String::as_str)
        .collect();
    let summary = condition(&spectra).summary(&inputs, args.nperseg, spectra.averages);
    if args.json {
        outln!("{}", summary.json());
    } else {
        let output = signals.names.last().expect("at least two columns");
        outln!(
            "{file}: {} samples at {} Hz, output `{output}`",
            signals.len(),
            args.fs
        );
        out!("{}", coherence_table(&summary));
    }
    Ok(())
}

/// Partial coherences, each input conditioned on the ones before it, and the multiple one.
pub fn coherence_table(s: &CoherenceSummary) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "\npartial coherence (nperseg {}, {} averages; estimator bias ≈ 1/{} = {:.4})",
        s.nperseg,
        s.averages,
        s.averages,
        1.0 / s.averages.max(1) as f64
    );
    let _ = writeln!(out, "  input             min        max        rms   bins");
    let rows = s
        .inputs
        .iter()
        .map(String::as_str)
        .zip(&s.partial)
        .chain([("multiple", &s.multiple)]);
    for (name, r) in rows {
        match r {
            Some(r) => {
                let _ = writeln!(
                    out,
                    "  {name:<12}{:>10.4}{:>11.4}{:>11.4}{:>7}",
                    r.min, r.max, r.rms, r.bins_used
                );
            }
            None => {
                let _ = writeln!(out, "  {name:<12}   (no usable bin: the input never moves)");
            }
        }
    }
    out
}
