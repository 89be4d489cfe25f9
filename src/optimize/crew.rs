//! A crew of rayon workers that stays with one optimization run and evaluates its
//! generations, for runs whose generations are short (stage 1: a dozen children of about
//! 60 µs each). Rayon hands every generation out afresh: a worker that found nothing to do
//! for a few dozen µs parks, and waking it and the waiting caller costs about as much as a
//! child. Crew members instead wait for the next generation spinning, for at most
//! [`SPIN_LIMIT`], and park only after that. Spinning threads yield their core every few
//! dozen spins (and the caller waiting for the last child after a few hundred), so that on
//! a host with more runnable threads than cores — several jobs, each with its own pool —
//! a waiting crew hands its core to the work of another thread instead of holding it
//! (thesis cases 6, 4, 5 and 3 at once on two cores: 15–16 s instead of 20–22 s).
//!
//! [`Crew::with`] spawns one member per other worker of the current pool into a rayon scope;
//! a worker that is busy elsewhere joins when it is free, and the caller evaluates whatever
//! the members have not claimed, so a generation never waits for a member to arrive. Each
//! [`Crew::for_each`] hands out its indices one at a time and returns when every index has
//! been processed; which thread processes which index is left to the schedule, so the work
//! must write its results by index (as the engine's children do).
//!
//! A thread that finds no index left while another is still being processed would idle until
//! the round ends (the caller) or the next one begins (a member). [`Crew::for_each_guessing`]
//! lets the first such thread call a `guess` once per round, before the round ends (so the
//! guess may read the round's finished results), and [`Crew::with`] can give the crew idle
//! work of the run's own (stage 1: evaluating the guesses at the next generation's
//! children). A member does idle work until the next round begins, the caller only while the
//! round's last index is being processed: a round ends at most one piece of idle work late.

use std::any::Any;
use std::cell::Cell;
use std::panic::{AssertUnwindSafe, catch_unwind, resume_unwind};
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{Condvar, Mutex, MutexGuard, PoisonError};
use std::time::{Duration, Instant};

/// How long a member waits for the next generation spinning before it parks.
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
/// The guess of one [`Crew::for_each_guessing`], borrowed for the duration of that call.
type Work0 = &'static (dyn Fn() + Sync);
/// Work a member does while it waits for the next round: returns whether it did any.
pub(crate) type Idle<'a> = &'a (dyn Fn() -> bool + Sync);

/// What the members read under the lock.
struct Shift {
    /// Incremented for every `for_each` and for the dismissal.
    epoch: u64,
    work: Option<Work>,
    next: usize,
    len: usize,
    /// A `for_each` is running (a second one at the same time is refused).
    busy: bool,
    /// The current round's guess, until a member has taken it.
    guess: Option<Work0>,
    dismissed: bool,
    sleepers: usize,
    panic: Option<Box<dyn Any + Send>>,
}

/// See the module documentation.
pub(crate) struct Crew<'i> {
    shift: Mutex<Shift>,
    wake: Condvar,
    /// `Shift::epoch`, readable without the lock while spinning.
    epoch: AtomicU64,
    /// Indices of the current `for_each` not yet processed.
    pending: AtomicUsize,
    members: usize,
    idle: Option<Idle<'i>>,
}

impl<'i> Crew<'i> {
    fn new(members: usize, idle: Option<Idle<'i>>) -> Self {
        Self {
            shift: Mutex::new(Shift {
                epoch: 0,
                work: None,
                next: 0,
                len: 0,
                busy: false,
                guess: None,
                dismissed: false,
                sleepers: 0,
                panic: None,
            }),
            wake: Condvar::new(),
            epoch: AtomicU64::new(0),
            pending: AtomicUsize::new(0),
            members,
            idle,
        }
    }

