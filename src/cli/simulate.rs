//! `mountsweep simulate`: one job, a readable summary or the JSON of docs/schema.md.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::anyhow;
use mountsweep::job::{self, JobOptions, JobResult, Status};
use mountsweep::model::ModelSource;
use mountsweep::physics::COORDINATES;
use mountsweep::physics::vehicle::CONTACTS;

use super::Failure;

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    model: ModelArgs,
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
    /// Run the job again at half the step (twice the steps) and report how much the heat
    /// changes; a warning when it is more than 1 %.
    #[arg(long)]
    check_dt: bool,
    /// Draw heat, heat flux and partial coherence (PNG and SVG) into this folder.
    #[arg(long, value_name = "DIR")]
    plot: Option<PathBuf>,
    /// Keep every K-th step in the trace.
    #[arg(long, value_name = "K", default_value_t = 10, requires = "trace",
          value_parser = clap::value_parser!(u64).range(1..))]
    trace_every: u64,
}

/// The model a command runs: a preset or a file, and `--set`s over it (`simulate`,
/// `characterize`, `orders`).
#[derive(Debug, clap::Args)]
pub struct ModelArgs {
    /// Built-in model: paper-classic (default), paper-hydraulic, truck-rubber,
    /// truck-hydraulic.
    #[arg(long, value_name = "NAME", conflicts_with = "model")]
    pub preset: Option<String>,
    /// Model file (TOML); keys it leaves out keep their paper-classic values.
    #[arg(long, value_name = "FILE")]
    pub model: Option<PathBuf>,
    /// Override one model key, e.g. --set mounts.k1=620 --set mounts.1.z.c1=1.5e6
    /// (TOML values; repeatable, later ones win).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
}

impl ModelArgs {
    /// The model source these arguments name, and its name for titles.
    pub fn load(&self) -> Result<(ModelSource, String), Failure> {
        load(self.preset.as_deref(), self.model.as_ref(), &self.sets)
    }
}

