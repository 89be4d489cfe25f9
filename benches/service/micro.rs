//! Benchmarks of the work behind the service's hot requests: `cargo bench --bench service --
//! --micro`.
//! * `validate_case4`: `POST /v1/jobs` validation of thesis case 4 (parse, rules, reach and
//!   start-collision checks), which runs on a blocking thread per submission;
//! * `encode_result_case4`: checking and gzip-compressing a case 4 benchmark plan record for
//!   storage (once per finished job, on its planning thread);
//! * `decode_record_case4`: reading the stored record back (once per job while downloads of
//!   it are cached);
//! * `prepare_trajectory_json_case4`: rendering, hashing and compressing the JSON download
//!   (once per job and format; later downloads come from the cache).

use criterion::Criterion;
use mmplan::render::{PlanRecord, TrajectoryFormat};
use mmplan::runner::engine::{PlanContext, PlanEngine, ServiceLimits};
use mmplan::runner::planner_engine::PlannerEngine;
use mmplan::store::StoredResult;
use std::hint::black_box;
use std::time::Duration;

/// Run the micro benchmarks with criterion's defaults.
pub fn run() {
    let mut c = Criterion::default();
    benches(&mut c);
    c.final_summary();
}

fn benches(c: &mut Criterion) {
    let limits = ServiceLimits {
        max_tasks: 50,
        time_budget: Duration::from_secs(60),
    };
    let engine = PlannerEngine::new(limits);
    let text = std::fs::read_to_string("examples/thesis-case4.json").expect("example job");
    let mut doc: serde_json::Value = serde_json::from_str(&text).unwrap();
    doc["planner"]["kind"] = "benchmark".into();
    let body = serde_json::to_vec(&doc).unwrap();

    c.bench_function("validate_case4", |b| {
        b.iter(|| engine.validate(black_box(&body)).map(|v| v.seed))
    });

    let job = engine.validate(&body).expect("case 4 is valid");
    let output = engine
        .plan(&job, &PlanContext::detached(limits.time_budget))
        .expect("case 4 plans");
    let mut group = c.benchmark_group("per_result");
    group.sample_size(20);
    group.bench_function("encode_result_case4", |b| {
        b.iter(|| StoredResult::encode(black_box(&output)).map(|_| ()))
    });
    let stored = output.encode().expect("the record encodes");
    // A stored record read back: the job rebuilt from its canonical document (robot model
    // shared through the engine) and joined with the decoded result.
    group.bench_function("decode_record_case4", |b| {
        b.iter(|| {
            let job = engine
                .stored_job(black_box(&job.document))
                .expect("the job reads");
            PlanRecord::decode(black_box(&stored.gzip), job).map(|_| ())
        })
    });
    group.bench_function("prepare_trajectory_json_case4", |b| {
        b.iter(|| {
            let body = TrajectoryFormat::Json.render(black_box(&output.result.plan.samples));
            mmplan::http::downloads::download_cache::Prepared::new("application/json", body)
                .weight()
        })
    });
    group.finish();
}
