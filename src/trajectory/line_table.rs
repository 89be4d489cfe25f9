//! The joint path of a task line (4.21) tabulated over the line fraction σ, for evaluating the
//! same line under many time laws (stage 2 varies only the timing of a task line).
//!
//! Along the line the joints depend on σ alone: `q(σ)` by inverse kinematics on the tracked
//! branch, and with `ẋ = [ℓ σ̇; 0]` (ℓ the line's displacement, orientation fixed)
//!
//! ```text
//! q̇ = J⁻¹ [ℓ; 0] σ̇ = q′(σ) σ̇,
//! q̈ = J⁻¹ ([ℓ σ̈; 0] − J̇ q̇) = q′(σ) σ̈ + q″(σ) σ̇²,   q″(σ) = −J⁻¹ (J̇ q̇)|_{q̇ = q′(σ)},
//! ```
//!
//! since `J̇ q̇` is quadratic in `q̇`. The table holds the exact `q`, `q′`, `q″` at `K + 1`
//! uniform knots ([`TaskLine::joint_state`] at `σ̇ = 1`, `σ̈ = 0`); between knots the quintic
//! Hermite interpolant of these values stands in for the inverse kinematics: its error in
//! `q` is `O(Δ⁶)`, in `q′` `O(Δ⁵)` and in `q″` `O(Δ⁴)` for knot spacing `Δ = 1/K`. A plan's
//! own samples are always computed exactly; the table serves the optimizer's evaluations.

use super::{JointMotion, TaskLine, TaskLineError};
use crate::robot::{RobotData, RobotModel};
use nalgebra::Vector6;

/// Knot intervals of a [`LineTable`]: 1/128 of the line, where the interpolant's error
/// stays below 1e-9 rad in q and 1e-6 relative in q̈ on the thesis' task lines (tested).
pub const LINE_TABLE_INTERVALS: usize = 128;

/// `q`, `dq/dσ` and `d²q/dσ²` at one knot.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Knot {
    q: Vector6<f64>,
    dq: Vector6<f64>,
    ddq: Vector6<f64>,
}

/// A task line's joint path `q(σ)` with its σ-derivatives at uniform knots (module doc).
#[derive(Debug, Clone, PartialEq)]
pub struct LineTable {
    knots: Vec<Knot>,
}

impl LineTable {
    /// Tabulate `line` at `intervals + 1` knots, walking the line in its direction of motion
    /// (from σ = 0 inwards, from σ = 1 outwards) from the arm configuration `q_hint` for
    /// branch continuity, as a sampled walk of the line does. Fails where the walk would:
    /// an unreachable point, a lost branch, a singular Jacobian.
    pub fn new(
        model: &RobotModel,
        data: &mut RobotData,
        line: &TaskLine,
        outward: bool,
        q_hint: &Vector6<f64>,
        intervals: usize,
    ) -> Result<Self, TaskLineError> {
        let intervals = intervals.max(1);
        let zero = Knot {
            q: Vector6::zeros(),
            dq: Vector6::zeros(),
            ddq: Vector6::zeros(),
        };
        let mut knots = vec![zero; intervals + 1];
        let mut q_prev = *q_hint;
        for step in 0..=intervals {
            let k = if outward { intervals - step } else { step };
            let sigma = k as f64 / intervals as f64;
            let m = line.joint_state(model, data, sigma, 1.0, 0.0, &q_prev)?;
            knots[k] = Knot {
                q: m.q,
                dq: m.qd,
                ddq: m.qdd,
            };
            q_prev = m.q;
        }
        Ok(LineTable { knots })
    }

