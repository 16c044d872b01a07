//! What a results file must pass before its rows are believed, for every reader (resume,
//! merge, `rank`, `show`, `sensitivity`): read in whatever encoding of the right type another
//! program wrote it (a dictionary-encoded `status`), its content hash checked, the columns of
//! its schema present, and one result per job.
//!
//! The content hash (`content_hash` in the key-value metadata) is BLAKE3 over mountsweep's
//! metadata and the values of every column, laid out value by value (never the bytes of a
//! page), so that a table rewritten in other row groups or encodings with the same values
//! keeps it, while a flipped bit in a page or in the footer changes it. Parquet's own page
//! checksums would do part of this, but polars neither writes nor verifies them.

use std::fs::File;
use std::path::Path;
use std::sync::Arc;

use polars::prelude::{ArrowDataType, Column, DataFrame, DataType};
use polars_io::SerReader;
use polars_io::parquet::read::ParquetReader;
use polars_parquet::write::KeyValue;

use super::{META_KEYS, StoreError, TableMeta, io};
use crate::sweep::plan::SCHEMA_VERSION;
use crate::sweep::row::{IDENTITY, JobRow};

/// The key of the content hash in a file's key-value metadata.
pub const HASH_KEY: &str = "content_hash";

/// The metadata key that lists, comma-separated, the result columns a table's writer wrote.
pub const COLUMNS_KEY: &str = "result_columns";

/// The key polars and pyarrow keep the Arrow schema under.
const ARROW_SCHEMA_KEY: &str = "ARROW:schema";

/// Identity columns a table of the current schema may lack: a grid's table has no
/// `sample_index`, and only a search's has `iteration`.
const OPTIONAL: [&str; 2] = ["sample_index", "iteration"];

/// A results file read whole and checked: its metadata (None: not a mountsweep file) and its
/// columns.
pub(super) struct Loaded {
    pub meta: Option<TableMeta>,
    pub df: DataFrame,
    /// Whether the file carried a content hash (and so had it checked).
    pub hashed: bool,
}

/// Reads `path` and checks it: a file that cannot be decoded is [`StoreError::Unreadable`],
/// one whose values or metadata differ from its content hash [`StoreError::Corrupt`], one that
/// says it is of the current schema but lacks a column of it [`StoreError::MissingColumn`].
/// Whatever decoding a damaged file does to polars, it is an error here, never a crash.
pub(super) fn load(path: &Path) -> Result<Loaded, StoreError> {
    let file = File::open(path).map_err(io(path))?;
    let (df, pairs) = guarded(path, || decode(path, file))?;
    let meta = super::meta_from(path, &pairs).ok();
    let Some(meta) = meta else {
        return Ok(Loaded {
            meta: None,
            df,
            hashed: false,
        });
    };
    let stored = pairs.iter().find(|(k, _)| k == HASH_KEY).map(|(_, v)| v);
    if let Some(stored) = stored
        && *stored != digest(&df, &pairs)
    {
        return Err(StoreError::Corrupt {
            path: path.to_path_buf(),
        });
    }
    if meta.schema_version >= SCHEMA_VERSION {
        // The result columns its writer wrote: a version may add columns within a schema
        // (their values in older rows are empty), so a table without the list is judged by
        // its identity columns alone.
        let written = pairs
            .iter()
            .find(|(k, _)| k == COLUMNS_KEY)
            .map(|(_, v)| v.split(',').collect::<Vec<_>>())
            .unwrap_or_default();
        let lacks = IDENTITY
            .iter()
            .filter(|c| !OPTIONAL.contains(c))
            .copied()
            .chain(written)
            .find(|c| df.column(c).is_err());
        if let Some(column) = lacks {
            return Err(StoreError::MissingColumn {
                path: path.to_path_buf(),
                column: (*column).to_string(),
                schema: meta.schema_version,
            });
        }
    }
    if let Some((column, dtype)) = df
        .columns()
        .iter()
        .map(|c| (c.name().as_str(), c.dtype()))
        .find(|(name, dtype)| *dtype != &expected_type(name))
    {
        return Err(super::unreadable(
            path,
            format!(
                "not a mountsweep results table: `{column}` is {dtype}, not {}",
                expected_type(column)
            ),
        ));
    }
    Ok(Loaded {
        meta: Some(meta),
        hashed: stored.is_some(),
        df,
    })
}

