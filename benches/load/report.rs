//! Latency statistics of a scenario (exact, from the sorted latencies) and the result table.

use super::open_loop::{Sample, Timetable};
use serde::Serialize;
use std::fmt::Write as _;
use std::time::Duration;

/// Nearest-rank percentile `p` (0 < p ≤ 100) of ascending `sorted`: the smallest value with at
/// least p % of the values at or below it.
pub fn percentile(sorted: &[Duration], p: f64) -> Duration {
    if sorted.is_empty() {
        return Duration::ZERO;
    }
    let rank = (p / 100.0 * sorted.len() as f64).ceil() as usize;
    sorted[rank.clamp(1, sorted.len()) - 1]
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

/// One row of the table.
#[derive(Debug, Clone, Serialize)]
pub struct ScenarioResult {
    pub scenario: String,
    pub rate_per_s: f64,
    pub duration_s: f64,
    pub requests: usize,
    pub errors: usize,
    /// Latencies from the due time, every request included (failed ones too).
    pub p50_ms: f64,
    pub p90_ms: f64,
    pub p99_ms: f64,
    pub max_ms: f64,
    /// p99 of the generator's own lateness (due time to request start).
    pub lag_p99_ms: f64,
    pub target_p99_ms: f64,
    /// Up to three distinct failure reasons.
    pub error_examples: Vec<String>,
}

impl ScenarioResult {
    pub fn from_samples(
        scenario: &str,
        timetable: Timetable,
        target_p99: Duration,
        samples: &[Sample],
    ) -> Self {
        let mut latencies: Vec<Duration> = samples.iter().map(|s| s.latency).collect();
        latencies.sort_unstable();
        let mut lags: Vec<Duration> = samples.iter().map(|s| s.lag).collect();
        lags.sort_unstable();
        let mut error_examples: Vec<String> = Vec::new();
        for e in samples.iter().filter_map(|s| s.error.as_ref()) {
            if error_examples.len() < 3 && !error_examples.contains(e) {
                error_examples.push(e.clone());
            }
        }
        Self {
            scenario: scenario.to_owned(),
            rate_per_s: timetable.rate_per_s,
            duration_s: timetable.duration.as_secs_f64(),
            requests: samples.len(),
            errors: samples.iter().filter(|s| s.error.is_some()).count(),
            p50_ms: ms(percentile(&latencies, 50.0)),
            p90_ms: ms(percentile(&latencies, 90.0)),
            p99_ms: ms(percentile(&latencies, 99.0)),
            max_ms: ms(latencies.last().copied().unwrap_or_default()),
            lag_p99_ms: ms(percentile(&lags, 99.0)),
            target_p99_ms: ms(target_p99),
            error_examples,
        }
    }

    /// The target is met: no errors and p99 within the target.
    pub fn passed(&self) -> bool {
        self.errors == 0 && self.p99_ms <= self.target_p99_ms
    }
}

/// Everything the load benchmark measured.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    pub scenarios: Vec<ScenarioResult>,
    /// Context: machine load, job counts, body sizes, ...
    pub notes: Vec<String>,
}

impl Report {
    /// The result table (Markdown) followed by the notes.
    pub fn render(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "| scenario | rate [req/s] | requests | errors | p50 [ms] | p90 [ms] | p99 [ms] | max [ms] | target p99 [ms] | result | generator lag p99 [ms] |"
        );
        let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|");
        for r in &self.scenarios {
            let verdict = match (r.passed(), r.errors) {
                (true, _) => "pass",
                (false, 0) => "FAIL (p99)",
                (false, _) => "FAIL (errors)",
            };
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {:.2} | {:.2} | {:.2} | {:.2} | {} | {verdict} | {:.2} |",
                r.scenario,
                r.rate_per_s,
                r.requests,
                r.errors,
                r.p50_ms,
                r.p90_ms,
                r.p99_ms,
                r.max_ms,
                r.target_p99_ms,
                r.lag_p99_ms
            );
        }
        for r in self.scenarios.iter().filter(|r| r.errors > 0) {
            let _ = writeln!(
                s,
                "\n{}: {} errors, e.g. {}",
                r.scenario,
                r.errors,
                r.error_examples.join("; ")
            );
        }
        if !self.notes.is_empty() {
            s.push('\n');
        }
        for n in &self.notes {
            let _ = writeln!(s, "- {n}");
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn millis(v: &[u64]) -> Vec<Duration> {
        v.iter().map(|&m| Duration::from_millis(m)).collect()
    }

    #[test]
    fn nearest_rank_percentiles_match_a_hand_count() {
        // 1..=100 ms: p50 is the 50th value, p99 the 99th, p100 the largest.
        let sorted = millis(&(1..=100).collect::<Vec<_>>());
        assert_eq!(percentile(&sorted, 50.0), Duration::from_millis(50));
        assert_eq!(percentile(&sorted, 99.0), Duration::from_millis(99));
        assert_eq!(percentile(&sorted, 100.0), Duration::from_millis(100));
        // Four values: p50 = 2nd, p90 = ceil(3.6) = 4th.
        let four = millis(&[1, 2, 3, 4]);
        assert_eq!(percentile(&four, 50.0), Duration::from_millis(2));
        assert_eq!(percentile(&four, 90.0), Duration::from_millis(4));
        assert_eq!(percentile(&[], 99.0), Duration::ZERO);
    }

    fn sample(latency_ms: u64, error: Option<&str>) -> Sample {
        Sample {
            latency: Duration::from_millis(latency_ms),
            lag: Duration::ZERO,
            error: error.map(str::to_owned),
        }
    }

    #[test]
    fn a_row_counts_errors_and_passes_only_without_errors_and_within_the_target() {
        let t = Timetable {
            rate_per_s: 4.0,
            duration: Duration::from_secs(1),
        };
        let ok: Vec<Sample> = [3, 1, 2, 4].iter().map(|&m| sample(m, None)).collect();
        let row = ScenarioResult::from_samples("GET /livez", t, Duration::from_millis(5), &ok);
        assert_eq!((row.requests, row.errors), (4, 0));
        assert_eq!((row.p50_ms, row.max_ms), (2.0, 4.0));
        assert!(row.passed());
        let slow = ScenarioResult::from_samples("x", t, Duration::from_millis(3), &ok);
        assert!(!slow.passed());
        let mut failing = ok.clone();
        failing[0] = sample(1, Some("503"));
        failing[1] = sample(1, Some("503"));
        let row = ScenarioResult::from_samples("x", t, Duration::from_millis(50), &failing);
        assert_eq!(row.errors, 2);
        assert_eq!(row.error_examples, vec!["503".to_string()]);
        assert!(!row.passed());
        let table = Report {
            scenarios: vec![row],
            notes: vec!["load 1.0".into()],
        }
        .render();
        assert!(table.contains("| x | 4 | 4 | 2 |"), "{table}");
        assert!(table.contains("FAIL (errors)"));
        assert!(table.contains("- load 1.0"));
    }
}
