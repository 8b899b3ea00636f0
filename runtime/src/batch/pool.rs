//! The threads a batch is split over: the calling thread works with the pool's workers,
//! and a worker spins for a while after each batch before it parks.
//!
//! Why not a rayon pool (what the batch path used first): there the calling thread sleeps
//! until the workers have finished, and idle workers go to sleep after a few dozen yields,
//! so every call pays for waking threads twice. On a virtual machine, where waking a thread
//! on an idle virtual CPU is slow, that cost was more than the work: on a 2-core VM (AMD
//! EPYC, AVX-512), `pool.install` of two empty jobs took 24-34 µs, and baxter_right's
//! 1024-state `rnea` batch took 207 µs on two threads against 83 on one. Here the caller
//! takes chunks itself from the first moment, so a worker that wakes late costs nothing but
//! its share of the work, and workers that spin between calls (as OpenMP's do, which is
//! how Pinocchio's `rneaInParallel` scales on the same VM) pick the next call up at once.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, TryLockError};
use std::thread::{self, Thread};
use std::time::{Duration, Instant};

/// How long an idle worker spins (yielding between spins) for the next call before it
/// parks: a loop that calls `eval_batch` back to back keeps its workers awake, and a
/// program that stops calling costs at most this much CPU per worker.
const SPIN: Duration = Duration::from_micros(200);

/// A job: called once on the calling thread (with 0) and on each worker that takes it
/// (with its number, 1 ..); it must hand out its own work (e.g. by an atomic counter).
pub(super) type Job<'a> = dyn Fn(usize) + Sync + 'a;

/// A published job, its lifetime erased. Valid while it is in [`Shared::slot`]: the
/// caller takes it out, then waits for every worker that took it (see [`Pool::run`]).
#[derive(Clone, Copy)]
struct JobPtr {
    generation: u64,
    job: *const Job<'static>,
}

// SAFETY: the pointee is `Sync`, and `Pool::run` keeps it alive while a worker holds it.
unsafe impl Send for JobPtr {}

struct Shared {
    /// Bumped once per published job; idle workers watch it.
    generation: AtomicU64,
    /// The current job; `None` once its caller has closed it.
    slot: Mutex<Option<JobPtr>>,
    /// Workers inside the current job.
    active: AtomicUsize,
    /// A worker's call of the job panicked.
    panicked: AtomicBool,
}

/// A calling thread plus `workers` threads.
pub(super) struct Pool {
    shared: Arc<Shared>,
    workers: Vec<Thread>,
    /// Held by the one caller whose job the workers see.
    busy: Mutex<()>,
}

/// `m.lock()`, also when a panic poisoned it (what it guards stays consistent: chunks
/// and copies of a robot that a panicking call leaves are never read again).
pub(super) fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

/// Spins while `busy` holds, yielding to other threads every 64 spins; with `park_after`,
/// it parks instead of yielding once that long has passed (then something must unpark
/// this thread: a token left by an unpark since the last check makes `park` return at
/// once).
fn spin_while(mut busy: impl FnMut() -> bool, park_after: Option<Duration>) {
    let deadline = park_after.map(|d| Instant::now() + d);
    let mut spins = 0u32;
    while busy() {
        spins = spins.wrapping_add(1);
        if !spins.is_multiple_of(64) {
            std::hint::spin_loop();
        } else if deadline.is_some_and(|d| Instant::now() >= d) {
            thread::park();
        } else {
            thread::yield_now();
        }
    }
}

impl Pool {
    /// A pool with up to `workers` threads (fewer if the system refuses to start them; the
    /// caller then does more of the work, with the same results).
    pub(super) fn new(workers: usize) -> Pool {
        let shared = Arc::new(Shared {
            generation: AtomicU64::new(0),
            slot: Mutex::new(None),
            active: AtomicUsize::new(0),
            panicked: AtomicBool::new(false),
        });
        let workers = (1..=workers)
            .map_while(|who| {
                let s = shared.clone();
                thread::Builder::new()
                    .name(format!("udq-batch-{who}"))
                    .spawn(move || work(&s, who))
                    .ok()
                    .map(|h| h.thread().clone())
            })
            .collect();
        Pool {
            shared,
            workers,
            busy: Mutex::new(()),
        }
    }

