//! The three load scenarios of the service's targets, run against a service at `base_url`:
//! 1. open-loop `POST /v1/jobs` of thesis case 4 (benchmark planner, a distinct seed each);
//! 2. `GET /v1/jobs/{id}/trajectory` of one succeeded 4-task plan, as JSON and gzip;
//! 3. `GET /livez` while optimizer jobs (thesis case 6) keep the planning pool busy.
//!
//! Between the scenarios the service is settled: the jobs left from scenario 1 are cancelled
//! and the queue drains, so each scenario sees only the load it describes.

use super::LoadError;
use super::api::{self, Cancelled};
use super::open_loop::{self, Timetable};
use super::report::{Report, ScenarioResult};
use super::server_side;
use reqwest::header::{ACCEPT_ENCODING, CONTENT_ENCODING, CONTENT_TYPE, LOCATION};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

pub const CASE4: &str = include_str!("../../examples/thesis-case4.json");
pub const CASE6: &str = include_str!("../../examples/thesis-case6.json");

/// Targets of the service: POST p99 at 200 req/s, download p99, `/livez` p99 under job load.
pub const POST_TARGET_P99: Duration = Duration::from_millis(5);
pub const DOWNLOAD_TARGET_P99: Duration = Duration::from_millis(20);
pub const LIVEZ_TARGET_P99: Duration = Duration::from_millis(50);

/// Time allowed for settling steps (a job ending, the queue draining, jobs starting).
const SETTLE_TIMEOUT: Duration = Duration::from_secs(120);

/// Rates, duration and job counts of a run.
#[derive(Debug, Clone)]
pub struct LoadSettings {
    pub post_rate_per_s: f64,
    pub download_rate_per_s: f64,
    pub livez_rate_per_s: f64,
    /// Duration of each timed scenario.
    pub duration: Duration,
    /// Optimizer jobs submitted for scenario 3.
    pub optimizer_jobs: usize,
    /// Of these, how many must be running at once (the service's concurrent jobs).
    pub running_target: usize,
    pub request_timeout: Duration,
}

fn timetable(rate_per_s: f64, s: &LoadSettings) -> Timetable {
    Timetable {
        rate_per_s,
        duration: s.duration,
    }
}

/// Run the three scenarios and collect the table.
pub async fn run_scenarios(base_url: &str, s: &LoadSettings) -> Result<Report, LoadError> {
    let client = reqwest::Client::builder()
        .no_gzip()
        .timeout(s.request_timeout)
        .build()
        .map_err(LoadError::Http)?;
    let mut notes = vec![format!("machine load at start: {}", machine_load())];
    let (post, ids) = post_jobs(&client, base_url, s, POST_PLANNING).await?;
    notes.push(server_side_note(&client, base_url, POST_PLANNING).await?);
    let Some(first) = ids.first().cloned() else {
        return Err(LoadError::Internal(
            "no POST /v1/jobs was accepted, so there is no plan to download".into(),
        ));
    };
    let (state, reason) = api::wait_for_end(&client, base_url, &first, SETTLE_TIMEOUT).await?;
    if state != "succeeded" {
        return Err(LoadError::JobFailed {
            id: first,
            state,
            reason: reason.unwrap_or_default(),
        });
    }
    let Cancelled {
        queued,
        running,
        ended,
    } = api::cancel_all(&client, base_url, &ids[1..]).await?;
    api::wait_until_idle(&client, base_url, SETTLE_TIMEOUT).await?;
    notes.push(format!(
        "scenario 1 accepted {} jobs; afterwards {} had been planned, {queued} queued and {running} running ones were cancelled",
        ids.len(),
        ended + 1
    ));
    let json = download(&client, base_url, &first, false, s).await?;
    let gzip = download(&client, base_url, &first, true, s).await?;
    notes.push(format!(
        "trajectory of job {first} (thesis case 4, benchmark): {} bytes as JSON, {} bytes gzipped",
        json.1, gzip.1
    ));
    let (livez, note) = livez_under_load(&client, base_url, s).await?;
    notes.push(note);
    notes.push(format!("machine load at end: {}", machine_load()));
    Ok(Report {
        scenarios: vec![post, json.0, gzip.0, livez],
        notes,
    })
}

