//! Issue 20's first target as one number: the 64 paper jobs of `--bench sweep` on one thread
//! with spectral analysis on, over the same sweep with it off. The two are run in turn, a
//! pair at a time (environment `MOUNTSWEEP_PAIRS` pairs, 7 unless set; off first in odd pairs,
//! on first in even ones), and each pair's ratio is printed with the median of them: a
//! machine whose speed drifts over minutes moves both runs of a pair alike, where medians of
//! separate benches taken minutes apart move apart. Target: the median ratio ≤ 1.4.
//!
//! On the shared reference VM the same code's ratio moved between 1.43 and 1.55 within an
//! hour while the physics' time did not (docs/performance.md). The bench also prints the time
//! of a dependent load from blocks of 1, 8 and 64 MiB before and after its pairs, so that a
//! ratio is read beside that state of the machine's memory; on that day the load times stayed
//! the same while the ratio moved.

mod common;

fn main() {
    let pairs: usize = std::env::var("MOUNTSWEEP_PAIRS")
        .ok()
        .and_then(|p| p.parse().ok())
        .unwrap_or(7);
    const NAME: &str = "paper_sweep_64_jobs_on_over_off";
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.iter().any(|a| a == "--list") {
        // `cargo bench -- --list`, as divan's benches answer it.
        println!("{NAME}: bench");
        return;
    }
    // `cargo bench -- FILTER` runs this bench only if a filter is part of its name, as
    // divan's benches do with theirs.
    let filters: Vec<&String> = args.iter().filter(|a| !a.starts_with('-')).collect();
    if !filters.is_empty() && !filters.iter().any(|f| NAME.contains(f.as_str())) {
        return;
    }
    let off = common::plan(common::PAPER_64);
    let on = common::plan(&common::with_spectral(common::PAPER_64));
    let dir = tempfile::tempdir().expect("a temporary folder");
    // One untimed run of each first, so that neither pays for the first touch of memory.
    common::run(&off, dir.path(), 1);
    common::run(&on, dir.path(), 1);
    println!("{NAME}, 1 thread, {pairs} pairs:");
    println!("  {}", latencies());
    let mut ratios = Vec::with_capacity(pairs);
    for pair in 1..=pairs {
        let time = |plan| common::run(plan, dir.path(), 1).wall_s;
        let (off_s, on_s) = if pair % 2 == 1 {
            let off_s = time(&off);
            (off_s, time(&on))
        } else {
            let on_s = time(&on);
            (time(&off), on_s)
        };
        ratios.push(on_s / off_s);
        println!(
            "  pair {pair}: off {off_s:.3} s, on {on_s:.3} s, on/off {:.3}",
            on_s / off_s
        );
    }
    ratios.sort_by(f64::total_cmp);
    println!(
        "  on/off: median {:.3}, range {:.3} … {:.3}",
        ratios[ratios.len() / 2],
        ratios[0],
        ratios[ratios.len() - 1]
    );
    println!("  {}", latencies());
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
