//! The CPU priority of the planning threads. Planning is batch work; answering requests is
//! not: a POST that waits for a time slice behind an optimizer iteration misses its latency
//! target although an idle core would have finished the plan as fast. Planning must still
//! keep its share of a host shared with other busy programs, or its jobs never end. Linux
//! schedules per thread, so each job pool's threads lower their own priority when they
//! start. The default, nice 1 (CFS weight 820 against 1024 at nice 0), gives a planning
//! thread 44 % of a core beside one CPU-bound program at nice 0 and the request handlers
//! the edge at every wake-up; `SCHED_IDLE` gives it what no other thread wants. On Linux
//! 6.12 and later (EEVDF) the threads that answer requests also ask for a short time slice
//! ([`REQUEST_THREAD_SLICE`]), which lets a handler that wakes preempt a planning thread at
//! once rather than at the end of that thread's slice; planning threads keep the default.

use std::fmt;
use std::str::FromStr;

/// How the planning threads are scheduled (`--planner-priority`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlannerPriority {
    /// `SCHED_IDLE`: a planning thread runs only when no normal thread wants the core, and
    /// gives it up at once when a request handler wakes. Planning still gets every core the
    /// HTTP side leaves idle; on a host shared with other busy programs it starves (jobs
    /// wait for as long as those programs run).
    Idle,
    /// Normal scheduling at this nice value (0–19; 0 keeps the default priority; the
    /// service's default is 1).
    Nice(u8),
}

impl FromStr for PlannerPriority {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        if s.eq_ignore_ascii_case("idle") {
            return Ok(PlannerPriority::Idle);
        }
        match s.parse::<u8>() {
            Ok(n) if n <= 19 => Ok(PlannerPriority::Nice(n)),
            _ => Err(format!(
                "`{s}`: must be `idle` or a nice value from 0 to 19"
            )),
        }
    }
}

impl fmt::Display for PlannerPriority {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PlannerPriority::Idle => f.write_str("idle"),
            PlannerPriority::Nice(n) => write!(f, "{n}"),
        }
    }
}

