//! `GET /v1/jobs/{id}/events`: Server-Sent Events. Each change of the job resource (state or
//! progress) is sent as an event `status` carrying the job JSON; the last one, once the job
//! has ended, is named `end` and closes the stream. On shutdown the stream sends `shutdown`
//! and closes (reconnect to another instance).

use super::resource::{job_json, parse_id, visible_job};
use crate::auth::Caller;
use crate::http::AppState;
use crate::http::describe::{answers, bodies, params};
use crate::http::error::ApiError;
use crate::planning::Progress;
use crate::store::JobId;
use axum::extract::{Path, State};
use axum::response::sse::{Event, KeepAlive, Sse};
use futures_util::Stream;
use std::convert::Infallible;
use std::time::Duration;
use tokio::sync::watch;

/// Longest wait between checks of the stored job (covers jobs run by other processes).
const POLL: Duration = Duration::from_millis(500);
/// Shortest gap between two events of a stream.
const MIN_GAP: Duration = Duration::from_millis(50);

struct Follow {
    state: AppState,
    id: JobId,
    progress: Option<watch::Receiver<Option<Progress>>>,
    closing: watch::Receiver<bool>,
    /// Starts and ends of jobs in this process.
    changes: watch::Receiver<u64>,
    last: Option<serde_json::Value>,
    sequence: u64,
    done: bool,
}

impl Follow {
    /// The next event, or None when the stream is over.
    async fn next(&mut self) -> Option<Event> {
        if self.done {
            return None;
        }
        loop {
            if *self.closing.borrow() {
                self.done = true;
                return Some(
                    Event::default()
                        .event("shutdown")
                        .data("server shutting down"),
                );
            }
            if self.progress.is_none() {
                self.progress = self.state.worker.running.subscribe(self.id);
            }
            let live = self
                .progress
                .as_mut()
                .and_then(|rx| rx.borrow_and_update().clone());
            let record = match self.state.store.job(self.id).await {
                Ok(Some(r)) => r,
                Ok(None) => {
                    self.done = true;
                    return None;
                }
                Err(e) => {
                    tracing::warn!(job = %self.id, error = %e, "event stream could not read the job");
                    self.done = true;
                    return Some(
                        Event::default()
                            .event("error")
                            .data("the job could not be read"),
                    );
                }
            };
            let terminal = record.state.is_terminal();
            let live = if terminal { None } else { live };
            let body = job_json(&record, live.as_ref());
            if terminal || self.last.as_ref() != Some(&body) {
                self.done = terminal;
                self.sequence += 1;
                let name = if terminal { "end" } else { "status" };
                let event = Event::default()
                    .event(name)
                    .id(self.sequence.to_string())
                    .data(body.to_string());
                self.last = Some(body);
                return Some(event);
            }
            self.wait().await;
        }
    }

    async fn wait(&mut self) {
        tokio::time::sleep(MIN_GAP).await;
        let (closing, changes) = (&mut self.closing, &mut self.changes);
        match self.progress.as_mut() {
            Some(rx) => tokio::select! {
                changed = rx.changed() => if changed.is_err() { self.progress = None },
                _ = tokio::time::sleep(POLL) => {}
                _ = closing.changed() => {}
                _ = changes.changed() => {}
            },
            None => tokio::select! {
                _ = tokio::time::sleep(POLL) => {}
                _ = closing.changed() => {}
                _ = changes.changed() => {}
            },
        }
    }
}

/// Server-Sent Events until the job ends
#[utoipa::path(
    get,
    path = "/v1/jobs/{id}/events",
    operation_id = "jobEvents",
    params(params::JobId),
    responses(
        (
            status = 200,
            description = "`status` events with the job resource on each change; the last, \
                           `end`, when it ended; `shutdown` when the server stops",
            content((
                inline(bodies::EventStream) = "text/event-stream",
                extensions(("x-item-schema" = json!({ "$ref": "#/components/schemas/JobEvent" }))),
            )),
        ),
        answers::BadRequest,
        answers::NotFound,
        answers::Internal,
        answers::StreamUnavailable,
    ),
)]
pub async fn events(
    State(state): State<AppState>,
    caller: Caller,
    Path(id): Path<String>,
) -> Result<Sse<impl Stream<Item = Result<Event, Infallible>>>, ApiError> {
    let id = parse_id(&id)?;
    visible_job(&state, &caller, id).await?;
    let follow = Follow {
        closing: state.closing(),
        changes: state.worker.running.changes(),
        state,
        id,
        progress: None,
        last: None,
        sequence: 0,
        done: false,
    };
    let stream = futures_util::stream::unfold(follow, |mut f| async move {
        f.next().await.map(|event| (Ok(event), f))
    });
    Ok(Sse::new(stream).keep_alive(KeepAlive::default()))
}
