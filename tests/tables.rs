//! Results tables checked before they are believed, through the binary: a table another
//! program wrote with dictionary-encoded strings (the way pandas' `category` and pyarrow's
//! `dictionary_encode` store them), two rows of one job, a table of the current schema without
//! a column, a flipped bit in the footer or a page, a kept model that is not the fingerprint's,
//! rows whose indices disagree with the plan, and indices that are not defined. Each reader is
//! driven: `rank`, `show`, `sensitivity`, `merge` and `run`'s resume from the table and from
//! a part.

use std::fs::File;
use std::path::Path;
use std::process::Output;

use polars::prelude::*;
use polars_io::parquet::write::{
    KeyValueMetadata, ParquetWriter, StatisticsOptions, get_encodings,
};
use polars_parquet::write::{
    CompressionOptions, FileWriter, KeyValue, Version, WriteOptions, row_group_iter,
    schema_to_metadata_key,
};

mod common;
use common::{mountsweep, read, text, without_time};

/// Four short jobs without spectra: two designs, two replicates.
const GRID: &str = "name = \"g\"\nseed = 5\nreplicates = 2\n[set]\n\"solver.steps\" = 2000\n\
    \"spectral.enabled\" = false\n[[axis]]\nkey = \"mounts.k1\"\nvalues = [620.0, 6200.0]\n";

/// A Saltelli design of 4 base points over the damping `mounts.k1` alone (12 short jobs): the
/// natural frequencies do not depend on damping, so `f_z_hz` is the same in every design.
const SAMPLED: &str = "name = \"s\"\nseed = 3\nreplicates = 1\n[set]\n\"solver.steps\" = 2000\n\
    \"spectral.enabled\" = false\n[design]\nmethod = \"saltelli\"\nn = 4\n[[factor]]\n\
    key = \"mounts.k1\"\nrange = [620.0, 62000.0]\nscale = \"log\"\n";

fn ok(out: &Output) {
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
}

/// Asserts `out` is a refusal (exit 2) whose message holds each of `words`.
fn refused(out: &Output, words: &[&str]) {
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    for w in words {
        assert!(err.contains(w), "`{w}` in: {err}");
    }
}

/// Runs `body` as sweep `file` into `table` in `dir`.
fn run(dir: &Path, file: &str, body: &str, table: &str) {
    std::fs::write(dir.join(file), body).unwrap();
    ok(&mountsweep(
        &["run", file, "--out", table, "--quiet", "--threads", "1"],
        dir,
    ));
}

/// `pairs` with `key` set to `value` (added when absent), or removed with `None`.
fn with(mut pairs: Vec<(String, String)>, key: &str, value: Option<&str>) -> Vec<(String, String)> {
    pairs.retain(|(k, _)| k != key);
    if let Some(v) = value {
        pairs.push((key.into(), v.into()));
    }
    pairs
}

/// Writes `df` with the metadata `pairs`, its content hash made for what is written: a table
/// that passes the hash, so that only the check under test can refuse it.
fn write(path: &Path, df: &DataFrame, pairs: Vec<(String, String)>) {
    let hash = mountsweep::sweep::store::digest(df, &pairs);
    let pairs = with(pairs, "content_hash", Some(&hash));
    let mut df = df.clone();
    ParquetWriter::new(File::create(path).unwrap())
        .with_key_value_metadata(Some(KeyValueMetadata::from_static(pairs)))
        .finish(&mut df)
        .unwrap();
}

/// `ArrowDataType::Dictionary(UInt32, values)`: the type pyarrow's `dictionary_encode` and
/// pandas' `category` give a string column in the Arrow schema of the file.
fn dictionary_of(values: ArrowDataType) -> ArrowDataType {
    // SAFETY: polars does not re-export the key type (`IntegerType`), a fieldless enum whose
    // eighth variant is UInt32; the type is named by inference, its size checked by
    // `transmute`, and the value checked below.
    #[allow(clippy::missing_transmute_annotations)] // the type cannot be named here
    let key = unsafe { std::mem::transmute::<u8, _>(7u8) };
    let dtype = ArrowDataType::Dictionary(key, Box::new(values.clone()), false);
    assert_eq!(
        format!("{dtype:?}"),
        format!("Dictionary(UInt32, {values:?}, false)")
    );
    dtype
}

