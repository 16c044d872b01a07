//! Merging shard tables and parts into one results table, with a coverage report.
//!
//! Inputs must come from one plan of one model (same plan hash and fingerprint). A job found
//! twice with the same values is kept once; found twice with different values it is a
//! conflict, refused. The output is sorted by plan index; merging again changes nothing.
//!
//! The output is locked as `run` locks it, so a merge never writes a table a run is writing. A
//! part (or a `*.parts/` folder) found in a folder that vanishes before it is read makes the
//! merge look at the folders again: its shard just consolidated it into its table, which the
//! next look finds, so a merge racing a finishing shard neither loses nor doubles its rows.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use super::row::JobRow;
use super::store::{self, Kind, StoreError, TableMeta};

/// What a merge found.
#[derive(Debug, Clone, PartialEq)]
pub struct Coverage {
    /// Jobs in the plan.
    pub jobs: u64,
    /// Jobs present, of which failed (diverged or error).
    pub done: u64,
    pub failed: u64,
    pub missing: u64,
    /// Shards (of `shards`) with at least one missing job.
    pub missing_shards: Vec<u64>,
    pub shards: u64,
    /// Rows dropped as exact duplicates of another.
    pub duplicates: usize,
    /// Files read.
    pub files: usize,
    /// How often the folders were listed again because a file found in them vanished before
    /// it was read (a shard consolidating its parts meanwhile).
    pub rescans: usize,
}

/// Why inputs could not be merged (bad input: exit status 2), or the output not written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MergeError {
    #[error("no results files found in {}", .0.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "))]
    Nothing(Vec<PathBuf>),
    #[error("{path} has no mountsweep metadata (plan hash, fingerprint): not a results part")]
    NoMeta { path: PathBuf },
    #[error("{a} and {b} come from different {what} ({x} and {y}); merge parts of one sweep only")]
    Mixed {
        a: PathBuf,
        b: PathBuf,
        what: &'static str,
        x: String,
        y: String,
    },
    #[error("job {key} has different results in {a} and {b}; refusing to choose one")]
    Conflict { key: String, a: PathBuf, b: PathBuf },
    /// Files kept vanishing while they were read: shards are still consolidating (retryable).
    #[error(
        "{path} vanished while it was read, and so did a file in each of {rescans} more looks at \
         the folders: shards are still finishing; run the merge again once they are done"
    )]
    Unsettled { path: PathBuf, rescans: usize },
    #[error(transparent)]
    Store(#[from] StoreError),
}

/// The results files named by `inputs`: files as they are; folders for their `*.parquet`
/// files and the parts of unfinished runs in their `*.parts/` subfolders.
pub fn collect_inputs(inputs: &[PathBuf]) -> Result<Vec<PathBuf>, MergeError> {
    let mut files = BTreeSet::new();
    let list = |dir: &Path| -> Result<Vec<PathBuf>, StoreError> {
        let entries = std::fs::read_dir(dir).map_err(|source| StoreError::Io {
            path: dir.to_path_buf(),
            source,
        })?;
        Ok(entries.flatten().map(|e| e.path()).collect())
    };
    let visible_parquet = |p: &Path| {
        p.is_file()
            && p.extension().is_some_and(|e| e == "parquet")
            && !p
                .file_name()
                .is_some_and(|n| n.to_string_lossy().starts_with('.'))
    };
    for input in inputs {
        if input.is_dir() {
            for p in list(input)? {
                if visible_parquet(&p) {
                    files.insert(p);
                } else if p.is_dir() && p.to_string_lossy().ends_with(".parts") {
                    // Gone before it is listed (NotFound), it is a vanished part: see `merge`.
                    files.extend(list(&p)?.into_iter().filter(|q| visible_parquet(q)));
                }
            }
        } else {
            // A missing file is reported by the read that follows, naming it.
            files.insert(input.clone());
        }
    }
    if files.is_empty() {
        return Err(MergeError::Nothing(inputs.to_vec()));
    }
    Ok(files.into_iter().collect())
}

/// How often a merge looks at its folders again when a part vanished while it read them.
const RESCANS: usize = 5;

/// Merges `inputs` into `out` and reports the coverage.
pub fn merge(inputs: &[PathBuf], out: &Path) -> Result<Coverage, MergeError> {
    let _lock = store::lock_output(out)?;
    if out.is_file() {
        // Another program's file is never overwritten.
        store::read_meta(out)?;
    }
    let mut rescans = 0;
    loop {
        let merged = collect_inputs(inputs).and_then(|files| merge_files(&files, out));
        match merged {
            // A file found in a folder, gone when read: a shard consolidated its parts.
            Err(MergeError::Store(StoreError::Io { path, source }))
                if source.kind() == std::io::ErrorKind::NotFound && !inputs.contains(&path) =>
            {
                if rescans == RESCANS {
                    return Err(MergeError::Unsettled { path, rescans });
                }
                rescans += 1;
            }
            other => return other.map(|c| Coverage { rescans, ..c }),
        }
    }
}

/// Each row of the merge by its place in the plan, with its file and the result columns that
/// file lacks: one design can stand at several places (Morris trajectories share grid
/// points), each with the same job.
type Rows = BTreeMap<(String, u64), (JobRow, PathBuf, Vec<usize>)>;

