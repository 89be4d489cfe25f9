//! The real engine behind the service: job documents validated into [`crate::job::Job`]
//! once, stored as the job's canonical document, and planned by [`crate::planning::plan`]
//! (the benchmark planner of 5.1 or the two-stage optimizer of Chapter 4), reporting progress
//! to the service and stopping on its cancel token through the job's [`PlanContext`].

use super::engine::{
    EngineRejection, MalformedBody, PlanContext, PlanEngine, PlanFailure, ServiceLimits,
    ValidatedJob,
};
use crate::job::{Job, JobDocument, JobError, PlannerKind};
use crate::planning::PlanError;
use crate::render::PlanRecord;
use crate::validation::{FieldError, ValidationErrors};
use serde::Deserialize;

/// The planning engine of `mmplan serve`.
#[derive(Debug, Clone)]
pub struct PlannerEngine {
    limits: crate::job::JobLimits,
}

impl PlannerEngine {
    pub fn new(limits: ServiceLimits) -> Self {
        PlannerEngine {
            limits: crate::job::JobLimits {
                max_tasks: limits.max_tasks,
                ..crate::job::JobLimits::default()
            },
        }
    }

    fn parse(&self, text: &str) -> Result<Job, EngineRejection> {
        Job::from_json_str(text, &self.limits).map_err(|e| match e {
            JobError::Syntax {
                message,
                line,
                column,
            } => EngineRejection::Malformed(MalformedBody::at(message, line, column)),
            // JSON of the wrong shape breaks a rule of the field it names.
            JobError::Malformed { path, message, .. } => {
                EngineRejection::Invalid(ValidationErrors(vec![FieldError {
                    field: path,
                    rule: message,
                }]))
            }
            JobError::Invalid(errors) => EngineRejection::Invalid(errors),
        })
    }
}

fn failure(e: PlanError) -> PlanFailure {
    match e {
        PlanError::Cancelled => PlanFailure::Cancelled,
        e @ PlanError::TimeBudget(_) => PlanFailure::TimeBudgetExceeded(e.to_string()),
        other => PlanFailure::Infeasible {
            reason: other.to_string(),
            failure: other.failure().map(Box::new),
        },
    }
}

impl PlanEngine for PlannerEngine {
    fn validate(&self, body: &[u8]) -> Result<ValidatedJob, EngineRejection> {
        let text = std::str::from_utf8(body)
            .map_err(|e| EngineRejection::Malformed(MalformedBody::not_utf8(body, e)))?;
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
        let result = crate::planning::plan(&job, ctx.control()).map_err(failure)?;
        if ctx.cancelled() {
            return Err(PlanFailure::Cancelled);
        }
        if !result.plan.feasible {
            return Err(PlanFailure::Infeasible {
                reason: result.plan.feasibility.describe(),
                failure: result.plan.feasibility.failure().map(Box::new),
            });
        }
        Ok(PlanRecord { job, result })
    }
}
