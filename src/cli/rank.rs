//! `mountsweep rank`: which designs to pick, from a results table.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::anyhow;
use mountsweep::format;
use mountsweep::rank::{
    self, Aggregate, ColumnLimit, Conditions, DesignRank, Limits, Ranking, Stat, SweptRange, unit,
};
use mountsweep::sweep::SweepFile;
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
    /// Design limit on the replicate mean of any result column, in its unit: e.g.
    /// force_rms_z_n<=5000 or f1_hz>=5 (repeatable; replaces the same side of the column's
    /// limit in [rank.limits]).
    #[arg(long = "limit", value_name = "COLUMN<=VALUE")]
    limits: Vec<String>,
    /// A swept key that is an operating condition, not a design choice (repeatable; replaces
    /// the sweep file's [rank] scenarios).
    #[arg(long = "scenario", value_name = "KEY")]
    scenarios: Vec<String>,
    /// How a design's metrics are taken over its scenarios, replicate by replicate (default:
    /// the sweep file's [rank] aggregate, else mean; weighted takes [rank] weights).
    #[arg(long, value_enum)]
    aggregate: Option<Aggregate>,
}

/// `COLUMN<=VALUE` or `COLUMN>=VALUE`: a bound on a column's replicate mean.
fn column_limit(arg: &str) -> anyhow::Result<ColumnLimit> {
    let (column, value, upper) = match (arg.split_once("<="), arg.split_once(">=")) {
        (Some((c, v)), None) => (c, v, true),
        (None, Some((c, v))) => (c, v, false),
        _ => {
            return Err(anyhow!(
                "--limit {arg}: expected COLUMN<=VALUE or COLUMN>=VALUE, e.g. \
                 --limit force_rms_z_n<=5000"
            ));
        }
    };
    let column = column.trim();
    if let Some(problem) = rank::limit_column_problem(column) {
        return Err(anyhow!("--limit {arg}: {problem}"));
    }
    let value: f64 = value
        .trim()
        .parse()
        .ok()
        .filter(|v: &f64| v.is_finite())
        .ok_or_else(|| anyhow!("--limit {arg}: `{}` is not a finite number", value.trim()))?;
    Ok(ColumnLimit {
        column: column.to_string(),
        min: (!upper).then_some(value),
        max: upper.then_some(value),
    })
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
    let flag_limits: Vec<ColumnLimit> = args
        .limits
        .iter()
        .map(|a| column_limit(a))
        .collect::<anyhow::Result<_>>()
        .map_err(bad)?;
    let path = &args.results;
    let frame = super::read_table(path)?;
    let table = frame.df;
    let jobs = table.height();
    let sweep = match &args.sweep {
        Some(p) => Some(SweepFile::load(p).map_err(|e| bad(e.into()))?),
        None => None,
    };
    let conditions = conditions(&args, sweep.as_ref()).map_err(bad)?;
    let ranges = sweep
        .as_ref()
        .map(|s| SweptRange::of_sweep(&s.axes, &s.factors));
    let name = sweep.as_ref().map_or_else(
        || {
            path.file_stem()
                .map_or("results".to_string(), |s| s.to_string_lossy().into_owned())
        },
        |s| s.name.clone(),
    );
    let from_sweep = sweep.map(|s| s.rank).unwrap_or_default();
    let limits = Limits {
        fz_band_hz: args.fz_band.or(from_sweep.fz_band_hz),
        max_deform_xy_m: args
            .max_deform_xy_mm
            .or(from_sweep.max_deform_xy_mm)
            .map(|mm| mm / 1000.0),
        max_temp_rise_k: args.max_temp_rise.or(from_sweep.max_temp_rise_k),
        columns: rank::merge_column_limits(&from_sweep.limits, &flag_limits),
    };
    let by = args
        .by
        .clone()
        .or(from_sweep.by)
        .unwrap_or_else(|| "heat_j".to_string());
    let ranking = rank::rank_over(table, &by, &limits, conditions.as_ref())
        .map_err(|e| bad(anyhow!("{}: {e}", path.display())))?;
    // The sweep file's ranges; keys it does not sweep (or no file) by what the table holds.
    let mut ranges = ranges.unwrap_or_default();
    for r in SweptRange::of_ranking(&ranking) {
        if !ranges.iter().any(|g| g.key == r.key) {
            ranges.push(r);
        }
    }
    let warnings = rank::edge_warnings(&ranking, &ranges);
    for w in &warnings {
        note!("warning: {w}");
    }
    if let Some(csv_path) = &args.csv {
        write_csv(csv_path, &ranking)
            .map_err(|e| Failure::Failed(anyhow!("cannot write {}: {e}", csv_path.display())))?;
    }
    let mut pictures = Vec::new();
    if let Some(dir) = &args.plot {
        super::plot_folder(dir)?;
        pictures = mountsweep::plot::rank_pictures(dir, &name, &ranking, &limits)
            .map_err(|e| Failure::Failed(e.into()))?;
    }
    if args.json {
        let mut j = json_of(&ranking);
        j["warnings"] = json!(warnings);
        outln!("{j}");
    } else {
        out!("{}", table_of(&ranking, &limits, path, jobs, args.top));
        for p in &pictures {
            outln!("picture: {}", p.display());
        }
    }
    Ok(())
}

