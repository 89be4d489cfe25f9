//! Queue guarantees at the storage level: leases, attempts, recovery and the stale-writer guard.

use crate::render::PlanRecord;
use crate::store::JobId;
use crate::store::*;
use std::sync::OnceLock;
use std::time::Duration;

use crate::store::test_db::TestDatabase;

/// Each test runs on a fresh SQLite file and on a fresh PostgreSQL database.
macro_rules! on_both_backends {
    ($($name:ident),* $(,)?) => {
        mod sqlite {
            $(#[tokio::test]
            async fn $name() {
                let db = super::TestDatabase::sqlite();
                let store = super::Store::open(db.url(), 2).await.unwrap();
                super::$name(&store).await;
                store.close().await;
            })*
        }
        mod postgres {
            $(#[tokio::test]
            async fn $name() {
                let db = super::TestDatabase::postgres().await;
                let store = super::Store::open(db.url(), 2).await.unwrap();
                super::$name(&store).await;
                store.close().await;
            })*
        }
    };
}

on_both_backends!(
    a_worker_whose_job_was_requeued_cannot_write_its_result,
    expired_leases_are_recovered_and_jobs_crashing_too_often_fail,
    claims_handed_back_by_a_drain_do_not_count_toward_the_attempts_limit,
    a_non_finite_progress_is_refused_before_anything_is_written,
    the_energy_dashboard_view_aggregates_succeeded_jobs,
    a_cancel_of_a_queued_job_ends_it_and_of_a_running_one_flags_it,
    idempotency_keys_replay_the_same_body_and_refuse_another,
    listing_filters_by_state_and_owner_newest_first,
    seeds_are_stored_bit_for_bit,
    concurrent_claimers_never_take_the_same_job,
    concurrent_submissions_with_shared_idempotency_keys_create_each_job_once,
    a_failing_submission_does_not_fail_the_others_submitted_with_it,
    the_outcome_stores_the_final_progress_with_the_state_change,
);

async fn the_outcome_stores_the_final_progress_with_the_state_change(store: &Store) {
    let lease_time = Duration::from_secs(30);
    let progress = |iteration| crate::planning::Progress {
        stage: crate::planning::Stage::StopOptimization,
        segment: Some(2),
        segments: Some(3),
        iteration,
        best_cost: Some(12.5),
        evaluations: 40 * iteration,
    };
    let (done, failed) = (queue_one(store).await, queue_one(store).await);
    for (id, state) in [(done, JobState::Succeeded), (failed, JobState::Failed)] {
        let claim = store.claim_next("w", lease_time).await.unwrap().unwrap();
        assert_eq!(claim.id, id);
        let lease = Lease {
            id,
            attempt: 1,
            owner: "w",
        };
        // The last heartbeat saw iteration 3; the job ended at iteration 7.
        let beat = progress(3);
        store
            .heartbeat(lease, lease_time, Some(&beat))
            .await
            .unwrap();
        let last = progress(7);
        let owned = if state == JobState::Succeeded {
            store
                .complete(lease, &output(), 1.0, Some(&last))
                .await
                .unwrap()
        } else {
            store
                .finish_unsuccessful(lease, state, "no", None, Some(&last))
                .await
                .unwrap()
        };
        assert!(owned);
        let record = store.job(id).await.unwrap().unwrap();
        assert_eq!(record.state, state);
        assert_eq!(record.progress, Some(last), "{state:?}");
    }
    // Without a final progress the heartbeat's stays.
    let id = queue_one(store).await;
    store.claim_next("w", lease_time).await.unwrap().unwrap();
    let lease = Lease {
        id,
        attempt: 1,
        owner: "w",
    };
    store
        .heartbeat(lease, lease_time, Some(&progress(5)))
        .await
        .unwrap();
    store
        .finish_unsuccessful(
            lease,
            JobState::Cancelled,
            "cancelled by request",
            None,
            None,
        )
        .await
        .unwrap();
    let record = store.job(id).await.unwrap().unwrap();
    assert_eq!(record.progress, Some(progress(5)));
}

