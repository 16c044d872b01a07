//! A fuzz target on stable Rust: mutated sweep files, model files and signal CSVs from a
//! seeded generator, fed to the parsers through the library (no process per case), asserting
//! that none panics. A bad input is an error, never a crash. The sweep corpus covers every
//! table a sweep file has — axes and `[rank]` scenarios and weights, `[design]` of each method
//! with `[[factor]]`s, `[optimize]` with limits, `[thermal.coupling]` and vehicle keys under
//! `[set]` — and a share of the mutated sweeps also goes through the binary (`plan --job 0`),
//! whose every outcome is exit 0 or exit 2 with one error report, never a panic, an abort or
//! a signal.
//!
//! Every input that ever panicked is kept in `tests/fixtures/fuzz/` (`*.sweep.toml`,
//! `*.model.toml`, `*.csv`) and replayed first, so a fixed crash stays fixed. A new one is
//! written there by this test when it fails: fix the parser, keep the file. The count of
//! cases is fixed (the seed too) so the run is the same every time; `MOUNTSWEEP_FUZZ_CASES`
//! runs more of them, `MOUNTSWEEP_FUZZ_SEED` others.
//!
//! Results tables are fuzzed through the binary, a process per command, since what is asked
//! of them is an exit status: a table with bits flipped, cut short, a column dropped, renamed
//! or of another type, or a row repeated (as it is or changed) is given to `rank`, `show`,
//! `merge`, a resuming `run` and `sensitivity`, and each must exit 0 with the original's
//! numbers or 2 with a message — never a panic (101), an abort (134) or a signal. A table that
//! failed is kept as `tests/fixtures/fuzz/*.table.parquet`; `MOUNTSWEEP_FUZZ_TABLES` runs
//! more cases. Measured signals in Parquet are damaged the same way (bits, cuts) and read by
//! `analyze` and as a model's frame record; `*.signal.parquet` keeps those that panicked.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

use mountsweep::explore::sample::{LhsCriterion, Method};
use mountsweep::model::ModelSource;
use mountsweep::model::signals::Signals;
use mountsweep::sweep::{Plan, SweepFile};
use polars::prelude::DataFrame;

mod common;

/// Cases per kind of input in a `cargo test --release` run (a few seconds in all).
const CASES: usize = 1500;

/// xorshift64*: tiny, seeded, the same everywhere.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// Values that have broken parsers before: bounds of integer types, non-finite and tiny
/// floats, empty and odd tokens.
const NASTY: &[&str] = &[
    "0",
    "-1",
    "1e308",
    "-1e308",
    "5e-324",
    "nan",
    "inf",
    "-inf",
    "9223372036854775807",
    "-9223372036854775808",
    "18446744073709551616",
    "4000000000000",
    "100000",
    "100001",
    "\"\"",
    "[]",
    "[[]]",
    "{}",
    "true",
    "\"ten\"",
    "0.5",
    "1e-9",
    "[1.0, 2.0, 3]",
    "[0.0, 1.0, 9223372036854775807]",
];

/// One mutation of `input`: bytes flipped, inserted, deleted or repeated, a number replaced
/// by a nasty one, lines swapped or repeated, or the text cut short.
fn mutate(rng: &mut Rng, input: &[u8]) -> Vec<u8> {
    let mut out = input.to_vec();
    for _ in 0..1 + rng.below(4) {
        let at = rng.below(out.len() + 1);
        match rng.below(8) {
            0 if !out.is_empty() => {
                let i = at.min(out.len() - 1);
                out[i] ^= 1 << rng.below(8);
            }
            1 => {
                let bytes = b"=[]{},.\"\n#-+eE0123456789 \xff";
                out.insert(at, bytes[rng.below(bytes.len())]);
            }
            2 if !out.is_empty() => {
                let len = rng.below(16).min(out.len() - at.min(out.len()));
                out.drain(at.min(out.len())..at.min(out.len()) + len);
            }
            3 => {
                // A number (a run of digits) replaced by a nasty value.
                let text = String::from_utf8_lossy(&out).into_owned();
                let starts: Vec<usize> = text
                    .char_indices()
                    .filter(|(i, c)| {
                        c.is_ascii_digit()
                            && (*i == 0 || !text.as_bytes()[i - 1].is_ascii_alphanumeric())
                    })
                    .map(|(i, _)| i)
                    .collect();
                if let Some(&s) = starts.get(rng.below(starts.len())) {
                    let e = text[s..]
                        .find(|c: char| !(c.is_ascii_alphanumeric() || c == '.' || c == '-'))
                        .map_or(text.len(), |n| s + n);
                    let nasty = NASTY[rng.below(NASTY.len())];
                    out = format!("{}{nasty}{}", &text[..s], &text[e..]).into_bytes();
                }
            }
            4 | 5 => {
                let mut lines: Vec<Vec<u8>> =
                    out.split(|&b| b == b'\n').map(<[u8]>::to_vec).collect();
                let (i, j) = (rng.below(lines.len()), rng.below(lines.len()));
                if rng.below(2) == 0 {
                    lines.swap(i, j);
                } else {
                    let line = lines[i].clone();
                    lines.insert(j, line);
                }
                out = lines.join(&b'\n');
            }
            6 => out.truncate(at),
            _ => {
                let i = rng.below(NASTY.len());
                out.splice(at..at, NASTY[i].bytes());
            }
        }
    }
    out
}

