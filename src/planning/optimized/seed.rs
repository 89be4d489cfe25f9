//! Where stage 1 starts: the thesis' fixed initial solution (every variable at its middle,
//! C(i, F)), except for the tasks whose middle stop cannot serve them — those start at a stop
//! of the robot's reachability map that is verified in the job's world
//! ([`crate::planning::map_stops`]), expressed in the stage-1 variables.

use super::anchors::MapAnchors;
use super::stage1::{Stage1, Stage1Block, VARS_PER_TASK};
use crate::collision::CollisionWorld;
use crate::job::Job;
use crate::optimize::{InitialSolution, Problem};
use crate::planning::{BlockingCheck, NoStop, map_stops};

/// Map stops tried per task in the thesis' variables.
const STOPS_PER_TASK: usize = 8;
/// Map stops an anchored task's variables choose among.
const ANCHORS_PER_TASK: usize = 16;

/// Stage 1's initial solution, and per task why the map found no stop (where it did not).
#[derive(Debug, Clone, PartialEq)]
pub struct Stage1Seed {
    pub initial: InitialSolution,
    pub no_stop: Vec<Option<NoStop>>,
}

impl Stage1Block {
    /// The check that blocks the task and how far it misses, in the check's unit.
    pub fn blocking(&self) -> (BlockingCheck, f64) {
        match self {
            Stage1Block::NoStop => (BlockingCheck::JointLimits, std::f64::consts::PI),
            Stage1Block::Arm(e) => e.blocking(),
            Stage1Block::ArmEstimate | Stage1Block::PathEstimate => {
                (BlockingCheck::EnergyEstimate, 0.0)
            }
            Stage1Block::StopCollision { shortfall_m, .. } => {
                (BlockingCheck::Clearance, *shortfall_m)
            }
            Stage1Block::PathCollision { shortfall_m, .. } => (BlockingCheck::Path, *shortfall_m),
        }
    }

    /// Whether the block is about the stop itself (not the path into it).
    pub fn is_at_stop(&self) -> bool {
        !matches!(
            self,
            Stage1Block::PathCollision { .. } | Stage1Block::PathEstimate
        )
    }
}

