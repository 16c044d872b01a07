//! The results store: Parquet part files written as jobs finish, the consolidated table, and
//! reading both back for resume.
//!
//! Layout for an output `results/grid.parquet`: parts in `results/grid.parquet.parts/`, each
//! written to a temporary name and renamed, so a reader (or a crash) never sees half a file.
//! The consolidated table is written the same way; once it is in place the parts it holds are
//! removed. Every file carries the plan hash, the model fingerprint, the version and the shard
//! as key-value metadata, and its provenance: the resolved base model (base + `[set]`) as a
//! model file and the sweep file's text, so a table can be understood and rerun without the
//! files it came from. A Parquet file without the plan hash and fingerprint is not ours, and is
//! never read as empty, overwritten or removed; one without the provenance is ours of an
//! earlier version.
//!
//! One process at a time writes an output: [`lock_output`] takes an advisory lock on a
//! `.name.parquet.lock` file beside it (released by the OS when the process dies) holding the
//! process id. Rows an output holds that the run would not keep (another plan of the model,
//! another shard) are refused, never dropped.

use std::collections::HashMap;
use std::fs::File;
use std::io::{Read as _, Seek as _, Write};
use std::path::{Path, PathBuf};

use polars::prelude::{
    BooleanChunked, Column, CompatLevel, DataFrame, DataType, PolarsError, SchemaExt,
};
use polars_io::SerReader;
use polars_io::parquet::read::ParquetReader;
use polars_io::parquet::write::{
    KeyValueMetadata, ParquetCompression, ParquetWriter, StatisticsOptions, get_encodings,
};
use polars_parquet::write::{
    CompressionOptions, Encoding, FileWriter, KeyValue, Version, WriteOptions, ZstdLevel,
    row_group_iter, schema_to_metadata_key,
};

mod check;

pub use check::{HASH_KEY, ModelCheck, check_model, digest, same_place, same_result};

use super::plan::{Plan, SCHEMA_VERSION};
use super::row::{COLUMNS, IDENTITY, JobRow, RowStatus, is_result};
use crate::fsutil::{self, LockFileError};
use crate::job::trace::temporary_name;

/// The metadata every results file carries ([`TableMeta::of`] a plan; `Default` for the
/// provenance-less metadata of a hand-made table).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct TableMeta {
    pub plan_hash: String,
    pub model_fingerprint: String,
    pub version: String,
    /// `K/N`; `0/1` for an unsharded run.
    pub shard: String,
    /// Jobs in the whole plan (all shards), for merge's coverage report.
    pub jobs: u64,
    /// The schema version the file was written with (0 when it does not say).
    pub schema_version: u32,
    /// Provenance: the resolved base model (base + `[set]`) as a model file, the sweep file's
    /// text and its path as given. `None` in tables written before tables kept them.
    pub model_toml: Option<String>,
    pub sweep_toml: Option<String>,
    pub sweep_path: Option<String>,
}

/// The key-value metadata keys of a results file, in the order they are written.
pub const META_KEYS: [&str; 10] = [
    "plan_hash",
    "model_fingerprint",
    "mountsweep_version",
    "shard",
    "jobs",
    "schema_version",
    "result_columns",
    "model_toml",
    "sweep_toml",
    "sweep_path",
];

impl TableMeta {
    pub fn of(plan: &Plan, shard: &str) -> Self {
        Self {
            plan_hash: plan.plan_hash.clone(),
            model_fingerprint: plan.fingerprint.clone(),
            version: crate::VERSION.to_string(),
            shard: shard.to_string(),
            jobs: plan.jobs(),
            schema_version: SCHEMA_VERSION,
            model_toml: Some(plan.model_toml.clone()),
            sweep_toml: Some(plan.file.text.clone()),
            sweep_path: Some(plan.file.path.display().to_string()),
        }
    }

    fn pairs(&self) -> Vec<(String, String)> {
        let mut pairs = vec![
            ("plan_hash".into(), self.plan_hash.clone()),
            ("model_fingerprint".into(), self.model_fingerprint.clone()),
            ("mountsweep_version".into(), self.version.clone()),
            ("shard".into(), self.shard.clone()),
            ("jobs".into(), self.jobs.to_string()),
            // A table is written in this version's columns, whatever the file it was read from.
            ("schema_version".into(), SCHEMA_VERSION.to_string()),
            (
                check::COLUMNS_KEY.into(),
                COLUMNS.iter().map(|c| c.name).collect::<Vec<_>>().join(","),
            ),
        ];
        for (key, value) in [
            ("model_toml", &self.model_toml),
            ("sweep_toml", &self.sweep_toml),
            ("sweep_path", &self.sweep_path),
        ] {
            if let Some(v) = value {
                pairs.push((key.into(), v.clone()));
            }
        }
        pairs
    }
}

