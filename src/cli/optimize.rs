//! `mountsweep optimize`: the best design within the limits, found by a search over the sweep
//! file's factors whose every evaluation is a row of the results table.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::anyhow;
use mountsweep::optimize::finalists::Finalist;
use mountsweep::optimize::report::{Objective, Report};
use mountsweep::optimize::run::IterationReport;
use mountsweep::optimize::search::{self, OptimizeError};
use mountsweep::optimize::study;
use mountsweep::rank::Stat;
use mountsweep::sweep::{Plan, RunOptions, SweepFile};

use super::Failure;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Sweep file with [[factor]]s, an [optimize] table and the [rank] limits.
    sweep: PathBuf,
    /// The results table of every evaluation (default: results/<name>.parquet); the
    /// validation's table goes beside it as <name>.validate.parquet.
    #[arg(long, value_name = "FILE.parquet")]
    out: Option<PathBuf>,
    /// Worker threads (default: all cores).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1024))]
    threads: Option<u32>,
    /// Start over instead of resuming: what the outputs hold is replaced once the new tables
    /// are written.
    #[arg(long)]
    fresh: bool,
    /// Print one JSON object on stdout instead of the report.
    #[arg(long)]
    json: bool,
    /// Draw the convergence of the search (the incumbent against evaluations) into this folder.
    #[arg(long, value_name = "DIR")]
    plot: Option<PathBuf>,
    /// No line per iteration on stderr.
    #[arg(long)]
    quiet: bool,
}

pub fn run(args: Args) -> Result<(), Failure> {
    let bad = |e: anyhow::Error| Failure::BadInput(e);
    let file = SweepFile::load(&args.sweep).map_err(|e| bad(e.into()))?;
    let plan = Plan::expand(file).map_err(|e| bad(e.into()))?;
    super::sweep::warn_implausible(&plan);
    let Some(setup) = plan.file().optimize.clone() else {
        return Err(bad(anyhow!(
            "{}: {}",
            args.sweep.display(),
            OptimizeError::NoOptimizeTable
        )));
    };
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("results").join(format!("{}.parquet", plan.file().name)));
    if out.extension().and_then(|e| e.to_str()) != Some("parquet") {
        return Err(bad(anyhow!(
            "--out {}: expected a file name ending in .parquet",
            out.display()
        )));
    }
    let validate_out = out.with_extension("validate.parquet");
    let interrupt = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGTERM, signal_hook::consts::SIGINT] {
        signal_hook::flag::register(signal, interrupt.clone())
            .map_err(|e| Failure::Failed(anyhow!("cannot handle signal {signal}: {e}")))?;
    }
    let options = RunOptions::new(out.clone()).interrupt(interrupt);
    let options = match args.threads {
        Some(t) => options.threads(t as usize),
        None => options,
    };
    let voptions = RunOptions {
        out: validate_out.clone(),
        ..options.clone()
    };
    let objective = Objective::of(&setup);
    let quiet = args.quiet || args.json;
    let report = search::optimize(&plan, options, voptions, args.fresh, |it| {
        if !quiet {
            note!("{}", iteration_line(it, &objective));
        }
    })
    .map_err(|e| failure(e, &args.sweep))?;
    for warning in report.warnings() {
        note!("warning: {warning}");
    }
    print(&args, &report, &out, &validate_out)
}

/// Draws the pictures `--plot` asks for, then prints the report as `--json` or text.
fn print(args: &Args, report: &Report<'_>, out: &Path, validate_out: &Path) -> Result<(), Failure> {
    let mut pictures = Vec::new();
    if let Some(dir) = &args.plot {
        super::plot_folder(dir)?;
        pictures = convergence_picture(dir, report).map_err(|e| Failure::Failed(e.into()))?;
    }
    if args.json {
        let json = serde_json::to_string(&report.json()).expect("the report serialises");
        outln!("{json}");
    } else {
        out!("{}", text(report));
        for p in pictures {
            outln!("picture: {}", p.display());
        }
        outln!(
            "results: {} (every evaluation; `mountsweep rank {} --sweep {}` lists the incumbent \
             first), validation: {}",
            out.display(),
            out.display(),
            args.sweep.display(),
            validate_out.display()
        );
    }
    Ok(())
}

