//! `mountsweep rank`: which designs to pick, from a results table.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::anyhow;
use mountsweep::rank::{self, DesignRank, Limits, Ranking, Stat, unit};
use polars_io::SerReader;
use serde_json::{Map, Value, json};

use super::Failure;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Results table written by `mountsweep run`.
    results: PathBuf,
    /// Designs in the table printed (all go to --json and --csv).
    #[arg(long, default_value_t = 10)]
    top: usize,
    /// Metric to rank by, ascending (its mean over replicates; default heat_j).
    #[arg(long, value_name = "COLUMN")]
    by: Option<String>,
    /// Take the design limits (and `by`) from this sweep file's [rank] table; flags win.
    #[arg(long, value_name = "SWEEP.toml")]
    sweep: Option<PathBuf>,
    /// Print one JSON object on stdout instead of the table.
    #[arg(long)]
    json: bool,
    /// Write every design, with every statistic, to this CSV file.
    #[arg(long, value_name = "FILE")]
    csv: Option<PathBuf>,
    /// Draw mean heat against each swept parameter and the Pareto scatter into this folder.
    #[arg(long, value_name = "DIR")]
    plot: Option<PathBuf>,
    /// Design limit: band for the natural frequency of the mode dominant in z, e.g. 9,11 (Hz).
    #[arg(long, value_name = "LOW,HIGH", value_parser = band)]
    fz_band: Option<(f64, f64)>,
    /// Design limit: largest mean peak horizontal (x, y) mount deformation (mm).
    #[arg(long, value_name = "MM")]
    max_deform_xy_mm: Option<f64>,
    /// Design limit: largest mean steady temperature rise of a mount (K; needs [thermal]).
    #[arg(long, value_name = "K")]
    max_temp_rise: Option<f64>,
}

fn band(s: &str) -> Result<(f64, f64), String> {
    let (a, b) = s
        .split_once(',')
        .ok_or_else(|| format!("expected LOW,HIGH, got `{s}`"))?;
    let (a, b): (f64, f64) = (
        a.trim()
            .parse()
            .map_err(|_| format!("`{a}` is not a number"))?,
        b.trim()
            .parse()
            .map_err(|_| format!("`{b}` is not a number"))?,
    );
    if !(a.is_finite() && b.is_finite() && a < b) {
        return Err(format!("expected finite LOW < HIGH, got {a},{b}"));
    }
    Ok((a, b))
}

pub fn run(args: Args) -> Result<(), Failure> {
    let bad = |e: anyhow::Error| Failure::BadInput(e);
    for (flag, v) in [
        ("--max-deform-xy-mm", args.max_deform_xy_mm),
        ("--max-temp-rise", args.max_temp_rise),
    ] {
        if let Some(v) = v.filter(|v| !(v.is_finite() && *v > 0.0)) {
            return Err(bad(anyhow!("{flag}: expected a number > 0, got {v}")));
        }
    }
    let path = &args.results;
    let file = std::fs::File::open(path)
        .map_err(|e| bad(anyhow!("cannot read {}: {e}", path.display())))?;
    let table = polars_io::parquet::read::ParquetReader::new(file)
        .finish()
        .map_err(|e| {
            bad(anyhow!(
                "{}: not a readable Parquet file: {e}",
                path.display()
            ))
        })?;
    let jobs = table.height();
    let from_sweep = match &args.sweep {
        Some(p) => {
            mountsweep::sweep::SweepFile::load(p)
                .map_err(|e| bad(e.into()))?
                .rank
        }
        None => Default::default(),
    };
    let limits = Limits {
        fz_band_hz: args.fz_band.or(from_sweep.fz_band_hz),
        max_deform_xy_m: args
            .max_deform_xy_mm
            .or(from_sweep.max_deform_xy_mm)
            .map(|mm| mm / 1000.0),
        max_temp_rise_k: args.max_temp_rise.or(from_sweep.max_temp_rise_k),
    };
    let by = args
        .by
        .clone()
        .or(from_sweep.by)
        .unwrap_or_else(|| "heat_j".to_string());
    let ranking =
        rank::rank(table, &by, &limits).map_err(|e| bad(anyhow!("{}: {e}", path.display())))?;
    if let Some(csv_path) = &args.csv {
        write_csv(csv_path, &ranking)
            .map_err(|e| Failure::Failed(anyhow!("cannot write {}: {e}", csv_path.display())))?;
    }
    let mut pictures = Vec::new();
    if let Some(dir) = &args.plot {
        super::plot_folder(dir)?;
        pictures = mountsweep::plot::rank_pictures(dir, &ranking)
            .map_err(|e| Failure::Failed(e.into()))?;
    }
    if args.json {
        outln!("{}", json_of(&ranking));
    } else {
        out!("{}", table_of(&ranking, path, jobs, args.top));
        for p in &pictures {
            outln!("picture: {}", p.display());
        }
    }
    Ok(())
}