    /// Runs `job` on this thread and on every worker that is free to take it, and returns
    /// when no worker is inside it any more. If another thread is running a job on this
    /// pool, `job` runs on this thread alone. A panic in a worker's call is raised here.
    pub(super) fn run(&self, job: &Job<'_>) {
        let _busy = match self.busy.try_lock() {
            Ok(g) => g,
            Err(TryLockError::Poisoned(p)) => p.into_inner(),
            Err(TryLockError::WouldBlock) => return job(0),
        };
        let s = &*self.shared;
        let generation = s.generation.load(Ordering::Relaxed) + 1;
        // SAFETY: only the lifetime is erased. `Close` takes the pointer out of the slot
        // and waits until no worker holds it, before this function returns or unwinds.
        let job_static: *const Job<'static> = unsafe { std::mem::transmute(job as *const Job<'_>) };
        *lock(&s.slot) = Some(JobPtr {
            generation,
            job: job_static,
        });
        let close = Close(s);
        s.generation.store(generation, Ordering::Release);
        for w in &self.workers {
            w.unpark();
        }
        job(0);
        drop(close);
        if s.panicked.swap(false, Ordering::Relaxed) {
            panic!("a udq batch worker thread panicked");
        }
    }
}

/// Closes the published job when dropped (also while unwinding): no worker takes it any
/// more, and the ones that took it have left it.
struct Close<'a>(&'a Shared);

impl Drop for Close<'_> {
    fn drop(&mut self) {
        *lock(&self.0.slot) = None;
        spin_while(|| self.0.active.load(Ordering::Acquire) != 0, None);
    }
}

/// A worker: waits for a new generation (spinning for [`SPIN`], then parked), takes the
/// job if its caller has not closed it yet, runs it, and leaves it.
fn work(s: &Shared, who: usize) {
    let mut seen = s.generation.load(Ordering::Acquire);
    loop {
        // the next `run` unparks every worker
        spin_while(|| s.generation.load(Ordering::Acquire) == seen, Some(SPIN));
        let taken = {
            let slot = lock(&s.slot);
            let taken = *slot;
            if taken.is_some() {
                // counted while the slot is locked: `Close` empties the slot under the
                // same lock, so it either finds this worker counted or the slot empty
                s.active.fetch_add(1, Ordering::AcqRel);
            }
            taken
        };
        match taken {
            Some(JobPtr { generation, job }) => {
                seen = generation;
                // SAFETY: the job's caller waits in `Close` until `active` is back to 0
                let job = unsafe { &*job };
                if catch_unwind(AssertUnwindSafe(|| job(who))).is_err() {
                    s.panicked.store(true, Ordering::Relaxed);
                }
                s.active.fetch_sub(1, Ordering::Release);
            }
            None => seen = s.generation.load(Ordering::Acquire),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every item of a job is done exactly once, whoever takes it, over many calls.
    #[test]
    fn each_item_once_over_many_calls() {
        let pool = Pool::new(3);
        for round in 0..2000usize {
            let items = round % 50;
            let counts: Vec<AtomicUsize> = (0..items).map(|_| AtomicUsize::new(0)).collect();
            let next = AtomicUsize::new(0);
            pool.run(&|_who| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(c) = counts.get(i) else { break };
                c.fetch_add(1, Ordering::Relaxed);
            });
            assert!(
                counts.iter().all(|c| c.load(Ordering::Relaxed) == 1),
                "round {round}"
            );
        }
    }

    /// Callers on several threads at once: each job is done whole (a caller that finds
    /// the pool busy runs its job alone).
    #[test]
    fn concurrent_callers() {
        let pool = Arc::new(Pool::new(2));
        let handles: Vec<_> = (0..4)
            .map(|t| {
                let pool = pool.clone();
                thread::spawn(move || {
                    for _ in 0..300 {
                        let sum = AtomicUsize::new(0);
                        let next = AtomicUsize::new(0);
                        pool.run(&|_| loop {
                            let i = next.fetch_add(1, Ordering::Relaxed);
                            if i >= 100 {
                                break;
                            }
                            sum.fetch_add(i + t, Ordering::Relaxed);
                        });
                        assert_eq!(sum.load(Ordering::Relaxed), 4950 + 100 * t);
                    }
                })
            })
            .collect();
        for h in handles {
            h.join().unwrap();
        }
    }

    /// A worker's panic reaches the caller, and the pool still works after it.
    #[test]
    fn worker_panic_is_raised_and_the_pool_survives() {
        let pool = Pool::new(1);
        let mut raised = false;
        for _ in 0..200 {
            let r = catch_unwind(AssertUnwindSafe(|| {
                pool.run(&|who| {
                    if who == 1 {
                        panic!("planted");
                    }
                    // give the worker time to take the job
                    let t = Instant::now();
                    while t.elapsed() < Duration::from_micros(300) {}
                })
            }));
            if r.is_err() {
                raised = true;
                break;
            }
        }
        assert!(
            raised,
            "the worker never took the job, or its panic was lost"
        );
        let n = AtomicUsize::new(0);
        pool.run(&|_| {
            n.fetch_add(1, Ordering::Relaxed);
        });
        assert!(n.load(Ordering::Relaxed) >= 1);
    }
}
