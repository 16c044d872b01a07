//! A job's time-series trace ([`Trace`], the observer keeping every K-th sample) and writing it
//! as a Parquet table (`simulate --trace`).
//!
//! [`stream_to`] opens the table before the run; the run's trace then writes a row group of
//! [`ROW_GROUP`] rows whenever it has one, and [`write_trace`] writes the rest and the footer,
//! so a trace of any length takes a bounded memory. The table is written under a temporary
//! name and renamed into place, so a reader never sees half of one.

use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use polars::prelude::{Column, DataFrame, DataType, PolarsError, Schema};
use polars_io::parquet::write::{BatchedWriter, ParquetWriter};

use crate::simd::Real;
use crate::step::Sample;

/// Rows per row group of a streamed trace (17 columns of f64: 8.5 MiB).
pub const ROW_GROUP: usize = 65_536;

/// The columns of a trace, in order: time, q, q₀, F_in, M, P and the engine speed.
pub const TRACE_COLUMNS: [&str; 17] = [
    "t_s",
    "x_m",
    "y_m",
    "z_m",
    "roll_rad",
    "pitch_rad",
    "yaw_rad",
    "x0_m",
    "y0_m",
    "z0_m",
    "roll0_rad",
    "pitch0_rad",
    "yaw0_rad",
    "f_in_n",
    "torque_nm",
    "flux_w",
    "rpm",
];

/// The engine's speed over a run, n(t) = n₀ + a t (rpm, rpm/s; a = 0 at a constant speed),
/// for the trace's `rpm` column: the crank speed the engine's force and the firing torque
/// are evaluated at.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EngineSpeed {
    pub start_rpm: f64,
    pub rpm_per_s: f64,
}

impl EngineSpeed {
    /// From a crank speed ω₀ (rad/s) and its acceleration (rad/s²).
    pub fn of_crank(crank_rad_s: f64, accel_rad_s2: f64) -> Self {
        let to_rpm = 60.0 / (2.0 * std::f64::consts::PI);
        Self {
            start_rpm: crank_rad_s * to_rpm,
            rpm_per_s: accel_rad_s2 * to_rpm,
        }
    }

    /// n(t) (rpm) at `t_s` (s).
    pub fn at(&self, t_s: f64) -> f64 {
        self.rpm_per_s.mul_add(t_s, self.start_rpm)
    }
}

/// Every `every`-th sample of the time series, column by column, for plotting elsewhere.
///
/// Given a stream ([`stream_to`]), the trace writes a row group
/// there every [`ROW_GROUP`] rows and keeps only the rows since: its memory is
/// bounded whatever the run's length. Otherwise it keeps every row in `columns`.
#[derive(Debug, Clone)]
pub struct Trace {
    every: u64,
    /// The rows not yet written (all of them without a stream).
    pub columns: Vec<Vec<f64>>,
    pub(crate) stream: Option<Stream>,
    /// The engine's speed, None when the model has no engine nor firing torque (the column
    /// is then NaN).
    speed: Option<EngineSpeed>,
}

impl Trace {
    /// Keeps samples n = 0, every, 2·every, …; `steps` is the number of steps expected; the rows
    /// go to `stream` as they come, when one is given; `speed` fills the `rpm` column.
    pub fn new(every: u64, steps: u64, stream: Option<Stream>, speed: Option<EngineSpeed>) -> Self {
        let rows = steps.div_ceil(every.max(1)) as usize;
        let capacity = if stream.is_some() {
            rows.min(ROW_GROUP)
        } else {
            // Grown as rows come rather than reserved up front, so that a run too long for
            // memory fails where it is, not at the start.
            rows.min(1 << 20)
        };
        Self {
            every: every.max(1),
            columns: (0..TRACE_COLUMNS.len())
                .map(|_| Vec::with_capacity(capacity))
                .collect(),
            stream,
            speed,
        }
    }
}

impl Trace {
    /// Takes lane `lane`'s sample when its step is one to keep.
    #[inline(always)]
    pub fn observe_lane<V: Real>(&mut self, s: &Sample<'_, V>, lane: usize) {
        if !s.n.is_multiple_of(self.every) {
            return;
        }
        let at = |x: &V| x.lane(lane);
        let row = [s.t_s]
            .into_iter()
            .chain(s.q.iter().map(at))
            .chain(s.frame.q0.iter().map(at))
            .chain([
                s.loads.f_in_n.lane(lane),
                s.loads.torque_nm.lane(lane),
                s.rates.power_w.lane(lane),
                self.speed.map_or(f64::NAN, |n| n.at(s.t_s)),
            ]);
        for (col, v) in self.columns.iter_mut().zip(row) {
            col.push(v);
        }
        if let Some(stream) = &self.stream
            && self.columns[0].len() >= ROW_GROUP
        {
            stream.write(&mut self.columns);
        }
    }
}

