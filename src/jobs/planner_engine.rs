//! The real engine behind the service: job documents validated into [`crate::job::Job`],
//! planned by the benchmark planner (5.1) or the two-stage optimizer (Chapter 4), with
//! progress and cooperative cancellation bridged to the service's [`PlanContext`], and the
//! plots and plan model of every plan rendered as [`super::artifacts`] on the same thread.

use super::artifacts::{PlanFiles, artifacts};
use super::engine::{
    EnergySummary, EngineRejection, JobLimits, PlanContext, PlanEngine, PlanFailure, PlanOutput,
    Progress, ValidatedJob,
};
use super::trajectory::TrajectoryTable;
use crate::job::{Job, JobError, PlannerKind};
use crate::planning::{Plan, PlanControl, PlanError, ProgressSink, plan_benchmark, plan_optimized};
use crate::validation::{FieldError, ValidationErrors};
use serde_json::Value;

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

/// Check that a JSON value holds only finite numbers (serde_json writes NaN as `null`,
/// which would silently store a hole).
fn all_finite(v: &Value) -> bool {
    match v {
        Value::Number(n) => n.as_f64().is_some_and(f64::is_finite),
        Value::Array(a) => a.iter().all(all_finite),
        Value::Object(o) => o.values().all(all_finite),
        _ => true,
    }
}

/// Whether every number of the plan that the resource carries is finite (serde_json would
/// write NaN as `null`, so this is checked on the typed plan, before serialisation).
fn plan_is_finite(plan: &Plan) -> bool {
    let e = plan.energy;
    [
        e.arm_j,
        e.platform_j,
        plan.wheel_path_m,
        plan.centre_path_m,
        plan.duration_s,
    ]
    .iter()
    .all(|x| x.is_finite())
        && plan.segments.iter().all(|s| {
            [
                s.start_s,
                s.duration_s,
                s.energy.arm_j,
                s.energy.platform_j,
                s.lower_bound_j,
            ]
            .iter()
            .all(|x| x.is_finite())
        })
        && plan.stops.iter().all(|s| {
            s.platform
                .iter()
                .chain(s.q_start.iter())
                .all(|x| x.is_finite())
        })
}

/// The plan resource: everything but the samples (served by the trajectory endpoint).
fn plan_resource(plan: &Plan) -> Result<Value, PlanFailure> {
    if !plan_is_finite(plan) {
        return Err(PlanFailure::Internal(
            "plan contains non-finite numbers".into(),
        ));
    }
    let mut v = serde_json::to_value(plan).map_err(|e| PlanFailure::Internal(e.to_string()))?;
    if let Some(o) = v.as_object_mut() {
        o.remove("samples");
        o.insert(
            "summary".into(),
            serde_json::to_value(plan.summary()).unwrap_or(Value::Null),
        );
    }
    Ok(v)
}

/// Forwards optimizer progress to the service and trips the optimizer's cancel token when
/// the service cancels the job (checked after every iteration of every run).
struct Bridge<'a> {
    ctx: &'a PlanContext,
    token: &'a crate::optimize::CancelToken,
}

impl ProgressSink for Bridge<'_> {
    fn report(&self, p: &crate::planning::Progress) {
        if let Some(reason) = self.ctx.cancel_token().reason() {
            self.token.cancel(match reason {
                super::engine::CancelReason::User => crate::optimize::CancelReason::User,
                super::engine::CancelReason::TimeBudget => {
                    crate::optimize::CancelReason::TimeBudget
                }
                super::engine::CancelReason::Shutdown => crate::optimize::CancelReason::Shutdown,
                super::engine::CancelReason::LeaseLost => crate::optimize::CancelReason::LeaseLost,
            });
        }
        let stage = match p.stage {
            crate::planning::Stage::Planning => "planning",
            crate::planning::Stage::StopOptimization => "stop_optimization",
            crate::planning::Stage::SegmentOptimization => "segment_optimization",
        };
        self.ctx.report(Progress {
            stage: stage.into(),
            segment: p.segment,
            segments: p.segments,
            iteration: p.iteration,
            best_cost: p.best_cost,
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
        let document: Value =
            serde_json::from_str(text).map_err(|e| EngineRejection::Malformed(e.to_string()))?;
        let planner = match job.planner().kind() {
            PlannerKind::Benchmark => "benchmark",
            PlannerKind::Optimized => "optimized",
        };
        Ok(ValidatedJob {
            document,
            seed: job.planner().seed(),
            planner: planner.into(),
        })
    }

    fn plan(&self, job: &ValidatedJob, ctx: &PlanContext) -> Result<PlanOutput, PlanFailure> {
        let job = self
            .parse(&job.document.to_string())
            .map_err(|e| PlanFailure::Internal(format!("stored job no longer valid: {e}")))?;
        ctx.report(Progress {
            stage: "planning".into(),
            ..Progress::default()
        });
        let (plan, optimized) = match job.planner().kind() {
            PlannerKind::Benchmark => (plan_benchmark(&job).map_err(failure)?, None),
            PlannerKind::Optimized => {
                let token = crate::optimize::CancelToken::new();
                let bridge = Bridge { ctx, token: &token };
                let control = PlanControl {
                    cancel: Some(&token),
                    progress: Some(&bridge),
                };
                let out = plan_optimized(&job, control).map_err(failure)?;
                (out.plan, Some((out.history, out.benchmark)))
            }
        };
        if ctx.cancelled() {
            return Err(PlanFailure::Cancelled);
        }
        if !plan.feasible {
            return Err(PlanFailure::Infeasible {
                reason: plan.feasibility.describe(),
            });
        }
        let history = match &optimized {
            Some((history, _)) => {
                serde_json::to_value(history).map_err(|e| PlanFailure::Internal(e.to_string()))?
            }
            None => serde_json::json!({"stage1": [], "segments": []}),
        };
        if !all_finite(&history) {
            return Err(PlanFailure::Internal(
                "history contains non-finite numbers".into(),
            ));
        }
        let energy = EnergySummary {
            total_j: plan.energy.total_j(),
            arm_j: plan.energy.arm_j,
            platform_j: plan.energy.platform_j,
            benchmark_j: plan
                .optimization
                .as_ref()
                .and_then(|o| o.benchmark_energy_j),
            saving: plan.optimization.as_ref().and_then(|o| o.saving),
        };
        let plan_json = plan_resource(&plan)?;
        let artifacts = artifacts(&PlanFiles {
            job: &job,
            plan: &plan,
            benchmark: optimized.as_ref().and_then(|(_, b)| b.as_ref()),
            history: optimized.as_ref().map(|(h, _)| h),
        })?;
        Ok(PlanOutput {
            plan: plan_json,
            trajectory: TrajectoryTable::from_samples(&plan.samples),
            history,
            energy,
            artifacts,
        })
    }
}
