//! Issue 20's paired targets, each as one number with how firm it is.
//!
//! - `paper_sweep_64_jobs_on_over_off`: the 64 paper jobs of `--bench sweep` on one thread
//!   with spectral analysis on, over the same sweep with it off. Target: the median ≤ 1.4.
//! - `paper_sweep_64_jobs_on_one_thread_over_two`: the same sweep with analysis on, its time
//!   on one thread over its time on two. Target: the median ≥ 1.9.
//! - `paper_sweep_64_jobs_layout_over_today`: the same 64 jobs on one thread, spectral analysis
//!   off, with two mounts inclined, the static position (weight and mean torque) and vertical
//!   stops that are hit, over today's jobs (issue 40, item 8). Target: the median ≤ 1.15.
//!
//! The two runs of a target are made in turn, a pair at a time (environment
//! `MOUNTSWEEP_PAIRS` pairs, 7 unless it is a positive count): the denominator's run (off, two
//! threads) first in odd pairs, the numerator's in even ones. Each pair's ratio is printed,
//! then their median, their range and the middle 95 % of the medians of the pairs resampled.
//! A machine whose speed drifts over minutes moves both runs of a pair alike, where medians of
//! separate benches taken minutes apart move apart; where the speed moves within a pair as
//! well, the resampled medians show how far the median can be trusted. The bench also prints
//! the time of a dependent load from blocks of 1, 8 and 64 MiB before and after each bench's
//! pairs, so that a ratio is read beside that state of the machine's memory.

mod common;

use std::path::Path;

use mountsweep::sweep::Plan;

const ON_OVER_OFF: &str = "paper_sweep_64_jobs_on_over_off";
const ONE_OVER_TWO: &str = "paper_sweep_64_jobs_on_one_thread_over_two";
const LAYOUT_OVER_TODAY: &str = "paper_sweep_64_jobs_layout_over_today";

/// What `LAYOUT_OVER_TODAY` adds to the paper's jobs: orientation, statics and stops.
const LAYOUT: &str = "[set]\n\"mounts.1.angles_deg\" = [30.0, 0.0, 0.0]\n\
    \"mounts.2.angles_deg\" = [-30.0, 0.0, 0.0]\n\"statics.gravity\" = true\n\
    \"statics.torque\" = \"mean\"\n\"mounts.z.gap_m\" = 0.004\n\
    \"mounts.z.stop_c1\" = 5e6\n\"mounts.z.stop_k1\" = 1000.0\n";

fn main() {
    let pairs: usize = std::env::var("MOUNTSWEEP_PAIRS")
        .ok()
        .and_then(|p| p.parse().ok())
        .filter(|&p| p > 0)
        .unwrap_or(7);
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.iter().any(|a| a == "--list") {
        // `cargo bench -- --list`, as divan's benches answer it.
        println!("{ON_OVER_OFF}: bench\n{ONE_OVER_TWO}: bench\n{LAYOUT_OVER_TODAY}: bench");
        return;
    }
    // `cargo bench -- FILTER` runs a bench only if a filter is part of its name, as divan's
    // benches do with theirs.
    let filters: Vec<&String> = args.iter().filter(|a| !a.starts_with('-')).collect();
    let wanted =
        |name: &str| filters.is_empty() || filters.iter().any(|f| name.contains(f.as_str()));
    let off = common::plan(common::PAPER_64);
    let on = common::plan(&common::with_spectral(common::PAPER_64));
    let dir = tempfile::tempdir().expect("a temporary folder");
    if wanted(ON_OVER_OFF) {
        println!("{ON_OVER_OFF}, 1 thread, {pairs} pairs:");
        let ratios = paired(dir.path(), pairs, ("off", &off, 1), ("on", &on, 1));
        summarise("on/off", ratios);
    }
    if wanted(LAYOUT_OVER_TODAY) {
        let layout = common::plan(&common::PAPER_64.replace("[set]\n", LAYOUT));
        println!("{LAYOUT_OVER_TODAY}, 1 thread, {pairs} pairs:");
        let ratios = paired(
            dir.path(),
            pairs,
            ("today", &off, 1),
            ("layout", &layout, 1),
        );
        summarise("layout/today", ratios);
    }
    if wanted(ONE_OVER_TWO) {
        println!("{ONE_OVER_TWO}, spectral on, {pairs} pairs:");
        let ratios = paired(
            dir.path(),
            pairs,
            ("2 threads", &on, 2),
            ("1 thread", &on, 1),
        );
        summarise("1 thread / 2 threads", ratios);
    }
}

/// A run to time: its label, its plan and its threads.
type Run<'a> = (&'a str, &'a Plan, usize);

