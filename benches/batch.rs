//! The lane-batched kernel: one full batch of paper-length jobs (524 288 steps, classic mounts,
//! spectral analysis off, seeds 1…L) on each SIMD path this CPU has, and the scalar job for
//! comparison. divan's throughput column is jobs per second; per-job cost = time / lanes.
//! Target (issue 6): per-job CPU of the batched sweep ≤ 0.35× the scalar job's. Beside it, the
//! sweep's own batch — one replicate of L designs, the same seed — with spectral analysis off
//! and on, on each path (issue 20: the analysis's cost per SIMD path).

use mountsweep::job::Simd;
use mountsweep::job::{self, JobOptions};
use mountsweep::model::{Model, ModelSource};

fn main() {
    divan::main();
}

fn paper() -> Model {
    let mut source = ModelSource::preset("paper-classic").expect("a built-in preset");
    source
        .set_arg("spectral.enabled=false")
        .expect("a valid key");
    source.build().expect("the preset is valid")
}

/// The SIMD path `name`, or none (said on stderr) when this CPU lacks it.
fn path(name: &str) -> Option<Simd> {
    let simd = Simd::available().into_iter().find(|s| s.name() == name);
    if simd.is_none() {
        eprintln!("  {name}: not on this CPU, skipped");
    }
    simd
}

#[divan::bench(sample_count = 5, sample_size = 1)]
fn scalar_job(bencher: divan::Bencher) {
    let model = paper();
    bencher
        .counter(divan::counter::ItemsCount::new(1usize))
        .bench(|| job::simulate(divan::black_box(&model), 1, JobOptions::default()));
}

#[divan::bench(args = ["avx512", "avx2", "portable"], sample_count = 5, sample_size = 1)]
fn batch_of_paper_jobs(bencher: divan::Bencher, simd: &str) {
    let Some(simd) = path(simd) else {
        return;
    };
    let model = paper();
    let jobs: Vec<(&Model, u64)> = (1..=simd.lanes() as u64).map(|s| (&model, s)).collect();
    bench_batch(bencher, simd, &jobs);
}

/// Times `jobs` as one batch on `simd`, the thread's workspace kept from one run to the next
/// as the executor keeps it.
fn bench_batch(bencher: divan::Bencher, simd: Simd, jobs: &[(&Model, u64)]) {
    let mut workspace = job::Workspace::default();
    bencher
        .counter(divan::counter::ItemsCount::new(jobs.len()))
        .bench_local(|| {
            job::run_batch_on(
                Some(simd),
                divan::black_box(jobs),
                JobOptions::default(),
                &mut workspace,
            )
        });
}

/// The sweep's batch under common random numbers: one replicate (seed 1) of L designs,
/// `mounts.k1` spread evenly over 300 … 3000 (for 8, the values of `--bench sweep`), spectral
/// analysis as `enabled` says. The jobs share their inputs, so their estimators are fed and
/// summed together.
fn designs(lanes: usize, enabled: bool) -> Vec<Model> {
    (0..lanes)
        .map(|i| {
            let mut source = ModelSource::preset("paper-classic").expect("a built-in preset");
            let k1 = 300.0 + 2700.0 * i as f64 / (lanes - 1).max(1) as f64;
            source
                .set_arg(&format!("mounts.k1={k1}"))
                .expect("a valid key");
            source
                .set_arg(&format!("spectral.enabled={enabled}"))
                .expect("a valid key");
            source.build().expect("the design is valid")
        })
        .collect()
}

fn bench_designs(bencher: divan::Bencher, simd: &str, enabled: bool) {
    let Some(simd) = path(simd) else {
        return;
    };
    let models = designs(simd.lanes(), enabled);
    let jobs: Vec<(&Model, u64)> = models.iter().map(|m| (m, 1)).collect();
    bench_batch(bencher, simd, &jobs);
}

#[divan::bench(args = ["avx512", "avx2", "portable"], sample_count = 5, sample_size = 1)]
fn batch_of_designs_spectral_off(bencher: divan::Bencher, simd: &str) {
    bench_designs(bencher, simd, false);
}

#[divan::bench(args = ["avx512", "avx2", "portable"], sample_count = 5, sample_size = 1)]
fn batch_of_designs_spectral_on(bencher: divan::Bencher, simd: &str) {
    bench_designs(bencher, simd, true);
}
