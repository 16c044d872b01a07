//! A run's first phase: the key of every job of its share, made in parallel, and each key's
//! first job, so that a design standing at several places of a plan (Morris trajectories
//! share grid points; an axis may repeat a value) runs once while the table has a row per
//! place.
//!
//! The keys are made a block at a time and folded into one map of 16-byte keys (a job key is
//! 32 hex digits), never collected as text: a share of 2²² jobs holds about 100 MB here, where
//! the keys as strings in two maps and a list took 1.4 GB.

use std::collections::HashMap;
use std::collections::hash_map::Entry;

use rayon::prelude::*;

use super::{MAX_THREADS, RunError, Source, index_of, thread_pool};

/// Jobs whose keys are made together before they are folded into the map: enough to keep
/// every thread busy, few enough that the block's keys are a few megabytes.
const BLOCK: u64 = 1 << 16;

/// A job key as the number its 32 lower-case hex digits spell (None: not a key this program
/// writes, which no job of a plan has).
pub(super) fn packed(job_key: &str) -> Option<u128> {
    if job_key.len() != 32
        || !job_key
            .bytes()
            .all(|b| matches!(b, b'0'..=b'9' | b'a'..=b'f'))
    {
        return None;
    }
    u128::from_str_radix(job_key, 16).ok()
}

/// The jobs of a run's share by key.
pub(super) struct Keys {
    /// The first job (its id in the source) of each key: the jobs to run or resume.
    pub(super) ids: HashMap<u128, u64>,
    /// The later jobs of a key met before, as (id, the first job's id): their rows are the
    /// first's, copied.
    pub(super) copies: Vec<(u64, u64)>,
}

impl Keys {
    /// The place in the table (plan index) of the job whose key is `job_key`, if the share
    /// has it.
    pub(super) fn wanted(&self, source: &Source<'_>, job_key: &str) -> Option<u64> {
        let id = *self.ids.get(&packed(job_key)?)?;
        Some(index_of(source, id))
    }
}

/// The keys of the source's jobs, made on at most `threads` threads.
pub(super) fn job_keys(source: &Source<'_>, threads: usize) -> Result<Keys, RunError> {
    let share = source.count();
    // Making a key formats the design and hashes it: for a large plan, a share of the run
    // worth spreading over the threads. This pool is sized by the plan; the jobs' pool by
    // the jobs left to run, which a resumed run knows only from the keys.
    let keys_pool = thread_pool(threads.clamp(1, MAX_THREADS).min(share.max(1) as usize))?;
    let mut keys = Keys {
        ids: HashMap::with_capacity(share.min(u64::from(u32::MAX)) as usize),
        copies: Vec::new(),
    };
    let mut start = 0;
    while start < share {
        let end = (start + BLOCK).min(share);
        let block: Vec<u128> = keys_pool.install(|| {
            (start..end)
                .into_par_iter()
                .map(|id| packed(&source.spec(id).job_key).expect("a job key is 32 hex digits"))
                .collect()
        });
        for (id, key) in (start..end).zip(block) {
            match keys.ids.entry(key) {
                Entry::Occupied(e) => keys.copies.push((id, *e.get())),
                Entry::Vacant(e) => {
                    e.insert(id);
                }
            }
        }
        start = end;
    }
    Ok(keys)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_key_is_packed_from_its_32_hex_digits_and_nothing_else() {
        assert_eq!(packed("0000000000000000000000000000000f"), Some(15));
        assert_eq!(packed("ffffffffffffffffffffffffffffffff"), Some(u128::MAX));
        for bad in [
            "",
            "f",
            "+000000000000000000000000000000f",
            "0000000000000000000000000000000g",
            "0000000000000000000000000000000F",
        ] {
            assert_eq!(packed(bad), None, "{bad:?}");
        }
        assert_eq!(packed(&"0".repeat(33)), None);
    }
}
