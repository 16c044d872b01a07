//! `rank` and `sensitivity` at the scale of large sweeps (issues 13 and 16): ranking a table of
//! 100 000 rows (10 000 designs × 10 replicates, every result column filled), and the Sobol'
//! indices of a Saltelli table of 100 000 rows (10 000 base points × (8 + 2) rows), with the
//! default 1000 bootstrap resamples. The rows are synthetic: these measure the analysis, not
//! the physics.

use mountsweep::explore::sobol;
use mountsweep::explore::stats::Bootstrap;
use mountsweep::rank::{self, Limits};
use mountsweep::sweep::store::frame;
use mountsweep::sweep::{COLUMNS, JobRow, RowStatus};

fn main() {
    divan::main();
}

/// A small deterministic generator, so the table is the same every run.
fn noise(state: &mut u64) -> f64 {
    *state ^= *state << 13;
    *state ^= *state >> 7;
    *state ^= *state << 17;
    (*state >> 11) as f64 / (1u64 << 53) as f64
}

fn table(designs: usize, replicates: u32) -> polars::prelude::DataFrame {
    let mut state = 0x9e37_79b9_7f4a_7c15;
    let mut rows = Vec::with_capacity(designs * replicates as usize);
    for d in 0..designs {
        let (c1, k1) = ((d / 100) as f64, (d % 100) as f64);
        for r in 0..replicates {
            rows.push(JobRow {
                plan_index: (d * replicates as usize + r as usize) as u64,
                job_key: format!("{d}-{r}"),
                design_id: format!("{d:08}"),
                replicate: r,
                seed: r as u64,
                status: RowStatus::Ok,
                error: None,
                elapsed_s: 0.01,
                params: vec![c1, k1],
                metrics: COLUMNS
                    .iter()
                    .map(|_| Some(1.0 + c1 + k1 + noise(&mut state)))
                    .collect(),
                sample_index: None,
                iteration: None,
            });
        }
    }
    frame(&rows, &["mounts.c1".into(), "mounts.k1".into()]).expect("a frame of the rows")
}

#[divan::bench(sample_count = 5, sample_size = 1)]
fn rank_100k_rows_of_10k_designs(bencher: divan::Bencher) {
    let df = table(10_000, 10);
    let limits = Limits {
        fz_band_hz: Some((9.0, 11.0)),
        max_deform_xy_m: Some(0.005),
        max_temp_rise_k: None,
        ..Limits::default()
    };
    bencher
        .with_inputs(|| df.clone())
        .bench_local_values(|df| rank::rank(df, "heat_j", &limits).expect("a ranking"));
}

#[divan::bench(sample_count = 5, sample_size = 1)]
fn sobol_indices_of_100k_rows(bencher: divan::Bencher) {
    let (n, dims) = (10_000usize, 8usize);
    let mut state = 7;
    let y: Vec<f64> = (0..n * (dims + 2)).map(|_| noise(&mut state)).collect();
    bencher.bench_local(|| {
        sobol::analyze(divan::black_box(&y), dims, false, &Bootstrap::default()).expect("indices")
    });
}
