//! The search over a sweep file's factors (EXPLORE.md §3): the [`Problem`] whose evaluations
//! are jobs run batch by batch through the sweep executor — every evaluation a row of the
//! results table, so a killed search resumes without running anything twice — and the final
//! validation of the best designs on fresh seeds.
//!
//! With common seeds the objective (the replicate mean of a results column) is a deterministic
//! function of the design: the sample-average approximation. Its optimum is optimistic, so the
//! best few are re-run on `validate` seeds of another stream, common across them.

use std::collections::HashMap;

use super::problem::{Evaluation, Problem, Screen};
use crate::model::Model;
use crate::rank::{Limits, Stat, t_975};
use crate::sweep::executor::{RunError, RunOptions, RunSummary, run_specs};
use crate::sweep::{JobRow, JobSpec, Plan, Sense, result_column, store};

/// The objective and constraints of a design, from its replicates' rows.
#[derive(Debug, Clone, PartialEq)]
pub struct Assessed {
    /// Statistics of the objective column over the replicates that finished.
    pub objective: Option<Stat>,
    /// Replicate means of every result column.
    pub means: Vec<(String, f64)>,
    /// Replicates that failed.
    pub failed: usize,
    /// Per replicate (by replicate number), the objective's value.
    pub per_replicate: Vec<(u32, f64)>,
}

/// The physics as a [`Problem`]: factors on the unit cube → model keys → jobs.
pub struct Study<'a> {
    plan: &'a Plan,
    options: RunOptions,
    objective: String,
    sense: Sense,
    limits: Limits,
    /// Every job evaluated so far, in order: the table's rows.
    specs: Vec<JobSpec>,
    /// The rows of the table, by job key.
    rows: HashMap<String, JobRow>,
    /// Jobs run, over all batches and tables.
    pub ran: u64,
    /// Jobs found already done in the tables when the search started (a resumed search).
    pub skipped: u64,
    /// Jobs run by this process, per table: a batch's table holds every earlier batch's.
    ran_into: HashMap<std::path::PathBuf, u64>,
    pub compute_s: f64,
    /// Set when a batch did not finish: every later evaluation fails at once, and the caller
    /// reports this instead of the search's outcome.
    pub halted: Option<Halt>,
}

/// Why the search stopped before its end.
#[derive(Debug)]
pub enum Halt {
    /// A signal (or `--max-fails`) stopped a batch; its finished jobs are kept for a rerun.
    Stopped(RunSummary),
    /// The table could not be written or read.
    Failed(StudyError),
}