/// Loads the model the arguments name: a preset or a file, then the `--set`s in order.
fn load(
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

/// Bad input when a mount of `model` is of a kind the time integration does not carry yet,
/// named at the key that gave it: never a Kelvin job in its place.
fn refuse_other_kinds(source: &ModelSource, model: &mountsweep::Model) -> Result<(), Failure> {
    match model.time_domain_problem() {
        None => Ok(()),
        Some((key, message)) => Err(Failure::BadInput(
            mountsweep::model::ModelError::Invalid(vec![mountsweep::model::Problem {
                place: source.place_of(&key),
                key,
                message,
            }])
            .into(),
        )),
    }
}

pub fn run(args: Args) -> Result<(), Failure> {
    let (source, name) = args.model.load()?;
    let model = source.build()?;
    if args.print_model {
        let file = source.model_file()?;
        let text = toml::to_string(&file).map_err(|e| Failure::Failed(e.into()))?;
        outln!("# mountsweep {} model: {name}", mountsweep::VERSION);
        outln!("{}", text.trim_end());
        return Ok(());
    }
    refuse_other_kinds(&source, &model)?;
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
    // The trace goes to its file in row groups as the job runs, not held whole in memory.
    let stream = match &args.trace {
        Some(path) => {
            Some(mountsweep::job::trace::stream_to(path).map_err(|e| Failure::Failed(e.into()))?)
        }
        None => None,
    };
    let mut result = match &stream {
        Some(s) => job::simulate_traced(&model, args.seed, options, s.clone()),
        None => job::simulate(&model, args.seed, options),
    };
    let dt_check = if args.check_dt {
        Some(check_dt(&source, &model, args.seed, &mut result)?)
    } else {
        None
    };

    for w in &result.warnings {
        note!("warning: {w}");
    }
    match (&args.trace, &result.trace) {
        (Some(path), Some(trace)) => {
            mountsweep::job::trace::write_trace(path, trace)
                .map_err(|e| Failure::Failed(e.into()))?;
        }
        _ => {
            if let Some(s) = &stream {
                s.abandon();
            }
        }
    }
    let mut pictures = Vec::new();
    if let Some(dir) = &args.plot {
        // A model changed by --set is not the preset or file its name says.
        let title = match args.model.sets.len() {
            0 => name.clone(),
            1 => format!("{name} with 1 --set"),
            n => format!("{name} with {n} --set"),
        };
        pictures = mountsweep::plot::job_pictures(dir, &title, &about(&args, &result), &result)
            .map_err(|e| Failure::Failed(e.into()))?;
    }
    if args.json {
        let mut j = result.json();
        if let Some(c) = &dt_check {
            j["dt_check"] = serde_json::json!({
                "dt_s": c.dt_s,
                "heat_j": c.heat_j,
                "relative_change": c.relative_change,
            });
        }
        outln!("{j}");
    } else {
        out!("{}", summary(&name, &result));
        if let Some(c) = &dt_check {
            outln!(
                "\ntime-step check: at Δt = {:e} s the heat is {:.4e} J, {:+.3} % of the run above",
                c.dt_s,
                c.heat_j.unwrap_or(f64::NAN),
                100.0 * c.relative_change.unwrap_or(f64::NAN)
            );
        }
        if let Some(path) = &args.trace {
            outln!("\ntrace: {}", path.display());
        }
        for p in &pictures {
            outln!("picture: {}", p.display());
        }
    }
    Ok(())
}

/// What a picture's subtitle says of the run: the `--set`s that changed the model (the
/// title names the model file or preset), the seed and the simulated time.
fn about(args: &Args, r: &JobResult) -> String {
    let run = match r.status {
        Status::Ok => format!(
            "seed {}, {} s simulated",
            r.seed,
            mountsweep::format::short(r.steps as f64 * r.dt_s, 4)
        ),
        Status::Diverged { t_fail_s, .. } => format!(
            "seed {}, DIVERGED at {} s of {} s",
            r.seed,
            mountsweep::format::short(t_fail_s, 4),
            mountsweep::format::short(r.steps as f64 * r.dt_s, 4)
        ),
    };
    if args.model.sets.is_empty() {
        return run;
    }
    // Long values (PSD tables) are cut: the subtitle is one line.
    let sets: Vec<String> = args
        .model
        .sets
        .iter()
        .map(|s| {
            if s.chars().count() > 40 {
                format!("{}…", s.chars().take(38).collect::<String>())
            } else {
                s.clone()
            }
        })
        .collect();
    format!("with --set {}; {run}", sets.join(", "))
}

/// The heat at half the step.
struct DtCheck {
    dt_s: f64,
    heat_j: Option<f64>,
    relative_change: Option<f64>,
}

/// Reruns the job at Δt/2 over the same duration (spectral analysis off: only the heat is
/// compared) and adds a warning to `result` when the heat moves by more than 1 %.
fn check_dt(
    source: &ModelSource,
    model: &mountsweep::model::Model,
    seed: u64,
    result: &mut JobResult,
) -> Result<DtCheck, Failure> {
    let mut half = source.clone();
    let place = mountsweep::model::Place::Set("--check-dt".into());
    for (k, v) in [
        ("solver.dt", toml::Value::Float(model.dt_s() / 2.0)),
        (
            "solver.steps",
            toml::Value::Integer(2 * model.steps() as i64),
        ),
        ("spectral.enabled", toml::Value::Boolean(false)),
    ] {
        half.set(k, v, place.clone())?;
    }
    let fine = job::simulate(&half.build()?, seed, JobOptions::default());
    let heat = |r: &JobResult| r.is_ok().then(|| r.ledger.heat_j());
    let (coarse, fine_heat) = (heat(result), heat(&fine));
    let relative_change = match (coarse, fine_heat) {
        (Some(a), Some(b)) if a != 0.0 => Some((b - a) / a),
        (Some(a), Some(b)) if a == b => Some(0.0),
        _ => None,
    };
    match relative_change {
        Some(r) if r.abs() > 0.01 => {
            let mut w = format!(
                "halving the time step changes the heat by {:+.2} %: the result is not converged in Δt",
                100.0 * r
            );
            if matches!(
                model.frame(),
                mountsweep::physics::excitation::FrameMotion::Uniform { .. }
            ) {
                w.push_str(
                    "; kind `uniform` draws its samples per step unless sample_interval is set, \
                     and its heat grows like 1/Δtₑ²",
                );
            }
            result.warnings.push(w);
        }
        None => result
            .warnings
            .push("the time-step check could not compare the heat (a run diverged)".into()),
        _ => {}
    }
    Ok(DtCheck {
        dt_s: model.dt_s() / 2.0,
        heat_j: fine_heat,
        relative_change,
    })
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
    mountsweep::format::sci(x, 4)
}

/// The human summary: small aligned tables with units.
fn summary(name: &str, r: &JobResult) -> String {
    let mut s = String::new();
    let t_total = r.steps as f64 * r.dt_s;
    let status = match r.status {
        Status::Ok => "ok".to_string(),
        Status::Diverged { t_fail_s, .. } => {
            format!("DIVERGED at t = {} s", (t_fail_s * 1e7).round() / 1e7)
        }
    };
    let _ = writeln!(
        s,
        "{name} · seed {} · {} steps of {} s (T = {t_total:.4} s) · {status} in {:.2} s",
        r.seed, r.steps, r.dt_s, r.elapsed_s
    );
    if r.is_ok() {
        s.push_str(&heat_tables(r, t_total));
        s.push_str(&input_table(r, t_total));
    }
    s.push_str(&modes_table(r));
    if let Some(at) = &r.modes.statics {
        s.push_str(&static_table(at));
    }
    if r.is_ok() {
        s.push_str(&mounts_table(r));
        if let Some(ambient) = r.ambient_c {
            s.push_str(&temperatures_table(r, ambient));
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

/// The heat, by mount and by axis, and the heat flux's statistics.
fn heat_tables(r: &JobResult, t_total: f64) -> String {
    let mut s = String::new();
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
    s
}

/// The powertrain's modes, and for kind `vehicle` the coupled truck's.
fn modes_table(r: &JobResult) -> String {
    let mut s = String::new();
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
    if let Some(modes) = &r.truck_modes {
        let listed: Vec<String> = modes
            .iter()
            .map(|(f, z)| format!("{f:.2} ({z:.3})"))
            .collect();
        let _ = writeln!(
            s,
            "\ntruck with the powertrain, linearised: f (Hz) (damping ratio)\n  {}",
            listed.join(", ")
        );
    }
    s
}

/// The static position the run and the modes are about (`[statics]`): q_s and each mount's
/// static force along its own axes.
fn static_table(at: &mountsweep::physics::statics::StaticPosition) -> String {
    let mut s = String::new();
    let q = &at.q;
    let _ = writeln!(
        s,
        "\nstatic position                x           y           z"
    );
    let _ = writeln!(
        s,
        "  displacement (mm)     {:>11.4}{:>12.4}{:>12.4}",
        q[0] * 1e3,
        q[1] * 1e3,
        q[2] * 1e3
    );
    let _ = writeln!(
        s,
        "  rotation (mrad)       {:>11.4}{:>12.4}{:>12.4}",
        q[3] * 1e3,
        q[4] * 1e3,
        q[5] * 1e3
    );
    let _ = writeln!(
        s,
        "  static forces along each mount's own axes, as the frame receives them"
    );
    for (i, m) in at.mounts.iter().enumerate() {
        let f = m.force_n;
        let _ = writeln!(
            s,
            "  mount {} force (N)     {:>11}{:>12}{:>12}",
            i + 1,
            sci(f[0]),
            sci(f[1]),
            sci(f[2])
        );
    }
    s
}

/// The mounts' deformation and transmitted force, and the vertical accelerations.
fn mounts_table(r: &JobResult) -> String {
    let mut s = String::new();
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
    let a = r.motion.accel_rms_m_s2();
    let _ = writeln!(
        s,
        "  vertical acceleration rms at C: frame {:.3} m/s², powertrain {:.3} m/s²",
        a[0], a[1]
    );
    s
}

/// With `[thermal]`: the mounts' temperature rises and temperatures, and with the coupling
/// their coefficients' factors and the vertical mode at the end.
fn temperatures_table(r: &JobResult, ambient: f64) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "\ntemperatures (ambient {ambient} °C)   mount 1   mount 2   mount 3   mount 4"
    );
    let row = |s: &mut String, what: &str, v: [f64; 4]| {
        let _ = writeln!(
            s,
            "  {what:<30}{:>9.2}{:>10.2}{:>10.2}{:>10.2}",
            v[0], v[1], v[2], v[3]
        );
    };
    if let Some(t) = r.temperature_rise_k {
        row(&mut s, "steady rise P_av/(αS) (K)", t);
        row(&mut s, "steady temperature (°C)", t.map(|x| ambient + x));
    }
    if let Some(t) = r.temperature_final_rise_k {
        row(&mut s, "rise at the end (K)", t);
        row(
            &mut s,
            "temperature at the end (°C)",
            t.map(|x| ambient + x),
        );
    }
    if let Some(h) = &r.hot {
        row(&mut s, "stiffness factor at the end", h.stiffness_factor);
        row(&mut s, "damping factor at the end", h.damping_factor);
        let _ = writeln!(
            s,
            "  vertical mode: {:.3} Hz at the reference temperature, {:.3} Hz at the \
             final temperatures",
            r.modes.vertical_hz(),
            h.modes.vertical_hz()
        );
    }
    s
}

/// Where the energy entered (docs/physics.md §8): each input's work, mean power and share of the
/// total; inputs that put in nothing are left out.
///
/// For kind `vehicle` the inputs are the road at the four contacts, the engine and the
/// torque; the frame's channels pass the road's work on to the mounts and are listed apart.
fn input_table(r: &JobResult, t_total: f64) -> String {
    let works = r.ledger.input_work_j();
    let total = r.energy.input_j;
    let truck = r.energy.truck;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "\nenergy in by input          work (J)   mean power (W)   share"
    );
    let mut rows: Vec<(String, f64)> = Vec::new();
    if let Some(t) = &truck {
        for (name, w) in CONTACTS.iter().zip(t.road_work_j) {
            rows.push((format!("road at {name}"), w));
        }
    }
    for (k, (name, w)) in mountsweep::job::INPUTS.iter().zip(works).enumerate() {
        if truck.is_none() || k >= 6 {
            rows.push((name.to_string(), w));
        }
    }
    for (name, w) in rows {
        if w == 0.0 {
            continue;
        }
        let _ = writeln!(
            s,
            "  {name:<22}{:>12}{:>17}{:>7.1} %",
            sci(w),
            sci(w / t_total),
            100.0 * w / total
        );
    }
    let held = if truck.is_some() {
        "(= kinetic + elastic energy at T + A(T) + dampers' heat)"
    } else {
        "(= kinetic energy at T + work A(T))"
    };
    let _ = writeln!(
        s,
        "  {:<22}{:>12}{:>17}   {held}",
        "total",
        sci(total),
        sci(total / t_total)
    );
    if let Some(t) = &truck {
        let _ = writeln!(
            s,
            "\ntruck: suspension dampers' heat {} J ({} W); the frame passed on to the \
             powertrain and mounts: z0 {} J, roll0 {} J, pitch0 {} J",
            sci(t.suspension_heat_j),
            sci(t.suspension_heat_j / t_total),
            sci(works[2]),
            sci(works[3]),
            sci(works[4])
        );
    }
    s
}