    /// Run `body` with a crew of the current pool's other workers. With one thread the crew
    /// has no members and [`Crew::for_each`] runs on the caller. A worker that leads or
    /// serves a crew already does not join (see [`ON_DUTY`]); the caller then does more.
    ///
    /// With `idle`, a member that waits for the next round calls it until it returns false
    /// or the next round begins. `idle` runs outside any round, so it must not borrow a
    /// round's data; a panic in it ends that member (the caller then does its share) and is
    /// resumed when the body has returned.
    pub fn with<R>(idle: Option<Idle<'i>>, body: impl FnOnce(&Crew<'i>) -> R) -> R {
        let members = rayon::current_num_threads().saturating_sub(1);
        let crew = Crew::new(members, idle);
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
        self.for_each_guessing(len, work, None);
    }

    /// [`Crew::for_each`]; besides, the first thread that finds no index left to claim while
    /// one is still being processed calls `guess` (at most once per round), and the round
    /// ends only after it has returned. A panic in `guess` or in the idle work is resumed
    /// like one in `work`.
    pub fn for_each_guessing(
        &self,
        len: usize,
        work: &(dyn Fn(usize) + Sync),
        guess: Option<&(dyn Fn() + Sync)>,
    ) {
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
        // SAFETY: as for `work`: a member takes the guess under the lock only while `pending`
        // is above 0, counts its call in `pending` before it releases the lock, and this
        // function clears `Shift::guess` after `pending` has reached 0.
        let guess: Option<Work0> =
            guess.map(|g| unsafe { std::mem::transmute::<&(dyn Fn() + Sync), Work0>(g) });
        {
            let mut shift = self.lock();
            self.pending.store(len, Ordering::SeqCst);
            shift.work = Some(work);
            shift.guess = guess;
            shift.next = 0;
            shift.len = len;
            shift.epoch += 1;
            self.epoch.store(shift.epoch, Ordering::SeqCst);
            if shift.sleepers > 0 {
                self.wake.notify_all();
            }
        }
        self.work_off(false);
        // Out of indices while a member still works, the caller takes the guess if no member
        // has, and does idle work while the round runs.
        if self.pending.load(Ordering::Acquire) > 0 {
            if let Some(guess) = self.take_guess(false) {
                self.run_caught(&|| guess());
            }
            if let Some(idle) = self.idle {
                let more = Cell::new(true);
                while more.replace(false) && self.pending.load(Ordering::Acquire) > 0 {
                    self.run_caught(&|| more.set(idle()));
                }
            }
        }
        let mut spins = 0u32;
        while self.pending.load(Ordering::Acquire) > 0 {
            spins = spins.saturating_add(1);
            if spins < 1 << 8 {
                std::hint::spin_loop();
            } else {
                std::thread::yield_now();
            }
        }
        let panic = {
            let mut shift = self.lock();
            shift.work = None;
            shift.guess = None;
            shift.busy = false;
            shift.panic.take()
        };
        if let Some(payload) = panic {
            resume_unwind(payload);
        }
    }

    /// Claim and process indices of the current `for_each` until none is left. A member
    /// that finds none left takes the round's guess if no one has and the round is still
    /// running: while another index is being processed, or before it counts out its own
    /// last one (so the guess sees every result but those still being computed).
    fn work_off(&self, member: bool) {
        let mut next = self.claim();
        if next.is_none() {
            if member && let Some(guess) = self.take_guess(true) {
                self.run_caught(&|| guess());
                self.pending.fetch_sub(1, Ordering::Release);
            }
            return;
        }
        while let Some((k, work)) = next {
            self.run_caught(&|| work(k));
            next = self.claim();
            if next.is_none()
                && member
                && let Some(guess) = self.take_guess(false)
            {
                self.run_caught(&|| guess());
            }
            self.pending.fetch_sub(1, Ordering::Release);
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

    /// The round's guess if no one has taken it. With `count_in`, only while the round is
    /// still running (`pending` above 0; at 0 the caller may be ending it), the call then
    /// counted in `pending`; without, the round cannot end meanwhile (the caller of
    /// `for_each`, or a member holding a call counted in `pending`).
    fn take_guess(&self, count_in: bool) -> Option<Work0> {
        let mut shift = self.lock();
        shift.guess?;
        let running = !count_in
            || self
                .pending
                .fetch_update(Ordering::AcqRel, Ordering::Acquire, |p| {
                    (p > 0).then_some(p + 1)
                })
                .is_ok();
        if running { shift.guess.take() } else { None }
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
            self.work_off(true);
            if let Some(idle) = self.idle {
                while self.epoch.load(Ordering::Acquire) == seen && idle() {}
            }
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
struct Dismiss<'a, 'i>(&'a Crew<'i>);

impl Drop for Dismiss<'_, '_> {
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
                Crew::with(None, |crew| {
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
            Crew::with(None, |crew| {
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
                Crew::with(None, |crew| {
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
            Crew::with(None, |outer| {
                outer.for_each(4, &|_| {
                    Crew::with(None, |inner| {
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
    fn a_member_guesses_at_most_once_a_round_and_the_round_ends_after_its_guess() {
        pool(2).install(|| {
            let (guesses, rounds_guessed) = (AtomicU32::new(0), AtomicU32::new(0));
            let open = std::sync::atomic::AtomicBool::new(false);
            let closed_seen = AtomicU32::new(0);
            let started = Instant::now();
            Crew::with(None, |crew| {
                let mut round = 0;
                // Until a member has guessed in 20 rounds (it joins once its worker runs), or 10 s.
                while rounds_guessed.load(Ordering::SeqCst) < 20 && started.elapsed().as_secs() < 10
                {
                    round += 1;
                    let before = guesses.load(Ordering::SeqCst);
                    open.store(true, Ordering::SeqCst);
                    crew.for_each_guessing(
                        5,
                        &|k| std::thread::sleep(Duration::from_micros(50 + 40 * k as u64)),
                        Some(&|| {
                            std::thread::sleep(Duration::from_micros(300));
                            if !open.load(Ordering::SeqCst) {
                                closed_seen.fetch_add(1, Ordering::SeqCst);
                            }
                            guesses.fetch_add(1, Ordering::SeqCst);
                        }),
                    );
                    open.store(false, Ordering::SeqCst);
                    let during = guesses.load(Ordering::SeqCst) - before;
                    assert!(during <= 1, "round {round}: {during} guesses");
                    rounds_guessed.fetch_add(during, Ordering::SeqCst);
                }
            });
            assert_eq!(rounds_guessed.load(Ordering::SeqCst), 20);
            assert_eq!(closed_seen.load(Ordering::SeqCst), 0);
        });
    }

    #[test]
    fn a_panic_in_the_guess_reaches_the_caller() {
        pool(2).install(|| {
            let started = Instant::now();
            let result = catch_unwind(AssertUnwindSafe(|| {
                Crew::with(None, |crew| {
                    while started.elapsed().as_secs() < 10 {
                        crew.for_each_guessing(
                            4,
                            &|_| std::thread::sleep(Duration::from_micros(100)),
                            Some(&|| panic!("the guess fails")),
                        );
                    }
                })
            }));
            let payload = result.expect_err("a member guesses within 10 s");
            assert_eq!(payload.downcast_ref::<&str>(), Some(&"the guess fails"));
        });
    }

    #[test]
    fn idle_work_runs_on_members_between_rounds_and_on_the_caller_only_within_one() {
        pool(2).install(|| {
            let left = AtomicU32::new(0);
            let open = std::sync::atomic::AtomicBool::new(false);
            // (on the caller, within a round) per piece of idle work.
            let done = Mutex::new(Vec::new());
            let caller = rayon::current_thread_index();
            let idle = || {
                let took =
                    left.fetch_update(Ordering::SeqCst, Ordering::SeqCst, |n| n.checked_sub(1));
                if took.is_err() {
                    return false;
                }
                let on_caller = rayon::current_thread_index() == caller;
                done.lock()
                    .unwrap()
                    .push((on_caller, open.load(Ordering::SeqCst)));
                std::thread::sleep(Duration::from_micros(30));
                true
            };
            let started = Instant::now();
            Crew::with(Some(&idle), |crew| {
                left.store(40, Ordering::SeqCst);
                while left.load(Ordering::SeqCst) > 0 && started.elapsed().as_secs() < 10 {
                    open.store(true, Ordering::SeqCst);
                    crew.for_each(3, &|k| {
                        std::thread::sleep(Duration::from_micros(40 * k as u64))
                    });
                    open.store(false, Ordering::SeqCst);
                    std::thread::sleep(Duration::from_micros(100));
                }
            });
            let done = done.into_inner().unwrap();
            assert_eq!(done.len(), 40);
            assert!(done.iter().any(|&(on_caller, _)| !on_caller), "{done:?}");
            assert!(
                done.iter().all(|&(on_caller, open)| !on_caller || open),
                "{done:?}"
            );
        });
    }

    #[test]
    fn members_that_parked_between_rounds_wake_for_the_next() {
        pool(2).install(|| {
            let sum = AtomicU32::new(0);
            Crew::with(None, |crew| {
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
}
