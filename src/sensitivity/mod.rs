//! Which factors drive a metric: the sensitivity indices of a sampled sweep's results
//! (docs/guide/sensitivity.md). Each design's Y is the mean of its replicates (the sample
//! average over the common seeds); Saltelli designs give Sobol' first, total (and second) order
//! indices with SALib's estimators ([`crate::explore::sobol`]), Morris designs the
//! elementary-effect statistics ([`crate::explore::morris`]). The noise share says how much of
//! the single replicates' variance is the seed's rather than the design's.

use std::collections::BTreeMap;

use serde::Serialize;

use crate::explore::morris::{self, MorrisIndices};
use crate::explore::sample::{Method, Sampler};
use crate::explore::sobol::{self, Convergence, SobolIndices};
use crate::explore::stats::Bootstrap;
use crate::sweep::{Factor, JobRow, Plan, result_column};

/// How to analyse.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// Result columns to analyse (default: `heat_j`).
    pub metrics: Vec<String>,
    /// Analyse ln Y (heat spans decades).
    pub log: bool,
    pub bootstrap: Bootstrap,
    /// Drop every base point (trajectory) that touches a failed design instead of refusing.
    pub drop_failed: bool,
}

/// The indices of one metric.
#[derive(Debug, Clone, PartialEq)]
pub enum Indices {
    Sobol {
        indices: Box<SobolIndices>,
        /// The first half of the base points against all.
        convergence: Option<Convergence>,
    },
    Morris(MorrisIndices),
}

/// One metric's analysis.
#[derive(Debug, Clone, PartialEq)]
pub struct MetricReport {
    pub metric: String,
    pub indices: Indices,
    /// Mean within-design variance of single replicates over their total variance.
    pub noise_share: Option<f64>,
    /// Base points (Saltelli) or trajectories (Morris) used, and dropped for failures.
    pub used: usize,
    pub dropped: usize,
}

/// The analysis of a table.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    /// `saltelli` or `morris`.
    pub method: &'static str,
    /// The factors' names, in the design's column order.
    pub factors: Vec<String>,
    pub replicates: u32,
    pub metrics: Vec<MetricReport>,
}

/// Why a table cannot be analysed (bad input, exit status 2).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SensitivityError {
    #[error(
        "{sweep} has no [design]: sensitivity needs a sampled sweep (method = \"saltelli\" or \"morris\")"
    )]
    NotSampled { sweep: String },
    #[error(
        "{sweep}: its design is sampled with method {method}, which has no sensitivity \
         estimator; sample with method = \"saltelli\" (Sobol' indices) or \"morris\" \
         (elementary effects)"
    )]
    NoEstimator { sweep: String, method: &'static str },
    #[error("--metric {0}: not a result column; did you mean `{1}`? The result columns are {2}")]
    UnknownMetric(String, &'static str, String),
    #[error(
        "{metric}: every one of the {blocks} {unit} touches a failed design, so --on-failure \
         drop leaves nothing to analyse; narrow the factor ranges to the region that runs \
         (the table's `status` column says which designs failed)"
    )]
    NothingLeft {
        metric: String,
        blocks: u64,
        unit: &'static str,
    },
    #[error(
        "the table lacks {missing} of the plan's {rows} designs (first: sample_index {first}); \
         finish the sweep with `mountsweep run` first"
    )]
    Incomplete { missing: u64, rows: u64, first: u64 },
    #[error(
        "{count} designs have a failed replicate or no {metric} (sample_index {which}); rerun \
         them, or pass --on-failure drop to leave out every base point that touches one (the \
         indices are then conditional on the region that runs)"
    )]
    Failed {
        metric: String,
        count: usize,
        which: String,
    },
    #[error("--log: {metric} of sample_index {index} is {value}, not > 0")]
    NotPositive {
        metric: String,
        index: u64,
        value: f64,
    },
    #[error("{metric}: {message}")]
    Estimator { metric: String, message: String },
    /// A row whose job, design or place is not the plan's (bad input).
    #[error(
        "the row of job {job_key} {why}: the table's indices disagree with the plan, so \
         its rows cannot be matched to the design matrix; run the sweep again into a new table"
    )]
    Misplaced { job_key: String, why: String },
}

