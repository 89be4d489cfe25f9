//! A rayon pool of one job's own: its parallel work runs only on its threads, so no thread
//! of the job runs another job's work while it waits inside a parallel section, and the
//! pool's CPU time ([`ThreadsCpuClock`]) is what the job's work costs. The job's time budget
//! is measured on that clock. A plan does not depend on the pool's number of threads.

use super::control::PlanControl;
use super::error::PlanError;
use super::planner::plan;
use super::result::PlanResult;
use crate::job::Job;
use crate::optimize::ThreadsCpuClock;
use std::sync::Arc;

/// See the module documentation.
pub struct JobPool {
    pool: rayon::ThreadPool,
    clock: Arc<ThreadsCpuClock>,
}

impl JobPool {
    /// A pool of `threads` threads (0: `RAYON_NUM_THREADS`, else one per core) named
    /// `{name}-{i}`; each thread calls `on_start` first (e.g. to lower its priority).
    pub fn new(
        threads: usize,
        name: &str,
        on_start: impl Fn() + Send + Sync + 'static,
    ) -> Result<Self, rayon::ThreadPoolBuildError> {
        let clock = Arc::new(ThreadsCpuClock::new());
        let (joins, leaves) = (clock.clone(), clock.clone());
        let name = name.to_string();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(move |i| format!("{name}-{i}"))
            .start_handler(move |_| {
                on_start();
                joins.join_current_thread();
            })
            .exit_handler(move |_| leaves.leave_current_thread())
            .build()?;
        Ok(JobPool { pool, clock })
    }

    /// Run `work` on the pool, the calling thread waiting (it runs none of the work).
    pub fn install<R: Send>(&self, work: impl FnOnce() -> R + Send) -> R {
        self.pool.install(work)
    }

    /// The CPU time of the pool's threads.
    pub fn clock(&self) -> &ThreadsCpuClock {
        &self.clock
    }

    /// [`Self::clock`], shared.
    pub fn shared_clock(&self) -> Arc<ThreadsCpuClock> {
        self.clock.clone()
    }

    pub fn threads(&self) -> usize {
        self.pool.current_num_threads()
    }

    /// Plan `job` on the pool ([`plan`]), its time budget measured on the pool's CPU time.
    pub fn plan(&self, job: &Job, control: PlanControl<'_>) -> Result<PlanResult, PlanError> {
        let clock = self.clock();
        self.install(|| {
            plan(
                job,
                PlanControl {
                    clock: Some(clock),
                    ..control
                },
            )
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optimize::WorkClock;
    use rayon::prelude::*;

    #[test]
    fn the_work_runs_on_the_pool_and_its_cpu_time_is_counted() {
        let pool = JobPool::new(2, "test-job", || {}).unwrap();
        assert_eq!(pool.threads(), 2);
        let names: Vec<String> = pool.install(|| {
            (0..64)
                .into_par_iter()
                .map(|i| {
                    let start = std::time::Instant::now();
                    while start.elapsed() < std::time::Duration::from_micros(200) {
                        std::hint::black_box(i);
                    }
                    std::thread::current()
                        .name()
                        .unwrap_or_default()
                        .to_string()
                })
                .collect()
        });
        assert!(
            names.iter().all(|n| n.starts_with("test-job-")),
            "{names:?}"
        );
        assert!(pool.clock().elapsed() > std::time::Duration::ZERO);
    }
}
