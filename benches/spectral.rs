//! The streaming Welch estimator on its own: a paper-length record (524 288 samples) of the
//! job's nine channels, nperseg 4096, seeded data.

use mountsweep::spectral::WelchMatrix;

fn main() {
    divan::main();
}

/// A fixed pseudo-random record (xorshift), the same every run.
fn record(len: usize, channels: usize) -> Vec<[f64; 9]> {
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    (0..len)
        .map(|_| {
            let mut s = [0.0; 9];
            for x in s.iter_mut().take(channels) {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                *x = (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            }
            s
        })
        .collect()
}

#[divan::bench(sample_count = 10, sample_size = 1)]
fn welch_paper_record(bencher: divan::Bencher) {
    let data = record(524_288, 9);
    bencher.bench(|| {
        let mut w = WelchMatrix::new(9, 4096, 1e4);
        for s in &data {
            w.push(divan::black_box(s));
        }
        w.finish()
    });
}
