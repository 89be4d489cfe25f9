//! The real engine behind the service: job documents validated into [`crate::job::Job`]
//! once, stored as the job's canonical document, and planned by [`crate::planning::plan`]
//! (the benchmark planner of 5.1 or the two-stage optimizer of Chapter 4), reporting progress
//! to the service and stopping on its cancel token through the job's [`PlanContext`].

use super::engine::{
    EngineRejection, MalformedBody, PlanContext, PlanEngine, PlanFailure, ServiceLimits,
    ValidatedJob,
};
use crate::job::{Job, JobError, JobLimits, PlannerKind};
use crate::planning::{FailureKind, JobFailure, PlanControl, PlanError, ReachMaps};
use crate::render::PlanRecord;
use crate::robot::ModelRegistry;
use crate::validation::{FieldError, ValidationErrors};
use std::sync::Arc;

/// The planning engine of `mmplan serve`. Robot models are shared by their document
/// between the jobs it validates and plans, and the slices of their reachability maps
/// between the jobs it plans.
#[derive(Debug, Clone)]
pub struct PlannerEngine {
    limits: crate::job::JobLimits,
    models: ModelRegistry,
    reach: Arc<ReachMaps>,
}

impl PlannerEngine {
    pub fn new(limits: ServiceLimits) -> Self {
        PlannerEngine {
            limits: crate::job::JobLimits {
                max_tasks: limits.max_tasks,
                ..crate::job::JobLimits::default()
            },
            models: ModelRegistry::default(),
            reach: Arc::default(),
        }
    }

    /// The same engine planning with the slices of `reach`, shared with whoever else holds
    /// them (for example another engine of the same process).
    pub fn with_reach_maps(mut self, reach: Arc<ReachMaps>) -> Self {
        self.reach = reach;
        self
    }

    /// The reachability maps the engine plans with.
    pub fn reach_maps(&self) -> &Arc<ReachMaps> {
        &self.reach
    }

    fn parse(&self, text: &str) -> Result<Job, EngineRejection> {
        Job::from_json_str_with(text, &self.limits, &self.models).map_err(|e| match e {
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
    match e.failure() {
        Some(failure) => failure.into(),
        None => PlanFailure::Cancelled,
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
            document: job.canonical_text(),
            seed: job.planner().seed(),
            planner: planner.into(),
        })
    }

    fn plan(&self, job: &ValidatedJob, ctx: &PlanContext) -> Result<PlanRecord, PlanFailure> {
        // The canonical document passed validation (and this service's limits) on submission.
        let job = self
            .stored_job(&job.document)
            .map_err(|e| PlanFailure::internal(format!("stored job no longer valid: {e}")))?;
        let control = PlanControl {
            reach: Some(&self.reach),
            ..ctx.control()
        };
        let result = crate::planning::plan(&job, control).map_err(failure)?;
        if ctx.cancelled() {
            return Err(PlanFailure::Cancelled);
        }
        if !result.plan.feasible {
            let report = &result.plan.feasibility;
            let failure = report
                .failure()
                .unwrap_or_else(|| JobFailure::new(FailureKind::InfeasiblePlan, report.describe()));
            return Err(failure.into());
        }
        Ok(PlanRecord { job, result })
    }

    fn stored_job(&self, document: &str) -> Result<Job, String> {
        Job::from_json_str_with(document, &JobLimits::NONE, &self.models).map_err(|e| e.to_string())
    }
}