/// The line on stderr after every batch of the search.
fn iteration_line(it: &IterationReport<'_>, objective: &Objective) -> String {
    let best = it.incumbent.filter(|r| r.evaluation.is_feasible()).map_or(
        "none feasible yet".to_string(),
        |r| {
            format!(
                "{:.6e} {}",
                objective.sign * r.evaluation.objective,
                objective.unit
            )
        },
    );
    format!(
        "iteration {}: {} designs evaluated, {} rejected by the modal screen; {} in all; \
         incumbent {best}; search step {:.2e}",
        it.iteration,
        it.evaluated.len(),
        it.rejected.len(),
        it.evaluations,
        it.scale,
    )
}

/// The search's error as the command reports it: the sweep file named where the message
/// needs it, and the exit status by its kind.
fn failure(e: OptimizeError, sweep: &Path) -> Failure {
    match e {
        OptimizeError::NoOptimizeTable => Failure::BadInput(anyhow!("{}: {e}", sweep.display())),
        OptimizeError::NothingFound(_) => Failure::Failed(anyhow!("{}: {e}", sweep.display())),
        e if e.is_bad_input() => Failure::BadInput(e.into()),
        e => Failure::Failed(e.into()),
    }
}

/// The incumbent against the designs evaluated, and every feasible design's objective.
fn convergence_picture(
    dir: &Path,
    report: &Report<'_>,
) -> Result<Vec<PathBuf>, mountsweep::plot::PlotError> {
    let (plan, outcome, objective) = (report.plan, &report.outcome, &report.objective);
    let sign = objective.sign;
    let mut best = f64::INFINITY;
    let mut incumbent = Vec::new();
    let mut all = Vec::new();
    for (k, r) in outcome.history.iter().enumerate() {
        let v = r.evaluation.objective;
        if r.evaluation.is_feasible() {
            all.push(((k + 1) as f64, sign * v));
            if v < best {
                best = v;
            }
        }
        if best.is_finite() {
            incumbent.push(((k + 1) as f64, sign * best));
        }
    }
    use mountsweep::plot::{Chart, Colour, Mark, Series, quantity, spans_decades};
    let chart = Chart {
        title: format!("{}: the search's incumbent", plan.file().name),
        subtitle: format!(
            "every feasible design's replicate mean ({} common seeds) and the best so far",
            plan.replicates()
        ),
        x_label: "designs evaluated".into(),
        y_label: quantity(&objective.column),
        log_y: spans_decades(all.iter().map(|p| p.1)),
        series: vec![
            Series::line("incumbent (best feasible so far)", 0, incumbent),
            Series::marks("each feasible design", Mark::Dots, Colour::Cycle(1), all),
        ],
        ..Chart::default()
    };
    chart.write(dir, "optimize-convergence")
}

/// The report as text: what the search did, the best design, the runners-up against it, the
/// validated best and how to reproduce them.
fn text(r: &Report<'_>) -> String {
    let mut s = String::new();
    let o = &r.outcome;
    let _ = writeln!(
        s,
        "{}: {} designs evaluated in {} iterations after the initial {} (CMA-ES with model \
         and surrogate steps on the unit cube), {} rejected by the modal screen; {} jobs run, \
         {} found in the table; stopped: {}",
        r.plan.file().name,
        o.evaluations,
        o.iterations,
        r.setup.initial,
        o.rejected,
        r.jobs_run,
        r.jobs_skipped,
        r.stopped()
    );
    best_text(&mut s, r);
    for (i, f) in r.finalists.iter().enumerate().skip(1) {
        runner_up_text(&mut s, r, i, f);
    }
    verdict_text(&mut s, r);
    let _ = writeln!(s, "reproduce the best design: {}", r.reproduce);
    if let (Some(i), Some(cmd)) = (r.validated_best, &r.reproduce_validated)
        && i > 0
    {
        let _ = writeln!(s, "reproduce the validated best: {cmd}");
    }
    s
}

