//! Keeps the pool's other worker stealing while a step runs. A rayon worker with nothing to do
//! sleeps, and a sleeping worker takes about 28 microseconds to wake on this project's VM (a
//! join of two 20-microsecond halves took 48 after 50 microseconds of serial work, 21 with the
//! worker kept awake): a step of `funnel-36-high` has a dozen parallel phases between serial
//! ones, each a few tens of microseconds long, and each paid the wake-up. The results do not
//! depend on which thread runs which task (each primitive writes its own output), so no bit
//! changes.

use std::sync::atomic::{AtomicBool, Ordering};

/// Idle polls between two yields of the time slice (`std::thread::yield_now`): where the
/// worker shares a core with the step's thread, it gives that thread the core back.
const SPINS_PER_YIELD: u32 = 64;

/// Runs `job` on the current thread of a rayon pool while, with `awake`, one other worker
/// polls for the tasks it forks (`rayon::yield_now`) instead of sleeping between them; that
/// worker returns to the pool when `job` ends (or unwinds). (In a pool of one thread the caller
/// takes the polling half back itself, and nothing polls.)
pub(crate) fn with_a_worker_awake<R: Send>(awake: bool, job: impl FnOnce() -> R + Send) -> R {
    if !awake {
        return job();
    }
    let done = AtomicBool::new(false);
    let caller = rayon::current_thread_index();
    let (result, ()) = rayon::join(
        || {
            let _done = SetOnDrop(&done);
            job()
        },
        || {
            // the caller pops this half itself where no worker took it while `job` ran (or
            // while a join inside `job` waited): it must not poll there, `job` would never end
            if rayon::current_thread_index() == caller {
                return;
            }
            let mut idle = 0u32;
            while !done.load(Ordering::Acquire) {
                if rayon::yield_now() == Some(rayon::Yield::Executed) {
                    idle = 0;
                } else if idle < SPINS_PER_YIELD {
                    idle += 1;
                    std::hint::spin_loop();
                } else {
                    idle = 0;
                    std::thread::yield_now();
                }
            }
        },
    );
    result
}

/// Sets the flag when dropped, also while unwinding.
struct SetOnDrop<'a>(&'a AtomicBool);

impl Drop for SetOnDrop<'_> {
    fn drop(&mut self) {
        self.0.store(true, Ordering::Release);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_job_runs_once_and_its_forks_complete() {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
        for awake in [false, true] {
            let runs = std::sync::atomic::AtomicUsize::new(0);
            let sum = pool.install(|| {
                with_a_worker_awake(awake, || {
                    use rayon::prelude::*;
                    runs.fetch_add(1, Ordering::Relaxed);
                    (0..10_000u32).into_par_iter().with_min_len(100).map(|x| u64::from(x) * u64::from(x)).sum::<u64>()
                })
            });
            assert_eq!(sum, (0..10_000u64).map(|x| x * x).sum::<u64>());
            assert_eq!(runs.load(Ordering::Relaxed), 1);
        }
    }

    #[test]
    fn a_pool_of_one_thread_runs_the_job_alone() {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
        let (a, b) = pool.install(|| with_a_worker_awake(true, || rayon::join(|| 1, || 2)));
        assert_eq!((a, b), (1, 2));
    }

    /// A join returns once both halves have: were the flag not set while the job unwinds, the
    /// polling half (taken by the other worker while the job sleeps) would never return, and
    /// neither would this test.
    #[test]
    fn a_panicking_job_releases_the_worker() {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
        let r = pool.install(|| {
            std::panic::catch_unwind(|| {
                with_a_worker_awake(true, || {
                    std::thread::sleep(std::time::Duration::from_millis(20));
                    panic!("boom")
                })
            })
        });
        assert!(r.is_err());
    }
}