async fn queue_one(store: &Store) -> JobId {
    let mut job = new_job(None, "h", None);
    job.seed = u64::MAX;
    let id = job.id;
    assert!(matches!(
        store.submit_job(job, 100).await.unwrap(),
        SubmitOutcome::Created(_)
    ));
    id
}

/// A real plan record (thesis case 1, benchmark planner), planned once.
fn plan_record() -> &'static PlanRecord {
    static RECORD: OnceLock<PlanRecord> = OnceLock::new();
    RECORD.get_or_init(crate::render::record::case1_benchmark_record)
}

fn output() -> StoredResult {
    StoredResult::encode(plan_record()).unwrap()
}

async fn a_worker_whose_job_was_requeued_cannot_write_its_result(store: &Store) {
    let id = queue_one(store).await;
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
    assert!(!store.complete(stale, &output(), 1.0, None).await.unwrap());
    assert!(
        store.stored_plan(id).await.unwrap().is_none(),
        "nothing written"
    );
    let owner = Lease {
        id,
        attempt: 2,
        owner: "b",
    };
    assert!(store.complete(owner, &output(), 1.0, None).await.unwrap());
    assert!(
        !store.complete(owner, &output(), 1.0, None).await.unwrap(),
        "exactly once"
    );
    let record = store.job(id).await.unwrap().unwrap();
    assert_eq!((record.state, record.attempts), (JobState::Succeeded, 2));
    let stored = store.stored_plan(id).await.unwrap().unwrap();
    let submitted = new_job(None, "h", None).document;
    assert_eq!(
        stored.document, submitted,
        "the record refers to the stored document"
    );
    let record = stored.decode(plan_record().job.clone()).unwrap();
    assert_eq!(record.result, plan_record().result);
}

