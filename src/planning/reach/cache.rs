//! The process-wide store of reachability-map slices ([`crate::planning::ReachSlice`]): each slice is
//! built once, on first use, and shared by every job after.
//!
//! A slice is built on a pool of its own ([`build_pool`], as many threads as the pool of the
//! caller), never on the pool of the plans. A caller that finds the slice being built by
//! another waits for it, taking on its own pool's pending work meanwhile, so that two plans
//! needing the same slice at once neither build it twice nor leave a worker idle. This is
//! free of deadlock because a build depends on nothing but the threads of the build pool:
//! those run only pieces of builds, and a build that asks for a slice builds it itself
//! without waiting. A wait therefore ends when that build ends, whatever the waiting thread
//! ran meanwhile — which a build on the plans' pool could not promise: a worker running a
//! piece of a build may take on, while it waits for the rest of its piece, a job that waits
//! for that same build, and the build could never finish.

use super::map::{APPROACH_BIN_M, HEIGHT_BIN_M, ReachSlice, model_hash};
use crate::job::Task;
use crate::robot::RobotModel;
use moka::sync::Cache;
use std::cell::Cell;
use std::collections::{HashMap, HashSet};
use std::sync::{Arc, Condvar, LazyLock, Mutex, MutexGuard, PoisonError};
use std::time::Duration;

/// Key of a slice: the model's hash and the height and approach-distance bins.
pub(crate) type SliceKey = (u64, i64, i64);

/// Most slices kept in the process.
const SLICE_CAPACITY: u64 = 4096;

/// Longest a waiting caller sleeps before it looks again for pending work of its pool.
const WAIT_POLL: Duration = Duration::from_millis(1);

static SLICES: LazyLock<Cache<SliceKey, Arc<ReachSlice>>> =
    LazyLock::new(|| Cache::new(SLICE_CAPACITY));

/// The slices being built, and the signal that one of them is done.
static BUILDING: LazyLock<(Mutex<HashSet<SliceKey>>, Condvar)> = LazyLock::new(Default::default);

/// The build pools, by number of threads.
static BUILD_POOLS: LazyLock<Mutex<HashMap<usize, Option<Arc<rayon::ThreadPool>>>>> =
    LazyLock::new(Default::default);

thread_local! {
    /// Whether this thread belongs to a build pool.
    static IN_BUILD_POOL: Cell<bool> = const { Cell::new(false) };
}

fn building() -> MutexGuard<'static, HashSet<SliceKey>> {
    BUILDING.0.lock().unwrap_or_else(PoisonError::into_inner)
}

/// Holds `key` as being built until dropped, also when the build panics, and then wakes
/// the callers waiting for it.
struct Claim(SliceKey);

impl Drop for Claim {
    fn drop(&mut self) {
        building().remove(&self.0);
        BUILDING.1.notify_all();
    }
}

/// The pool that builds slices for callers on a pool of `threads` threads; `None` when no
/// such pool can be started.
fn build_pool(threads: usize) -> Option<Arc<rayon::ThreadPool>> {
    let mut pools = BUILD_POOLS.lock().unwrap_or_else(PoisonError::into_inner);
    pools
        .entry(threads)
        .or_insert_with(|| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .thread_name(|i| format!("mmplan-reach-{i}"))
                .start_handler(|_| IN_BUILD_POOL.with(|b| b.set(true)))
                .build()
                .ok()
                .map(Arc::new)
        })
        .clone()
}

fn build_and_store(key: SliceKey, build: impl FnOnce() -> ReachSlice) -> Arc<ReachSlice> {
    let slice = Arc::new(build());
    SLICES.insert(key, slice.clone());
    slice
}

/// The slice for `key`, from the store or else built by `build` and stored (see the module
/// documentation for who builds and who waits). `build` must not wait for other threads.
pub(crate) fn cached_slice(
    key: SliceKey,
    build: impl FnOnce() -> ReachSlice + Send,
) -> Arc<ReachSlice> {
    if let Some(slice) = SLICES.get(&key) {
        return slice;
    }
    if IN_BUILD_POOL.with(Cell::get) {
        return build_and_store(key, build);
    }
    let Some(pool) = build_pool(rayon::current_num_threads()) else {
        // Without a pool of its own a build must not make anyone wait for it.
        return build_and_store(key, build);
    };
    loop {
        {
            let mut building = building();
            // A build stores its slice before it gives up its claim: look again under the lock.
            if let Some(slice) = SLICES.get(&key) {
                return slice;
            }
            if building.insert(key) {
                drop(building);
                // Given up when the build ends, or when it never starts.
                let claim = Claim(key);
                return pool.install(move || {
                    let _claim = claim;
                    build_and_store(key, build)
                });
            }
        }
        if let Some(rayon::Yield::Executed) = rayon::yield_now() {
            continue;
        }
        let building = building();
        if building.contains(&key) {
            drop(
                BUILDING
                    .1
                    .wait_timeout(building, WAIT_POLL)
                    .unwrap_or_else(PoisonError::into_inner),
            );
        }
    }
}