/// Why the store could not be read or written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StoreError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: {message}")]
    Parquet { path: PathBuf, message: String },
    /// A file that cannot be read as a results table: not Parquet, damaged, or a column of
    /// another type (bad input).
    #[error("{path}: {message}")]
    Unreadable { path: PathBuf, message: String },
    /// A file whose values or metadata are not those it was written with (bad input).
    #[error(
        "{path}: its rows or metadata differ from those it was written with (its content \
         hash does not match): the file is damaged, or was changed by another program; \
         nothing of it is used. Restore it, or delete it to run its jobs again"
    )]
    Corrupt { path: PathBuf },
    /// A file of the current schema without one of its columns (bad input).
    #[error(
        "{path}: column `{column}` is missing, which every table of schema {schema} has: the \
         file is damaged, or was changed by another program; nothing of it is used"
    )]
    MissingColumn {
        path: PathBuf,
        column: String,
        schema: u32,
    },
    /// A kept model that does not give the table's fingerprint (bad input).
    #[error(
        "{path}: the model the table keeps (model_toml) does not give its model fingerprint \
         {fingerprint}: the metadata is damaged or was changed by another program, so the \
         model is not printed"
    )]
    ModelMismatch { path: PathBuf, fingerprint: String },
    /// One job with two different results (bad input): which is right cannot be told.
    #[error("job {key} has different results in {a} and {b}; refusing to choose one")]
    Conflict { key: String, a: PathBuf, b: PathBuf },
    /// Results of another model are there: refusing to mix them in (bad input).
    #[error(
        "{path} holds results of another model (fingerprint {found}, this sweep's is {expected}); \
         pass --fresh to replace them, or --out to write elsewhere"
    )]
    Foreign {
        path: PathBuf,
        found: String,
        expected: String,
    },
    /// A Parquet file without mountsweep's metadata: another program's (bad input).
    #[error(
        "{path} has no mountsweep metadata (plan hash, model fingerprint): it is not a mountsweep \
         results table, and is left as it is; move it away, or pass --out to write elsewhere"
    )]
    NotOurs { path: PathBuf },
    /// Rows the run would not keep, which rewriting the table would lose (bad input).
    #[error(
        "{path} holds {rows} rows this run would not keep ({why}); rather than lose them: pass \
         --fresh to replace them, or --out to write this sweep elsewhere"
    )]
    OtherRows {
        path: PathBuf,
        rows: usize,
        why: String,
    },
    /// Another process writes the output (bad input: the command would race it).
    #[error(
        "{path} is being written by mountsweep process {pid} (lock {lock}); wait for it to \
         finish, or pass --out to write elsewhere"
    )]
    Locked {
        path: PathBuf,
        lock: PathBuf,
        pid: String,
    },
    /// Something other than a plain lock file stands under the lock's name (bad input): it is
    /// left as it is.
    #[error(
        "{lock}, the lock file of {path}, is {what}; mountsweep makes only plain files there, \
         so it is left as it is and nothing is written: remove it (rm {lock}) if nothing of \
         yours needs it, or pass --out to write elsewhere"
    )]
    LockNotPlain {
        path: PathBuf,
        lock: PathBuf,
        what: String,
    },
    /// A name made from the output's would be longer than a file name may be (bad input).
    #[error(
        "{path}: its file name has {bytes} bytes, and the temporary name written beside it \
         (`.NAME.tmp-PID`) would be longer than the {FILE_NAME_MAX} bytes a file name may have; \
         give a file name of at most {max} bytes (--out, or the sweep file's `name`)"
    )]
    NameTooLong {
        path: PathBuf,
        bytes: usize,
        max: usize,
    },
    /// The name of the output's parts folder holds something other than a folder (bad input).
    #[error(
        "{parts}, where the parts of {path} go, is not a folder; it is left as it is: move it \
         away, or pass --out to write elsewhere"
    )]
    PartsNotAFolder { path: PathBuf, parts: PathBuf },
    /// The output is a folder (bad input).
    #[error("{path} is a folder; expected a results file ending in .parquet")]
    NotAFile { path: PathBuf },
    /// The output's folder cannot be written (bad input, found before anything runs).
    #[error("cannot write {path}: {source}")]
    Unwritable {
        path: PathBuf,
        source: std::io::Error,
    },
}

impl StoreError {
    /// Whether the error is the user's input (exit status 2) rather than a failed write.
    pub fn is_bad_input(&self) -> bool {
        !matches!(self, StoreError::Io { .. } | StoreError::Parquet { .. })
    }
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> StoreError + '_ {
    move |source| StoreError::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn pq(path: &Path) -> impl Fn(PolarsError) -> StoreError + '_ {
    move |e| StoreError::Parquet {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

pub use crate::fsutil::FILE_NAME_MAX;

/// Refuses an output whose own name or the longest name derived from it — its temporary
/// `.NAME.tmp-PID` (a PID of up to ten digits), beyond its lock `.NAME.lock` and its parts
/// folder `NAME.parts` — would not fit in [`FILE_NAME_MAX`] bytes: found before a job runs, not
/// when the table is written.
pub fn check_name_length(out: &Path) -> Result<(), StoreError> {
    let name = out.file_name().map_or(0, |n| n.len());
    let longest = ".".len() + name + ".tmp-".len() + 10;
    if longest > FILE_NAME_MAX {
        return Err(StoreError::NameTooLong {
            path: out.to_path_buf(),
            bytes: name,
            max: FILE_NAME_MAX - (longest - name),
        });
    }
    Ok(())
}

/// Refuses an output whose names cannot be written: a file name too long for the temporary
/// name beside it ([`check_name_length`]), or a parts folder's name that holds a file.
fn check_names(out: &Path) -> Result<(), StoreError> {
    check_name_length(out)?;
    let parts = parts_dir(out);
    if std::fs::metadata(&parts).is_ok_and(|m| !m.is_dir()) {
        return Err(StoreError::PartsNotAFolder {
            path: out.to_path_buf(),
            parts,
        });
    }
    Ok(())
}

/// The folder of part files of an output.
pub fn parts_dir(out: &Path) -> PathBuf {
    let name = out
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    out.with_file_name(format!("{name}.parts"))
}

/// Removes the temporary files (`.name.tmp-PID`) killed writers left in `dir` whose name
/// starts with `prefix` (all with `""`); this process's own are kept. Called with the output's
/// lock held, so no other live process writes them.
pub fn remove_stale_temporaries(dir: &Path, prefix: &str) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    let own = format!(".tmp-{}", std::process::id());
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        if name.starts_with('.')
            && name[1..].starts_with(prefix)
            && name.contains(".tmp-")
            && !name.ends_with(&own)
        {
            let _ = std::fs::remove_file(e.path());
        }
    }
}

/// The stale temporaries of an output: its table's beside it, its parts' in its parts folder.
pub fn remove_stale_temporaries_of(out: &Path) {
    let name = out
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let dir = out.parent().filter(|p| !p.as_os_str().is_empty());
    remove_stale_temporaries(dir.unwrap_or(Path::new(".")), &format!("{name}.tmp-"));
    remove_stale_temporaries(&parts_dir(out), "");
}

/// The advisory lock of an output, held while a process writes it; its file is removed when
/// the lock is let go.
#[derive(Debug)]
pub struct OutputLock {
    /// The lock file and its name (None: the folder cannot be written, so nothing is held).
    held: Option<(File, PathBuf)>,
    /// Whether the output's folder can be written (a read-only folder can still be read).
    pub writable: bool,
}