fn merge_files(files: &[PathBuf], out: &Path) -> Result<Coverage, MergeError> {
    let keys = store::param_columns(&files[0])?;
    let mut first: Option<(PathBuf, TableMeta)> = None;
    let mut rows: Rows = BTreeMap::new();
    let mut duplicates = 0;
    let mut shard_counts = BTreeSet::new();
    for path in files {
        let table = store::read_table(path, &keys).map_err(|e| match e {
            StoreError::NotOurs { path } => MergeError::NoMeta { path },
            other => MergeError::Store(other),
        })?;
        let meta = table.meta.clone();
        match &mut first {
            None => first = Some((path.clone(), meta.clone())),
            Some((a, m)) => same_plan(a, m, path, &meta)?,
        }
        if let Some((_, n)) = meta.shard.split_once('/')
            && let Ok(n) = n.parse::<u64>()
        {
            shard_counts.insert(n);
        }
        duplicates += add_rows(&mut rows, table, path)?;
    }
    let (_, meta) = first.expect("at least one file was read");
    let mut merged: Vec<JobRow> = rows.into_values().map(|(r, _, _)| r).collect();
    merged.sort_by_key(|r| r.plan_index);
    let present: BTreeSet<u64> = merged.iter().map(|r| r.plan_index).collect();
    let jobs = meta.jobs;
    let shards = if shard_counts.len() == 1 {
        *shard_counts.first().expect("one")
    } else {
        1
    };
    let missing_indices = (0..jobs).filter(|i| !present.contains(i));
    let missing_shards: BTreeSet<u64> = missing_indices.clone().map(|i| i % shards).collect();
    let missing = missing_indices.count() as u64;
    let out_meta = TableMeta {
        shard: if missing == 0 {
            "0/1".into()
        } else {
            "partial".into()
        },
        ..meta
    };
    store::write_table(out, &merged, &keys, &out_meta, Kind::Table)?;
    Ok(Coverage {
        jobs,
        done: merged.len() as u64,
        failed: merged.iter().filter(|r| r.failed()).count() as u64,
        missing,
        missing_shards: missing_shards.into_iter().collect(),
        shards,
        duplicates,
        files: files.len(),
        rescans: 0,
    })
}

/// Whether file `b` (its metadata `meta`) is of the model and plan of the first file `a`
/// (`m`): an error if not; `m` takes the provenance of `b` when it has none.
fn same_plan(a: &Path, m: &mut TableMeta, b: &Path, meta: &TableMeta) -> Result<(), MergeError> {
    let mixed = |what, x: &str, y: &str| MergeError::Mixed {
        a: a.to_path_buf(),
        b: b.to_path_buf(),
        what,
        x: x.to_string(),
        y: y.to_string(),
    };
    if m.model_fingerprint != meta.model_fingerprint {
        return Err(mixed(
            "models",
            &m.model_fingerprint,
            &meta.model_fingerprint,
        ));
    }
    if m.plan_hash != meta.plan_hash {
        return Err(mixed("plans", &m.plan_hash, &meta.plan_hash));
    }
    // The provenance of whichever file has it (tables of earlier versions lack it).
    if m.model_toml.is_none() {
        m.model_toml = meta.model_toml.clone();
        m.sweep_toml = meta.sweep_toml.clone();
        m.sweep_path = meta.sweep_path.clone();
    }
    Ok(())
}

/// Adds the rows of `table`, read from `path`, to `rows`; returns how many were there
/// already. A row met twice must be the same result (an error if not), and the copy with
/// more columns is kept.
fn add_rows(rows: &mut Rows, table: store::Table, path: &Path) -> Result<usize, MergeError> {
    let mut duplicates = table.duplicates;
    for row in table.rows {
        // The job at any place: a result differing from it is a conflict too.
        let places = (row.job_key.clone(), 0)..=(row.job_key.clone(), u64::MAX);
        if let Some((other, from, lacks)) = rows.range(places).next().map(|(_, v)| v) {
            let either: Vec<usize> = lacks.iter().chain(&table.absent).copied().collect();
            if !store::same_result(other, &row, &either) {
                return Err(MergeError::Conflict {
                    key: row.job_key.clone(),
                    a: from.clone(),
                    b: path.to_path_buf(),
                });
            }
        }
        let place = (row.job_key.clone(), row.plan_index);
        match rows.get_mut(&place) {
            Some((other, from, lacks)) => {
                let either: Vec<usize> = lacks.iter().chain(&table.absent).copied().collect();
                if !(store::same_result(other, &row, &either) && store::same_place(other, &row)) {
                    return Err(MergeError::Conflict {
                        key: row.job_key.clone(),
                        a: from.clone(),
                        b: path.to_path_buf(),
                    });
                }
                duplicates += 1;
                if table.absent.len() < lacks.len() {
                    *other = row;
                    *from = path.to_path_buf();
                    *lacks = table.absent.clone();
                }
            }
            None => {
                rows.insert(place, (row, path.to_path_buf(), table.absent.clone()));
            }
        }
    }
    Ok(duplicates)
}
