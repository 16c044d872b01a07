//! `mountsweep plan` and `mountsweep run`: a sweep file's jobs, counted or run.

use std::io::{IsTerminal, Write as _};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use anyhow::anyhow;
use mountsweep::format::duration;
use mountsweep::job;
use mountsweep::model::Model;
use mountsweep::sweep::executor::{Ending, Progress, RunSummary};
use mountsweep::sweep::{self, Plan, RunOptions, SweepFile};
use serde_json::json;

use super::Failure;

#[derive(Debug, clap::Args)]
pub struct PlanArgs {
    /// Sweep file (TOML).
    sweep: PathBuf,
    /// Print one JSON object on stdout.
    #[arg(long)]
    json: bool,
    /// Print the `mountsweep simulate` command that reproduces job INDEX of the plan.
    #[arg(long, value_name = "INDEX")]
    job: Option<u64>,
    /// Sampled designs: write the design matrix, unit cube and physical values, to this CSV
    /// file (one row per design, in SALib's order).
    #[arg(long, value_name = "FILE.csv")]
    matrix: Option<PathBuf>,
}

#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// Sweep file (TOML).
    sweep: PathBuf,
    /// The results table (default: results/<name>.parquet).
    #[arg(long, value_name = "FILE.parquet")]
    out: Option<PathBuf>,
    /// Worker threads (default: all cores; at most 1024).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=sweep::executor::MAX_THREADS as i64))]
    threads: Option<u32>,
    /// Start over instead of resuming: what the output holds is replaced once the new table
    /// is written.
    #[arg(long)]
    fresh: bool,
    /// Stop early, with exit status 1, once this many jobs have failed.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    max_fails: Option<u64>,
    /// No progress display on stderr.
    #[arg(long)]
    quiet: bool,
    /// Run only shard K of N: the plan indices i with i mod N = K (0 ≤ K < N). Its table goes
    /// to results/<name>.shards/ unless --out says otherwise; `mountsweep merge` joins them.
    #[arg(long, value_name = "K/N", value_parser = shard)]
    shard: Option<(u64, u64)>,
}

fn shard(s: &str) -> Result<(u64, u64), String> {
    let (k, n) = s
        .split_once('/')
        .ok_or_else(|| format!("expected K/N, e.g. 0/4, got `{s}`"))?;
    let (k, n): (u64, u64) = (
        k.trim()
            .parse()
            .map_err(|_| format!("`{k}` is not a whole number"))?,
        n.trim()
            .parse()
            .map_err(|_| format!("`{n}` is not a whole number"))?,
    );
    if n == 0 || k >= n {
        return Err(format!("expected 0 ≤ K < N, got {k}/{n}"));
    }
    Ok((k, n))
}

/// Where shard K of N of sweep `name` writes its table by default.
pub fn shard_path(name: &str, k: u64, n: u64) -> PathBuf {
    shards_dir(name).join(format!("{name}-shard-{k}-of-{n}.parquet"))
}

/// The folder of a sweep's shard tables.
pub fn shards_dir(name: &str) -> PathBuf {
    PathBuf::from("results").join(format!("{name}.shards"))
}

/// The plan of a sweep file, its implausible values warned about on stderr.
fn load(path: &Path) -> Result<Plan, Failure> {
    let file = SweepFile::load(path).map_err(|e| Failure::BadInput(e.into()))?;
    let plan = Plan::expand(file).map_err(|e| Failure::BadInput(e.into()))?;
    warn_implausible(&plan);
    Ok(plan)
}

/// Prints the plan's warnings (values far outside a truck's) on stderr.
pub fn warn_implausible(plan: &Plan) {
    for w in plan.warnings() {
        note!("warning: {w}");
    }
}

