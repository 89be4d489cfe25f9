//! Group commit of submissions on SQLite. Each accepted job must be durable before its 202
//! (`synchronous=FULL`: one WAL sync per commit), and SQLite has one writer: submissions that
//! arrive while a commit is syncing wait for the writer anyway. A single task therefore takes
//! every submission waiting in its channel (up to [`MAX_BATCH`]) into one transaction — one
//! sync for all of them — and answers each. A lone submission is committed at once, without
//! waiting for company. If a batch fails, its submissions are retried one by one so that one
//! bad job cannot fail the others.

use crate::store::error::{StoreError, StoreResult};
use crate::store::submit::{NewJob, SubmitOutcome, commit_batch};
use sqlx::SqlitePool;
use tokio::sync::{mpsc, oneshot};

/// Most submissions committed together.
pub const MAX_BATCH: usize = 64;

struct Submission {
    job: NewJob,
    capacity: u64,
    reply: oneshot::Sender<StoreResult<SubmitOutcome>>,
}

/// Handle on the group-commit task; cheap to clone. The task ends when every handle is gone.
#[derive(Clone, Debug)]
pub(in crate::store) struct GroupCommit {
    submissions: mpsc::Sender<Submission>,
}

impl std::fmt::Debug for Submission {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Submission")
            .field("job", &self.job.id)
            .finish()
    }
}

impl GroupCommit {
    /// Start the task committing through `writer` (must be called inside a tokio runtime).
    pub(in crate::store) fn start(writer: SqlitePool) -> Self {
        let (submissions, mut received) = mpsc::channel::<Submission>(4 * MAX_BATCH);
        tokio::spawn(async move {
            let mut batch = Vec::with_capacity(MAX_BATCH);
            while received.recv_many(&mut batch, MAX_BATCH).await > 0 {
                commit(&writer, std::mem::take(&mut batch)).await;
            }
        });
        GroupCommit { submissions }
    }

    /// Submit `job` in the next group; its outcome once that group is durable.
    pub(in crate::store) async fn submit(
        &self,
        job: NewJob,
        capacity: u64,
    ) -> StoreResult<SubmitOutcome> {
        let (reply, outcome) = oneshot::channel();
        let stopped = || StoreError::Database(sqlx::Error::PoolClosed);
        self.submissions
            .send(Submission {
                job,
                capacity,
                reply,
            })
            .await
            .map_err(|_| stopped())?;
        outcome.await.map_err(|_| stopped())?
    }
}

async fn commit(writer: &SqlitePool, batch: Vec<Submission>) {
    metrics::histogram!("mmplan_submit_group_size").record(batch.len() as f64);
    let jobs: Vec<(&NewJob, u64)> = batch.iter().map(|s| (&s.job, s.capacity)).collect();
    match commit_batch(writer, &jobs).await {
        Ok(outcomes) => {
            for (s, outcome) in batch.into_iter().zip(outcomes) {
                let _ = s.reply.send(Ok(outcome));
            }
        }
        Err(e) if batch.len() == 1 => {
            let s = batch.into_iter().next().expect("one submission");
            let _ = s.reply.send(Err(e));
        }
        Err(e) => {
            tracing::warn!(error = %e, jobs = batch.len(), "group commit failed; one by one");
            for s in batch {
                let outcome = commit_batch(writer, &[(&s.job, s.capacity)]).await;
                let _ = s
                    .reply
                    .send(outcome.map(|mut o| o.pop().expect("one outcome")));
            }
        }
    }
}