/// Why a trace could not be written (an I/O failure, not bad input).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TraceError {
    #[error("cannot write trace {path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("cannot write trace {path}: {message}")]
    Parquet { path: PathBuf, message: String },
}

/// An open trace table: the writer, its temporary file, and the first error met.
struct Sink {
    path: PathBuf,
    tmp: PathBuf,
    writer: Option<BatchedWriter<File>>,
    error: Option<TraceError>,
}

/// A trace table being written, shared by [`stream_to`]'s caller and the run's [`Trace`].
#[derive(Clone)]
pub struct Stream(Arc<Mutex<Sink>>);

impl std::fmt::Debug for Stream {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let sink = self.0.lock().unwrap_or_else(|e| e.into_inner());
        write!(f, "Stream({})", sink.path.display())
    }
}

fn parquet_error(path: &Path) -> impl Fn(PolarsError) -> TraceError + '_ {
    move |e| TraceError::Parquet {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

fn frame(columns: &[Vec<f64>]) -> Result<DataFrame, PolarsError> {
    let height = columns.first().map_or(0, Vec::len);
    let columns = TRACE_COLUMNS
        .iter()
        .zip(columns)
        .map(|(name, values)| Column::new((*name).into(), values.as_slice()))
        .collect();
    DataFrame::new(height, columns)
}

/// Opens `path` (under a temporary name) for a job's trace: given to
/// [`crate::job::simulate_traced`], its rows go there in row groups as the job runs, and
/// [`write_trace`] completes the table.
pub fn stream_to(path: &Path) -> Result<Stream, TraceError> {
    let tmp = temporary_name(path);
    let file = crate::fsutil::create_temporary(&tmp).map_err(|source| TraceError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let schema: Schema = TRACE_COLUMNS
        .iter()
        .map(|n| ((*n).into(), DataType::Float64))
        .collect();
    let writer = match ParquetWriter::new(file).batched(&schema) {
        Ok(w) => w,
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            return Err(parquet_error(path)(e));
        }
    };
    let stream = Stream(Arc::new(Mutex::new(Sink {
        path: path.to_path_buf(),
        tmp,
        writer: Some(writer),
        error: None,
    })));
    Ok(stream)
}

impl Stream {
    /// Writes `columns` as one row group and empties them; after an error, only empties them
    /// (the error is reported by [`write_trace`]).
    pub(crate) fn write(&self, columns: &mut [Vec<f64>]) {
        let mut sink = self.0.lock().unwrap_or_else(|e| e.into_inner());
        if sink.error.is_none() {
            let written = frame(columns).and_then(|df| match sink.writer.as_mut() {
                Some(w) => w.write_batch(&df),
                None => Ok(()),
            });
            if let Err(e) = written {
                let error = parquet_error(&sink.path)(e);
                sink.error = Some(error);
            }
        }
        for c in columns {
            c.clear();
        }
    }

    /// Writes the footer and renames the table into place; on an error removes it.
    fn finish(&self) -> Result<(), TraceError> {
        let mut sink = self.0.lock().unwrap_or_else(|e| e.into_inner());
        let writer = sink.writer.take();
        let result = match (sink.error.take(), writer) {
            (Some(e), _) => Err(e),
            (None, Some(w)) => w.finish().map(|_| ()).map_err(parquet_error(&sink.path)),
            (None, None) => Ok(()),
        }
        .and_then(|()| {
            std::fs::rename(&sink.tmp, &sink.path).map_err(|source| TraceError::Io {
                path: sink.path.clone(),
                source,
            })
        });
        if result.is_err() {
            let _ = std::fs::remove_file(&sink.tmp);
        }
        result
    }

    /// Gives up the table: removes the temporary file (a run that wrote no trace).
    pub fn abandon(&self) {
        let mut sink = self.0.lock().unwrap_or_else(|e| e.into_inner());
        sink.writer = None;
        let _ = std::fs::remove_file(&sink.tmp);
    }
}

/// Writes `trace` to `path` through a temporary file renamed into place, so a reader never
/// sees half a table. A streamed trace gets its last rows and its footer.
pub fn write_trace(path: &Path, trace: &Trace) -> Result<(), TraceError> {
    if let Some(stream) = &trace.stream {
        let mut rest = trace.columns.clone();
        if rest.first().is_some_and(|c| !c.is_empty()) {
            stream.write(&mut rest);
        }
        return stream.finish();
    }
    let parquet = parquet_error(path);
    let io = |source| TraceError::Io {
        path: path.to_path_buf(),
        source,
    };
    let mut df = frame(&trace.columns).map_err(&parquet)?;
    let tmp = temporary_name(path);
    let file = crate::fsutil::create_temporary(&tmp).map_err(io)?;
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