/// What a parser is given, and where its input came from.
#[derive(Clone, Copy, PartialEq)]
enum Kind {
    Sweep,
    Model,
    Csv,
}

impl Kind {
    fn suffix(self) -> &'static str {
        match self {
            Kind::Sweep => "sweep.toml",
            Kind::Model => "model.toml",
            Kind::Csv => "csv",
        }
    }
}

/// Whether planning `file` is quick: it checks each axis value on the model, and a Latin
/// hypercube is drawn whole (a maximin one by comparing every pair of n points, 100 times).
fn small(file: &SweepFile) -> bool {
    let axes = file.axes.iter().map(|a| a.len()).sum::<usize>() <= 64;
    let design = file.design.as_ref().is_none_or(|d| match d.method {
        Method::Lhs {
            criterion: LhsCriterion::Maximin,
        } => d.n <= 64,
        Method::Morris { trajectories, .. } => trajectories <= 4096,
        _ => d.n <= 4096,
    });
    axes && design
}

/// Feeds one input to its parser (and, for a small sweep that parses, to the plan).
fn feed(kind: Kind, input: &[u8], scratch: &Path) {
    match kind {
        Kind::Sweep => {
            let text = String::from_utf8_lossy(input);
            let path = scratch.join("fuzz.toml");
            if let Ok(file) = SweepFile::parse(&path, &text)
                && small(&file)
                && let Ok(plan) = Plan::expand(file)
            {
                for i in 0..plan.jobs().min(3) {
                    let _ = plan.model(&plan.job(i));
                }
            }
        }
        Kind::Model => {
            let text = String::from_utf8_lossy(input);
            if let Ok(source) = ModelSource::text(&scratch.join("model.toml"), &text) {
                let _ = source.build();
                let _ = source.model_file();
            }
        }
        Kind::Csv => {
            let path = scratch.join("signals.csv");
            std::fs::write(&path, input).expect("a scratch file");
            let _ = Signals::read(&path);
        }
    }
}

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/fuzz")
}

/// The inputs mutations start from: the shipped sweeps, a printed preset, a small CSV.
fn corpus() -> Vec<(Kind, Vec<u8>)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut out = Vec::new();
    for name in [
        "grid.toml",
        "paper.toml",
        "psd.toml",
        "road.toml",
        "vehicle.toml",
        "sensitivity.toml",
        "optimize.toml",
        "optimize-sampled.toml",
        "thermal.toml",
        "stiffness-damping.toml",
    ] {
        if let Ok(bytes) = std::fs::read(root.join("sweeps").join(name)) {
            out.push((Kind::Sweep, bytes));
        }
    }
    out.push((
        Kind::Sweep,
        b"name = \"f\"\nreplicates = 2\nseed_scope = \"independent\"\n[set]\n\
          \"solver.steps\" = 2000\n\"spectral.enabled\" = false\n[[axis]]\nkey = \"mounts.k1\"\n\
          logspace = [620.0, 62000.0, 3]\n[[axis]]\nzip = { \"mounts.c1\" = [1.0e6, 2.0e6], \
          \"mounts.k2\" = [1.0, 100.0] }\n[rank]\nfz_band_hz = [8.0, 12.0]\n"
            .to_vec(),
    ));
    out.extend(NEWER.iter().map(|s| (Kind::Sweep, s.as_bytes().to_vec())));
    for preset in ["paper-classic", "paper-hydraulic"] {
        let file = ModelSource::preset(preset).unwrap().model_file().unwrap();
        out.push((Kind::Model, toml::to_string(&file).unwrap().into_bytes()));
    }
    let mut csv = b"t,a,b,y\n".to_vec();
    for i in 0..40 {
        csv.extend(format!("{i},{}.5,-{i}e-3,{}\n", i % 7, i * i).as_bytes());
    }
    out.push((Kind::Csv, csv));
    out
}

