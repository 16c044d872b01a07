//! `mountsweep show`: what a results table is, from its own metadata — the model and the sweep
//! file that made it, printed back so that the table can be understood and rerun without them.

use std::path::{Path, PathBuf};

use anyhow::anyhow;
use mountsweep::sweep::store::{self, ModelCheck, StoreError, TableMeta};
use mountsweep::sweep::{COLUMNS, IDENTITY, RowStatus, is_result};
use polars::prelude::DataFrame;
use serde_json::json;

use super::Failure;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// A results table (or a shard table or part) written by `run`, `merge` or `optimize`.
    #[arg(value_name = "TABLE.parquet")]
    table: PathBuf,
    /// Print only the resolved model (the base with the sweep's [set]) as a model file.
    #[arg(long, conflicts_with_all = ["sweep", "json"])]
    model: bool,
    /// Print only the sweep file, as it was when the table was written.
    #[arg(long, conflicts_with = "json")]
    sweep: bool,
    /// Print one JSON object on stdout: the metadata, both files and the row counts.
    #[arg(long)]
    json: bool,
}

pub fn run(args: Args) -> Result<(), Failure> {
    let path = &args.table;
    let bad = |e: anyhow::Error| Failure::BadInput(e);
    let frame = super::read_table(path)?;
    let meta = frame.meta.clone().ok_or_else(|| {
        bad(StoreError::NotOurs {
            path: path.to_path_buf(),
        }
        .into())
    })?;
    let older = |what: &str| bad(older_table(path, &meta, what));
    if args.model {
        let text = meta
            .model_toml
            .as_deref()
            .ok_or_else(|| older("their model"))?;
        match store::check_model(path, &meta).map_err(|e| bad(e.into()))? {
            ModelCheck::Verified => {}
            ModelCheck::SignalUnchecked { signal, why } => note!(
                "note: the model reads the measured signal {signal}, and {why}: the model \
                 printed is not checked against the table's fingerprint"
            ),
        }
        out!("{text}");
        return Ok(());
    }
    if args.sweep {
        let text = meta
            .sweep_toml
            .as_deref()
            .ok_or_else(|| older("their sweep file"))?;
        out!("{text}");
        return Ok(());
    }
    let contents = Contents::of(&frame.df, frame.hashed);
    if args.json {
        outln!("{}", json_of(path, &meta, &contents));
        Ok(())
    } else {
        print(path, &meta, &contents)
    }
}

/// Why a table written before tables kept `what` cannot show it, and how to add it.
fn older_table(path: &Path, meta: &TableMeta, what: &str) -> anyhow::Error {
    anyhow!(
        "{}: the table was written by mountsweep {} before tables kept {what}; its model \
         fingerprint is {} and its plan {}. Rerunning its sweep file onto it (`mountsweep \
         run SWEEP --out {}`) adds them without running any job again",
        path.display(),
        if meta.version.is_empty() {
            "(unknown)"
        } else {
            &meta.version
        },
        meta.model_fingerprint,
        meta.plan_hash,
        path.display()
    )
}

/// What a table's rows hold: its parameters, the result columns it lacks, and its rows by
/// status.
struct Contents {
    rows: usize,
    parameters: Vec<String>,
    absent: Vec<&'static str>,
    /// Rows ok, diverged and error.
    counts: [usize; 3],
    /// Whether the table carries a content hash (which matched, or it would not be read).
    hashed: bool,
}

impl Contents {
    fn of(df: &DataFrame, hashed: bool) -> Self {
        let names: Vec<String> = df
            .get_column_names()
            .iter()
            .map(|s| s.to_string())
            .collect();
        let parameters: Vec<String> = names
            .iter()
            .filter(|n| !IDENTITY.contains(&n.as_str()) && !is_result(n))
            .cloned()
            .collect();
        let absent: Vec<&str> = COLUMNS
            .iter()
            .map(|c| c.name)
            .filter(|c| !names.iter().any(|n| n == c))
            .collect();
        let mut counts = [0usize; 3];
        if let Ok(status) = df.column("status").and_then(|c| c.str().cloned()) {
            for s in status.iter().flatten() {
                match RowStatus::parse(s) {
                    Some(RowStatus::Ok) => counts[0] += 1,
                    Some(RowStatus::Diverged) => counts[1] += 1,
                    Some(RowStatus::Error) => counts[2] += 1,
                    None => {}
                }
            }
        }
        Self {
            rows: df.height(),
            parameters,
            absent,
            counts,
            hashed,
        }
    }
}

/// `show --json`: the metadata, both files and the row counts.
fn json_of(path: &Path, meta: &TableMeta, c: &Contents) -> serde_json::Value {
    json!({
        "path": path.display().to_string(),
        "rows": c.rows,
        "status": {"ok": c.counts[0], "diverged": c.counts[1], "error": c.counts[2]},
        "plan_hash": meta.plan_hash,
        "model_fingerprint": meta.model_fingerprint,
        "mountsweep_version": meta.version,
        "schema_version": meta.schema_version,
        "shard": meta.shard,
        "jobs": meta.jobs,
        "parameters": c.parameters,
        "absent_columns": c.absent,
        "content_hash_checked": c.hashed,
        "sweep_path": meta.sweep_path,
        "model_toml": meta.model_toml,
        "sweep_toml": meta.sweep_toml,
    })
}

/// `show`: the table's counts, provenance and parameters, and how to print its files.
fn print(path: &Path, meta: &TableMeta, c: &Contents) -> Result<(), Failure> {
    outln!(
        "{}: {} rows ({} ok, {} diverged, {} error) of a plan of {} jobs, shard {}",
        path.display(),
        c.rows,
        c.counts[0],
        c.counts[1],
        c.counts[2],
        meta.jobs,
        meta.shard
    );
    outln!(
        "written by mountsweep {}, schema {}; plan {}, model fingerprint {}",
        meta.version,
        meta.schema_version,
        meta.plan_hash,
        meta.model_fingerprint
    );
    outln!(
        "parameters: {}",
        if c.parameters.is_empty() {
            "none (one design)".to_string()
        } else {
            c.parameters.join(", ")
        }
    );
    if !c.absent.is_empty() {
        outln!(
            "columns of this version the table lacks (written before they existed): {}",
            c.absent.join(", ")
        );
    }
    match (&meta.sweep_path, &meta.model_toml) {
        (Some(sweep), Some(_)) => {
            outln!("made by the sweep file {sweep}; the table holds it and its resolved model:");
            outln!(
                "  mountsweep show {} --sweep   the sweep file as it was",
                path.display()
            );
            outln!(
                "  mountsweep show {} --model   the base model with the sweep's [set], as a model file",
                path.display()
            );
        }
        _ => outln!(
            "the table does not hold its model or sweep file (written before tables kept them)"
        ),
    }
    if c.hashed {
        outln!("its rows and metadata match the content hash it was written with");
    } else {
        outln!(
            "the table carries no content hash (written before tables had one): its rows \
             cannot be checked for damage"
        );
    }
    Ok(())
}