/// The type of a results table's column `name`: text for the identity strings, u32 and u64
/// for the counts, f64 for `elapsed_s`, the parameters and the results.
fn expected_type(name: &str) -> DataType {
    match name {
        "job_key" | "design_id" | "status" | "error" => DataType::String,
        "replicate" | "iteration" => DataType::UInt32,
        "seed" | "plan_index" | "sample_index" => DataType::UInt64,
        _ => DataType::Float64,
    }
}

/// `read()`, the decoding of `path`, with a panic of the decoder (polars meets a damaged
/// page) made [`StoreError::Unreadable`].
pub(super) fn guarded<T>(
    path: &Path,
    read: impl FnOnce() -> Result<T, StoreError>,
) -> Result<T, StoreError> {
    crate::decode::guarded(read).unwrap_or_else(|| {
        Err(super::unreadable(
            path,
            "the file could not be decoded (damaged?)".into(),
        ))
    })
}

/// The frame of `file` and its key-value metadata. A column the Arrow schema declares as a
/// dictionary (pandas' `category`, pyarrow's `dictionary_encode`) is read as the values it
/// stands for: the Arrow schema is then left aside and the types taken from the Parquet
/// schema, whose logical types are the same for every other column of a results table.
fn decode(path: &Path, file: File) -> Result<(DataFrame, Vec<(String, String)>), StoreError> {
    let bad = |e: polars::prelude::PolarsError| {
        super::unreadable(path, format!("not a readable Parquet file: {e}"))
    };
    let mut reader = ParquetReader::new(file);
    let metadata = reader.get_metadata().map_err(bad)?.clone();
    let kv = metadata.key_value_metadata().clone().unwrap_or_default();
    let pairs = kv
        .iter()
        .map(|p| (p.key.clone(), p.value.clone().unwrap_or_default()))
        .collect();
    let schema = polars_parquet::read::infer_schema(&metadata).map_err(bad)?;
    if schema.iter_values().any(|f| has_dictionary(&f.dtype)) {
        let mut plain = (*metadata).clone();
        plain.key_value_metadata = Some(
            kv.into_iter()
                .filter(|p: &KeyValue| p.key != ARROW_SCHEMA_KEY)
                .collect(),
        );
        reader.set_metadata(Arc::new(plain));
    }
    let df = reader.finish().map_err(bad)?;
    Ok((df, pairs))
}

/// Whether `dtype` is or holds a dictionary, which polars reads only with a feature this
/// crate does not build.
fn has_dictionary(dtype: &ArrowDataType) -> bool {
    match dtype {
        ArrowDataType::Dictionary(..) => true,
        ArrowDataType::List(f)
        | ArrowDataType::LargeList(f)
        | ArrowDataType::FixedSizeList(f, _)
        | ArrowDataType::Map(f, _) => has_dictionary(&f.dtype),
        ArrowDataType::Struct(fields) => fields.iter().any(|f| has_dictionary(&f.dtype)),
        ArrowDataType::Extension(ext) => has_dictionary(&ext.inner),
        _ => false,
    }
}

/// Bytes of values gathered before they are handed to the hasher.
const CHUNK: usize = 1 << 16;

