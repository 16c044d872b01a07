//! A whole sweep through the executor: 16 paper-length jobs (classic and hydraulic mounts,
//! 8 replicates, spectral analysis on) at 1 and 2 threads, into a temporary folder. Targets
//! (issue 4): 2 threads ≥ 1.9× the throughput of 1; the engine's own time (planning, hashing,
//! writing) under 2 % of the jobs' compute — printed after each run.

use std::path::Path;

use mountsweep::sweep::{self, Plan, RunOptions, SweepFile};

fn main() {
    divan::main();
}

const PAPER: &str = "name = \"bench\"\nbase = \"paper-classic\"\nseed = 2026\nreplicates = 8\n\
    [[axis]]\nzip = { \"mounts.k1\" = [620.0, 62000.0], \"mounts.k2\" = [1.0, 100.0] }\n";

#[divan::bench(args = [1, 2], sample_count = 3, sample_size = 1)]
fn paper_sweep_16_jobs(bencher: divan::Bencher, threads: usize) {
    let file = SweepFile::parse(Path::new("bench.toml"), PAPER).expect("a valid sweep");
    let plan = Plan::expand(file).expect("a valid plan");
    let dir = tempfile::tempdir().expect("a temporary folder");
    bencher.bench_local(|| {
        let options = RunOptions {
            out: dir.path().join("bench.parquet"),
            threads,
            fresh: true,
            max_fails: None,
            quiet: true,
            shard: None,
            interrupt: None,
        };
        let s = sweep::run(&plan, &options).expect("the sweep runs");
        eprintln!(
            "  {threads} thread(s): {:.2} jobs/s, engine {:.3} s = {:.2} % of {:.2} s compute",
            s.ran as f64 / s.wall_s,
            s.engine_s,
            100.0 * s.engine_s / s.compute_s,
            s.compute_s
        );
        s
    });
}
