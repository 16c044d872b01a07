//! The search over a sweep file's factors (docs/guide/optimize.md): the [`Problem`] whose
//! evaluations are jobs run batch by batch through the sweep executor — every evaluation a row
//! of the results table, so a killed search resumes without running anything twice — and the
//! final validation of the best designs on fresh seeds.
//!
//! With common seeds the objective (the replicate mean of a results column) is a deterministic
//! function of the design: the sample-average approximation. Its optimum is optimistic, so the
//! best few are re-run on `validate` seeds of another stream, common across them.

use std::collections::HashMap;

use super::problem::{Evaluation, Problem, Screen};
use crate::model::Model;
use crate::physics::modal::Modes;
use crate::rank::{Limits, Stat, t_975};
use crate::sweep::executor::{RunError, RunOptions, RunSummary, run_specs};
use crate::sweep::{JobRow, JobSpec, Plan, Sense, store};

/// The objective and constraints of a design, from its replicates' rows.
#[derive(Debug, Clone, PartialEq)]
pub struct Assessed {
    /// Statistics of the objective column over the replicates that finished.
    pub objective: Option<Stat>,
    /// Replicate means of every result column, and of rank's derived quantities
    /// (`deform_peak_xy_m`, `deform_peak_max_m`, `force_rms_n`).
    pub means: Vec<(String, f64)>,
    /// Replicates that failed.
    pub failed: usize,
    /// Per replicate (by replicate number), the objective's value.
    pub per_replicate: Vec<(u32, f64)>,
}

/// One limit on a replicate mean, checked.
#[derive(Clone, Debug, PartialEq)]
pub struct LimitCheck {
    /// The results column or derived quantity bounded (`deform_peak_xy_m`, …).
    pub column: String,
    /// Whether the bound is a maximum (else a minimum).
    pub upper: bool,
    /// The bound, in the column's unit.
    pub bound: f64,
    /// The replicate mean, if every replicate has the value.
    pub mean: Option<f64>,
    /// The excess relative to the bound: ≤ 0 holds, NaN when the mean is missing.
    pub g: f64,
}

impl std::fmt::Display for LimitCheck {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let op = if self.upper { "≤" } else { "≥" };
        match self.mean {
            Some(m) => write!(f, "{} {m:.4e} (limit {op} {:.4e})", self.column, self.bound),
            None => write!(f, "{} missing (limit {op} {:.4e})", self.column, self.bound),
        }
    }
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
    /// The rows the search's table and parts held when the search started, by job key (read
    /// at the first batch): a resumed search takes a design's result from here.
    found: Option<HashMap<String, JobRow>>,
    /// Whether some of `found` came from parts (a batch that was killed).
    found_in_parts: bool,
    /// Whether this process rewrote the search's table: from then on it holds exactly the
    /// jobs of the batches so far, and rows of `found` beyond them are no longer on disk.
    rewrote: bool,
    /// Jobs run, over all batches and tables.
    pub ran: u64,
    /// Jobs whose rows were found done in the tables (a resumed search or validation).
    pub skipped: u64,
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
#[non_exhaustive]
pub enum StudyError {
    #[error(transparent)]
    Run(#[from] RunError),
    #[error(transparent)]
    Store(#[from] store::StoreError),
}

impl StudyError {
    /// Whether the error is the user's input (exit status 2: a held or planted lock, a table
    /// of another plan) rather than a failed write.
    pub fn is_bad_input(&self) -> bool {
        match self {
            StudyError::Run(e) => e.is_bad_input(),
            StudyError::Store(e) => e.is_bad_input(),
        }
    }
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
            found: None,
            found_in_parts: false,
            rewrote: false,
            ran: 0,
            skipped: 0,
            compute_s: 0.0,
            halted: None,
        }
    }

    /// The model and the modes of design `x`.
    pub fn model_at(&self, x: &[f64]) -> Result<(Model, Modes), String> {
        let model = self
            .plan
            .model_of(&self.plan.params_at(x))
            .map_err(|e| e.to_string())?;
        let modes = crate::job::assemble::modes(&model);
        Ok((model, modes))
    }