/// The content hash of a results file: mountsweep's metadata among `pairs` (in
/// [`META_KEYS`] order) and every column of `df` in order, its name, a tag of its type and its
/// values — a string as its length and bytes, a number as its little-endian bytes (0 where
/// null), then the rows that are null. Hex, 64 digits.
pub fn digest(df: &DataFrame, pairs: &[(String, String)]) -> String {
    let mut h = blake3::Hasher::new();
    let put = |h: &mut blake3::Hasher, bytes: &[u8]| {
        h.update(&(bytes.len() as u64).to_le_bytes());
        h.update(bytes);
    };
    h.update(b"mountsweep content hash 1\0");
    for key in META_KEYS {
        if let Some((_, value)) = pairs.iter().find(|(k, _)| k == key) {
            put(&mut h, key.as_bytes());
            put(&mut h, value.as_bytes());
        }
    }
    h.update(&(df.height() as u64).to_le_bytes());
    let mut buffer = Vec::with_capacity(CHUNK + 64);
    for column in df.columns() {
        put(&mut h, column.name().as_bytes());
        hash_values(&mut h, &mut buffer, column);
    }
    h.finalize().to_hex().to_string()
}

/// A column's type tag and values into `h` (see [`digest`]); a type no results table has is
/// hashed by its tag alone.
fn hash_values(h: &mut blake3::Hasher, buffer: &mut Vec<u8>, column: &Column) {
    let mut nulls: Vec<u64> = Vec::new();
    let flush = |h: &mut blake3::Hasher, buffer: &mut Vec<u8>, force: bool| {
        if force || buffer.len() >= CHUNK {
            h.update(buffer);
            buffer.clear();
        }
    };
    macro_rules! numbers {
        ($tag:expr, $values:expr, $bytes:expr) => {{
            h.update($tag);
            for (i, v) in $values.iter().enumerate() {
                match v {
                    Some(x) => buffer.extend_from_slice(&$bytes(x)),
                    None => {
                        buffer.extend_from_slice(&$bytes(Default::default()));
                        nulls.push(i as u64);
                    }
                }
                flush(h, buffer, false);
            }
        }};
    }
    match column.dtype() {
        DataType::Float64 => numbers!(b"f64", column.f64().expect("f64"), |x: f64| x
            .to_bits()
            .to_le_bytes()),
        DataType::UInt64 => numbers!(b"u64", column.u64().expect("u64"), u64::to_le_bytes),
        DataType::UInt32 => numbers!(b"u32", column.u32().expect("u32"), u32::to_le_bytes),
        DataType::String => {
            h.update(b"str");
            for (i, v) in column.str().expect("str").iter().enumerate() {
                let s = v.unwrap_or_else(|| {
                    nulls.push(i as u64);
                    ""
                });
                buffer.extend_from_slice(&(s.len() as u64).to_le_bytes());
                buffer.extend_from_slice(s.as_bytes());
                flush(h, buffer, false);
            }
        }
        _ => {
            h.update(b"other");
        }
    }
    flush(h, buffer, true);
    h.update(&(nulls.len() as u64).to_le_bytes());
    for i in nulls {
        h.update(&i.to_le_bytes());
    }
}

/// Whether two rows of one job hold the same result: everything but the time they took and
/// their place in the plan (a design at several places has a row at each), compared in the
/// result columns both of their files have (`absent`: those either lacks, by index into
/// [`COLUMNS`](crate::sweep::row::COLUMNS); a table of an earlier version has fewer). The one rule by which resume, merge
/// and every reader of a table tell a copy of a job from a conflict.
pub fn same_result(a: &JobRow, b: &JobRow, absent: &[usize]) -> bool {
    let bits = |v: &[Option<f64>]| {
        v.iter()
            .enumerate()
            .filter(|(m, _)| !absent.contains(m))
            .map(|(_, x)| x.map(f64::to_bits))
            .collect::<Vec<_>>()
    };
    a.job_key == b.job_key
        && a.design_id == b.design_id
        && a.replicate == b.replicate
        && a.seed == b.seed
        && a.status == b.status
        && a.error == b.error
        && a.iteration == b.iteration
        && a.params
            .iter()
            .map(|x| x.to_bits())
            .eq(b.params.iter().map(|x| x.to_bits()))
        && bits(&a.metrics) == bits(&b.metrics)
}

/// Whether two rows are at the same place of the plan.
pub fn same_place(a: &JobRow, b: &JobRow) -> bool {
    a.plan_index == b.plan_index && a.sample_index == b.sample_index
}