/// `from` written to `to` as pyarrow writes a table whose `columns` are dictionary-encoded:
/// dictionary pages, and the Arrow schema declaring those columns dictionaries; the values and
/// every key-value metadata entry (the content hash among them) unchanged.
fn dictionary_copy(from: &Path, to: &Path, columns: &[&str]) {
    let mut df = read(from);
    df.rechunk_mut();
    let schema = df.schema().to_arrow(CompatLevel::newest());
    let options = WriteOptions {
        statistics: StatisticsOptions::default(),
        version: Version::V2,
        compression: CompressionOptions::Uncompressed,
        data_page_size: None,
    };
    let encodings = get_encodings(&schema);
    let mut writer =
        FileWriter::try_new(File::create(to).unwrap(), schema.clone(), options).unwrap();
    let fields = writer.parquet_schema().fields().to_vec();
    for batch in df.iter_chunks(CompatLevel::newest(), false) {
        let rows = batch.len() as u64;
        let group = row_group_iter(batch, encodings.clone(), fields.clone(), options);
        writer.write(rows, group).unwrap();
    }
    let mut declared = schema.clone();
    for field in declared.iter_values_mut() {
        if columns.contains(&field.name.as_str()) {
            field.dtype = dictionary_of(field.dtype.clone());
        }
    }
    let mut metadata = vec![schema_to_metadata_key(&declared)];
    metadata.extend(
        common::metadata(from)
            .into_iter()
            .map(|(key, value)| KeyValue {
                key,
                value: Some(value),
            }),
    );
    writer.end(Some(metadata)).unwrap();
}

/// The message of a panic, when it has one.
fn panic_text(p: &Box<dyn std::any::Any + Send>) -> String {
    p.downcast_ref::<String>()
        .cloned()
        .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
        .unwrap_or_default()
}

#[test]
fn dictionary_encoded_strings_are_read_as_their_values_by_every_reader() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    run(d, "g.toml", GRID, "g.parquet");
    let columns = ["job_key", "design_id", "status"];
    dictionary_copy(&d.join("g.parquet"), &d.join("dict.parquet"), &columns);
    // The file is the one that made polars panic: its reader, as it stands, cannot read it.
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let plain = std::panic::catch_unwind(|| read(&d.join("dict.parquet")));
    std::panic::set_hook(hook);
    let message = panic_text(&plain.expect_err("polars reads a dictionary only with a feature"));
    assert!(message.contains("activate dtype-categorical"), "{message}");

    // rank and show: what they say of the original.
    let rank = |table: &str| {
        let out = mountsweep(&["rank", table, "--json"], d);
        ok(&out);
        text(&out.stdout)
    };
    assert_eq!(rank("dict.parquet"), rank("g.parquet"));
    let show = mountsweep(&["show", "dict.parquet", "--json"], d);
    ok(&show);
    let j: serde_json::Value = serde_json::from_slice(&show.stdout).unwrap();
    assert_eq!(j["rows"], 4);
    assert_eq!(j["status"]["ok"], 4);
    assert_eq!(j["content_hash_checked"], true);

    // merge writes the original's rows.
    ok(&mountsweep(
        &["merge", "dict.parquet", "--out", "m.parquet"],
        d,
    ));
    assert_eq!(
        without_time(&read(&d.join("m.parquet"))),
        without_time(&read(&d.join("g.parquet")))
    );

    // A resume from it runs nothing and keeps its rows; so does one from it as a part.
    std::fs::copy(d.join("dict.parquet"), d.join("r.parquet")).unwrap();
    let resumed = mountsweep(&["run", "g.toml", "--out", "r.parquet", "--quiet"], d);
    ok(&resumed);
    let parts = d.join("p.parquet.parts");
    std::fs::create_dir_all(&parts).unwrap();
    std::fs::copy(d.join("dict.parquet"), parts.join("part-0.parquet")).unwrap();
    let from_part = mountsweep(&["run", "g.toml", "--out", "p.parquet"], d);
    ok(&from_part);
    assert!(
        text(&from_part.stderr).contains("ran 0, skipped 4"),
        "{}",
        text(&from_part.stderr)
    );
    // (A table with nothing to add is left as it is: read it as mountsweep reads it.)
    for table in ["r.parquet", "p.parquet"] {
        let back = mountsweep::sweep::store::read_frame(&d.join(table)).unwrap();
        assert_eq!(
            without_time(&back.df),
            without_time(&read(&d.join("g.parquet"))),
            "{table}"
        );
    }

    // sensitivity, on a sampled table stored the same way.
    run(d, "s.toml", SAMPLED, "s.parquet");
    dictionary_copy(&d.join("s.parquet"), &d.join("sd.parquet"), &columns);
    let sensitivity = |table: &str| {
        let out = mountsweep(
            &[
                "sensitivity",
                table,
                "--sweep",
                "s.toml",
                "--json",
                "--resamples",
                "50",
            ],
            d,
        );
        ok(&out);
        text(&out.stdout)
    };
    assert_eq!(sensitivity("sd.parquet"), sensitivity("s.parquet"));
}

