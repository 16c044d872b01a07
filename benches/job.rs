//! One paper-length job (524 288 RK4 steps) of each preset, seeded, with spectral analysis off
//! and on. Targets: ≤ 0.17 s per job off on one core of the reference machine (issue 2);
//! on costs at most 10 % more (issue 3).

use mountsweep::job::{self, JobOptions};
use mountsweep::model::{Model, ModelSource};

fn main() {
    divan::main();
}

fn paper(preset: &str, spectral: bool) -> Model {
    let mut source = ModelSource::preset(preset).expect("a built-in preset");
    source
        .set_arg(&format!("spectral.enabled={spectral}"))
        .expect("a valid key");
    source.build().expect("the presets are valid")
}

#[divan::bench(args = ["paper-classic", "paper-hydraulic"], sample_count = 10, sample_size = 1)]
fn paper_job(bencher: divan::Bencher, preset: &str) {
    let model = paper(preset, false);
    bencher.bench(|| job::simulate(divan::black_box(&model), 2026, JobOptions::default()));
}

#[divan::bench(args = ["paper-classic", "paper-hydraulic"], sample_count = 10, sample_size = 1)]
fn paper_job_with_spectra(bencher: divan::Bencher, preset: &str) {
    let model = paper(preset, true);
    bencher.bench(|| job::simulate(divan::black_box(&model), 2026, JobOptions::default()));
}
