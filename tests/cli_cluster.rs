//! Shards, merge, SIGTERM and the Slurm script through the binary.

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use mountsweep::sweep::store;

mod common;
use common::{mountsweep, read, text};

const SWEEP: &str = "name = \"g\"\nseed = 4\nreplicates = 3\n[set]\n\"solver.steps\" = 3000\n\
    \"spectral.nperseg\" = 1024\n[[axis]]\nkey = \"mounts.k1\"\nvalues = [620.0, 2000.0, 6200.0]\n";

fn ok(out: &std::process::Output) {
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
}

#[test]
fn shards_merge_into_the_single_machine_table() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("g.toml"), SWEEP).unwrap();
    ok(&mountsweep(
        &["run", "g.toml", "--out", "single.parquet"],
        dir.path(),
    ));
    for k in 0..2 {
        ok(&mountsweep(
            &["run", "g.toml", "--shard", &format!("{k}/4")],
            dir.path(),
        ));
    }
    // Two of four shards: the merge says which are missing, and writes what there is.
    let partial = mountsweep(
        &["merge", "results/g.shards", "--out", "partial.parquet"],
        dir.path(),
    );
    ok(&partial);
    let err = text(&partial.stderr);
    assert!(
        err.contains("5 of 9 jobs done") && err.contains("4 missing"),
        "{err}"
    );
    assert!(err.contains("shard(s) 2, 3 (of 4)"), "{err}");
    assert_eq!(read(&dir.path().join("partial.parquet")).height(), 5);
    // Shard tables hold their round-robin share: 0, 4, 8 and 1, 5.
    let s0 = read(&dir.path().join("results/g.shards/g-shard-0-of-4.parquet"));
    let idx: Vec<u64> = s0
        .column("plan_index")
        .unwrap()
        .u64()
        .unwrap()
        .iter()
        .flatten()
        .collect();
    assert_eq!(idx, [0, 4, 8]);

    for k in 2..4 {
        ok(&mountsweep(
            &["run", "g.toml", "--shard", &format!("{k}/4")],
            dir.path(),
        ));
    }
    let script = mountsweep(
        &["slurm", "g.toml", "--shards", "4", "--missing"],
        dir.path(),
    );
    ok(&script);
    assert!(script.stdout.is_empty(), "nothing left to submit");
    // Merging the parts with an extra copy of one shard drops the exact duplicates.
    std::fs::copy(
        dir.path().join("results/g.shards/g-shard-1-of-4.parquet"),
        dir.path().join("copy.parquet"),
    )
    .unwrap();
    let full = mountsweep(
        &[
            "merge",
            "results/g.shards",
            "copy.parquet",
            "--out",
            "merged.parquet",
        ],
        dir.path(),
    );
    ok(&full);
    assert!(text(&full.stderr).contains("9 of 9 jobs done"));
    assert!(text(&full.stderr).contains("2 exact duplicates dropped"));
    let merged = read(&dir.path().join("merged.parquet"))
        .drop("elapsed_s")
        .unwrap();
    let single = read(&dir.path().join("single.parquet"))
        .drop("elapsed_s")
        .unwrap();
    assert!(merged.equals_missing(&single));
    // Idempotent.
    ok(&mountsweep(
        &["merge", "results/g.shards", "--out", "again.parquet"],
        dir.path(),
    ));
    let again = read(&dir.path().join("again.parquet"))
        .drop("elapsed_s")
        .unwrap();
    assert!(again.equals_missing(&merged));
}