/// Seconds of one job of the plan as `run` spends them: batches of its first design side by
/// side in SIMD lanes, as many as `threads` leave each batch, timed at two short lengths after
/// one to warm up (FFT plans and estimators, which threads keep between jobs). The difference
/// of the two is the cost of the steps, the rest a fixed cost per job.
fn calibrate(plan: &Plan, threads: usize) -> Result<f64, Failure> {
    // A search's designs are made as it goes: its first is the centre of the factors' cube.
    let first = if plan.jobs() > 0 {
        plan.job(0)
    } else {
        let centre = plan.params_at(&vec![0.5; plan.file().factors.len()]);
        plan.spec(0, 0, centre, plan.file().seed)
    };
    let model = plan.model(&first)?;
    let full = model.steps();
    let short = full.min(16_384.max(model.nperseg().unwrap_or(0) as u64));
    let lanes = sweep::batch_size(usize::try_from(plan.jobs()).unwrap_or(usize::MAX), threads);
    let mut workspace = job::Workspace::default();
    let mut time = |steps: u64| {
        let model = model.with_steps(steps);
        let jobs: Vec<(&Model, u64)> = (0..lanes as u64)
            .map(|i| (&model, first.seed.wrapping_add(i)))
            .collect();
        let t = Instant::now();
        let _ = job::run_jobs(&jobs, job::JobOptions::default(), &mut workspace);
        t.elapsed().as_secs_f64() / lanes as f64
    };
    time(short);
    if short == full {
        return Ok(time(full));
    }
    let (t1, t2) = (time(short), time(2 * short));
    let per_step = ((t2 - t1) / short as f64).max(t1 / (2 * short) as f64);
    let fixed = (t1 - per_step * short as f64).max(0.0);
    Ok(fixed + per_step * full as f64)
}

fn threads_available() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

pub fn plan(args: PlanArgs) -> Result<(), Failure> {
    let plan = load(&args.sweep)?;
    if let Some(i) = args.job {
        if i >= plan.jobs() {
            return Err(Failure::BadInput(anyhow!(
                "--job {i}: the plan has jobs 0 to {}",
                plan.jobs().saturating_sub(1)
            )));
        }
        outln!("{}", plan.simulate_command(&plan.job(i)));
        return Ok(());
    }
    if let Some(path) = &args.matrix {
        write_matrix(&plan, path)?;
        note!("design matrix: {}", path.display());
    }
    let threads = threads_available();
    let per_job = calibrate(&plan, threads)?;
    let estimate = Estimate {
        jobs: match &plan.file().optimize {
            Some(o) => o.budget * plan.replicates() as u64,
            None => plan.jobs(),
        },
        per_job,
        threads,
    };
    if args.json {
        outln!("{}", plan_json(&plan, &estimate));
        Ok(())
    } else {
        print_plan(&plan, &estimate, &args.sweep)
    }
}

/// What a plan is expected to cost.
struct Estimate {
    /// Jobs to run: the plan's, or a search's at most.
    jobs: u64,
    /// Seconds of one job ([`calibrate`]).
    per_job: f64,
    /// Threads to run them on.
    threads: usize,
}

impl Estimate {
    /// CPU seconds of all the jobs.
    fn cpu_s(&self) -> f64 {
        self.per_job * self.jobs as f64
    }
}

/// `plan --json`: the plan's counts, axes, factors, sampler, hashes and estimate.
fn plan_json(plan: &Plan, estimate: &Estimate) -> serde_json::Value {
    let factors: Vec<serde_json::Value> = plan
        .file()
        .factors
        .iter()
        .map(|f| json!({"keys": f.keys, "range": [f.lo, f.hi], "scale": if f.log { "log" } else { "linear" }}))
        .collect();
    let design = plan.sampled().map(|(sampler, _)| {
        json!({
            "method": sampler.id(),
            "base_points": sampler.base_points(),
            "rows_per_base_point": sampler.rows_per_base_point(),
        })
    });
    let axes: Vec<serde_json::Value> = plan
        .axes()
        .iter()
        .map(|a| json!({"keys": a.keys, "count": a.len(), "values": a.values}))
        .collect();
    json!({
        "name": plan.file().name,
        "designs": plan.designs(),
        "replicates": plan.replicates(),
        "jobs": plan.jobs(),
        "seed_scope": plan.file().seed_scope.name(),
        "axes": axes,
        "factors": factors,
        "design": design,
        "plan_hash": plan.plan_hash(),
        "model_fingerprint": plan.fingerprint(),
        "estimated_cpu_s": estimate.cpu_s(),
        "estimated_job_s": estimate.per_job,
        "threads": estimate.threads,
        "warnings": plan.warnings(),
    })
}

