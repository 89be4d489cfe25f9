//! The process-wide store of reachability-map slices ([`super::ReachSlice`]): each slice is
//! built once, on first use, and shared by every job after.
//!
//! A slice's build runs on the rayon pool. A caller that finds the slice being built by
//! another waits for it, taking on the pool's pending work meanwhile (which includes the
//! pieces of that build), so that two plans needing the same slice at once neither build it
//! twice nor leave a worker idle. A thread that is itself inside a build never waits for
//! another one — it builds the slice it needs itself: waits then only ever point from a
//! thread outside any build to a build, and a build waits for no one, so no cycle of waits
//! can form (a worker waiting inside a build may run any pending job, one needing a slice
//! among them).

use super::reach_map::ReachSlice;
use moka::sync::Cache;
use std::cell::Cell;
use std::collections::HashSet;
use std::sync::{Arc, LazyLock, Mutex, PoisonError};
use std::time::Duration;

/// Key of a slice: the model's hash and the height and approach-distance bins.
pub(crate) type SliceKey = (u64, i64, i64);

/// Most slices kept in the process.
const SLICE_CAPACITY: u64 = 4096;

/// How long a caller outside the rayon pool sleeps between looks at a slice being built.
const OUTSIDE_POOL_POLL: Duration = Duration::from_millis(1);

static SLICES: LazyLock<Cache<SliceKey, Arc<ReachSlice>>> =
    LazyLock::new(|| Cache::new(SLICE_CAPACITY));

/// The slices being built.
static BUILDING: LazyLock<Mutex<HashSet<SliceKey>>> = LazyLock::new(Default::default);

thread_local! {
    /// Slice builds under way on this thread.
    static BUILDS_HERE: Cell<usize> = const { Cell::new(0) };
}

/// Marks a build under way on this thread (and, if `claimed`, `key` as being built) until
/// dropped, also when the build panics.
struct Build {
    key: SliceKey,
    claimed: bool,
}

impl Build {
    fn start(key: SliceKey, claimed: bool) -> Self {
        BUILDS_HERE.with(|n| n.set(n.get() + 1));
        Self { key, claimed }
    }
}

impl Drop for Build {
    fn drop(&mut self) {
        BUILDS_HERE.with(|n| n.set(n.get() - 1));
        if self.claimed {
            building().remove(&self.key);
        }
    }
}

fn building() -> std::sync::MutexGuard<'static, HashSet<SliceKey>> {
    BUILDING.lock().unwrap_or_else(PoisonError::into_inner)
}

/// The slice for `key`, from the store or else built by `build` and stored (see the module
/// documentation for who builds and who waits).
pub(crate) fn cached_slice(key: SliceKey, build: impl Fn() -> ReachSlice) -> Arc<ReachSlice> {
    loop {
        if let Some(slice) = SLICES.get(&key) {
            return slice;
        }
        let claimed = {
            let mut building = building();
            // A build stores its slice before it leaves `BUILDING`: look again under the lock.
            if let Some(slice) = SLICES.get(&key) {
                return slice;
            }
            building.insert(key)
        };
        if claimed || BUILDS_HERE.with(Cell::get) > 0 {
            let _build = Build::start(key, claimed);
            let slice = Arc::new(build());
            SLICES.insert(key, slice.clone());
            return slice;
        }
        match rayon::yield_now() {
            Some(rayon::Yield::Executed) => {}
            Some(rayon::Yield::Idle) => std::thread::yield_now(),
            None => std::thread::sleep(OUTSIDE_POOL_POLL),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};

    fn small_slice() -> ReachSlice {
        ReachSlice {
            height_m: 0.0,
            approach_m: 0.0,
            cells: Vec::new(),
            examined: 0,
            build_time_s: 0.0,
        }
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
    fn a_thread_inside_a_build_builds_a_slice_being_built_elsewhere_itself() {
        let (outer, inner) = ((u64::MAX, -2000, 1), (u64::MAX, -2000, 2));
        // Another thread claims `inner` and holds it until this thread's nested build of it
        // has finished: waiting for it there would never end.
        let (claimed_tx, claimed_rx) = std::sync::mpsc::channel();
        let (done_tx, done_rx) = std::sync::mpsc::channel::<()>();
        std::thread::scope(|s| {
            s.spawn(move || {
                cached_slice(inner, || {
                    claimed_tx.send(()).unwrap();
                    done_rx.recv().unwrap();
                    small_slice()
                })
            });
            claimed_rx.recv().unwrap();
            let built_inside = AtomicUsize::new(0);
            cached_slice(outer, || {
                cached_slice(inner, || {
                    built_inside.fetch_add(1, Ordering::SeqCst);
                    small_slice()
                });
                small_slice()
            });
            assert_eq!(built_inside.load(Ordering::SeqCst), 1);
            done_tx.send(()).unwrap();
        });
    }
}
