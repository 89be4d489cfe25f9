//! The reachability maps of the robot models a planner serves ([`ReachMaps`]): each slice
//! ([`crate::planning::ReachSlice`]) is built once, on first use, and shared by every plan
//! given the same maps after. The engine that plans jobs owns one `ReachMaps` and passes it
//! to every plan ([`crate::planning::PlanControl::reach`]); a plan given none builds the
//! slices it needs into maps of its own, dropped when it ends.
//!
//! A slice is built on a pool of the maps' own (as many threads as the pool of the caller),
//! never on the pool of the plans. A caller that finds the slice being built by another
//! waits for it, taking on its own pool's pending work meanwhile, so that two plans needing
//! the same slice at once neither build it twice nor leave a worker idle. This is free of
//! deadlock because a build depends on nothing but the threads of the build pool: those run
//! only pieces of builds, and a build that asks for a slice builds it itself without
//! waiting. A wait therefore ends when that build ends, whatever the waiting thread ran
//! meanwhile — which a build on the plans' pool could not promise: a worker running a piece
//! of a build may take on, while it waits for the rest of its piece, a job that waits for
//! that same build, and the build could never finish. The build pools end with the maps.

use super::map::{APPROACH_BIN_M, HEIGHT_BIN_M, ReachSlice, model_hash};
use crate::job::Task;
use crate::robot::RobotModel;
use moka::sync::Cache;
use std::collections::{HashMap, HashSet};
use std::sync::{Arc, Condvar, Mutex, MutexGuard, PoisonError};
use std::time::Duration;

/// Key of a slice: the model's hash and the height and approach-distance bins.
pub(crate) type SliceKey = (u64, i64, i64);

/// Most slices kept by default.
pub const SLICES_KEPT: u64 = 4096;

/// Longest a waiting caller sleeps before it looks again for pending work of its pool.
const WAIT_POLL: Duration = Duration::from_millis(1);

/// See the module documentation.
pub struct ReachMaps {
    slices: Cache<SliceKey, Arc<ReachSlice>>,
    /// The slices being built, and the signal that one of them is done.
    building: Mutex<HashSet<SliceKey>>,
    built: Condvar,
    /// The build pools, by number of threads; `None` where none could be started.
    pools: Mutex<HashMap<usize, Option<Arc<rayon::ThreadPool>>>>,
}

impl std::fmt::Debug for ReachMaps {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ReachMaps")
            .field("slices", &self.slices.entry_count())
            .finish()
    }
}

impl Default for ReachMaps {
    fn default() -> Self {
        Self::new(SLICES_KEPT)
    }
}

/// Holds `key` as being built until dropped, also when the build panics, and then wakes
/// the callers waiting for it.
struct Claim<'a> {
    maps: &'a ReachMaps,
    key: SliceKey,
}

impl Drop for Claim<'_> {
    fn drop(&mut self) {
        self.maps.building().remove(&self.key);
        self.maps.built.notify_all();
    }
}

impl ReachMaps {
    /// Maps keeping at most `capacity` slices (the least used are dropped first).
    pub fn new(capacity: u64) -> Self {
        ReachMaps {
            slices: Cache::new(capacity),
            building: Mutex::default(),
            built: Condvar::new(),
            pools: Mutex::default(),
        }
    }

