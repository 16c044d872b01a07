//! mountsweep: how much heat a truck's powertrain mounts take from vibration.
//!
//! The data flows through the modules in this order:
//!
//! ```text
//! model file / preset + --set ─▶ model::Model (checked)
//!   ─▶ physics (mounts, engine, frame excitation, equations of motion, mount temperatures)
//!   ─▶ job: RK4 with the heat integrals as states, one observer set (flux statistics,
//!      deformation, transmitted force, spectra), batches of jobs side by side in SIMD lanes
//!   ─▶ job::JobResult ─▶ JSON / table / Parquet trace
//! model ─▶ frequency (linearised: K*(ω), Z(ω), the response order by order) ─▶ orders report
//!
//! sweep file ─▶ sweep::Plan (a grid of axes, or sampled designs; seeds and keys from content)
//!   ─▶ sweep::executor (rayon, one progress display) ─▶ sweep::store (Parquet parts, resume)
//!   ─▶ rank (replicate statistics, limits, scenarios, Pareto front, paired differences)
//!   ─▶ sensitivity (Sobol' and Morris indices of sampled designs)
//! sweep file with [optimize] ─▶ optimize (a search whose evaluations run through the executor)
//! ```
//!
//! The physics and every column are documented in the repository's `docs/`.
//!
//! **Determinism.** A job is a pure function of its checked model and its seed: one ChaCha8
//! stream per job, drawn in a documented order (docs/physics.md), a fixed operation
//! order in the step loop, and no parallelism inside a job. The same model and seed give the
//! same numbers bit for bit on any thread of any run, alone or in a batch.
//!
//! # Examples
//!
//! A small sweep end to end: planned, run into a table, the table read and ranked.
//!
//! ```
//! use mountsweep::{Limits, Plan, RunOptions, SweepFile, rank, read_frame, run_sweep};
//!
//! let dir = tempfile::tempdir()?;
//! let text = "replicates = 2\n[set]\n\"solver.steps\" = 2000\n\"spectral.enabled\" = false\n\
//!             [[axis]]\nkey = \"mounts.k1\"\nvalues = [620.0, 6200.0]\n";
//! let plan = Plan::expand(SweepFile::parse(std::path::Path::new("example.toml"), text)?)?;
//! let out = dir.path().join("example.parquet");
//! let summary = run_sweep(&plan, &RunOptions::new(out.clone()).threads(1))?;
//! assert_eq!((summary.jobs, summary.ran, summary.failed), (4, 4, 0));
//! let ranking = rank(read_frame(&out)?.df, "heat_j", &Limits::default())?;
//! assert_eq!(ranking.designs.len(), 2);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! One job of the paper's model, alone and in a batch, the same numbers bit for bit:
//!
//! ```
//! use mountsweep::{JobOptions, ModelSource, Workspace, run_jobs, simulate};
//!
//! let mut source = ModelSource::preset("paper-classic")?;
//! source.set_arg("solver.steps=2000")?;
//! source.set_arg("spectral.enabled=false")?;
//! let model = source.build()?;
//! let alone = simulate(&model, 7, JobOptions::default());
//! assert!(alone.is_ok() && alone.ledger.heat_j() > 0.0);
//! let batch = run_jobs(&[(&model, 7), (&model, 8)], JobOptions::default(), &mut Workspace::default());
//! assert_eq!(batch[0].ledger.heat_j(), alone.ledger.heat_j());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

// The documentation is for the people working on the code, read with
// `cargo doc --document-private-items`, where a link into a private item resolves.
#![allow(rustdoc::private_intra_doc_links)]

// The modules are public for the binary, the tests and the benches, which reach into the
// layers; they are not the library's API, which is the re-exports below.
mod decode;
#[doc(hidden)]
pub mod explore;
#[doc(hidden)]
pub mod format;
#[doc(hidden)]
pub mod frequency;
mod fsutil;
#[doc(hidden)]
pub mod job;
#[doc(hidden)]
pub mod model;
#[doc(hidden)]
pub mod optimize;
#[doc(hidden)]
pub mod physics;
#[cfg(feature = "plot")]
#[doc(hidden)]
pub mod plot;
#[doc(hidden)]
pub mod rank;
#[doc(hidden)]
pub mod sensitivity;
mod simd;
#[doc(hidden)]
pub mod spectral;
mod step;
#[doc(hidden)]
pub mod sweep;

// A model: a preset or a model file, with `--set` overrides, checked.
pub use model::{Model, ModelError, ModelFile, ModelSource, PRESETS, preset};

// Jobs: one, or several side by side in SIMD lanes, and what a job yields.
pub use job::{
    Curves, Divergence, EnergyAudit, FluxStats, HeatLedger, HotMounts, JobOptions, JobResult,
    MotionStats, Status, Trace, TruckAudit, TruckModes, Workspace, run_batch, run_jobs, simulate,
};
pub use physics::modal::Modes;

// Engine orders in the frequency domain: the linearised powertrain swept over speed.
pub use frequency::orders::{
    OrderCurve, OrderPoint, OrderReport, OrderRequest, OrdersError, Resonance, RpmGrid, Source,
};
pub use job::orders;
pub use spectral::{CoherenceSummary, Conditioning};

// Sweeps: a sweep file planned into jobs, run into a results table, and the table read back.
pub use sweep::executor::{Ending, RunError};
pub use sweep::store::{Frame, StoreError, Table, TableMeta, read_frame, read_meta, read_table};
pub use sweep::{
    COLUMNS, JobRow, JobSpec, Plan, Progress, ProgressFn, ResultColumn, RowStatus, RunOptions,
    RunSummary, SCHEMA_VERSION, SweepError, SweepFile, run as run_sweep,
};

// Ranking a table's designs.
pub use rank::{
    ColumnLimit, DesignRank, FailedReplicate, Limits, Paired, RankError, Ranking, ScenarioRank,
    ScenarioSetup, Stat, Violation, rank,
};

/// The version users see and results carry.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