/// Scenario 1 as run against a service that plans the accepted jobs meanwhile.
pub const POST_PLANNING: &str = "POST /v1/jobs (jobs planned meanwhile)";
/// Scenario 1 as run against a service started with `--concurrent-jobs 0`.
pub const POST_INGEST_ONLY: &str = "POST /v1/jobs (planning paused: ingest only)";

/// Scenario 1 alone, against a service that plans nothing (`--concurrent-jobs 0`): what
/// accepting jobs costs when the cores are not also planning. Returns the row and a note.
pub async fn ingest_only(
    base_url: &str,
    s: &LoadSettings,
) -> Result<(ScenarioResult, String), LoadError> {
    let client = reqwest::Client::builder()
        .no_gzip()
        .timeout(s.request_timeout)
        .build()
        .map_err(LoadError::Http)?;
    let (row, _) = post_jobs(&client, base_url, s, POST_INGEST_ONLY).await?;
    Ok((
        row,
        server_side_note(&client, base_url, POST_INGEST_ONLY).await?,
    ))
}

/// The service's own timing of the POSTs of scenario 1 (its `/metrics` histogram).
async fn server_side_note(
    client: &reqwest::Client,
    base_url: &str,
    scenario: &str,
) -> Result<String, LoadError> {
    let url = format!("{base_url}/metrics");
    let r = client.get(&url).send().await.map_err(LoadError::Http)?;
    let text = r.text().await.map_err(LoadError::Http)?;
    let buckets = server_side::duration_buckets(&text, "POST", "/v1/jobs", 202);
    let summary = server_side::summary(&buckets, POST_TARGET_P99.as_secs_f64())
        .unwrap_or_else(|| "no accepted POST in the service's histogram".into());
    Ok(format!(
        "{scenario} as the service timed it (router in to response out, no client or loopback): {summary}"
    ))
}

/// Scenario 1; returns the row and the accepted job ids in submission order.
async fn post_jobs(
    client: &reqwest::Client,
    base_url: &str,
    s: &LoadSettings,
    name: &str,
) -> Result<(ScenarioResult, Vec<String>), LoadError> {
    let table = timetable(s.post_rate_per_s, s);
    let bodies = (0..table.count())
        .map(|i| {
            api::job_document(CASE4, "benchmark", i as u64 + 1, None, None).map(|d| d.to_string())
        })
        .collect::<Result<Vec<_>, _>>()?;
    let bodies = Arc::new(bodies);
    let ids = Arc::new(Mutex::new(vec![None; table.count()]));
    let url = format!("{base_url}/v1/jobs");
    let (client_, ids_) = (client.clone(), ids.clone());
    let samples = open_loop::run(table, move |i| {
        let (client, url, ids) = (client_.clone(), url.clone(), ids_.clone());
        let body = bodies[i].clone();
        async move {
            let r = client
                .post(&url)
                .header(CONTENT_TYPE, "application/json")
                .body(body)
                .send()
                .await
                .map_err(|e| format!("POST: {e}"))?;
            let status = r.status();
            let location = r.headers().get(LOCATION).and_then(|v| v.to_str().ok());
            let id = location
                .and_then(|l| l.strip_prefix("/v1/jobs/"))
                .map(str::to_owned);
            r.bytes().await.map_err(|e| format!("POST body: {e}"))?;
            match (status.as_u16(), id) {
                (202, Some(id)) => {
                    ids.lock().map_err(|_| "id list poisoned")?[i] = Some(id);
                    Ok(())
                }
                (202, None) => Err("202 without a Location".into()),
                (code, _) => Err(format!("status {code}")),
            }
        }
    })
    .await?;
    let row = ScenarioResult::from_samples(name, table, POST_TARGET_P99, &samples);
    let ids = ids
        .lock()
        .map_err(|_| LoadError::Internal("id list poisoned".into()))?
        .iter()
        .flatten()
        .cloned()
        .collect();
    Ok((row, ids))
}

