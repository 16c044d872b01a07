//! The lane-batched kernel: one full batch of paper-length jobs (524 288 steps, classic mounts,
//! spectral analysis off, seeds 1…L) on each SIMD path this CPU has, and the scalar job for
//! comparison. divan's throughput column is jobs per second; per-job cost = time / lanes.
//! Target (issue 6): per-job CPU of the batched sweep ≤ 0.35× the scalar job's.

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

fn path(name: &str) -> Option<Simd> {
    Simd::available().into_iter().find(|s| s.name() == name)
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
        eprintln!("  {simd}: not on this CPU, skipped");
        return;
    };
    let model = paper();
    let jobs: Vec<(&Model, u64)> = (1..=simd.lanes() as u64).map(|s| (&model, s)).collect();
    let mut workspace = job::Workspace::default();
    bencher
        .counter(divan::counter::ItemsCount::new(jobs.len()))
        .bench_local(|| {
            job::run_batch_on(
                Some(simd),
                divan::black_box(&jobs),
                JobOptions::default(),
                &mut workspace,
            )
        });
}
