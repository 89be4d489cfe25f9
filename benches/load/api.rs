//! The few service calls the scenarios need around the measured traffic: job documents,
//! submissions, polling job states, cancelling. None of these are timed.

use super::LoadError;
use serde_json::Value;
use std::time::{Duration, Instant};

const POLL: Duration = Duration::from_millis(50);

/// A thesis example with the planner kind, seed and (optionally) iteration budget set.
pub fn job_document(
    example: &str,
    kind: &str,
    seed: u64,
    max_iterations: Option<u32>,
    time_budget_s: Option<f64>,
) -> Result<Value, LoadError> {
    let mut doc: Value = serde_json::from_str(example)
        .map_err(|e| LoadError::Internal(format!("built-in example: {e}")))?;
    let planner = doc
        .get_mut("planner")
        .and_then(Value::as_object_mut)
        .ok_or_else(|| LoadError::Internal("built-in example has no planner".into()))?;
    planner.insert("kind".into(), kind.into());
    planner.insert("seed".into(), seed.into());
    if let Some(m) = max_iterations {
        planner.insert("max_iterations".into(), m.into());
    }
    if let Some(t) = time_budget_s {
        planner.insert("time_budget_s".into(), t.into());
    }
    Ok(doc)
}

fn shorten(text: &str) -> String {
    let mut s: String = text.chars().take(200).collect();
    if s.len() < text.len() {
        s.push('…');
    }
    s
}

/// GET a JSON resource that must answer 200.
pub async fn get_json(client: &reqwest::Client, url: &str) -> Result<Value, LoadError> {
    let r = client.get(url).send().await.map_err(LoadError::Http)?;
    let status = r.status();
    let text = r.text().await.map_err(LoadError::Http)?;
    if status != reqwest::StatusCode::OK {
        return Err(LoadError::Unexpected {
            what: format!("GET {url}"),
            status: status.as_u16(),
            body: shorten(&text),
        });
    }
    serde_json::from_str(&text).map_err(|e| LoadError::Internal(format!("GET {url}: {e}")))
}

/// POST a job that must be accepted (202); returns its id.
pub async fn submit(
    client: &reqwest::Client,
    base_url: &str,
    doc: &Value,
) -> Result<String, LoadError> {
    let url = format!("{base_url}/v1/jobs");
    let r = client
        .post(&url)
        .json(doc)
        .send()
        .await
        .map_err(LoadError::Http)?;
    let status = r.status();
    let text = r.text().await.map_err(LoadError::Http)?;
    if status != reqwest::StatusCode::ACCEPTED {
        return Err(LoadError::Unexpected {
            what: format!("POST {url}"),
            status: status.as_u16(),
            body: shorten(&text),
        });
    }
    let job: Value =
        serde_json::from_str(&text).map_err(|e| LoadError::Internal(format!("POST {url}: {e}")))?;
    job["id"]
        .as_str()
        .map(str::to_owned)
        .ok_or_else(|| LoadError::Internal(format!("POST {url}: the job has no id: {text}")))
}

/// The job's state (`queued`, `running`, ...) and failure reason.
pub async fn job_state(
    client: &reqwest::Client,
    base_url: &str,
    id: &str,
) -> Result<(String, Option<String>), LoadError> {
    let job = get_json(client, &format!("{base_url}/v1/jobs/{id}")).await?;
    let state = job["state"].as_str().unwrap_or("unknown").to_owned();
    Ok((state, job["failure_reason"].as_str().map(str::to_owned)))
}

fn is_terminal(state: &str) -> bool {
    matches!(state, "succeeded" | "failed" | "cancelled")
}

/// Poll until the job has ended; returns its final state and failure reason.
pub async fn wait_for_end(
    client: &reqwest::Client,
    base_url: &str,
    id: &str,
    timeout: Duration,
) -> Result<(String, Option<String>), LoadError> {
    let started = Instant::now();
    loop {
        let (state, reason) = job_state(client, base_url, id).await?;
        if is_terminal(&state) {
            return Ok((state, reason));
        }
        if started.elapsed() > timeout {
            return Err(LoadError::Timeout {
                what: format!("job {id} ending (it is {state})"),
                waited_s: timeout.as_secs_f64(),
            });
        }
        tokio::time::sleep(POLL).await;
    }
}

