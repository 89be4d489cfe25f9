//! Segment durations from a path length and a maximum acceleration (4.26)–(4.31).

use crate::robot::RobotModel;
use nalgebra::{Vector3, Vector6};

/// A move shorter than this [s] is no move: the planners leave it out of the plan.
pub const MIN_MOVE_DURATION_S: f64 = 1e-9;

/// The rest-to-rest cubic `q0 + Δ(3τ² − 2τ³)` peaks at acceleration `6Δ/tf²`, hence
/// `tf = √(6 Δ / a_max)` (4.29) with NOTES 8.
pub fn rest_to_rest_duration_s(distance: f64, a_max: f64) -> f64 {
    (6.0 * distance.abs() / a_max).sqrt()
}

/// Platform move (4.30): the distance between the centres. A pure turn has no centre
/// distance, so the arc of the wheels (half-diagonal × |Δθ|) is used when it is longer —
/// an extension, the thesis' moves all translate.
pub fn platform_move_duration_s(
    model: &RobotModel,
    from: &Vector3<f64>,
    to: &Vector3<f64>,
    a_max: f64,
) -> f64 {
    let centre = (to.xy() - from.xy()).norm();
    let half_diagonal = model.platform.half_x_m.hypot(model.platform.half_y_m);
    let wheel_arc = half_diagonal * (to.z - from.z).abs();
    rest_to_rest_duration_s(centre.max(wheel_arc), a_max)
}

/// Arm move (4.31): the largest joint rotation scaled by `(L_m,1 + … + L_m,4)/π`.
pub fn arm_move_duration_s(
    model: &RobotModel,
    from: &Vector6<f64>,
    to: &Vector6<f64>,
    a_max: f64,
) -> f64 {
    let max_rotation = (to - from).abs().max();
    rest_to_rest_duration_s(
        model.arm_length_sum_m / std::f64::consts::PI * max_rotation,
        a_max,
    )
}

/// Task motion along the straight line: its length d_task.
pub fn task_line_duration_s(length_m: f64, a_max: f64) -> f64 {
    rest_to_rest_duration_s(length_m, a_max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn the_duration_rule_gives_peak_acceleration_a_max_for_the_cubic() {
        let (d, a) = (2.0, 3.0);
        let tf = rest_to_rest_duration_s(d, a);
        assert_relative_eq!(tf, 2.0);
        // peak acceleration of d(3τ² − 2τ³) is 6d/tf²
        assert_relative_eq!(6.0 * d / (tf * tf), a);
    }

    #[test]
    fn arm_and_platform_durations_follow_4_30_and_4_31() {
        let m = RobotModel::vincitech();
        let from = Vector6::zeros();
        let mut to = Vector6::zeros();
        to[2] = std::f64::consts::PI; // half a turn of one joint ≙ 0.8 m
        assert_relative_eq!(
            arm_move_duration_s(&m, &from, &to, 3.0),
            (6.0f64 * 0.8 / 3.0).sqrt()
        );
        let p = platform_move_duration_s(
            &m,
            &Vector3::new(0.0, 0.0, 0.0),
            &Vector3::new(3.0, 4.0, 0.1),
            3.0,
        );
        assert_relative_eq!(p, (6.0f64 * 5.0 / 3.0).sqrt());
        let turn =
            platform_move_duration_s(&m, &Vector3::zeros(), &Vector3::new(0.0, 0.0, 1.0), 3.0);
        assert!(turn > 0.0);
    }
}
