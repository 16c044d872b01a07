//! One paper-length job (524 288 RK4 steps) of each preset, spectral analysis off, seeded.
//! Target (issue 2): ≤ 0.17 s per job on one core of the reference machine.

use mountsweep::job::{self, JobOptions};
use mountsweep::model::{Model, ModelSource};

fn main() {
    divan::main();
}

fn paper(preset: &str) -> Model {
    let mut source = ModelSource::preset(preset).expect("a built-in preset");
    source
        .set_arg("spectral.enabled=false")
        .expect("a valid key");
    source.build().expect("the presets are valid")
}

#[divan::bench(args = ["paper-classic", "paper-hydraulic"], sample_count = 10, sample_size = 1)]
fn paper_job(bencher: divan::Bencher, preset: &str) {
    let model = paper(preset);
    bencher.bench(|| job::run(divan::black_box(&model), 2026, JobOptions::default()));
}
