//! `mountsweep optimize`: the best design within the limits, found by a search over the sweep
//! file's factors whose every evaluation is a row of the results table.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::anyhow;
use mountsweep::explore::sample::{Method, Sampler};
use mountsweep::optimize::problem::Problem as _;
use mountsweep::optimize::run::{self, Known, Limits as Budget, Outcome, Record, StopReason};
use mountsweep::optimize::solver::{Cmaes, CmaesConfig};
use mountsweep::optimize::study::{self, Assessed, Halt, Study};
use mountsweep::rank::{Limits, Stat};
use mountsweep::sweep::{JobSpec, Plan, RunOptions, Sense, SweepFile};
use serde_json::{Map, Value, json};

use super::Failure;
use super::rank::stat_json;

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
    /// Start over: remove what the outputs hold instead of resuming.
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

/// Designs sampled to tell, before any job, whether the band can be met at all.
const SCREEN_PROBES: u64 = 256;

pub fn run(args: Args) -> Result<(), Failure> {
    let bad = |e: anyhow::Error| Failure::BadInput(e);
    let file = SweepFile::load(&args.sweep).map_err(|e| bad(e.into()))?;
    let plan = Plan::expand(file).map_err(|e| bad(e.into()))?;
    super::sweep::warn_implausible(&plan);
    let Some(setup) = plan.file.optimize.clone() else {
        return Err(bad(anyhow!(
            "{}: no [optimize] table; add one (objective, budget, initial, validate) with the \
             [[factor]]s to search",
            args.sweep.display()
        )));
    };
    let r = &plan.file.rank;
    let limits = Limits {
        fz_band_hz: r.fz_band_hz,
        max_deform_xy_m: r.max_deform_xy_mm.map(|mm| mm / 1000.0),
        max_temp_rise_k: r.max_temp_rise_k,
        columns: r.limits.clone(),
    };
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("results").join(format!("{}.parquet", plan.file.name)));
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
    let options = RunOptions {
        out: out.clone(),
        threads: args.threads.map_or_else(
            || std::thread::available_parallelism().map_or(1, |n| n.get()),
            |t| t as usize,
        ),
        fresh: false,
        max_fails: None,
        quiet: true,
        shard: None,
        interrupt: Some(interrupt),
        pause_before_table: None,
    };
    let mut study = Study::new(&plan, options.clone(), limits.clone());
    // Before anything is written or removed: a band no design meets is bad input.
    screen_the_band(&plan, &study, &limits)?;
    if let Some(dir) = out.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .map_err(|e| Failure::Failed(anyhow!("cannot make folder {}: {e}", dir.display())))?;
    }
    if args.fresh {
        for path in [&out, &validate_out] {
            let _ = std::fs::remove_file(path);
            let _ = std::fs::remove_dir_all(mountsweep::sweep::store::parts_dir(path));
        }
    }

    let dims = plan.file.factors.len();
    let initial = initial_designs(dims, setup.initial, plan.file.seed);
    let solver = Cmaes::new(CmaesConfig {
        seed: plan.file.seed,
        ..CmaesConfig::default()
    });
    let budget = Budget {
        budget: setup.budget as usize,
        ..Budget::default()
    };
    let unit = mountsweep::sweep::result_column(&setup.objective).map_or("", |c| c.unit);
    let sign = if setup.sense == Sense::Maximize {
        -1.0
    } else {
        1.0
    };
    let quiet = args.quiet || args.json;
    let outcome = run::run(
        &mut study,
        &solver,
        &initial,
        &budget,
        &Known::new(),
        |it| {
            if !quiet {
                let best = it
                    .incumbent
                    .filter(|r| r.evaluation.is_feasible())
                    .map_or("none feasible yet".to_string(), |r| {
                        format!("{:.6e} {unit}", sign * r.evaluation.objective)
                    });
                note!(
                    "iteration {}: {} designs evaluated, {} rejected by the modal screen; {} in all; \
                 incumbent {best}; search step {:.2e}",
                    it.iteration,
                    it.evaluated.len(),
                    it.rejected.len(),
                    it.evaluations,
                    it.scale,
                );
            }
        },
    );
    if let Err(e) = study.finish_search() {
        return Err(Failure::Failed(e.into()));
    }
    match study.halted.take() {
        Some(Halt::Stopped(_)) => {
            return Err(Failure::Failed(anyhow!(
                "stopped by a signal; the finished jobs are kept in {} — run the same command \
                 again to resume (nothing evaluated is run twice)",
                out.display()
            )));
        }
        Some(Halt::Failed(e)) => return Err(Failure::Failed(e.into())),
        None => {}
    }
    let Some(best) = outcome.best.clone() else {
        return Err(Failure::Failed(anyhow!(
            "{}: {}",
            args.sweep.display(),
            outcome.stop_reason
        )));
    };

    // The best few, each design once, on fresh seeds common across them.
    let mut finalists: Vec<&Record> = Vec::new();
    let mut ordered: Vec<&Record> = outcome
        .history
        .iter()
        .filter(|r| r.evaluation.is_feasible())
        .collect();
    ordered.sort_by(|a, b| a.evaluation.objective.total_cmp(&b.evaluation.objective));
    for r in ordered {
        if finalists.len() < setup.finalists && !finalists.iter().any(|f| f.x == r.x) {
            finalists.push(r);
        }
    }
    let validation_seed = validation_master(plan.file.seed);
    let mut validated: Vec<Option<Assessed>> = Vec::new();
    if setup.validate > 0 {
        let specs: Vec<Vec<JobSpec>> = finalists
            .iter()
            .enumerate()
            .map(|(i, r)| study.specs_of(&r.x, i as u64, validation_seed, setup.validate))
            .collect();
        let all: Vec<JobSpec> = specs.iter().flatten().cloned().collect();
        let voptions = RunOptions {
            out: validate_out.clone(),
            ..options.clone()
        };
        study
            .run(&all, &voptions)
            .map_err(|e| Failure::Failed(e.into()))?;
        if let Some(Halt::Stopped(_)) = study.halted.take() {
            return Err(Failure::Failed(anyhow!(
                "stopped by a signal during the validation; run again to resume"
            )));
        }
        validated = specs.iter().map(|s| Some(study.assess(s))).collect();
    }
    let saa: Vec<Assessed> = finalists
        .iter()
        .map(|r| study.assess(&study.specs_of(&r.x, 0, plan.file.seed, plan.replicates())))
        .collect();
    let best_spec = study.specs_of(&best.x, 0, plan.file.seed, 1).remove(0);
    let reproduce = plan.simulate_command(&best_spec);

    let mut pictures = Vec::new();
    if let Some(dir) = &args.plot {
        super::plot_folder(dir)?;
        pictures = convergence_picture(dir, &plan, &outcome, &setup.objective, sign)
            .map_err(|e| Failure::Failed(e.into()))?;
    }
    let report = Report {
        plan: &plan,
        outcome: &outcome,
        finalists: &finalists,
        saa: &saa,
        validated: &validated,
        objective: &setup.objective,
        unit,
        reproduce: &reproduce,
        study: &study,
        limited: limits.columns.iter().map(|l| l.column.clone()).collect(),
    };
    if args.json {
        outln!("{}", report.json());
    } else {
        out!("{}", report.text());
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

/// The seeds of the validation: another stream than the sweep's, from the same master seed.
fn validation_master(seed: u64) -> u64 {
    let h = blake3::hash(&[b"mountsweep validation\0".as_slice(), &seed.to_le_bytes()].concat());
    u64::from_le_bytes(h.as_bytes()[..8].try_into().expect("eight bytes"))
}

/// The first `n` points of a scrambled Sobol' sequence over the factors.
fn initial_designs(dims: usize, n: u64, seed: u64) -> Vec<Vec<f64>> {
    let sampler = Sampler::new(Method::Sobol, dims, n.next_power_of_two(), seed)
        .expect("the initial designs are within the sampler's limits");
    (0..n).map(|i| sampler.row(i)).collect()
}

/// Refuses a search whose frequency band no design of the factors' ranges meets, judged by the
/// modal analysis of sampled designs and the corners of the cube, before any job runs.
fn screen_the_band(plan: &Plan, study: &Study<'_>, limits: &Limits) -> Result<(), Failure> {
    let Some((lo, hi)) = limits.fz_band_hz else {
        return Ok(());
    };
    let dims = plan.file.factors.len();
    let mut probes = initial_designs(dims, SCREEN_PROBES, plan.file.seed ^ 0x5eed);
    if dims <= 10 {
        probes.extend(
            (0..1u32 << dims).map(|m| (0..dims).map(|j| f64::from((m >> j) & 1)).collect()),
        );
    }
    let (mut min, mut max) = (f64::INFINITY, f64::NEG_INFINITY);
    for x in &probes {
        if let Ok((_, fz)) = study.model_at(x) {
            if (lo..=hi).contains(&fz) {
                return Ok(());
            }
            min = min.min(fz);
            max = max.max(fz);
        }
    }
    if study.screen(&vec![0.5; dims]) == mountsweep::optimize::problem::Screen::Feasible {
        return Ok(());
    }
    Err(Failure::BadInput(anyhow!(
        "{}: `rank.fz_band_hz`: no design of the factors' ranges has its vertical natural \
         frequency in {lo}–{hi} Hz by the modal analysis alone: over {} sampled designs f_z \
         spans {min:.3}–{max:.3} Hz; widen the stiffness ranges or the band",
        plan.file.place("rank.fz_band_hz"),
        probes.len()
    )))
}

fn convergence_picture(
    dir: &std::path::Path,
    plan: &Plan,
    outcome: &Outcome,
    objective: &str,
    sign: f64,
) -> Result<Vec<PathBuf>, mountsweep::plot::PlotError> {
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
        title: format!("{}: the search's incumbent", plan.file.name),
        subtitle: format!(
            "every feasible design's replicate mean ({} common seeds) and the best so far",
            plan.replicates()
        ),
        x_label: "designs evaluated".into(),
        y_label: quantity(objective),
        log_y: spans_decades(all.iter().map(|p| p.1)),
        series: vec![
            Series::line("incumbent (best feasible so far)", 0, incumbent),
            Series::marks("each feasible design", Mark::Dots, Colour::Cycle(1), all),
        ],
        ..Chart::default()
    };
    chart.write(dir, "optimize-convergence")
}

