//! The search a sweep file's `[optimize]` table asks for, end to end ([`optimize`]): refuse a
//! frequency band no design meets, search the factors, choose the finalists, validate them on
//! fresh seeds and judge which holds up — returned as a [`Report`] for the caller to print.

use std::collections::HashSet;
use std::path::{Path, PathBuf};

use super::finalists::{self, Finalist};
use super::problem::{Problem as _, Screen};
use super::report::{Objective, Report};
use super::run::{self, IterationReport, Known, Limits as Budget, Outcome, StopReason};
use super::solver::{Cmaes, CmaesConfig};
use super::study::{Assessed, Halt, LimitCheck, Study, StudyError};
use crate::explore::sample::{Method, Sampler};
use crate::rank::Limits;
use crate::sweep::{JobSpec, OptimizeTable, Plan, RunOptions, store};

/// Designs sampled to tell, before any job, whether the band can be met at all.
const SCREEN_PROBES: u64 = 256;

/// Why a search could not run or gave no result.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum OptimizeError {
    /// The sweep file has nothing to search for.
    #[error(
        "no [optimize] table; add one (objective, budget, initial, validate) with the \
         [[factor]]s to search"
    )]
    NoOptimizeTable,
    /// No design of the factors' ranges has its vertical natural frequency in the band.
    #[error(
        "{place}: `rank.fz_band_hz`: no design of the factors' ranges has its vertical natural \
         frequency in {lo}–{hi} Hz by the modal analysis alone: over {probes} sampled designs \
         f_z spans {min:.3}–{max:.3} Hz; widen the stiffness ranges or the band"
    )]
    BandUnreachable {
        /// Where the band is set (file:line:key).
        place: String,
        /// The band's lower end (Hz).
        lo: f64,
        /// The band's upper end (Hz).
        hi: f64,
        /// Designs probed.
        probes: usize,
        /// The least f_z among them (Hz).
        min: f64,
        /// The largest f_z among them (Hz).
        max: f64,
    },
    /// No design of the factors' ranges meets the `[rank.limits]` bounds on modal columns.
    #[error(
        "{place}: `rank.limits`: no design of the factors' ranges meets {limits} by the modal \
         analysis alone: {probes} designs of the ranges (sampled, corners, centre) all break one \
         (e.g. {example}); \
         widen the factors' ranges or the limits"
    )]
    ModalLimitsUnreachable {
        /// Where the limits are set (file:line:key).
        place: String,
        /// The modal bounds, as the sweep file names their columns.
        limits: String,
        /// Designs probed.
        probes: usize,
        /// How the first design probed breaks them.
        example: String,
    },
    /// The folder of the results table could not be made.
    #[error("cannot make folder {}: {source}", path.display())]
    Folder {
        /// The folder.
        path: PathBuf,
        /// Why not.
        source: std::io::Error,
    },
    /// The name of a table's lock holds something other than a plain lock file (planted
    /// there, or another process's).
    #[error(transparent)]
    Lock(store::StoreError),
    /// A table could not be written or read, or the executor failed.
    #[error(transparent)]
    Study(#[from] StudyError),
    /// A signal stopped a batch of the search; its finished jobs are kept for a rerun.
    #[error(
        "stopped by a signal; the finished jobs are kept in {} — run the same command \
         again to resume (nothing evaluated is run twice)",
        out.display()
    )]
    Stopped {
        /// The search's table.
        out: PathBuf,
    },
    /// A signal stopped the validation.
    #[error("stopped by a signal during the validation; run again to resume")]
    StoppedInValidation,
    /// The search ended without a design that keeps every limit.
    #[error("{0}")]
    NothingFound(StopReason),
}

impl OptimizeError {
    /// Whether the error is the user's input (exit status 2: a sweep file that asks for what
    /// cannot be done, a held or planted lock, a table of another plan) rather than a run or
    /// a write that failed.
    pub fn is_bad_input(&self) -> bool {
        match self {
            OptimizeError::NoOptimizeTable
            | OptimizeError::BandUnreachable { .. }
            | OptimizeError::ModalLimitsUnreachable { .. }
            | OptimizeError::Lock(_) => true,
            OptimizeError::Study(e) => e.is_bad_input(),
            _ => false,
        }
    }
}