/// How many of `ids` are running now.
pub async fn count_running(
    client: &reqwest::Client,
    base_url: &str,
    ids: &[String],
) -> Result<usize, LoadError> {
    let mut running = 0;
    for id in ids {
        if job_state(client, base_url, id).await?.0 == "running" {
            running += 1;
        }
    }
    Ok(running)
}

/// Poll until at least `wanted` of `ids` are running.
pub async fn wait_for_running(
    client: &reqwest::Client,
    base_url: &str,
    ids: &[String],
    wanted: usize,
    timeout: Duration,
) -> Result<(), LoadError> {
    let started = Instant::now();
    loop {
        let running = count_running(client, base_url, ids).await?;
        if running >= wanted {
            return Ok(());
        }
        if started.elapsed() > timeout {
            return Err(LoadError::Timeout {
                what: format!("{wanted} optimizer jobs running (only {running} are)"),
                waited_s: timeout.as_secs_f64(),
            });
        }
        tokio::time::sleep(POLL).await;
    }
}

/// Outcome counts of [`cancel_all`].
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct Cancelled {
    /// Queued jobs cancelled at once (200).
    pub queued: usize,
    /// Running jobs asked to stop (202).
    pub running: usize,
    /// Jobs that had already ended (409).
    pub ended: usize,
}

/// Cancel every job of `ids`, 16 requests at a time.
pub async fn cancel_all(
    client: &reqwest::Client,
    base_url: &str,
    ids: &[String],
) -> Result<Cancelled, LoadError> {
    let mut outcome = Cancelled::default();
    for chunk in ids.chunks(16) {
        let mut set = tokio::task::JoinSet::new();
        for id in chunk {
            let (client, url) = (client.clone(), format!("{base_url}/v1/jobs/{id}/cancel"));
            set.spawn(async move {
                let r = client.post(&url).send().await.map_err(LoadError::Http)?;
                let status = r.status().as_u16();
                let body = r.text().await.map_err(LoadError::Http)?;
                match status {
                    200 | 202 | 409 => Ok(status),
                    _ => Err(LoadError::Unexpected {
                        what: format!("POST {url}"),
                        status,
                        body: shorten(&body),
                    }),
                }
            });
        }
        while let Some(joined) = set.join_next().await {
            match joined.map_err(|e| LoadError::Internal(format!("cancel task: {e}")))?? {
                200 => outcome.queued += 1,
                202 => outcome.running += 1,
                _ => outcome.ended += 1,
            }
        }
    }
    Ok(outcome)
}

/// Poll until the service has no queued and no running job.
pub async fn wait_until_idle(
    client: &reqwest::Client,
    base_url: &str,
    timeout: Duration,
) -> Result<(), LoadError> {
    let started = Instant::now();
    loop {
        let mut busy = false;
        for state in ["queued", "running"] {
            let page = get_json(
                client,
                &format!("{base_url}/v1/jobs?status={state}&limit=1"),
            )
            .await?;
            busy |= page["jobs"].as_array().is_some_and(|jobs| !jobs.is_empty());
        }
        if !busy {
            return Ok(());
        }
        if started.elapsed() > timeout {
            return Err(LoadError::Timeout {
                what: "the service becoming idle".into(),
                waited_s: timeout.as_secs_f64(),
            });
        }
        tokio::time::sleep(POLL).await;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_job_document_gets_the_planner_kind_seed_and_budget() {
        let example = include_str!("../../examples/thesis-case6.json");
        let doc = job_document(example, "optimized", 42, Some(100_000), Some(70.0)).unwrap();
        assert_eq!(doc["planner"]["kind"], "optimized");
        assert_eq!(doc["planner"]["seed"], 42);
        assert_eq!(doc["planner"]["max_iterations"], 100_000);
        assert_eq!(doc["planner"]["time_budget_s"], 70.0);
        assert_eq!(doc["tasks"].as_array().unwrap().len(), 4);
        assert!(job_document("{}", "benchmark", 1, None, None).is_err());
    }

    #[test]
    fn long_error_bodies_are_shortened() {
        assert_eq!(shorten("short"), "short");
        assert_eq!(shorten(&"x".repeat(500)).chars().count(), 201);
    }
}