#[test]
fn a_dictionary_of_another_type_is_refused_naming_the_file_and_column() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    run(d, "g.toml", GRID, "g.parquet");
    // `replicate` as strings, declared a dictionary of them: not the u32 a table has.
    let mut df = read(&d.join("g.parquet"));
    let as_text = df
        .column("replicate")
        .unwrap()
        .cast(&DataType::String)
        .unwrap();
    df.with_column(as_text).unwrap();
    write(
        &d.join("t.parquet"),
        &df,
        common::metadata(&d.join("g.parquet")),
    );
    dictionary_copy(&d.join("t.parquet"), &d.join("bad.parquet"), &["replicate"]);
    for args in [
        &["rank", "bad.parquet"][..],
        &["show", "bad.parquet"],
        &["merge", "bad.parquet", "--out", "m.parquet"],
        &["run", "g.toml", "--out", "bad.parquet"],
    ] {
        refused(&mountsweep(args, d), &["bad.parquet", "`replicate`"]);
    }
}

/// The table of `GRID` (in the folder `d`) with its first row again, its `heat_j` changed by
/// `factor`, written to `name` with a matching content hash.
fn with_a_second_row(d: &Path, name: &str, factor: f64) {
    let df = read(&d.join("g.parquet"));
    let mut first = df.slice(0, 1);
    let heat = first
        .column("heat_j")
        .unwrap()
        .f64()
        .unwrap()
        .get(0)
        .unwrap();
    first
        .with_column(Column::new("heat_j".into(), [heat * factor]))
        .unwrap();
    let doubled = df.vstack(&first).unwrap();
    write(
        &d.join(name),
        &doubled,
        common::metadata(&d.join("g.parquet")),
    );
}

#[test]
fn two_results_of_one_job_are_refused_by_every_reader() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    run(d, "g.toml", GRID, "g.parquet");
    let key = read(&d.join("g.parquet"))
        .column("job_key")
        .unwrap()
        .str()
        .unwrap()
        .get(0)
        .unwrap()
        .to_string();
    with_a_second_row(d, "two.parquet", 2.0);
    let conflict = ["two.parquet", key.as_str(), "different results"];
    for args in [
        &["rank", "two.parquet"][..],
        &["show", "two.parquet"],
        &["merge", "two.parquet", "--out", "m.parquet"],
    ] {
        refused(&mountsweep(args, d), &conflict);
    }
    let before = std::fs::read(d.join("two.parquet")).unwrap();
    refused(
        &mountsweep(&["run", "g.toml", "--out", "two.parquet"], d),
        &conflict,
    );
    assert_eq!(std::fs::read(d.join("two.parquet")).unwrap(), before);

    // A part that holds another result of a job the table has: neither is dropped.
    std::fs::copy(d.join("g.parquet"), d.join("p.parquet")).unwrap();
    let parts = d.join("p.parquet.parts");
    std::fs::create_dir_all(&parts).unwrap();
    let df = read(&d.join("g.parquet"));
    let mut first = df.slice(0, 1);
    first
        .with_column(Column::new("heat_j".into(), [1.0]))
        .unwrap();
    write(
        &parts.join("part-x.parquet"),
        &first,
        common::metadata(&d.join("g.parquet")),
    );
    refused(
        &mountsweep(&["run", "g.toml", "--out", "p.parquet"], d),
        &[
            "part-x.parquet",
            "p.parquet",
            key.as_str(),
            "different results",
        ],
    );
    assert!(parts.join("part-x.parquet").exists());
    assert_eq!(read(&d.join("p.parquet")).height(), 4);

    // sensitivity: a sampled table with one job twice.
    run(d, "s.toml", SAMPLED, "s.parquet");
    let df = read(&d.join("s.parquet"));
    let mut last = df.slice(-1, 1);
    last.with_column(Column::new("heat_j".into(), [7.0]))
        .unwrap();
    write(
        &d.join("s2.parquet"),
        &df.vstack(&last).unwrap(),
        common::metadata(&d.join("s.parquet")),
    );
    refused(
        &mountsweep(&["sensitivity", "s2.parquet", "--sweep", "s.toml"], d),
        &["s2.parquet", "different results"],
    );
}

