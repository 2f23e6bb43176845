//! Timing on the thread's CPU clock (`CLOCK_THREAD_CPUTIME_ID`): on a shared machine the wall
//! clock also counts the time the thread waits for a core; its CPU time does not.

use std::hint::black_box;
use std::time::Duration;

/// CPU time of this thread.
pub fn cpu() -> Duration {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec; CLOCK_THREAD_CPUTIME_ID exists on Linux.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    assert_eq!(rc, 0, "clock_gettime(CLOCK_THREAD_CPUTIME_ID)");
    Duration::new(ts.tv_sec as u64, ts.tv_nsec as u32)
}

/// CPU time of this thread, ns.
pub fn cpu_ns() -> f64 {
    cpu().as_nanos() as f64
}

/// Thread CPU time of `f`, ns.
pub fn time_ns(f: impl FnOnce()) -> f64 {
    let t0 = cpu_ns();
    f();
    cpu_ns() - t0
}

/// `iters` runs of `f`, timed on the thread's CPU clock (for criterion's `iter_custom`).
pub fn cpu_iters<T>(iters: u64, mut f: impl FnMut() -> T) -> Duration {
    let t0 = cpu();
    for _ in 0..iters {
        black_box(f());
    }
    cpu() - t0
}

/// A bench routine: one step per call of a simulation that restarts from a clone of `start`
/// every `every` steps, so that a long benchmark stays in the range of states it was set up
/// for. Call `k` since the last restart steps at time `k·h` with `step` and returns what it
/// returns.
pub fn restarting<S: Clone, W>(
    start: S,
    every: u64,
    h: f64,
    mut step: impl FnMut(&mut S, f64) -> W,
) -> impl FnMut() -> W {
    let mut sim = start.clone();
    let mut k = 0u64;
    move || {
        if k == every {
            sim = start.clone();
            k = 0;
        }
        let t = k as f64 * h;
        let w = step(&mut sim, t);
        k += 1;
        w
    }
}
