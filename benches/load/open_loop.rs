//! Open-loop load: request `i` is due at `start + i / rate`, whatever happened to the earlier
//! ones, and its latency is measured from that due time to the end of its response body. A
//! stalled server therefore shows up in the latencies instead of silently slowing the
//! generator down (no coordinated omission). A dedicated OS thread keeps the timetable with
//! `std::thread::sleep` (finer than Tokio's millisecond timer) and hands each request to the
//! runtime; the time from the due time to the request task's start is recorded as the
//! generator's own lag.

use super::LoadError;
use std::future::Future;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// A fixed request rate for a bounded duration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Timetable {
    pub rate_per_s: f64,
    pub duration: Duration,
}

impl Timetable {
    /// Number of requests: `rate × duration`, at least one.
    pub fn count(&self) -> usize {
        ((self.rate_per_s * self.duration.as_secs_f64()).round() as usize).max(1)
    }

    /// Due time of request `i` after the start.
    pub fn offset(&self, i: usize) -> Duration {
        Duration::from_secs_f64(i as f64 / self.rate_per_s)
    }
}

/// One request's outcome.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// From the due time to the end of the response (or of the failure).
    pub latency: Duration,
    /// From the due time to the start of the request task (the generator's lateness).
    pub lag: Duration,
    /// `None` for an expected answer, else what went wrong.
    pub error: Option<String>,
}

/// Run `request(i)` for every slot of `timetable` on the current Tokio runtime and return the
/// samples in timetable order. `request` resolves to `Err(reason)` for a failed request.
pub async fn run<F, Fut>(timetable: Timetable, request: F) -> Result<Vec<Sample>, LoadError>
where
    F: Fn(usize) -> Fut + Send + Sync + 'static,
    Fut: Future<Output = Result<(), String>> + Send + 'static,
{
    if !(timetable.rate_per_s.is_finite() && timetable.rate_per_s > 0.0) {
        return Err(LoadError::Settings(format!(
            "rate: must be a positive number of requests per second (is {})",
            timetable.rate_per_s
        )));
    }
    let runtime = tokio::runtime::Handle::current();
    let request = Arc::new(request);
    let scheduler = std::thread::Builder::new()
        .name("mmplan-loadtest-timetable".into())
        .spawn(move || {
            let start = Instant::now();
            let mut tasks = Vec::with_capacity(timetable.count());
            for i in 0..timetable.count() {
                let due = start + timetable.offset(i);
                let now = Instant::now();
                if due > now {
                    std::thread::sleep(due - now);
                }
                let request = request.clone();
                tasks.push(runtime.spawn(async move {
                    let lag = due.elapsed();
                    let outcome = request(i).await;
                    Sample {
                        latency: due.elapsed(),
                        lag,
                        error: outcome.err(),
                    }
                }));
            }
            tasks
        })
        .map_err(LoadError::Io)?;
    let tasks = tokio::task::spawn_blocking(move || scheduler.join())
        .await
        .map_err(|e| LoadError::Internal(format!("timetable thread: {e}")))?
        .map_err(|_| LoadError::Internal("the timetable thread panicked".into()))?;
    let mut samples = Vec::with_capacity(tasks.len());
    for task in tasks {
        samples.push(
            task.await
                .map_err(|e| LoadError::Internal(format!("request task: {e}")))?,
        );
    }
    Ok(samples)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Mutex;

    #[test]
    fn the_timetable_spaces_requests_evenly_and_counts_rate_times_duration() {
        let t = Timetable {
            rate_per_s: 200.0,
            duration: Duration::from_secs(10),
        };
        assert_eq!(t.count(), 2000);
        assert_eq!(t.offset(0), Duration::ZERO);
        assert_eq!(t.offset(200), Duration::from_secs(1));
        assert_eq!(t.offset(1), Duration::from_millis(5));
        let tiny = Timetable {
            rate_per_s: 1.0,
            duration: Duration::from_millis(10),
        };
        assert_eq!(tiny.count(), 1, "at least one request");
    }

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn a_slow_answer_does_not_delay_the_next_request_and_counts_from_its_due_time() {
        let t = Timetable {
            rate_per_s: 100.0,
            duration: Duration::from_millis(50),
        };
        let started = Arc::new(Mutex::new(Vec::new()));
        let log = started.clone();
        let t0 = Instant::now();
        let samples = run(t, move |i| {
            log.lock().unwrap().push((i, t0.elapsed()));
            async move {
                if i == 0 {
                    tokio::time::sleep(Duration::from_millis(300)).await;
                    Err("slow".to_string())
                } else {
                    Ok(())
                }
            }
        })
        .await
        .unwrap();
        assert_eq!(samples.len(), 5);
        // Open loop: request 1 started while request 0 was still waiting.
        let starts = started.lock().unwrap().clone();
        let second = starts.iter().find(|(i, _)| *i == 1).unwrap().1;
        assert!(second < Duration::from_millis(250), "{starts:?}");
        assert!(samples[0].latency >= Duration::from_millis(300));
        assert_eq!(samples[0].error.as_deref(), Some("slow"));
        assert!(samples[1..].iter().all(|s| s.error.is_none()));
        assert!(samples.iter().all(|s| s.lag <= s.latency));
    }

    #[tokio::test]
    async fn a_rate_that_is_not_positive_is_refused() {
        let t = Timetable {
            rate_per_s: f64::NAN,
            duration: Duration::from_secs(1),
        };
        let r = run(t, |_| async { Ok(()) }).await;
        assert!(matches!(r, Err(LoadError::Settings(m)) if m.contains("rate")));
    }
}