/// Small sweeps of the newer tables, each with its options spelled out, so that mutations
/// reach every key: each `[design]` method, `[optimize]` with `[rank]` limits, `[rank]`
/// scenarios weighted by a table, `[thermal.coupling]` and a vehicle under `[set]`.
const NEWER: &[&str] = &[
    "name = \"s\"\nseed = 7\n[set]\n\"solver.steps\" = 2000\n\"spectral.enabled\" = false\n\
     [design]\nmethod = \"saltelli\"\nn = 8\nsecond_order = true\n\
     [[factor]]\nkey = \"mounts.k1\"\nrange = [300.0, 3000.0]\nscale = \"log\"\n\
     [[factor]]\nkeys = [\"mounts.c1\", \"mounts.c2\"]\nrange = [1.0e6, 2.0e6]\n",
    "name = \"m\"\n[set]\n\"solver.steps\" = 2000\n\"spectral.enabled\" = false\n\
     [design]\nmethod = \"morris\"\ntrajectories = 6\nlevels = 4\n\
     [[factor]]\nkey = \"mounts.k1\"\nrange = [300.0, 3000.0]\n\
     [[factor]]\nkey = \"mounts.c1\"\nrange = [1.0e6, 2.0e6]\nscale = \"linear\"\n",
    "name = \"l\"\n[set]\n\"solver.steps\" = 2000\n[design]\nmethod = \"lhs\"\nn = 16\n\
     criterion = \"maximin\"\n[[factor]]\nkey = \"mounts.k1\"\nrange = [300.0, 3000.0]\n",
    "name = \"r\"\n[set]\n\"solver.steps\" = 2000\n[design]\nmethod = \"random\"\nn = 5\n\
     [[factor]]\nkey = \"mounts.k1\"\nrange = [300.0, 3000.0]\n",
    "name = \"o\"\nseed = 3\nreplicates = 2\n[set]\n\"solver.steps\" = 2000\n\
     \"spectral.enabled\" = false\n[optimize]\nminimize = \"heat_j\"\nbudget = 20\n\
     initial = 8\nvalidate = 4\nfinalists = 2\n[[factor]]\nkey = \"mounts.c1\"\n\
     range = [1.0e6, 2.0e6]\n[rank]\nfz_band_hz = [9.0, 11.0]\nmax_deform_xy_mm = 3.0\n\
     [rank.limits]\nforce_rms_z_n = { max = 1.0e4 }\nf1_hz = { min = 2.0, max = 40.0 }\n",
    "name = \"w\"\n[set]\n\"solver.steps\" = 2000\n\"spectral.enabled\" = false\n\
     [[axis]]\nkey = \"mounts.k1\"\nvalues = [620.0, 6200.0]\n\
     [[axis]]\nkey = \"excitation.frame.amplitude\"\nvalues = [0.002, 0.01]\n\
     [rank]\nby = \"heat_j\"\nscenarios = [\"excitation.frame.amplitude\"]\n\
     aggregate = \"weighted\"\nweights = { \"0.002\" = 0.7, \"0.01\" = 0.3 }\n",
    "name = \"t\"\n[set]\n\"solver.steps\" = 2000\n\"spectral.enabled\" = false\n\
     \"thermal.alpha\" = 15.0\n\"thermal.area\" = 0.02\n\"thermal.heat_capacity\" = 400.0\n\
     \"thermal.coupling.stiffness_per_k\" = -0.004\n\"thermal.coupling.damping_law\" = \"wlf\"\n\
     \"thermal.coupling.wlf_reference_c\" = -20.0\n\"thermal.coupling.reference_c\" = 20.0\n\
     [[axis]]\nkey = \"thermal.coupling.floor\"\nvalues = [0.2, 0.5]\n\
     [rank]\nmax_temp_rise_k = 40.0\n[rank.limits]\nf_z_hot_hz = { min = 5.0 }\n",
    "name = \"v\"\nseed = 12\n[set]\n\"excitation.frame.kind\" = \"vehicle\"\n\
     \"excitation.frame.road.class\" = \"C\"\n\"excitation.frame.road.speed_kmh\" = 60.0\n\
     \"excitation.frame.road.wheelbase_m\" = 4.5\n\"excitation.frame.road.track_m\" = 2.0\n\
     \"excitation.frame.road.sprung_mass_kg\" = 2500.0\n\
     \"excitation.frame.road.unsprung_mass_kg\" = 450.0\n\
     \"excitation.frame.road.tyre_stiffness\" = 1.8e6\n\
     \"excitation.frame.road.suspension_stiffness\" = 3.0e5\n\
     \"excitation.frame.road.suspension_damping\" = 1.2e4\n\
     \"excitation.frame.road.frame_mass_kg\" = 9000.0\n\
     \"excitation.frame.road.frame_inertia\" = [8000.0, 40000.0]\n\
     \"excitation.frame.road.frame_position_m\" = 2.2\n\
     \"excitation.frame.road.powertrain_position_m\" = 1.2\n\"body.mass\" = 1000.0\n\
     \"solver.steps\" = 4096\n\"spectral.enabled\" = false\n\
     [[axis]]\nkey = \"excitation.frame.road.suspension_damping\"\nvalues = [8.0e3, 1.6e4]\n\
     [rank.limits]\nheat_suspension_j = 1.0e6\n",
];

