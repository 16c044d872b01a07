//! `mountsweep sensitivity`: which factors of a sampled sweep drive a metric.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::anyhow;
use mountsweep::explore::morris::MorrisIndices;
use mountsweep::explore::sobol::{Convergence, SobolIndices};
use mountsweep::explore::stats::Bootstrap;
use mountsweep::sensitivity::{self, Indices, MetricReport, Options, Report};
use mountsweep::sweep::{Plan, SweepFile, store};

use super::Failure;

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum OnFailure {
    /// Exit 2 naming the designs with a failed replicate.
    Refuse,
    /// Leave out every base point (trajectory) that touches one.
    Drop,
}

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Results table of a sampled sweep (`[design]` with method saltelli or morris).
    results: PathBuf,
    /// The sweep file that made the table.
    #[arg(long, value_name = "SWEEP.toml")]
    sweep: PathBuf,
    /// Result column to analyse (repeatable; default heat_j).
    #[arg(long = "metric", value_name = "COLUMN")]
    metrics: Vec<String>,
    /// Analyse ln Y rather than Y (for metrics that span decades, like heat).
    #[arg(long)]
    log: bool,
    /// Bootstrap resamples for the confidence intervals (at least 2: one resample has no
    /// spread to give an interval).
    #[arg(long, default_value_t = 1000, value_parser = clap::value_parser!(u32).range(2..=1_000_000))]
    resamples: u32,
    /// Seed of the bootstrap (default: the sweep's seed).
    #[arg(long)]
    seed: Option<u64>,
    /// What to do with designs whose jobs failed.
    #[arg(long, value_enum, default_value_t = OnFailure::Refuse)]
    on_failure: OnFailure,
    /// Print one JSON object on stdout instead of the tables.
    #[arg(long)]
    json: bool,
    /// Write the indices, one row per metric and factor, to this CSV file.
    #[arg(long, value_name = "FILE")]
    csv: Option<PathBuf>,
    /// Draw S1 and ST with their intervals (Morris: μ* against σ) into this folder.
    #[arg(long, value_name = "DIR")]
    plot: Option<PathBuf>,
}

pub fn run(args: Args) -> Result<(), Failure> {
    let bad = |e: anyhow::Error| Failure::BadInput(e);
    let file = SweepFile::load(&args.sweep).map_err(|e| bad(e.into()))?;
    let plan = Plan::expand(file).map_err(|e| bad(e.into()))?;
    let path = &args.results;
    let table = store::read_table(path, &plan.param_keys()).map_err(|e| bad(e.into()))?;
    let meta = &table.meta;
    if meta.model_fingerprint != plan.fingerprint() {
        return Err(bad(anyhow!(
            "{}: results of another model than {} makes (fingerprint {}, the sweep's is {}); \
             pass the sweep file that made the table",
            path.display(),
            args.sweep.display(),
            meta.model_fingerprint,
            plan.fingerprint()
        )));
    }
    if meta.plan_hash != plan.plan_hash() {
        return Err(bad(anyhow!(
            "{}: made by another plan than {} (another design, factors, replicates or seed); \
             run `mountsweep run {}` to bring the table to this plan",
            path.display(),
            args.sweep.display(),
            args.sweep.display()
        )));
    }
    let options = Options {
        metrics: if args.metrics.is_empty() {
            vec!["heat_j".to_string()]
        } else {
            args.metrics.clone()
        },
        log: args.log,
        bootstrap: Bootstrap {
            resamples: args.resamples as usize,
            seed: args.seed.unwrap_or(plan.file().seed),
            ..Bootstrap::default()
        },
        drop_failed: args.on_failure == OnFailure::Drop,
    };
    let report = sensitivity::analyze(&plan, &table.rows, &options)
        .map_err(|e| bad(anyhow!("{}: {e}", path.display())))?;
    if let Some(csv) = &args.csv {
        std::fs::write(csv, csv_of(&report))
            .map_err(|e| Failure::Failed(anyhow!("cannot write {}: {e}", csv.display())))?;
    }
    let mut pictures = Vec::new();
    if let Some(dir) = &args.plot {
        super::plot_folder(dir)?;
        pictures =
            mountsweep::plot::sensitivity_pictures(dir, &plan.file().name, &report, options.log)
                .map_err(|e| Failure::Failed(e.into()))?;
    }
    if args.json {
        let json = serde_json::to_string(&report.json()).expect("the report serialises");
        outln!("{json}");
    } else {
        out!("{}", text_of(&report, &options));
        for p in pictures {
            outln!("picture: {}", p.display());
        }
    }
    Ok(())
}

