//! The cases of the service benchmark and their table: per planner priority, number of jobs
//! posted at once and number of CPU-bound neighbours, a fresh service
//! (`--concurrent-jobs` as `--planned-at-once` says), the jobs posted together, polled to their end,
//! their plans compared with the solo plans, and idempotent replays of a submission posted
//! throughout for the POST latency.

use super::Args;
use super::server::{Neighbours, Service};
use super::workload::{BenchJob, fingerprint, job_set};
use mmplan::runner::thread_priority::set_current_thread_nice;
use serde_json::Value;
use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// What one case measured.
struct Row {
    priority: String,
    jobs: usize,
    neighbours: usize,
    /// First submission to last end, by the service's clock [s].
    makespan_s: f64,
    /// Σ one-thread solo times / cores over the makespan.
    vs_ideal: f64,
    /// Per job (in posting order): planning time (claim to end) [s], `None` if unfinished.
    times_s: Vec<Option<f64>>,
    /// Largest planning time / solo time on every core.
    worst_vs_solo: f64,
    equal_plans: usize,
    truncated: usize,
    unfinished: usize,
    post_p99_ms: f64,
    replay_p99_ms: f64,
    replays: usize,
}

/// Nearest-rank `p`-quantile of `v` (sorted here); NaN for none.
fn quantile(mut v: Vec<f64>, p: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let k = ((p * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1;
    v[k]
}

fn seconds_between(from: &str, to: &str) -> Option<f64> {
    let a = chrono::DateTime::parse_from_rfc3339(from).ok()?;
    let b = chrono::DateTime::parse_from_rfc3339(to).ok()?;
    Some((b - a).num_microseconds()? as f64 * 1e-6)
}

async fn post(
    client: &reqwest::Client,
    url: &str,
    body: &Value,
    key: Option<&str>,
) -> Result<(f64, Value), String> {
    let mut request = client.post(url).json(body);
    if let Some(key) = key {
        request = request.header("Idempotency-Key", key);
    }
    let started = Instant::now();
    let r = request.send().await.map_err(|e| e.to_string())?;
    let ms = started.elapsed().as_secs_f64() * 1e3;
    if r.status() != 202 {
        return Err(format!("POST: {}", r.status()));
    }
    Ok((ms, r.json().await.map_err(|e| e.to_string())?))
}

async fn get(client: &reqwest::Client, url: &str) -> Result<Value, String> {
    let r = client.get(url).send().await.map_err(|e| e.to_string())?;
    r.json().await.map_err(|e| e.to_string())
}

fn terminal(job: &Value) -> bool {
    ["succeeded", "failed", "cancelled"].contains(&job["state"].as_str().unwrap_or(""))
}

/// One case against the running `base`: the probe job first (planned before the measured
/// jobs start), then the jobs and the replays.
async fn measure(base: &str, jobs: &[&BenchJob], args: &Args) -> Result<Row, String> {
    let client = reqwest::Client::builder()
        .timeout(Duration::from_secs(30))
        .build()
        .map_err(|e| e.to_string())?;
    let submit = format!("{base}/v1/jobs");
    let mut probe = jobs[0].document.clone();
    probe["planner"]["kind"] = "benchmark".into();
    let (_, created) = post(&client, &submit, &probe, Some("replay-probe")).await?;
    let probe_url = format!(
        "{base}/v1/jobs/{}",
        created["id"].as_str().unwrap_or_default()
    );
    while !terminal(&get(&client, &probe_url).await?) {
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    let stop = Arc::new(AtomicBool::new(false));
    let replays = {
        let (client, submit, stop) = (client.clone(), submit.clone(), stop.clone());
        let period = Duration::from_secs_f64(1.0 / args.replay_rate.max(0.1));
        tokio::spawn(async move {
            let mut latencies = Vec::new();
            let mut tick = tokio::time::interval(period);
            while !stop.load(Ordering::Relaxed) {
                tick.tick().await;
                if let Ok((ms, _)) = post(&client, &submit, &probe, Some("replay-probe")).await {
                    latencies.push(ms);
                }
            }
            latencies
        })
    };
    let mut ids = Vec::new();
    let mut post_ms = Vec::new();
    for job in jobs {
        let (ms, created) = post(&client, &submit, &job.document, None).await?;
        post_ms.push(ms);
        ids.push(created["id"].as_str().unwrap_or_default().to_string());
    }
    let started = Instant::now();
    let mut ends: Vec<Option<Value>> = vec![None; ids.len()];
    while ends.iter().any(Option::is_none) && started.elapsed().as_secs_f64() < args.case_limit_s {
        for (id, end) in ids.iter().zip(&mut ends) {
            if end.is_none() {
                let job = get(&client, &format!("{base}/v1/jobs/{id}")).await?;
                if terminal(&job) {
                    *end = Some(job);
                }
            }
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    stop.store(true, Ordering::Relaxed);
    let replay_ms = replays.await.map_err(|e| e.to_string())?;
    let (mut equal_plans, mut truncated) = (0, 0);
    let mut times_s = Vec::new();
    let (mut first, mut last): (Option<String>, Option<String>) = (None, None);
    for ((id, end), job) in ids.iter().zip(&ends).zip(jobs) {
        let Some(end) = end.as_ref().filter(|e| e["state"] == "succeeded") else {
            times_s.push(None);
            continue;
        };
        let created = end["created_at"].as_str().unwrap_or_default().to_string();
        let finished = end["finished_at"].as_str().unwrap_or_default().to_string();
        times_s.push(seconds_between(
            end["started_at"].as_str().unwrap_or_default(),
            &finished,
        ));
        if first.as_ref().is_none_or(|f| created < *f) {
            first = Some(created);
        }
        if last.as_ref().is_none_or(|l| finished > *l) {
            last = Some(finished);
        }
        truncated += usize::from(!end["truncated"].is_null());
        let plan = get(&client, &format!("{base}/v1/jobs/{id}/plan")).await?;
        equal_plans += usize::from(fingerprint(&plan) == job.fingerprint);
    }
    let makespan_s = first
        .zip(last)
        .and_then(|(f, l)| seconds_between(&f, &l))
        .unwrap_or(f64::NAN);
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get()) as f64;
    let ideal_s = jobs.iter().map(|j| j.solo1_s).sum::<f64>() / cores;
    let worst_vs_solo = times_s
        .iter()
        .zip(jobs)
        .filter_map(|(t, j)| t.map(|t| t / j.solo_s))
        .fold(f64::NAN, f64::max);
    Ok(Row {
        priority: String::new(),
        jobs: jobs.len(),
        neighbours: 0,
        makespan_s,
        vs_ideal: ideal_s / makespan_s,
        unfinished: times_s.iter().filter(|t| t.is_none()).count(),
        times_s,
        worst_vs_solo,
        equal_plans,
        truncated,
        post_p99_ms: quantile(post_ms, 0.99),
        replays: replay_ms.len(),
        replay_p99_ms: quantile(replay_ms, 0.99),
    })
}

/// Solo runs, then every case; the table.
pub fn benchmark(args: &Args) -> Result<String, String> {
    let binary = args
        .binary
        .clone()
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_BIN_EXE_mmplan")));
    let dir = tempfile::tempdir().map_err(|e| e.to_string())?;
    let all = job_set(&binary, dir.path(), args.layouts)?;
    // The client's threads above the service's, as a client on another host would be (the
    // service and the neighbours are started at nice 0).
    let client_nice = set_current_thread_nice(-10).is_ok();
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .map_err(|e| e.to_string())?;
    let mut rows = Vec::new();
    let mut quiet_times: HashMap<(String, usize), Vec<Option<f64>>> = HashMap::new();
    for priority in &args.priority {
        for &n in &args.jobs {
            let jobs: Vec<&BenchJob> = all.iter().cycle().take(n).collect();
            for &k in &args.neighbours {
                let mut service_args =
                    vec!["--worker-threads".into(), args.worker_threads.to_string()];
                match args.planned_at_once.as_str() {
                    "default" => {}
                    "posted" => service_args.extend(["--concurrent-jobs".into(), n.to_string()]),
                    k => service_args.extend(["--concurrent-jobs".into(), k.to_string()]),
                }
                if priority != "default" {
                    service_args.extend(["--planner-priority".into(), priority.clone()]);
                }
                let service = Service::start(&binary, &service_args)?;
                let neighbours = Neighbours::start(k)?;
                let row = runtime.block_on(measure(&service.base_url, &jobs, args));
                drop(neighbours);
                drop(service);
                let row = Row {
                    priority: priority.clone(),
                    neighbours: k,
                    ..row?
                };
                eprintln!(
                    "{priority} {n} jobs {k} neighbours: {:.2} s, {} of {n} plans equal",
                    row.makespan_s, row.equal_plans
                );
                if k == 0 {
                    quiet_times.insert((priority.clone(), n), row.times_s.clone());
                }
                rows.push(row);
            }
        }
    }
    let mut s = table(&all, &rows, &quiet_times, client_nice);
    let _ = writeln!(s, "planned at once: {}", args.planned_at_once);
    Ok(s)
}

fn table(
    all: &[BenchJob],
    rows: &[Row],
    quiet: &HashMap<(String, usize), Vec<Option<f64>>>,
    client_nice: bool,
) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "solo (`mmplan plan`): job, 1 thread [s], every core [s]");
    for j in all {
        let _ = writeln!(s, "  {:<10} {:>7.2} {:>7.2}", j.name, j.solo1_s, j.solo_s);
    }
    let _ = writeln!(
        s,
        "\n| priority | jobs | neighbours | makespan [s] | jobs/min | vs ideal | worst job / solo | worst vs 0 neighbours | plans = solo | truncated | unfinished | POST p99 [ms] | replay p99 [ms] (n) |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for r in rows {
        let vs_quiet = quiet
            .get(&(r.priority.clone(), r.jobs))
            .filter(|_| r.neighbours > 0)
            .map(|q| {
                r.times_s
                    .iter()
                    .zip(q)
                    .filter_map(|(a, b)| Some(a.as_ref()? / b.as_ref()?))
                    .fold(f64::NAN, f64::max)
            });
        let _ = writeln!(
            s,
            "| {} | {} | {} | {:.2} | {:.1} | {:.0} % | {:.2} | {} | {} of {} | {} | {} | {:.1} | {:.1} ({}) |",
            r.priority,
            r.jobs,
            r.neighbours,
            r.makespan_s,
            60.0 * (r.jobs - r.unfinished) as f64 / r.makespan_s,
            100.0 * r.vs_ideal,
            r.worst_vs_solo,
            vs_quiet.map_or("–".to_string(), |v| format!("{v:.2}")),
            r.equal_plans,
            r.jobs,
            r.truncated,
            r.unfinished,
            r.post_p99_ms,
            r.replay_p99_ms,
            r.replays
        );
    }
    let _ = writeln!(
        s,
        "\nvs ideal: (Σ one-thread solo times / cores) / makespan; job / solo: planning time \
         (claim to end) / solo time on every core; client at nice {}.",
        if client_nice {
            "-10"
        } else {
            "0 (nice -10 refused)"
        }
    );
    s
}
