//! The inverse reachability map of a robot model: where the arm base may stand relative to a
//! task, and how the platform may be turned, so that the whole task line stays within the
//! joint limits (and how far above a singularity) — independent of any workspace.
//!
//! A task is a horizontal approach of length d_task to a point at height z (4.1)–(4.2); the
//! arm's view of it depends only on the arm base's position and the platform's heading
//! relative to the task, so the map is built in the task's own frame (task point at the
//! origin, approach along +x) on a polar grid of arm-base positions around the wrist centre
//! (radius up to the horizontal reach d_m of (4.3)) and a grid of relative headings.
//! Heights and approach distances are binned; each bin (a [`ReachSlice`]) is built on first
//! use and kept per model in the caller's [`super::maps::ReachMaps`]. The map is an index: every stop taken
//! from it is verified exactly for the real task, with the job's margins and world.

use super::stops::{LINE_LIMIT_MARGIN_RAD, check_task_line};
use crate::job::Task;
use crate::kinematics::{IkBranch, inverse_kinematics_world};
use crate::math::rot_z;
use crate::robot::{RobotData, RobotModel};
use crate::trajectory::TaskLine;
use nalgebra::{Vector2, Vector3};
use rayon::prelude::*;
use std::hash::{Hash, Hasher};
use std::time::Instant;

/// Height bin of the map [m].
pub const HEIGHT_BIN_M: f64 = 0.05;
/// Approach-distance bin of the map [m].
pub const APPROACH_BIN_M: f64 = 0.025;
/// Directions from the wrist to the arm base on the grid.
pub const BASE_DIRECTIONS: usize = 36;
/// Radii of the grid, as fractions of d_m: `(k + 1) / BASE_RADII`.
pub const BASE_RADII: usize = 10;
/// Platform headings relative to the task on the grid.
pub const HEADINGS: usize = 36;
/// Points at which a cell's task line is followed when the map is built.
const LINE_POINTS: usize = 7;

/// One cell of a slice in which some IK branch follows the whole task line within the limits.
/// The arm base lies at `radius_fraction · d_m` from the wrist centre in the direction
/// `direction_rad` of the task frame, with d_m the horizontal reach (4.3) at the task's own
/// height, so that a cell carries over between the heights of its bin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReachCell {
    /// Direction from the wrist centre to the arm base in the task frame [rad].
    pub direction_rad: f64,
    /// Distance of the arm base from the wrist centre, a fraction of d_m.
    pub radius_fraction: f64,
    /// Platform heading minus the task heading [rad].
    pub heading_in_task_rad: f64,
    /// The branch with the largest σ_min along the line, and that σ_min.
    pub branch: IkBranch,
    pub sigma_min: f64,
}

impl ReachCell {
    /// The platform pose `[x, y, θ]` in the world that puts the arm base at this cell for
    /// `task`.
    pub fn platform_for(&self, model: &RobotModel, task: &Task) -> Vector3<f64> {
        let heading = task.heading_rad();
        let wrist = task.wrist_center_at_m(&task.position_m(), model.tool_length_m());
        let rho = self.radius_fraction * horizontal_reach_m(model, wrist.z);
        let direction = heading + self.direction_rad;
        let base = wrist.xy() + Vector2::new(direction.cos(), direction.sin()) * rho;
        let theta = heading + self.heading_in_task_rad;
        let offset = rot_z(theta) * model.platform.arm_base_in_platform;
        Vector3::new(base.x - offset.x, base.y - offset.y, theta)
    }
}

/// The map's cells for one height and approach-distance bin.
#[derive(Debug, Clone, PartialEq)]
pub struct ReachSlice {
    /// The bin's representative task height and approach distance [m].
    pub height_m: f64,
    pub approach_m: f64,
    /// The cells some branch can follow the line from, in grid order.
    pub cells: Vec<ReachCell>,
    /// Grid cells examined, and the time the slice took to build [s].
    pub examined: usize,
    pub build_time_s: f64,
}