/// The report as text: per metric a headline, its table of indices and the noise share.
fn text_of(r: &Report, options: &Options) -> String {
    let mut s = String::new();
    let width = r.factors.iter().map(|f| f.len()).max().unwrap_or(6).max(6);
    for m in &r.metrics {
        headline(&mut s, r, m, options);
        match &m.indices {
            Indices::Sobol {
                indices,
                convergence,
            } => sobol_text(&mut s, r, m, indices, convergence.as_ref(), width),
            Indices::Morris(ix) => morris_text(&mut s, r, ix, width),
        }
        noise_line(&mut s, m);
    }
    s
}

/// What Y is, how many replicates it averages and how many base points (trajectories) hold.
fn headline(s: &mut String, r: &Report, m: &MetricReport, options: &Options) {
    let y = if options.log {
        format!("ln({})", m.metric)
    } else {
        m.metric.clone()
    };
    let unit = match &m.indices {
        Indices::Sobol { .. } => "base points",
        Indices::Morris(_) => "trajectories",
    };
    let _ = writeln!(
        s,
        "{y}: {} per design; {} with {} {unit}{}",
        if r.replicates == 1 {
            "one replicate".to_string()
        } else {
            format!("the mean of {} replicates", r.replicates)
        },
        r.method,
        m.used,
        if m.dropped > 0 {
            format!(
                " ({} dropped for failed designs: the indices hold for the region that runs)",
                m.dropped
            )
        } else {
            String::new()
        }
    );
}

/// S1 and ST per factor, the largest second-order indices, how Σ S1 reads and the
/// convergence from half the base points.
fn sobol_text(
    s: &mut String,
    r: &Report,
    m: &MetricReport,
    indices: &SobolIndices,
    convergence: Option<&Convergence>,
    width: usize,
) {
    let _ = writeln!(
        s,
        "  {:width$}  {:>17}  {:>17}",
        "factor", "S1 (± 95 %)", "ST (± 95 %)"
    );
    for (j, f) in r.factors.iter().enumerate() {
        let _ = writeln!(
            s,
            "  {f:width$}  {}  {}",
            with_conf(indices.s1[j], indices.s1_conf[j]),
            with_conf(indices.st[j], indices.st_conf[j])
        );
    }
    if let Some(s2) = &indices.s2 {
        let _ = writeln!(s, "  second order (S2, the largest five):");
        let mut pairs = Vec::new();
        for j in 0..r.factors.len() {
            for k in j + 1..r.factors.len() {
                pairs.push((s2[j][k], j, k));
            }
        }
        pairs.sort_by(|a, b| b.0.abs().total_cmp(&a.0.abs()));
        for (v, j, k) in pairs.into_iter().take(5) {
            let _ = writeln!(
                s,
                "    {} × {}: {}",
                r.factors[j],
                r.factors[k],
                fixed(v, 4)
            );
        }
    }
    let sum: f64 = indices.s1.iter().sum();
    let reading = if sum.is_nan() {
        "the metric does not vary over the designs (its variance is 0, and every index a \
         share of it)"
    } else if sum > 1.1 {
        "above 1, so the estimates are still noisy at this many base points: raise n"
    } else if sum > 0.9 {
        "the factors act nearly additively"
    } else {
        "interactions carry the rest (ST − S1 shows where)"
    };
    let _ = writeln!(s, "  Σ S1 = {}: {reading}", fixed(sum, 3));
    if let Some(c) = convergence {
        let _ = writeln!(
            s,
            "  convergence: the largest change of an index from {} to {} base points \
             is {:.4}",
            c.half_base_points,
            m.used,
            c.max_change()
        );
    }
}