/// The scenarios to aggregate over: the flags' keys, else the sweep file's; the flag's
/// aggregate, else the file's, else the mean. Keys from the flags are checked against the
/// sweep file's axes here (without one, against the table's columns when ranking); weights
/// only come from the file, for the file's scenarios.
fn conditions(args: &Args, sweep: Option<&SweepFile>) -> anyhow::Result<Option<Conditions>> {
    let file = sweep.map(|s| &s.rank);
    let from_flags = !args.scenarios.is_empty();
    let keys = if from_flags {
        args.scenarios.clone()
    } else {
        file.map(|r| r.scenarios.clone()).unwrap_or_default()
    };
    let aggregate = args.aggregate.or(file.and_then(|r| r.aggregate));
    if keys.is_empty() {
        if let Some(a) = args.aggregate {
            return Err(anyhow!(
                "--aggregate {}: no scenario keys to aggregate over; name them with --scenario KEY \
                 or `[rank] scenarios` in the --sweep file",
                a.name()
            ));
        }
        return Ok(None);
    }
    let aggregate = aggregate.unwrap_or_default();
    let Some(sweep) = sweep else {
        if aggregate == Aggregate::Weighted {
            return Err(anyhow!(
                "--aggregate weighted: the weights come from `[rank] weights` of a sweep file; \
                 pass it with --sweep"
            ));
        }
        return Ok(Some(Conditions {
            keys,
            aggregate,
            scenarios: None,
            weights: None,
        }));
    };
    if from_flags {
        let problems = rank::check_keys(&sweep.axes, &keys);
        if let Some((key, message)) = problems.first() {
            return Err(anyhow!(
                "--scenario {key}: {message} (in {})",
                sweep.path.display()
            ));
        }
    }
    let (ordered, list) = rank::plan_order(&sweep.axes, &keys);
    let weights = match aggregate {
        Aggregate::Weighted => {
            let same = {
                let mut a = keys.clone();
                let mut b = sweep.rank.scenarios.clone();
                a.sort();
                b.sort();
                a == b
            };
            match (&sweep.rank.weights, same) {
                (Some(w), true) => Some(w.clone()),
                (Some(_), false) => {
                    return Err(anyhow!(
                        "{}: `rank.weights` are for the scenarios of {}, not of --scenario {}: \
                         weigh those in the sweep file",
                        sweep.place("rank.weights"),
                        sweep.rank.scenarios.join(", "),
                        keys.join(" --scenario ")
                    ));
                }
                (None, _) => {
                    return Err(anyhow!(
                        "{}: `rank.weights`: --aggregate weighted needs one weight per scenario \
                         in plan order ({} scenarios of {})",
                        sweep.place("rank"),
                        list.len(),
                        ordered.join(", ")
                    ));
                }
            }
        }
        _ => None,
    };
    Ok(Some(Conditions {
        keys: ordered,
        aggregate,
        scenarios: Some(list),
        weights,
    }))
}

/// A metric's statistics as `rank --json` writes them (also `optimize --json`'s).
pub(super) fn stat_json(s: &Stat) -> Value {
    json!({
        "mean": s.mean,
        "std": s.std,
        "ci95_low": s.ci95.map(|c| c.0),
        "ci95_high": s.ci95.map(|c| c.1),
        "max": s.max,
        "n": s.n,
    })
}

/// docs/schema.md's `rank --json`: designs in rank order, each with its statistics.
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
            o.insert("violations".into(), violations_json(&d.violations));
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
            if r.scenarios.is_some() {
                o.insert(
                    "worst_scenario".into(),
                    d.worst_scenario
                        .map_or(Value::Null, |i| params_json(&d.scenarios[i].params)),
                );
                o.insert(
                    "scenarios".into(),
                    Value::Array(d.scenarios.iter().map(scenario_json).collect()),
                );
            }
            Value::Object(o)
        })
        .collect();
    let mut top = Map::new();
    top.insert("by".into(), json!(r.by));
    top.insert("common_seeds".into(), json!(r.common_seeds));
    if let Some(s) = &r.scenarios {
        top.insert("scenario_keys".into(), json!(s.keys));
        top.insert("aggregate".into(), json!(s.aggregate.name()));
        top.insert("weights".into(), json!(s.weights));
    }
    top.insert("designs".into(), Value::Array(designs));
    Value::Object(top)
}

