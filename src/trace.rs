//! Writing a job's time-series trace as a Parquet table (`simulate --trace`).

use std::fs::File;
use std::path::{Path, PathBuf};

use polars::prelude::{Column, DataFrame};
use polars_io::parquet::write::ParquetWriter;

use crate::observe::{TRACE_COLUMNS, Trace};

/// Why a trace could not be written (an I/O failure, not bad input).
#[derive(Debug, thiserror::Error)]
pub enum TraceError {
    #[error("cannot write trace {path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("cannot write trace {path}: {message}")]
    Parquet { path: PathBuf, message: String },
}

/// Writes `trace` to `path` through a temporary file renamed into place, so a reader never
/// sees half a table.
pub fn write_trace(path: &Path, trace: &Trace) -> Result<(), TraceError> {
    let parquet = |e: polars::prelude::PolarsError| TraceError::Parquet {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let io = |source| TraceError::Io {
        path: path.to_path_buf(),
        source,
    };
    let height = trace.columns.first().map_or(0, Vec::len);
    let columns = TRACE_COLUMNS
        .iter()
        .zip(&trace.columns)
        .map(|(name, values)| Column::new((*name).into(), values.as_slice()))
        .collect();
    let mut df = DataFrame::new(height, columns).map_err(parquet)?;
    let tmp = temporary_name(path);
    let file = File::create(&tmp).map_err(io)?;
    let written = ParquetWriter::new(file).finish(&mut df);
    if let Err(e) = written {
        let _ = std::fs::remove_file(&tmp);
        return Err(parquet(e));
    }
    std::fs::rename(&tmp, path).map_err(io)
}

/// `dir/.name.tmp-PID`: beside the target, so the rename stays on one file system.
pub fn temporary_name(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}
