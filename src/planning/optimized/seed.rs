//! Where stage 1 starts: the thesis' fixed initial solution (every variable at its middle,
//! C(i, F)), except for the tasks whose middle stop cannot serve them — those start at a stop
//! of the robot's reachability map that is verified in the job's world
//! ([`crate::planning::map_stops`]), expressed in the stage-1 variables.

use super::anchors::MapAnchors;
use super::stage1::{Stage1, Stage1Block, VARS_PER_TASK};
use crate::collision::CollisionWorld;
use crate::job::Job;
use crate::optimize::{InitialSolution, Problem};
use crate::planning::reach::maps::ReachMaps;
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
pub fn stage1_seed(
    job: &Job,
    world: &CollisionWorld,
    maps: &ReachMaps,
    problem: &mut Stage1<'_>,
) -> Stage1Seed {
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
        let stops = match map_stops(job, maps, world, &mut data, i, ANCHORS_PER_TASK) {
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
    use crate::planning::{PlanControl, plan};

    #[test]
    fn a_task_whose_map_stops_the_thesis_variables_cannot_express_starts_at_the_best_of_them() {
        let job = crate::planning::test_jobs::corner_task_job();
        let world = job.collision_world();
        let mut problem = Stage1::new(&job, &world);
        let model = job.robot().as_ref();
        let mut data = model.create_data();
        let maps = ReachMaps::default();
        let stops = map_stops(&job, &maps, &world, &mut data, 0, ANCHORS_PER_TASK).unwrap();
        let seed = stage1_seed(&job, &world, &maps, &mut problem);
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
        let job = crate::planning::test_jobs::corner_task_job();
        let result = plan(&job, PlanControl::default()).unwrap();
        assert!(
            result.plan.feasible,
            "{}",
            result.plan.feasibility.describe()
        );
    }
}