/// Runs `feed` and says whether it panicked; the panic's message is not printed (the input is
/// kept instead).
fn panics(kind: Kind, input: &[u8], scratch: &Path) -> bool {
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let panicked = catch_unwind(AssertUnwindSafe(|| feed(kind, input, scratch))).is_err();
    std::panic::set_hook(hook);
    panicked
}

#[test]
fn the_parsers_never_panic_on_mutated_input() {
    let scratch = tempfile::tempdir().unwrap();
    let corpus = corpus();

    // The inputs that ever failed, first.
    let mut failures: Vec<String> = Vec::new();
    let mut replayed = 0;
    if let Ok(entries) = std::fs::read_dir(fixtures()) {
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            let kind = [Kind::Sweep, Kind::Model, Kind::Csv]
                .into_iter()
                .find(|k| name.ends_with(k.suffix()));
            if let Some(kind) = kind {
                replayed += 1;
                if panics(kind, &std::fs::read(e.path()).unwrap(), scratch.path()) {
                    failures.push(format!("regression case {name}"));
                }
            }
        }
    }

    let cases = std::env::var("MOUNTSWEEP_FUZZ_CASES")
        .ok()
        .and_then(|n| n.parse().ok())
        .unwrap_or(CASES);
    let seed = std::env::var("MOUNTSWEEP_FUZZ_SEED")
        .ok()
        .and_then(|n| n.parse().ok())
        .unwrap_or(0x6d6f_756e_7473_7765u64);
    let mut rng = Rng(seed | 1);
    for kind in [Kind::Sweep, Kind::Model, Kind::Csv] {
        let seeds: Vec<&Vec<u8>> = corpus
            .iter()
            .filter(|(k, _)| *k == kind)
            .map(|(_, b)| b)
            .collect();
        for _ in 0..cases {
            let mut input = seeds[rng.below(seeds.len())].clone();
            // Mutations pile up now and then, to reach deeper.
            for _ in 0..1 + rng.below(3) {
                input = mutate(&mut rng, &input);
            }
            if panics(kind, &input, scratch.path()) {
                let name = format!("{}.{}", &blake3::hash(&input).to_hex()[..16], kind.suffix());
                std::fs::create_dir_all(fixtures()).unwrap();
                std::fs::write(fixtures().join(&name), &input).unwrap();
                failures.push(format!("new case tests/fixtures/fuzz/{name}"));
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} inputs made a parser panic (replayed {replayed} kept cases):\n{}",
        failures.len(),
        failures.join("\n")
    );
}

