//! Platform stops for a task from the robot's reachability map, verified in the job's world:
//! the whole task line within the joint limits and above the singularity margin, the arm and
//! the platform at least the clearance away from the walls, obstacles, floor and platform.
//! Where none exists, the reason names the check that blocks the task and by how much.

use super::maps::ReachMaps;
use super::stops::{TaskConfigurationError, TaskMargins, choose_task_configuration};
use crate::collision::{Clearance, CollisionWorld, Object};
use crate::job::Job;
use crate::kinematics::forward_kinematics;
use crate::planning::check::continuous::TIGHTNESS_M;
use crate::planning::error::BlockingCheck;
use crate::robot::RobotData;
use nalgebra::Vector3;

/// Why no stop of the map serves a task, with the amount of the nearest miss.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum NoStop {
    #[error(
        "no platform pose within reach lets the arm follow the task line within its joint limits (task height {height_m:.3} m)"
    )]
    Reach { height_m: f64 },
    #[error(
        "every stop of the reachability map brings the arm within the singularity margin along the task line (best σ_min {best_sigma:.4} where planner.singularity_margin is {margin:.4})"
    )]
    Singularity { best_sigma: f64, margin: f64 },
    #[error(
        "no platform pose within reach is clear of the world: {} where planner.clearance_m requires {required_m:.3} m",
        best_gap(*best_m, object)
    )]
    Platform {
        best_m: f64,
        required_m: f64,
        object: Option<Object>,
    },
    #[error("from every stop of the reachability map that is clear of the world, {0}")]
    Arm(TaskConfigurationError),
}

fn best_gap(best_m: f64, object: &Option<Object>) -> String {
    let what = describe(object);
    if best_m < 0.0 {
        format!("the best still penetrates {what} by {:.3} m", -best_m)
    } else {
        format!("the best leaves {best_m:.3} m to {what}")
    }
}

fn describe(object: &Option<Object>) -> String {
    object.map_or_else(|| "the world".to_string(), |o| o.to_string())
}

impl NoStop {
    /// The check that blocks the task and how far it misses, in the check's unit.
    pub fn blocking(&self) -> (BlockingCheck, f64) {
        match self {
            NoStop::Reach { .. } => (BlockingCheck::Reach, 0.0),
            NoStop::Singularity { best_sigma, margin } => {
                (BlockingCheck::Singularity, margin - best_sigma)
            }
            NoStop::Platform {
                best_m, required_m, ..
            } => (BlockingCheck::Clearance, required_m - best_m),
            NoStop::Arm(e) => e.blocking(),
        }
    }

    /// The error of a plan that fails on this for task `task`.
    pub fn plan_error(&self, task: usize) -> crate::planning::PlanError {
        let (check, amount) = self.blocking();
        crate::planning::PlanError::Blocked {
            task,
            check,
            amount,
            reason: self.to_string(),
        }
    }
}

/// Up to `max` verified stops `[x, y, θ]` for task `task_index`, the most clearance first
/// (ties in the map's grid order); or why there is none.
pub fn map_stops(
    job: &Job,
    maps: &ReachMaps,
    world: &CollisionWorld,
    data: &mut RobotData,
    task_index: usize,
    max: usize,
) -> Result<Vec<Vector3<f64>>, NoStop> {
    let model = job.robot().as_ref();
    let task = &job.tasks()[task_index];
    let margins = TaskMargins::of(job);
    let required_m = margins.clearance_m + TIGHTNESS_M;
    let slices = maps.slices(model, task);
    let mut candidates = Vec::new();
    let mut best_sigma = f64::NEG_INFINITY;
    let mut any_cell = false;
    for slice in &slices {
        for cell in &slice.cells {
            any_cell = true;
            best_sigma = best_sigma.max(cell.sigma_min);
            if cell.sigma_min < margins.singularity {
                continue;
            }
            let stop = cell.platform_for(model, task);
            forward_kinematics(model, data, &stop, &model.q_rest);
            let c = world.robot_clearance(model, data, 0.3);
            candidates.push((c, stop));
        }
    }
    if !any_cell {
        return Err(NoStop::Reach {
            height_m: task.position_m().z,
        });
    }
    if candidates.is_empty() {
        return Err(NoStop::Singularity {
            best_sigma,
            margin: margins.singularity,
        });
    }
    // Most clearance first; the sort is stable, so ties keep the grid order.
    candidates.sort_by(|a, b| b.0.distance_m.total_cmp(&a.0.distance_m));
    let nearest: Clearance = candidates[0].0;
    if nearest.distance_m < required_m {
        return Err(NoStop::Platform {
            best_m: nearest.distance_m,
            required_m: margins.clearance_m,
            object: nearest.hit.map(|h| h.object),
        });
    }
    let mut found = Vec::new();
    let mut mildest: Option<TaskConfigurationError> = None;
    for (c, stop) in candidates {
        if c.distance_m < required_m || found.len() >= max {
            break;
        }
        match choose_task_configuration(
            model,
            data,
            &stop,
            task,
            &margins,
            Some(world),
            &model.q_rest,
        ) {
            Ok(_) => found.push(stop),
            Err(e) => {
                if mildest.is_none_or(|m| milder(&e, &m)) {
                    mildest = Some(e);
                }
            }
        }
    }
    match (found.is_empty(), mildest) {
        (false, _) => Ok(found),
        (true, Some(e)) => Err(NoStop::Arm(e)),
        (true, None) => Err(NoStop::Reach {
            height_m: task.position_m().z,
        }),
    }
}

