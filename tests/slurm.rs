//! The sweep on a real Slurm: a one-node cluster started by `tests/slurm/cluster.sh` (which
//! installs Debian's Slurm and munge when missing, so it needs root), the script that
//! `mountsweep slurm` prints submitted as it is, and the merged table compared with the
//! single-machine run of the same sweep. Ignored by a plain `cargo test`; `.ci/run` runs it
//! with `--ignored`.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use polars::prelude::DataFrame;

mod common;
use common::{mountsweep, text};

/// The daemons of the test cluster, stopped when the test ends however it ends.
struct Cluster {
    dir: PathBuf,
    conf: String,
}

impl Cluster {
    fn start(dir: &Path) -> Self {
        let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/slurm/cluster.sh");
        let out = Command::new("bash")
            .args([script, "start"])
            .arg(dir)
            .output()
            .unwrap();
        let stdout = text(&out.stdout);
        assert!(
            out.status.success(),
            "cluster start failed: {}",
            text(&out.stderr)
        );
        let conf = stdout
            .lines()
            .find_map(|l| l.strip_prefix("export SLURM_CONF="))
            .expect("the start script names its slurm.conf")
            .to_string();
        Self {
            dir: dir.to_path_buf(),
            conf,
        }
    }

    fn command(&self, program: &str) -> Command {
        let mut c = Command::new(program);
        c.env("SLURM_CONF", &self.conf);
        c
    }

    /// Waits until the queue is empty (at most five minutes).
    fn drain(&self) {
        let started = Instant::now();
        loop {
            let out = self
                .command("squeue")
                .args(["-h", "-o", "%i %T %r"])
                .output()
                .unwrap();
            let queue = text(&out.stdout);
            if queue.trim().is_empty() {
                return;
            }
            // A merge whose array failed waits forever: that is the test's to cancel.
            assert!(
                started.elapsed() < Duration::from_secs(300),
                "queue stuck:\n{queue}"
            );
            std::thread::sleep(Duration::from_millis(500));
        }
    }

    /// Submits a script printed by `mountsweep slurm`; returns (array id, merge id).
    fn submit(&self, script: &str, dir: &Path) -> (String, String) {
        let path = dir.join("submit.sh");
        std::fs::write(&path, script).unwrap();
        let out = self
            .command("bash")
            .arg(&path)
            .current_dir(dir)
            .output()
            .unwrap();
        assert!(out.status.success(), "submit failed: {}", text(&out.stderr));
        let line = text(&out.stdout);
        let words: Vec<&str> = line.split_whitespace().collect();
        // "submitted array A and merge M"
        (words[2].to_string(), words[5].to_string())
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/slurm/cluster.sh");
        let _ = Command::new("bash")
            .args([script, "stop"])
            .arg(&self.dir)
            .status();
    }
}

/// A table without `elapsed_s`.
fn read(path: &Path) -> DataFrame {
    common::without_time(&common::read(path))
}

#[test]
#[ignore = "needs root and Debian's Slurm packages; .ci/run runs it"]
fn a_sharded_sweep_on_slurm_equals_the_single_machine_run() {
    let work = tempfile::tempdir().unwrap();
    let dir = work.path();
    let cluster = Cluster::start(&dir.join("cluster"));
    std::fs::write(
        dir.join("g.toml"),
        "name = \"g\"\nseed = 11\nreplicates = 24\n[set]\n\"solver.steps\" = 500000\n\
         \"spectral.nperseg\" = 2048\n[[axis]]\nkey = \"mounts.k1\"\n\
         values = [620.0, 2000.0, 6200.0, 20000.0]\n",
    )
    .unwrap();
    let single = mountsweep(
        &["run", "g.toml", "--out", "single.parquet", "--quiet"],
        dir,
    );
    assert_eq!(single.status.code(), Some(0), "{}", text(&single.stderr));
    let reference = read(&dir.join("single.parquet"));

    // The whole sweep as an array of 4 and its merge.
    let script = mountsweep(&["slurm", "g.toml", "--shards", "4"], dir);
    assert_eq!(script.status.code(), Some(0), "{}", text(&script.stderr));
    cluster.submit(&text(&script.stdout), dir);
    cluster.drain();
    let merged = read(&dir.join("results/g.parquet"));
    assert_eq!(merged.height(), 96);
    assert!(
        merged.equals_missing(&reference),
        "Slurm's table differs from the single run"
    );

    // Again from scratch as an array of 2; shard 1 is cancelled mid-run (SIGTERM), so the
    // merge never runs; `--missing` resubmits that shard alone and the table completes.
    std::fs::remove_dir_all(dir.join("results")).unwrap();
    let script = mountsweep(&["slurm", "g.toml", "--shards", "2"], dir);
    let (array, merge) = cluster.submit(&text(&script.stdout), dir);
    // Cancel once the shard's first part is on disk: the run is then provably under way, and
    // its 48 jobs are six batches of eight (one SIMD width on one CPU), so five are still to
    // run; a stopped run finishes only the batch in flight. Waiting for Slurm's RUNNING
    // instead left too little time on a fast machine.
    let task = format!("{array}_1");
    let parts = dir.join("results/g.shards/g-shard-1-of-2.parquet.parts");
    let started = Instant::now();
    while !std::fs::read_dir(&parts).is_ok_and(|mut d| {
        d.any(|e| e.is_ok_and(|e| e.file_name().to_string_lossy().ends_with(".parquet")))
    }) {
        assert!(
            started.elapsed() < Duration::from_secs(120),
            "shard 1 wrote no part"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    let cancel = cluster
        .command("scancel")
        .args(["--full", "--signal=TERM", &task])
        .status()
        .unwrap();
    assert!(cancel.success());
    // Wait for the array to finish, then drop the merge that can no longer start.
    let started = Instant::now();
    loop {
        let out = cluster
            .command("squeue")
            .args(["-h", "-j", &array, "-o", "%i"])
            .output()
            .unwrap();
        if text(&out.stdout).trim().is_empty() || started.elapsed() > Duration::from_secs(300) {
            break;
        }
        std::thread::sleep(Duration::from_millis(500));
    }
    let _ = cluster.command("scancel").arg(&merge).status();
    cluster.drain();
    assert!(
        !dir.join("results/g.parquet").exists(),
        "the merge ran after a failed shard"
    );
    assert!(
        !dir.join("results/g.shards/g-shard-1-of-2.parquet").exists(),
        "the cancelled shard finished"
    );

    let missing = mountsweep(&["slurm", "g.toml", "--shards", "2", "--missing"], dir);
    let missing = text(&missing.stdout);
    assert!(missing.contains("#SBATCH --array=1\n"), "{missing}");
    cluster.submit(&missing, dir);
    cluster.drain();
    let completed = read(&dir.join("results/g.parquet"));
    assert!(
        completed.equals_missing(&reference),
        "the resubmitted table differs"
    );
}