/// Mutated sweeps through the binary per kind of seed (a few seconds in all): a process each.
const BINARY_CASES: usize = 24;

/// Whether `plan --job 0` on a mutated sweep ended as a bad input should: exit 0, or exit 2
/// with one error report on stderr that says where the bad value is — never a panic (101),
/// an abort (134) or a signal.
fn binary_outcome(input: &[u8], scratch: &Path) -> Result<(), String> {
    let path = scratch.join("fuzz.toml");
    std::fs::write(&path, input).expect("a scratch file");
    if SweepFile::parse(&path, &String::from_utf8_lossy(input)).is_ok_and(|f| !small(&f)) {
        return Ok(());
    }
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_mountsweep"))
        .args(["plan", "--job", "0", "fuzz.toml"])
        .current_dir(scratch)
        .output()
        .expect("the binary runs");
    let err = String::from_utf8_lossy(&out.stderr);
    match out.status.code() {
        Some(0) => Ok(()),
        // Placed: the sweep file (path:line), the model value of a design (`--set` of an
        // axis value or a factor bound) or the preset it kept, or the flag.
        Some(2)
            if err.starts_with("error: ")
                && !err.contains("panicked")
                && ["fuzz.toml", "--set ", "preset `", "--job 0"]
                    .iter()
                    .any(|p| err.contains(p)) =>
        {
            Ok(())
        }
        code => Err(format!("exit {code:?}: {err}")),
    }
}

