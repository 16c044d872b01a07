//! Sweeps: a sweep file ([`SweepFile`]) expands into a [`Plan`] of seeded jobs, the
//! [`executor`] runs them in parallel, and the [`store`] keeps their rows in Parquet, resumably.

pub mod axis;
pub mod design;
pub mod executor;
pub mod file;
pub mod merge;
mod parse;
pub mod plan;
pub mod rank_table;
pub mod row;
pub mod slurm;
pub mod store;

pub use axis::Axis;
pub use design::{DesignTable, Factor, OptimizeTable, Sense};
pub use executor::{Progress, ProgressFn, RunOptions, RunSummary, batch_size, run};
pub use file::{Base, SeedScope, SweepError, SweepFile};
pub use plan::{JobSpec, MAX_JOBS, Plan, SCHEMA_VERSION};
pub use rank_table::RankTable;
pub use row::{COLUMNS, IDENTITY, JobRow, ResultColumn, RowStatus, is_result, result_column};
