//! A crew of rayon workers that stays with one optimization run and evaluates its
//! generations, for runs whose generations are short (stage 1: a dozen children of about
//! 60 µs each). Rayon hands every generation out afresh: a worker that found nothing to do
//! for a few dozen µs parks, and waking it and the waiting caller costs about as much as a
//! child. Crew members instead wait for the next generation spinning, and the caller for
//! the round's last index, each for at most [`SPIN_LIMIT`], and park only after that.
//! Spinning threads yield their core every few dozen spins, so that on a host with more
//! runnable threads than cores — several jobs, each with its own pool — a waiting crew
//! hands its core to the work of another thread instead of holding it.
//!
//! [`Crew::with`] spawns one member per other worker of the current pool into a rayon scope;
//! a worker that is busy elsewhere joins when it is free, and the caller evaluates whatever
//! the members have not claimed, so a generation never waits for a member to arrive. Each
//! [`Crew::for_each`] hands out its indices one at a time and returns when every index has
//! been processed; which thread processes which index is left to the schedule, so the work
//! must write its results by index (as the engine's children do).

use std::any::Any;
use std::cell::Cell;
use std::panic::{AssertUnwindSafe, catch_unwind, resume_unwind};
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{Condvar, Mutex, MutexGuard, PoisonError};
use std::time::{Duration, Instant};

/// How long a member waits for the next generation, and the caller for the round's last
/// index, spinning before it parks.
pub(crate) const SPIN_LIMIT: Duration = Duration::from_millis(1);

thread_local! {
    /// Whether this thread leads or serves a crew. Such a thread waiting inside rayon may run
    /// a member job of a crew (its own, not yet started, or another); joining it there would
    /// block the round or the body it is called from, so it declines.
    static ON_DUTY: Cell<bool> = const { Cell::new(false) };
}

/// Sets [`ON_DUTY`] for the current thread while alive and restores it afterwards.
struct Duty(bool);

impl Duty {
    fn take() -> Self {
        Duty(ON_DUTY.with(|d| d.replace(true)))
    }
}

impl Drop for Duty {
    fn drop(&mut self) {
        ON_DUTY.with(|d| d.set(self.0));
    }
}

/// The work of one [`Crew::for_each`], borrowed for the duration of that call.
type Work = &'static (dyn Fn(usize) + Sync);

/// What the members read under the lock.
struct Shift {
    /// Incremented for every `for_each` and for the dismissal.
    epoch: u64,
    work: Option<Work>,
    next: usize,
    len: usize,
    /// A `for_each` is running (a second one at the same time is refused).
    busy: bool,
    /// The caller waits, parked, for the round's last index.
    caller_parked: bool,
    dismissed: bool,
    sleepers: usize,
    panic: Option<Box<dyn Any + Send>>,
}

/// See the module documentation.
pub(crate) struct Crew {
    shift: Mutex<Shift>,
    wake: Condvar,
    /// `Shift::epoch`, readable without the lock while spinning.
    epoch: AtomicU64,
    /// Indices of the current `for_each` not yet processed.
    pending: AtomicUsize,
    members: usize,
    /// Where the caller parks until the round's last index has been processed.
    done: Condvar,
}

impl Crew {
    fn new(members: usize) -> Self {
        Self {
            shift: Mutex::new(Shift {
                epoch: 0,
                work: None,
                next: 0,
                len: 0,
                busy: false,
                caller_parked: false,
                dismissed: false,
                sleepers: 0,
                panic: None,
            }),
            wake: Condvar::new(),
            epoch: AtomicU64::new(0),
            pending: AtomicUsize::new(0),
            members,
            done: Condvar::new(),
        }
    }

