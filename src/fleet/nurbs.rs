//! Planar NURBS curves (non-uniform rational B-splines) with a clamped knot vector, as VDA 5050
//! carries edge trajectories: `degree`, `knotVector` in [0, 1] of length
//! `controlPoints + degree + 1`, and `controlPoints[{x, y, weight}]`.
//!
//! The curve is C(u) = Σ N_i,p(u) w_i P_i / Σ N_i,p(u) w_i (Piegl & Tiller, *The NURBS Book*,
//! eq. 4.1), evaluated by de Boor's algorithm on the homogeneous points (w x, w y, w).

use nalgebra::{Vector2, Vector3};
use serde::Serialize;

/// Highest degree a [`Nurbs`] may have (evaluation works on a fixed-size stack buffer).
pub const MAX_DEGREE: usize = 7;

/// One control point in the world frame [m] with its weight (> 0).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct ControlPoint {
    pub x: f64,
    pub y: f64,
    pub weight: f64,
}

/// Why a set of NURBS parameters is not a valid clamped curve.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NurbsError {
    #[error("degree: must be in 1..={MAX_DEGREE}, got {0}")]
    Degree(usize),
    #[error("controlPoints: {got} control points, a degree-{degree} curve needs at least {}", degree + 1)]
    TooFewControlPoints { got: usize, degree: usize },
    #[error("knotVector: {got} knots, must be controlPoints + degree + 1 = {expected}")]
    KnotCount { got: usize, expected: usize },
    #[error("knotVector[{index}] = {value}: {rule}")]
    Knot {
        index: usize,
        value: f64,
        rule: &'static str,
    },
    #[error("controlPoints[{index}]: {rule}")]
    ControlPoint { index: usize, rule: &'static str },
}

/// A validated planar NURBS curve with a clamped knot vector on [0, 1].
#[derive(Debug, Clone, PartialEq, Serialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(rename_all = "camelCase")]
pub struct Nurbs {
    degree: usize,
    knot_vector: Vec<f64>,
    control_points: Vec<ControlPoint>,
}

impl Nurbs {
    /// Check and build a curve: finite non-decreasing knots in [0, 1], clamped (the first and
    /// the last `degree + 1` knots are 0 and 1), finite control points, finite positive
    /// weights.
    pub fn new(
        degree: usize,
        knot_vector: Vec<f64>,
        control_points: Vec<ControlPoint>,
    ) -> Result<Nurbs, NurbsError> {
        if !(1..=MAX_DEGREE).contains(&degree) {
            return Err(NurbsError::Degree(degree));
        }
        let n = control_points.len();
        if n < degree + 1 {
            return Err(NurbsError::TooFewControlPoints { got: n, degree });
        }
        if knot_vector.len() != n + degree + 1 {
            return Err(NurbsError::KnotCount {
                got: knot_vector.len(),
                expected: n + degree + 1,
            });
        }
        let last = knot_vector.len() - 1;
        for (index, &value) in knot_vector.iter().enumerate() {
            let rule = if !value.is_finite() {
                Some("must be finite")
            } else if !(0.0..=1.0).contains(&value) {
                Some("must lie in [0, 1]")
            } else if index > 0 && value < knot_vector[index - 1] {
                Some("must not be smaller than the knot before it")
            } else if index <= degree && value != 0.0 {
                Some("must be 0 (clamped start: the first degree + 1 knots are 0)")
            } else if index + degree >= last && value != 1.0 {
                Some("must be 1 (clamped end: the last degree + 1 knots are 1)")
            } else {
                None
            };
            if let Some(rule) = rule {
                return Err(NurbsError::Knot { index, value, rule });
            }
        }
        for (index, p) in control_points.iter().enumerate() {
            if !(p.x.is_finite() && p.y.is_finite()) {
                return Err(NurbsError::ControlPoint {
                    index,
                    rule: "x and y must be finite",
                });
            }
            if !(p.weight.is_finite() && p.weight > 0.0) {
                return Err(NurbsError::ControlPoint {
                    index,
                    rule: "weight must be finite and positive",
                });
            }
        }
        Ok(Nurbs {
            degree,
            knot_vector,
            control_points,
        })
    }

    pub fn degree(&self) -> usize {
        self.degree
    }
    pub fn knot_vector(&self) -> &[f64] {
        &self.knot_vector
    }
    pub fn control_points(&self) -> &[ControlPoint] {
        &self.control_points
    }

    /// Index k of the knot span [u_k, u_{k+1}) holding `u`, in `degree..=n−1` (n control
    /// points); the end u = 1 belongs to the last non-empty span.
    pub fn span(&self, u: f64) -> usize {
        find_span(&self.knot_vector, self.degree, self.control_points.len(), u)
    }

    /// The curve point C(u) [m] by de Boor's algorithm on homogeneous coordinates; `u` is
    /// clamped to [0, 1] (a NaN parameter gives a NaN point).
    pub fn point(&self, u: f64) -> Vector2<f64> {
        let p = self.degree;
        let u = u.clamp(0.0, 1.0);
        let k = self.span(u);
        let t = &self.knot_vector;
        let mut d = [Vector3::zeros(); MAX_DEGREE + 1];
        for (j, dj) in d.iter_mut().enumerate().take(p + 1) {
            let c = &self.control_points[j + k - p];
            *dj = Vector3::new(c.weight * c.x, c.weight * c.y, c.weight);
        }
        for r in 1..=p {
            for j in (r..=p).rev() {
                let i = j + k - p;
                let denom = t[i + p + 1 - r] - t[i];
                let alpha = if denom > 0.0 { (u - t[i]) / denom } else { 0.0 };
                d[j] = d[j - 1] * (1.0 - alpha) + d[j] * alpha;
            }
        }
        d[p].xy() / d[p].z
    }
}

/// The knot span of `u` for `n` control points of degree `p` (Piegl & Tiller, A2.1).
pub(crate) fn find_span(knots: &[f64], p: usize, n: usize, u: f64) -> usize {
    if u >= knots[n] {
        return n - 1;
    }
    if u <= knots[p] {
        return p;
    }
    let (mut lo, mut hi) = (p, n);
    while hi - lo > 1 {
        let mid = (lo + hi) / 2;
        if knots[mid] <= u {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

/// The `p + 1` non-zero B-spline basis functions N_{k−p..=k, p}(u) on span `k`, by the
/// triangular scheme of Piegl & Tiller A2.2 (eq. 2.5); `out` must hold `p + 1` values.
pub(crate) fn basis_functions(knots: &[f64], p: usize, k: usize, u: f64, out: &mut [f64]) {
    let mut left = [0.0; MAX_DEGREE + 1];
    let mut right = [0.0; MAX_DEGREE + 1];
    out[0] = 1.0;
    for j in 1..=p {
        left[j] = u - knots[k + 1 - j];
        right[j] = knots[k + j] - u;
        let mut saved = 0.0;
        for r in 0..j {
            let denom = right[r + 1] + left[j - r];
            let temp = if denom != 0.0 { out[r] / denom } else { 0.0 };
            out[r] = saved + right[r + 1] * temp;
            saved = left[j - r] * temp;
        }
        out[j] = saved;
    }
}