    /// The first `[rank.limits]` bound on a modal column (one the modal analysis alone gives,
    /// the same for every replicate, so its mean is its value) that `modes` break, in words.
    pub fn modal_limit_broken(&self, modes: &Modes) -> Option<String> {
        self.limits.columns.iter().find_map(|l| {
            let column = crate::sweep::result_column(&l.column)?;
            let v = column.modal_value(modes)?;
            match (l.min, l.max) {
                (Some(min), _) if v < min => Some(format!("{} = {v:.4} below {min}", l.column)),
                (_, Some(max)) if v > max => Some(format!("{} = {v:.4} above {max}", l.column)),
                _ => None,
            }
        })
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

    /// Runs `specs` (those already in the output are skipped, and counted in
    /// [`Study::skipped`]) and keeps their rows. For a table written in one call, like the
    /// validation's; the search's batches go through [`Problem::evaluate_batch`].
    pub fn run(&mut self, specs: &[JobSpec], options: &RunOptions) -> Result<(), StudyError> {
        let skipped = self.run_table(specs, options)?;
        self.skipped += skipped;
        Ok(())
    }

    /// Runs `specs` into `options.out`, keeps the rows; returns the jobs found done.
    fn run_table(&mut self, specs: &[JobSpec], options: &RunOptions) -> Result<u64, StudyError> {
        let summary = run_specs(self.plan, specs, options)?;
        self.ran += summary.ran;
        self.compute_s += summary.compute_s;
        let skipped = summary.skipped;
        if summary.stopped_early {
            self.halted = Some(Halt::Stopped(summary));
            return Ok(skipped);
        }
        let table = store::read_table(&options.out, &self.plan.param_keys())?;
        for row in table.rows {
            self.rows.insert(row.job_key.clone(), row);
        }
        Ok(skipped)
    }

    /// Runs the search's jobs so far, `all`, whose last `fresh` are the new batch's.
    ///
    /// Resume: the executor rewrites the table with exactly the jobs it is given, so a
    /// resumed search that passed it only the first batch would drop every later batch's rows
    /// from disk and run them again. Instead, a batch whose every job is in the rows found at
    /// the start is taken from them without the executor, as long as this process has not
    /// rewritten the table (a killed search left the table of batches 0…k−1 and the parts of
    /// batch k, so the replay reaches the first batch with a job to run before any rewrite).
    /// Found rows that a rewrite dropped are put back as a part before they are needed.
    fn run_search(&mut self, all: &[JobSpec], fresh: usize) -> Result<(), StudyError> {
        if self.found.is_none() {
            // Starting over: nothing on disk is replayed, and the first batch's run replaces
            // the table (`RunOptions::fresh`) once its own is written.
            let (found, in_parts) = if self.options.fresh {
                (HashMap::new(), false)
            } else {
                store::rows_on_disk(&self.options.out, self.plan)?
            };
            self.found = Some(found);
            self.found_in_parts = in_parts;
        }
        let found = self.found.as_ref().expect("read above");
        let batch = &all[all.len() - fresh..];
        let hits = batch
            .iter()
            .filter(|s| found.contains_key(&s.job_key))
            .count();
        self.skipped += hits as u64;
        if !self.rewrote && hits == batch.len() {
            for s in batch {
                self.rows
                    .insert(s.job_key.clone(), found[&s.job_key].clone());
            }
            return Ok(());
        }
        if self.rewrote {
            let lost: Vec<JobRow> = all
                .iter()
                .filter(|s| !self.rows.contains_key(&s.job_key))
                .filter_map(|s| found.get(&s.job_key).cloned())
                .collect();
            if !lost.is_empty() {
                self.put_back(&lost)?;
            }
        }
        let options = self.options.clone();
        self.run_table(all, &options)?;
        self.rewrote = true;
        // The table is this search's now: later batches resume it.
        self.options.fresh = false;
        Ok(())
    }

    /// Writes rows found at the start back as a part of the search's table.
    fn put_back(&self, rows: &[JobRow]) -> Result<(), StudyError> {
        let dir = store::parts_dir(&self.options.out);
        std::fs::create_dir_all(&dir).map_err(|source| store::StoreError::Io {
            path: dir.clone(),
            source,
        })?;
        let part = dir.join(format!("part-found-{}.parquet", std::process::id()));
        let meta = store::TableMeta::of(self.plan, "0/1");
        store::write_table(
            &part,
            rows,
            &self.plan.param_keys(),
            &meta,
            store::Kind::Part,
        )?;
        Ok(())
    }

    /// Brings the search's table to exactly the jobs evaluated, once the search is over: a
    /// search replayed wholly from what it found may have left a killed batch's parts
    /// unconsolidated, or rows of a longer earlier search in the table.
    pub fn finish_search(&mut self) -> Result<(), StudyError> {
        if self.rewrote || self.specs.is_empty() || self.halted.is_some() {
            return Ok(());
        }
        let found = self.found.as_ref().map_or(0, |f| f.len());
        if self.found_in_parts || found != self.specs.len() {
            let (all, options) = (self.specs.clone(), self.options.clone());
            self.run_table(&all, &options)?;
            self.rewrote = true;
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
        for (m, c) in crate::sweep::COLUMNS
            .iter()
            .enumerate()
            .filter(|(_, c)| c.metric)
        {
            let v: Vec<f64> = ok.iter().filter_map(|r| r.metrics[m]).collect();
            if !v.is_empty() && v.len() == ok.len() {
                means.push((c.name.to_string(), v.iter().sum::<f64>() / v.len() as f64));
            }
        }
        means.extend(derived_means(&ok));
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
            + self
                .limits
                .columns
                .iter()
                .map(|l| l.min.is_some() as usize + l.max.is_some() as usize)
                .sum::<usize>()
    }

    /// The limits on replicate means, as g ≤ 0 relative to each limit.
    fn constraints(&self, a: &Assessed) -> Vec<f64> {
        self.checks(a).iter().map(|c| c.g).collect()
    }

    /// The standard error of each limit's replicate mean (relative to the limit, as the
    /// constraint values), pooled as a root mean square over the designs `xs` of the search:
    /// how far the mean of the search's common seeds may stand from a design's true mean. One
    /// value per constraint; 0 with a single replicate.
    pub fn constraint_spread(&self, xs: &[&[f64]]) -> Vec<f64> {
        let replicates = self.plan.replicates();
        let mut sum = vec![0.0; self.limit_count()];
        let mut designs = 0usize;
        for x in xs {
            let specs = self.specs_of(x, 0, self.plan.file.seed, replicates);
            let per: Vec<Vec<f64>> = specs
                .iter()
                .map(|s| self.constraints(&self.assess(std::slice::from_ref(s))))
                .collect();
            if replicates < 2 || per.iter().flatten().any(|g| !g.is_finite()) {
                continue;
            }
            designs += 1;
            let n = per.len() as f64;
            for (j, total) in sum.iter_mut().enumerate() {
                let mean = per.iter().map(|g| g[j]).sum::<f64>() / n;
                let var = per.iter().map(|g| (g[j] - mean).powi(2)).sum::<f64>() / (n - 1.0);
                *total += var / n;
            }
        }
        sum.iter()
            .map(|t| {
                if designs > 0 {
                    (t / designs as f64).sqrt()
                } else {
                    0.0
                }
            })
            .collect()
    }

    /// The constraint values of `a` (≤ 0 holds), as the search judges them.
    pub fn constraint_values(&self, a: &Assessed) -> Vec<f64> {
        self.constraints(a)
    }

    /// The limits on replicate means that `a` breaks (a missing mean breaks its limit), in
    /// the order of [`Study::checks`].
    pub fn broken(&self, a: &Assessed) -> Vec<LimitCheck> {
        self.checks(a)
            .into_iter()
            .filter(|c| c.g.is_nan() || c.g > 0.0)
            .collect()
    }

    /// Every limit on replicate means checked against `a`: the deformation, the temperature
    /// rise, then `[rank.limits]` (max before min for each column).
    fn checks(&self, a: &Assessed) -> Vec<LimitCheck> {
        let mean = |name: &str| a.means.iter().find(|(n, _)| n == name).map(|(_, v)| *v);
        // The excess over a bound relative to the bound (or absolute for a bound of 0).
        let relative = |excess: f64, bound: f64| {
            if bound == 0.0 {
                excess
            } else {
                excess / bound.abs()
            }
        };
        // `ratio`: the excess as `mean / bound − 1`, as the search has always judged the
        // deformation and temperature limits (equal to `relative` up to rounding).
        let check = |column: &str, bound: f64, upper: bool, ratio: bool| {
            let m = mean(column);
            let g = m.map_or(f64::NAN, |v| match (ratio, upper) {
                (true, _) => v / bound - 1.0,
                (false, true) => relative(v - bound, bound),
                (false, false) => relative(bound - v, bound),
            });
            LimitCheck {
                column: column.to_string(),
                upper,
                bound,
                mean: m,
                g,
            }
        };
        let mut out = Vec::new();
        if let Some(max) = self.limits.max_deform_xy_m {
            out.push(check("deform_peak_xy_m", max, true, true));
        }
        if let Some(max) = self.limits.max_temp_rise_k {
            out.push(check("temp_rise_max_k", max, true, true));
        }
        for l in &self.limits.columns {
            if let Some(max) = l.max {
                out.push(check(&l.column, max, true, false));
            }
            if let Some(min) = l.min {
                out.push(check(&l.column, min, false, false));
            }
        }
        out
    }

    /// The jobs evaluated so far.
    pub fn specs(&self) -> &[JobSpec] {
        &self.specs
    }
}

/// rank's derived quantities as replicate means over the rows `ok` (those that finished):
/// each one present only when every row has it.
fn derived_means(ok: &[&&JobRow]) -> Vec<(String, f64)> {
    let mut means = Vec::new();
    // rank's horizontal deformation (`deform_peak_xy_m`): per replicate the larger of x
    // and y, then the mean, so that `rank --sweep` and the search judge a design alike
    // (the larger of the two means would be smaller, and pass designs rank refuses).
    let column = |name: &str| {
        crate::sweep::COLUMNS
            .iter()
            .position(|c| c.name == name)
            .expect("a results column")
    };
    let (x, y, z) = (
        column("deform_peak_x_m"),
        column("deform_peak_y_m"),
        column("deform_peak_z_m"),
    );
    let (fx, fy, fz) = (
        column("force_rms_x_n"),
        column("force_rms_y_n"),
        column("force_rms_z_n"),
    );
    // rank's other derived quantities, per replicate, so a limit on them is judged alike.
    let xy = |m: &[Option<f64>]| Some(m[x]?.max(m[y]?));
    let max = |m: &[Option<f64>]| Some(m[x]?.max(m[y]?).max(m[z]?));
    let force = |m: &[Option<f64>]| Some((m[fx]?.powi(2) + m[fy]?.powi(2) + m[fz]?.powi(2)).sqrt());
    let derived: [(&str, Vec<Option<f64>>); 3] = [
        (
            "deform_peak_xy_m",
            ok.iter().map(|r| xy(&r.metrics)).collect(),
        ),
        (
            "deform_peak_max_m",
            ok.iter().map(|r| max(&r.metrics)).collect(),
        ),
        (
            "force_rms_n",
            ok.iter().map(|r| force(&r.metrics)).collect(),
        ),
    ];
    for (name, values) in derived {
        let v: Vec<f64> = values.into_iter().flatten().collect();
        if !v.is_empty() && v.len() == ok.len() {
            means.push((name.to_string(), v.iter().sum::<f64>() / v.len() as f64));
        }
    }
    means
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
            Ok((_, modes)) => {
                let fz = modes.vertical_hz();
                match self.limits.fz_band_hz {
                    Some((lo, hi)) if !(lo..=hi).contains(&fz) => Screen::Rejected {
                        reason: format!("f_z = {fz:.3} Hz outside {lo}–{hi} Hz"),
                    },
                    _ => match self.modal_limit_broken(&modes) {
                        Some(reason) => Screen::Rejected { reason },
                        None => Screen::Feasible,
                    },
                }
            }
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
        let fresh = batch.iter().map(Vec::len).sum();
        let count = self.limit_count();
        if self.halted.is_none()
            && let Err(e) = self.run_search(&all, fresh)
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
