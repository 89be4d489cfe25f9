//! The real engine behind the service: job documents validated into [`crate::job::Job`]
//! once, stored as the job's canonical document, and planned by [`crate::planning::plan`]
//! (the benchmark planner of 5.1 or the two-stage optimizer of Chapter 4), with progress and
//! cooperative cancellation bridged to the service's [`PlanContext`].

use super::engine::{
    EngineRejection, JobLimits, PlanContext, PlanEngine, PlanFailure, Progress, ValidatedJob,
};
use crate::job::{Job, JobDocument, JobError, PlannerKind};
use crate::planning::{PlanControl, PlanError, ProgressSink};
use crate::render::PlanRecord;
use crate::validation::{FieldError, ValidationErrors};
use serde::Deserialize;

/// The planning engine of `mmplan serve`.
#[derive(Debug, Clone)]
pub struct PlannerEngine {
    limits: crate::job::JobLimits,
}

impl PlannerEngine {
    pub fn new(limits: JobLimits) -> Self {
        PlannerEngine {
            limits: crate::job::JobLimits {
                max_tasks: limits.max_tasks,
                ..crate::job::JobLimits::default()
            },
        }
    }

    fn parse(&self, text: &str) -> Result<Job, EngineRejection> {
        Job::from_json_str(text, &self.limits).map_err(|e| match e {
            JobError::Invalid(errors) => EngineRejection::Invalid(errors),
            JobError::Malformed { path, message, .. } if !path.is_empty() && path != "." => {
                // A value of the wrong type is a rule broken by a field: name it.
                EngineRejection::Invalid(ValidationErrors(vec![FieldError {
                    field: path,
                    rule: message,
                }]))
            }
            other => EngineRejection::Malformed(other.to_string()),
        })
    }
}

/// Forwards optimizer progress to the service and trips the optimizer's cancel token when
/// the service cancels the job (checked after every iteration of every run).
struct Bridge<'a> {
    ctx: &'a PlanContext,
    token: &'a crate::optimize::CancelToken,
}

impl ProgressSink for Bridge<'_> {
    fn report(&self, p: &crate::planning::Progress) {
        if self.ctx.cancelled() {
            self.token.cancel();
        }
        let stage = if p.stage == 1 {
            "stop_optimization"
        } else {
            "segment_optimization"
        };
        self.ctx.report(Progress {
            stage: stage.into(),
            segment: (p.stage == 2).then_some(p.segment as u32 + 1),
            segments: (p.stage == 2).then_some(p.segments as u32),
            iteration: p.iteration,
            best_cost: (!p.penalized && p.best_cost.is_finite()).then_some(p.best_cost),
            evaluations: p.evaluations,
        });
    }
}

fn failure(e: PlanError) -> PlanFailure {
    match e {
        PlanError::Cancelled => PlanFailure::Cancelled,
        other => PlanFailure::Infeasible {
            reason: other.to_string(),
        },
    }
}

impl PlanEngine for PlannerEngine {
    fn validate(&self, body: &[u8]) -> Result<ValidatedJob, EngineRejection> {
        let text = std::str::from_utf8(body)
            .map_err(|_| EngineRejection::Malformed("body is not UTF-8".into()))?;
        let job = self.parse(text)?;
        let planner = match job.planner().kind() {
            PlannerKind::Benchmark => "benchmark",
            PlannerKind::Optimized => "optimized",
        };
        Ok(ValidatedJob {
            document: serde_json::to_value(job.document()).expect("a job document serialises"),
            seed: job.planner().seed(),
            planner: planner.into(),
        })
    }

    fn plan(&self, job: &ValidatedJob, ctx: &PlanContext) -> Result<PlanRecord, PlanFailure> {
        // The canonical document passed validation (and this service's limits) on submission.
        let stored = |e: String| PlanFailure::Internal(format!("stored job no longer valid: {e}"));
        let document =
            JobDocument::deserialize(&job.document).map_err(|e| stored(e.to_string()))?;
        let job = Job::from_document(document, &crate::job::JobLimits::NONE)
            .map_err(|e| stored(e.to_string()))?;
        ctx.report(Progress {
            stage: "planning".into(),
            ..Progress::default()
        });
        let token = crate::optimize::CancelToken::new();
        let bridge = Bridge { ctx, token: &token };
        let control = PlanControl {
            cancel: Some(&token),
            progress: Some(&bridge),
        };
        let result = crate::planning::plan(&job, control).map_err(failure)?;
        if ctx.cancelled() {
            return Err(PlanFailure::Cancelled);
        }
        if !result.plan.feasible {
            return Err(PlanFailure::Infeasible {
                reason: result.plan.feasibility.describe(),
            });
        }
        Ok(PlanRecord { job, result })
    }
}
