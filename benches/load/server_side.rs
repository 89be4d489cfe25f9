//! The service's own view of a scenario: the `mmplan_http_request_duration_seconds` histogram
//! of `/metrics` (from the request reaching the router to the response leaving it). Next to the
//! client-side latencies, which include the load generator's lateness and the loopback
//! round trip, it tells how much of a tail is the service's.

/// Cumulative bucket counts `(upper bound [s], requests ≤ bound)` of one route, method and
/// status, summed over series, in ascending bound order (`+Inf` last).
pub fn duration_buckets(metrics: &str, method: &str, route: &str, status: u16) -> Vec<(f64, u64)> {
    let (method, route, status) = (
        format!("method=\"{method}\""),
        format!("route=\"{route}\""),
        format!("status=\"{status}\""),
    );
    let mut out: Vec<(f64, u64)> = Vec::new();
    for line in metrics.lines() {
        let Some(rest) = line.strip_prefix("mmplan_http_request_duration_seconds_bucket{") else {
            continue;
        };
        let Some((labels, count)) = rest.rsplit_once("} ") else {
            continue;
        };
        if !(labels.contains(&method) && labels.contains(&route) && labels.contains(&status)) {
            continue;
        }
        let Some(le) = labels
            .split(',')
            .find_map(|l| l.strip_prefix("le=\""))
            .and_then(|v| v.strip_suffix('"'))
        else {
            continue;
        };
        let bound = if le == "+Inf" {
            f64::INFINITY
        } else {
            match le.parse() {
                Ok(b) => b,
                Err(_) => continue,
            }
        };
        let Ok(count) = count.trim().parse::<u64>() else {
            continue;
        };
        match out.iter_mut().find(|(b, _)| *b == bound) {
            Some(entry) => entry.1 += count,
            None => out.push((bound, count)),
        }
    }
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    out
}

/// One line for the report: the share of requests the service answered within `target_s`,
/// and the bucket bounds between which its p99 lies.
pub fn summary(buckets: &[(f64, u64)], target_s: f64) -> Option<String> {
    let total = buckets.last()?.1;
    if total == 0 {
        return None;
    }
    let within = buckets
        .iter()
        .filter(|(b, _)| *b <= target_s)
        .map(|(_, n)| *n)
        .max()
        .unwrap_or(0);
    let p99_rank = (0.99 * total as f64).ceil() as u64;
    let upper = buckets.iter().position(|(_, n)| *n >= p99_rank)?;
    let lower = if upper == 0 {
        0.0
    } else {
        buckets[upper - 1].0
    };
    let show = |s: f64| {
        if s.is_infinite() {
            "∞".to_string()
        } else {
            format!("{}", s * 1e3)
        }
    };
    Some(format!(
        "{:.1} % of {total} answered within {} ms; p99 between {} and {} ms",
        100.0 * within as f64 / total as f64,
        show(target_s),
        show(lower),
        show(buckets[upper].0),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    const METRICS: &str = r#"# TYPE mmplan_http_request_duration_seconds histogram
mmplan_http_request_duration_seconds_bucket{method="POST",route="/v1/jobs",status="202",le="0.001"} 900
mmplan_http_request_duration_seconds_bucket{method="POST",route="/v1/jobs",status="202",le="0.005"} 985
mmplan_http_request_duration_seconds_bucket{method="POST",route="/v1/jobs",status="202",le="0.01"} 998
mmplan_http_request_duration_seconds_bucket{method="POST",route="/v1/jobs",status="202",le="+Inf"} 1000
mmplan_http_request_duration_seconds_bucket{method="POST",route="/v1/jobs",status="503",le="0.001"} 7
mmplan_http_request_duration_seconds_bucket{method="GET",route="/v1/jobs",status="202",le="0.001"} 5
mmplan_http_request_duration_seconds_sum{method="POST",route="/v1/jobs",status="202"} 1.5
"#;

    #[test]
    fn the_buckets_of_one_route_method_and_status_are_read_in_order() {
        let b = duration_buckets(METRICS, "POST", "/v1/jobs", 202);
        assert_eq!(
            b,
            [
                (0.001, 900),
                (0.005, 985),
                (0.01, 998),
                (f64::INFINITY, 1000)
            ]
        );
        assert!(duration_buckets(METRICS, "DELETE", "/v1/jobs", 202).is_empty());
    }

    #[test]
    fn the_summary_names_the_share_within_target_and_the_p99_bucket() {
        let b = duration_buckets(METRICS, "POST", "/v1/jobs", 202);
        assert_eq!(
            summary(&b, 0.005).unwrap(),
            "98.5 % of 1000 answered within 5 ms; p99 between 5 and 10 ms"
        );
        assert_eq!(summary(&[], 0.005), None);
        assert_eq!(
            summary(&[(0.001, 10), (f64::INFINITY, 10)], 0.005).unwrap(),
            "100.0 % of 10 answered within 5 ms; p99 between 0 and 1 ms"
        );
    }
}