/// Analyses `rows`, the results of `plan` (the caller checks that the table is the plan's).
pub fn analyze(
    plan: &Plan,
    rows: &[JobRow],
    options: &Options,
) -> Result<Report, SensitivityError> {
    let (sampler, factors, method) = estimator_of(plan)?;
    check_places(plan, rows)?;
    let metrics = options
        .metrics
        .iter()
        .map(|metric| analyze_metric(plan, sampler, factors.len(), rows, metric, options))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Report {
        method,
        factors: factors.iter().map(|f| f.name()).collect(),
        replicates: plan.replicates(),
        metrics,
    })
}

/// Refuses a row whose job is not the plan's, or whose `design_id`, `replicate` or design
/// place (`sample_index`, else `plan_index`) is not where the plan puts its job: the analysis
/// reads a design's place from the row, and a wrong one gives other indices.
fn check_places(plan: &Plan, rows: &[JobRow]) -> Result<(), SensitivityError> {
    let reps = plan.replicates() as u64;
    // Each job key's places (a Morris design can stand at several).
    let mut places: std::collections::HashMap<String, (String, u32, Vec<u64>)> = Default::default();
    for i in 0..plan.jobs() {
        let spec = plan.job(i);
        let entry = places
            .entry(spec.job_key)
            .or_insert_with(|| (spec.design_id, spec.replicate, Vec::new()));
        entry.2.push(spec.sample_index.unwrap_or(spec.design));
    }
    for row in rows {
        let misplaced = |why: String| SensitivityError::Misplaced {
            job_key: row.job_key.clone(),
            why,
        };
        let Some((design_id, replicate, designs)) = places.get(&row.job_key) else {
            return Err(misplaced("is not a job of the plan".into()));
        };
        if row.design_id != *design_id || row.replicate != *replicate {
            return Err(misplaced(format!(
                "says design {} replicate {}, where the plan's job is design {design_id} \
                 replicate {replicate}",
                row.design_id, row.replicate
            )));
        }
        let place = row.sample_index.unwrap_or(row.plan_index / reps);
        let plan_index_agrees = row.plan_index % reps == u64::from(row.replicate)
            && row.sample_index.is_none_or(|d| row.plan_index / reps == d);
        if !designs.contains(&place) || !plan_index_agrees {
            return Err(misplaced(format!(
                "stands at sample_index {place} (plan_index {}), where the plan puts its \
                 design at sample_index {}",
                row.plan_index,
                designs
                    .iter()
                    .map(u64::to_string)
                    .collect::<Vec<_>>()
                    .join(", ")
            )));
        }
    }
    Ok(())
}

/// The plan's sampler and factors, and the name of the estimator its method has.
fn estimator_of(plan: &Plan) -> Result<(&Sampler, &[Factor], &'static str), SensitivityError> {
    let sweep = plan.file.path.display().to_string();
    let Some((sampler, factors)) = plan.sampled() else {
        return Err(SensitivityError::NotSampled { sweep });
    };
    let method = match sampler.method() {
        Method::Saltelli { .. } => "saltelli",
        Method::Morris { .. } => "morris",
        Method::Sobol => "sobol",
        Method::Lhs { .. } => "lhs",
        Method::Random => "random",
    };
    if !matches!(method, "saltelli" | "morris") {
        return Err(SensitivityError::NoEstimator { sweep, method });
    }
    Ok((sampler, factors, method))
}

