//! The job's way through the service, counted: a submitted document is parsed and validated
//! once on submission, stored once (as its canonical text; the plan record refers to it), and
//! parsed once more where it is planned; downloads of a job planned by this process are
//! rendered from the record the planner made, and another process (a replica, or this one
//! after a restart) joins the stored document with the stored record once.

use crate::common;

use common::spawn_app_with_engine;
use mmplan::config::ServeArgs;
use mmplan::job::Job;
use mmplan::render::{PlanRecord, gunzip};
use mmplan::runner::engine::{
    EngineRejection, PlanContext, PlanEngine, PlanFailure, ServiceLimits, ValidatedJob,
};
use mmplan::runner::planner_engine::PlannerEngine;
use serde_json::Value;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Duration;

/// The real engine, counting the calls that parse a job document: each of them parses it
/// exactly once.
struct Counting {
    inner: PlannerEngine,
    validations: AtomicUsize,
    plans: AtomicUsize,
    stored_jobs: AtomicUsize,
}

impl Counting {
    fn new(limits: ServiceLimits) -> Arc<Self> {
        Arc::new(Counting {
            inner: PlannerEngine::new(limits).with_reach_maps(crate::shared_maps::maps().clone()),
            validations: AtomicUsize::new(0),
            plans: AtomicUsize::new(0),
            stored_jobs: AtomicUsize::new(0),
        })
    }

    fn counts(&self) -> [usize; 3] {
        [
            self.validations.load(Ordering::SeqCst),
            self.plans.load(Ordering::SeqCst),
            self.stored_jobs.load(Ordering::SeqCst),
        ]
    }
}

impl PlanEngine for Counting {
    fn validate(&self, body: &[u8]) -> Result<ValidatedJob, EngineRejection> {
        self.validations.fetch_add(1, Ordering::SeqCst);
        self.inner.validate(body)
    }

    fn plan(&self, job: &ValidatedJob, ctx: &PlanContext) -> Result<PlanRecord, PlanFailure> {
        self.plans.fetch_add(1, Ordering::SeqCst);
        self.inner.plan(job, ctx)
    }

    fn stored_job(&self, document: &str) -> Result<Job, String> {
        self.stored_jobs.fetch_add(1, Ordering::SeqCst);
        self.inner.stored_job(document)
    }
}

fn case1_benchmark() -> Value {
    let path = format!("{}/examples/thesis-case1.json", env!("CARGO_MANIFEST_DIR"));
    let mut doc: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    doc["planner"]["kind"] = "benchmark".into();
    doc
}

const DOWNLOADS: [&str; 4] = ["plan", "trajectory", "history", "plots/top-view.svg"];

#[tokio::test]
async fn a_job_is_parsed_twice_validated_once_after_submission_and_stored_once() {
    let engine = Counting::new(ServiceLimits {
        max_tasks: 64,
        time_budget: Duration::from_secs(60),
    });
    let shared = engine.clone();
    let app = spawn_app_with_engine(move |_| shared, |_| {}).await;
    let id = app.submit_ok(&case1_benchmark()).await;
    let end = app.wait_for_end(&id, Duration::from_secs(120)).await;
    assert_eq!(end["state"], "succeeded", "{end}");
    for name in DOWNLOADS {
        app.get_text(&format!("/v1/jobs/{id}/{name}")).await;
    }
    // Submission: one parse and validation. Planning: one parse and validation. Downloads
    // of the job planned here: none.
    assert_eq!(engine.counts(), [1, 1, 0]);

    if app.database_url.starts_with("sqlite:") {
        let pool = sqlx::SqlitePool::connect(&app.database_url).await.unwrap();
        let document: String = sqlx::query_scalar("SELECT document FROM jobs WHERE id = $1")
            .bind(&id)
            .fetch_one(&pool)
            .await
            .unwrap();
        let canonical = Job::from_json_str(&document, &mmplan::job::JobLimits::NONE)
            .unwrap()
            .canonical_text();
        assert_eq!(
            document, &*canonical,
            "the stored document is the canonical text"
        );
        let record: Vec<u8> =
            sqlx::query_scalar("SELECT record_gzip FROM plan_records WHERE job_id = $1")
                .bind(&id)
                .fetch_one(&pool)
                .await
                .unwrap();
        let record: Value = serde_json::from_slice(&gunzip(&record).unwrap()).unwrap();
        let keys: Vec<&String> = record.as_object().unwrap().keys().collect();
        assert_eq!(keys, ["result"], "the record holds no copy of the job");
        pool.close().await;
    }

    // Another process on the same database: the stored document is joined with the stored
    // record once, for every representation.
    let other = Counting::new(ServiceLimits {
        max_tasks: 64,
        time_budget: Duration::from_secs(60),
    });
    let mut config = ServeArgs::with("127.0.0.1:0".parse().unwrap(), app.database_url.clone());
    config.concurrent_jobs = Some(0);
    config.rate_limit_per_minute = 0;
    let replica = mmplan::app::Application::build(config, other.clone())
        .await
        .unwrap();
    let address = format!("http://{}", replica.address());
    let stop = replica.shutdown_handle();
    let server = tokio::spawn(replica.run_until_stopped());
    let client = reqwest::Client::new();
    let mut bodies = Vec::new();
    for name in DOWNLOADS {
        let r = client
            .get(format!("{address}/v1/jobs/{id}/{name}"))
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 200, "GET {name} from the replica");
        bodies.push(r.text().await.unwrap());
    }
    assert_eq!(other.counts(), [0, 0, 1]);
    // The same representations as the process that planned the job serves.
    for (name, body) in DOWNLOADS.iter().zip(&bodies) {
        assert_eq!(
            body,
            &app.get_text(&format!("/v1/jobs/{id}/{name}")).await,
            "{name}"
        );
    }
    stop.shutdown();
    server.await.unwrap().unwrap();
}