/// The slices of `model`'s map for the height bins on either side of `task`'s height (one
/// when it lies on a bin) and its approach-distance bin, built on first use.
pub fn reach_slices(model: &RobotModel, task: &Task) -> Vec<Arc<ReachSlice>> {
    let z = task.position_m().z / HEIGHT_BIN_M;
    let a_bin = (task.approach_distance_m() / APPROACH_BIN_M)
        .round()
        .max(1.0) as i64;
    let hash = model_hash(model);
    let nearest = z.round();
    let (lo, hi) = if (z - nearest).abs() < 1e-9 {
        (nearest as i64, nearest as i64)
    } else {
        (z.floor() as i64, z.ceil() as i64)
    };
    let bins = if lo == hi { vec![lo] } else { vec![lo, hi] };
    bins.into_iter()
        .map(|z_bin| {
            cached_slice((hash, z_bin, a_bin), || {
                ReachSlice::build(
                    model,
                    z_bin as f64 * HEIGHT_BIN_M,
                    a_bin as f64 * APPROACH_BIN_M,
                )
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rayon::prelude::*;
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::time::Instant;

    fn small_slice() -> ReachSlice {
        ReachSlice {
            height_m: 0.0,
            approach_m: 0.0,
            cells: Vec::new(),
            examined: 0,
            build_time_s: 0.0,
        }
    }

    fn spin(duration: Duration) {
        let start = Instant::now();
        while start.elapsed() < duration {}
    }

    /// A build that, like a real one, splits into parallel pieces.
    fn slice_built_in_parallel() -> ReachSlice {
        (0..36)
            .into_par_iter()
            .for_each(|_| spin(Duration::from_micros(100)));
        small_slice()
    }

    /// Runs `work` on a thread of its own and fails when it has not finished in `limit`.
    fn finishes_within(limit: Duration, work: impl FnOnce() + Send + 'static) {
        let (done_tx, done_rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            work();
            let _ = done_tx.send(());
        });
        assert!(
            done_rx.recv_timeout(limit).is_ok(),
            "not finished within {limit:?}: the callers deadlocked"
        );
    }

    #[test]
    fn callers_asking_for_a_slice_being_built_wait_for_that_build() {
        // A key no other test uses.
        let key = (u64::MAX, -1000, -1000);
        let builds = AtomicUsize::new(0);
        let slices: Vec<Arc<ReachSlice>> = std::thread::scope(|s| {
            let handles: Vec<_> = (0..4)
                .map(|_| {
                    s.spawn(|| {
                        cached_slice(key, || {
                            builds.fetch_add(1, Ordering::SeqCst);
                            std::thread::sleep(Duration::from_millis(50));
                            small_slice()
                        })
                    })
                })
                .collect();
            handles.into_iter().map(|h| h.join().unwrap()).collect()
        });
        assert_eq!(builds.load(Ordering::SeqCst), 1);
        assert!(slices.iter().all(|s| Arc::ptr_eq(s, &slices[0])));
    }

    #[test]
    fn plans_on_a_busy_pool_asking_for_slices_built_in_parallel_all_finish() {
        // Plans arriving from many threads onto a pool of two and one of three threads,
        // each asking for the same slice from parallel jobs while it is built: a worker that
        // runs a piece of the build must never end up waiting for that build.
        finishes_within(Duration::from_secs(60), || {
            for threads in [2, 3] {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .unwrap();
                for round in 0..100 {
                    let key = (u64::MAX, -3000 - threads as i64, round);
                    std::thread::scope(|s| {
                        for _ in 0..6 {
                            s.spawn(|| {
                                pool.install(|| {
                                    rayon::join(
                                        || {
                                            spin(Duration::from_micros(50));
                                            cached_slice(key, slice_built_in_parallel)
                                        },
                                        || {
                                            (0..8).into_par_iter().for_each(|_| {
                                                spin(Duration::from_micros(30));
                                                cached_slice(key, slice_built_in_parallel);
                                            })
                                        },
                                    )
                                });
                            });
                        }
                    });
                }
            }
        });
    }

    #[test]
    fn a_build_that_asks_for_another_slice_builds_it_itself() {
        let (outer, inner) = ((u64::MAX, -2000, 1), (u64::MAX, -2000, 2));
        let built_inside = Arc::new(AtomicUsize::new(0));
        let counter = built_inside.clone();
        finishes_within(Duration::from_secs(60), move || {
            cached_slice(outer, move || {
                cached_slice(inner, || {
                    counter.fetch_add(1, Ordering::SeqCst);
                    small_slice()
                });
                small_slice()
            });
        });
        assert_eq!(built_inside.load(Ordering::SeqCst), 1);
        assert!(SLICES.get(&inner).is_some());
    }

    #[test]
    fn a_build_that_panics_gives_up_its_claim_and_the_next_caller_builds_the_slice() {
        let key = (u64::MAX, -4000, 0);
        let failed = std::panic::catch_unwind(|| {
            cached_slice(key, || panic!("the build fails"));
        });
        assert!(failed.is_err());
        assert!(!building().contains(&key));
        let built = AtomicUsize::new(0);
        cached_slice(key, || {
            built.fetch_add(1, Ordering::SeqCst);
            small_slice()
        });
        assert_eq!(built.load(Ordering::SeqCst), 1);
    }
}