impl Drop for OutputLock {
    /// Removes the lock's file while it is still held, so that a finished run leaves nothing
    /// beside its table. A process that opened the file before it went and locks it after
    /// finds its name gone and takes the lock anew ([`lock_output`]), so two processes never
    /// hold two files of one name.
    fn drop(&mut self) {
        if let Some((file, path)) = &self.held
            && fsutil::still_named(path, file)
        {
            let _ = std::fs::remove_file(path);
        }
    }
}

/// `dir/.name.lock` beside `out`.
pub fn lock_path(out: &Path) -> PathBuf {
    let name = out
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    out.with_file_name(format!(".{name}.lock"))
}

/// How often a lock is taken anew when its file was removed by the holder that let it go
/// between this process's open and its lock.
const LOCK_RETRIES: usize = 8;

/// Takes the output's lock, or says which process holds it. The OS releases the lock when the
/// holder exits or dies; a holder that lets it go removes the file first ([`OutputLock`]), so
/// a lock taken on a file whose name no longer stands for it is taken again. A folder that
/// cannot be written yields an unwritable lock: reading is still possible, writing is refused
/// by the caller.
pub fn lock_output(out: &Path) -> Result<OutputLock, StoreError> {
    if out.is_dir() {
        return Err(StoreError::NotAFile {
            path: out.to_path_buf(),
        });
    }
    check_names(out)?;
    let path = lock_path(out);
    for _ in 0..LOCK_RETRIES {
        if let Some(lock) = try_lock_once(out, &path)? {
            return Ok(lock);
        }
    }
    Err(StoreError::LockNotPlain {
        path: out.to_path_buf(),
        lock: path,
        what: "a lock file removed again each time it was locked".into(),
    })
}

/// One attempt at [`lock_output`]: None when the file locked had been removed meanwhile.
fn try_lock_once(out: &Path, path: &Path) -> Result<Option<OutputLock>, StoreError> {
    let path = path.to_path_buf();
    // Never through a symlink, never truncated before it is held: a name planted there must
    // not make this process cut or write another file.
    let mut file = match fsutil::open_lock(&path) {
        Ok(f) => f,
        Err(LockFileError::NotPlain(what)) => {
            return Err(StoreError::LockNotPlain {
                path: out.to_path_buf(),
                lock: path,
                what,
            });
        }
        Err(LockFileError::Io(e))
            if matches!(
                e.kind(),
                std::io::ErrorKind::PermissionDenied | std::io::ErrorKind::ReadOnlyFilesystem
            ) =>
        {
            return Ok(Some(OutputLock {
                held: None,
                writable: false,
            }));
        }
        Err(LockFileError::Io(source)) => return Err(StoreError::Unwritable { path, source }),
    };
    // Fully qualified: std's inherent `File::try_lock` (Rust 1.89) would shadow the trait.
    match fs4::FileExt::try_lock(&file) {
        Ok(()) => {}
        Err(fs4::TryLockError::WouldBlock) => {
            let mut pid = String::new();
            let _ = file.read_to_string(&mut pid);
            let pid = pid.trim();
            return Err(StoreError::Locked {
                path: out.to_path_buf(),
                lock: path.clone(),
                pid: if pid.is_empty() {
                    "?".into()
                } else {
                    pid.into()
                },
            });
        }
        Err(fs4::TryLockError::Error(source)) => {
            return Err(StoreError::Unwritable { path, source });
        }
    }
    if !fsutil::still_named(&path, &file) {
        return Ok(None);
    }
    // The file is a plain lock file this process holds: the PID replaces the last holder's.
    let written = file
        .set_len(0)
        .and_then(|()| file.rewind())
        .and_then(|()| writeln!(file, "{}", std::process::id()));
    if let Err(source) = written {
        return Err(StoreError::Unwritable { path, source });
    }
    Ok(Some(OutputLock {
        held: Some((file, path)),
        writable: true,
    }))
}

/// Refuses an output whose lock's name holds something other than a plain lock file
/// ([`StoreError::LockNotPlain`]), or whose names cannot be written, without taking the lock: for a command that writes the
/// output only after long work, so that it is told before the work.
pub fn check_lock(out: &Path) -> Result<(), StoreError> {
    check_names(out)?;
    let path = lock_path(out);
    match fsutil::check_lock(&path) {
        Ok(()) => Ok(()),
        Err(LockFileError::NotPlain(what)) => Err(StoreError::LockNotPlain {
            path: out.to_path_buf(),
            lock: path,
            what,
        }),
        // Whatever the look met, the lock itself reports when it is taken.
        Err(LockFileError::Io(_)) => Ok(()),
    }
}

/// A writer that keeps the first I/O error it met, which polars reports only as a thrift or
/// page error ("Invalid thrift: transport error" on a full disk).
struct Recording<W> {
    inner: W,
    error: Option<std::io::Error>,
}

impl<W: Write> Write for Recording<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.inner.write(buf).inspect_err(|e| self.keep(e))
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush().inspect_err(|e| self.keep(e))
    }
}

impl<W> Recording<W> {
    fn keep(&mut self, e: &std::io::Error) {
        if self.error.is_none() {
            self.error = Some(std::io::Error::new(e.kind(), e.to_string()));
        }
    }
}

/// Rows [`frame`] reads a block at a time, column by column: a block's results stay in cache
/// while each column's stretch of it is written in order.
const ROWS_A_BLOCK: usize = 64;