/// The seed of `problem`'s run for `job` in `world`. A task whose map stops the thesis'
/// variables cannot express (or not without losing the stop to their grid) has its
/// variables anchored at those stops ([`Stage1::anchor_task`]) and starts at the best.
pub fn stage1_seed(job: &Job, world: &CollisionWorld, problem: &mut Stage1<'_>) -> Stage1Seed {
    let model = job.robot().as_ref();
    let specs = problem.variables().to_vec();
    let values =
        |idx: &[u32]| -> Vec<f64> { idx.iter().zip(&specs).map(|(&i, v)| v.value(i)).collect() };
    let mut idx: Vec<u32> = specs.iter().map(|v| v.mid_index()).collect();
    let n = job.tasks().len();
    let mut no_stop = vec![None; n];
    let mut changed = false;
    let mut data = model.create_data();
    let initially = problem.blocks(&values(&idx));
    for i in 0..n {
        if !initially[i].is_some_and(|b| b.is_at_stop()) {
            continue;
        }
        let stops = match map_stops(job, world, &mut data, i, ANCHORS_PER_TASK) {
            Ok(stops) => stops,
            Err(e) => {
                no_stop[i] = Some(e);
                continue;
            }
        };
        let blocked_at_stop = |problem: &Stage1<'_>, idx: &[u32]| {
            problem.blocks(&values(idx))[i].is_some_and(|b| b.is_at_stop())
        };
        let encoded = stops.iter().take(STOPS_PER_TASK).find_map(|stop| {
            let o = problem.geometry()[i].encode(model, stop)?;
            let mut trial = idx.clone();
            for (k, ok) in o.iter().enumerate() {
                let v = i * VARS_PER_TASK + k;
                trial[v] = (ok * f64::from(specs[v].max_index())).round() as u32;
            }
            (!blocked_at_stop(problem, &trial)).then_some(trial)
        });
        if let Some(trial) = encoded {
            idx = trial;
            changed = true;
            continue;
        }
        let wrist_xy = problem.geometry()[i].wrist_final.xy();
        let Some(anchors) = MapAnchors::new(stops, wrist_xy) else {
            continue;
        };
        problem.anchor_task(i, anchors);
        // o1 at its lowest value selects the best stop; o2, o3 stay at their middle.
        idx[i * VARS_PER_TASK] = 0;
        changed = true;
    }
    Stage1Seed {
        initial: if changed {
            InitialSolution::Given(idx)
        } else {
            InitialSolution::Fixed
        },
        no_stop,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::job::JobLimits;
    use crate::planning::{PlanControl, plan};

    /// A generated plant layout (tests/support/layouts.rs, seed 10) with its task 0.49 m
    /// from the room's north-west corner, 0.83 m high: its stops keep the arm base closer to
    /// the wrist than the thesis' arc (4.4) or reach back over the shoulder.
    fn corner_task_job() -> Job {
        let doc = serde_json::json!({
            "workspace": {"x_min_m": 2.35, "x_max_m": 9.27, "y_min_m": 0.83, "y_max_m": 3.87,
                          "wall_height_m": 0.249, "wall_thickness_m": 0.138},
            "obstacles": [
                {"center_m": [8.0206, 3.5782], "size_m": [1.496, 0.526, 1.270], "yaw_rad": 0.0},
                {"center_m": [5.1359, 2.1823], "size_m": [0.3665, 0.3665, 1.430], "yaw_rad": 1.4664},
                {"center_m": [7.3169, 1.5485], "size_m": [0.6668, 0.6436, 0.794], "yaw_rad": 2.9435},
                {"center_m": [6.6856, 3.2992], "size_m": [0.3378, 0.3378, 1.323], "yaw_rad": 0.9863},
                {"center_m": [5.6497, 3.3276], "size_m": [0.3614, 0.6639, 0.756], "yaw_rad": 1.6255},
                {"center_m": [4.7799, 3.4229], "size_m": [0.5072, 0.4670, 0.243], "yaw_rad": 0.2595}
            ],
            "start": {"x_m": 6.3068, "y_m": 1.9727, "theta_rad": 4.4536},
            "tasks": [{"position_m": [2.8353, 3.8936, 0.8325], "heading_rad": 1.6351,
                       "approach_distance_m": 0.1454}],
            "planner": {"kind": "optimized", "max_iterations": 30}
        });
        Job::from_json_str(&doc.to_string(), &JobLimits::default()).unwrap()
    }

    #[test]
    fn a_task_whose_map_stops_the_thesis_variables_cannot_express_starts_at_the_best_of_them() {
        let job = corner_task_job();
        let world = job.collision_world();
        let mut problem = Stage1::new(&job, &world);
        let model = job.robot().as_ref();
        let mut data = model.create_data();
        let stops = map_stops(&job, &world, &mut data, 0, ANCHORS_PER_TASK).unwrap();
        let seed = stage1_seed(&job, &world, &mut problem);
        let anchors = problem.anchors()[0].as_ref().expect("task 0 anchored");
        assert_eq!(anchors.stops(), &stops[..]);
        let InitialSolution::Given(idx) = seed.initial else {
            panic!("{:?}", seed.initial)
        };
        let x: Vec<f64> = idx
            .iter()
            .zip(problem.variables())
            .map(|(&i, v)| v.value(i))
            .collect();
        let decoded = problem.decode(&x);
        let stop = decoded.stops[0].unwrap();
        assert!(
            (stop.xy() - stops[0].xy()).norm() < 1e-12,
            "{stop} vs {}",
            stops[0]
        );
        assert!(crate::math::wrap_pi(stop.z - stops[0].z).abs() < 1e-12);
        assert!(problem.blocks(&x)[0].is_none_or(|b| !b.is_at_stop()));
    }

    #[test]
    fn the_optimizer_plans_a_task_served_only_by_stops_off_the_thesis_arc() {
        let job = corner_task_job();
        let result = plan(&job, PlanControl::default()).unwrap();
        assert!(
            result.plan.feasible,
            "{}",
            result.plan.feasibility.describe()
        );
    }
}
