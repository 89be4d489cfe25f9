//! The CPU priority of the planning threads. Planning is batch work; answering requests is
//! not: a POST that waits for a time slice behind an optimizer iteration misses its latency
//! target although an idle core would have finished the plan as fast. Planning must still
//! keep its share of a host shared with other busy programs, or its jobs never end. Linux
//! schedules per thread, so each job pool's threads lower their own priority when they
//! start. The default, nice 1 (CFS weight 820 against 1024 at nice 0), gives a planning
//! thread 44 % of a core beside one CPU-bound program at nice 0 and the request handlers
//! the edge at every wake-up; `SCHED_IDLE` gives it what no other thread wants.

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

impl PlannerPriority {
    /// Apply to the calling thread; a refusal of the OS is logged, not fatal (planning then
    /// runs at normal priority). Lowering a thread's priority needs no privileges.
    pub fn apply_to_current_thread(self) {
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