/// Whether `a` is a nearer miss than `b`: a milder kind, or the same kind by less.
fn milder(a: &TaskConfigurationError, b: &TaskConfigurationError) -> bool {
    use TaskConfigurationError as E;
    let rank = |e: &E| match e {
        E::Unreachable { .. } => 3,
        E::JointLimits { .. } => 2,
        E::Singular { .. } => 1,
        E::Collision { .. } => 0,
    };
    match (a, b) {
        (E::Unreachable { residual_m: x }, E::Unreachable { residual_m: y }) => x < y,
        (E::JointLimits { excess_rad: x }, E::JointLimits { excess_rad: y }) => x < y,
        (E::Singular { sigma_min: x }, E::Singular { sigma_min: y }) => x > y,
        (E::Collision { shortfall_m: x, .. }, E::Collision { shortfall_m: y, .. }) => x < y,
        _ => rank(a) < rank(b),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::job::JobLimits;
    use crate::planning::{PlanControl, plan};
    use std::f64::consts::FRAC_PI_2;

    /// Thesis case 2's room and planner with the given tasks `[x, y, z, heading]` and walls.
    fn job(tasks: &[[f64; 4]], wall_height_m: f64, max_iterations: u32) -> Job {
        let path = format!("{}/examples/thesis-case2.json", env!("CARGO_MANIFEST_DIR"));
        let mut doc: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
        doc["workspace"]["wall_height_m"] = wall_height_m.into();
        doc["planner"]["max_iterations"] = max_iterations.into();
        doc["tasks"] = tasks
            .iter()
            .map(|t| {
                serde_json::json!({
                    "position_m": [t[0], t[1], t[2]],
                    "heading_rad": t[3],
                    "approach_distance_m": 0.1,
                })
            })
            .collect();
        Job::from_json_str(&doc.to_string(), &JobLimits::default()).unwrap()
    }

    #[test]
    fn every_cell_of_a_slice_follows_its_line_at_the_slice_height() {
        let j = job(&[[0.0, 5.05, 0.7, FRAC_PI_2]], 0.5, 10);
        let model = j.robot().as_ref();
        let slices = ReachMaps::default().slices(model, &j.tasks()[0]);
        assert_eq!(slices.len(), 1, "0.7 m lies on a bin");
        let slice = &slices[0];
        assert!(slice.cells.len() > 100, "{} cells", slice.cells.len());
        eprintln!(
            "slice of {} cells from {} examined in {:.3} s",
            slice.cells.len(),
            slice.examined,
            slice.build_time_s
        );
        let task = crate::job::Task::reference(slice.height_m, slice.approach_m);
        let mut data = model.create_data();
        let margins = TaskMargins {
            singularity: 0.0,
            clearance_m: 0.0,
        };
        for cell in slice.cells.iter().step_by(7) {
            let stop = cell.platform_for(model, &task);
            let config = choose_task_configuration(
                model,
                &mut data,
                &stop,
                &task,
                &margins,
                None,
                &model.q_rest,
            );
            assert!(config.is_ok(), "{cell:?}: {config:?}");
        }
    }

    #[test]
    fn a_task_out_of_reach_has_no_cell() {
        let model = crate::robot::RobotModel::vincitech();
        let task = crate::job::Task::reference(1.5, 0.1);
        let slices = ReachMaps::default().slices(&model, &task);
        assert!(slices.iter().all(|s| s.cells.is_empty()));
    }

    #[test]
    fn stops_next_to_a_room_corner_are_found_and_keep_the_clearance() {
        // 0.4 m from the x = −3 corner of the y = 5 wall.
        let j = job(&[[-2.6, 5.05, 0.7, FRAC_PI_2]], 0.5, 10);
        let model = j.robot().as_ref();
        let world = j.collision_world();
        let mut data = model.create_data();
        let stops = map_stops(&j, &ReachMaps::default(), &world, &mut data, 0, 4).unwrap();
        assert!(!stops.is_empty());
        for stop in &stops {
            forward_kinematics(model, &mut data, stop, &model.q_rest);
            assert!(world.robot_clearance(model, &data, 1.0).distance_m >= 0.02);
        }
    }

    #[test]
    fn the_optimizer_plans_tasks_next_to_corners_and_at_the_ends_of_the_height_range() {
        for (tasks, wall) in [
            (vec![[-2.6, 5.05, 0.7, FRAC_PI_2]], 0.5),
            (vec![[2.6, 5.05, 0.7, FRAC_PI_2]], 0.5),
            (vec![[0.0, 5.05, 0.27, FRAC_PI_2]], 0.2),
            (vec![[0.0, 5.05, 0.89, FRAC_PI_2]], 0.5),
        ] {
            let j = job(&tasks, wall, 30);
            let result =
                plan(&j, PlanControl::default()).unwrap_or_else(|e| panic!("{tasks:?}: {e}"));
            assert!(
                result.plan.feasible,
                "{tasks:?}: {}",
                result.plan.feasibility.describe()
            );
        }
    }

    #[test]
    fn a_start_closer_to_a_wall_than_the_clearance_lowers_the_requirement_to_that_distance() {
        let path = format!("{}/examples/thesis-case1.json", env!("CARGO_MANIFEST_DIR"));
        let mut doc: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
        // Heading π/2: the footprint's 0.9 m side runs along x, 0.45 m either side; the
        // tucked arm overhangs towards −x, so the +x side is nearest the x = 3 wall.
        doc["start"]["x_m"] = (3.0 - 0.45 - 0.01).into();
        let job = Job::from_json_str(&doc.to_string(), &JobLimits::default()).unwrap();
        let required = job.required_clearance_m();
        assert!((required - 0.009).abs() < 1e-5, "{required}");
        assert_eq!(job.planner().clearance_m(), 0.02);
        let plan = crate::planning::plan_benchmark(&job).unwrap();
        assert!(plan.feasible, "{}", plan.feasibility.describe());
        assert!(plan.feasibility.min_clearance_m.unwrap() >= required);
    }
}