fn stat_json(s: &Stat) -> Value {
    json!({
        "mean": s.mean,
        "std": s.std,
        "ci95_low": s.ci95.map(|c| c.0),
        "ci95_high": s.ci95.map(|c| c.1),
        "max": s.max,
        "n": s.n,
    })
}

/// CONTRACT.md's `rank --json`: designs in rank order, each with its statistics.
fn json_of(r: &Ranking) -> Value {
    let designs: Vec<Value> = r
        .designs
        .iter()
        .map(|d| {
            let mut o = Map::new();
            o.insert("rank".into(), json!(d.rank));
            o.insert("design_id".into(), json!(d.design_id));
            let params: Map<String, Value> = d
                .params
                .iter()
                .map(|(k, v)| (k.clone(), json!(v)))
                .collect();
            o.insert("params".into(), Value::Object(params));
            o.insert("replicates".into(), json!(d.replicates));
            o.insert("failed".into(), json!(d.failed));
            o.insert("feasible".into(), json!(d.feasible));
            o.insert("pareto".into(), json!(d.pareto));
            o.insert(
                "violations".into(),
                json!(
                    d.violations
                        .iter()
                        .map(|v| json!({"limit": v.limit, "value": v.value, "bound": v.bound}))
                        .collect::<Vec<_>>()
                ),
            );
            if !d.missing.is_empty() {
                o.insert("missing".into(), json!(d.missing));
            }
            if let Some(p) = d.vs_first {
                o.insert(
                    "vs_first".into(),
                    json!({
                        "metric": r.by,
                        "pairs": p.pairs,
                        "mean": p.mean,
                        "ci95_low": p.ci95.map(|c| c.0),
                        "ci95_high": p.ci95.map(|c| c.1),
                        "significant": p.significant(),
                    }),
                );
            }
            for (m, s) in &d.stats {
                o.insert(m.clone(), stat_json(s));
            }
            Value::Object(o)
        })
        .collect();
    json!({"by": r.by, "common_seeds": r.common_seeds, "designs": designs})
}

