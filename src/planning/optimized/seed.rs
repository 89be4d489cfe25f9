//! Where stage 1 starts: the thesis' fixed initial solution (every variable at its middle,
//! C(i, F)), except for the tasks whose middle stop cannot serve them — those start at a stop
//! of the robot's reachability map that is verified in the job's world
//! ([`crate::planning::map_stops`]), expressed in the stage-1 variables.

use super::stage1::{Stage1, Stage1Block, VARS_PER_TASK};
use crate::collision::CollisionWorld;
use crate::job::Job;
use crate::optimize::{InitialSolution, Problem};
use crate::planning::{BlockingCheck, NoStop, map_stops};

/// Map stops tried per task.
const STOPS_PER_TASK: usize = 8;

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

/// The seed of `problem`'s run for `job` in `world`.
pub fn stage1_seed(job: &Job, world: &CollisionWorld, problem: &Stage1<'_>) -> Stage1Seed {
    let model = job.robot().as_ref();
    let specs = problem.variables();
    let values =
        |idx: &[u32]| -> Vec<f64> { idx.iter().zip(specs).map(|(&i, v)| v.value(i)).collect() };
    let blocked_at_stop =
        |idx: &[u32], i: usize| problem.blocks(&values(idx))[i].is_some_and(|b| b.is_at_stop());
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
        let stops = match map_stops(job, world, &mut data, i, STOPS_PER_TASK) {
            Ok(stops) => stops,
            Err(e) => {
                no_stop[i] = Some(e);
                continue;
            }
        };
        for stop in stops {
            let Some(o) = problem.geometry()[i].encode(model, &stop) else {
                continue;
            };
            let mut trial = idx.clone();
            for (k, ok) in o.iter().enumerate() {
                let v = i * VARS_PER_TASK + k;
                trial[v] = (ok * f64::from(specs[v].max_index())).round() as u32;
            }
            if !blocked_at_stop(&trial, i) {
                idx = trial;
                changed = true;
                break;
            }
        }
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