/// ` (95 % CI … … )` of a statistic, or nothing without an interval.
fn ci(st: &Stat) -> String {
    st.ci95.map_or(String::new(), |(a, b)| {
        format!(" (95 % CI {a:.4e} … {b:.4e})")
    })
}

/// The best design: its factors, its objective and the limited means on the search's seeds,
/// and its objective on the validation's.
fn best_text(s: &mut String, r: &Report<'_>) {
    let unit = r.objective.unit;
    let best = &r.finalists[0];
    let _ = writeln!(
        s,
        "best design (iteration {}):",
        best.iteration().unwrap_or_default()
    );
    for (k, v) in r.params(best) {
        let _ = writeln!(s, "  {k} = {v:.6e}");
    }
    if let Some(st) = &r.saa[0].objective {
        let _ = writeln!(
            s,
            "  {}: {:.4e} {unit}{} over the {} common seeds of the search",
            r.objective.column,
            st.mean,
            ci(st),
            st.n
        );
    }
    for (name, v) in &r.saa[0].means {
        if [
            "f_z_hz",
            "deform_peak_x_m",
            "deform_peak_y_m",
            "deform_peak_xy_m",
            "temp_rise_max_k",
        ]
        .contains(&name.as_str())
            || r.limited.iter().any(|c| c == name)
        {
            let _ = writeln!(s, "  {name}: {v:.4}");
        }
    }
    if let Some(Some(v)) = r.validated.first()
        && let Some(st) = &v.objective
    {
        let _ = writeln!(
            s,
            "  validated on {} fresh seeds: {:.4e} {unit}{}; optimism gap (search − \
             validated) {:+.3e} {unit}",
            st.n,
            st.mean,
            ci(st),
            r.optimism_gap().unwrap_or(f64::NAN)
        );
    }
}

/// `k = v, …` of a finalist's factors.
fn params_text(r: &Report<'_>, f: &Finalist) -> String {
    let label: Vec<String> = r
        .params(f)
        .iter()
        .map(|(k, v)| format!("{k} = {v:.4e}"))
        .collect();
    label.join(", ")
}

/// Runner-up `i`: its factors and, when both were validated, its difference from the best.
fn runner_up_text(s: &mut String, r: &Report<'_>, i: usize, f: &Finalist) {
    let unit = r.objective.unit;
    let _ = write!(s, "runner-up {i}: {}", params_text(r, f));
    let diff = r
        .validated
        .first()
        .and_then(|a| Some((a.as_ref()?, r.validated.get(i)?.as_ref()?)))
        .and_then(|(a, b)| study::paired(&a.per_replicate, &b.per_replicate));
    match diff {
        Some((m, Some((lo, hi)))) => {
            let verdict = if lo > 0.0 || hi < 0.0 {
                "distinguishable"
            } else {
                "not distinguishable at 95 %"
            };
            let _ = writeln!(
                s,
                "\n  on the validation seeds {m:+.4e} {unit} against the best (95 % CI \
                 {lo:+.4e} … {hi:+.4e}): {verdict}"
            );
        }
        _ => {
            let _ = writeln!(s);
        }
    }
}

/// The validated best, and every limit a finalist breaks on the validation seeds.
fn verdict_text(s: &mut String, r: &Report<'_>) {
    if let Some(i) = r.validated_best {
        let which = if i == 0 {
            "the best design".to_string()
        } else {
            format!("runner-up {i}")
        };
        let _ = writeln!(
            s,
            "validated best (keeps every limit on the validation seeds): {which}: {}",
            params_text(r, &r.finalists[i])
        );
    } else if !r.validated.is_empty() {
        let _ = writeln!(
            s,
            "validated best: none of the finalists keeps every limit on the validation seeds"
        );
    }
    for (i, b) in r.broken.iter().enumerate() {
        if !b.is_empty() {
            let what: Vec<String> = b.iter().map(|c| c.to_string()).collect();
            let who = if i == 0 {
                "the best".to_string()
            } else {
                format!("runner-up {i}")
            };
            let _ = writeln!(
                s,
                "  {who} breaks on the validation seeds: {}",
                what.join(", ")
            );
        }
    }
}