/// `pairs` pairs of runs of `a` and `b`, `a` first in odd pairs and `b` first in even ones,
/// after one untimed run of each (so that neither pays for the first touch of memory); each
/// pair printed, with the dependent loads' times before and after. Returns each pair's time
/// of `b` over that of `a`.
fn paired(dir: &Path, pairs: usize, a: Run<'_>, b: Run<'_>) -> Vec<f64> {
    let time = |(_, plan, threads): Run<'_>| common::run(plan, dir, threads).wall_s;
    time(a);
    time(b);
    println!("  {}", latencies());
    let mut ratios = Vec::with_capacity(pairs);
    for pair in 1..=pairs {
        let (a_s, b_s) = if pair % 2 == 1 {
            let a_s = time(a);
            (a_s, time(b))
        } else {
            let b_s = time(b);
            (time(a), b_s)
        };
        ratios.push(b_s / a_s);
        println!(
            "  pair {pair}: {} {a_s:.3} s, {} {b_s:.3} s, ratio {:.3}",
            a.0,
            b.0,
            b_s / a_s
        );
    }
    println!("  {}", latencies());
    ratios
}

/// Prints the median of `ratios`, their range, and the middle 95 % of the medians of 10 000
/// resamplings of them (pairs drawn with replacement): how firm the median is on a machine
/// whose speed moves from pair to pair.
fn summarise(what: &str, mut ratios: Vec<f64>) {
    let (low, high) = median_interval(&ratios, 10_000);
    ratios.sort_by(f64::total_cmp);
    println!(
        "  {what}: median {:.3}, range {:.3} … {:.3}; 95 % of resampled medians {low:.3} … {high:.3}",
        median(&ratios),
        ratios[0],
        ratios[ratios.len() - 1]
    );
}

/// The median of `sorted` (the mean of the middle two for an even count).
fn median(sorted: &[f64]) -> f64 {
    let n = sorted.len();
    if n % 2 == 1 {
        sorted[n / 2]
    } else {
        (sorted[n / 2 - 1] + sorted[n / 2]) / 2.0
    }
}

/// The 2.5 % and 97.5 % points of the medians of `resamples` resamplings of `x` with
/// replacement (a percentile bootstrap), drawn by a fixed xorshift so that the same pairs
/// give the same interval.
fn median_interval(x: &[f64], resamples: usize) -> (f64, f64) {
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    let mut draw = |n: usize| {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state % n as u64) as usize
    };
    let mut medians: Vec<f64> = (0..resamples)
        .map(|_| {
            let mut sample: Vec<f64> = (0..x.len()).map(|_| x[draw(x.len())]).collect();
            sample.sort_by(f64::total_cmp);
            median(&sample)
        })
        .collect();
    medians.sort_by(f64::total_cmp);
    let at = |q: f64| medians[((resamples - 1) as f64 * q).round() as usize];
    (at(0.025), at(0.975))
}

/// The time of one dependent load (ns) from a block of `bytes` (at least one 64-byte line), its
/// cache lines visited in a fixed pseudo-random order, so that neither the prefetchers nor the
/// line's neighbours help: the fastest of three passes of 4 000 000 loads. Beyond a few MiB
/// each load also misses the TLB (4 KiB pages), which is part of the figure.
fn load_latency_ns(bytes: usize) -> f64 {
    const LINE: usize = 8; // usize a 64-byte line
    let lines = bytes / 64;
    assert!(lines > 0, "a block of at least one line");
    // The lines in a fixed pseudo-random order (a shuffle driven by xorshift), each linked to
    // the next, the last to the first: one cycle through them all.
    let mut order: Vec<usize> = (0..lines).collect();
    let mut state = 0x2545_F491_4F6C_DD1Du64;
    for i in (1..lines).rev() {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        order.swap(i, (state % i as u64) as usize);
    }
    let mut next = vec![0usize; lines * LINE];
    for i in 0..lines {
        next[order[i] * LINE] = order[(i + 1) % lines] * LINE;
    }
    let loads = 4_000_000;
    let mut at = 0;
    let mut best = f64::INFINITY;
    for _ in 0..3 {
        let start = std::time::Instant::now();
        for _ in 0..loads {
            at = next[at];
        }
        best = best.min(start.elapsed().as_secs_f64());
    }
    std::hint::black_box(at);
    best / loads as f64 * 1e9
}

/// One line of [`load_latency_ns`] for blocks in L2, beyond it and far beyond it.
fn latencies() -> String {
    let [l2, near, far] = [1 << 20, 8 << 20, 64 << 20].map(load_latency_ns);
    format!("a dependent load from 1 / 8 / 64 MiB: {l2:.0} / {near:.0} / {far:.0} ns")
}
