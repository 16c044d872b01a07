//! Shards, merge, SIGTERM and the Slurm script through the binary.

use std::collections::{HashMap, HashSet};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use mountsweep::sweep::{JobRow, store};

mod common;
use common::{mountsweep, read, text};

const SWEEP: &str = "name = \"g\"\nseed = 4\nreplicates = 3\n[set]\n\"solver.steps\" = 3000\n\
    \"spectral.nperseg\" = 1024\n[[axis]]\nkey = \"mounts.k1\"\nvalues = [620.0, 2000.0, 6200.0]\n";

/// 800 jobs of 2 s of model time: shards of 8 run 100 jobs each, a fraction of a second and a
/// few parts apiece.
const RACE: &str = "name = \"r\"\nseed = 4\nreplicates = 80\n[set]\n\"solver.steps\" = 20000\n\
    \"spectral.enabled\" = false\n[[axis]]\nkey = \"mounts.k1\"\nlinspace = [620.0, 6200.0, 10]\n";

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

/// Issue 14: `merge` run over and over while a shard runs — writing parts, then folding them
/// into its table and removing them — always succeeds, never doubles a job, never loses a row
/// an earlier merge had, and once the shard is done gives the single-machine table.
///
/// The race is a merge that lists the shard's parts, the shard removing them (its table is
/// written), and the merge then reading them. A merge reads its files in path order: the seven
/// finished shards under `results/` first, the running shard's parts (under `z/`) last, which
/// keeps that window open for much of each merge. Whether a round hits it is up to the
/// scheduler, so rounds repeat until three merges said they read the folders again, or for at
/// most 40 rounds (the test then passes without having seen the race, and says so).
#[test]
fn merges_racing_a_finishing_shard_lose_and_double_no_row() {
    const SHARDS: u64 = 8;
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("r.toml"), RACE).unwrap();
    ok(&mountsweep(
        &["run", "r.toml", "--out", "single.parquet", "--quiet"],
        d,
    ));
    for k in 1..SHARDS {
        ok(&mountsweep(
            &[
                "run",
                "r.toml",
                "--shard",
                &format!("{k}/{SHARDS}"),
                "--quiet",
            ],
            d,
        ));
    }
    let keys = vec!["mounts.k1".to_string()];
    let rows_of = |path: &str| -> Vec<JobRow> {
        let table = store::read_table(&d.join(path), &keys)
            .unwrap_or_else(|e| panic!("{path} is not a readable results table: {e}"));
        table
            .rows
            .into_iter()
            .map(|mut r| {
                // The one column allowed to differ between runs.
                r.elapsed_s = 0.0;
                r
            })
            .collect()
    };
    let single: HashMap<String, JobRow> = rows_of("single.parquet")
        .into_iter()
        .map(|r| (r.job_key.clone(), r))
        .collect();
    assert_eq!(single.len(), 800);
    let finished: HashSet<String> = (1..SHARDS)
        .flat_map(|k| rows_of(&format!("results/r.shards/r-shard-{k}-of-{SHARDS}.parquet")))
        .map(|r| r.job_key)
        .collect();
    assert_eq!(finished.len(), 700);

    std::fs::create_dir_all(d.join("m")).unwrap();
    let (mut rounds, mut merges, mut raced) = (0, 0, 0);
    while raced < 3 && rounds < 40 {
        rounds += 1;
        // Each round's shard 0 writes a table of its own, beside nothing.
        let folder = format!("z/{rounds}");
        std::fs::create_dir_all(d.join(&folder)).unwrap();
        let table = format!("{folder}/r-shard-0-of-{SHARDS}.parquet");
        let mut shard = Command::new(env!("CARGO_BIN_EXE_mountsweep"))
            .args(["run", "r.toml", "--shard", &format!("0/{SHARDS}")])
            .args(["--threads", "1", "--quiet", "--out", &table])
            .current_dir(d)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let mut outputs = Vec::new();
        loop {
            let exited = shard.try_wait().unwrap().is_some();
            let merged = format!("m/{rounds}-{}.parquet", outputs.len());
            let m = mountsweep(&["merge", "results/r.shards", &folder, "--out", &merged], d);
            let err = text(&m.stderr);
            // Not 101 (a panic), not 1 (a file gone), not 2: one finishing shard is no reason
            // to give up.
            assert_eq!(
                m.status.code(),
                Some(0),
                "merge {merged} while shard 0 ran: {err}"
            );
            raced += usize::from(err.contains("read the folders again"));
            outputs.push(merged);
            if exited {
                break;
            }
        }
        merges += outputs.len();
        let run = shard.wait_with_output().unwrap();
        assert_eq!(run.status.code(), Some(0), "{}", text(&run.stderr));

        // Every merge: a table of ours, each job once with the single run's values, all of
        // the finished shards, and at least the running shard's rows the merge before had.
        let mut before: HashSet<String> = HashSet::new();
        let mut last = HashSet::new();
        for merged in &outputs {
            let mut here = HashSet::new();
            for row in rows_of(merged) {
                assert!(
                    here.insert(row.job_key.clone()),
                    "{merged}: job {} twice",
                    row.job_key
                );
                assert_eq!(
                    single.get(&row.job_key),
                    Some(&row),
                    "{merged}: a row unlike the single run's"
                );
            }
            assert!(
                finished.is_subset(&here),
                "{merged} lost rows of a finished shard"
            );
            let racing: HashSet<String> = here.difference(&finished).cloned().collect();
            assert!(
                before.is_subset(&racing),
                "{merged} lost {} rows of shard 0 that the merge before it had",
                before.difference(&racing).count()
            );
            before = racing;
            last = here;
        }
        // The last merge started after the shard had exited: every job, once.
        assert_eq!(last.len(), single.len(), "{}", outputs.last().unwrap());
        let merged = read(&d.join(outputs.last().unwrap()))
            .drop("elapsed_s")
            .unwrap();
        let whole = read(&d.join("single.parquet")).drop("elapsed_s").unwrap();
        assert!(merged.equals_missing(&whole));
    }
    eprintln!(
        "{rounds} rounds, {merges} merges while shard 0 ran; {raced} of them read the folders \
         again after a part vanished{}",
        if raced == 0 {
            " (the race was not hit: this run checked no vanished part)"
        } else {
            ""
        }
    );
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
    // A shard's table cut short is not taken for done by its row count: refused, named, kept.
    let shard = dir.path().join("results/g.shards/g-shard-5-of-8.parquet");
    let whole = std::fs::read(&shard).unwrap();
    std::fs::write(&shard, &whole[..whole.len() / 2]).unwrap();
    let cut = mountsweep(
        &["slurm", "g.toml", "--shards", "8", "--missing"],
        dir.path(),
    );
    let err = text(&cut.stderr);
    assert_eq!(cut.status.code(), Some(2), "{err}");
    assert!(
        err.contains("g-shard-5-of-8.parquet") && err.contains("shard 5 of 8"),
        "{err}"
    );
    assert_eq!(std::fs::read(&shard).unwrap().len(), whole.len() / 2);
    let bad = mountsweep(&["run", "g.toml", "--shard", "8/8"], dir.path());
    assert_eq!(bad.status.code(), Some(2));
}
