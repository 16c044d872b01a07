//! A run's last phase: the consolidated table, every row in plan order (a design met at
//! several places copied to each), written at once, and the parts it replaces removed.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use super::{RunError, Source, index_of};
use crate::sweep::row::JobRow;
use crate::sweep::store::{self, TableMeta};

/// Writes the table `out` of `rows` and of the `copies` of them, removes the parts the rows
/// came from, and returns the wall time of the writing and removing (s).
pub(super) fn consolidate(
    source: &Source<'_>,
    rows: &mut Vec<JobRow>,
    copies: &[(u64, u64)],
    out: &Path,
    param_keys: &[String],
    meta: &TableMeta,
    written_parts: &[PathBuf],
) -> Result<f64, RunError> {
    // A key's rows stand at the place of its first job, where the run or the resume put it.
    let by_place: HashMap<u64, usize> = rows
        .iter()
        .enumerate()
        .map(|(i, r)| (r.plan_index, i))
        .collect();
    let extra: Vec<JobRow> = copies
        .iter()
        .map(|&(id, first)| {
            let mut row = rows[by_place[&index_of(source, first)]].clone();
            row.plan_index = index_of(source, id);
            row.sample_index = source.spec(id).sample_index;
            row
        })
        .collect();
    rows.extend(extra);
    let t = Instant::now();
    rows.sort_by_key(|r| r.plan_index);
    store::write_table(out, rows, param_keys, meta, store::Kind::Table)?;
    // The table holds them all now; a temporary file left by a killed run goes too.
    for part in written_parts {
        let _ = std::fs::remove_file(part);
    }
    let parts = store::parts_dir(out);
    store::remove_stale_temporaries(&parts, "");
    let _ = std::fs::remove_dir(&parts);
    Ok(t.elapsed().as_secs_f64())
}