#[test]
fn merge_refuses_other_plans_and_conflicting_rows() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("g.toml"), SWEEP).unwrap();
    std::fs::write(dir.path().join("h.toml"), SWEEP.replace("6200.0", "9000.0")).unwrap();
    ok(&mountsweep(
        &["run", "g.toml", "--out", "a.parquet"],
        dir.path(),
    ));
    ok(&mountsweep(
        &["run", "h.toml", "--out", "b.parquet"],
        dir.path(),
    ));
    let out = mountsweep(
        &["merge", "a.parquet", "b.parquet", "--out", "m.parquet"],
        dir.path(),
    );
    assert_eq!(out.status.code(), Some(2));
    let err = text(&out.stderr);
    assert!(
        err.contains("a.parquet") && err.contains("b.parquet") && err.contains("plans"),
        "{err}"
    );
    assert!(!dir.path().join("m.parquet").exists());

    // The same plan rerun with another thread count gives equal rows; a changed value is a
    // conflict.
    ok(&mountsweep(
        &["run", "g.toml", "--out", "c.parquet", "--threads", "1"],
        dir.path(),
    ));
    ok(&mountsweep(
        &["merge", "a.parquet", "c.parquet", "--out", "m.parquet"],
        dir.path(),
    ));
    // A table without mountsweep's metadata is not a part.
    let mut df = read(&dir.path().join("c.parquet"));
    let file = std::fs::File::create(dir.path().join("plain.parquet")).unwrap();
    polars_io::parquet::write::ParquetWriter::new(file)
        .finish(&mut df)
        .unwrap();
    let out = mountsweep(
        &["merge", "a.parquet", "plain.parquet", "--out", "n.parquet"],
        dir.path(),
    );
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("plain.parquet has no mountsweep metadata"));
    // The same job with another heat, in a part of the same plan: a conflict.
    let keys = vec!["mounts.k1".to_string()];
    let mut table = store::read_table(&dir.path().join("c.parquet"), &keys).unwrap();
    table.rows[4].metrics[1] = table.rows[4].metrics[1].map(|h| h * 2.0);
    let meta = table.meta.clone();
    store::write_table(
        &dir.path().join("d.parquet"),
        &table.rows,
        &keys,
        &meta,
        store::Kind::Part,
    )
    .unwrap();
    let out = mountsweep(
        &["merge", "a.parquet", "d.parquet", "--out", "n.parquet"],
        dir.path(),
    );
    assert_eq!(out.status.code(), Some(2));
    let err = text(&out.stderr);
    assert!(
        err.contains("different results") && err.contains("d.parquet"),
        "{err}"
    );
    assert!(!dir.path().join("n.parquet").exists());
}

#[test]
fn sigterm_keeps_the_finished_jobs_and_a_rerun_completes_the_shard() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("long.toml"),
        "name = \"long\"\nreplicates = 120\n[set]\n\"solver.steps\" = 60000\n\"spectral.enabled\" = false\n",
    )
    .unwrap();
    let child = Command::new(env!("CARGO_BIN_EXE_mountsweep"))
        .args(["run", "long.toml", "--shard", "1/2", "--threads", "1"])
        .current_dir(dir.path())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let parts = dir
        .path()
        .join("results/long.shards/long-shard-1-of-2.parquet.parts");
    let started = Instant::now();
    while started.elapsed() < Duration::from_secs(60) {
        if std::fs::read_dir(&parts).map_or(0, |d| d.count()) >= 1 {
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    let pid = child.id().to_string();
    assert!(
        Command::new("kill")
            .args(["-TERM", &pid])
            .status()
            .unwrap()
            .success()
    );
    let out = child.wait_with_output().unwrap();
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("stopped by a signal"), "{err}");
    assert!(
        !dir.path()
            .join("results/long.shards/long-shard-1-of-2.parquet")
            .exists()
    );

    let rerun = mountsweep(&["run", "long.toml", "--shard", "1/2"], dir.path());
    ok(&rerun);
    assert!(
        !text(&rerun.stderr).contains("skipped 0 "),
        "{}",
        text(&rerun.stderr)
    );
    let table = read(
        &dir.path()
            .join("results/long.shards/long-shard-1-of-2.parquet"),
    );
    assert_eq!(table.height(), 60);
}

#[test]
fn the_slurm_script_has_the_array_the_options_and_the_merge() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("g.toml"), SWEEP).unwrap();
    let out = mountsweep(
        &[
            "slurm",
            "g.toml",
            "--shards",
            "8",
            "--cpus-per-task",
            "4",
            "--time",
            "01:30:00",
            "--partition",
            "short",
            "--mem",
            "4G",
            "--throttle",
            "3",
            "--account",
            "vib",
        ],
        dir.path(),
    );
    ok(&out);
    let s = text(&out.stdout);
    for needle in [
        "#SBATCH --array=0-7%3",
        "#SBATCH --cpus-per-task=4",
        "#SBATCH --time=01:30:00",
        "#SBATCH --partition=short",
        "#SBATCH --mem=4G",
        "#SBATCH --account=vib",
        "--shard \"$SLURM_ARRAY_TASK_ID/8\" --threads \"${SLURM_CPUS_PER_TASK:-1}\"",
        "--dependency=afterok:\"$array\"",
        "merge results/g.shards --out results/g.parquet",
    ] {
        assert!(s.contains(needle), "{needle} in:\n{s}");
    }
    // With some shards done, --missing lists only the others.
    ok(&mountsweep(
        &["run", "g.toml", "--shard", "0/8"],
        dir.path(),
    ));
    ok(&mountsweep(
        &["run", "g.toml", "--shard", "5/8"],
        dir.path(),
    ));
    let missing = text(
        &mountsweep(
            &["slurm", "g.toml", "--shards", "8", "--missing"],
            dir.path(),
        )
        .stdout,
    );
    assert!(
        missing.contains("#SBATCH --array=1,2,3,4,6,7\n"),
        "{missing}"
    );
    let bad = mountsweep(&["run", "g.toml", "--shard", "8/8"], dir.path());
    assert_eq!(bad.status.code(), Some(2));
}