fn params_json(params: &[(String, f64)]) -> Value {
    Value::Object(params.iter().map(|(k, v)| (k.clone(), json!(v))).collect())
}

fn violations_json(v: &[rank::Violation]) -> Value {
    json!(
        v.iter()
            .map(|v| {
                let mut o = json!({"limit": v.limit, "value": v.value, "bound": v.bound});
                if let Some(d) = &v.detail {
                    o["detail"] = json!(d);
                }
                o
            })
            .collect::<Vec<_>>()
    )
}

/// One scenario of a design: its params, counts, limits and statistics, as a design's.
fn scenario_json(s: &rank::ScenarioRank) -> Value {
    let mut o = Map::new();
    o.insert("params".into(), params_json(&s.params));
    o.insert("design_id".into(), json!(s.design_id));
    o.insert("replicates".into(), json!(s.replicates));
    o.insert("failed".into(), json!(s.failed));
    o.insert("feasible".into(), json!(s.feasible));
    o.insert("violations".into(), violations_json(&s.violations));
    for (m, st) in &s.stats {
        o.insert(m.clone(), stat_json(st));
    }
    Value::Object(o)
}

fn table_of(
    r: &Ranking,
    limits: &Limits,
    path: &std::path::Path,
    jobs: usize,
    top: usize,
) -> String {
    let mut s = headline(r, path, jobs);
    let layout = Layout::of(r, limits);
    let _ = writeln!(s, "{}", layout.header(r));
    for d in r.designs.iter().take(top) {
        s.push_str(&layout.line(r, d));
        for v in &d.violations {
            match &v.detail {
                Some(d) => {
                    let _ = writeln!(s, "      {d}");
                }
                None => {
                    let _ = writeln!(s, "      breaks {}", v.describe());
                }
            }
        }
    }
    if r.designs.len() > top {
        let _ = writeln!(
            s,
            "  … {} more (--top, --csv, --json)",
            r.designs.len() - top
        );
    }
    s.push_str(&paired_text(r));
    s
}