/// Why a search could not go on.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    #[error(transparent)]
    Run(#[from] RunError),
    #[error(transparent)]
    Store(#[from] store::StoreError),
}

impl<'a> Study<'a> {
    pub fn new(plan: &'a Plan, options: RunOptions, limits: Limits) -> Self {
        let o = plan.file.optimize.clone().unwrap_or_default();
        Self {
            plan,
            options,
            objective: o.objective,
            sense: o.sense,
            limits,
            specs: Vec::new(),
            rows: HashMap::new(),
            ran: 0,
            skipped: 0,
            ran_into: HashMap::new(),
            compute_s: 0.0,
            halted: None,
        }
    }

    /// The model and vertical natural frequency of design `x`.
    pub fn model_at(&self, x: &[f64]) -> Result<(Model, f64), String> {
        let model = self
            .plan
            .model_of(&self.plan.params_at(x))
            .map_err(|e| e.to_string())?;
        let fz = crate::modal::modes(&model).vertical_hz();
        Ok((model, fz))
    }

    /// The jobs of design `x` (its replicates, seeds from `master`), numbered as design `d`.
    pub fn specs_of(&self, x: &[f64], d: u64, master: u64, replicates: u32) -> Vec<JobSpec> {
        (0..replicates)
            .map(|r| {
                let mut spec = self.plan.spec(d, r, self.plan.params_at(x), master);
                spec.index = d * replicates as u64 + r as u64;
                spec
            })
            .collect()
    }

    /// Runs `specs` (those already in the output are skipped) and keeps their rows.
    pub fn run(&mut self, specs: &[JobSpec], options: &RunOptions) -> Result<(), StudyError> {
        let summary = run_specs(self.plan, specs, options)?;
        let before = self.ran_into.entry(options.out.clone()).or_default();
        // Of the jobs found done, those this process ran in an earlier batch are not resumed.
        let resumed = summary.skipped.saturating_sub(*before);
        *before += summary.ran;
        self.ran += summary.ran;
        self.skipped = self.skipped.max(resumed);
        self.compute_s += summary.compute_s;
        if summary.stopped_early {
            self.halted = Some(Halt::Stopped(summary));
            return Ok(());
        }
        let table = store::read_table(&options.out, &self.plan.param_keys())?;
        for row in table.rows {
            self.rows.insert(row.job_key.clone(), row);
        }
        Ok(())
    }

    /// The statistics of the design whose jobs are `specs`.
    pub fn assess(&self, specs: &[JobSpec]) -> Assessed {
        let rows: Vec<&JobRow> = specs
            .iter()
            .filter_map(|s| self.rows.get(&s.job_key))
            .collect();
        let failed = specs.len() - rows.iter().filter(|r| !r.failed()).count();
        let ok: Vec<&&JobRow> = rows.iter().filter(|r| !r.failed()).collect();
        let mut means = Vec::new();
        for (m, c) in crate::sweep::COLUMNS.iter().enumerate() {
            let v: Vec<f64> = ok.iter().filter_map(|r| r.metrics[m]).collect();
            if !v.is_empty() && v.len() == ok.len() {
                means.push((c.name.to_string(), v.iter().sum::<f64>() / v.len() as f64));
            }
        }
        let m = crate::sweep::COLUMNS
            .iter()
            .position(|c| c.name == self.objective)
            .expect("a checked objective column");
        let per_replicate: Vec<(u32, f64)> = ok
            .iter()
            .filter_map(|r| r.metrics[m].map(|v| (r.replicate, v)))
            .collect();
        let objective = (failed == 0 && per_replicate.len() == specs.len())
            .then(|| stat(&per_replicate.iter().map(|(_, v)| *v).collect::<Vec<_>>()));
        Assessed {
            objective,
            means,
            failed,
            per_replicate,
        }
    }

    fn limit_count(&self) -> usize {
        self.limits.max_deform_xy_m.is_some() as usize
            + self.limits.max_temp_rise_k.is_some() as usize
    }

    /// The limits on replicate means, as g ≤ 0 relative to each limit.
    fn constraints(&self, a: &Assessed) -> Vec<f64> {
        let mean = |name: &str| a.means.iter().find(|(n, _)| n == name).map(|(_, v)| *v);
        let mut g = Vec::new();
        if let Some(max) = self.limits.max_deform_xy_m {
            let xy = match (mean("deform_peak_x_m"), mean("deform_peak_y_m")) {
                (Some(x), Some(y)) => x.max(y),
                _ => f64::NAN,
            };
            g.push(xy / max - 1.0);
        }
        if let Some(max) = self.limits.max_temp_rise_k {
            g.push(mean("temp_rise_max_k").map_or(f64::NAN, |t| t / max - 1.0));
        }
        g
    }

    /// The jobs evaluated so far.
    pub fn specs(&self) -> &[JobSpec] {
        &self.specs
    }
}

/// Mean, sample standard deviation, Student-t interval and the largest value of `v`.
pub fn stat(v: &[f64]) -> Stat {
    let n = v.len();
    let mean = v.iter().sum::<f64>() / n as f64;
    let std = (n >= 2)
        .then(|| (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt());
    Stat::new(
        n,
        mean,
        std,
        v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    )
}

/// Mean and 95 % interval of the paired differences b − a over the replicates both have.
pub fn paired(a: &[(u32, f64)], b: &[(u32, f64)]) -> Option<(f64, Option<(f64, f64)>)> {
    let diffs: Vec<f64> = a
        .iter()
        .filter_map(|(r, x)| b.iter().find(|(s, _)| s == r).map(|(_, y)| y - x))
        .collect();
    let n = diffs.len();
    if n == 0 {
        return None;
    }
    let mean = diffs.iter().sum::<f64>() / n as f64;
    let ci = (n >= 2).then(|| {
        let sd = (diffs.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt();
        let half = t_975(n - 1) * sd / (n as f64).sqrt();
        (mean - half, mean + half)
    });
    Some((mean, ci))
}

impl Problem for Study<'_> {
    fn dims(&self) -> usize {
        self.plan.file.factors.len()
    }

    fn screen(&self, x: &[f64]) -> Screen {
        match self.model_at(x) {
            Err(e) => Screen::Rejected {
                reason: format!("invalid model: {e}"),
            },
            Ok((_, fz)) => match self.limits.fz_band_hz {
                Some((lo, hi)) if !(lo..=hi).contains(&fz) => Screen::Rejected {
                    reason: format!("f_z = {fz:.3} Hz outside {lo}–{hi} Hz"),
                },
                _ => Screen::Feasible,
            },
        }
    }

    fn evaluate_batch(&mut self, iteration: usize, xs: &[Vec<f64>]) -> Vec<Evaluation> {
        let replicates = self.plan.replicates();
        let first = (self.specs.len() / replicates as usize) as u64;
        let mut batch = Vec::new();
        for (i, x) in xs.iter().enumerate() {
            let mut specs = self.specs_of(x, first + i as u64, self.plan.file.seed, replicates);
            for s in &mut specs {
                s.iteration = Some(iteration as u32);
            }
            batch.push(specs);
        }
        self.specs.extend(batch.iter().flatten().cloned());
        let all = self.specs.clone();
        let options = self.options.clone();
        let count = self.limit_count();
        if self.halted.is_none()
            && let Err(e) = self.run(&all, &options)
        {
            self.halted = Some(Halt::Failed(e));
        }
        if self.halted.is_some() {
            return xs.iter().map(|_| Evaluation::failed(count)).collect();
        }
        batch
            .iter()
            .map(|specs| {
                let a = self.assess(specs);
                let g = self.constraints(&a);
                match &a.objective {
                    Some(s) => Evaluation {
                        objective: match self.sense {
                            Sense::Minimize => s.mean,
                            Sense::Maximize => -s.mean,
                        },
                        constraints: g,
                    },
                    None => Evaluation::failed(g.len()),
                }
            })
            .collect()
    }
}

/// Whether `column` is a numeric result column an objective can be.
pub fn is_objective(column: &str) -> bool {
    result_column(column).is_some()
}
