//! Sweeps: a sweep file ([`SweepFile`]) expands into a [`Plan`] of seeded jobs, the
//! [`executor`] runs them in parallel, and the [`store`] keeps their rows in Parquet, resumably.

pub mod design;
pub mod executor;
pub mod file;
pub mod merge;
pub mod plan;
pub mod row;
pub mod slurm;
pub mod store;

pub use design::{DesignTable, Factor, OptimizeTable, Sense};
pub use executor::{RunOptions, RunSummary, batch_size, run};
pub use file::{Axis, Base, RankTable, SeedScope, SweepError, SweepFile};
pub use plan::{JobSpec, Plan, SCHEMA_VERSION};
pub use row::{COLUMNS, IDENTITY, JobRow, ResultColumn, RowStatus, is_result, result_column};