/// μ, μ* with its interval and σ per factor.
fn morris_text(s: &mut String, r: &Report, ix: &MorrisIndices, width: usize) {
    let _ = writeln!(
        s,
        "  {:width$}  {:>10}  {:>19}  {:>10}",
        "factor", "μ", "μ* (± 95 %)", "σ"
    );
    for (j, f) in r.factors.iter().enumerate() {
        let _ = writeln!(
            s,
            "  {f:width$}  {:>10}  {:>10} ± {:<7}  {:>10}",
            exp(ix.mu[j], 4),
            exp(ix.mu_star[j], 4),
            exp(ix.mu_star_conf[j], 2),
            exp(ix.sigma[j], 4)
        );
    }
}

/// What the text prints for an index that is not defined (NaN in the report, null in
/// `--json`): a constant metric's Sobol' indices, an interval from one base point.
const UNDEFINED: &str = "undefined";

/// `x` with `digits` decimals, or [`UNDEFINED`].
fn fixed(x: f64, digits: usize) -> String {
    if x.is_nan() {
        UNDEFINED.into()
    } else {
        format!("{x:.digits$}")
    }
}

/// `x` in scientific notation with `digits` decimals, or [`UNDEFINED`].
fn exp(x: f64, digits: usize) -> String {
    if x.is_nan() {
        UNDEFINED.into()
    } else {
        format!("{x:.digits$e}")
    }
}

/// An index and its ± half-width in the 17 characters of a column, or [`UNDEFINED`] for
/// whichever is not defined.
fn with_conf(x: f64, conf: f64) -> String {
    match (x.is_nan(), conf.is_nan()) {
        (true, _) => format!("{UNDEFINED:>17}"),
        (false, true) => format!("{x:>8.4} ± {UNDEFINED}"),
        (false, false) => format!("{x:>8.4} ± {conf:<6.4}"),
    }
}

fn noise_line(s: &mut String, m: &MetricReport) {
    if let Some(share) = m.noise_share {
        let _ = writeln!(
            s,
            "  noise share: {:.1} % of the single replicates' variance is within designs (the \
             excitation's seed, not the design)",
            100.0 * share
        );
    }
}

fn csv_of(r: &Report) -> String {
    let mut s = String::new();
    match r.method {
        "morris" => s.push_str("metric,factor,mu,mu_star,mu_star_conf,sigma\n"),
        _ => s.push_str("metric,factor,S1,S1_conf,S1_low,S1_high,ST,ST_conf,ST_low,ST_high\n"),
    }
    let field = |f: &str| {
        if f.contains([',', '"']) {
            format!("\"{}\"", f.replace('"', "\"\""))
        } else {
            f.to_string()
        }
    };
    for m in &r.metrics {
        for (j, f) in r.factors.iter().enumerate() {
            let f = field(f);
            let _ = match &m.indices {
                Indices::Sobol { indices: i, .. } => writeln!(
                    s,
                    "{},{f},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?}",
                    m.metric,
                    i.s1[j],
                    i.s1_conf[j],
                    i.s1_interval[j][0],
                    i.s1_interval[j][1],
                    i.st[j],
                    i.st_conf[j],
                    i.st_interval[j][0],
                    i.st_interval[j][1]
                ),
                Indices::Morris(i) => writeln!(
                    s,
                    "{},{f},{:?},{:?},{:?},{:?}",
                    m.metric, i.mu[j], i.mu_star[j], i.mu_star_conf[j], i.sigma[j]
                ),
            };
        }
    }
    s
}