/// One metric's indices over the base points (trajectories) whose every design finished.
fn analyze_metric(
    plan: &Plan,
    sampler: &Sampler,
    dims: usize,
    rows: &[JobRow],
    metric: &str,
    options: &Options,
) -> Result<MetricReport, SensitivityError> {
    let m = column_index(metric)?;
    let complete = replicate_values(rows, m, sampler.rows(), plan.replicates() as u64)?;
    let (kept, blocks) = kept_blocks(sampler, &complete, metric, options.drop_failed)?;
    let per_block = sampler.rows_per_base_point();
    let kept_designs: Vec<u64> = kept
        .iter()
        .flat_map(|&b| b * per_block..(b + 1) * per_block)
        .collect();
    let y = responses(&complete, &kept_designs, metric, options.log)?;
    let estimator = |message: String| SensitivityError::Estimator {
        metric: metric.to_string(),
        message,
    };
    let indices = match sampler.method() {
        Method::Saltelli { second_order } => {
            let mut indices = sobol::analyze(&y, dims, second_order, &options.bootstrap)
                .map_err(|e| estimator(e.to_string()))?;
            let degenerate = sobol::is_degenerate(&y, dims, second_order)
                .map_err(|e| estimator(e.to_string()))?;
            mark_undefined(&mut indices, degenerate, kept.len());
            // Indices that are 0/0 converge to nothing.
            let convergence = (kept.len() >= 4 && !degenerate)
                .then(|| sobol::convergence(&y, dims, second_order).ok())
                .flatten();
            Indices::Sobol {
                indices: Box::new(indices),
                convergence,
            }
        }
        Method::Morris { levels, .. } => {
            let x: Vec<Vec<f64>> = kept_designs.iter().map(|&d| sampler.row(d)).collect();
            let mut indices = morris::analyze(&x, &y, levels, &options.bootstrap)
                .map_err(|e| estimator(e.to_string()))?;
            // One trajectory: σ is 0/0, and every resample is that trajectory.
            if kept.len() < 2 {
                for v in [&mut indices.sigma, &mut indices.mu_star_conf] {
                    v.iter_mut().for_each(|x| *x = f64::NAN);
                }
                let nan = [f64::NAN; 2];
                indices.mu_star_interval.iter_mut().for_each(|x| *x = nan);
            }
            Indices::Morris(indices)
        }
        _ => unreachable!("checked by estimator_of"),
    };
    let replicate_values: Vec<Vec<f64>> = kept_designs
        .iter()
        .map(|&d| complete[d as usize].clone().expect("complete"))
        .collect();
    Ok(MetricReport {
        metric: metric.to_string(),
        indices,
        noise_share: sobol::noise_share(&replicate_values),
        used: kept.len(),
        dropped: (blocks as usize) - kept.len(),
    })
}

/// Makes the Sobol' indices that are not defined NaN (null in `--json`, "undefined" in the
/// text): every index and interval when the metric does not vary over the designs
/// (`degenerate`: S1 and ST are 0/0, where SALib's estimators give 0), and the intervals when
/// there is one base point (`base_points`), whose resamples are all the same point.
fn mark_undefined(ix: &mut SobolIndices, degenerate: bool, base_points: usize) {
    let nan = |v: &mut Vec<f64>| v.iter_mut().for_each(|x| *x = f64::NAN);
    let nan_pairs = |v: &mut Vec<[f64; 2]>| v.iter_mut().for_each(|x| *x = [f64::NAN; 2]);
    let nan_matrix = |m: &mut Option<Vec<Vec<f64>>>| {
        for row in m.iter_mut().flatten() {
            nan(row);
        }
    };
    if degenerate {
        nan(&mut ix.s1);
        nan(&mut ix.st);
        nan_matrix(&mut ix.s2);
    }
    if degenerate || base_points < 2 {
        nan(&mut ix.s1_conf);
        nan(&mut ix.st_conf);
        nan_pairs(&mut ix.s1_interval);
        nan_pairs(&mut ix.st_interval);
        nan_matrix(&mut ix.s2_conf);
        for row in ix.s2_interval.iter_mut().flatten() {
            nan_pairs(row);
        }
    }
}