#[test]
fn an_exact_copy_of_a_row_is_counted_once_as_merge_counts_it() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    run(d, "g.toml", GRID, "g.parquet");
    with_a_second_row(d, "copy.parquet", 1.0);
    let rank = |table: &str| {
        let out = mountsweep(&["rank", table, "--json"], d);
        ok(&out);
        (text(&out.stdout), text(&out.stderr))
    };
    let (copy, note) = rank("copy.parquet");
    assert_eq!(copy, rank("g.parquet").0);
    assert!(note.contains("1 rows repeat another row"), "{note}");
    let show = mountsweep(&["show", "copy.parquet", "--json"], d);
    ok(&show);
    let j: serde_json::Value = serde_json::from_slice(&show.stdout).unwrap();
    assert_eq!(j["rows"], 4);
    let merged = mountsweep(&["merge", "copy.parquet", "--out", "m.parquet"], d);
    ok(&merged);
    assert!(
        text(&merged.stderr).contains("1 exact duplicate"),
        "{}",
        text(&merged.stderr)
    );
    let resumed = mountsweep(&["run", "g.toml", "--out", "copy.parquet"], d);
    ok(&resumed);
    assert_eq!(
        without_time(&read(&d.join("copy.parquet"))),
        without_time(&read(&d.join("g.parquet")))
    );
}

#[test]
fn a_table_of_the_current_schema_without_a_column_is_refused_an_older_one_read() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    run(d, "g.toml", GRID, "g.parquet");
    let df = read(&d.join("g.parquet")).drop("heat_mount3_j").unwrap();
    write(
        &d.join("cut.parquet"),
        &df,
        common::metadata(&d.join("g.parquet")),
    );
    for args in [
        &["rank", "cut.parquet"][..],
        &["show", "cut.parquet"],
        &["show", "cut.parquet", "--model"],
        &["merge", "cut.parquet", "--out", "m.parquet"],
        &["run", "g.toml", "--out", "cut.parquet"],
    ] {
        refused(
            &mountsweep(args, d),
            &["cut.parquet", "`heat_mount3_j` is missing", "schema 7"],
        );
    }
    // The same columns in a table that says it is of an earlier schema: read, the column
    // empty (as a table written before the column existed).
    let older = with(
        common::metadata(&d.join("g.parquet")),
        "schema_version",
        Some("6"),
    );
    write(&d.join("old.parquet"), &df, older);
    let show = mountsweep(&["show", "old.parquet", "--json"], d);
    ok(&show);
    let j: serde_json::Value = serde_json::from_slice(&show.stdout).unwrap();
    assert_eq!(j["absent_columns"], serde_json::json!(["heat_mount3_j"]));
    ok(&mountsweep(&["rank", "old.parquet"], d));
}