fn table_of(r: &Ranking, path: &std::path::Path, jobs: usize, top: usize) -> String {
    let mut s = String::new();
    let feasible = r.designs.iter().filter(|d| d.feasible).count();
    let _ = writeln!(
        s,
        "{}: {} designs from {jobs} jobs, {feasible} feasible; ranked by mean {} ({}), {}",
        path.display(),
        r.designs.len(),
        r.by,
        unit(&r.by),
        if r.common_seeds {
            "seeds common to every design (paired comparisons)"
        } else {
            "independent seeds"
        }
    );
    let widths: Vec<usize> = r.param_keys.iter().map(|k| k.len().max(10)).collect();
    let mut header = format!("{:>4}", "rank");
    for (k, w) in r.param_keys.iter().zip(&widths) {
        let _ = write!(header, " {k:>w$}");
    }
    let by_head = format!("{} mean ± 95% CI", r.by);
    let _ = write!(
        header,
        " {by_head:>24} {:>11} {:>9} {:>10} {:>10} {:>6}  flags",
        "worst", "f_z (Hz)", "xy (mm)", "force (N)", "reps"
    );
    let _ = writeln!(s, "{header}");
    let cell = |d: &DesignRank, m: &str| d.stats.get(m).map(|x| x.mean);
    for d in r.designs.iter().take(top) {
        let mut line = format!("{:>4}", d.rank);
        for (_, v) in &d.params {
            let _ = write!(
                line,
                " {:>12}",
                format!("{v:.6}")
                    .trim_end_matches('0')
                    .trim_end_matches('.')
            );
        }
        let by = match d.stats.get(&r.by) {
            Some(st) => match st.ci95 {
                Some((lo, hi)) => format!("{:.4e} ± {:.2e}", st.mean, (hi - lo) / 2.0),
                None => format!("{:.4e}", st.mean),
            },
            None => "—".to_string(),
        };
        let worst = d
            .stats
            .get(&r.by)
            .map_or("—".into(), |st| format!("{:.4e}", st.max));
        let fz = cell(d, "f_z_hz").map_or("—".into(), |v| format!("{v:.3}"));
        let xy = cell(d, "deform_peak_xy_m").map_or("—".into(), |v| format!("{:.3}", v * 1e3));
        let force = cell(d, "force_rms_n").map_or("—".into(), |v| format!("{v:.3e}"));
        let mut flags = Vec::new();
        if d.pareto {
            flags.push("pareto".to_string());
        }
        if !d.feasible {
            flags.push("INFEASIBLE".to_string());
        }
        let _ = writeln!(
            line,
            " {by:>24} {worst:>11} {fz:>9} {xy:>10} {force:>10} {:>6}  {}",
            format!("{}/{}", d.replicates - d.failed, d.replicates),
            flags.join(" ")
        );
        s.push_str(&line);
        for v in &d.violations {
            let _ = writeln!(s, "      breaks {}", v.describe());
        }
    }
    if r.designs.len() > top {
        let _ = writeln!(
            s,
            "  … {} more (--top, --csv, --json)",
            r.designs.len() - top
        );
    }
    let paired: Vec<&DesignRank> = r.designs.iter().filter(|d| d.vs_first.is_some()).collect();
    if !paired.is_empty() {
        let _ = writeln!(
            s,
            "\npaired difference to rank 1 in {} (same seeds, replicate by replicate):",
            r.by
        );
        let mut any_not = false;
        for d in &paired {
            let p = d.vs_first.expect("filtered");
            let ci = p.ci95.map_or("no CI (one pair)".into(), |(lo, hi)| {
                format!("95% CI {lo:+.3e} … {hi:+.3e}")
            });
            let verdict = if p.significant() {
                "distinguishable"
            } else {
                any_not = true;
                "NOT distinguishable"
            };
            let _ = writeln!(
                s,
                "  rank {:>3}: {:+.4e} ({ci}, {} pairs): {verdict}",
                d.rank, p.mean, p.pairs
            );
        }
        if any_not {
            let _ = writeln!(
                s,
                "the order among these designs is not statistically meaningful at 95 %: run more replicates"
            );
        }
    } else if !r.common_seeds {
        let _ = writeln!(
            s,
            "\nseeds differ between designs: no paired comparison (use seed_scope = \"common\")"
        );
    }
    s
}

fn write_csv(path: &std::path::Path, r: &Ranking) -> Result<(), Box<dyn std::error::Error>> {
    let mut w = csv::Writer::from_path(path)?;
    let metrics: Vec<String> = r
        .designs
        .iter()
        .flat_map(|d| d.stats.keys().cloned())
        .collect::<std::collections::BTreeSet<_>>()
        .into_iter()
        .collect();
    let mut header: Vec<String> = ["rank", "design_id"].map(String::from).to_vec();
    header.extend(r.param_keys.iter().cloned());
    header.extend(["replicates", "failed", "feasible", "pareto", "violations"].map(String::from));
    for m in &metrics {
        for s in ["mean", "std", "ci95_low", "ci95_high", "max"] {
            header.push(format!("{m}_{s}"));
        }
    }
    w.write_record(&header)?;
    let opt = |v: Option<f64>| v.map_or(String::new(), |v| v.to_string());
    for d in &r.designs {
        let mut row = vec![d.rank.to_string(), d.design_id.clone()];
        row.extend(d.params.iter().map(|(_, v)| v.to_string()));
        row.push(d.replicates.to_string());
        row.push(d.failed.to_string());
        row.push(d.feasible.to_string());
        row.push(d.pareto.to_string());
        row.push(
            d.violations
                .iter()
                .map(|v| v.describe())
                .collect::<Vec<_>>()
                .join("; "),
        );
        for m in &metrics {
            match d.stats.get(m) {
                Some(s) => row.extend([
                    s.mean.to_string(),
                    opt(s.std),
                    opt(s.ci95.map(|c| c.0)),
                    opt(s.ci95.map(|c| c.1)),
                    s.max.to_string(),
                ]),
                None => row.extend(std::iter::repeat_n(String::new(), 5)),
            }
        }
        w.write_record(&row)?;
    }
    w.flush()?;
    Ok(())
}
