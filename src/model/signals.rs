//! Users' own measurements for `mountsweep analyze`: named columns of samples from a CSV file
//! (a header row of names) or a Parquet file, checked to be finite numbers.

use std::fs::File;
use std::path::{Path, PathBuf};

use polars::prelude::DataType;
use polars_io::SerReader;
use polars_io::parquet::read::ParquetReader;

/// Equally sampled series, one per named column.
#[derive(Debug, Clone, PartialEq)]
pub struct Signals {
    pub names: Vec<String>,
    pub columns: Vec<Vec<f64>>,
}

/// Why a signals file could not be used: bad input, reported with exit status 2.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SignalError {
    #[error("cannot read {path}: {source}")]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: {message}")]
    Format { path: PathBuf, message: String },
    #[error("{path}:{line}: column `{column}`: {message}")]
    Cell {
        path: PathBuf,
        line: u64,
        column: String,
        message: String,
    },
    #[error("{path}:{line}: {message}")]
    Line {
        path: PathBuf,
        line: u64,
        message: String,
    },
    #[error("{path}: row {row}: column `{column}`: {message}")]
    Value {
        path: PathBuf,
        row: usize,
        column: String,
        message: String,
    },
}

impl Signals {
    /// Reads `path` as Parquet when it ends in `.parquet`, else as CSV.
    pub fn read(path: &Path) -> Result<Self, SignalError> {
        let is_parquet = path.extension().and_then(|e| e.to_str()) == Some("parquet");
        if is_parquet {
            read_parquet(path)
        } else {
            read_csv(path)
        }
    }

    /// Number of samples in each column.
    pub fn len(&self) -> usize {
        self.columns.first().map_or(0, Vec::len)
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Moves the column called `name` to the end, where the output goes; `false` when there is
    /// no such column.
    pub fn move_to_end(&mut self, name: &str) -> bool {
        match self.names.iter().position(|n| n == name) {
            Some(i) => {
                let n = self.names.remove(i);
                let c = self.columns.remove(i);
                self.names.push(n);
                self.columns.push(c);
                true
            }
            None => false,
        }
    }
}

fn read_csv(path: &Path) -> Result<Signals, SignalError> {
    let file = File::open(path).map_err(|source| SignalError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    let format = |message: String| SignalError::Format {
        path: path.to_path_buf(),
        message,
    };
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_reader(file);
    let names: Vec<String> = reader
        .headers()
        .map_err(|e| format(e.to_string()))?
        .iter()
        .map(str::to_string)
        .collect();
    if names.iter().all(String::is_empty) {
        return Err(format("no header row of column names".into()));
    }
    let mut columns = vec![Vec::new(); names.len()];
    for record in reader.records() {
        let record = record.map_err(|e| {
            // The column of a cell that is not UTF-8, by its name.
            let column = match e.kind() {
                csv::ErrorKind::Utf8 { err, .. } => names.get(err.field()).cloned(),
                _ => None,
            };
            match (e.position(), column) {
                (Some(p), Some(column)) => SignalError::Cell {
                    path: path.to_path_buf(),
                    line: p.line(),
                    column,
                    message: "the cell is not UTF-8 text".into(),
                },
                (Some(p), None) => SignalError::Line {
                    path: path.to_path_buf(),
                    line: p.line(),
                    message: e.to_string(),
                },
                (None, _) => format(e.to_string()),
            }
        })?;
        let line = record.position().map_or(0, |p| p.line());
        for (c, cell) in record.iter().enumerate() {
            let cell_error = |message: String| SignalError::Cell {
                path: path.to_path_buf(),
                line,
                column: names[c].clone(),
                message,
            };
            let x: f64 = cell
                .parse()
                .map_err(|_| cell_error(format!("`{cell}` is not a number")))?;
            if !x.is_finite() {
                return Err(cell_error(format!("`{cell}` is not a finite number")));
            }
            columns[c].push(x);
        }
    }
    Ok(Signals { names, columns })
}

fn read_parquet(path: &Path) -> Result<Signals, SignalError> {
    let format = |message: String| SignalError::Format {
        path: path.to_path_buf(),
        message,
    };
    let file = File::open(path).map_err(|source| SignalError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    let df = crate::decode::guarded(|| ParquetReader::new(file).finish())
        .ok_or_else(|| format("the file could not be decoded (damaged?)".into()))?
        .map_err(|e| format(format!("not a readable Parquet file: {e}")))?;
    let mut names = Vec::new();
    let mut columns = Vec::new();
    for col in df.columns() {
        let name = col.name().to_string();
        if !col.dtype().is_primitive_numeric() {
            return Err(format(format!(
                "column `{name}` holds {}, not numbers",
                col.dtype()
            )));
        }
        let cast = col
            .cast(&DataType::Float64)
            .map_err(|e| format(e.to_string()))?;
        let values = cast.f64().map_err(|e| format(e.to_string()))?;
        let mut out = Vec::with_capacity(values.len());
        for (row, v) in values.iter().enumerate() {
            let value_error = |message: &str| SignalError::Value {
                path: path.to_path_buf(),
                row: row + 1,
                column: name.clone(),
                message: message.to_string(),
            };
            match v {
                None => return Err(value_error("missing value")),
                Some(x) if !x.is_finite() => {
                    return Err(value_error(&format!("{x} is not a finite number")));
                }
                Some(x) => out.push(x),
            }
        }
        names.push(name);
        columns.push(out);
    }
    Ok(Signals { names, columns })
}
