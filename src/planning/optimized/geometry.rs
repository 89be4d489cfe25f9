//! Stage-1 decoding: from optimisation variables o1..o3 to a platform stop (4.3)–(4.8).

use crate::job::{Task, Workspace};
use crate::math::{rot_z, wrap_pi};
use crate::robot::RobotModel;
use nalgebra::{Vector2, Vector3};

/// What stage 1 needs to know about a task, computed once per job.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskGeometry {
    /// Wrist centre with the tip at the task point and at the task-line start (3.21) [m].
    pub wrist_final: Vector3<f64>,
    pub wrist_start: Vector3<f64>,
    /// Horizontal reach d_m of (4.3) at the task height [m].
    pub d_m: f64,
    /// Range `[θ_m−, θ_m+]` of the direction from the wrist to the arm base (4.4) [rad].
    pub theta_m: (f64, f64),
}

impl TaskGeometry {
    /// (4.3)–(4.4) with NOTES 6: the base lies on a circle of radius o2·d_m around the wrist,
    /// on the arc that stays inside the workspace edge the task lies behind (Figure 4.3).
    pub fn new(model: &RobotModel, workspace: &Workspace, task: &Task) -> Self {
        let dir = task.approach_direction();
        let l4 = model.tool_length_m();
        let wrist_final = task.position_m() - dir * l4;
        let wrist_start = task.start_point_m() - dir * l4;
        let shoulder_z = model.arm_base_height_m() + model.dh[0].d_m;
        let reach = model.dh[1].a_m + model.dh[3].d_m;
        let dz = wrist_final.z - shoulder_z;
        let d_m = (reach * reach - dz * dz).max(0.0).sqrt();
        // Inside distance of the wrist from the task's wall, and the arm base's margin to the
        // footprint edge: the base may not come closer to the wall than that margin.
        let (normal, edge) = workspace.edge_facing(&dir.xy());
        let inside = edge - normal.dot(&wrist_final.xy());
        let base = model.platform.arm_base_in_platform;
        let margin =
            (model.platform.half_x_m - base.x.abs()).min(model.platform.half_y_m - base.y.abs());
        let cos_limit = if d_m > 0.0 {
            ((margin - inside) / d_m).clamp(-1.0, 1.0)
        } else {
            1.0
        };
        let half = cos_limit.acos();
        let inward = (-normal.y).atan2(-normal.x);
        TaskGeometry {
            wrist_final,
            wrist_start,
            d_m,
            theta_m: (inward - half, inward + half),
        }
    }

    /// The arm-base position for o1, o2 ∈ [0, 1] (4.4) [m].
    pub fn arm_base(&self, o1: f64, o2: f64) -> Vector2<f64> {
        let theta = self.theta_m.0 + o1 * (self.theta_m.1 - self.theta_m.0);
        self.wrist_final.xy() + Vector2::new(theta.cos(), theta.sin()) * (o2 * self.d_m)
    }

    /// The admissible platform headings `[θ_mrp−, θ_mrp+]` (4.5)–(4.6) for an arm base: joint 1
    /// must see the wrist along the whole task line within its limits. `None` when the line
    /// spans more than joint 1's range as seen from this base; the width shortfall is returned.
    pub fn heading_range(
        &self,
        model: &RobotModel,
        base: &Vector2<f64>,
    ) -> Result<(f64, f64), f64> {
        let phi_f = (self.wrist_final.y - base.y).atan2(self.wrist_final.x - base.x);
        let phi_s = phi_f
            + wrap_pi((self.wrist_start.y - base.y).atan2(self.wrist_start.x - base.x) - phi_f);
        let (lo, hi) = (
            phi_f.max(phi_s) - model.q_upper[0],
            phi_f.min(phi_s) - model.q_lower[0],
        );
        if lo <= hi { Ok((lo, hi)) } else { Err(lo - hi) }
    }
}

