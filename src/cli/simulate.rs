//! `mountsweep simulate`: one job, a readable summary or the JSON of CONTRACT.md.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::anyhow;
use mountsweep::job::{self, JobOptions, JobResult, Status};
use mountsweep::model::ModelSource;
use mountsweep::physics::COORDINATES;

use super::Failure;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Built-in model: paper-classic (default) or paper-hydraulic.
    #[arg(long, value_name = "NAME", conflicts_with = "model")]
    preset: Option<String>,
    /// Model file (TOML); keys it leaves out keep their paper-classic values.
    #[arg(long, value_name = "FILE")]
    model: Option<PathBuf>,
    /// Override one model key, e.g. --set mounts.k1=620 --set mounts.1.z.c1=1.5e6
    /// (TOML values; repeatable, later ones win).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    /// Seed of the job's random stream.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Print one JSON object on stdout instead of the summary.
    #[arg(long)]
    json: bool,
    /// Print the model (after --set) as a model file and exit without running it.
    #[arg(long)]
    print_model: bool,
    /// Write the time series of q, q0, F_in, M and P to this Parquet file.
    #[arg(long, value_name = "FILE.parquet")]
    trace: Option<PathBuf>,
    /// Draw heat, heat flux and partial coherence (PNG and SVG) into this folder.
    #[arg(long, value_name = "DIR")]
    plot: Option<PathBuf>,
    /// Keep every K-th step in the trace.
    #[arg(long, value_name = "K", default_value_t = 10, requires = "trace",
          value_parser = clap::value_parser!(u64).range(1..))]
    trace_every: u64,
}

/// Loads the model the arguments name: a preset or a file, then the `--set`s in order.
pub fn load(
    preset: Option<&str>,
    model: Option<&PathBuf>,
    sets: &[String],
) -> Result<(ModelSource, String), Failure> {
    let (mut source, name) = match model {
        Some(path) => (ModelSource::file(path)?, path.display().to_string()),
        None => {
            let name = preset.unwrap_or("paper-classic");
            (ModelSource::preset(name)?, name.to_string())
        }
    };
    for arg in sets {
        source.set_arg(arg)?;
    }
    Ok((source, name))
}

pub fn run(args: Args) -> Result<(), Failure> {
    let (source, name) = load(args.preset.as_deref(), args.model.as_ref(), &args.sets)?;
    let model = source.build()?;
    if args.print_model {
        let file = source.model_file()?;
        let text = toml::to_string(&file).map_err(|e| Failure::Failed(e.into()))?;
        println!("# mountsweep {} model: {name}", mountsweep::VERSION);
        println!("{}", text.trim_end());
        return Ok(());
    }
    if let Some(path) = &args.trace {
        check_writable(path)?;
    }

    if let Some(dir) = &args.plot {
        super::plot_folder(dir)?;
    }
    let options = JobOptions {
        trace_every: args.trace.as_ref().map(|_| args.trace_every),
        curves: args.plot.is_some(),
    };
    let result = job::run(&model, args.seed, options);

    for w in &result.warnings {
        eprintln!("warning: {w}");
    }
    if let (Some(path), Some(trace)) = (&args.trace, &result.trace) {
        mountsweep::trace::write_trace(path, trace).map_err(|e| Failure::Failed(e.into()))?;
    }
    let mut pictures = Vec::new();
    if let Some(dir) = &args.plot {
        pictures = mountsweep::plot::job_pictures(dir, &name, &result)
            .map_err(|e| Failure::Failed(e.into()))?;
    }
    if args.json {
        println!("{}", result.json());
    } else {
        print!("{}", summary(&name, &result));
        if let Some(path) = &args.trace {
            println!("\ntrace: {}", path.display());
        }
        for p in &pictures {
            println!("picture: {}", p.display());
        }
    }
    Ok(())
}

