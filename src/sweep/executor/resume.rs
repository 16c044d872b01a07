//! A run's second phase: what the output already holds (its table and the parts of killed
//! runs), ignored with `fresh` (its parts removed, its table replaced once the new one is
//! written), and so the jobs left to run; and whether the table is
//! already what the run would write.

use std::collections::HashSet;

use super::keys::{Keys, packed};
use super::{RunError, RunOptions, Source};
use crate::sweep::store::{self, Existing, OutputLock, StoreError, TableMeta};

/// What a run starts from.
pub(super) struct Resumed {
    /// The rows the output holds for the run's jobs, and the files they came from.
    pub(super) existing: Existing,
    /// The jobs (ids in the source) to run, ascending.
    pub(super) pending: Vec<u64>,
    /// Nothing to run and nothing to fold in: the table is already what this run would write.
    pub(super) current: bool,
}

/// Reads what `options.out` holds for the jobs of `keys`, under the output's `lock`; an error
/// when the run would have to write where the lock says it cannot.
pub(super) fn resume(
    source: &Source<'_>,
    options: &RunOptions,
    lock: &OutputLock,
    keys: &Keys,
    meta: &TableMeta,
) -> Result<Resumed, RunError> {
    let out = &options.out;
    let parts = store::parts_dir(out);
    let unwritable = |path: &std::path::Path| StoreError::Unwritable {
        path: path.to_path_buf(),
        source: std::io::Error::from(std::io::ErrorKind::PermissionDenied),
    };
    let existing = if options.fresh {
        if !lock.writable && (out.exists() || parts.exists()) {
            return Err(unwritable(out).into());
        }
        // The old table stays until the new one replaces it; none of its rows is read.
        store::remove_parts_for_fresh(out)?;
        store::Existing::default()
    } else {
        store::existing(out, source.plan, &|key| keys.wanted(source, key))?
    };
    let held: HashSet<u128> = existing.rows.keys().filter_map(|k| packed(k)).collect();
    let mut pending: Vec<u64> = keys
        .ids
        .iter()
        .filter(|(key, _)| !held.contains(*key))
        .map(|(_, &id)| id)
        .collect();
    pending.sort_unstable();
    let share = source.count();
    let current = pending.is_empty()
        && existing.parts.is_empty()
        && existing.table.as_ref().is_some_and(|(m, rows)| {
            m.plan_hash == meta.plan_hash
                && m.shard == meta.shard
                && *rows as u64 == share
                // A table of an earlier version gains the model and the sweep file it was
                // made from, where the folder can be written.
                && (m.model_toml.is_some() || !lock.writable)
        });
    if !lock.writable && !current {
        return Err(unwritable(out).into());
    }
    Ok(Resumed {
        existing,
        pending,
        current,
    })
}