/// Runs `rank --json` on `table` in `d`: its stdout when it exits 0, None when it refuses with
/// exit 2 and a message; any other outcome fails the test.
fn rank_or_refusal(d: &Path, table: &str) -> Option<String> {
    let out = mountsweep(&["rank", table, "--json"], d);
    match out.status.code() {
        Some(0) => Some(text(&out.stdout)),
        Some(2) => {
            assert!(text(&out.stderr).contains(table), "{}", text(&out.stderr));
            None
        }
        other => panic!("rank exited {other:?}: {}", text(&out.stderr)),
    }
}

#[test]
fn a_flipped_bit_in_the_footer_or_a_page_is_an_error_never_a_changed_number() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    run(d, "g.toml", GRID, "g.parquet");
    let original = rank_or_refusal(d, "g.parquet").expect("the table ranks");
    let bytes = std::fs::read(d.join("g.parquet")).unwrap();
    // The footer (metadata, schema, key-value pairs) is the end of the file.
    let footer = u32::from_le_bytes(bytes[bytes.len() - 8..][..4].try_into().unwrap()) as usize;
    let footer_start = bytes.len() - 8 - footer;
    let mut refusals = 0;
    let positions: Vec<usize> = (0..40)
        .map(|i| 4 + i * (footer_start - 4) / 40)
        .chain((0..40).map(|i| footer_start + i * footer / 40))
        .collect();
    for (n, &at) in positions.iter().enumerate() {
        let mut flipped = bytes.clone();
        flipped[at] ^= 1 << (n % 8);
        std::fs::write(d.join("f.parquet"), &flipped).unwrap();
        match rank_or_refusal(d, "f.parquet") {
            Some(ranked) => assert_eq!(ranked, original, "a bit flipped at byte {at}"),
            None => refusals += 1,
        }
    }
    // Many bytes are statistics (page headers' and the footer's minimum and maximum), which
    // reading does not use: a flip there changes nothing read.
    assert!(refusals >= 10, "only {refusals} of 80 flips refused");

    // The message of a changed value, for every reader.
    let mut df = read(&d.join("g.parquet"));
    let heat: Vec<Option<f64>> = df
        .column("heat_j")
        .unwrap()
        .f64()
        .unwrap()
        .iter()
        .map(|v| v.map(|x| f64::from_bits(x.to_bits() ^ 1)))
        .collect();
    df.with_column(Column::new("heat_j".into(), heat)).unwrap();
    let kept = common::metadata(&d.join("g.parquet"));
    let mut changed = df.clone();
    ParquetWriter::new(File::create(d.join("changed.parquet")).unwrap())
        .with_key_value_metadata(Some(KeyValueMetadata::from_static(kept.clone())))
        .finish(&mut changed)
        .unwrap();
    for args in [
        &["rank", "changed.parquet"][..],
        &["show", "changed.parquet"],
        &["show", "changed.parquet", "--model"],
        &["merge", "changed.parquet", "--out", "m.parquet"],
        &["run", "g.toml", "--out", "changed.parquet"],
    ] {
        refused(&mountsweep(args, d), &["changed.parquet", "content hash"]);
    }
    // Without the hash (a table written before tables carried one) it is read, and `show`
    // says it cannot be checked.
    let mut unhashed = df;
    ParquetWriter::new(File::create(d.join("unhashed.parquet")).unwrap())
        .with_key_value_metadata(Some(KeyValueMetadata::from_static(with(
            kept,
            "content_hash",
            None,
        ))))
        .finish(&mut unhashed)
        .unwrap();
    ok(&mountsweep(&["rank", "unhashed.parquet"], d));
    let show = mountsweep(&["show", "unhashed.parquet"], d);
    ok(&show);
    assert!(
        text(&show.stdout).contains("carries no content hash"),
        "{}",
        text(&show.stdout)
    );
    let show = mountsweep(&["show", "g.parquet"], d);
    assert!(
        text(&show.stdout).contains("match the content hash"),
        "{}",
        text(&show.stdout)
    );
}