/// A trace path must be a `.parquet` file in a folder that exists: said before the run, not
/// after it.
fn check_writable(path: &std::path::Path) -> Result<(), Failure> {
    if path.extension().and_then(|e| e.to_str()) != Some("parquet") {
        return Err(Failure::BadInput(anyhow!(
            "--trace {}: expected a file name ending in .parquet",
            path.display()
        )));
    }
    let parent = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(std::path::Path::new("."));
    if !parent.is_dir() {
        return Err(Failure::BadInput(anyhow!(
            "--trace {}: folder {} does not exist",
            path.display(),
            parent.display()
        )));
    }
    Ok(())
}

fn sci(x: f64) -> String {
    format!("{x:.4e}")
}

/// The human summary: small aligned tables with units.
fn summary(name: &str, r: &JobResult) -> String {
    let mut s = String::new();
    let t_total = r.steps as f64 * r.dt_s;
    let status = match r.status {
        Status::Ok => "ok".to_string(),
        Status::Diverged { t_fail_s, .. } => format!("DIVERGED at t = {t_fail_s} s"),
    };
    let _ = writeln!(
        s,
        "{name} · seed {} · {} steps of {} s (T = {t_total:.4} s) · {status} in {:.2} s",
        r.seed, r.steps, r.dt_s, r.elapsed_s
    );
    if r.is_ok() {
        let l = &r.ledger;
        let m = l.by_mount_j();
        let a = l.by_axis_j();
        let _ = writeln!(
            s,
            "\nheat (J)               total     mount 1     mount 2     mount 3     mount 4"
        );
        let _ = writeln!(s, "  work A(T)      {:>12}", sci(l.work_j));
        let _ = writeln!(
            s,
            "  dissipated     {:>12}{:>12}{:>12}{:>12}{:>12}",
            sci(l.heat_j()),
            sci(m[0]),
            sci(m[1]),
            sci(m[2]),
            sci(m[3])
        );
        let _ = writeln!(
            s,
            "  by axis        {:>12} x{:>11} y{:>11} z",
            sci(a[0]),
            sci(a[1]),
            sci(a[2])
        );
        let _ = writeln!(
            s,
            "\nheat flux P(t) (W)       min         max        mean         rms"
        );
        let _ = writeln!(
            s,
            "               {:>12}{:>12}{:>12}{:>12}",
            sci(r.flux.min_w),
            sci(r.flux.max_w),
            sci(r.flux.mean_w()),
            sci(r.flux.rms_w())
        );
        let _ = writeln!(s, "  average power A/T = {} W", sci(l.work_j / t_total));
    }
    let _ = writeln!(s, "\nmode   f (Hz)   dominant   energy share");
    for k in 0..6 {
        let d = r.modes.dominant(k);
        let _ = writeln!(
            s,
            "{:>4} {:>8.3}   {:<8} {:>8.1} %",
            k + 1,
            r.modes.frequencies_hz[k],
            COORDINATES[d],
            r.modes.energy_pct[k][d]
        );
    }
    if r.is_ok() {
        let p = r.motion.deformation_peak_m();
        let q = r.motion.deformation_rms_m();
        let f = r.motion.force_rms_n();
        let _ = writeln!(
            s,
            "\nmounts                         x           y           z"
        );
        let _ = writeln!(
            s,
            "  deformation peak (mm) {:>11.4}{:>12.4}{:>12.4}",
            p[0] * 1e3,
            p[1] * 1e3,
            p[2] * 1e3
        );
        let _ = writeln!(
            s,
            "  deformation rms (mm)  {:>11.4}{:>12.4}{:>12.4}",
            q[0] * 1e3,
            q[1] * 1e3,
            q[2] * 1e3
        );
        let _ = writeln!(
            s,
            "  force to frame rms (N){:>11}{:>12}{:>12}",
            sci(f[0]),
            sci(f[1]),
            sci(f[2])
        );
        if let Some(t) = r.temperature_rise_k {
            let _ = writeln!(
                s,
                "  steady temperature rise (K), mounts 1-4: {:.3} {:.3} {:.3} {:.3}",
                t[0], t[1], t[2], t[3]
            );
        }
    }
    if let Some(c) = &r.coherence {
        s.push_str(&super::analyze::coherence_table(c));
    }
    if !r.warnings.is_empty() {
        let _ = writeln!(s, "\n{} warning(s), printed on stderr", r.warnings.len());
    }
    s
}
