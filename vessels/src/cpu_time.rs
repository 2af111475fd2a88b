//! CPU time of the calling thread and of the whole process, for benchmarks that must not
//! count time the scheduler gave to other processes.
//!
//! Both read the kernel's own accounting through `clock_gettime` (exact to the nanosecond,
//! unlike tick-sampled counters such as `/proc/self/stat`), via the `nix` crate: no
//! hand-written `unsafe`. Unix only; elsewhere, and if the clock cannot be read, `None`.

/// Seconds the calling thread has run on a core (`CLOCK_THREAD_CPUTIME_ID`).
pub fn thread_cpu_s() -> Option<f64> {
    imp::read(imp::Clock::Thread)
}

/// Seconds all threads of this process have run on a core, those that have ended included
/// (`CLOCK_PROCESS_CPUTIME_ID`).
pub fn process_cpu_s() -> Option<f64> {
    imp::read(imp::Clock::Process)
}

#[cfg(any(target_os = "linux", target_os = "android", target_os = "freebsd"))]
mod imp {
    use nix::time::{ClockId, clock_gettime};

    pub enum Clock {
        Thread,
        Process,
    }

    pub fn read(clock: Clock) -> Option<f64> {
        let id = match clock {
            Clock::Thread => ClockId::CLOCK_THREAD_CPUTIME_ID,
            Clock::Process => ClockId::CLOCK_PROCESS_CPUTIME_ID,
        };
        let t = clock_gettime(id).ok()?;
        Some(t.tv_sec() as f64 + t.tv_nsec() as f64 * 1e-9)
    }
}

#[cfg(not(any(target_os = "linux", target_os = "android", target_os = "freebsd")))]
mod imp {
    pub enum Clock {
        Thread,
        Process,
    }

    pub fn read(_: Clock) -> Option<f64> {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::{Duration, Instant};

    /// Spins until the calling thread has run `cpu_s` on a core (at most 60 s of wall time,
    /// the machine may be shared); returns the wall time it took (s).
    fn spin_for_cpu(cpu_s: f64) -> f64 {
        let (start, t0, mut x) = (Instant::now(), thread_cpu_s().unwrap(), 1u64);
        while thread_cpu_s().unwrap() - t0 < cpu_s {
            assert!(
                start.elapsed() < Duration::from_secs(60),
                "thread CPU clock stuck"
            );
            for _ in 0..10_000 {
                x = std::hint::black_box(x.wrapping_mul(6_364_136_223_846_793_005) | 1);
            }
        }
        start.elapsed().as_secs_f64()
    }

    #[test]
    fn thread_time_counts_work_and_not_sleep() {
        let a = thread_cpu_s().expect("thread CPU clock");
        std::thread::sleep(Duration::from_millis(200));
        let b = thread_cpu_s().unwrap();
        assert!(b - a < 0.05, "slept 0.2 s, thread CPU advanced {} s", b - a);
        let wall = spin_for_cpu(0.1);
        let c = thread_cpu_s().unwrap();
        // One thread cannot run longer than the wall clock.
        assert!(
            c - b >= 0.1 && c - b <= wall + 1e-3,
            "CPU {} s in {wall} s",
            c - b
        );
    }

    #[test]
    fn process_time_includes_other_threads() {
        let (p0, t0) = (
            process_cpu_s().expect("process CPU clock"),
            thread_cpu_s().unwrap(),
        );
        std::thread::spawn(|| spin_for_cpu(0.1)).join().unwrap();
        let (p1, t1) = (process_cpu_s().unwrap(), thread_cpu_s().unwrap());
        assert!(t1 - t0 < 0.05, "the waiting thread ran {} s", t1 - t0);
        assert!(
            p1 - p0 >= 0.1,
            "a thread ran 0.1 s, process CPU advanced {} s",
            p1 - p0
        );
    }
}