    /// Run `body` with a crew of the current pool's other workers. With one thread the crew
    /// has no members and [`Crew::for_each`] runs on the caller. A worker that leads or
    /// serves a crew already does not join (see [`ON_DUTY`]); the caller then does more.
    pub fn with<R>(body: impl FnOnce(&Crew) -> R) -> R {
        let members = rayon::current_num_threads().saturating_sub(1);
        let crew = Crew::new(members);
        let _duty = Duty::take();
        if members == 0 {
            return body(&crew);
        }
        rayon::in_place_scope(|scope| {
            for _ in 0..members {
                scope.spawn(|_| crew.serve());
            }
            // The members leave when the body returns or unwinds, so the scope can end.
            let _dismiss = Dismiss(&crew);
            body(&crew)
        })
    }

    /// Call `work(k)` for every `k` in `0..len`, each exactly once, on the caller and the
    /// members; returns when all calls have returned. A panic in any call is resumed here
    /// after all calls have finished (without members: at once). One `for_each` at a time:
    /// a second call while one runs (from `work`, or from another thread) panics.
    pub fn for_each(&self, len: usize, work: &(dyn Fn(usize) + Sync)) {
        if self.members == 0 || len <= 1 {
            (0..len).for_each(work);
            return;
        }
        {
            let mut shift = self.lock();
            let busy = std::mem::replace(&mut shift.busy, true);
            drop(shift);
            assert!(!busy, "Crew::for_each called while another for_each runs");
        }
        // SAFETY: only the lifetime is extended. The reference is stored in `Shift::work`,
        // where members read it under the lock together with a claimed index, and each call
        // they make through it is counted in `pending` until it has returned. This function
        // clears `Shift::work` and returns only after `pending` has reached 0, i.e. after
        // every call through the reference has returned and no further one can be claimed,
        // so the reference is never used after the borrow ends — also when a call panics,
        // since every call runs under `catch_unwind`.
        let work: Work = unsafe { std::mem::transmute::<&(dyn Fn(usize) + Sync), Work>(work) };
        {
            let mut shift = self.lock();
            self.pending.store(len, Ordering::SeqCst);
            shift.work = Some(work);
            shift.next = 0;
            shift.len = len;
            shift.epoch += 1;
            self.epoch.store(shift.epoch, Ordering::SeqCst);
            if shift.sleepers > 0 {
                self.wake.notify_all();
            }
        }
        self.work_off();
        self.wait_for_round();
        let panic = {
            let mut shift = self.lock();
            shift.work = None;
            shift.busy = false;
            shift.panic.take()
        };
        if let Some(payload) = panic {
            resume_unwind(payload);
        }
    }

    /// The caller, out of indices, waits for the members' last calls of the round: spinning
    /// (yielding its core every few dozen spins) for at most [`SPIN_LIMIT`], then parked
    /// until the member that finishes the last call wakes it.
    fn wait_for_round(&self) {
        let started = Instant::now();
        let mut spins = 0u32;
        while self.pending.load(Ordering::Acquire) > 0 {
            std::hint::spin_loop();
            spins = spins.wrapping_add(1);
            if spins.is_multiple_of(64) {
                if started.elapsed() >= SPIN_LIMIT {
                    let mut shift = self.lock();
                    shift.caller_parked = true;
                    // A member counts out its call and then takes the lock to look for a
                    // parked caller: checked under the lock, no wake-up is missed.
                    while self.pending.load(Ordering::Acquire) > 0 {
                        shift = self
                            .done
                            .wait(shift)
                            .unwrap_or_else(PoisonError::into_inner);
                    }
                    shift.caller_parked = false;
                    return;
                }
                std::thread::yield_now();
            }
        }
    }

    /// Claim and process indices of the current `for_each` until none is left.
    fn work_off(&self) {
        while let Some((k, work)) = self.claim() {
            self.run_caught(&|| work(k));
            if self.pending.fetch_sub(1, Ordering::AcqRel) == 1 {
                let shift = self.lock();
                if shift.caller_parked {
                    self.done.notify_all();
                }
            }
        }
    }

    /// The next index of the current `for_each` and its work, if one is left.
    fn claim(&self) -> Option<(usize, Work)> {
        let mut shift = self.lock();
        match shift.work {
            Some(work) if shift.next < shift.len => {
                shift.next += 1;
                Some((shift.next - 1, work))
            }
            _ => None,
        }
    }