/// The position of result column `metric` among the row's metrics, or the nearest name.
fn column_index(metric: &str) -> Result<usize, SensitivityError> {
    let Some(column) = result_column(metric) else {
        let names: Vec<&'static str> = crate::sweep::COLUMNS.iter().map(|c| c.name).collect();
        let near = names
            .iter()
            .copied()
            .max_by(|a, b| {
                strsim::jaro_winkler(metric, a).total_cmp(&strsim::jaro_winkler(metric, b))
            })
            .expect("result columns");
        return Err(SensitivityError::UnknownMetric(
            metric.to_string(),
            near,
            names.join(", "),
        ));
    };
    Ok(crate::sweep::COLUMNS
        .iter()
        .position(|c| c.name == column.name)
        .expect("a listed column"))
}

/// Per design (of `designs`), its `reps` replicates' values of metric `m` when every one
/// finished with a finite value, else `None`; an error when a design has no row at all.
fn replicate_values(
    rows: &[JobRow],
    m: usize,
    designs: u64,
    reps: u64,
) -> Result<Vec<Option<Vec<f64>>>, SensitivityError> {
    // Per design, each replicate's value (None: failed or missing).
    let mut values: Vec<Vec<Option<f64>>> = vec![vec![None; reps as usize]; designs as usize];
    let mut present = vec![false; designs as usize];
    for row in rows {
        let d = row.sample_index.unwrap_or(row.plan_index / reps);
        if d >= designs || row.replicate as u64 >= reps {
            continue;
        }
        present[d as usize] = true;
        if !row.failed() {
            values[d as usize][row.replicate as usize] = row.metrics[m].filter(|x| x.is_finite());
        }
    }
    if let Some(first) = present.iter().position(|p| !p) {
        return Err(SensitivityError::Incomplete {
            missing: present.iter().filter(|p| !**p).count() as u64,
            rows: designs,
            first: first as u64,
        });
    }
    Ok(values
        .iter()
        .map(|v| v.iter().copied().collect::<Option<Vec<f64>>>())
        .collect())
}

/// The base points (trajectories) whose every design is complete, and how many there are in
/// all; refused when a design failed and `drop_failed` is off, or when none is left.
fn kept_blocks(
    sampler: &Sampler,
    complete: &[Option<Vec<f64>>],
    metric: &str,
    drop_failed: bool,
) -> Result<(Vec<u64>, u64), SensitivityError> {
    let designs = sampler.rows();
    let failed: Vec<u64> = (0..designs)
        .filter(|&d| complete[d as usize].is_none())
        .collect();
    if !failed.is_empty() && !drop_failed {
        let mut which: Vec<String> = failed.iter().take(10).map(u64::to_string).collect();
        if failed.len() > 10 {
            which.push("…".into());
        }
        return Err(SensitivityError::Failed {
            metric: metric.to_string(),
            count: failed.len(),
            which: which.join(", "),
        });
    }
    let per_block = sampler.rows_per_base_point();
    let blocks = designs / per_block;
    let kept: Vec<u64> = (0..blocks)
        .filter(|&b| (b * per_block..(b + 1) * per_block).all(|d| complete[d as usize].is_some()))
        .collect();
    if kept.is_empty() {
        return Err(SensitivityError::NothingLeft {
            metric: metric.to_string(),
            blocks,
            unit: match sampler.method() {
                Method::Morris { .. } => "trajectories",
                _ => "base points",
            },
        });
    }
    Ok((kept, blocks))
}

/// Each kept design's Y: the mean of its replicates, or its logarithm under `log` (refused
/// for a mean that is not positive).
fn responses(
    complete: &[Option<Vec<f64>>],
    kept_designs: &[u64],
    metric: &str,
    log: bool,
) -> Result<Vec<f64>, SensitivityError> {
    let mut y = Vec::with_capacity(kept_designs.len());
    for &d in kept_designs {
        let reps = complete[d as usize]
            .as_ref()
            .expect("kept designs are complete");
        let mean = reps.iter().sum::<f64>() / reps.len() as f64;
        if log {
            if mean <= 0.0 {
                return Err(SensitivityError::NotPositive {
                    metric: metric.to_string(),
                    index: d,
                    value: mean,
                });
            }
            y.push(mean.ln());
        } else {
            y.push(mean);
        }
    }
    Ok(y)
}

