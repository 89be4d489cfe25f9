//! The clocks a time budget is measured on. A budget is a safety cap on what a run may cost,
//! never what ends it in normal operation (iteration caps and convergence rules do): a run
//! that stops at its budget is cut short, and says so.
//!
//! * [`WallClock`]: time since the clock started, whatever else the host runs.
//! * [`ThreadsCpuClock`]: the CPU time of a set of threads, the threads of one job's pool:
//!   what the job's own work costs, which neighbours on the host and other jobs of the
//!   process barely change (they delay the work, they do not add to it).

use serde::{Deserialize, Serialize};
use std::sync::{Mutex, MutexGuard, PoisonError};
use std::thread::ThreadId;
use std::time::{Duration, Instant};

/// What a time budget is measured on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub enum ClockKind {
    /// CPU time of the job's planning threads.
    Cpu,
    /// Wall-clock time since the job started.
    Wall,
}

/// A monotonic measure of the time a piece of work has used, readable from any thread.
pub trait WorkClock: Send + Sync {
    /// Time used since the clock started.
    fn elapsed(&self) -> Duration;
    fn kind(&self) -> ClockKind;
}

/// Wall-clock time since [`WallClock::start`].
#[derive(Debug, Clone, Copy)]
pub struct WallClock(Instant);

impl WallClock {
    pub fn start() -> Self {
        WallClock(Instant::now())
    }
}

impl WorkClock for WallClock {
    fn elapsed(&self) -> Duration {
        self.0.elapsed()
    }
    fn kind(&self) -> ClockKind {
        ClockKind::Wall
    }
}

/// A thread of a [`ThreadsCpuClock`]: its CPU clock and the reading when it joined.
struct Member {
    thread: ThreadId,
    clock: CpuClockId,
    joined: Duration,
}

#[derive(Default)]
struct Threads {
    live: Vec<Member>,
    /// CPU time of the threads that have left.
    left: Duration,
}

/// The CPU time the threads of a set have used since each joined it. A thread joins with
/// [`ThreadsCpuClock::join_current_thread`] (a pool's start handler) and leaves with
/// [`ThreadsCpuClock::leave_current_thread`] (its exit handler), its time then kept; a
/// reading sums the live threads' CPU clocks. On Linux each thread has a CPU clock the
/// other threads of the process can read; elsewhere each thread counts the wall time since
/// it joined.
#[derive(Default)]
pub struct ThreadsCpuClock {
    threads: Mutex<Threads>,
}

impl ThreadsCpuClock {
    pub fn new() -> Self {
        Self::default()
    }

    fn lock(&self) -> MutexGuard<'_, Threads> {
        self.threads.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// Count the calling thread's CPU time from now on, until it leaves.
    pub fn join_current_thread(&self) {
        let clock = CpuClockId::current();
        let joined = clock.read().unwrap_or_default();
        let thread = std::thread::current().id();
        self.lock().live.push(Member {
            thread,
            clock,
            joined,
        });
    }

    /// Stop counting the calling thread; the time it used stays counted. Must be called by
    /// a thread that joined, before it ends (its clock is not readable after).
    pub fn leave_current_thread(&self) {
        let thread = std::thread::current().id();
        let mut threads = self.lock();
        if let Some(i) = threads.live.iter().position(|m| m.thread == thread) {
            let member = threads.live.swap_remove(i);
            threads.left += member.used();
        }
    }

    /// Threads counted now.
    pub fn live_threads(&self) -> usize {
        self.lock().live.len()
    }
}

impl Member {
    fn used(&self) -> Duration {
        self.clock
            .read()
            .map_or(Duration::ZERO, |now| now.saturating_sub(self.joined))
    }
}

impl WorkClock for ThreadsCpuClock {
    fn elapsed(&self) -> Duration {
        // Under the lock: a thread leaves (and ends) only after a reading has finished.
        let threads = self.lock();
        threads.live.iter().map(Member::used).sum::<Duration>() + threads.left
    }
    fn kind(&self) -> ClockKind {
        ClockKind::Cpu
    }
}