/// Set the calling thread's nice value (Linux: per thread, inherited by the threads it
/// creates; below 0 needs root or CAP_SYS_NICE). A no-op elsewhere.
pub fn set_current_thread_nice(nice: i32) -> std::io::Result<()> {
    #[cfg(target_os = "linux")]
    {
        // SAFETY: setpriority only reads its integer arguments; `who = 0` is this thread.
        if unsafe { libc::setpriority(libc::PRIO_PROCESS, 0, nice) } != 0 {
            return Err(std::io::Error::last_os_error());
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = nice;
    Ok(())
}

/// Time slice a request-handling thread asks the scheduler for: shorter than the default,
/// so that under EEVDF (Linux 6.12 and later) a handler that wakes while every core runs
/// planning threads preempts one at once instead of waiting for its slice to end.
pub const REQUEST_THREAD_SLICE: std::time::Duration = std::time::Duration::from_micros(100);

/// Time slice of a planning thread: the kernel's default on a few cores.
pub const PLANNING_THREAD_SLICE: std::time::Duration = std::time::Duration::from_millis(3);

/// Ask for a time slice of `slice` for the calling thread (Linux `sched_setattr` with
/// `sched_runtime` for a normal thread, keeping its nice value; the kernel clamps it to
/// 0.1–100 ms). Needs no privileges; kernels without custom slices ignore it or refuse it
/// (an error, which callers may ignore). A no-op elsewhere.
pub fn set_current_thread_slice(slice: std::time::Duration) -> std::io::Result<()> {
    #[cfg(target_os = "linux")]
    {
        /// `struct sched_attr` of `sched_setattr(2)`, its first version (56 bytes).
        #[repr(C)]
        struct SchedAttr {
            size: u32,
            policy: u32,
            flags: u64,
            nice: i32,
            priority: u32,
            runtime_ns: u64,
            deadline_ns: u64,
            period_ns: u64,
            util_min: u32,
            util_max: u32,
        }
        // SAFETY: getpriority reads its integer arguments only; `who = 0` is this thread.
        let nice = unsafe { libc::getpriority(libc::PRIO_PROCESS, 0) };
        let attr = SchedAttr {
            size: std::mem::size_of::<SchedAttr>() as u32,
            policy: libc::SCHED_OTHER as u32,
            flags: 0,
            nice,
            priority: 0,
            runtime_ns: u64::try_from(slice.as_nanos()).unwrap_or(u64::MAX),
            deadline_ns: 0,
            period_ns: 0,
            util_min: 0,
            util_max: 0,
        };
        // SAFETY: `attr` is a valid `struct sched_attr` that outlives the call, which only
        // reads it; pid 0 is this thread; flags 0.
        let rc = unsafe { libc::syscall(libc::SYS_sched_setattr, 0, &attr as *const SchedAttr, 0) };
        if rc != 0 {
            return Err(std::io::Error::last_os_error());
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = slice;
    Ok(())
}

impl PlannerPriority {
    /// Apply to the calling thread; a refusal of the OS is logged, not fatal (planning then
    /// runs at normal priority). Lowering a thread's priority needs no privileges.
    pub fn apply_to_current_thread(self) {
        // A planning thread takes the default slice, whatever the thread that started it had.
        let _ = set_current_thread_slice(PLANNING_THREAD_SLICE);
        if let Err(error) = self.try_apply() {
            tracing::warn!(priority = %self, %error, "could not lower the priority of a planning thread");
        }
    }

    #[cfg(target_os = "linux")]
    fn try_apply(self) -> std::io::Result<()> {
        let rc = match self {
            PlannerPriority::Idle => {
                let param = libc::sched_param { sched_priority: 0 };
                // SAFETY: `param` outlives the call, which only reads it; pid 0 is this thread.
                unsafe { libc::sched_setscheduler(0, libc::SCHED_IDLE, &param) }
            }
            PlannerPriority::Nice(0) => 0,
            PlannerPriority::Nice(n) => return set_current_thread_nice(i32::from(n)),
        };
        if rc == 0 {
            Ok(())
        } else {
            Err(std::io::Error::last_os_error())
        }
    }

    #[cfg(not(target_os = "linux"))]
    fn try_apply(self) -> std::io::Result<()> {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_thread_gets_the_slice_it_asks_for_and_keeps_its_nice_value() {
        std::thread::spawn(|| {
            set_current_thread_nice(3).unwrap();
            if set_current_thread_slice(std::time::Duration::from_micros(500)).is_err() {
                return; // a kernel without custom slices (before Linux 6.12)
            }
            // SAFETY: getpriority reads its integer arguments only.
            assert_eq!(unsafe { libc::getpriority(libc::PRIO_PROCESS, 0) }, 3);
            // The scheduler's own report, where the kernel has one (CONFIG_SCHED_DEBUG).
            let Ok(sched) = std::fs::read_to_string("/proc/thread-self/sched") else {
                return;
            };
            let slice_ns = sched
                .lines()
                .find(|l| l.starts_with("se.slice"))
                .and_then(|l| l.split(':').nth(1))
                .and_then(|v| v.trim().parse::<u64>().ok());
            if let Some(ns) = slice_ns {
                assert_eq!(ns, 500_000);
            }
        })
        .join()
        .unwrap();
    }

    #[test]
    fn idle_and_nice_values_parse_and_print_back_and_others_name_the_rule() {
        for text in ["idle", "0", "10", "19"] {
            let p: PlannerPriority = text.parse().unwrap();
            assert_eq!(p.to_string(), text);
        }
        assert_eq!("IDLE".parse(), Ok(PlannerPriority::Idle));
        for bad in ["20", "-1", "low", ""] {
            let e = bad.parse::<PlannerPriority>().unwrap_err();
            assert!(e.contains("`idle` or a nice value from 0 to 19"), "{e}");
        }
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn a_planning_thread_runs_idle_or_at_its_nice_value_and_others_keep_theirs() {
        // SAFETY (all blocks below): these calls only read their integer arguments and act
        // on the calling thread (`who`/pid 0).
        let before = unsafe { libc::getpriority(libc::PRIO_PROCESS, 0) };
        let idle = std::thread::spawn(|| {
            PlannerPriority::Idle.try_apply().unwrap();
            unsafe { libc::sched_getscheduler(0) }
        })
        .join()
        .unwrap();
        assert_eq!(idle, libc::SCHED_IDLE);
        let nice = std::thread::spawn(|| {
            PlannerPriority::Nice(19).try_apply().unwrap();
            let policy = unsafe { libc::sched_getscheduler(0) };
            (policy, unsafe { libc::getpriority(libc::PRIO_PROCESS, 0) })
        })
        .join()
        .unwrap();
        assert_eq!(nice, (libc::SCHED_OTHER, 19));
        assert_eq!(unsafe { libc::sched_getscheduler(0) }, libc::SCHED_OTHER);
        assert_eq!(unsafe { libc::getpriority(libc::PRIO_PROCESS, 0) }, before);
    }
}