/// The rows as a DataFrame in the contract's column order, `plan_index` last.
pub fn frame(rows: &[JobRow], param_keys: &[String]) -> Result<DataFrame, PolarsError> {
    let n = rows.len();
    let mut cols = vec![
        Column::new(
            "job_key".into(),
            rows.iter().map(|r| r.job_key.as_str()).collect::<Vec<_>>(),
        ),
        Column::new(
            "design_id".into(),
            rows.iter()
                .map(|r| r.design_id.as_str())
                .collect::<Vec<_>>(),
        ),
        Column::new(
            "replicate".into(),
            rows.iter().map(|r| r.replicate).collect::<Vec<u32>>(),
        ),
        Column::new(
            "seed".into(),
            rows.iter().map(|r| r.seed).collect::<Vec<u64>>(),
        ),
        Column::new(
            "status".into(),
            rows.iter().map(|r| r.status.as_str()).collect::<Vec<_>>(),
        ),
        Column::new(
            "error".into(),
            rows.iter().map(|r| r.error.as_deref()).collect::<Vec<_>>(),
        ),
        Column::new(
            "elapsed_s".into(),
            rows.iter().map(|r| r.elapsed_s).collect::<Vec<f64>>(),
        ),
    ];
    for (p, key) in param_keys.iter().enumerate() {
        cols.push(Column::new(
            key.as_str().into(),
            rows.iter().map(|r| r.params[p]).collect::<Vec<f64>>(),
        ));
    }
    // The result columns from the rows, each value read once: a column with a value in
    // every row is then its Vec as it stands, and one with none (spectra off, no [thermal])
    // a column of nulls; only a column with some values missing is built option by option.
    let mut values: Vec<Vec<f64>> = COLUMNS.iter().map(|_| vec![0.0; n]).collect();
    let mut missing = vec![0usize; COLUMNS.len()];
    for (b, block) in rows.chunks(ROWS_A_BLOCK).enumerate() {
        for (m, (column, absent)) in values.iter_mut().zip(&mut missing).enumerate() {
            let stretch = &mut column[b * ROWS_A_BLOCK..][..block.len()];
            for (x, r) in stretch.iter_mut().zip(block) {
                let v = r.metrics[m];
                *x = v.unwrap_or_default();
                *absent += usize::from(v.is_none());
            }
        }
    }
    for (m, (column, values)) in COLUMNS.iter().zip(values).enumerate() {
        let name = column.name.into();
        cols.push(match missing[m] {
            0 => Column::new(name, values),
            absent if absent == n => Column::full_null(name, n, &DataType::Float64),
            _ => Column::new(
                name,
                rows.iter()
                    .map(|r| r.metrics[m])
                    .collect::<Vec<Option<f64>>>(),
            ),
        });
    }
    cols.push(Column::new(
        "plan_index".into(),
        rows.iter().map(|r| r.plan_index).collect::<Vec<u64>>(),
    ));
    if rows.iter().any(|r| r.sample_index.is_some()) {
        cols.push(Column::new(
            "sample_index".into(),
            rows.iter()
                .map(|r| r.sample_index)
                .collect::<Vec<Option<u64>>>(),
        ));
    }
    if rows.iter().any(|r| r.iteration.is_some()) {
        cols.push(Column::new(
            "iteration".into(),
            rows.iter()
                .map(|r| r.iteration)
                .collect::<Vec<Option<u32>>>(),
        ));
    }
    DataFrame::new(n, cols)
}

/// The consolidated table's zstd level: 1 rather than zstd's default 3, since the results are
/// mostly incompressible floating-point digits and a higher level buys little size for its
/// time.
const TABLE_ZSTD_LEVEL: i32 = 1;

/// How a results file is written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A part: small and written often, so uncompressed and on the calling thread.
    Part,
    /// The consolidated table: zstd-compressed ([`TABLE_ZSTD_LEVEL`]).
    Table,
}

/// Writes `rows` to `path` atomically (temporary name, then rename).
pub fn write_table(
    path: &Path,
    rows: &[JobRow],
    param_keys: &[String],
    meta: &TableMeta,
    kind: Kind,
) -> Result<(), StoreError> {
    let mut df = frame(rows, param_keys).map_err(pq(path))?;
    let mut pairs = meta.pairs();
    pairs.push((HASH_KEY.to_string(), digest(&df, &pairs)));
    let tmp = temporary_name(path);
    let file = fsutil::create_temporary(&tmp).map_err(io(&tmp))?;
    let mut sink = Recording {
        inner: std::io::BufWriter::new(file),
        error: None,
    };
    let written = match kind {
        Kind::Part => write_part(&mut df, &mut sink, pairs),
        Kind::Table => ParquetWriter::new(&mut sink)
            .with_key_value_metadata(Some(KeyValueMetadata::from_static(pairs)))
            .with_compression(ParquetCompression::Zstd(Some(
                ZstdLevel::try_new(TABLE_ZSTD_LEVEL).expect("a level zstd has"),
            )))
            .finish(&mut df)
            .map(|_| ()),
    };
    // The buffer is flushed here, not on drop, where a full disk would go unnoticed.
    let written = written
        .map_err(pq(path))
        .and_then(|()| sink.flush().map_err(io(&tmp)));
    if let Err(e) = written {
        let _ = std::fs::remove_file(&tmp);
        // The I/O error beneath polars' words, with the file it happened to.
        return Err(match sink.error.take() {
            Some(source) => StoreError::Io { path: tmp, source },
            None => e,
        });
    }
    std::fs::rename(&tmp, path).map_err(io(path))
}

/// Writes `df` as a part: uncompressed, without statistics, one row group of plainly encoded
/// columns, with the key-value metadata `pairs` and the Arrow schema, as polars' own writer
/// would. That writer tries a dictionary for every column, and the cardinality sketch it counts
/// to decide is most of the time of a small part, which is read once and then deleted.
fn write_part(
    df: &mut DataFrame,
    sink: &mut impl Write,
    pairs: Vec<(String, String)>,
) -> Result<(), PolarsError> {
    df.rechunk_mut();
    let schema = df.schema().to_arrow(CompatLevel::newest());
    let options = WriteOptions {
        statistics: StatisticsOptions::empty(),
        version: Version::V1,
        compression: CompressionOptions::Uncompressed,
        data_page_size: None,
    };
    // Plain for every leaf of every column, where polars-io asks for a dictionary.
    let plain: Vec<Vec<Encoding>> = get_encodings(&schema)
        .iter()
        .map(|leaves| vec![Encoding::Plain; leaves.len()])
        .collect();
    let mut writer = FileWriter::try_new(sink, schema, options)?;
    let fields = writer.parquet_schema().fields().to_vec();
    for batch in df.iter_chunks(CompatLevel::newest(), false) {
        // As polars-io's writer: no row group for an empty batch.
        if batch.is_empty() {
            continue;
        }
        let rows = batch.len() as u64;
        let group = row_group_iter(batch, plain.clone().into(), fields.clone(), options);
        writer.write(rows, group)?;
    }
    let mut metadata = vec![schema_to_metadata_key(writer.schema())];
    metadata.extend(pairs.into_iter().map(|(key, value)| KeyValue {
        key,
        value: Some(value),
    }));
    writer.end(Some(metadata))?;
    Ok(())
}

