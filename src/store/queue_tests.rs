//! Queue guarantees at the storage level: leases, attempts, recovery and the stale-writer guard.

use super::*;
use crate::jobs::JobId;
use crate::jobs::demo_engine::{DemoEngine, straight_line_trajectory};
use crate::jobs::engine::{Artifact, EnergySummary, JobLimits, PlanEngine, PlanOutput};
use std::time::Duration;

async fn store() -> (Store, tempfile::TempDir) {
    let dir = tempfile::tempdir().unwrap();
    let url = format!("sqlite://{}", dir.path().join("q.db").display());
    (Store::open(&url, 2).await.unwrap(), dir)
}

async fn queue_one(store: &Store) -> JobId {
    let engine = DemoEngine::new(JobLimits {
        max_tasks: 4,
        time_budget: Duration::from_secs(1),
    });
    let v = engine
        .validate(br#"{"tasks":[{"x_m":1,"y_m":0}]}"#)
        .unwrap();
    let job = NewJob {
        id: JobId::new(),
        document: v.document,
        seed: u64::MAX,
        planner: v.planner,
        idempotency_key: None,
        body_hash: "h".into(),
        owner: None,
    };
    let id = job.id;
    assert!(matches!(
        store.submit_job(job, 10).await.unwrap(),
        SubmitOutcome::Created(_)
    ));
    id
}

fn output() -> PlanOutput {
    PlanOutput {
        plan: serde_json::json!({"ok": true}),
        trajectory: straight_line_trajectory(&[[1.0, 0.0]], 0.5),
        history: serde_json::json!([]),
        energy: EnergySummary {
            total_j: 3.0,
            arm_j: 1.0,
            platform_j: 2.0,
            benchmark_j: None,
            saving: None,
        },
        artifacts: vec![Artifact {
            name: "note.txt".into(),
            media_type: "text/plain".into(),
            body: b"kept with the result".to_vec(),
        }],
    }
}

#[tokio::test]
async fn a_worker_whose_job_was_requeued_cannot_write_its_result() {
    let (store, _dir) = store().await;
    let id = queue_one(&store).await;
    let lease = Duration::from_secs(30);
    let first = store.claim_next("a", lease).await.unwrap().unwrap();
    assert_eq!((first.id, first.attempt, first.seed), (id, 1, u64::MAX));
    assert!(store.claim_next("b", lease).await.unwrap().is_none());
    // The process of "a" is presumed dead: start-up recovery re-queues the job.
    assert_eq!(store.recover_running(false, 3).await.unwrap(), (1, 0));
    let second = store.claim_next("b", lease).await.unwrap().unwrap();
    assert_eq!(second.attempt, 2);
    let stale = Lease {
        id,
        attempt: 1,
        owner: "a",
    };
    assert_eq!(
        store.heartbeat(stale, lease, None).await.unwrap(),
        HeartbeatOutcome::Lost
    );
    assert!(!store.complete(stale, &output(), 1.0).await.unwrap());
    assert!(store.plan(id).await.unwrap().is_none(), "nothing written");
    let owner = Lease {
        id,
        attempt: 2,
        owner: "b",
    };
    assert!(store.complete(owner, &output(), 1.0).await.unwrap());
    assert!(
        !store.complete(owner, &output(), 1.0).await.unwrap(),
        "exactly once"
    );
    let record = store.job(id).await.unwrap().unwrap();
    assert_eq!((record.state, record.attempts), (JobState::Succeeded, 2));
    assert_eq!(
        store.trajectory(id).await.unwrap().unwrap().table,
        output().trajectory
    );
    let note = store.artifact(id, "note.txt").await.unwrap().unwrap();
    assert_eq!(note, output().artifacts[0]);
    assert!(store.artifact(id, "other.txt").await.unwrap().is_none());
}

#[tokio::test]
async fn expired_leases_are_recovered_and_jobs_crashing_too_often_fail() {
    let (store, _dir) = store().await;
    let id = queue_one(&store).await;
    let short = Duration::from_millis(1);
    store.claim_next("a", short).await.unwrap().unwrap();
    tokio::time::sleep(Duration::from_millis(20)).await;
    assert_eq!(store.recover_running(true, 2).await.unwrap(), (1, 0));
    store.claim_next("b", short).await.unwrap().unwrap();
    tokio::time::sleep(Duration::from_millis(20)).await;
    assert_eq!(store.recover_running(true, 2).await.unwrap(), (0, 1));
    let record = store.job(id).await.unwrap().unwrap();
    assert_eq!(record.state, JobState::Failed);
    assert_eq!(
        record.failure_reason.as_deref(),
        Some("abandoned after 2 attempts that did not finish")
    );
}

#[tokio::test]
async fn non_finite_results_are_refused_before_anything_is_written() {
    let (store, _dir) = store().await;
    let id = queue_one(&store).await;
    let claim = store
        .claim_next("a", Duration::from_secs(30))
        .await
        .unwrap()
        .unwrap();
    let lease = Lease {
        id,
        attempt: claim.attempt,
        owner: "a",
    };
    let mut bad = output();
    bad.energy.saving = Some(f64::INFINITY);
    let err = store.complete(lease, &bad, 1.0).await.unwrap_err();
    assert!(
        matches!(err, StoreError::NonFinite(ref m) if m.contains("energy.saving")),
        "{err}"
    );
    assert_eq!(
        store.job(id).await.unwrap().unwrap().state,
        JobState::Running
    );
}

#[tokio::test]
async fn the_energy_dashboard_view_aggregates_succeeded_jobs() {
    let (store, _dir) = store().await;
    for owner in ["a", "b"] {
        let id = queue_one(&store).await;
        let claim = store
            .claim_next(owner, Duration::from_secs(30))
            .await
            .unwrap()
            .unwrap();
        let lease = Lease {
            id,
            attempt: claim.attempt,
            owner,
        };
        assert!(store.complete(lease, &output(), 2.0).await.unwrap());
    }
    let all = store
        .energy_aggregate(&EnergyWindow::default())
        .await
        .unwrap();
    assert_eq!(all.jobs, 2);
    assert_eq!(all.total_energy_j, 6.0);
    assert_eq!(all.arm_fraction, Some(1.0 / 3.0));
    assert_eq!(all.mean_saving, None);
    let demo = EnergyWindow {
        planner: Some("other".into()),
        ..EnergyWindow::default()
    };
    assert_eq!(store.energy_aggregate(&demo).await.unwrap().jobs, 0);
}