async fn expired_leases_are_recovered_and_jobs_crashing_too_often_fail(store: &Store) {
    let id = queue_one(store).await;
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

async fn claims_handed_back_by_a_drain_do_not_count_toward_the_attempts_limit(store: &Store) {
    let id = queue_one(store).await;
    let lease = Duration::from_secs(30);
    let short = Duration::from_millis(1);
    let max_attempts = 2;
    let lease_of = |attempt| Lease {
        id,
        attempt,
        owner: "w",
    };
    // More drains than the limit: each hands its claim back and the job stays claimable.
    for attempt in 1..=5 {
        let claim = store.claim_next("w", lease).await.unwrap().unwrap();
        assert_eq!((claim.id, claim.attempt), (id, attempt));
        assert!(store.requeue(lease_of(attempt)).await.unwrap());
        assert_eq!(
            store.recover_running(false, max_attempts).await.unwrap(),
            (0, 0)
        );
    }
    // The first attempt that counts crashes; start-up recovery re-queues it.
    assert_eq!(
        store.claim_next("w", lease).await.unwrap().unwrap().attempt,
        6
    );
    assert_eq!(
        store.recover_running(false, max_attempts).await.unwrap(),
        (1, 0)
    );
    // Claim numbers never go back: every earlier claim, even under the same owner name, is
    // fenced, and a fenced re-queue does not count as a drain.
    let current = store.claim_next("w", lease).await.unwrap().unwrap();
    assert_eq!(current.attempt, 7);
    for stale in 1..=6 {
        assert_eq!(
            store.heartbeat(lease_of(stale), lease, None).await.unwrap(),
            HeartbeatOutcome::Lost
        );
        assert!(!store.requeue(lease_of(stale)).await.unwrap());
        assert!(
            !store
                .complete(lease_of(stale), &output(), 1.0, None)
                .await
                .unwrap()
        );
    }
    // A drain of the current claim still does not count.
    assert!(store.requeue(lease_of(7)).await.unwrap());
    // The second attempt that counts lets its lease expire: the job fails as abandoned.
    assert_eq!(
        store.claim_next("w", short).await.unwrap().unwrap().attempt,
        8
    );
    tokio::time::sleep(Duration::from_millis(20)).await;
    assert_eq!(
        store.recover_running(true, max_attempts).await.unwrap(),
        (0, 1)
    );
    let record = store.job(id).await.unwrap().unwrap();
    assert_eq!((record.state, record.attempts), (JobState::Failed, 8));
    assert_eq!(
        record.failure_reason.as_deref(),
        Some("abandoned after 2 attempts that did not finish")
    );
    assert!(store.claim_next("w", lease).await.unwrap().is_none());
}

async fn a_non_finite_progress_is_refused_before_anything_is_written(store: &Store) {
    let id = queue_one(store).await;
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
    let bad = crate::planning::Progress {
        best_cost: Some(f64::INFINITY),
        ..Default::default()
    };
    let err = store
        .complete(lease, &output(), 1.0, Some(&bad))
        .await
        .unwrap_err();
    assert!(
        matches!(err, StoreError::NonFinite(ref m) if m.contains("progress.best_cost")),
        "{err}"
    );
    assert_eq!(
        store.job(id).await.unwrap().unwrap().state,
        JobState::Running
    );
    assert!(store.stored_plan(id).await.unwrap().is_none());
}

async fn the_energy_dashboard_view_aggregates_succeeded_jobs(store: &Store) {
    for owner in ["a", "b"] {
        let id = queue_one(store).await;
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
        assert!(store.complete(lease, &output(), 2.0, None).await.unwrap());
    }
    let all = store
        .energy_aggregate(&EnergyWindow::default())
        .await
        .unwrap();
    let energy = plan_record().result.plan.energy;
    assert_eq!(all.jobs, 2);
    assert!((all.total_energy_j - 2.0 * energy.total_j()).abs() < 1e-9);
    let arm_fraction = all.arm_fraction.unwrap();
    assert!((arm_fraction - energy.arm_j / energy.total_j()).abs() < 1e-12);
    assert_eq!(all.mean_saving, None);
    let demo = EnergyWindow {
        planner: Some("other".into()),
        ..EnergyWindow::default()
    };
    assert_eq!(store.energy_aggregate(&demo).await.unwrap().jobs, 0);
}

fn new_job(key: Option<&str>, body_hash: &str, owner: Option<&str>) -> NewJob {
    NewJob {
        id: JobId::new(),
        document: r#"{"tasks":[{"x_m":1.0,"y_m":0.0}]}"#.into(),
        seed: 7,
        planner: "demo".into(),
        idempotency_key: key.map(str::to_string),
        body_hash: body_hash.into(),
        owner: owner.map(str::to_string),
    }
}

async fn a_cancel_of_a_queued_job_ends_it_and_of_a_running_one_flags_it(store: &Store) {
    let queued = queue_one(store).await;
    let running = queue_one(store).await;
    // The oldest job is claimed first: cancel the second while it waits, after claiming.
    let claim = store
        .claim_next("a", Duration::from_secs(30))
        .await
        .unwrap()
        .unwrap();
    assert_eq!(claim.id, queued);
    let CancelOutcome::Requested(r) = store.request_cancel(queued).await.unwrap() else {
        panic!("a running job is flagged");
    };
    assert!(r.cancel_requested);
    assert_eq!(r.state, JobState::Running);
    let lease = Lease {
        id: queued,
        attempt: 1,
        owner: "a",
    };
    assert_eq!(
        store
            .heartbeat(lease, Duration::from_secs(30), None)
            .await
            .unwrap(),
        HeartbeatOutcome::Owned {
            cancel_requested: true
        }
    );
    let CancelOutcome::Cancelled(c) = store.request_cancel(running).await.unwrap() else {
        panic!("a queued job is cancelled at once");
    };
    assert_eq!(c.state, JobState::Cancelled);
    assert!(matches!(
        store.request_cancel(running).await.unwrap(),
        CancelOutcome::AlreadyFinished(_)
    ));
    assert_eq!(
        store.request_cancel(JobId::new()).await.unwrap(),
        CancelOutcome::NotFound
    );
    assert!(
        store
            .claim_next("a", Duration::from_secs(30))
            .await
            .unwrap()
            .is_none()
    );
}

async fn idempotency_keys_replay_the_same_body_and_refuse_another(store: &Store) {
    let first = new_job(Some("k-1"), "h1", Some("alice"));
    let SubmitOutcome::Created(created) = store.submit_job(first.clone(), 10).await.unwrap() else {
        panic!("created");
    };
    let again = new_job(Some("k-1"), "h1", Some("alice"));
    assert_eq!(
        store.submit_job(again, 10).await.unwrap(),
        SubmitOutcome::Replayed(created.clone())
    );
    let other_body = new_job(Some("k-1"), "h2", Some("alice"));
    assert_eq!(
        store.submit_job(other_body, 10).await.unwrap(),
        SubmitOutcome::KeyConflict { existing: first.id }
    );
    let other_owner = new_job(Some("k-1"), "h1", Some("bob"));
    assert_eq!(
        store.submit_job(other_owner, 10).await.unwrap(),
        SubmitOutcome::KeyOfAnotherOwner
    );
    assert_eq!(
        store
            .submit_job(new_job(None, "h3", None), 1)
            .await
            .unwrap(),
        SubmitOutcome::QueueFull { depth: 1 }
    );
    assert_eq!(store.queue_depth().await.unwrap(), 1);
}

async fn listing_filters_by_state_and_owner_newest_first(store: &Store) {
    let mut ids = Vec::new();
    for owner in ["alice", "bob", "alice"] {
        let job = new_job(None, "h", Some(owner));
        ids.push(job.id);
        store.submit_job(job, 10).await.unwrap();
    }
    store.request_cancel(ids[0]).await.unwrap();
    let all = store
        .list_jobs(&JobFilter {
            limit: 10,
            ..JobFilter::default()
        })
        .await
        .unwrap();
    let listed: Vec<JobId> = all.iter().map(|r| r.id).collect();
    assert_eq!(listed, vec![ids[2], ids[1], ids[0]]);
    let alice_queued = store
        .list_jobs(&JobFilter {
            state: Some(JobState::Queued),
            owner: Some("alice".into()),
            limit: 10,
            ..JobFilter::default()
        })
        .await
        .unwrap();
    assert_eq!(alice_queued.len(), 1);
    assert_eq!(alice_queued[0].id, ids[2]);
    let page = store
        .list_jobs(&JobFilter {
            before_id: Some(ids[2]),
            limit: 1,
            ..JobFilter::default()
        })
        .await
        .unwrap();
    assert_eq!(page.len(), 1);
    assert_eq!(page[0].id, ids[1]);
    let by_state = store.jobs_by_state().await.unwrap();
    assert!(by_state.contains(&(JobState::Queued, 2)));
    assert!(by_state.contains(&(JobState::Cancelled, 1)));
    assert!(by_state.contains(&(JobState::Failed, 0)));
}

async fn seeds_are_stored_bit_for_bit(store: &Store) {
    for seed in [0, 1, i64::MAX as u64, 1 << 63, u64::MAX] {
        let mut job = new_job(None, "h", None);
        job.seed = seed;
        let id = job.id;
        store.submit_job(job, 100).await.unwrap();
        assert_eq!(store.job(id).await.unwrap().unwrap().seed, seed);
    }
}

async fn concurrent_claimers_never_take_the_same_job(store: &Store) {
    let mut ids = Vec::new();
    for _ in 0..24 {
        ids.push(queue_one(store).await);
    }
    // Four claimers, as four replicas would, each claiming until the queue is empty.
    let claimers = (0..4).map(|k| {
        let store = store.clone();
        tokio::spawn(async move {
            let owner = format!("replica-{k}");
            let mut mine = Vec::new();
            while let Some(claim) = store
                .claim_next(&owner, Duration::from_secs(30))
                .await
                .unwrap()
            {
                let lease = Lease {
                    id: claim.id,
                    attempt: claim.attempt,
                    owner: &owner,
                };
                assert!(store.complete(lease, &output(), 0.1, None).await.unwrap());
                mine.push(claim.id);
            }
            mine
        })
    });
    let mut claimed = Vec::new();
    for c in claimers.collect::<Vec<_>>() {
        claimed.extend(c.await.unwrap());
    }
    claimed.sort();
    ids.sort();
    assert_eq!(claimed, ids, "every job claimed exactly once");
    for id in ids {
        assert_eq!(store.job(id).await.unwrap().unwrap().attempts, 1);
    }
}

async fn concurrent_submissions_with_shared_idempotency_keys_create_each_job_once(store: &Store) {
    // 40 submissions at once: 10 keys, 4 identical bodies each (retries of one client).
    let tasks: Vec<_> = (0..40)
        .map(|i| {
            let store = store.clone();
            tokio::spawn(async move {
                let key = format!("key-{}", i % 10);
                let outcome = store
                    .submit_job(new_job(Some(&key), "same body", None), 1000)
                    .await
                    .unwrap();
                (key, outcome)
            })
        })
        .collect();
    let mut created = std::collections::BTreeMap::new();
    let mut replayed = Vec::new();
    for t in tasks {
        match t.await.unwrap() {
            (key, SubmitOutcome::Created(r)) => assert!(created.insert(key, r.id).is_none()),
            (key, SubmitOutcome::Replayed(r)) => replayed.push((key, r.id)),
            (_, other) => panic!("{other:?}"),
        }
    }
    assert_eq!(created.len(), 10, "one job per key");
    assert_eq!(replayed.len(), 30);
    for (key, id) in replayed {
        assert_eq!(created[&key], id, "a replay returns the job of its key");
    }
    assert_eq!(store.queue_depth().await.unwrap(), 10);
}

#[tokio::test]
async fn on_sqlite_concurrent_submissions_share_commits_and_respect_the_capacity_exactly() {
    let db = TestDatabase::sqlite();
    let store = Store::open(db.url(), 2).await.unwrap();
    let tasks: Vec<_> = (0..30)
        .map(|_| {
            let store = store.clone();
            tokio::spawn(async move { store.submit_job(new_job(None, "h", None), 20).await })
        })
        .collect();
    let mut created = 0;
    let mut full = 0;
    for t in tasks {
        match t.await.unwrap().unwrap() {
            SubmitOutcome::Created(_) => created += 1,
            SubmitOutcome::QueueFull { depth } => {
                assert_eq!(depth, 20);
                full += 1
            }
            other => panic!("{other:?}"),
        }
    }
    assert_eq!((created, full), (20, 10));
    assert_eq!(store.queue_depth().await.unwrap(), 20);
    store.close().await;
}

async fn a_failing_submission_does_not_fail_the_others_submitted_with_it(store: &Store) {
    let first = new_job(None, "h", None);
    store.submit_job(first.clone(), 100).await.unwrap();
    // The same id again breaks the primary key; it is sent amid five good submissions.
    let mut jobs: Vec<NewJob> = (0..5).map(|_| new_job(None, "h", None)).collect();
    jobs.insert(2, first.clone());
    let tasks: Vec<_> = jobs
        .into_iter()
        .map(|job| {
            let store = store.clone();
            tokio::spawn(async move { (job.id, store.submit_job(job, 100).await) })
        })
        .collect();
    for t in tasks {
        let (id, outcome) = t.await.unwrap();
        if id == first.id {
            assert!(
                matches!(outcome, Err(StoreError::Database(_))),
                "{outcome:?}"
            );
        } else {
            assert!(
                matches!(outcome, Ok(SubmitOutcome::Created(_))),
                "{outcome:?}"
            );
        }
    }
    assert_eq!(store.queue_depth().await.unwrap(), 6);
}
