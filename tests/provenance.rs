//! A results table explains itself: the columns a version adds do not break tables written
//! before them (resume and merge keep working), and the table holds the model and the sweep
//! file it was made from, which `mountsweep show` prints back.

use std::fs::File;
use std::path::Path;

use polars::prelude::*;
use polars_io::parquet::write::{KeyValueMetadata, ParquetWriter};

mod common;
use common::{mountsweep, read, text, without_time};

/// The columns this change added, which an older table lacks.
const ADDED: [&str; 3] = ["deform_rms_x_m", "deform_rms_y_m", "deform_rms_z_m"];

/// Metadata keys an older table does not have.
const NEWER_KEYS: [&str; 4] = ["model_toml", "sweep_toml", "sweep_path", "content_hash"];

/// The schema an older table says it is of: one before the current, whose tables may lack
/// the current one's columns (a table of the current schema without one is refused).
const OLDER_SCHEMA: &str = "6";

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

/// `from` as a table of the version before: without the added columns and metadata, and only
/// the rows `keep` says.
fn as_older(from: &Path, to: &Path, keep: impl Fn(usize) -> bool) {
    let df = read(from);
    let mask: BooleanChunked = (0..df.height()).map(|i| Some(keep(i))).collect();
    let mut df = without(&df.filter(&mask).unwrap(), &ADDED);
    let pairs: Vec<(String, String)> = common::metadata(from)
        .into_iter()
        .filter(|(k, _)| !NEWER_KEYS.contains(&k.as_str()))
        .map(|(k, v)| match k.as_str() {
            "schema_version" => (k, OLDER_SCHEMA.to_string()),
            _ => (k, v),
        })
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
    let pairs = common::metadata(&d.join("older.parquet"));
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

/// A sweep whose `[set]` touches every kind of value a model file holds: numbers, a
/// per-mount table, lists, a per-mount list, a run-up, a table of points.
const SET: &str = "[set]
\"solver.steps\" = 3000
\"spectral.enabled\" = false
\"mounts.1.z.k1\" = 700.0
\"mounts.x.c1\" = 1.1e6
\"engine.speed_rpm\" = [1200.0, 1500.0]
\"excitation.frame.kind\" = \"psd\"
\"excitation.frame.psd.z0\" = [[2.0, 0.05], [100.0, 0.02]]
\"excitation.frame.psd.roll0\" = [[2.0, 0.1], [50.0, 0.1]]
\"thermal.alpha\" = 20.0
\"thermal.area\" = [0.02, 0.02, 0.03, 0.03]
\"thermal.heat_capacity\" = 600.0
\"thermal.ambient_c\" = 35.0
";

fn plan_of(dir: &Path, name: &str, text: &str) -> mountsweep::Plan {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    mountsweep::Plan::expand(mountsweep::SweepFile::load(&path).unwrap()).unwrap()
}

/// The model a plan keeps, written as a model file and used as the base of the same sweep,
/// gives the same fingerprint and the same plan.
fn round_trip(dir: &Path, base: &str, set: &str) {
    let axis = "[[axis]]\nkey = \"mounts.k1\"\nvalues = [620.0, 6200.0]\n";
    let original = plan_of(
        dir,
        "original.toml",
        &format!("name = \"r\"\nbase = \"{base}\"\n{set}{axis}"),
    );
    std::fs::write(dir.join("model.toml"), original.model_toml()).unwrap();
    // With the [set] again (it changes nothing now) and without it.
    for again in [set, ""] {
        let copy = plan_of(
            dir,
            "copy.toml",
            &format!("name = \"r\"\nbase = \"model.toml\"\n{again}{axis}"),
        );
        assert_eq!(copy.model_toml(), original.model_toml(), "{base}");
        assert_eq!(copy.fingerprint(), original.fingerprint(), "{base}");
        assert_eq!(copy.plan_hash(), original.plan_hash(), "{base}");
    }
}

#[test]
fn the_kept_model_reads_back_to_the_same_fingerprint_for_every_preset_and_set() {
    let dir = tempfile::tempdir().unwrap();
    // The presets whose mounts the time integration carries (the others are refused by a
    // sweep until it does).
    let kelvin = mountsweep::model::PRESETS.into_iter().filter(|p| {
        let model = mountsweep::model::ModelSource::preset(p)
            .unwrap()
            .build()
            .unwrap();
        model.time_domain_problem().is_none()
    });
    for preset in kelvin {
        round_trip(dir.path(), preset, "");
        round_trip(dir.path(), preset, SET);
    }
    // A road and a sine: the other tables of the frame.
    round_trip(
        dir.path(),
        "paper-hydraulic",
        "[set]\n\"solver.steps\" = 3000\n\"spectral.enabled\" = false\n\
         \"excitation.frame.kind\" = \"road\"\n\
         \"excitation.frame.road.class\" = \"D\"\n\"excitation.frame.road.speed_kmh\" = 80.0\n\
         \"body.products\" = [1.0, -2.0, 0.5]\n\"torque.enabled\" = false\n",
    );
    round_trip(
        dir.path(),
        "paper-classic",
        "[set]\n\"solver.steps\" = 3000\n\"spectral.nperseg\" = 1024\n\
         \"excitation.frame.kind\" = \"sine\"\n\
         \"excitation.frame.frequencies_hz\" = [0, 0, 8.5, 0, 0, 0]\n\
         \"excitation.frame.amplitudes\" = [0, 0, 0.001, 0, 0, 0]\n\"mounts.3.k2\" = 3\n",
    );
}

#[test]
fn the_table_holds_its_model_and_sweep_file_and_show_prints_them_back() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let text_of_sweep = format!(
        "name = \"kept\"  # a comment, kept too\nseed = 9\nreplicates = 2\n{SET}\
         [[axis]]\nkey = \"mounts.z.c1\"\nvalues = [1.0e6, 1.5e6]\n"
    );
    std::fs::write(d.join("kept.toml"), &text_of_sweep).unwrap();
    ok(&mountsweep(&["run", "kept.toml", "--shard", "0/2"], d));
    ok(&mountsweep(&["run", "kept.toml", "--shard", "1/2"], d));
    ok(&mountsweep(
        &[
            "merge",
            "results/kept.shards",
            "--out",
            "results/kept.parquet",
        ],
        d,
    ));
    let table = "results/kept.parquet";
    let meta: std::collections::HashMap<String, String> =
        common::metadata(&d.join(table)).into_iter().collect();
    let plan = plan_of(d, "kept.toml", &text_of_sweep);
    assert_eq!(meta["model_toml"], plan.model_toml());
    assert_eq!(meta["sweep_toml"], text_of_sweep);
    assert_eq!(meta["sweep_path"], "kept.toml");
    assert_eq!(meta["model_fingerprint"], plan.fingerprint());

    // Printed back exactly.
    let sweep_back = mountsweep(&["show", table, "--sweep"], d);
    ok(&sweep_back);
    assert_eq!(text(&sweep_back.stdout), text_of_sweep);
    let model_back = mountsweep(&["show", table, "--model"], d);
    ok(&model_back);
    assert_eq!(text(&model_back.stdout), plan.model_toml());
    assert!(text(&model_back.stdout).contains("ambient_c = 35.0"));

    // Without the files it came from: the printed sweep with the printed model as its base is
    // the same plan of the same model, so running it onto the table runs nothing.
    let elsewhere = tempfile::tempdir().unwrap();
    let e = elsewhere.path();
    std::fs::write(e.join("model.toml"), text(&model_back.stdout)).unwrap();
    std::fs::write(
        e.join("kept.toml"),
        format!("base = \"model.toml\"\n{}", text(&sweep_back.stdout)),
    )
    .unwrap();
    std::fs::create_dir_all(e.join("results")).unwrap();
    std::fs::copy(d.join(table), e.join(table)).unwrap();
    let rerun = mountsweep(&["run", "kept.toml"], e);
    ok(&rerun);
    assert!(
        text(&rerun.stderr).contains("ran 0, skipped 4"),
        "{}",
        text(&rerun.stderr)
    );
    let simulate = mountsweep(
        &[
            "simulate",
            "--model",
            "model.toml",
            "--set",
            "mounts.z.c1=1.5e6",
            "--seed",
            &read(&e.join(table))
                .column("seed")
                .unwrap()
                .u64()
                .unwrap()
                .get(3)
                .unwrap()
                .to_string(),
            "--json",
        ],
        e,
    );
    ok(&simulate);
    let j: serde_json::Value = serde_json::from_slice(&simulate.stdout).unwrap();
    let heat = read(&e.join(table))
        .column("heat_j")
        .unwrap()
        .f64()
        .unwrap()
        .get(3);
    assert_eq!(
        j["heat_j"].as_f64(),
        heat,
        "row 3 reproduced from the kept model"
    );

    // The summary and the JSON.
    let summary = mountsweep(&["show", table], d);
    ok(&summary);
    let s = text(&summary.stdout);
    let schema = format!("schema {}", mountsweep::sweep::SCHEMA_VERSION);
    for want in [
        "4 rows (4 ok, 0 diverged, 0 error) of a plan of 4 jobs, shard 0/1",
        &schema,
        plan.fingerprint(),
        "parameters: mounts.z.c1",
        "made by the sweep file kept.toml",
    ] {
        assert!(s.contains(want), "{want}: {s}");
    }
    let json = mountsweep(&["show", table, "--json"], d);
    ok(&json);
    let j: serde_json::Value = serde_json::from_slice(&json.stdout).unwrap();
    assert_eq!(j["rows"], 4);
    assert_eq!(j["status"]["ok"], 4);
    assert_eq!(j["model_toml"].as_str(), Some(plan.model_toml()));
    assert_eq!(j["sweep_toml"].as_str(), Some(text_of_sweep.as_str()));
    assert_eq!(j["parameters"], serde_json::json!(["mounts.z.c1"]));
    assert_eq!(j["absent_columns"], serde_json::json!([]));
}