/// A results file read back: its metadata and its rows.
#[derive(Debug, Clone)]
pub struct Table {
    pub meta: TableMeta,
    pub rows: Vec<JobRow>,
    /// Rows of a file that lacks a parameter column asked for (it belongs to another grid):
    /// counted, not read.
    pub unread: usize,
    /// The result columns ([`COLUMNS`]) the file lacks, by index: it was written by a version
    /// before they were added, and its rows hold no value for them.
    pub absent: Vec<usize>,
    /// Rows dropped as exact copies of another row at the same place.
    pub duplicates: usize,
}

/// A file that cannot be read as a results table, with what to do when it is a part cut
/// short.
fn unreadable(path: &Path, mut message: String) -> StoreError {
    if path
        .parent()
        .is_some_and(|d| d.to_string_lossy().ends_with(".parts"))
    {
        message.push_str(
            "; this part is damaged (cut short?): delete it to run its jobs again, or pass \
             --fresh to start over",
        );
    }
    StoreError::Unreadable {
        path: path.to_path_buf(),
        message,
    }
}

/// The mountsweep metadata of a results file, without reading its rows (nor so checking
/// them: [`read_table`] and [`read_frame`] do); a file without it is not ours.
pub fn read_meta(path: &Path) -> Result<TableMeta, StoreError> {
    let file = File::open(path).map_err(io(path))?;
    let mut reader = ParquetReader::new(file);
    let kv = check::guarded(path, || {
        Ok(reader
            .get_metadata()
            .map_err(|e| unreadable(path, e.to_string()))?
            .key_value_metadata()
            .clone()
            .unwrap_or_default())
    })?;
    let pairs: Vec<(String, String)> = kv
        .into_iter()
        .map(|p| (p.key, p.value.unwrap_or_default()))
        .collect();
    meta_from(path, &pairs)
}

/// The swept-parameter columns of a results file (those that are neither identity nor
/// result), from its schema.
pub fn param_columns(path: &Path) -> Result<Vec<String>, StoreError> {
    let file = File::open(path).map_err(io(path))?;
    let schema = check::guarded(path, || {
        ParquetReader::new(file)
            .schema()
            .map_err(|e| unreadable(path, e.to_string()))
    })?;
    Ok(schema
        .iter_names()
        .map(|n| n.to_string())
        .filter(|n| !IDENTITY.contains(&n.as_str()) && !is_result(n))
        .collect())
}

/// The metadata among a file's key-value `pairs`; none of ours is [`StoreError::NotOurs`].
fn meta_from(path: &Path, pairs: &[(String, String)]) -> Result<TableMeta, StoreError> {
    let optional = |k: &str| {
        pairs
            .iter()
            .find(|(key, _)| key == k)
            .map(|(_, v)| v.clone())
    };
    let get = |k: &str| optional(k).unwrap_or_default();
    let meta = TableMeta {
        plan_hash: get("plan_hash"),
        model_fingerprint: get("model_fingerprint"),
        version: get("mountsweep_version"),
        shard: get("shard"),
        jobs: get("jobs").parse().unwrap_or(0),
        schema_version: get("schema_version").parse().unwrap_or(0),
        model_toml: optional("model_toml"),
        sweep_toml: optional("sweep_toml"),
        sweep_path: optional("sweep_path"),
    };
    if meta.plan_hash.is_empty() || meta.model_fingerprint.is_empty() {
        return Err(StoreError::NotOurs {
            path: path.to_path_buf(),
        });
    }
    Ok(meta)
}

/// Reads a results file, with the parameter columns named by `param_keys`, checked as every
/// reader checks it (see [`check`]: encoding, content hash, columns, one result per job). A
/// file without a parameter column the plan needs yields no rows, only their count (it
/// belongs to another grid); a file without mountsweep's metadata is refused.
pub fn read_table(path: &Path, param_keys: &[String]) -> Result<Table, StoreError> {
    let loaded = check::load(path)?;
    let Some(meta) = loaded.meta else {
        return Err(StoreError::NotOurs {
            path: path.to_path_buf(),
        });
    };
    let df = loaded.df;
    if param_keys.iter().any(|k| df.column(k).is_err()) {
        return Ok(Table {
            meta,
            rows: Vec::new(),
            unread: df.height(),
            absent: Vec::new(),
            duplicates: 0,
        });
    }
    let (rows, absent) = Columns { df: &df, path }.rows(param_keys)?;
    let (keep, duplicates) = check::one_result_per_job(&rows, path, &absent)?;
    let rows = rows
        .into_iter()
        .zip(keep)
        .filter_map(|(r, k)| k.then_some(r))
        .collect();
    Ok(Table {
        meta,
        rows,
        unread: 0,
        absent,
        duplicates,
    })
}

/// A results table read whole for a command that looks at its columns (`rank`, `show`).
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct Frame {
    /// Its metadata; None for a Parquet file of another program, which `rank` still ranks.
    pub meta: Option<TableMeta>,
    pub df: DataFrame,
    /// Whether the file carried a content hash, which matched.
    pub hashed: bool,
    /// Rows dropped as exact copies of another row at the same place.
    pub duplicates: usize,
}

/// Reads a results table whole, checked as [`read_table`] checks it. A file without
/// mountsweep's metadata is read too (`rank` ranks any table with its columns): its rows are
/// held to one result per job when they read as a results table's.
pub fn read_frame(path: &Path) -> Result<Frame, StoreError> {
    let loaded = check::load(path)?;
    let (meta, df) = (loaded.meta, loaded.df);
    // Rows are made (a few seconds for a million) only when a job has more than one.
    if check::keys_unique(&df) {
        return Ok(Frame {
            meta,
            df,
            hashed: loaded.hashed,
            duplicates: 0,
        });
    }
    let param_keys: Vec<String> = df
        .get_column_names()
        .iter()
        .map(|n| n.to_string())
        .filter(|n| !IDENTITY.contains(&n.as_str()) && !is_result(n))
        .collect();
    let rows = Columns { df: &df, path }.rows(&param_keys);
    let (rows, absent) = match rows {
        Ok(read) => read,
        // Another program's table need not have every column of ours.
        Err(_) if meta.is_none() => {
            return Ok(Frame {
                meta,
                df,
                hashed: false,
                duplicates: 0,
            });
        }
        Err(e) => return Err(e),
    };
    let (keep, duplicates) = check::one_result_per_job(&rows, path, &absent)?;
    let df = if duplicates == 0 {
        df
    } else {
        let mask: BooleanChunked = keep.into_iter().map(Some).collect();
        df.filter(&mask)
            .map_err(|e| unreadable(path, e.to_string()))?
    };
    Ok(Frame {
        meta,
        df,
        hashed: loaded.hashed,
        duplicates,
    })
}

