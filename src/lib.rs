//! mountsweep: how much heat a truck's powertrain mounts take from vibration.
//!
//! The data flows through the modules in this order:
//!
//! ```text
//! model file / preset + --set ─▶ model::Model (checked)
//!   ─▶ physics (mounts, engine, frame excitation, equations of motion)
//!   ─▶ integrate (RK4 with the heat integrals as states, observers at every step)
//!   ─▶ observe (flux statistics, deformation, transmitted force, trace), spectral
//!      (streaming Welch matrix, ordered conditioning) + modal
//!   ─▶ job::JobResult ─▶ JSON / table / Parquet trace
//!
//! sweep file ─▶ sweep::Plan (designs × replicates, seeds and keys from content)
//!   ─▶ sweep::executor (rayon, one progress display) ─▶ sweep::store (Parquet parts, resume)
//!   ─▶ rank (replicate statistics, design limits, Pareto front, paired differences)
//! ```
//!
//! The physics is `MODEL.md`'s; the names users see are `CONTRACT.md`'s.
//!
//! **Determinism.** A job is a pure function of its checked model and its seed: one ChaCha8
//! stream per job, drawn in a documented order ([`physics::excitation`]), a fixed operation
//! order in the step loop, and no parallelism inside a job. The same model and seed give the
//! same numbers bit for bit on any thread of any run.

pub mod explore;
pub mod integrate;
pub mod job;
pub mod lanes;
pub mod modal;
pub mod model;
pub mod observe;
pub mod optimize;
pub mod physics;
pub mod plot;
pub mod rank;
pub mod sensitivity;
pub mod signals;
pub mod spectral;
pub mod sweep;
pub mod trace;

/// The version users see and results carry.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
