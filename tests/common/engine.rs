//! `TestEngine`: a deterministic **test double** of the planner. Its job document is
//! `{"tasks": [[x_m, y_m], ...], "seed": 1, "iterations": 3, "sleep_ms": 0,
//!   "panic": false, "infeasible": false, "nan": false, "validate_sleep_ms": 0}` (unknown
//! fields rejected). It "plans" straight lines through the tasks (a synthetic record of thesis
//! case 1's job, see `tests/support/demo_engine.rs`), reports one progress event per
//! iteration, checks the cancel token each iteration, and can be told to sleep, panic, fail or
//! emit NaN, or to take `validate_sleep_ms` to accept the document (a slow request).

use super::demo_engine::{record_job, record_of, straight_line_trajectory};
use mmplan::job::Job;
use mmplan::planning::{FailureKind, JobFailure, Progress, Stage};
use mmplan::render::PlanRecord;
use mmplan::runner::engine::{EngineRejection, PlanContext, PlanEngine, PlanFailure, ValidatedJob};
use mmplan::validation::{ValidationErrors, Validator};
use serde::{Deserialize, Serialize};
use std::time::Duration;

pub const MAX_TASKS: usize = 8;
/// Tasks farther than this from the origin are "unreachable".
pub const REACH_M: f64 = 100.0;

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TestJob {
    tasks: Vec<[f64; 2]>,
    #[serde(default)]
    seed: u64,
    #[serde(default = "three")]
    iterations: u32,
    #[serde(default)]
    sleep_ms: u64,
    #[serde(default)]
    panic: bool,
    #[serde(default)]
    infeasible: bool,
    #[serde(default)]
    nan: bool,
    #[serde(default, skip_serializing_if = "is_zero")]
    validate_sleep_ms: u64,
}

fn is_zero(ms: &u64) -> bool {
    *ms == 0
}

fn three() -> u32 {
    3
}

pub struct TestEngine;

impl PlanEngine for TestEngine {
    fn validate(&self, body: &[u8]) -> Result<ValidatedJob, EngineRejection> {
        let value: serde_json::Value =
            serde_json::from_slice(body).map_err(|e| EngineRejection::Malformed(e.into()))?;
        let job: TestJob = serde_json::from_value(value).map_err(|e| {
            let mut v = Validator::new();
            v.fail("$", e.to_string());
            EngineRejection::Invalid(ValidationErrors(v.into_errors()))
        })?;
        let mut v = Validator::new();
        v.check(!job.tasks.is_empty(), "tasks", "must not be empty");
        v.check(
            job.tasks.len() <= MAX_TASKS,
            "tasks",
            format!("must have at most {MAX_TASKS} tasks"),
        );
        for (i, t) in job.tasks.iter().enumerate() {
            if v.all_finite(&format!("tasks[{i}]"), t) {
                v.check(
                    t[0].hypot(t[1]) <= REACH_M,
                    format!("tasks[{i}]"),
                    "must be reachable (within 100 m)",
                );
            }
        }
        v.check(
            job.iterations <= 10_000,
            "iterations",
            "must be at most 10000",
        );
        v.finish(()).map_err(EngineRejection::Invalid)?;
        std::thread::sleep(Duration::from_millis(job.validate_sleep_ms));
        Ok(ValidatedJob {
            seed: job.seed,
            document: serde_json::to_string(&job).unwrap().into(),
            planner: "test".into(),
        })
    }

    fn plan(&self, job: &ValidatedJob, ctx: &PlanContext) -> Result<PlanRecord, PlanFailure> {
        let doc: TestJob = serde_json::from_str(&job.document).unwrap();
        for iteration in 1..=u64::from(doc.iterations) {
            if ctx.cancelled() {
                return Err(PlanFailure::Cancelled);
            }
            std::thread::sleep(Duration::from_millis(doc.sleep_ms));
            ctx.report(&Progress {
                stage: Stage::SegmentOptimization,
                segment: Some(1),
                segments: Some(doc.tasks.len() as u32),
                iteration,
                best_cost: Some(10.0 + 1.0 / iteration as f64),
                evaluations: iteration,
            });
        }
        if doc.panic {
            panic!("test engine told to panic");
        }
        if doc.infeasible {
            return Err(
                JobFailure::new(FailureKind::InfeasiblePlan, "tasks[0] cannot be reached").into(),
            );
        }
        let mut record = record_of(&straight_line_trajectory(&doc.tasks, 0.25), job.seed);
        if doc.nan {
            record.result.plan.samples[0].q[2] = f64::NAN;
        }
        Ok(record)
    }

    /// Every record of this engine belongs to the one synthetic job.
    fn stored_job(&self, _document: &str) -> Result<Job, String> {
        Ok(record_job())
    }
}