/// `plan`: what the sweep file `sweep` runs, its axes or factors, and the estimate.
fn print_plan(plan: &Plan, estimate: &Estimate, sweep: &Path) -> Result<(), Failure> {
    let Estimate { jobs, threads, .. } = *estimate;
    if let Some(o) = &plan.file().optimize {
        outln!(
            "{}: a search of at most {} designs ({} initial) × {} replicates = at most {} jobs, \
             then {} validation seeds for the best {}; run it with `mountsweep optimize {}`",
            plan.file().name,
            o.budget,
            o.initial,
            plan.replicates(),
            jobs,
            o.validate,
            o.finalists,
            sweep.display()
        );
    } else if let Some((sampler, _)) = plan.sampled() {
        outln!(
            "{}: {} ({} base points × {} rows) = {} designs × {} replicates = {} jobs (seeds: {})",
            plan.file().name,
            sampler.id(),
            sampler.base_points(),
            sampler.rows_per_base_point(),
            plan.designs(),
            plan.replicates(),
            plan.jobs(),
            plan.file().seed_scope.name()
        );
    } else {
        outln!(
            "{}: {} designs × {} replicates = {} jobs (seeds: {})",
            plan.file().name,
            plan.designs(),
            plan.replicates(),
            plan.jobs(),
            plan.file().seed_scope.name()
        );
    }
    for (i, f) in plan.file().factors.iter().enumerate() {
        outln!(
            "  factor {}: {} — {} … {}{}",
            i + 1,
            f.keys.join(" + "),
            f.lo,
            f.hi,
            if f.log { ", log scale" } else { "" }
        );
    }
    for (i, a) in plan.axes().iter().enumerate() {
        let first = &a.values[0];
        let last = &a.values[a.len() - 1];
        outln!(
            "  axis {}: {} — {} values, {:?} … {:?}",
            i + 1,
            a.keys.join(" + "),
            a.len(),
            first,
            last
        );
    }
    let cpu = estimate.cpu_s();
    outln!(
        "estimated CPU time: {} ({:.3} s a job), about {} on {threads} threads",
        duration(cpu),
        estimate.per_job,
        duration(cpu / threads as f64)
    );
    outln!("plan {} · model {}", plan.plan_hash(), plan.fingerprint());
    Ok(())
}

/// The design matrix of a sampled plan as CSV: `sample_index`, the unit-cube coordinates
/// `u_<factor>`, then the model keys' values.
fn write_matrix(plan: &Plan, path: &Path) -> Result<(), Failure> {
    let Some((sampler, factors)) = plan.sampled() else {
        return Err(Failure::BadInput(anyhow!(
            "--matrix: {} has no [design]: a grid's designs are its axes",
            plan.file().path.display()
        )));
    };
    let failed =
        |e: std::io::Error| Failure::Failed(anyhow!("cannot write {}: {e}", path.display()));
    let mut w = std::io::BufWriter::new(std::fs::File::create(path).map_err(failed)?);
    let mut header = vec!["sample_index".to_string()];
    header.extend(factors.iter().map(|f| format!("u_{}", f.name())));
    header.extend(plan.param_keys());
    writeln!(w, "{}", header.join(",")).map_err(failed)?;
    for i in 0..sampler.rows() {
        let u = sampler.row(i);
        let mut line = i.to_string();
        for x in &u {
            line.push_str(&format!(",{x:?}"));
        }
        for (_, v) in plan.params_at(&u) {
            line.push_str(&format!(",{v:?}"));
        }
        writeln!(w, "{line}").map_err(failed)?;
    }
    w.flush().map_err(failed)
}