impl Report {
    /// The analysis as `mountsweep sensitivity --json` prints it: one object, keys in
    /// alphabetical order at every level, the metrics by name.
    pub fn json(&self) -> impl Serialize + '_ {
        let mut metrics = BTreeMap::new();
        for m in &self.metrics {
            metrics.insert(m.metric.as_str(), MetricJson::of(m));
        }
        ReportJson {
            factors: &self.factors,
            method: self.method,
            metrics,
            replicates: self.replicates,
        }
    }
}

// The JSON objects' fields are declared in alphabetical order (capitals first): the order
// `--json` has always printed its keys in.

#[derive(Serialize)]
struct ReportJson<'a> {
    factors: &'a [String],
    method: &'static str,
    metrics: BTreeMap<&'a str, MetricJson<'a>>,
    replicates: u32,
}

#[derive(Serialize)]
#[serde(untagged)]
enum MetricJson<'a> {
    Sobol(SobolJson<'a>),
    Morris(MorrisJson<'a>),
}

impl<'a> MetricJson<'a> {
    fn of(m: &'a MetricReport) -> Self {
        match &m.indices {
            Indices::Sobol {
                indices: i,
                convergence,
            } => MetricJson::Sobol(SobolJson {
                s1: &i.s1,
                s1_conf: &i.s1_conf,
                s1_interval: &i.s1_interval,
                s2: i.s2.as_deref(),
                s2_conf: i.s2_conf.as_deref(),
                st: &i.st,
                st_conf: &i.st_conf,
                st_interval: &i.st_interval,
                base_points: m.used,
                convergence: convergence.as_ref().map(|c| ConvergenceJson {
                    s1_half: &c.half.s1,
                    st_half: &c.half.st,
                    half_base_points: c.half_base_points,
                    max_change: c.max_change(),
                }),
                dropped: m.dropped,
                noise_share: m.noise_share,
            }),
            Indices::Morris(i) => MetricJson::Morris(MorrisJson {
                dropped: m.dropped,
                mu: &i.mu,
                mu_star: &i.mu_star,
                mu_star_conf: &i.mu_star_conf,
                mu_star_interval: &i.mu_star_interval,
                noise_share: m.noise_share,
                sigma: &i.sigma,
                trajectories: m.used,
            }),
        }
    }
}

#[derive(Serialize)]
struct SobolJson<'a> {
    #[serde(rename = "S1")]
    s1: &'a [f64],
    #[serde(rename = "S1_conf")]
    s1_conf: &'a [f64],
    #[serde(rename = "S1_interval")]
    s1_interval: &'a [[f64; 2]],
    #[serde(rename = "S2")]
    s2: Option<&'a [Vec<f64>]>,
    #[serde(rename = "S2_conf")]
    s2_conf: Option<&'a [Vec<f64>]>,
    #[serde(rename = "ST")]
    st: &'a [f64],
    #[serde(rename = "ST_conf")]
    st_conf: &'a [f64],
    #[serde(rename = "ST_interval")]
    st_interval: &'a [[f64; 2]],
    base_points: usize,
    convergence: Option<ConvergenceJson<'a>>,
    dropped: usize,
    noise_share: Option<f64>,
}

#[derive(Serialize)]
struct ConvergenceJson<'a> {
    #[serde(rename = "S1_half")]
    s1_half: &'a [f64],
    #[serde(rename = "ST_half")]
    st_half: &'a [f64],
    half_base_points: usize,
    max_change: f64,
}