#[test]
fn the_binary_exits_0_or_2_on_mutated_sweeps_of_every_table() {
    let scratch = tempfile::tempdir().unwrap();
    let seeds: Vec<Vec<u8>> = corpus()
        .into_iter()
        .filter(|(k, _)| *k == Kind::Sweep)
        .map(|(_, b)| b)
        .collect();
    let mut rng = Rng(0x7061_7273_6564_2121);
    let mut failures = Vec::new();
    for seed in &seeds {
        // The seed itself, as shipped, then its mutations.
        if let Err(e) = binary_outcome(seed, scratch.path()) {
            failures.push(format!("unmutated seed: {e}"));
        }
        for _ in 0..BINARY_CASES {
            let mut input = seed.clone();
            for _ in 0..1 + rng.below(3) {
                input = mutate(&mut rng, &input);
            }
            if let Err(e) = binary_outcome(&input, scratch.path()) {
                let name = format!("{}.sweep.toml", &blake3::hash(&input).to_hex()[..16]);
                std::fs::create_dir_all(fixtures()).unwrap();
                std::fs::write(fixtures().join(&name), &input).unwrap();
                failures.push(format!("tests/fixtures/fuzz/{name}: {e}"));
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} sweeps ended otherwise than exit 0 or 2:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

/// Mutated results tables per kind of mutation in a `cargo test --release` run: each is
/// given to `rank`, `show`, `merge`, a resuming `run` (and `sensitivity`, for a sampled
/// table), a process each (about 20 s in all).
const TABLE_CASES: usize = 12;

/// Four short jobs without spectra.
const GRID: &str = "name = \"g\"\nseed = 5\nreplicates = 2\n[set]\n\"solver.steps\" = 2000\n\
    \"spectral.enabled\" = false\n[[axis]]\nkey = \"mounts.k1\"\nvalues = [620.0, 6200.0]\n";

/// A Saltelli design of 4 base points over one factor (12 short jobs).
const SAMPLED: &str = "name = \"s\"\nseed = 3\nreplicates = 1\n[set]\n\"solver.steps\" = 2000\n\
    \"spectral.enabled\" = false\n[design]\nmethod = \"saltelli\"\nn = 4\n[[factor]]\n\
    key = \"mounts.k1\"\nrange = [620.0, 62000.0]\nscale = \"log\"\n";

/// Runs `mountsweep ARGS` in `dir`.
fn binary(args: &[&str], dir: &Path) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_mountsweep"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the binary runs")
}

/// How a mutated table was made: by its bytes (a flipped bit, a cut), so that whatever reads
/// without an error must read the original's numbers; or by a rewrite of its columns, with
/// the content hash kept (stale: the same promise) or made anew for what was written (a
/// table that merely says other things: only no crash is asked for).
#[derive(Clone, Copy, PartialEq)]
enum Damage {
    Bytes,
    Rewritten { rehashed: bool },
}

/// One mutation of the table at `original` (its frame `df`) written to `to`.
fn mutate_table(rng: &mut Rng, original: &Path, df: &DataFrame, to: &Path) -> Damage {
    use polars::prelude::*;
    let bytes = std::fs::read(original).unwrap();
    let kind = rng.below(6);
    if kind < 2 {
        let mut out = bytes;
        if kind == 0 {
            for _ in 0..1 + rng.below(3) {
                let at = rng.below(out.len());
                out[at] ^= 1 << rng.below(8);
            }
        } else {
            out.truncate(rng.below(out.len()));
        }
        std::fs::write(to, out).unwrap();
        return Damage::Bytes;
    }
    let mut df = df.clone();
    let names: Vec<String> = df
        .get_column_names()
        .iter()
        .map(|n| n.to_string())
        .collect();
    let name = names[rng.below(names.len())].clone();
    match kind {
        // A column dropped, or renamed.
        2 if rng.below(2) == 0 => df = df.drop(&name).unwrap(),
        2 => {
            df.rename(&name, format!("{name}_x").into()).unwrap();
        }
        // A row again, as it is or with another value in one column.
        3 => {
            let i = rng.below(df.height()) as i64;
            let mut row = df.slice(i, 1);
            if rng.below(2) == 0 {
                let c = row.column(&name).unwrap().clone();
                let changed = match c.dtype() {
                    DataType::Float64 => c.cast(&DataType::Float64).unwrap() * 2.0,
                    DataType::UInt64 | DataType::UInt32 => (c.cast(&DataType::UInt64).unwrap()
                        + 1u64)
                        .cast(c.dtype())
                        .unwrap(),
                    _ => Column::new(name.as_str().into(), ["other"]),
                };
                row.with_column(changed).unwrap();
            }
            df = df.vstack(&row).unwrap();
        }
        // A column of another type.
        _ => {
            let to_type = [
                DataType::Float32,
                DataType::Int64,
                DataType::String,
                DataType::UInt32,
                DataType::Float64,
            ];
            let c = df.column(&name).unwrap().clone();
            if let Ok(cast) = c.cast(&to_type[rng.below(to_type.len())]) {
                df.with_column(cast).unwrap();
            }
        }
    }
    let rehashed = rng.below(2) == 0;
    let mut pairs = common::metadata(original);
    if rehashed {
        pairs.retain(|(k, _)| k != "content_hash");
        let hash = mountsweep::sweep::store::digest(&df, &pairs);
        pairs.push(("content_hash".into(), hash));
    }
    polars_io::parquet::write::ParquetWriter::new(std::fs::File::create(to).unwrap())
        .with_key_value_metadata(Some(
            polars_io::parquet::write::KeyValueMetadata::from_static(pairs),
        ))
        .finish(&mut df)
        .unwrap();
    Damage::Rewritten { rehashed }
}

/// What a command printed that must not change: stdout with the file's name made neutral.
fn numbers(out: &std::process::Output, name: &str) -> String {
    String::from_utf8_lossy(&out.stdout).replace(name, "TABLE")
}

/// The outcome of one command on a mutated table: exit 0, or exit 2 with a message; with
/// `Damage::Bytes` or a stale hash, exit 0 only with the `expected` output. A description of
/// what went wrong otherwise.
fn judge(
    out: &std::process::Output,
    damage: Damage,
    got: impl FnOnce() -> String,
    expected: &str,
) -> Option<String> {
    match out.status.code() {
        Some(0) if damage == (Damage::Rewritten { rehashed: true }) => None,
        Some(0) if got() == expected => None,
        Some(0) => Some("exit 0 with other numbers".into()),
        _ if String::from_utf8_lossy(&out.stderr).contains("panicked") => Some(format!(
            "a panic report: {}",
            String::from_utf8_lossy(&out.stderr)
        )),
        Some(2) if !out.stderr.is_empty() => None,
        Some(2) => Some("exit 2 without a message".into()),
        code => Some(format!(
            "exit {code:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        )),
    }
}

#[test]
fn mutated_results_tables_are_read_unchanged_or_refused_never_a_crash() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for (file, body) in [("g.toml", GRID), ("s.toml", SAMPLED)] {
        std::fs::write(d.join(file), body).unwrap();
        let table = file.replace(".toml", ".parquet");
        let out = binary(&["run", file, "--out", &table, "--quiet"], d);
        assert_eq!(out.status.code(), Some(0));
    }
    let rank = |table: &str| numbers(&binary(&["rank", table, "--json"], d), table);
    let show = |table: &str| numbers(&binary(&["show", table, "--json"], d), table);
    let sensitivity = |table: &str| {
        let args = [
            "sensitivity",
            table,
            "--sweep",
            "s.toml",
            "--json",
            "--resamples",
            "20",
        ];
        numbers(&binary(&args, d), table)
    };
    let expected_rank = rank("g.parquet");
    let expected_show = show("g.parquet");
    let expected_sensitivity = sensitivity("s.parquet");
    let grid = {
        use polars_io::SerReader as _;
        let file = std::fs::File::open(d.join("g.parquet")).unwrap();
        polars_io::parquet::read::ParquetReader::new(file)
            .finish()
            .unwrap()
    };
    let sampled = {
        use polars_io::SerReader as _;
        let file = std::fs::File::open(d.join("s.parquet")).unwrap();
        polars_io::parquet::read::ParquetReader::new(file)
            .finish()
            .unwrap()
    };

    let mut failures = Vec::new();
    // The tables that ever failed, first: whatever they were made by, none may crash.
    for e in std::fs::read_dir(fixtures())
        .into_iter()
        .flatten()
        .flatten()
    {
        let name = e.file_name().to_string_lossy().into_owned();
        if !name.ends_with(".table.parquet") {
            continue;
        }
        std::fs::copy(e.path(), d.join("k.parquet")).unwrap();
        for args in [
            &["rank", "k.parquet"][..],
            &["show", "k.parquet"],
            &["merge", "k.parquet", "--out", "kout.parquet"],
            &["run", "g.toml", "--out", "k.parquet", "--quiet"],
        ] {
            let out = binary(args, d);
            let stale = Damage::Rewritten { rehashed: true };
            if let Some(p) = judge(&out, stale, String::new, "") {
                failures.push(format!("kept case {name}, {}: {p}", args[0]));
            }
        }
    }
    let mut rng = Rng(0x7461_626c_6573 | 1);
    let cases = std::env::var("MOUNTSWEEP_FUZZ_TABLES")
        .ok()
        .and_then(|n| n.parse().ok())
        .unwrap_or(TABLE_CASES);
    for case in 0..cases * 6 {
        let damage = mutate_table(&mut rng, &d.join("g.parquet"), &grid, &d.join("m.parquet"));
        let mut keep = |what: &str, problem: Option<String>| {
            if let Some(p) = problem {
                let bytes = std::fs::read(d.join("m.parquet")).unwrap();
                let name = format!("{}.table.parquet", &blake3::hash(&bytes).to_hex()[..16]);
                std::fs::create_dir_all(fixtures()).unwrap();
                std::fs::write(fixtures().join(&name), &bytes).unwrap();
                failures.push(format!("case {case}, {what}: {p} (kept as {name})"));
            }
        };
        let out = binary(&["rank", "m.parquet", "--json"], d);
        keep(
            "rank",
            judge(&out, damage, || numbers(&out, "m.parquet"), &expected_rank),
        );
        let out = binary(&["show", "m.parquet", "--json"], d);
        keep(
            "show",
            judge(&out, damage, || numbers(&out, "m.parquet"), &expected_show),
        );
        let _ = std::fs::remove_file(d.join("out.parquet"));
        let out = binary(&["merge", "m.parquet", "--out", "out.parquet"], d);
        keep(
            "merge",
            judge(&out, damage, || rank("out.parquet"), &expected_rank),
        );
        std::fs::copy(d.join("m.parquet"), d.join("r.parquet")).unwrap();
        let out = binary(&["run", "g.toml", "--out", "r.parquet", "--quiet"], d);
        keep(
            "run",
            judge(&out, damage, || rank("r.parquet"), &expected_rank),
        );
        // Every third case, a sampled table into sensitivity.
        if case % 3 == 0 {
            let damage = mutate_table(
                &mut rng,
                &d.join("s.parquet"),
                &sampled,
                &d.join("m.parquet"),
            );
            let args = ["sensitivity", "m.parquet", "--sweep", "s.toml", "--json"];
            let out = binary(&[&args[..], &["--resamples", "20"]].concat(), d);
            let got = || numbers(&out, "m.parquet");
            keep(
                "sensitivity",
                judge(&out, damage, got, &expected_sensitivity),
            );
        }
    }
    assert!(
        failures.is_empty(),
        "{} outcomes were neither the original's numbers nor a refusal:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

/// Damaged measured signals per kind of damage (a flipped bit, a cut) in a test run, each read
/// by `analyze` and as a model's frame record by `simulate`.
const SIGNAL_CASES: usize = 24;

#[test]
fn damaged_measured_signal_tables_are_read_or_refused_never_a_crash() {
    use polars::prelude::*;
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let n = 8192;
    let t: Vec<f64> = (0..n).map(|i| i as f64 / 500.0).collect();
    let z: Vec<f64> = t
        .iter()
        .map(|t| 1e-3 * (2.0 * std::f64::consts::PI * 6.0 * t).sin())
        .collect();
    let roll: Vec<f64> = t
        .iter()
        .map(|t| 1e-4 * (2.0 * std::f64::consts::PI * 9.0 * t).cos())
        .collect();
    let mut df = df!("t_s" => &t, "z0" => &z, "roll0" => &roll).unwrap();
    polars_io::parquet::write::ParquetWriter::new(
        std::fs::File::create(d.join("signal.parquet")).unwrap(),
    )
    .finish(&mut df)
    .unwrap();
    let model = "[solver]\nsteps = 400\n[spectral]\nenabled = false\n\
        [excitation.frame]\nkind = \"file\"\n[excitation.frame.file]\npath = \"m.parquet\"\n";
    std::fs::write(d.join("model.toml"), model).unwrap();
    let analyze = [
        "analyze",
        "m.parquet",
        "--fs",
        "500",
        "--nperseg",
        "256",
        "--json",
    ];
    let simulate = ["simulate", "--model", "model.toml", "--json"];
    std::fs::copy(d.join("signal.parquet"), d.join("m.parquet")).unwrap();
    for args in [&analyze[..], &simulate[..]] {
        let out = binary(args, d);
        assert_eq!(
            out.status.code(),
            Some(0),
            "{args:?} on the undamaged signal: {out:?}"
        );
    }
    let mut failures = Vec::new();
    // A damaged trace that made polars' reader panic (a page longer than its bytes).
    for e in std::fs::read_dir(fixtures()).unwrap() {
        let e = e.unwrap();
        let name = e.file_name().to_string_lossy().to_string();
        if name.ends_with(".signal.parquet") {
            std::fs::copy(e.path(), d.join("k.parquet")).unwrap();
            let args = ["analyze", "k.parquet", "--fs", "10000", "--nperseg", "256"];
            let out = binary(&args, d);
            let err = String::from_utf8_lossy(&out.stderr);
            if out.status.code() != Some(2)
                || err.contains("panicked")
                || !err.contains("k.parquet")
            {
                failures.push(format!(
                    "kept case {name}: exit {:?}: {err}",
                    out.status.code()
                ));
            }
        }
    }
    let original = std::fs::read(d.join("signal.parquet")).unwrap();
    let mut rng = Rng(0x7369_676e_616c | 1);
    for case in 0..SIGNAL_CASES * 2 {
        let mut bytes = original.clone();
        if case % 2 == 0 {
            for _ in 0..1 + rng.below(3) {
                let at = rng.below(bytes.len());
                bytes[at] ^= 1 << rng.below(8);
            }
        } else {
            bytes.truncate(rng.below(bytes.len()));
        }
        std::fs::write(d.join("m.parquet"), &bytes).unwrap();
        for args in [&analyze[..], &simulate[..]] {
            let out = binary(args, d);
            let err = String::from_utf8_lossy(&out.stderr);
            let placed = err.contains("m.parquet");
            match out.status.code() {
                Some(0 | 2) if err.contains("panicked") => {
                    failures.push(format!("case {case}, {}: a panic report: {err}", args[0]))
                }
                Some(0) => {}
                Some(2) if placed => {}
                code => failures.push(format!("case {case}, {}: exit {code:?}: {err}", args[0])),
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} damaged signals ended otherwise than read or refused naming the file:\n{}",
        failures.len(),
        failures.join("\n")
    );
}