impl TaskGeometry {
    /// The variables `(o1, o2, o3)` ∈ [0, 1]³ that decode to the platform pose `stop` (the
    /// inverse of [`Self::arm_base`], [`Self::heading_range`] and [`platform_for`], headings
    /// modulo 2π); `None` when the pose lies outside what they can express.
    pub fn encode(&self, model: &RobotModel, stop: &Vector3<f64>) -> Option<[f64; 3]> {
        const TAU: f64 = std::f64::consts::TAU;
        let base = stop.xy() + (rot_z(stop.z) * model.platform.arm_base_in_platform).xy();
        let v = base - self.wrist_final.xy();
        let o2 = if self.d_m > 0.0 {
            v.norm() / self.d_m
        } else {
            0.0
        };
        let (t0, t1) = self.theta_m;
        let angle = t0 + (v.y.atan2(v.x) - t0).rem_euclid(TAU);
        let o1 = if t1 > t0 {
            (angle - t0) / (t1 - t0)
        } else {
            0.0
        };
        let (lo, hi) = self.heading_range(model, &base).ok()?;
        let theta = lo + (stop.z - lo).rem_euclid(TAU);
        let o3 = if hi > lo {
            (theta - lo) / (hi - lo)
        } else {
            0.0
        };
        let unit = |o: f64| (-1e-9..=1.0 + 1e-9).contains(&o);
        (unit(o1) && unit(o2) && unit(o3)).then(|| [o1, o2, o3].map(|o| o.clamp(0.0, 1.0)))
    }
}

/// Platform centre and heading for an arm base and θ_mrp (4.7)–(4.8), with θ continued
/// from `previous_theta` (no extra turns).
pub fn platform_for(
    model: &RobotModel,
    base: &Vector2<f64>,
    theta: f64,
    previous_theta: f64,
) -> Vector3<f64> {
    let offset = rot_z(theta) * model.platform.arm_base_in_platform;
    let theta = previous_theta + wrap_pi(theta - previous_theta);
    Vector3::new(base.x - offset.x, base.y - offset.y, theta)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::world_from_base;

    fn case1_task() -> (RobotModel, crate::job::Job) {
        let text = std::fs::read_to_string(format!(
            "{}/examples/thesis-case1.json",
            env!("CARGO_MANIFEST_DIR")
        ))
        .unwrap();
        let job = crate::job::Job::from_json_str(&text, &crate::job::JobLimits::default()).unwrap();
        (RobotModel::vincitech(), job)
    }

    #[test]
    fn the_arm_base_lies_on_the_reach_circle_inside_the_workspace() {
        let (model, job) = case1_task();
        let g = TaskGeometry::new(&model, job.workspace(), &job.tasks()[0]);
        assert!((g.d_m - 0.4).abs() < 1e-12, "z 0.7: √(0.5² − 0.3²)");
        for o1 in [0.0, 0.5, 1.0] {
            let b = g.arm_base(o1, 1.0);
            assert!(((b - g.wrist_final.xy()).norm() - g.d_m).abs() < 1e-12);
            assert!(b.y <= 5.0 - 0.035 + 1e-12, "inside the wall margin: {b}");
        }
    }

    #[test]
    fn a_heading_in_range_keeps_joint_1_within_its_limits_along_the_line() {
        let (model, job) = case1_task();
        let g = TaskGeometry::new(&model, job.workspace(), &job.tasks()[1]);
        let base = g.arm_base(0.4, 0.7);
        let (lo, hi) = g.heading_range(&model, &base).unwrap();
        for o3 in [0.0, 0.3, 1.0] {
            let platform = platform_for(&model, &base, lo + o3 * (hi - lo), lo);
            let b = world_from_base(&model, &platform);
            assert!((b.translation.vector.xy() - base).norm() < 1e-12);
            for w in [g.wrist_final, g.wrist_start] {
                let local = b.inverse_transform_point(&w.into());
                let q1 = local.y.atan2(local.x);
                assert!(
                    q1 >= model.q_lower[0] - 1e-9 && q1 <= model.q_upper[0] + 1e-9,
                    "q1 {q1}"
                );
            }
        }
    }
}
