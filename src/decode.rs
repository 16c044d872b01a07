//! Decoding a file another program wrote (a results table, a measured signal), whose damage
//! can make a decoder panic instead of returning an error: polars' Parquet reader asserts on
//! page lengths and unwraps thrift fields it finds inconsistent.
//!
//! [`guarded`] turns such a panic into `None`, and keeps the panic's message and backtrace off
//! stderr while any decoding runs, so that a damaged file gets one error line from its reader
//! and never a panic report. The panic hook this installs once delegates every other panic
//! (a bug anywhere else) to the hook that was there before.

use std::panic::{self, AssertUnwindSafe};
use std::sync::Once;
use std::sync::atomic::{AtomicUsize, Ordering};

/// How many decodings run now, on any thread. A decoder may panic on a thread of its own pool
/// (polars' workers), where a thread-local flag would not be seen.
static DECODING: AtomicUsize = AtomicUsize::new(0);

static QUIET_HOOK: Once = Once::new();

/// Runs `decode`, and returns `None` if it panicked (its message left unprinted).
pub fn guarded<T>(decode: impl FnOnce() -> T) -> Option<T> {
    QUIET_HOOK.call_once(|| {
        let before = panic::take_hook();
        panic::set_hook(Box::new(move |info| {
            if DECODING.load(Ordering::SeqCst) == 0 {
                before(info);
            }
        }));
    });
    DECODING.fetch_add(1, Ordering::SeqCst);
    let outcome = panic::catch_unwind(AssertUnwindSafe(decode));
    DECODING.fetch_sub(1, Ordering::SeqCst);
    outcome.ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_panic_is_none_and_a_value_is_kept() {
        assert_eq!(guarded(|| 7), Some(7));
        let panicked: Option<()> = guarded(|| panic!("a damaged page"));
        assert_eq!(panicked, None);
        assert_eq!(DECODING.load(Ordering::SeqCst), 0);
    }
}