/// Runs the search of `plan`'s `[optimize]` table: its jobs run with `search` (whose `out` is
/// the search's table), the finalists' validation with `validation` (`out` beside it);
/// `fresh` removes what both tables hold first, else a search resumes without running
/// anything twice. `observe` sees every batch as it finishes.
///
/// Nothing is written or removed before the frequency band is known to be reachable and both
/// tables' locks are known to be plain lock files; with `fresh`, an old table is replaced only
/// once the new one is written.
pub fn optimize<'a>(
    plan: &'a Plan,
    search: RunOptions,
    validation: RunOptions,
    fresh: bool,
    observe: impl FnMut(&IterationReport<'_>),
) -> Result<Report<'a>, OptimizeError> {
    let setup = plan
        .file
        .optimize
        .clone()
        .ok_or(OptimizeError::NoOptimizeTable)?;
    let limits = limits_of(plan);
    let search = search.fresh(fresh);
    let mut study = Study::new(plan, search.clone(), limits.clone());
    screen_the_band(plan, &study, &limits)?;
    screen_the_modal_limits(plan, &study, &limits)?;
    // A lock's name holding a planted file is refused before the search, not after it.
    for path in [&search.out, &validation.out] {
        store::check_lock(path).map_err(OptimizeError::Lock)?;
    }
    make_folder(&search.out)?;
    let outcome = search_phase(plan, &setup, &mut study, &search.out, observe)?;
    let finalists = finalists::choose(
        &study,
        &outcome,
        plan.replicates(),
        setup.validate,
        setup.finalists,
    );
    let validated = validate(plan, &setup, &mut study, &finalists, &validation, fresh)?;
    // A margin design was not run on the search's seeds: its search statistics stay empty.
    let saa: Vec<Assessed> = finalists
        .iter()
        .map(|f| study.assess(&study.specs_of(f.x(), 0, plan.file.seed, plan.replicates())))
        .collect();
    let reproduce_of = |x: &[f64]| {
        let spec = study.specs_of(x, 0, plan.file.seed, 1).remove(0);
        plan.simulate_command(&spec)
    };
    let best = outcome
        .best
        .as_ref()
        .expect("the search phase found a best");
    let reproduce = reproduce_of(&best.x);
    let broken: Vec<Vec<LimitCheck>> = validated
        .iter()
        .map(|v| v.as_ref().map_or_else(Vec::new, |v| study.broken(v)))
        .collect();
    let objective = Objective::of(&setup);
    let validated_best = finalists::validated_best(&validated, &broken, objective.sign);
    let reproduce_validated = validated_best.map(|i| reproduce_of(finalists[i].x()));
    Ok(Report {
        plan,
        objective,
        outcome,
        finalists,
        saa,
        validated,
        broken,
        validated_best,
        reproduce,
        reproduce_validated,
        jobs_run: study.ran,
        jobs_skipped: study.skipped,
        limited: limits.columns.iter().map(|l| l.column.clone()).collect(),
        setup,
    })
}

/// The limits of the sweep file's `[rank]` table, as the search judges a design.
fn limits_of(plan: &Plan) -> Limits {
    let r = &plan.file.rank;
    Limits {
        fz_band_hz: r.fz_band_hz,
        max_deform_xy_m: r.max_deform_xy_mm.map(|mm| mm / 1000.0),
        max_temp_rise_k: r.max_temp_rise_k,
        columns: r.limits.clone(),
    }
}

/// The first `n` points of a scrambled Sobol' sequence over the factors.
fn initial_designs(dims: usize, n: u64, seed: u64) -> Vec<Vec<f64>> {
    let sampler = Sampler::new(Method::Sobol, dims, n.next_power_of_two(), seed)
        .expect("the initial designs are within the sampler's limits");
    (0..n).map(|i| sampler.row(i)).collect()
}

/// Refuses a search whose frequency band no design of the factors' ranges meets, judged by the
/// modal analysis of sampled designs and the corners of the cube, before any job runs.
fn screen_the_band(plan: &Plan, study: &Study<'_>, limits: &Limits) -> Result<(), OptimizeError> {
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
        if let Ok((_, modes)) = study.model_at(x) {
            let fz = modes.vertical_hz();
            if (lo..=hi).contains(&fz) {
                return Ok(());
            }
            min = min.min(fz);
            max = max.max(fz);
        }
    }
    if study.screen(&vec![0.5; dims]) == Screen::Feasible {
        return Ok(());
    }
    Err(OptimizeError::BandUnreachable {
        place: plan.file.place("rank.fz_band_hz").to_string(),
        lo,
        hi,
        probes: probes.len(),
        min,
        max,
    })
}