#[test]
fn an_older_table_says_it_holds_no_model_and_a_rerun_adds_it() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let file = sweep(d);
    ok(&mountsweep(&["run", &file, "--out", "full.parquet"], d));
    std::fs::create_dir_all(d.join("results")).unwrap();
    as_older(
        &d.join("full.parquet"),
        &d.join("results/old.parquet"),
        |_| true,
    );
    let table = "results/old.parquet";
    for flag in ["--model", "--sweep"] {
        let out = mountsweep(&["show", table, flag], d);
        assert_eq!(out.status.code(), Some(2), "{flag}");
        let err = text(&out.stderr);
        assert!(err.contains("before tables kept"), "{err}");
        assert!(
            err.contains("mountsweep run SWEEP --out results/old.parquet"),
            "{err}"
        );
    }
    let summary = text(&mountsweep(&["show", table], d).stdout);
    assert!(summary.contains("lacks (written before they existed): deform_rms_x_m"));
    assert!(summary.contains("does not hold its model or sweep file"));

    // Nothing to run, but the table is written again with what it was made from.
    let rerun = mountsweep(&["run", &file], d);
    ok(&rerun);
    assert!(text(&rerun.stderr).contains("ran 0, skipped 6"));
    let back = mountsweep(&["show", table, "--sweep"], d);
    ok(&back);
    assert_eq!(
        text(&back.stdout),
        std::fs::read_to_string(d.join(&file)).unwrap()
    );

    // Another program's file, a missing one: exit 2, naming it.
    let mut df = read(&d.join("full.parquet"));
    ParquetWriter::new(File::create(d.join("plain.parquet")).unwrap())
        .finish(&mut df)
        .unwrap();
    for (path, want) in [
        ("plain.parquet", "no mountsweep metadata"),
        ("missing.parquet", "cannot read missing.parquet"),
    ] {
        let out = mountsweep(&["show", path], d);
        assert_eq!(out.status.code(), Some(2), "{path}");
        assert!(text(&out.stderr).contains(want), "{}", text(&out.stderr));
    }
}