#[derive(Serialize)]
struct MorrisJson<'a> {
    dropped: usize,
    mu: &'a [f64],
    mu_star: &'a [f64],
    mu_star_conf: &'a [f64],
    mu_star_interval: &'a [[f64; 2]],
    noise_share: Option<f64>,
    sigma: &'a [f64],
    trajectories: usize,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::explore::sobol::Estimates;

    fn json(r: &Report) -> String {
        serde_json::to_string(&r.json()).unwrap()
    }

    /// Sobol' indices print under SALib's names, capitals first, NaN (below the diagonal) as
    /// null, with the base points used rather than the estimator's count.
    #[test]
    fn a_saltelli_report_prints_salib_names_in_alphabetical_order() {
        let nan = f64::NAN;
        let r = Report {
            method: "saltelli",
            factors: vec!["a".into(), "b".into()],
            replicates: 2,
            metrics: vec![MetricReport {
                metric: "heat_j".into(),
                indices: Indices::Sobol {
                    indices: Box::new(SobolIndices {
                        s1: vec![0.5, 0.25],
                        s1_conf: vec![0.125, 0.0625],
                        s1_interval: vec![[0.375, 0.625], [0.1875, 0.3125]],
                        st: vec![0.75, 0.5],
                        st_conf: vec![0.25, 0.125],
                        st_interval: vec![[0.5, 1.0], [0.375, 0.625]],
                        s2: Some(vec![vec![nan, 0.125], vec![nan, nan]]),
                        s2_conf: Some(vec![vec![nan, 0.5], vec![nan, nan]]),
                        s2_interval: Some(vec![vec![[nan; 2], [0.0, 0.25]], vec![[nan; 2]; 2]]),
                        base_points: 99,
                    }),
                    convergence: Some(Convergence {
                        half_base_points: 4,
                        half: Estimates {
                            s1: vec![0.5, 0.0],
                            st: vec![0.5, 0.5],
                            s2: None,
                        },
                        full: Estimates {
                            s1: vec![0.5, 0.25],
                            st: vec![0.75, 0.5],
                            s2: None,
                        },
                    }),
                },
                noise_share: Some(0.5),
                used: 7,
                dropped: 1,
            }],
        };
        assert_eq!(
            json(&r),
            concat!(
                r#"{"factors":["a","b"],"method":"saltelli","metrics":{"heat_j":{"#,
                r#""S1":[0.5,0.25],"S1_conf":[0.125,0.0625],"#,
                r#""S1_interval":[[0.375,0.625],[0.1875,0.3125]],"#,
                r#""S2":[[null,0.125],[null,null]],"S2_conf":[[null,0.5],[null,null]],"#,
                r#""ST":[0.75,0.5],"ST_conf":[0.25,0.125],"#,
                r#""ST_interval":[[0.5,1.0],[0.375,0.625]],"base_points":7,"#,
                r#""convergence":{"S1_half":[0.5,0.0],"ST_half":[0.5,0.5],"#,
                r#""half_base_points":4,"max_change":0.25},"dropped":1,"noise_share":0.5}},"#,
                r#""replicates":2}"#
            )
        );
    }

    /// Morris statistics print under their own names; a missing noise share is null, and
    /// the metrics are keyed by name in alphabetical order.
    #[test]
    fn a_morris_report_prints_its_metrics_by_name() {
        let metric = |name: &str, mu: f64| MetricReport {
            metric: name.into(),
            indices: Indices::Morris(MorrisIndices {
                mu: vec![mu],
                mu_star: vec![0.5],
                sigma: vec![0.25],
                mu_star_conf: vec![0.125],
                mu_star_interval: vec![[0.375, 0.625]],
                trajectories: 99,
            }),
            noise_share: None,
            used: 6,
            dropped: 0,
        };
        let r = Report {
            method: "morris",
            factors: vec!["a".into()],
            replicates: 1,
            metrics: vec![metric("heat_j", -0.5), metric("f_z_hz", 2.0)],
        };
        let one = |mu: &str| {
            format!(
                concat!(
                    r#"{{"dropped":0,"mu":[{}],"mu_star":[0.5],"mu_star_conf":[0.125],"#,
                    r#""mu_star_interval":[[0.375,0.625]],"noise_share":null,"sigma":[0.25],"#,
                    r#""trajectories":6}}"#
                ),
                mu
            )
        };
        assert_eq!(
            json(&r),
            format!(
                concat!(
                    r#"{{"factors":["a"],"method":"morris","#,
                    r#""metrics":{{"f_z_hz":{},"heat_j":{}}},"replicates":1}}"#
                ),
                one("2.0"),
                one("-0.5")
            )
        );
    }
}