/// A float column's values, row by row (None: null).
type Floats = Vec<Option<f64>>;

/// The columns of a results file, each read as its type: an error that names the file when
/// one is missing or of another type.
struct Columns<'a> {
    df: &'a DataFrame,
    path: &'a Path,
}

impl Columns<'_> {
    fn bad(&self, what: &str) -> StoreError {
        unreadable(self.path, format!("not a mountsweep results table: {what}"))
    }

    fn strings(&self, name: &str) -> Result<Vec<Option<String>>, StoreError> {
        let c = self
            .df
            .column(name)
            .map_err(|_| self.bad(&format!("no column `{name}`")))?;
        let s = c
            .str()
            .map_err(|_| self.bad(&format!("`{name}` is not text")))?;
        Ok(s.iter().map(|v| v.map(str::to_string)).collect())
    }

    fn floats(&self, name: &str) -> Result<Vec<Option<f64>>, StoreError> {
        let c = self
            .df
            .column(name)
            .map_err(|_| self.bad(&format!("no column `{name}`")))?;
        let s = c
            .f64()
            .map_err(|_| self.bad(&format!("`{name}` is not f64")))?;
        Ok(s.iter().collect())
    }

    fn u32s(&self, name: &str) -> Result<Vec<Option<u32>>, StoreError> {
        self.df
            .column(name)
            .and_then(|c| c.u32().map(|s| s.iter().collect()))
            .map_err(|_| self.bad(&format!("`{name}` is not u32")))
    }

    fn u64s(&self, name: &str) -> Result<Vec<Option<u64>>, StoreError> {
        self.df
            .column(name)
            .and_then(|c| c.u64().map(|s| s.iter().collect()))
            .map_err(|_| self.bad(&format!("`{name}` is not u64")))
    }

    /// A column only some tables have (sampled and searched sweeps write it): no values where
    /// it is absent.
    fn optional_u64s(&self, name: &str) -> Result<Vec<Option<u64>>, StoreError> {
        match self.df.column(name) {
            Ok(_) => self.u64s(name),
            Err(_) => Ok(vec![None; self.df.height()]),
        }
    }

    fn optional_u32s(&self, name: &str) -> Result<Vec<Option<u32>>, StoreError> {
        match self.df.column(name) {
            Ok(_) => self.u32s(name),
            Err(_) => Ok(vec![None; self.df.height()]),
        }
    }

    /// The result columns ([`COLUMNS`]) by index, those the file lacks given none, and their
    /// indices: a column added by a later version is absent from an older table, which is no
    /// error.
    fn metrics(&self) -> Result<(Vec<Floats>, Vec<usize>), StoreError> {
        let absent: Vec<usize> = COLUMNS
            .iter()
            .enumerate()
            .filter(|(_, c)| self.df.column(c.name).is_err())
            .map(|(m, _)| m)
            .collect();
        let metrics = COLUMNS
            .iter()
            .enumerate()
            .map(|(m, c)| {
                if absent.contains(&m) {
                    Ok(vec![None; self.df.height()])
                } else {
                    self.floats(c.name)
                }
            })
            .collect::<Result<_, _>>()?;
        Ok((metrics, absent))
    }

    /// Every row, with the parameters `param_keys`, and the result columns the file lacks.
    fn rows(&self, param_keys: &[String]) -> Result<(Vec<JobRow>, Vec<usize>), StoreError> {
        let job_key = self.strings("job_key")?;
        let design_id = self.strings("design_id")?;
        let status = self.strings("status")?;
        let error = self.strings("error")?;
        let elapsed = self.floats("elapsed_s")?;
        let replicate = self.u32s("replicate")?;
        let seed = self.u64s("seed")?;
        let plan_index = self.u64s("plan_index")?;
        let sample_index = self.optional_u64s("sample_index")?;
        let iteration = self.optional_u32s("iteration")?;
        let params: Vec<Vec<Option<f64>>> = param_keys
            .iter()
            .map(|k| self.floats(k))
            .collect::<Result<_, _>>()?;
        let (metrics, absent) = self.metrics()?;
        let status: Vec<RowStatus> = status
            .iter()
            .map(|s| {
                s.as_deref().and_then(RowStatus::parse).ok_or_else(|| {
                    self.bad(&format!(
                        "status {s:?} is none of \"ok\", \"diverged\", \"error\""
                    ))
                })
            })
            .collect::<Result<_, _>>()?;
        let rows = (0..self.df.height())
            .map(|i| JobRow {
                plan_index: plan_index[i].unwrap_or(0),
                job_key: job_key[i].clone().unwrap_or_default(),
                design_id: design_id[i].clone().unwrap_or_default(),
                replicate: replicate[i].unwrap_or(0),
                seed: seed[i].unwrap_or(0),
                status: status[i],
                error: error[i].clone(),
                elapsed_s: elapsed[i].unwrap_or(f64::NAN),
                params: params.iter().map(|p| p[i].unwrap_or(f64::NAN)).collect(),
                metrics: metrics.iter().map(|m| m[i]).collect(),
                sample_index: sample_index[i],
                iteration: iteration[i],
            })
            .collect();
        Ok((rows, absent))
    }
}

/// What an output already holds for a plan: the rows of its jobs, by job key, and the files
/// they came from.
#[derive(Debug, Default)]
pub struct Existing {
    pub rows: HashMap<String, JobRow>,
    /// Files read (the table and its parts), to remove once consolidated.
    pub parts: Vec<PathBuf>,
    /// Rows reused from files of an earlier plan of the same model.
    pub reused_from_other_plans: usize,
    /// The consolidated table's metadata and row count, when there is one.
    pub table: Option<(TableMeta, usize)>,
    /// Rows kept from files written before some result columns existed, and those columns:
    /// the rows keep no value there (`--fresh` computes them).
    pub older_rows: usize,
    pub absent_columns: Vec<&'static str>,
}

