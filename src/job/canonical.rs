//! The canonical document of a validated job: every default filled in (the robot too), so
//! that the stored document alone determines the plan, whatever defaults a later version
//! has. Validating the canonical document gives the same job again.

use super::document::{
    EndDoc, JobDocument, ObstacleDoc, PlannerOptionsDoc, StartDoc, TaskDoc, WorkspaceDoc,
};
use super::domain::{BoxObstacle, Job, PlannerOptions, Task, Workspace};
use super::validate::JobLimits;

impl From<&Workspace> for WorkspaceDoc {
    fn from(w: &Workspace) -> Self {
        WorkspaceDoc {
            x_min_m: w.x_min_m,
            x_max_m: w.x_max_m,
            y_min_m: w.y_min_m,
            y_max_m: w.y_max_m,
            wall_height_m: w.wall_height_m,
            wall_thickness_m: w.wall_thickness_m,
        }
    }
}

impl From<&BoxObstacle> for ObstacleDoc {
    fn from(b: &BoxObstacle) -> Self {
        ObstacleDoc {
            center_m: [b.center_xy_m.x, b.center_xy_m.y],
            size_m: [b.size_m.x, b.size_m.y, b.size_m.z],
            yaw_rad: b.yaw_rad,
        }
    }
}

impl From<&Task> for TaskDoc {
    fn from(t: &Task) -> Self {
        TaskDoc {
            position_m: [t.position_m.x, t.position_m.y, t.position_m.z],
            heading_rad: t.heading_rad,
            approach_distance_m: t.approach_distance_m,
            after: Vec::new(),
        }
    }
}

impl From<&PlannerOptions> for PlannerOptionsDoc {
    fn from(p: &PlannerOptions) -> Self {
        PlannerOptionsDoc {
            kind: p.kind,
            seed: p.seed,
            initial: p.initial,
            time_budget_s: p.time_budget_s,
            a_max_m_s2: p.a_max_m_s2,
            samples_per_segment: p.samples_per_segment,
            singularity_margin: p.singularity_margin,
            tipping_margin_n: p.tipping_margin_n,
            clearance_m: p.clearance_m,
            benchmark_safe_distance_m: p.benchmark_safe_distance_m,
            max_iterations: p.max_iterations,
            speed_shaping: p.speed_shaping,
            stage1_cost: Some(p.stage1_cost),
            cycle_time_s: p.cycle_time_s,
            objective: p.objective,
            on_time_budget: p.on_time_budget,
            pareto_points: p.pareto_points,
            order: p.order,
            durations: p.durations,
        }
    }
}

impl JobLimits {
    /// No limit: for documents that passed a service's limits when they were submitted.
    pub const NONE: JobLimits = JobLimits {
        max_tasks: usize::MAX,
        max_obstacles: usize::MAX,
    };
}

impl Job {
    /// The canonical document as text: the text a service stores (once) and hashes to
    /// recognise an idempotent replay. Object keys are in lexical order (the order of
    /// serde_json's maps), so equal documents give equal text whatever the order of the
    /// fields of the types.
    pub fn canonical_text(&self) -> std::sync::Arc<str> {
        serde_json::to_value(self.document())
            .expect("a job document serialises")
            .to_string()
            .into()
    }

    /// The canonical document of this job (defaults filled in, the robot written out).
    pub fn document(&self) -> JobDocument {
        let start = self.start_platform;
        JobDocument {
            workspace: (&self.workspace).into(),
            obstacles: self.obstacles.iter().map(Into::into).collect(),
            start: StartDoc {
                x_m: start.x,
                y_m: start.y,
                theta_rad: start.z,
            },
            tasks: self
                .tasks
                .iter()
                .enumerate()
                .map(|(i, t)| TaskDoc {
                    after: self.precedence.after(i).to_vec(),
                    ..t.into()
                })
                .collect(),
            end: self.end_platform.map(|e| EndDoc {
                x_m: e.x,
                y_m: e.y,
                theta_rad: e.z,
            }),
            robot: Some(self.robot.spec.clone()),
            planner: (&self.planner).into(),
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::job::{Job, JobDocument, JobLimits};

    fn canonical_of(text: &str) -> JobDocument {
        Job::from_json_str(text, &JobLimits::default())
            .unwrap()
            .document()
    }

    #[test]
    fn the_canonical_document_fills_in_every_default_and_validates_to_the_same_job() {
        for text in [
            include_str!("../../examples/thesis-case1.json"),
            include_str!("../../examples/thesis-case6.json"),
        ] {
            let canonical = canonical_of(text);
            assert!(canonical.robot.is_some(), "the robot is written out");
            let again = canonical_of(&serde_json::to_string(&canonical).unwrap());
            assert_eq!(again, canonical);
        }
    }

    #[test]
    fn a_minimal_document_gets_the_documented_defaults() {
        let text = r#"{
            "workspace": {"x_min_m": 0, "x_max_m": 4, "y_min_m": 0, "y_max_m": 3,
                          "wall_height_m": 0.5},
            "start": {"x_m": 2, "y_m": 1.5, "theta_rad": 0},
            "tasks": [{"position_m": [2, 3.1, 0.6], "heading_rad": 1.5707963267948966}]
        }"#;
        let canonical = canonical_of(text);
        assert_eq!(canonical.workspace.wall_thickness_m, 0.1);
        assert_eq!(canonical.tasks[0].approach_distance_m, 0.1);
        assert_eq!(canonical.planner.samples_per_segment, 101);
        assert_eq!(canonical.planner.max_iterations, 400);
        assert_eq!(
            canonical.robot.as_ref().unwrap(),
            &crate::robot::RobotModel::vincitech().spec
        );
    }
}