pub fn run(args: RunArgs) -> Result<(), Failure> {
    let plan = load(&args.sweep)?;
    if plan.file().optimize.is_some() {
        return Err(Failure::BadInput(anyhow!(
            "{}: a sweep with [optimize] is a search, whose designs are chosen as it goes; run \
             it with `mountsweep optimize {}`",
            args.sweep.display(),
            args.sweep.display()
        )));
    }
    let out = output(&args, &plan)?;
    let options = RunOptions::new(out)
        .threads(args.threads.map_or_else(threads_available, |t| t as usize))
        .fresh(args.fresh)
        .max_fails(args.max_fails)
        .shard(args.shard)
        .interrupt(interrupt_on_signals()?);
    let options = if args.quiet {
        options
    } else {
        options.progress(progress_display())
    };
    let summary = sweep::run(&plan, &options).map_err(|e| {
        if e.is_bad_input() {
            Failure::BadInput(e.into())
        } else {
            Failure::Failed(e.into())
        }
    })?;
    print_summary(&plan, &summary, options.threads, &args.sweep);
    outcome(&summary)
}

/// The results table of a run: `--out`, checked, or the default under `results/` (its
/// folder made).
fn output(args: &RunArgs, plan: &Plan) -> Result<PathBuf, Failure> {
    match &args.out {
        Some(path) => {
            if path.extension().and_then(|e| e.to_str()) != Some("parquet") {
                return Err(Failure::BadInput(anyhow!(
                    "--out {}: expected a file name ending in .parquet",
                    path.display()
                )));
            }
            if path.is_dir() {
                return Err(Failure::BadInput(anyhow!(
                    "--out {}: is a folder; expected a results file ending in .parquet",
                    path.display()
                )));
            }
            let parent = path.parent().filter(|p| !p.as_os_str().is_empty());
            if parent.is_some_and(|p| !p.is_dir()) {
                return Err(Failure::BadInput(anyhow!(
                    "--out {}: folder {} does not exist",
                    path.display(),
                    parent.unwrap_or(Path::new(".")).display()
                )));
            }
            Ok(path.clone())
        }
        None => {
            let path = match args.shard {
                Some((k, n)) => shard_path(&plan.file().name, k, n),
                None => PathBuf::from("results").join(format!("{}.parquet", plan.file().name)),
            };
            let dir = path.parent().expect("a folder under results/");
            std::fs::create_dir_all(dir).map_err(|e| Failure::Failed(e.into()))?;
            Ok(path)
        }
    }
}

/// A flag SIGTERM (preemption, a time limit) or Ctrl-C sets: the run finishes the jobs in
/// flight, keeps them and exits 1, so a requeued task resumes where this one stopped. A
/// second signal exits at once (1).
fn interrupt_on_signals() -> Result<Arc<AtomicBool>, Failure> {
    let interrupt = Arc::new(AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGTERM, signal_hook::consts::SIGINT] {
        signal_hook::flag::register_conditional_shutdown(signal, 1, interrupt.clone())
            .and_then(|_| signal_hook::flag::register(signal, interrupt.clone()))
            .map_err(|e| Failure::Failed(anyhow!("cannot handle signal {signal}: {e}")))?;
    }
    Ok(interrupt)
}

/// The progress display of a run on stderr: an indicatif bar on a terminal, else a plain
/// line about every 10 s and one at the end.
struct Display {
    bar: Option<indicatif::ProgressBar>,
    plain: bool,
    started: Instant,
    last_line: Instant,
}

impl Display {
    fn new(total: u64) -> Self {
        let terminal = std::io::stderr().is_terminal();
        let bar = terminal.then(|| {
            let bar = indicatif::ProgressBar::new(total);
            bar.set_style(
                indicatif::ProgressStyle::with_template(
                    "{bar:40} {pos}/{len} jobs · {msg} · {per_sec} · ETA {eta}",
                )
                .expect("a valid template"),
            );
            bar.set_message("0 failed");
            bar
        });
        Self {
            bar,
            plain: !terminal,
            started: Instant::now(),
            last_line: Instant::now(),
        }
    }

