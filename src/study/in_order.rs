//! Independent jobs on several threads, their results handed back in job order: what lets a
//! sweep run its runs side by side and still write its table in run order, whatever the
//! number of threads or which run finishes first.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc;

/// Runs `job(k)` for k in 0..n on `threads` threads (1: one after the other on the calling
/// thread) and calls `done(k, result)` on the calling thread in the order k = 0, 1, …, each as
/// soon as its result and all before it are in. When `done` returns `false` no further job
/// starts; the jobs already running finish and are handed back (in order, after the last
/// contiguous one), the others never run.
pub fn run_in_order<T, J, D>(n: usize, threads: usize, job: J, mut done: D)
where
    T: Send,
    J: Fn(usize) -> T + Sync,
    D: FnMut(usize, T) -> bool,
{
    if threads <= 1 || n <= 1 {
        for k in 0..n {
            if !done(k, job(k)) {
                return;
            }
        }
        return;
    }
    let next = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    let (tx, rx) = mpsc::channel::<(usize, T)>();
    std::thread::scope(|scope| {
        for _ in 0..threads.min(n) {
            let tx = tx.clone();
            let (next, stop, job) = (&next, &stop, &job);
            scope.spawn(move || loop {
                if stop.load(Ordering::SeqCst) {
                    break;
                }
                let k = next.fetch_add(1, Ordering::SeqCst);
                if k >= n {
                    break;
                }
                if tx.send((k, job(k))).is_err() {
                    break;
                }
            });
        }
        drop(tx);
        let mut waiting = BTreeMap::new();
        let mut expect = 0;
        let mut stopped = false;
        for (k, r) in rx {
            waiting.insert(k, r);
            while let Some(r) = waiting.remove(&expect) {
                if !stopped && !done(expect, r) {
                    stopped = true;
                    stop.store(true, Ordering::SeqCst);
                }
                expect += 1;
            }
        }
        // After a stop: what was running when it came, past a job that never started.
        for (k, r) in waiting {
            if !stopped {
                break;
            }
            done(k, r);
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn results_come_back_in_job_order_for_any_thread_count() {
        for threads in [1, 2, 3, 8] {
            let mut seen = Vec::new();
            // later jobs finish first
            run_in_order(
                6,
                threads,
                |k| {
                    std::thread::sleep(std::time::Duration::from_millis(5 * (6 - k) as u64));
                    k * k
                },
                |k, r| {
                    seen.push((k, r));
                    true
                },
            );
            let want: Vec<_> = (0..6).map(|k| (k, k * k)).collect();
            assert_eq!(seen, want, "{threads} threads");
        }
    }

    #[test]
    fn a_stop_starts_no_further_job() {
        let started = AtomicUsize::new(0);
        let mut seen = Vec::new();
        run_in_order(
            1000,
            2,
            |k| {
                started.fetch_add(1, Ordering::SeqCst);
                std::thread::sleep(std::time::Duration::from_millis(1));
                k
            },
            |k, _| {
                seen.push(k);
                k < 3
            },
        );
        assert_eq!(&seen[..4], &[0, 1, 2, 3]);
        // only the jobs already taken when the stop came ran after it (1 ms each: the other
        // 996 would take half a second)
        assert!(started.load(Ordering::SeqCst) < 1000, "{started:?}");
    }
}
