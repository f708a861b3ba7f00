//! The calling thread's CPU time, in seconds.
//!
//! Every per-core figure of the benchmarks (triangles per CPU-second of
//! `uts render --json`, the codec benchmarks' on-CPU rates) divides by this
//! clock. It is `clock_gettime(CLOCK_THREAD_CPUTIME_ID)`, which adds the
//! running slice up to the call. Linux's `/proc/thread-self/schedstat`,
//! read before, is brought up to date only at ticks and switches, so on a
//! thread that is still running it is off by up to a tick
//! (`scripts/schedstat_lag.py`: 6.6-11.9 ms for a 10.0 ms busy loop on
//! this machine), and CPU times of a few milliseconds came out far off.

/// CPU time the calling thread has run, in seconds since an arbitrary
/// start (only differences mean anything), or `None` where the platform
/// has no per-thread CPU clock.
pub fn thread_cpu_s() -> Option<f64> {
    imp::thread_cpu_s()
}

/// CPU time all threads of this process have run, exited ones included,
/// in seconds since an arbitrary start, or `None` where the platform has
/// no process CPU clock.
pub fn process_cpu_s() -> Option<f64> {
    imp::process_cpu_s()
}

#[cfg(unix)]
mod imp {
    fn clock_s(clock: libc::clockid_t) -> Option<f64> {
        let mut ts = libc::timespec {
            tv_sec: 0,
            tv_nsec: 0,
        };
        // SAFETY: `ts` is a valid, writable `timespec` for the duration of
        // the call, and `clock_gettime` writes nothing else; an unsupported
        // clock is reported by the return value, not by undefined behaviour.
        let rc = unsafe { libc::clock_gettime(clock, &mut ts) };
        (rc == 0).then_some(ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9)
    }

    pub fn thread_cpu_s() -> Option<f64> {
        clock_s(libc::CLOCK_THREAD_CPUTIME_ID)
    }

    pub fn process_cpu_s() -> Option<f64> {
        clock_s(libc::CLOCK_PROCESS_CPUTIME_ID)
    }
}

#[cfg(not(unix))]
mod imp {
    pub fn thread_cpu_s() -> Option<f64> {
        None
    }

    pub fn process_cpu_s() -> Option<f64> {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::thread_cpu_s;
    use std::time::{Duration, Instant};

    /// A busy thread's CPU time grows with its wall time, and a sleeping
    /// one's does not: the clock counts this thread's running slices,
    /// the current one included. (Bounds are loose: a loaded machine may
    /// preempt the loop, so only "at most the wall time" is exact.)
    #[test]
    fn counts_the_running_thread_and_not_its_sleep() {
        let Some(c0) = thread_cpu_s() else {
            eprintln!("skipped: no per-thread CPU clock on this platform");
            return;
        };
        let w0 = Instant::now();
        let mut x = 0u64;
        while w0.elapsed() < Duration::from_millis(30) {
            x = x.wrapping_mul(6364136223846793005).wrapping_add(1);
        }
        std::hint::black_box(x);
        let busy_wall = w0.elapsed().as_secs_f64();
        let c1 = thread_cpu_s().unwrap();
        assert!(c1 - c0 <= busy_wall + 1e-3, "{} > {}", c1 - c0, busy_wall);
        assert!(c1 - c0 > 0.0);
        std::thread::sleep(Duration::from_millis(30));
        let c2 = thread_cpu_s().unwrap();
        assert!(c2 - c1 < 0.02, "a 30 ms sleep cost {} s of CPU", c2 - c1);
    }

    /// The process clock counts a thread that has exited.
    #[test]
    fn the_process_clock_counts_exited_threads() {
        let Some(p0) = super::process_cpu_s() else {
            eprintln!("skipped: no process CPU clock on this platform");
            return;
        };
        let spent = std::thread::spawn(|| {
            let c0 = thread_cpu_s().unwrap_or(0.0);
            let w0 = Instant::now();
            let mut x = 1u64;
            while w0.elapsed() < Duration::from_millis(20) {
                x = x.wrapping_mul(6364136223846793005).wrapping_add(1);
            }
            std::hint::black_box(x);
            thread_cpu_s().unwrap_or(0.0) - c0
        })
        .join()
        .unwrap();
        let p1 = super::process_cpu_s().unwrap();
        assert!(p1 - p0 >= spent - 1e-6, "{} < {}", p1 - p0, spent);
    }
}