struct Report<'a> {
    plan: &'a Plan,
    outcome: &'a Outcome,
    finalists: &'a [&'a Record],
    saa: &'a [Assessed],
    validated: &'a [Option<Assessed>],
    objective: &'a str,
    unit: &'a str,
    reproduce: &'a str,
    study: &'a Study<'a>,
    /// The columns `[rank.limits]` bounds, whose means the report shows.
    limited: Vec<String>,
}

impl Report<'_> {
    fn params(&self, r: &Record) -> Vec<(String, f64)> {
        self.plan.params_at(&r.x)
    }

    fn stopped(&self) -> String {
        match &self.outcome.stop_reason {
            StopReason::Finished(t) => t.to_string(),
            other => other.to_string(),
        }
    }

    fn json(&self) -> Value {
        let best = self.finalists[0];
        let mut params = Map::new();
        for (k, v) in self.params(best) {
            params.insert(k, json!(v));
        }
        let mut metrics = Map::new();
        for (k, v) in &self.saa[0].means {
            metrics.insert(k.clone(), json!(v));
        }
        let validated: Vec<Value> = self
            .finalists
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let mut p = Map::new();
                for (k, v) in self.params(r) {
                    p.insert(k, json!(v));
                }
                let v = self.validated.get(i).and_then(|v| v.as_ref());
                let vs_best = (i > 0)
                    .then(|| {
                        let a = &self.validated.first()?.as_ref()?.per_replicate;
                        study::paired(a, &v?.per_replicate)
                    })
                    .flatten();
                json!({
                    "params": p,
                    "iteration": r.iteration,
                    "objective": self.saa[i].objective.as_ref().map(stat_json),
                    "validated": v.and_then(|v| v.objective.as_ref()).map(stat_json),
                    "validated_metrics": v.map(|v| {
                        v.means
                            .iter()
                            .map(|(k, x)| (k.clone(), json!(x)))
                            .collect::<Map<String, Value>>()
                    }),
                    "vs_best": vs_best.map(|(m, ci)| json!({
                        "mean": m, "ci95_low": ci.map(|c| c.0), "ci95_high": ci.map(|c| c.1)
                    })),
                })
            })
            .collect();
        let gap = self.optimism_gap();
        json!({
            "best": {
                "params": params,
                "iteration": best.iteration,
                "objective": self.saa[0].objective.as_ref().map(stat_json),
                "metrics": metrics,
            },
            "objective": self.objective,
            "evaluations": self.outcome.evaluations,
            "iterations": self.outcome.iterations,
            "rejected": self.outcome.rejected,
            "jobs_run": self.study.ran,
            "jobs_skipped": self.study.skipped,
            "stopped": self.stopped(),
            "validated": validated,
            "optimism_gap": gap,
            "simulate": self.reproduce,
        })
    }

    /// SAA value − validated value of the best design.
    fn optimism_gap(&self) -> Option<f64> {
        let saa = self.saa.first()?.objective.as_ref()?.mean;
        let v = self.validated.first()?.as_ref()?.objective.as_ref()?.mean;
        Some(saa - v)
    }

    fn text(&self) -> String {
        let mut s = String::new();
        let unit = self.unit;
        let o = self.outcome;
        let _ = writeln!(
            s,
            "{}: {} designs evaluated in {} iterations after the initial {} (CMA-ES with model \
             steps on the unit cube), {} rejected by the modal screen; {} jobs run, {} found in \
             the table; stopped: {}",
            self.plan.file.name,
            o.evaluations,
            o.iterations,
            self.plan.file.optimize.as_ref().map_or(0, |t| t.initial),
            o.rejected,
            self.study.ran,
            self.study.skipped,
            self.stopped()
        );
        let best = self.finalists[0];
        let _ = writeln!(s, "best design (iteration {}):", best.iteration);
        for (k, v) in self.params(best) {
            let _ = writeln!(s, "  {k} = {v:.6e}");
        }
        let ci = |st: &Stat| {
            st.ci95.map_or(String::new(), |(a, b)| {
                format!(" (95 % CI {a:.4e} … {b:.4e})")
            })
        };
        if let Some(st) = &self.saa[0].objective {
            let _ = writeln!(
                s,
                "  {}: {:.4e} {unit}{} over the {} common seeds of the search",
                self.objective,
                st.mean,
                ci(st),
                st.n
            );
        }
        for (name, v) in &self.saa[0].means {
            if [
                "f_z_hz",
                "deform_peak_x_m",
                "deform_peak_y_m",
                "deform_peak_xy_m",
                "temp_rise_max_k",
            ]
            .contains(&name.as_str())
                || self.limited.iter().any(|c| c == name)
            {
                let _ = writeln!(s, "  {name}: {v:.4}");
            }
        }
        if let Some(Some(v)) = self.validated.first()
            && let Some(st) = &v.objective
        {
            let _ = writeln!(
                s,
                "  validated on {} fresh seeds: {:.4e} {unit}{}; optimism gap (search − \
                 validated) {:+.3e} {unit}",
                st.n,
                st.mean,
                ci(st),
                self.optimism_gap().unwrap_or(f64::NAN)
            );
        }
        for (i, r) in self.finalists.iter().enumerate().skip(1) {
            let label: Vec<String> = self
                .params(r)
                .iter()
                .map(|(k, v)| format!("{k} = {v:.4e}"))
                .collect();
            let _ = write!(s, "runner-up {i}: {}", label.join(", "));
            let diff = self
                .validated
                .first()
                .and_then(|a| Some((a.as_ref()?, self.validated.get(i)?.as_ref()?)))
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
        let _ = writeln!(s, "reproduce the best design: {}", self.reproduce);
        s
    }
}