/// Whether every row of `df` has a `job_key` of its own (false without a text `job_key`).
pub(super) fn keys_unique(df: &DataFrame) -> bool {
    let Some(keys) = df.column("job_key").ok().and_then(|c| c.str().ok()) else {
        return false;
    };
    let mut seen = std::collections::HashSet::with_capacity(df.height());
    keys.iter().all(|k| seen.insert(k))
}

/// The rows of one file with one result per job: two rows of a job with different results
/// are [`StoreError::Conflict`]; a row that repeats another at the same place is dropped (as
/// merge drops it). Returns which rows are kept, by position, and how many were dropped.
pub(super) fn one_result_per_job(
    rows: &[JobRow],
    path: &Path,
    absent: &[usize],
) -> Result<(Vec<bool>, usize), StoreError> {
    let mut keep = vec![true; rows.len()];
    let mut keys = std::collections::HashSet::with_capacity(rows.len());
    if rows.iter().all(|r| keys.insert(r.job_key.as_str())) {
        return Ok((keep, 0));
    }
    let mut first: std::collections::HashMap<&str, Vec<usize>> = Default::default();
    let mut dropped = 0;
    for (i, row) in rows.iter().enumerate() {
        let seen = first.entry(row.job_key.as_str()).or_default();
        if let Some(&j) = seen.first()
            && !same_result(&rows[j], row, absent)
        {
            return Err(StoreError::Conflict {
                key: row.job_key.clone(),
                a: path.to_path_buf(),
                b: path.to_path_buf(),
            });
        }
        if seen.iter().any(|&j| same_place(&rows[j], row)) {
            keep[i] = false;
            dropped += 1;
        } else {
            seen.push(i);
        }
    }
    Ok((keep, dropped))
}

/// How far the model a table keeps (`model_toml`) could be checked against its fingerprint.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ModelCheck {
    /// The model (with the signal it reads, if any) gives the table's fingerprint.
    Verified,
    /// The model reads a measured signal, whose file is not the one the table was made with
    /// (`why`): the model text may still be right, but cannot be checked.
    SignalUnchecked { signal: String, why: String },
}

/// Checks the model a table keeps against its fingerprint, which hashes the model file's text
/// and, for a model that reads a measured signal, the signal file's bytes (read from `path`
/// as the model names it, relative to the folder the command runs in, as the run resolved
/// it). A model text that does not give the fingerprint is [`StoreError::ModelMismatch`].
pub fn check_model(path: &Path, meta: &TableMeta) -> Result<ModelCheck, StoreError> {
    let Some(model_toml) = meta.model_toml.as_deref() else {
        return Ok(ModelCheck::Verified);
    };
    let mismatch = || StoreError::ModelMismatch {
        path: path.to_path_buf(),
        fingerprint: meta.model_fingerprint.clone(),
    };
    let signal = model_toml
        .parse::<toml::Table>()
        .map_err(|_| mismatch())?
        .get("excitation")
        .and_then(|e| e.get("frame"))
        .and_then(|f| f.get("file"))
        .and_then(|f| f.get("path"))
        .and_then(|p| p.as_str())
        .map(str::to_string);
    let Some(signal) = signal else {
        return match crate::sweep::plan::model_fingerprint(model_toml, None) {
            f if f == meta.model_fingerprint => Ok(ModelCheck::Verified),
            _ => Err(mismatch()),
        };
    };
    match std::fs::read(&signal) {
        Ok(bytes) => {
            let hash = blake3::hash(&bytes);
            if crate::sweep::plan::model_fingerprint(model_toml, Some(&hash))
                == meta.model_fingerprint
            {
                Ok(ModelCheck::Verified)
            } else {
                Ok(ModelCheck::SignalUnchecked {
                    signal,
                    why: "its bytes are not those the table was made with".into(),
                })
            }
        }
        Err(e) => Ok(ModelCheck::SignalUnchecked {
            signal,
            why: format!("it cannot be read ({e})"),
        }),
    }
}