impl ReachSlice {
    /// Build the slice for a task at `height_m` with approach `approach_m`: the grid's
    /// directions in parallel, the cells in grid order.
    pub fn build(model: &RobotModel, height_m: f64, approach_m: f64) -> Self {
        let started = Instant::now();
        let task = Task::reference(height_m, approach_m);
        let per_direction: Vec<Vec<ReachCell>> = (0..BASE_DIRECTIONS)
            .into_par_iter()
            .map_init(
                || model.create_data(),
                |data, i| direction_cells(model, data, &task, i),
            )
            .collect();
        ReachSlice {
            height_m,
            approach_m,
            cells: per_direction.into_iter().flatten().collect(),
            examined: BASE_DIRECTIONS * BASE_RADII * HEADINGS,
            build_time_s: started.elapsed().as_secs_f64(),
        }
    }
}

/// The cells of direction `i` of the grid for the reference `task`, radii and headings in
/// grid order.
fn direction_cells(
    model: &RobotModel,
    data: &mut RobotData,
    task: &Task,
    i: usize,
) -> Vec<ReachCell> {
    let start = task.world_from_tool_start();
    let end = task.position_m();
    let wrist = task.wrist_center_at_m(&end, model.tool_length_m());
    let d_m = horizontal_reach_m(model, wrist.z);
    let alpha = std::f64::consts::TAU * i as f64 / BASE_DIRECTIONS as f64;
    let mut cells = Vec::new();
    for r in 0..BASE_RADII {
        let fraction = (r + 1) as f64 / BASE_RADII as f64;
        let rho = d_m * fraction;
        let base = wrist.xy() + Vector2::new(alpha.cos(), alpha.sin()) * rho;
        for h in 0..HEADINGS {
            let psi = std::f64::consts::TAU * h as f64 / HEADINGS as f64 - std::f64::consts::PI;
            let offset = rot_z(psi) * model.platform.arm_base_in_platform;
            let platform = Vector3::new(base.x - offset.x, base.y - offset.y, psi);
            let Ok(sols) = inverse_kinematics_world(model, &platform, &start) else {
                continue;
            };
            let mut best: Option<(f64, IkBranch)> = None;
            for s in sols.iter() {
                if model.limit_excess(&s.q) > 0.0 {
                    continue;
                }
                let line = TaskLine::new(model, platform, &start, &end, s.q, s.branch);
                let Ok(check) = check_task_line(model, data, &line, LINE_POINTS, None) else {
                    continue;
                };
                if check.limit_gap_rad >= LINE_LIMIT_MARGIN_RAD
                    && best.is_none_or(|(sigma, _)| check.sigma_min > sigma)
                {
                    best = Some((check.sigma_min, s.branch));
                }
            }
            if let Some((sigma_min, branch)) = best {
                cells.push(ReachCell {
                    direction_rad: alpha,
                    radius_fraction: fraction,
                    heading_in_task_rad: psi,
                    branch,
                    sigma_min,
                });
            }
        }
    }
    cells
}

/// The horizontal reach d_m (4.3) of the shoulder for a wrist centre at height `wrist_z_m`
/// [m]: `√(reach² − Δz²)` with reach = a_2 + d_4, 0 beyond reach.
pub fn horizontal_reach_m(model: &RobotModel, wrist_z_m: f64) -> f64 {
    let shoulder_z = model.arm_base_height_m() + model.dh[0].d_m;
    let reach = model.dh[1].a_m + model.dh[3].d_m;
    let dz = wrist_z_m - shoulder_z;
    (reach * reach - dz * dz).max(0.0).sqrt()
}

/// A hash of everything the map depends on: the robot document of the model.
pub fn model_hash(model: &RobotModel) -> u64 {
    let mut hasher = std::collections::hash_map::DefaultHasher::new();
    serde_json::to_string(&model.spec)
        .unwrap_or_default()
        .hash(&mut hasher);
    hasher.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_slice_built_in_parallel_holds_the_cells_of_a_build_in_grid_order() {
        let model = RobotModel::vincitech();
        let (height_m, approach_m) = (0.75, 0.1);
        let task = Task::reference(height_m, approach_m);
        let mut data = model.create_data();
        let serial: Vec<ReachCell> = (0..BASE_DIRECTIONS)
            .flat_map(|i| direction_cells(&model, &mut data, &task, i))
            .collect();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(3)
            .build()
            .unwrap();
        let slice = pool.install(|| ReachSlice::build(&model, height_m, approach_m));
        assert!(!serial.is_empty());
        assert_eq!(slice.cells, serial);
        assert_eq!(slice.examined, BASE_DIRECTIONS * BASE_RADII * HEADINGS);
    }
}