/// The CPU-time clock of one thread of this process.
#[cfg(target_os = "linux")]
#[derive(Debug, Clone, Copy)]
struct CpuClockId(libc::clockid_t);

/// Without thread CPU clocks: the wall time since the thread joined.
#[cfg(not(target_os = "linux"))]
#[derive(Debug, Clone, Copy)]
struct CpuClockId(Instant);

#[cfg(target_os = "linux")]
impl CpuClockId {
    fn current() -> Self {
        let mut id: libc::clockid_t = libc::CLOCK_THREAD_CPUTIME_ID;
        // SAFETY: `pthread_self` is the calling, live thread; `id` outlives the call, which
        // only writes it. On failure `id` keeps CLOCK_THREAD_CPUTIME_ID, which read from
        // another thread measures that one: never the case for a failing call on Linux.
        unsafe {
            libc::pthread_getcpuclockid(libc::pthread_self(), &mut id);
        }
        CpuClockId(id)
    }

    /// The thread's CPU time; `None` when the clock cannot be read (the thread has ended).
    fn read(self) -> Option<Duration> {
        let mut t = libc::timespec {
            tv_sec: 0,
            tv_nsec: 0,
        };
        // SAFETY: `t` outlives the call, which only writes it; an invalid clock id is an
        // error return (EINVAL), not undefined behaviour.
        let rc = unsafe { libc::clock_gettime(self.0, &mut t) };
        (rc == 0).then(|| Duration::new(t.tv_sec as u64, t.tv_nsec as u32))
    }
}

#[cfg(not(target_os = "linux"))]
impl CpuClockId {
    fn current() -> Self {
        CpuClockId(Instant::now())
    }

    fn read(self) -> Option<Duration> {
        Some(self.0.elapsed())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Arc;

    fn spin(cpu: Duration) {
        let clock = ThreadsCpuClock::new();
        clock.join_current_thread();
        while clock.elapsed() < cpu {
            std::hint::black_box(0u64);
        }
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn a_sleeping_thread_uses_no_cpu_time_and_a_spinning_one_does() {
        let clock = Arc::new(ThreadsCpuClock::new());
        let c = clock.clone();
        std::thread::spawn(move || {
            c.join_current_thread();
            std::thread::sleep(Duration::from_millis(50));
            c.leave_current_thread();
        })
        .join()
        .unwrap();
        assert!(
            clock.elapsed() < Duration::from_millis(20),
            "{:?}",
            clock.elapsed()
        );
        let c = clock.clone();
        std::thread::spawn(move || {
            c.join_current_thread();
            spin(Duration::from_millis(30));
            c.leave_current_thread();
        })
        .join()
        .unwrap();
        assert!(clock.elapsed() >= Duration::from_millis(30));
        assert_eq!(clock.live_threads(), 0);
    }

    #[test]
    fn the_time_of_threads_that_left_stays_counted_and_the_clock_never_goes_back() {
        let clock = Arc::new(ThreadsCpuClock::new());
        let (joined_tx, joined_rx) = std::sync::mpsc::channel();
        let (leave_tx, leave_rx) = std::sync::mpsc::channel::<()>();
        let c = clock.clone();
        let worker = std::thread::spawn(move || {
            c.join_current_thread();
            spin(Duration::from_millis(10));
            joined_tx.send(()).unwrap();
            leave_rx.recv().unwrap();
            c.leave_current_thread();
        });
        joined_rx.recv().unwrap();
        assert_eq!(clock.live_threads(), 1);
        let before = clock.elapsed();
        leave_tx.send(()).unwrap();
        worker.join().unwrap();
        assert!(clock.elapsed() >= before);
        assert_eq!(clock.kind(), ClockKind::Cpu);
    }

    #[test]
    fn a_wall_clock_counts_from_its_start() {
        let clock = WallClock::start();
        std::thread::sleep(Duration::from_millis(5));
        assert!(clock.elapsed() >= Duration::from_millis(5));
        assert_eq!(clock.kind(), ClockKind::Wall);
    }
}
