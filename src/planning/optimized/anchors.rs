//! Stage-1 variables of a task whose stops the thesis' parametrisation cannot express.
//!
//! The thesis places the arm base on the arc (4.4) at full reach from the wrist and turns the
//! platform so that joint 1 sees the wrist in front of the shoulder (4.5)–(4.6). Next to a room
//! corner, near the ends of the reachable height range or beside obstacles the only stops
//! may lie off that arc (the base closer to the wrist, on the wall side) or use a branch that
//! reaches back over the shoulder (joint 1 turned by π). For such a task stage 1 chooses among
//! stops of the robot's reachability map verified in the job's world
//! ([`crate::planning::map_stops`]) instead: o1 picks the stop, o2 moves the arm base along
//! the line from the wrist by up to ±[`RADIAL_M`], o3 turns the platform about the arm base by
//! up to ±[`HEADING_RAD`]; their middle values give the map's stop itself.

use super::geometry::platform_for;
use crate::math::rot_z;
use crate::robot::RobotModel;
use nalgebra::{Vector2, Vector3};

/// Largest move of the arm base along the wrist–base line (o2 at 0 or 1) [m].
pub const RADIAL_M: f64 = 0.05;
/// Largest turn of the platform about the arm base (o3 at 0 or 1) [rad].
pub const HEADING_RAD: f64 = 0.15;

/// The verified stops one task's variables choose among.
#[derive(Debug, Clone, PartialEq)]
pub struct MapAnchors {
    /// Platform stops `[x, y, θ]`, best first (at least one).
    stops: Vec<Vector3<f64>>,
    /// The wrist centre at the task point, in the floor plane [m].
    wrist_xy: Vector2<f64>,
}

impl MapAnchors {
    /// Anchors at `stops` for a task whose wrist centre at the task point is `wrist_xy`;
    /// `None` without stops.
    pub fn new(stops: Vec<Vector3<f64>>, wrist_xy: Vector2<f64>) -> Option<Self> {
        (!stops.is_empty()).then_some(MapAnchors { stops, wrist_xy })
    }

    /// The stops chosen among.
    pub fn stops(&self) -> &[Vector3<f64>] {
        &self.stops
    }

    /// The platform stop for `o` ∈ [0, 1]³, with θ continued from `previous_theta`.
    pub fn decode(&self, model: &RobotModel, o: &[f64], previous_theta: f64) -> Vector3<f64> {
        let k = ((o[0] * self.stops.len() as f64) as usize).min(self.stops.len() - 1);
        let stop = self.stops[k];
        let base = stop.xy() + (rot_z(stop.z) * model.platform.arm_base_in_platform).xy();
        let out = base - self.wrist_xy;
        let radial = if out.norm() > 1e-9 {
            out / out.norm()
        } else {
            Vector2::new(stop.z.cos(), stop.z.sin())
        };
        let base = base + radial * ((2.0 * o[1] - 1.0) * RADIAL_M);
        let theta = stop.z + (2.0 * o[2] - 1.0) * HEADING_RAD;
        platform_for(model, &base, theta, previous_theta)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn anchors() -> MapAnchors {
        MapAnchors::new(
            vec![
                Vector3::new(1.0, 2.0, 0.3),
                Vector3::new(-1.0, 0.5, -2.0),
                Vector3::new(0.2, 0.1, 3.0),
            ],
            Vector2::new(1.4, 2.6),
        )
        .unwrap()
    }

    #[test]
    fn the_middle_values_give_each_stop_itself() {
        let model = RobotModel::vincitech();
        let a = anchors();
        for (k, stop) in a.stops().iter().enumerate() {
            let o1 = (k as f64 + 0.5) / 3.0;
            let got = a.decode(&model, &[o1, 0.5, 0.5], stop.z);
            assert!((got - stop).norm() < 1e-12, "{k}: {got} vs {stop}");
        }
        let first = a.decode(&model, &[0.0, 0.5, 0.5], 0.3);
        assert!((first - a.stops()[0]).norm() < 1e-12);
        let last = a.decode(&model, &[1.0, 0.5, 0.5], 3.0);
        assert!((last - a.stops()[2]).norm() < 1e-12);
    }

    #[test]
    fn o2_moves_the_arm_base_along_the_wrist_line_and_o3_turns_about_it() {
        let model = RobotModel::vincitech();
        let a = anchors();
        let base_of =
            |p: &Vector3<f64>| p.xy() + (rot_z(p.z) * model.platform.arm_base_in_platform).xy();
        let stop = a.stops()[0];
        let b0 = base_of(&stop);
        let out = (b0 - Vector2::new(1.4, 2.6)).normalize();
        let far = a.decode(&model, &[0.0, 1.0, 0.5], stop.z);
        assert!((base_of(&far) - (b0 + out * RADIAL_M)).norm() < 1e-12);
        assert!((far.z - stop.z).abs() < 1e-12);
        let turned = a.decode(&model, &[0.0, 0.5, 0.0], stop.z);
        assert!((base_of(&turned) - b0).norm() < 1e-12);
        assert!((turned.z - (stop.z - HEADING_RAD)).abs() < 1e-12);
    }

    #[test]
    fn the_heading_continues_from_the_previous_stop_without_extra_turns() {
        let model = RobotModel::vincitech();
        let a = anchors();
        let got = a.decode(&model, &[0.0, 0.5, 0.5], 0.3 + 4.0 * std::f64::consts::PI);
        assert!((got.z - (0.3 + 4.0 * std::f64::consts::PI)).abs() < 1e-9);
    }

    #[test]
    fn no_stops_give_no_anchors() {
        assert!(MapAnchors::new(vec![], Vector2::zeros()).is_none());
    }
}