    /// Joint coordinates, rates and accelerations at line fraction `sigma` ∈ [0, 1] moving at
    /// `sigma_dot`, `sigma_ddot`: the knots' quintic Hermite interpolant (module doc).
    #[inline]
    pub fn joint_state(&self, sigma: f64, sigma_dot: f64, sigma_ddot: f64) -> JointMotion {
        let intervals = self.knots.len() - 1;
        let x = sigma.clamp(0.0, 1.0) * intervals as f64;
        let i = (x.floor() as usize).min(intervals - 1);
        let u = x - i as f64;
        let h = 1.0 / intervals as f64;
        let (a, b) = (&self.knots[i], &self.knots[i + 1]);
        let [w, wd, wdd] = hermite5(u);
        // Values, first and second derivatives in u: the σ-derivatives times h and h².
        let p = |k: usize, f: &[f64; 6]| {
            f[0] * a.q[k]
                + f[1] * h * a.dq[k]
                + f[2] * h * h * a.ddq[k]
                + f[3] * h * h * b.ddq[k]
                + f[4] * h * b.dq[k]
                + f[5] * b.q[k]
        };
        let q = Vector6::from_fn(|k, _| p(k, &w));
        let dq = Vector6::from_fn(|k, _| p(k, &wd) / h);
        let ddq = Vector6::from_fn(|k, _| p(k, &wdd) / (h * h));
        JointMotion {
            q,
            qd: dq * sigma_dot,
            qdd: dq * sigma_ddot + ddq * (sigma_dot * sigma_dot),
        }
    }
}

/// The quintic Hermite basis on [0, 1] and its first two derivatives at `u`, in the order
/// `[p0, m0, a0, a1, m1, p1]` (value, slope and curvature at 0; curvature, slope and value
/// at 1).
#[inline]
fn hermite5(u: f64) -> [[f64; 6]; 3] {
    let (u2, u3) = (u * u, u * u * u);
    let (u4, u5) = (u3 * u, u3 * u2);
    let value = [
        1.0 - 10.0 * u3 + 15.0 * u4 - 6.0 * u5,
        u - 6.0 * u3 + 8.0 * u4 - 3.0 * u5,
        0.5 * u2 - 1.5 * u3 + 1.5 * u4 - 0.5 * u5,
        0.5 * u3 - u4 + 0.5 * u5,
        -4.0 * u3 + 7.0 * u4 - 3.0 * u5,
        10.0 * u3 - 15.0 * u4 + 6.0 * u5,
    ];
    let slope = [
        -30.0 * u2 + 60.0 * u3 - 30.0 * u4,
        1.0 - 18.0 * u2 + 32.0 * u3 - 15.0 * u4,
        u - 4.5 * u2 + 6.0 * u3 - 2.5 * u4,
        1.5 * u2 - 4.0 * u3 + 2.5 * u4,
        -12.0 * u2 + 28.0 * u3 - 15.0 * u4,
        30.0 * u2 - 60.0 * u3 + 30.0 * u4,
    ];
    let curvature = [
        -60.0 * u + 180.0 * u2 - 120.0 * u3,
        -36.0 * u + 96.0 * u2 - 60.0 * u3,
        1.0 - 9.0 * u + 18.0 * u2 - 10.0 * u3,
        3.0 * u - 12.0 * u2 + 10.0 * u3,
        -24.0 * u + 84.0 * u2 - 60.0 * u3,
        60.0 * u - 180.0 * u2 + 120.0 * u3,
    ];
    [value, slope, curvature]
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn the_hermite_basis_reproduces_any_quintic_with_its_derivatives(
            c in proptest::array::uniform6(-10.0f64..10.0),
            u in 0.0f64..1.0,
        ) {
            // p(u) = Σ c_j u^j and its derivatives, in closed form.
            let p = |x: f64| (0..6).map(|j| c[j] * x.powi(j as i32)).sum::<f64>();
            let dp = |x: f64| (1..6).map(|j| j as f64 * c[j] * x.powi(j as i32 - 1)).sum::<f64>();
            let ddp = |x: f64| {
                (2..6).map(|j| (j * (j - 1)) as f64 * c[j] * x.powi(j as i32 - 2)).sum::<f64>()
            };
            let ends = [p(0.0), dp(0.0), ddp(0.0), ddp(1.0), dp(1.0), p(1.0)];
            let [w, wd, wdd] = hermite5(u);
            let mix = |f: &[f64; 6]| f.iter().zip(&ends).map(|(a, b)| a * b).sum::<f64>();
            prop_assert!((mix(&w) - p(u)).abs() < 1e-11);
            prop_assert!((mix(&wd) - dp(u)).abs() < 1e-10);
            prop_assert!((mix(&wdd) - ddp(u)).abs() < 1e-9);
        }
    }
}