    /// The slices of `model`'s map for the height bins on either side of `task`'s height
    /// (one when it lies on a bin) and its approach-distance bin, built on first use.
    pub fn slices(&self, model: &RobotModel, task: &Task) -> Vec<Arc<ReachSlice>> {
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
                self.slice((hash, z_bin, a_bin), || {
                    ReachSlice::build(
                        model,
                        z_bin as f64 * HEIGHT_BIN_M,
                        a_bin as f64 * APPROACH_BIN_M,
                    )
                })
            })
            .collect()
    }

    /// Slices kept.
    pub fn slice_count(&self) -> u64 {
        self.slices.run_pending_tasks();
        self.slices.entry_count()
    }

    fn building(&self) -> MutexGuard<'_, HashSet<SliceKey>> {
        self.building.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// The pool that builds slices for callers on a pool of `threads` threads; `None` when
    /// no such pool can be started.
    fn build_pool(&self, threads: usize) -> Option<Arc<rayon::ThreadPool>> {
        let mut pools = self.pools.lock().unwrap_or_else(PoisonError::into_inner);
        pools
            .entry(threads)
            .or_insert_with(|| {
                rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .thread_name(|i| format!("mmplan-reach-{i}"))
                    .build()
                    .ok()
                    .map(Arc::new)
            })
            .clone()
    }

    fn build_and_store(
        &self,
        key: SliceKey,
        build: impl FnOnce() -> ReachSlice,
    ) -> Arc<ReachSlice> {
        let slice = Arc::new(build());
        self.slices.insert(key, slice.clone());
        slice
    }

    /// The slice for `key`, from the store or else built by `build` and stored (see the
    /// module documentation for who builds and who waits). `build` must not wait for other
    /// threads.
    pub(crate) fn slice(
        &self,
        key: SliceKey,
        build: impl FnOnce() -> ReachSlice + Send,
    ) -> Arc<ReachSlice> {
        if let Some(slice) = self.slices.get(&key) {
            return slice;
        }
        // A build pool's threads have as many siblings as the pool has threads.
        let Some(pool) = self.build_pool(rayon::current_num_threads()) else {
            // Without a pool of its own a build must not make anyone wait for it.
            return self.build_and_store(key, build);
        };
        if pool.current_thread_index().is_some() {
            return self.build_and_store(key, build);
        }
        loop {
            {
                let mut building = self.building();
                // A build stores its slice before it gives up its claim: look again under
                // the lock.
                if let Some(slice) = self.slices.get(&key) {
                    return slice;
                }
                if building.insert(key) {
                    drop(building);
                    // Given up when the build ends, or when it never starts.
                    let claim = Claim { maps: self, key };
                    return pool.install(move || {
                        let _claim = claim;
                        self.build_and_store(key, build)
                    });
                }
            }
            if let Some(rayon::Yield::Executed) = rayon::yield_now() {
                continue;
            }
            let building = self.building();
            if building.contains(&key) {
                drop(
                    self.built
                        .wait_timeout(building, WAIT_POLL)
                        .unwrap_or_else(PoisonError::into_inner),
                );
            }
        }
    }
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
        let maps = ReachMaps::default();
        let key = (u64::MAX, -1000, -1000);
        let builds = AtomicUsize::new(0);
        let slices: Vec<Arc<ReachSlice>> = std::thread::scope(|s| {
            let handles: Vec<_> = (0..4)
                .map(|_| {
                    s.spawn(|| {
                        maps.slice(key, || {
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
        let maps = ReachMaps::default();
        finishes_within(Duration::from_secs(60), move || {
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
                                            maps.slice(key, slice_built_in_parallel)
                                        },
                                        || {
                                            (0..8).into_par_iter().for_each(|_| {
                                                spin(Duration::from_micros(30));
                                                maps.slice(key, slice_built_in_parallel);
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
        let maps = Arc::new(ReachMaps::default());
        let shared = maps.clone();
        finishes_within(Duration::from_secs(60), move || {
            shared.slice(outer, || {
                shared.slice(inner, || {
                    counter.fetch_add(1, Ordering::SeqCst);
                    small_slice()
                });
                small_slice()
            });
        });
        assert_eq!(built_inside.load(Ordering::SeqCst), 1);
        assert!(maps.slices.get(&inner).is_some());
    }

    #[test]
    fn the_build_pools_end_with_the_maps() {
        let maps = ReachMaps::default();
        let pool = maps.build_pool(2).expect("a build pool");
        let key = (u64::MAX, -5000, 0);
        let slice = maps.slice(key, small_slice);
        assert_eq!(maps.slice_count(), 1);
        drop(maps);
        // The pool's last owner is now this test: the maps kept no other handle on it.
        assert_eq!(Arc::strong_count(&pool), 1);
        assert_eq!(Arc::strong_count(&slice), 1);
    }

    #[test]
    fn a_build_that_panics_gives_up_its_claim_and_the_next_caller_builds_the_slice() {
        let maps = ReachMaps::default();
        let key = (u64::MAX, -4000, 0);
        let failed = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            maps.slice(key, || panic!("the build fails"));
        }));
        assert!(failed.is_err());
        assert!(!maps.building().contains(&key));
        let built = AtomicUsize::new(0);
        maps.slice(key, || {
            built.fetch_add(1, Ordering::SeqCst);
            small_slice()
        });
        assert_eq!(built.load(Ordering::SeqCst), 1);
    }
}
