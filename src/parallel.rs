//! Keeping the rayon pool's idle threads at hand through a run of many short fork–joins.
//!
//! A film's Newton iteration forks work onto the pool's second core two or three times per
//! iteration (the Jacobian beside the residual, the position derivatives beside the
//! factorization), each fork some tens of microseconds long, with 50–100 µs of serial work
//! between them. An idle rayon worker goes to sleep after a few dozen rounds of looking for
//! work, so every fork paid a futex wake-up on the calling core and the sleeper's start-up
//! latency on the critical path (BENCHMARKS.md, session 31). [`with_pool_at_hand`] keeps one
//! idle worker polling for work through a whole run instead, so that it takes each fork as
//! soon as it is pushed. What runs where changes no result: every fork computes exactly what
//! it computes on one thread.
//!
//! This module knows rayon only, nothing of films or engines.

use std::sync::atomic::{AtomicBool, Ordering};

/// Idle polls spent pausing in place before the poller starts yielding its core to the
/// operating system on each poll (about 0.1 ms): long enough to bridge the serial work between
/// one film iteration's forks, short enough not to starve other processes for long (a test
/// harness running tests beside the run).
const POLLS_BEFORE_YIELDING: u32 = 512;

/// The longest one poller job polls before it hands over to a fresh copy of itself (queued
/// behind whatever else the pool has to do) and returns. The bound is what keeps the poller
/// safe where runs are nested in parallel work (the bearings of a study run side by side,
/// each in its own run): a worker that picks up another run's poller while it waits for a
/// fork of its own gets back to its own work within a slice, so two runs can never wait on
/// each other's pollers.
const SLICE: std::time::Duration = std::time::Duration::from_micros(200);

/// Runs `run` on the current thread while an idle worker of the current rayon pool polls the
/// pool for work until `run` returns (or panics), instead of going to sleep between forks.
/// Outside a rayon worker, or in a pool of one thread, simply runs `run`. When the pool has
/// no idle worker the poller is never started and costs nothing beyond one job on the deque.
pub fn with_pool_at_hand<R>(run: impl FnOnce() -> R) -> R {
    if rayon::current_thread_index().is_none() || rayon::current_num_threads() < 2 {
        return run();
    }
    let done = AtomicBool::new(false);
    rayon::in_place_scope(|scope| {
        let done = &done;
        scope.spawn(move |s| poll_until(s, done, 0));
        // Set on the way out however `run` ends: the scope waits for the poller.
        let _stop = SetOnDrop(done);
        run()
    })
}

/// Sets its flag when dropped.
struct SetOnDrop<'a>(&'a AtomicBool);

impl Drop for SetOnDrop<'_> {
    fn drop(&mut self) {
        self.0.store(true, Ordering::Release);
    }
}

/// Executes the pool's pending jobs as they appear until `done` is set, for at most one
/// [`SLICE`]; then queues a fresh poller (carrying the count of idle polls) and returns.
fn poll_until<'s>(scope: &rayon::Scope<'s>, done: &'s AtomicBool, mut idle: u32) {
    let start = std::time::Instant::now();
    while !done.load(Ordering::Acquire) {
        if rayon::yield_now() == Some(rayon::Yield::Executed) {
            idle = 0;
        } else {
            idle = idle.saturating_add(1);
            if idle < POLLS_BEFORE_YIELDING {
                for _ in 0..8 {
                    std::hint::spin_loop();
                }
            } else {
                std::thread::yield_now();
            }
        }
        if start.elapsed() >= SLICE {
            scope.spawn(move |s| poll_until(s, done, idle));
            return;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::AtomicUsize;

    #[test]
    fn forks_inside_a_run_give_the_same_results_and_reach_the_other_thread() {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        let (sums, caller, elsewhere) = pool.install(|| {
            let caller = rayon::current_thread_index().unwrap();
            let elsewhere = AtomicUsize::new(0);
            let sums = with_pool_at_hand(|| {
                (0..200)
                    .map(|i: u64| {
                        let (a, b) = rayon::join(
                            || (0..1000 * i).sum::<u64>(),
                            || {
                                if rayon::current_thread_index() != Some(caller) {
                                    elsewhere.fetch_add(1, Ordering::Relaxed);
                                }
                                (0..1000 * i).map(|x| 2 * x).sum::<u64>()
                            },
                        );
                        a + b
                    })
                    .collect::<Vec<_>>()
            });
            // However busy the machine: the poller takes a fork sooner or later (each one
            // spins until it has run somewhere; at most 10 s of trying).
            let t = std::time::Instant::now();
            while elsewhere.load(Ordering::Relaxed) == 0 && t.elapsed().as_secs() < 10 {
                with_pool_at_hand(|| {
                    rayon::join(
                        || std::thread::sleep(std::time::Duration::from_millis(1)),
                        || {
                            if rayon::current_thread_index() != Some(caller) {
                                elsewhere.fetch_add(1, Ordering::Relaxed);
                            }
                        },
                    )
                });
            }
            (sums, caller, elsewhere.load(Ordering::Relaxed))
        });
        let expected: Vec<u64> = (0..200u64)
            .map(|i| 3 * (1000 * i) * (1000 * i).saturating_sub(1) / 2)
            .collect();
        assert_eq!(sums, expected);
        assert!(caller < 2);
        assert!(elsewhere > 0, "no fork ran on the poller");
    }

    #[test]
    fn a_poller_returns_within_a_slice_while_its_run_goes_on() {
        // The property that keeps runs side by side (the bearings of a study) from waiting on
        // each other's pollers: a worker that picks up a poller is given back within a slice
        // even though the run it polls for has not ended, leaving a fresh poller queued.
        // Called inline here, as a waiting worker would execute a stolen poller; 5 s bounds a
        // 0.2 ms slice on however busy a machine, and a poller that never returned would hang
        // the receiving end of the channel until the timeout fails the test.
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(2)
                .build()
                .unwrap();
            pool.install(|| {
                let done = AtomicBool::new(false);
                rayon::scope(|s| {
                    let t = std::time::Instant::now();
                    poll_until(s, &done, 0);
                    let _ = tx.send(t.elapsed());
                    done.store(true, Ordering::Release);
                });
            });
        });
        let took = rx
            .recv_timeout(std::time::Duration::from_secs(5))
            .expect("the poller kept its worker until the run ended");
        assert!(took >= SLICE, "returned before its slice: {took:?}");
    }

    #[test]
    fn a_panic_in_run_stops_the_poller_and_propagates() {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        let r = pool.install(|| {
            std::panic::catch_unwind(|| with_pool_at_hand(|| panic!("inside the run")))
        });
        assert!(r.is_err());
    }

    #[test]
    fn outside_a_pool_it_just_runs() {
        assert_eq!(with_pool_at_hand(|| 7), 7);
    }
}