/// The output table and its parts: the files [`existing`] reads and `--fresh` removes.
pub fn output_files(out: &Path) -> Result<Vec<PathBuf>, StoreError> {
    let mut files = Vec::new();
    if out.is_file() {
        files.push(out.to_path_buf());
    }
    let dir = parts_dir(out);
    if dir.is_dir() {
        let mut parts: Vec<PathBuf> = std::fs::read_dir(&dir)
            .map_err(io(&dir))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| {
                p.extension().is_some_and(|e| e == "parquet")
                    && !p
                        .file_name()
                        .is_some_and(|n| n.to_string_lossy().starts_with('.'))
            })
            .collect();
        parts.sort();
        files.extend(parts);
    }
    Ok(files)
}

/// Starts an output over for `--fresh`, once each of its files is known to be a mountsweep
/// file (another program's file is refused, never removed): its parts, which a new run's parts
/// replace, are removed; its table is left in place until the new table is renamed over it,
/// so that a run that fails (a full disk) or stops early loses no complete table. A table left
/// so holds results of the same job keys (the same numbers) or is refused on the next resume.
pub fn remove_parts_for_fresh(out: &Path) -> Result<(), StoreError> {
    let files = output_files(out)?;
    for path in &files {
        read_meta(path)?;
    }
    for path in files.iter().filter(|p| p.as_path() != out) {
        std::fs::remove_file(path).map_err(io(path))?;
    }
    let dir = parts_dir(out);
    remove_stale_temporaries(&dir, "");
    let _ = std::fs::remove_dir(&dir);
    Ok(())
}

/// Reads the output table and its parts for resume. Files of another model fingerprint, or
/// of another program, are an error; rows of the same model from another plan are reused when
/// their key is in this plan. Rows the run would not keep (of another plan, or of another
/// shard: `wanted` gives the place in the table of each job key of this run's share) are an
/// error too, since rewriting the table would lose them.
pub fn existing(
    out: &Path,
    plan: &Plan,
    wanted: &dyn Fn(&str) -> Option<u64>,
) -> Result<Existing, StoreError> {
    let keys = plan.param_keys();
    let mut found = Existing::default();
    let (mut other_plan_rows, mut other_share_rows) = (0, 0);
    // Rows last read from a file that lacks some result columns.
    let mut older = std::collections::HashSet::new();
    let mut from = HashMap::new();
    for path in output_files(out)? {
        let table = read_table(&path, &keys)?;
        let meta = &table.meta;
        if meta.model_fingerprint != plan.fingerprint {
            return Err(StoreError::Foreign {
                path,
                found: meta.model_fingerprint.clone(),
                expected: plan.fingerprint.clone(),
            });
        }
        let other_plan = meta.plan_hash != plan.plan_hash;
        if path == out {
            // A row dropped as a copy makes the table one to write again.
            let rows = table.rows.len() + table.unread + table.duplicates;
            found.table = Some((meta.clone(), rows));
        }
        other_plan_rows += table.unread;
        for mut row in table.rows {
            match wanted(&row.job_key) {
                Some(index) => {
                    if table.absent.is_empty() {
                        older.remove(&row.job_key);
                    } else {
                        older.insert(row.job_key.clone());
                        for &m in &table.absent {
                            if !found.absent_columns.contains(&COLUMNS[m].name) {
                                found.absent_columns.push(COLUMNS[m].name);
                            }
                        }
                    }
                    row.plan_index = index;
                    // A design at several places of the plan was read back at one of them.
                    if row.sample_index.is_some() {
                        row.sample_index = Some(index / plan.replicates() as u64);
                    }
                    if other_plan {
                        found.reused_from_other_plans += 1;
                    }
                    // An exact duplicate (a part consolidated before a crash) is kept once;
                    // another result of the job is a conflict.
                    agrees(&found.rows, &mut from, &row, &path, &table.absent)?;
                    found.rows.insert(row.job_key.clone(), row);
                }
                None if other_plan => other_plan_rows += 1,
                None => other_share_rows += 1,
            }
        }
        if path != out {
            found.parts.push(path);
        }
    }
    found.older_rows = older.len();
    if other_plan_rows + other_share_rows > 0 {
        let mut why = Vec::new();
        if other_plan_rows > 0 {
            why.push(format!(
                "{other_plan_rows} of another plan of this model: other axes or values"
            ));
        }
        if other_share_rows > 0 {
            why.push(format!("{other_share_rows} of other shards of this plan"));
        }
        return Err(StoreError::OtherRows {
            path: out.to_path_buf(),
            rows: other_plan_rows + other_share_rows,
            why: why.join(", "),
        });
    }
    Ok(found)
}

/// Every row an output holds for the model of `plan` (the table and its parts), by job key,
/// whichever plan wrote it, and whether any came from a part. What a resumed search replays:
/// unlike [`existing`], which keeps only the rows of the jobs asked for, it keeps them all.
pub fn rows_on_disk(
    out: &Path,
    plan: &Plan,
) -> Result<(HashMap<String, JobRow>, bool), StoreError> {
    let keys = plan.param_keys();
    let mut rows = HashMap::new();
    let mut from = HashMap::new();
    let mut from_parts = false;
    for path in output_files(out)? {
        let table = read_table(&path, &keys)?;
        if table.meta.model_fingerprint != plan.fingerprint {
            return Err(StoreError::Foreign {
                path,
                found: table.meta.model_fingerprint.clone(),
                expected: plan.fingerprint.clone(),
            });
        }
        from_parts |= path != out && !table.rows.is_empty();
        for row in table.rows {
            agrees(&rows, &mut from, &row, &path, &table.absent)?;
            rows.insert(row.job_key.clone(), row);
        }
    }
    Ok((rows, from_parts))
}

