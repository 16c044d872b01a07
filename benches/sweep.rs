//! A whole sweep through the executor, into a temporary folder, at 1 and 2 threads:
//! 16 paper-length jobs (classic and hydraulic mounts, 8 replicates, spectral analysis on), and
//! 64 paper-length jobs with spectral analysis off and on, and the same under a road (its
//! analysis band-limited, or over the full band) and with the truck coupled (kind
//! `vehicle`), and 100 000 short jobs. Targets (issues 4 and 6): 2 threads ≥ 1.9× the
//! throughput of 1; the engine's own time (the job keys, the parts, the table) under 2 % of
//! the jobs' compute for paper-length jobs and under 5 % for jobs of 2000 steps — printed
//! after each run; per-job CPU of the 64 on one thread ≤ 0.35× the scalar job's
//! (benches/batch.rs).

mod common;

use common::PAPER_64;

fn main() {
    divan::main();
}

const PAPER: &str = "name = \"bench\"\nbase = \"paper-classic\"\nseed = 2026\nreplicates = 8\n\
    [[axis]]\nzip = { \"mounts.k1\" = [620.0, 62000.0], \"mounts.k2\" = [1.0, 100.0] }\n";

#[divan::bench(args = [1, 2], sample_count = 3, sample_size = 1)]
fn paper_sweep_16_jobs(bencher: divan::Bencher, threads: usize) {
    sweep_bench(bencher, PAPER, threads);
}

/// The same 64 jobs with spectral analysis on (issue 20: at most 1.4× the time with it off).
#[divan::bench(args = [1, 2], sample_count = 3, sample_size = 1)]
fn paper_sweep_64_jobs_spectral_on(bencher: divan::Bencher, threads: usize) {
    sweep_bench(bencher, &common::with_spectral(PAPER_64), threads);
}

/// The same 64 jobs with spectral analysis on and every job's excitation its own
/// (`seed_scope = "independent"`): no two jobs of a batch share an input.
#[divan::bench(args = [1], sample_count = 3, sample_size = 1)]
fn paper_sweep_64_jobs_spectral_on_independent(bencher: divan::Bencher, threads: usize) {
    let text = common::with_spectral(PAPER_64).replace(
        "replicates = 8\n",
        "replicates = 8\nseed_scope = \"independent\"\n",
    );
    sweep_bench(bencher, &text, threads);
}

#[divan::bench(args = [1, 2], sample_count = 3, sample_size = 1)]
fn paper_sweep_64_jobs_spectral_off(bencher: divan::Bencher, threads: usize) {
    sweep_bench(bencher, PAPER_64, threads);
}

/// The 64 jobs under a class C road at 60 km/h, whose analysis is band-limited by default
/// (47 Hz, decimation by 32).
#[divan::bench(args = [1, 2], sample_count = 3, sample_size = 1)]
fn road_sweep_64_jobs_spectral_on(bencher: divan::Bencher, threads: usize) {
    sweep_bench(bencher, &road(&common::with_spectral(PAPER_64)), threads);
}

/// The same road jobs analysed over the full band, as before `spectral.band_hz`.
#[divan::bench(args = [1, 2], sample_count = 3, sample_size = 1)]
fn road_sweep_64_jobs_spectral_full_band(bencher: divan::Bencher, threads: usize) {
    let text = PAPER_64.replace("= false", "= true\n\"spectral.band_hz\" = 5000.0");
    sweep_bench(bencher, &road(&text), threads);
}

#[divan::bench(args = [1, 2], sample_count = 3, sample_size = 1)]
fn road_sweep_64_jobs_spectral_off(bencher: divan::Bencher, threads: usize) {
    sweep_bench(bencher, &road(PAPER_64), threads);
}

/// The same 64 jobs with the truck coupled (kind `vehicle`): the frame and wheels are states
/// of the step; what the truck costs over `road` is the difference.
#[divan::bench(args = [1, 2], sample_count = 3, sample_size = 1)]
fn vehicle_sweep_64_jobs_spectral_off(bencher: divan::Bencher, threads: usize) {
    sweep_bench(
        bencher,
        &road(PAPER_64).replace("\"road\"", "\"vehicle\""),
        threads,
    );
}

/// 100 000 jobs of 2000 steps (100 × 125 designs, 8 replicates, spectral analysis off), where
/// the executor's own work weighs most: its time under 5 % of the jobs' compute (printed after
/// each run). Run through the library, without the binary's allocator setting.
#[divan::bench(args = [2], sample_count = 3, sample_size = 1)]
fn short_jobs_100_000_of_2000_steps(bencher: divan::Bencher, threads: usize) {
    sweep_bench(bencher, SHORT_JOBS, threads);
}

const SHORT_JOBS: &str = "name = \"short\"\nbase = \"paper-classic\"\nseed = 7\nreplicates = 8\n\
    [set]\n\"solver.steps\" = 2000\n\"spectral.enabled\" = false\n\
    [[axis]]\nkey = \"mounts.c1\"\nlinspace = [0.8e6, 2.0e6, 100]\n\
    [[axis]]\nkey = \"mounts.k1\"\nlinspace = [620.0, 62000.0, 125]\n";

fn road(text: &str) -> String {
    text.replace("[set]\n", "[set]\n\"excitation.frame.kind\" = \"road\"\n")
}

fn sweep_bench(bencher: divan::Bencher, text: &str, threads: usize) {
    let plan = common::plan(text);
    let dir = tempfile::tempdir().expect("a temporary folder");
    bencher.bench_local(|| {
        let s = common::run(&plan, dir.path(), threads);
        eprintln!(
            "  {} jobs, {threads} thread(s): {:.2} jobs/s, {:.1} ms CPU per job, engine {:.3} s = {:.2} % of {:.2} s compute",
            s.ran,
            s.ran as f64 / s.wall_s,
            1e3 * s.compute_s / s.ran as f64,
            s.engine_s,
            100.0 * s.engine_s / s.compute_s,
            s.compute_s
        );
        s
    });
}
