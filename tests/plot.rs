//! Pictures through the binary: every PNG decodes, has the size asked for and is not blank;
//! every SVG is an SVG.

use std::path::Path;

mod common;
use common::{mountsweep, text};

/// Width, height and the share of pixels that are not white.
fn inspect_png(path: &Path) -> (u32, u32, f64) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    let channels = info.color_type.samples();
    let pixels = &buf[..info.buffer_size()];
    let inked = pixels
        .chunks(channels)
        .filter(|p| p.iter().take(3).any(|&c| c < 250))
        .count();
    (
        info.width,
        info.height,
        inked as f64 / (pixels.len() / channels) as f64,
    )
}

fn assert_pictures(dir: &Path, names: &[&str]) {
    for name in names {
        let (w, h, inked) = inspect_png(&dir.join(format!("{name}.png")));
        assert_eq!((w, h), (1000, 640), "{name}");
        assert!(inked > 0.02, "{name}.png is nearly blank: {inked}");
        let svg = std::fs::read_to_string(dir.join(format!("{name}.svg"))).unwrap();
        assert!(svg.contains("<svg") && svg.contains("</svg>"), "{name}.svg");
        assert!(svg.contains("<text"), "{name}.svg has its labels as text");
    }
}

#[test]
fn simulate_draws_heat_flux_and_coherence() {
    let dir = tempfile::tempdir().unwrap();
    let out = mountsweep(
        &[
            "simulate",
            "--set",
            "solver.steps=20000",
            "--set",
            "spectral.nperseg=1024",
            "--plot",
            "pics",
        ],
        dir.path(),
    );
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert_pictures(&dir.path().join("pics"), &["heat", "flux", "coherence"]);
    assert!(text(&out.stdout).contains("picture: pics/heat.png"));
}

#[test]
fn rank_draws_each_parameter_and_the_pareto_front() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("s.toml"),
        "name = \"s\"\nreplicates = 2\n[set]\n\"solver.steps\" = 3000\n\"spectral.enabled\" = false\n\
         [[axis]]\nkey = \"mounts.k1\"\nlogspace = [620.0, 62000.0, 3]\n\
         [[axis]]\nkey = \"mounts.c1\"\nvalues = [1.0e6, 1.5e6]\n",
    )
    .unwrap();
    assert_eq!(
        mountsweep(&["run", "s.toml", "--quiet"], dir.path())
            .status
            .code(),
        Some(0)
    );
    let out = mountsweep(&["rank", "results/s.parquet", "--plot", "pics"], dir.path());
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert_pictures(
        &dir.path().join("pics"),
        &["by_mounts_k1", "by_mounts_c1", "pareto"],
    );

    std::fs::write(dir.path().join("file"), "").unwrap();
    let bad = mountsweep(&["rank", "results/s.parquet", "--plot", "file"], dir.path());
    assert_eq!(bad.status.code(), Some(2));
    assert!(text(&bad.stderr).contains("not a folder"));
}
