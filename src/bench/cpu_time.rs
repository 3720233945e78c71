//! The calling thread's CPU time. On the shared 2-core machine other jobs take turns on the
//! cores, so wall time over-states what one core needs; a benchmark reports both.

/// CPU seconds the calling thread has used (`None` where the platform gives no thread clock).
pub fn thread_cpu_s() -> Option<f64> {
    #[cfg(unix)]
    {
        clock_s(libc::CLOCK_THREAD_CPUTIME_ID)
    }
    #[cfg(not(unix))]
    {
        None
    }
}

/// CPU seconds used by this process, all threads (`None` where there is no such clock).
pub fn process_cpu_s() -> Option<f64> {
    #[cfg(unix)]
    {
        clock_s(libc::CLOCK_PROCESS_CPUTIME_ID)
    }
    #[cfg(not(unix))]
    {
        None
    }
}

#[cfg(unix)]
fn clock_s(clock: libc::clockid_t) -> Option<f64> {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec; the call only writes it.
    let rc = unsafe { libc::clock_gettime(clock, &mut ts) };
    (rc == 0).then_some(ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9)
}
