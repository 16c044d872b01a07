//! The CPU clocks a run's summary is measured with: a thread's own time and the process's,
//! so that the jobs' physics and the executor's own work add up to the process's CPU time.

use std::time::Instant;

/// A stopwatch of the calling thread's own work: its CPU time where the platform gives it,
/// else the wall time.
pub(super) struct OwnTime {
    wall: Instant,
    cpu_s: Option<f64>,
}

impl OwnTime {
    /// Starts the stopwatch on the calling thread.
    pub(super) fn start() -> Self {
        Self {
            wall: Instant::now(),
            cpu_s: thread_cpu_s(),
        }
    }

    /// The calling thread's CPU time since [`OwnTime::start`] (s; None without a thread CPU
    /// clock); called on the thread that started it.
    pub(super) fn cpu_s(&self) -> Option<f64> {
        Some(thread_cpu_s()? - self.cpu_s?)
    }

    /// The calling thread's work since [`OwnTime::start`] (s); called on the thread that
    /// started it.
    pub(super) fn elapsed_s(&self) -> f64 {
        match (self.cpu_s, thread_cpu_s()) {
            (Some(start), Some(now)) => now - start,
            _ => self.wall.elapsed().as_secs_f64(),
        }
    }
}

/// The calling thread's CPU time (s).
#[cfg(all(target_os = "linux", target_env = "gnu"))]
fn thread_cpu_s() -> Option<f64> {
    let mut t = std::mem::MaybeUninit::<libc::timespec>::uninit();
    // SAFETY: clock_gettime writes the timespec it is handed, and only that.
    if unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, t.as_mut_ptr()) } != 0 {
        return None;
    }
    // SAFETY: the call succeeded, so it wrote the whole timespec.
    let t = unsafe { t.assume_init() };
    Some(t.tv_sec as f64 + t.tv_nsec as f64 * 1e-9)
}

/// None: no thread CPU clock is read here, and [`OwnTime`] falls back to the wall time.
#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
fn thread_cpu_s() -> Option<f64> {
    None
}

/// The CPU time of the whole process, every thread's (s).
#[cfg(all(target_os = "linux", target_env = "gnu"))]
pub(super) fn process_cpu_s() -> Option<f64> {
    let mut t = std::mem::MaybeUninit::<libc::timespec>::uninit();
    // SAFETY: clock_gettime writes the timespec it is handed, and only that.
    if unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, t.as_mut_ptr()) } != 0 {
        return None;
    }
    // SAFETY: the call succeeded, so it wrote the whole timespec.
    let t = unsafe { t.assume_init() };
    Some(t.tv_sec as f64 + t.tv_nsec as f64 * 1e-9)
}

/// None: no process CPU clock is read here, and the summary falls back to wall times.
#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
pub(super) fn process_cpu_s() -> Option<f64> {
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    /// A part's time is the writing thread's work: time the thread does not run (here asleep;
    /// the writer, when the jobs hold the cores, is runnable but not running) adds to the
    /// wall time, not to its own. A check of the clock read, not of a preemption, which a
    /// test cannot bring about reliably.
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    #[test]
    fn own_time_leaves_out_the_time_a_thread_waits() {
        let t = OwnTime::start();
        std::thread::sleep(Duration::from_millis(200));
        assert!(t.wall.elapsed() >= Duration::from_millis(200));
        let own = t.elapsed_s();
        assert!(
            (0.0..0.05).contains(&own),
            "{own} s of its own while asleep"
        );
    }
}