/// Whether `row`, read from `path` (whose file lacks the result columns `absent`), is the
/// result `rows` already holds for its job, if any: [`StoreError::Conflict`] if not. `from`
/// keeps the file each row of `rows` came from and the columns that file lacks.
fn agrees(
    rows: &HashMap<String, JobRow>,
    from: &mut HashMap<String, (PathBuf, Vec<usize>)>,
    row: &JobRow,
    path: &Path,
    absent: &[usize],
) -> Result<(), StoreError> {
    if let (Some(other), Some((file, lacks))) = (rows.get(&row.job_key), from.get(&row.job_key)) {
        let either: Vec<usize> = lacks.iter().chain(absent).copied().collect();
        if !same_result(other, row, &either) {
            return Err(StoreError::Conflict {
                key: row.job_key.clone(),
                a: file.clone(),
                b: path.to_path_buf(),
            });
        }
    }
    from.insert(row.job_key.clone(), (path.to_path_buf(), absent.to_vec()));
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A part, which is written plainly encoded by [`write_part`] rather than by polars' own
    /// writer, reads back as the rows and metadata it was written from, and has the column
    /// types and the file metadata of the same rows written as a table by polars: for rows
    /// with an error among them, and for rows of several pages with none (the error column
    /// all null), each with a result column no row has.
    #[test]
    fn a_part_reads_back_as_the_rows_it_was_written_from() {
        let row = |i: usize, status: RowStatus| JobRow {
            plan_index: 10 + i as u64,
            job_key: format!("{:064x}", 977 * (i + 1)),
            design_id: format!("{:064x}", 31 * (i / 8 + 1)),
            replicate: (i % 8) as u32,
            seed: u64::MAX - i as u64,
            status,
            error: (status == RowStatus::Error).then(|| format!("bad value {i}")),
            elapsed_s: 0.25 * i as f64,
            params: vec![620.0 * (i % 5 + 1) as f64, -1.5],
            metrics: (0..COLUMNS.len())
                .map(|m| match (m % 5, (m + i) % 4) {
                    (4, _) | (_, 0) => None,
                    (_, 1) => Some(f64::NAN),
                    _ => Some((m * 7 + i) as f64 / 3.0),
                })
                .collect(),
            sample_index: Some(i as u64 * 2),
            iteration: (i > 0).then_some(i as u32),
        };
        let statuses = [RowStatus::Ok, RowStatus::Diverged, RowStatus::Error];
        let with_an_error: Vec<JobRow> = (0..3).map(|i| row(i, statuses[i])).collect();
        // Two pages of the 64-character keys (a page holds about 1 MB).
        let without: Vec<JobRow> = (0..20_000).map(|i| row(i, statuses[i % 2])).collect();
        let keys = ["mounts.k1".to_string(), "mounts.c1".to_string()];
        let meta = TableMeta {
            plan_hash: "plan".into(),
            model_fingerprint: "model".into(),
            version: crate::VERSION.into(),
            shard: "1/3".into(),
            jobs: 9,
            schema_version: SCHEMA_VERSION,
            model_toml: Some("[mounts]\nk1 = 620.0\n".into()),
            sweep_toml: Some("name = \"s\"\n".into()),
            sweep_path: Some("sweeps/s.toml".into()),
        };
        let dir = tempfile::tempdir().unwrap();
        let open = |path: &Path| ParquetReader::new(File::open(path).unwrap());
        for rows in [with_an_error, without] {
            let (part, table) = (dir.path().join("p.parquet"), dir.path().join("t.parquet"));
            write_table(&part, &rows, &keys, &meta, Kind::Part).unwrap();
            write_table(&table, &rows, &keys, &meta, Kind::Table).unwrap();
            let back = read_table(&part, &keys).unwrap();
            assert_eq!(back.meta, meta);
            // Debug text, so that a NaN compares equal to itself.
            assert_eq!(format!("{:?}", back.rows), format!("{rows:?}"));
            let schema = |path: &Path| open(path).finish().unwrap().schema().clone();
            assert_eq!(schema(&part), schema(&table));
            // The same key-value metadata, the Arrow schema polars writes among it.
            let metadata = |path: &Path| open(path).get_metadata().unwrap().clone();
            let (written, polars) = (metadata(&part), metadata(&table));
            assert_eq!(written.key_value_metadata(), polars.key_value_metadata());
            // One row group, no column of it with a dictionary.
            assert_eq!(written.row_groups.len(), 1);
            let columns = written.row_groups[0].parquet_columns();
            assert!(columns.iter().all(|c| c.dictionary_page_offset().is_none()));
            assert!(
                polars.row_groups[0]
                    .parquet_columns()
                    .iter()
                    .any(|c| c.dictionary_page_offset().is_some()),
                "polars' own writer gives some column a dictionary"
            );
        }
    }

    /// The result columns of [`frame`] are each column's values built one by one as options,
    /// the plain construction: for columns with a value in every row, in none, in some, and
    /// with a NaN among the values, over two whole blocks of rows and part of a third.
    #[test]
    fn result_columns_hold_the_rows_values_and_gaps() {
        let value = |m: usize, i: usize| match m % 3 {
            0 => Some(i as f64 + m as f64 * 0.5),
            1 => None,
            _ => i
                .is_multiple_of(2)
                .then_some(if i == 0 { f64::NAN } else { i as f64 }),
        };
        let rows: Vec<JobRow> = (0..2 * ROWS_A_BLOCK + 5)
            .map(|i| JobRow {
                plan_index: i as u64,
                job_key: format!("key-{i}"),
                design_id: "d".to_string(),
                replicate: i as u32,
                seed: i as u64,
                status: RowStatus::Ok,
                error: None,
                elapsed_s: 0.1,
                params: vec![1.0],
                metrics: (0..COLUMNS.len()).map(|m| value(m, i)).collect(),
                sample_index: None,
                iteration: None,
            })
            .collect();
        let df = frame(&rows, &["mounts.k1".to_string()]).unwrap();
        let bits = |c: &Column| -> Vec<Option<u64>> {
            c.f64()
                .unwrap()
                .iter()
                .map(|v| v.map(f64::to_bits))
                .collect()
        };
        for (m, column) in COLUMNS.iter().enumerate() {
            let expected = Column::new(
                column.name.into(),
                (0..rows.len())
                    .map(|i| value(m, i))
                    .collect::<Vec<Option<f64>>>(),
            );
            let got = df.column(column.name).unwrap();
            assert_eq!(got.dtype(), &DataType::Float64, "{}", column.name);
            assert_eq!(bits(got), bits(&expected), "{}", column.name);
        }
    }
}