    /// Run one call and keep its panic for the caller of the `for_each`.
    fn run_caught(&self, call: &dyn Fn()) {
        if let Err(payload) = catch_unwind(AssertUnwindSafe(call)) {
            let mut shift = self.lock();
            if shift.panic.is_none() {
                shift.panic = Some(payload);
            } else {
                // Only the first payload is resumed; dropping a later one could panic
                // again, outside any `catch_unwind`.
                drop(shift);
                std::mem::forget(payload);
            }
        }
    }

    /// A member's loop: process each `for_each`, wait for the next, leave when dismissed.
    fn serve(&self) {
        if ON_DUTY.with(Cell::get) {
            return;
        }
        let _duty = Duty::take();
        let mut seen = 0;
        loop {
            self.work_off();
            let started = Instant::now();
            let mut spins = 0u32;
            while self.epoch.load(Ordering::Acquire) == seen {
                std::hint::spin_loop();
                spins = spins.wrapping_add(1);
                if spins.is_multiple_of(64) {
                    if started.elapsed() >= SPIN_LIMIT {
                        break;
                    }
                    // A thread of another job (or program) waiting for this core gets it.
                    std::thread::yield_now();
                }
            }
            let mut shift = self.lock();
            if shift.epoch == seen {
                shift.sleepers += 1;
                shift = self
                    .wake
                    .wait_while(shift, |s| s.epoch == seen)
                    .unwrap_or_else(PoisonError::into_inner);
                shift.sleepers -= 1;
            }
            if shift.dismissed {
                return;
            }
            seen = shift.epoch;
        }
    }

    fn lock(&self) -> MutexGuard<'_, Shift> {
        self.shift.lock().unwrap_or_else(PoisonError::into_inner)
    }
}

/// Dismisses the crew's members when dropped.
struct Dismiss<'a>(&'a Crew);