    fn update(&mut self, p: Progress) {
        if let Some(bar) = &self.bar {
            bar.set_position(p.done);
            bar.set_message(format!("{} failed", p.failed));
        }
        if self.plain && (p.last || self.last_line.elapsed() >= Duration::from_secs(10)) {
            let t = self.started.elapsed().as_secs_f64();
            let rate = p.done as f64 / t.max(1e-9);
            let eta = if p.done > 0 {
                format!("{:.0} s", (p.total - p.done) as f64 / rate)
            } else {
                "?".into()
            };
            // A closed stderr is no reason to stop a sweep.
            let _ = writeln!(
                std::io::stderr(),
                "progress: {}/{} jobs, {} failed, {rate:.2} jobs/s, ETA {eta}",
                p.done,
                p.total,
                p.failed
            );
            self.last_line = Instant::now();
        }
        if p.last
            && let Some(bar) = &self.bar
        {
            bar.finish_and_clear();
        }
    }
}

/// A receiver of a run's progress that draws it on stderr, one display for each run.
fn progress_display() -> impl Fn(Progress) + Send + Sync + 'static {
    let display: Mutex<Option<Display>> = Mutex::new(None);
    move |p| {
        let mut display = display.lock().unwrap_or_else(|e| e.into_inner());
        display
            .get_or_insert_with(|| Display::new(p.total))
            .update(p);
        if p.last {
            *display = None;
        }
    }
}

/// What the run did, on stderr: its counts and times, and what it kept from earlier tables.
fn print_summary(plan: &Plan, s: &RunSummary, threads: usize, sweep: &Path) {
    // A failed job takes next to no time: its share of compute would mean nothing.
    let share = if s.compute_s > 0.0 && s.failed < s.ran {
        format!(" ({:.2} % of compute)", 100.0 * s.engine_s / s.compute_s)
    } else {
        String::new()
    };
    note!(
        "{}: {} jobs — ran {}, skipped {} (already done), failed {} ({} in the table); \
         wall {:.2} s, compute {:.2} s on {} threads, engine {:.3} s{share}",
        plan.file().name,
        s.jobs,
        s.ran,
        s.skipped,
        s.failed,
        s.failed_total,
        s.wall_s,
        s.compute_s,
        threads,
        s.engine_s,
    );
    if s.reused_from_other_plans > 0 {
        note!(
            "reused {} rows from an earlier plan of the same model (their keys are unchanged)",
            s.reused_from_other_plans
        );
    }
    if s.older_rows > 0 {
        note!(
            "{} rows come from a table written before the columns {} existed: they keep no \
             value there (the other columns are unchanged); run with --fresh to compute them",
            s.older_rows,
            s.absent_columns.join(", ")
        );
    }
    if s.ran > 0 && s.failed == s.ran {
        note!(
            "warning: every one of the {} jobs run failed; their `status` and `error` columns \
             say why, and `mountsweep plan {} --job INDEX` reproduces one",
            s.ran,
            sweep.display()
        );
    }
}

/// How the run ends: done (exit 0, the table named), or stopped by a signal, by
/// `--max-fails` or early, with what was kept and how to resume (exit 1).
fn outcome(s: &RunSummary) -> Result<(), Failure> {
    if s.signal_after_last_job() {
        note!("a signal arrived after the last job; the table is complete");
    }
    let parts = || sweep::store::parts_dir(&s.out).display().to_string();
    match s.ending() {
        Ending::Interrupted => Err(Failure::Failed(anyhow!(
            "stopped by a signal after {} jobs; they are kept in {} — run again to resume",
            s.ran,
            parts()
        ))),
        Ending::TooManyFailures { every_job_ran } => {
            let kept = if every_job_ran {
                format!("every job ran; the table is {}", s.out.display())
            } else {
                format!(
                    "the finished jobs are kept in {}; run again to resume",
                    parts()
                )
            };
            Err(Failure::Failed(anyhow!(
                "{} jobs failed, reaching --max-fails: {kept}",
                s.failed
            )))
        }
        Ending::Done => {
            note!("results: {}", s.out.display());
            Ok(())
        }
        _ => Err(Failure::Failed(anyhow!(
            "the run ended with {} of its {} jobs in the table; the finished ones are kept in {} \
             — run again to resume",
            s.ran + s.skipped,
            s.jobs,
            parts()
        ))),
    }
}
