//! A results table explains itself: the columns a version adds do not break tables written
//! before them (resume and merge keep working), and the table holds the model and the sweep
//! file it was made from, which `mountsweep show` prints back.

use std::fs::File;
use std::path::Path;

use polars::prelude::*;
use polars_io::SerReader;
use polars_io::parquet::write::{KeyValueMetadata, ParquetWriter};

mod common;
use common::{mountsweep, read, text, without_time};

/// The columns this change added, which an older table lacks.
const ADDED: [&str; 3] = ["deform_rms_x_m", "deform_rms_y_m", "deform_rms_z_m"];

/// Metadata keys an older table does not have.
const NEWER_KEYS: [&str; 3] = ["model_toml", "sweep_toml", "sweep_path"];

fn sweep(dir: &Path) -> String {
    std::fs::write(
        dir.join("old.toml"),
        "name = \"old\"\nseed = 3\nreplicates = 2\n[set]\n\"solver.steps\" = 3000\n\
         \"spectral.enabled\" = false\n[[axis]]\nkey = \"mounts.k1\"\n\
         values = [620.0, 2000.0, 6200.0]\n",
    )
    .unwrap();
    "old.toml".into()
}

fn ok(out: &std::process::Output) {
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
}

/// mountsweep's key-value metadata of a Parquet file (not the Arrow schema the writer adds,
/// which a copy must not carry over to a frame of other columns).
fn metadata(path: &Path) -> Vec<(String, String)> {
    let mut reader = polars_io::parquet::read::ParquetReader::new(File::open(path).unwrap());
    reader
        .get_metadata()
        .unwrap()
        .key_value_metadata()
        .clone()
        .unwrap_or_default()
        .into_iter()
        .filter(|kv| !kv.key.starts_with("ARROW:"))
        .map(|kv| (kv.key, kv.value.unwrap_or_default()))
        .collect()
}

/// `from` as a table of the version before: without the added columns and metadata, and only
/// the rows `keep` says.
fn as_older(from: &Path, to: &Path, keep: impl Fn(usize) -> bool) {
    let df = read(from);
    let mask: BooleanChunked = (0..df.height()).map(|i| Some(keep(i))).collect();
    let mut df = without(&df.filter(&mask).unwrap(), &ADDED);
    let pairs: Vec<(String, String)> = metadata(from)
        .into_iter()
        .filter(|(k, _)| !NEWER_KEYS.contains(&k.as_str()))
        .collect();
    ParquetWriter::new(File::create(to).unwrap())
        .with_key_value_metadata(Some(KeyValueMetadata::from_static(pairs)))
        .finish(&mut df)
        .unwrap();
}

/// `df` without the columns `names`.
fn without(df: &DataFrame, names: &[&str]) -> DataFrame {
    df.drop_many(names.iter().copied())
}

fn column(df: &DataFrame, name: &str) -> Vec<Option<f64>> {
    df.column(name).unwrap().f64().unwrap().iter().collect()
}

#[test]
fn a_table_written_before_the_new_columns_resumes_and_merges() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let file = sweep(d);
    ok(&mountsweep(&["run", &file, "--out", "full.parquet"], d));
    let full = read(&d.join("full.parquet"));
    for name in ADDED {
        assert!(
            column(&full, name)
                .iter()
                .all(|v| v.is_some_and(|x| x > 0.0)),
            "{name}"
        );
    }

    // Resume onto an older table holding the first half of the jobs: the other half runs, the
    // older rows keep no value in the new columns and every other column is unchanged.
    std::fs::create_dir_all(d.join("results")).unwrap();
    as_older(
        &d.join("full.parquet"),
        &d.join("results/old.parquet"),
        |i| i < 3,
    );
    let resumed = mountsweep(&["run", &file], d);
    ok(&resumed);
    let err = text(&resumed.stderr);
    assert!(err.contains("ran 3, skipped 3"), "{err}");
    assert!(
        err.contains("3 rows come from a table written before the columns deform_rms_x_m"),
        "{err}"
    );
    let table = read(&d.join("results/old.parquet"));
    assert_eq!(
        without_time(&without(&table, &ADDED)),
        without_time(&without(&full, &ADDED))
    );
    for name in ADDED {
        let (got, want) = (column(&table, name), column(&full, name));
        assert_eq!(got[..3], [None, None, None], "{name}");
        assert_eq!(got[3..], want[3..], "{name}");
    }

    // Merging an older table with a newer one: the same jobs agree in the columns both have,
    // and the merged rows keep the newer values.
    as_older(&d.join("full.parquet"), &d.join("older.parquet"), |_| true);
    let merged = mountsweep(
        &[
            "merge",
            "older.parquet",
            "full.parquet",
            "--out",
            "merged.parquet",
        ],
        d,
    );
    ok(&merged);
    assert!(
        text(&merged.stderr).contains("6 of 6 jobs done (0 failed), 0 missing; 6 exact duplicates"),
        "{}",
        text(&merged.stderr)
    );
    assert_eq!(
        without_time(&read(&d.join("merged.parquet"))),
        without_time(&full)
    );
    // And a job whose values differ in a shared column is still a conflict.
    let mut changed = read(&d.join("older.parquet"));
    let heat: Float64Chunked = column(&changed, "heat_j")
        .into_iter()
        .map(|v| v.map(|x| x * 2.0))
        .collect();
    changed
        .with_column(heat.into_series().with_name("heat_j".into()).into())
        .unwrap();
    let pairs = metadata(&d.join("older.parquet"));
    ParquetWriter::new(File::create(d.join("changed.parquet")).unwrap())
        .with_key_value_metadata(Some(KeyValueMetadata::from_static(pairs)))
        .finish(&mut changed)
        .unwrap();
    let conflict = mountsweep(
        &[
            "merge",
            "changed.parquet",
            "full.parquet",
            "--out",
            "c.parquet",
        ],
        d,
    );
    assert_eq!(
        conflict.status.code(),
        Some(2),
        "{}",
        text(&conflict.stderr)
    );
    assert!(text(&conflict.stderr).contains("has different results"));
}