/// Scenario 2 in one encoding; returns the row and the size of the body as sent.
async fn download(
    client: &reqwest::Client,
    base_url: &str,
    id: &str,
    gzip: bool,
    s: &LoadSettings,
) -> Result<(ScenarioResult, usize), LoadError> {
    let table = timetable(s.download_rate_per_s, s);
    let url = format!("{base_url}/v1/jobs/{id}/trajectory");
    let size = Arc::new(AtomicUsize::new(0));
    let (client_, size_) = (client.clone(), size.clone());
    let samples = open_loop::run(table, move |_| {
        let (client, url, size) = (client_.clone(), url.clone(), size_.clone());
        async move {
            let mut request = client.get(&url);
            if gzip {
                request = request.header(ACCEPT_ENCODING, "gzip");
            }
            let r = request.send().await.map_err(|e| format!("GET: {e}"))?;
            let status = r.status().as_u16();
            let encoding = r.headers().get(CONTENT_ENCODING).cloned();
            let body = r.bytes().await.map_err(|e| format!("GET body: {e}"))?;
            size.store(body.len(), Ordering::Relaxed);
            match (status, encoding.as_ref().map(|e| e.as_bytes())) {
                (200, None) if !gzip && !body.is_empty() => Ok(()),
                (200, Some(b"gzip")) if gzip && !body.is_empty() => Ok(()),
                (200, e) => Err(format!("200 with Content-Encoding {e:?}")),
                (code, _) => Err(format!("status {code}")),
            }
        }
    })
    .await?;
    let name = if gzip {
        "GET trajectory (gzip)"
    } else {
        "GET trajectory (JSON)"
    };
    let row = ScenarioResult::from_samples(name, table, DOWNLOAD_TARGET_P99, &samples);
    Ok((row, size.load(Ordering::Relaxed)))
}

/// Scenario 3: optimizer jobs fill the planning pool, then `/livez` at a fixed rate.
async fn livez_under_load(
    client: &reqwest::Client,
    base_url: &str,
    s: &LoadSettings,
) -> Result<(ScenarioResult, String), LoadError> {
    // Enough iterations and time to outlast the scenario; they are cancelled afterwards. A job
    // that converges ends early, so twice as many again wait in the queue to take its place.
    let budget_s = (s.duration.as_secs_f64() + 120.0).min(3600.0);
    let mut ids = Vec::new();
    for k in 0..3 * s.optimizer_jobs {
        let doc = api::job_document(
            CASE6,
            "optimized",
            k as u64 + 1,
            Some(100_000),
            Some(budget_s),
        )?;
        ids.push(api::submit(client, base_url, &doc).await?);
    }
    let wanted = s.running_target.min(s.optimizer_jobs);
    api::wait_for_running(client, base_url, &ids, wanted, SETTLE_TIMEOUT).await?;
    let table = timetable(s.livez_rate_per_s, s);
    let url = format!("{base_url}/livez");
    let client_ = client.clone();
    let samples = open_loop::run(table, move |_| {
        let (client, url) = (client_.clone(), url.clone());
        async move {
            let r = client
                .get(&url)
                .send()
                .await
                .map_err(|e| format!("GET: {e}"))?;
            let status = r.status().as_u16();
            r.bytes().await.map_err(|e| format!("GET body: {e}"))?;
            match status {
                200 => Ok(()),
                code => Err(format!("status {code}")),
            }
        }
    })
    .await?;
    let still_running = api::count_running(client, base_url, &ids).await?;
    api::cancel_all(client, base_url, &ids).await?;
    for id in &ids {
        api::wait_for_end(client, base_url, id, SETTLE_TIMEOUT).await?;
    }
    let jobs = if wanted == 1 { "job" } else { "jobs" };
    let name = format!("GET /livez ({wanted} optimizer {jobs} running)");
    let row = ScenarioResult::from_samples(&name, table, LIVEZ_TARGET_P99, &samples);
    let mut note = format!(
        "scenario 3: {} thesis case 6 optimizer jobs submitted ({} of them queued to replace jobs that converge), {wanted} running when /livez started, {still_running} still running at its end",
        ids.len(),
        ids.len() - s.optimizer_jobs
    );
    if still_running < wanted {
        note.push_str(" (WARNING: the planning pool was not busy for the whole scenario)");
    }
    Ok((row, note))
}

/// `/proc/loadavg` (1, 5, 15 min) and the number of cores, or "unknown".
pub fn machine_load() -> String {
    let cores = std::thread::available_parallelism().map_or(0, |n| n.get());
    match std::fs::read_to_string("/proc/loadavg") {
        Ok(text) => {
            let avg: Vec<&str> = text.split_whitespace().take(3).collect();
            format!(
                "load average {} (1/5/15 min) on {cores} cores",
                avg.join(" ")
            )
        }
        Err(_) => format!("unknown load on {cores} cores"),
    }
}