/// What was ranked, how, and over which scenarios: the lines above the table.
fn headline(r: &Ranking, path: &std::path::Path, jobs: usize) -> String {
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
    if let Some(sc) = &r.scenarios {
        let how = match (&sc.weights, sc.aggregate) {
            (Some(w), _) => format!(
                "weighted mean (weights {})",
                w.iter()
                    .map(|w| w.to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            (None, rank::Aggregate::Worst) => "largest (worst) of them".to_string(),
            (None, _) => "mean".to_string(),
        };
        let which = match sc.keys.as_slice() {
            [one] => format!(
                "{one} = {}",
                sc.scenarios
                    .iter()
                    .map(|p| p[0].1.to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            _ => sc
                .scenarios
                .iter()
                .map(|p| rank::label(p))
                .collect::<Vec<_>>()
                .join("; "),
        };
        let _ = writeln!(
            s,
            "each design over {} scenarios ({which}): per replicate the {how}; limits hold in every scenario",
            sc.scenarios.len(),
        );
    }
    s
}

/// The table's columns: a width per design key, the limited columns shown beyond the fixed
/// ones, and with scenarios the width of the worst scenario's name.
struct Layout<'a> {
    widths: Vec<usize>,
    limited: Vec<&'a str>,
    worst_width: Option<usize>,
}

impl<'a> Layout<'a> {
    fn of(r: &'a Ranking, limits: &'a Limits) -> Self {
        let worst_width = r.scenarios.as_ref().map(|sc| {
            sc.scenarios
                .iter()
                .map(|p| rank::label(p).len())
                .max()
                .unwrap_or(0)
                .max("worst scenario".len())
        });
        let widths: Vec<usize> = r.param_keys.iter().map(|k| k.len().max(12)).collect();
        // The columns limited beyond the three shown, each with its mean.
        let shown = ["f_z_hz", "deform_peak_xy_m", "force_rms_n", r.by.as_str()];
        let limited: Vec<&str> = limits
            .columns
            .iter()
            .map(|l| l.column.as_str())
            .filter(|c| !shown.contains(c))
            .collect();
        Layout {
            widths,
            limited,
            worst_width,
        }
    }

    /// The column heads.
    fn header(&self, r: &Ranking) -> String {
        let mut header = format!("{:>4}", "rank");
        for (k, w) in r.param_keys.iter().zip(&self.widths) {
            let _ = write!(header, " {k:>w$}");
        }
        let by_head = format!("{} mean ± 95% CI", r.by);
        let _ = write!(
            header,
            " {by_head:>24} {:>11} {:>9} {:>10} {:>10} {:>6}",
            "worst", "f_z (Hz)", "xy (mm)", "force (N)", "reps"
        );
        for c in &self.limited {
            let _ = write!(header, " {:>w$}", c, w = c.len().max(10));
        }
        if let Some(w) = self.worst_width {
            let _ = write!(header, "  {:<w$}", "worst scenario");
        }
        let _ = write!(header, "  flags");
        header
    }

    /// Design `d`'s row, with its newline.
    fn line(&self, r: &Ranking, d: &DesignRank) -> String {
        let cell = |m: &str| d.stats.get(m).map(|x| x.mean);
        let mut line = format!("{:>4}", d.rank);
        for ((_, v), w) in d.params.iter().zip(&self.widths) {
            let _ = write!(line, " {:>w$}", format::trimmed(*v, 6));
        }
        let by = match d.stats.get(&r.by) {
            Some(st) => match st.ci95 {
                Some((lo, hi)) => format!(
                    "{} ± {}",
                    format::sci(st.mean, 4),
                    format::sci((hi - lo) / 2.0, 2)
                ),
                None => format::sci(st.mean, 4),
            },
            None => "—".to_string(),
        };
        let worst = d
            .stats
            .get(&r.by)
            .map_or("—".into(), |st| format::sci(st.max, 4));
        let fz = cell("f_z_hz").map_or("—".into(), |v| format!("{v:.3}"));
        let xy = cell("deform_peak_xy_m").map_or("—".into(), |v| format!("{:.3}", v * 1e3));
        let force = cell("force_rms_n").map_or("—".into(), |v| format::sci(v, 3));
        let mut flags = Vec::new();
        if d.pareto {
            flags.push("pareto".to_string());
        }
        if !d.feasible {
            flags.push("INFEASIBLE".to_string());
        }
        let _ = write!(
            line,
            " {by:>24} {worst:>11} {fz:>9} {xy:>10} {force:>10} {:>6}",
            format!("{}/{}", d.replicates - d.failed, d.replicates),
        );
        for c in &self.limited {
            let v = cell(c).map_or("—".into(), |v| format::sci(v, 4));
            let _ = write!(line, " {v:>w$}", w = c.len().max(10));
        }
        if let Some(w) = self.worst_width {
            let name = d
                .worst_scenario
                .map_or("—".to_string(), |i| rank::label(&d.scenarios[i].params));
            let _ = write!(line, "  {name:<w$}");
        }
        let _ = writeln!(line, "  {}", flags.join(" "));
        line
    }
}

/// The paired differences to rank 1 and whether they tell the designs apart, or why there
/// are none.
fn paired_text(r: &Ranking) -> String {
    let mut s = String::new();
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
    // With scenarios: the worst one, then per scenario (plan order) the `by` statistics.
    let labels: Vec<String> = r.scenarios.as_ref().map_or(Vec::new(), |sc| {
        sc.scenarios.iter().map(|p| rank::label(p)).collect()
    });
    if r.scenarios.is_some() {
        header.push("worst_scenario".into());
    }
    for l in &labels {
        for s in ["mean", "std", "ci95_low", "ci95_high", "max"] {
            header.push(format!("{}_{s}@{l}", r.by));
        }
        header.push(format!("failed@{l}"));
        header.push(format!("feasible@{l}"));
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
        // mean, std, ci95 low and high, max of one metric: five cells, empty without it.
        let cells = |s: Option<&rank::Stat>| -> [String; 5] {
            match s {
                Some(s) => [
                    s.mean.to_string(),
                    opt(s.std),
                    opt(s.ci95.map(|c| c.0)),
                    opt(s.ci95.map(|c| c.1)),
                    s.max.to_string(),
                ],
                None => Default::default(),
            }
        };
        for m in &metrics {
            row.extend(cells(d.stats.get(m)));
        }
        if r.scenarios.is_some() {
            row.push(
                d.worst_scenario
                    .map_or(String::new(), |i| rank::label(&d.scenarios[i].params)),
            );
        }
        for i in 0..labels.len() {
            match d.scenarios.iter().find(|s| s.index == i) {
                Some(sc) => {
                    row.extend(cells(sc.stats.get(&r.by)));
                    row.push(sc.failed.to_string());
                    row.push(sc.feasible.to_string());
                }
                None => row.extend(std::iter::repeat_n(String::new(), 7)),
            }
        }
        w.write_record(&row)?;
    }
    w.flush()?;
    Ok(())
}