impl Drop for Dismiss<'_> {
    fn drop(&mut self) {
        let mut shift = self.0.lock();
        shift.dismissed = true;
        shift.epoch += 1;
        self.0.epoch.store(shift.epoch, Ordering::SeqCst);
        self.0.wake.notify_all();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::AtomicU32;

    fn pool(threads: usize) -> rayon::ThreadPool {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
    }

    #[test]
    fn every_index_is_processed_exactly_once_in_every_round() {
        for threads in [1, 2, 3] {
            pool(threads).install(|| {
                let counts: Vec<AtomicU32> = (0..37).map(|_| AtomicU32::new(0)).collect();
                Crew::with(|crew| {
                    for round in 0..200 {
                        let len = round % 37 + 1;
                        crew.for_each(len, &|k| {
                            counts[k].fetch_add(1, Ordering::Relaxed);
                        });
                    }
                });
                let mut expected = [0u32; 37];
                for round in 0..200 {
                    expected[..round % 37 + 1].iter_mut().for_each(|e| *e += 1);
                }
                let got: Vec<u32> = counts.iter().map(|c| c.load(Ordering::Relaxed)).collect();
                assert_eq!(got, expected, "{threads} threads");
            });
        }
    }

    #[test]
    fn the_members_take_part_when_the_pool_has_free_workers() {
        pool(2).install(|| {
            let threads = Mutex::new(std::collections::BTreeSet::new());
            let started = Instant::now();
            Crew::with(|crew| {
                // Until the member has taken part (it joins once its worker runs), or 10 s.
                while threads.lock().unwrap().len() < 2 && started.elapsed().as_secs() < 10 {
                    crew.for_each(8, &|_| {
                        threads
                            .lock()
                            .unwrap()
                            .insert(rayon::current_thread_index());
                        std::thread::sleep(Duration::from_micros(50));
                    });
                }
            });
            assert_eq!(threads.into_inner().unwrap().len(), 2);
        });
    }

    /// One round of `len` calls of `work` on a two-thread crew that is expected to panic:
    /// the panic's message and how many calls returned.
    fn failing_round(len: usize, work: impl Fn(&Crew, usize) + Sync) -> (String, u32) {
        pool(2).install(|| {
            let finished = AtomicU32::new(0);
            let result = catch_unwind(AssertUnwindSafe(|| {
                Crew::with(|crew| {
                    crew.for_each(len, &|k| {
                        work(crew, k);
                        finished.fetch_add(1, Ordering::SeqCst);
                    });
                })
            }));
            let payload = result.expect_err("the round panics");
            let message = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_default();
            (message, finished.load(Ordering::SeqCst))
        })
    }

    #[test]
    fn a_for_each_from_inside_the_work_is_refused_and_the_round_still_completes() {
        let (message, finished) = failing_round(6, |crew, k| {
            if k == 2 {
                crew.for_each(3, &|_| {});
            }
        });
        assert!(message.contains("another for_each runs"), "{message}");
        assert_eq!(finished, 5);
    }

    #[test]
    fn a_crew_inside_a_crew_runs_its_rounds_without_waiting_for_busy_members() {
        pool(3).install(|| {
            let sum = AtomicU32::new(0);
            Crew::with(|outer| {
                outer.for_each(4, &|_| {
                    Crew::with(|inner| {
                        inner.for_each(5, &|k| {
                            sum.fetch_add(k as u32, Ordering::SeqCst);
                        });
                    });
                });
            });
            assert_eq!(sum.load(Ordering::SeqCst), 4 * 10);
        });
    }

    #[test]
    fn a_panic_in_the_work_reaches_the_caller_after_every_call_returned() {
        let (message, finished) = failing_round(16, |_, k| {
            std::thread::sleep(Duration::from_micros(200));
            assert_ne!(k, 3, "child 3 fails");
        });
        assert!(message.contains("child 3 fails"), "{message}");
        assert_eq!(finished, 15);
    }

    #[test]
    fn members_that_parked_between_rounds_wake_for_the_next() {
        pool(2).install(|| {
            let sum = AtomicU32::new(0);
            Crew::with(|crew| {
                for _ in 0..3 {
                    crew.for_each(4, &|k| {
                        sum.fetch_add(k as u32, Ordering::SeqCst);
                    });
                    std::thread::sleep(SPIN_LIMIT * 3);
                }
            });
            assert_eq!(sum.load(Ordering::SeqCst), 18);
        });
    }

    /// CPU time of the calling thread [s].
    fn thread_cpu_s() -> f64 {
        let mut t = libc::timespec {
            tv_sec: 0,
            tv_nsec: 0,
        };
        // SAFETY: `t` is a valid timespec for the call to fill.
        unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut t) };
        t.tv_sec as f64 + t.tv_nsec as f64 * 1e-9
    }

    #[test]
    fn the_caller_parks_while_a_member_finishes_a_long_call() {
        pool(2).install(|| {
            let caller = std::thread::current().id();
            let started = Instant::now();
            let mut measured = None;
            Crew::with(|crew| {
                // Until the member has taken the long call (it joins once its worker runs),
                // or 10 s.
                while measured.is_none() && started.elapsed().as_secs() < 10 {
                    let on_member = AtomicU32::new(0);
                    let (cpu0, wall0) = (thread_cpu_s(), Instant::now());
                    crew.for_each(2, &|_| {
                        if std::thread::current().id() != caller {
                            std::thread::sleep(SPIN_LIMIT * 50);
                            on_member.store(1, Ordering::SeqCst);
                        }
                    });
                    let (cpu, wall) = (thread_cpu_s() - cpu0, wall0.elapsed());
                    if on_member.load(Ordering::SeqCst) == 1 {
                        measured = Some((cpu, wall));
                    }
                }
            });
            let (cpu_s, wall) = measured.expect("the member takes a call within 10 s");
            assert!(
                wall >= SPIN_LIMIT * 50,
                "the round ended before its last call"
            );
            // Spinning would cost the whole wait; parked, the caller uses about SPIN_LIMIT.
            assert!(
                cpu_s < (SPIN_LIMIT * 20).as_secs_f64(),
                "caller used {cpu_s} s of CPU"
            );
        });
    }
}