#[test]
fn the_kept_model_is_checked_against_the_fingerprint() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    run(d, "g.toml", GRID, "g.parquet");
    let kept = common::metadata(&d.join("g.parquet"));
    let model = kept
        .iter()
        .find(|(k, _)| k == "model_toml")
        .unwrap()
        .1
        .clone();
    let out = mountsweep(&["show", "g.parquet", "--model"], d);
    ok(&out);
    assert_eq!(text(&out.stdout), model);
    // One digit of the model changed, the content hash made for it: the fingerprint refuses.
    let at = model.find(|c: char| c.is_ascii_digit()).unwrap();
    let digit = if &model[at..=at] == "1" { "2" } else { "1" };
    let changed = format!("{}{digit}{}", &model[..at], &model[at + 1..]);
    write(
        &d.join("m.parquet"),
        &read(&d.join("g.parquet")),
        with(kept, "model_toml", Some(&changed)),
    );
    let out = mountsweep(&["show", "m.parquet", "--model"], d);
    refused(&out, &["m.parquet", "model fingerprint"]);
    assert!(out.stdout.is_empty());
}

/// The table of `SAMPLED` (in the folder `d`) with `column` of rows `i` and `j` swapped, written to
/// `to` with a matching content hash.
fn swapped(d: &Path, column: &str, i: usize, j: usize, to: &str) {
    let mut df = read(&d.join("s.parquet"));
    let mut values: Vec<Option<u64>> = df.column(column).unwrap().u64().unwrap().iter().collect();
    values.swap(i, j);
    df.with_column(Column::new(column.into(), values)).unwrap();
    write(&d.join(to), &df, common::metadata(&d.join("s.parquet")));
}

#[test]
fn sensitivity_refuses_rows_whose_indices_disagree_with_the_plan() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    run(d, "s.toml", SAMPLED, "s.parquet");
    ok(&mountsweep(
        &["sensitivity", "s.parquet", "--sweep", "s.toml"],
        d,
    ));
    for column in ["sample_index", "plan_index"] {
        swapped(d, column, 1, 2, "x.parquet");
        refused(
            &mountsweep(&["sensitivity", "x.parquet", "--sweep", "s.toml"], d),
            &["x.parquet", "disagree with the plan"],
        );
    }
}

#[test]
fn indices_that_are_not_defined_are_printed_as_undefined() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    run(d, "s.toml", SAMPLED, "s.parquet");
    let args = [
        "sensitivity",
        "s.parquet",
        "--sweep",
        "s.toml",
        "--metric",
        "f_z_hz",
    ];
    let out = mountsweep(&args, d);
    ok(&out);
    let printed = text(&out.stdout);
    assert!(!printed.contains("0.0000 ± 0.0000"), "{printed}");
    let row = printed
        .lines()
        .find(|l| l.trim_start().starts_with("mounts.k1"))
        .unwrap();
    assert_eq!(row.matches("undefined").count(), 2, "{printed}");
    assert!(
        printed.contains("Σ S1 = undefined: the metric does not vary"),
        "{printed}"
    );
    assert!(!printed.contains("convergence:"), "{printed}");
    let out = mountsweep(&[&args[..], &["--json"]].concat(), d);
    ok(&out);
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let m = &j["metrics"]["f_z_hz"];
    for key in ["S1", "S1_conf", "ST", "ST_conf"] {
        assert_eq!(m[key], serde_json::json!([null]), "{key}: {m}");
    }
    assert_eq!(m["S1_interval"], serde_json::json!([[null, null]]));
    assert_eq!(m["convergence"], serde_json::Value::Null);
    // heat_j varies with damping: defined.
    let out = mountsweep(&args[..4], d);
    ok(&out);
    assert!(
        !text(&out.stdout).contains("undefined"),
        "{}",
        text(&out.stdout)
    );

    // One base point: an index, but no interval.
    let one = SAMPLED
        .replace("n = 4", "n = 1")
        .replace("name = \"s\"", "name = \"one\"");
    run(d, "one.toml", &one, "one.parquet");
    let out = mountsweep(&["sensitivity", "one.parquet", "--sweep", "one.toml"], d);
    ok(&out);
    let printed = text(&out.stdout);
    let row = printed
        .lines()
        .find(|l| l.trim_start().starts_with("mounts.k1"))
        .unwrap();
    assert_eq!(row.matches("± undefined").count(), 2, "{printed}");
    assert!(!printed.contains("± 0.0000"), "{printed}");
}