/// Refuses a search whose `[rank.limits]` bounds on modal columns (`decoupling_min_pct`,
/// `f_roll_hz`, …) no design of the factors' ranges meets, judged as [`screen_the_band`]
/// judges the band, before any job runs.
fn screen_the_modal_limits(
    plan: &Plan,
    study: &Study<'_>,
    limits: &Limits,
) -> Result<(), OptimizeError> {
    let modal: Vec<&str> = limits
        .columns
        .iter()
        .filter(|l| crate::sweep::result_column(&l.column).is_some_and(|c| c.is_modal()))
        .map(|l| l.column.as_str())
        .collect();
    if modal.is_empty() {
        return Ok(());
    }
    let dims = plan.file.factors.len();
    let mut probes = initial_designs(dims, SCREEN_PROBES, plan.file.seed ^ 0x5eed);
    if dims <= 10 {
        probes.extend(
            (0..1u32 << dims).map(|m| (0..dims).map(|j| f64::from((m >> j) & 1)).collect()),
        );
    }
    probes.push(vec![0.5; dims]);
    let mut example = None;
    for x in &probes {
        if let Ok((_, modes)) = study.model_at(x) {
            match study.modal_limit_broken(&modes) {
                None => return Ok(()),
                Some(why) => {
                    example.get_or_insert(why);
                }
            }
        }
    }
    let Some(example) = example else {
        // No probe made a valid model: the search reports that itself.
        return Ok(());
    };
    Err(OptimizeError::ModalLimitsUnreachable {
        place: plan.file.place("rank.limits").to_string(),
        limits: modal
            .iter()
            .map(|c| format!("`{c}`"))
            .collect::<Vec<_>>()
            .join(", "),
        probes: probes.len(),
        example,
    })
}

/// Makes the tables' folder. What a fresh search replaces is removed by the runs, once each
/// new table is written ([`RunOptions::fresh`]).
fn make_folder(out: &Path) -> Result<(), OptimizeError> {
    if let Some(dir) = out.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|source| OptimizeError::Folder {
            path: dir.to_path_buf(),
            source,
        })?;
    }
    Ok(())
}

/// The search itself: the CMA-ES from a Sobol' start, seeded by the sweep, until its budget
/// ends or it converges; then the search's table brought to exactly the jobs evaluated. An
/// outcome returned holds a best design.
fn search_phase(
    plan: &Plan,
    setup: &OptimizeTable,
    study: &mut Study<'_>,
    out: &Path,
    observe: impl FnMut(&IterationReport<'_>),
) -> Result<Outcome, OptimizeError> {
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
    let outcome = run::run(study, &solver, &initial, &budget, &Known::new(), observe);
    study.finish_search()?;
    match study.halted.take() {
        Some(Halt::Stopped(_)) => {
            return Err(OptimizeError::Stopped {
                out: out.to_path_buf(),
            });
        }
        Some(Halt::Failed(e)) => return Err(e.into()),
        None => {}
    }
    if outcome.best.is_none() {
        return Err(OptimizeError::NothingFound(outcome.stop_reason));
    }
    Ok(outcome)
}

/// Runs every finalist on `setup.validate` fresh seeds (another stream than the sweep's) into
/// `validation.out`; per finalist its statistics there, or nothing when `validate = 0`. A
/// validation table of other finalists (a search since extended by a raised budget) is
/// replaced, as with `fresh`, rather than refused: it is derived from the search alone.
fn validate(
    plan: &Plan,
    setup: &OptimizeTable,
    study: &mut Study<'_>,
    finalists: &[Finalist],
    validation: &RunOptions,
    fresh: bool,
) -> Result<Vec<Option<Assessed>>, OptimizeError> {
    if setup.validate == 0 {
        return Ok(Vec::new());
    }
    let seed = finalists::validation_master(plan.file.seed);
    let specs: Vec<Vec<JobSpec>> = finalists
        .iter()
        .enumerate()
        .map(|(i, f)| study.specs_of(f.x(), i as u64, seed, setup.validate))
        .collect();
    let all: Vec<JobSpec> = specs.iter().flatten().cloned().collect();
    let stale = !fresh && {
        let wanted: HashSet<&str> = all.iter().map(|s| s.job_key.as_str()).collect();
        let (found, _) = store::rows_on_disk(&validation.out, plan)
            .map_err(|e| OptimizeError::Study(e.into()))?;
        found.keys().any(|k| !wanted.contains(k.as_str()))
    };
    let validation = validation.clone().fresh(fresh || stale);
    study.run(&all, &validation)?;
    if let Some(Halt::Stopped(_)) = study.halted.take() {
        return Err(OptimizeError::StoppedInValidation);
    }
    Ok(specs.iter().map(|s| Some(study.assess(s))).collect())
}
