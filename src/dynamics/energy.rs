//! Power without regeneration and its integral over a sampled trajectory (4.32)–(4.42).

use super::rnea::Coords;
use crate::robot::N_JOINTS;

/// Signed mechanical power of each actuator group: `[F·ṙ, τ_z θ̇, τ_1 q̇_1 .. τ_6 q̇_6]` [W].
pub type PowerTerms = [f64; 8];

/// The signed power terms from generalized forces `tau` and velocities `qd`.
#[inline]
pub fn power_terms(tau: &Coords, qd: &Coords) -> PowerTerms {
    let mut p = [0.0; 8];
    p[0] = tau[0] * qd[0] + tau[1] * qd[1];
    p[1] = tau[2] * qd[2];
    for i in 0..N_JOINTS {
        p[2 + i] = tau[3 + i] * qd[3 + i];
    }
    p
}

/// Arm power drawn, `Σ |τ_i q̇_i|` (4.41) [W].
#[inline]
pub fn arm_power(terms: &PowerTerms) -> f64 {
    terms[2..].iter().map(|p| p.abs()).sum()
}

/// Platform power drawn, `|F·ṙ| + |τ_z θ̇|` (4.35), (4.37) [W].
#[inline]
pub fn platform_power(terms: &PowerTerms) -> f64 {
    terms[0].abs() + terms[1].abs()
}

/// Energy drawn from the battery, split by subsystem [J].
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct Energy {
    /// Energy drawn by the arm [J].
    pub arm_j: f64,
    /// Energy drawn by the platform [J].
    pub platform_j: f64,
}

impl Energy {
    pub fn total_j(&self) -> f64 {
        self.arm_j + self.platform_j
    }
}

impl std::ops::Add for Energy {
    type Output = Energy;
    fn add(self, o: Energy) -> Energy {
        Energy {
            arm_j: self.arm_j + o.arm_j,
            platform_j: self.platform_j + o.platform_j,
        }
    }
}

impl std::ops::AddAssign for Energy {
    fn add_assign(&mut self, o: Energy) {
        *self = *self + o;
    }
}

/// Fractions of an interval between two samples at which the power is evaluated in addition
/// to its ends: the interior nodes of the four-point Gauss–Lobatto rule, `(1 ∓ 1/√5)/2`.
pub const INTERIOR_NODES: [f64; 2] = [0.276_393_202_250_021, 0.723_606_797_749_979];

/// Integrates `|p(t)|` of every power term over successive intervals (4.32), (4.38), (4.42).
///
/// On each interval the term is interpolated by the cubic through its values at the two ends
/// and the two [`INTERIOR_NODES`]; the cubic's sign changes inside the interval are located and
/// `|cubic|` is integrated exactly piece by piece. Where a term keeps its sign this is the
/// four-point Gauss–Lobatto rule (exact up to degree 5); where it changes sign the kink of
/// |p| costs no accuracy. The rule is exact for any power term that is a cubic in time
/// between samples, e.g. `m a·v` of the rest-to-rest cubic platform move. Deterministic and
/// allocation-free.
#[derive(Debug, Clone, Default)]
pub struct EnergyAccumulator {
    last: Option<(f64, PowerTerms)>,
    pub energy: Energy,
}

/// Monomial coefficients `[c0, c1, c2, c3]` on x ∈ [0, 1] of the cubic through
/// `f = [f(0), f(x1), f(x2), f(1)]` at the nodes `[0, x1, x2, 1]` (Newton divided differences).
#[inline]
fn cubic_through_nodes(f: [f64; 4]) -> [f64; 4] {
    let x = [0.0, INTERIOR_NODES[0], INTERIOR_NODES[1], 1.0];
    let mut d = f;
    for j in 1..4 {
        for i in (j..4).rev() {
            d[i] = (d[i] - d[i - 1]) / (x[i] - x[i - j]);
        }
    }
    // p(x) = d0 + d1 x + d2 x(x − x1) + d3 x(x − x1)(x − x2)
    let (x1, x2) = (x[1], x[2]);
    [
        d[0],
        d[1] - d[2] * x1 + d[3] * x1 * x2,
        d[2] - d[3] * (x1 + x2),
        d[3],
    ]
}

#[inline]
fn cubic_value(c: &[f64; 4], x: f64) -> f64 {
    ((c[3] * x + c[2]) * x + c[1]) * x + c[0]
}

#[inline]
fn cubic_antiderivative(c: &[f64; 4], x: f64) -> f64 {
    (((0.25 * c[3] * x + c[2] / 3.0) * x + 0.5 * c[1]) * x + c[0]) * x
}

/// The root of `c` in `[a, b]`, where `c` is monotone and changes sign (bisection to the
/// resolution of f64).
#[inline]
fn bisect(c: &[f64; 4], mut a: f64, mut b: f64) -> f64 {
    let negative_at_a = cubic_value(c, a) < 0.0;
    for _ in 0..64 {
        let m = 0.5 * (a + b);
        if m <= a || m >= b {
            break;
        }
        if (cubic_value(c, m) < 0.0) == negative_at_a {
            a = m;
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
}

/// `∫₀¹ |p(x)| dx` for the cubic `p` through `f` at the nodes `[0, x1, x2, 1]`.
#[inline]
fn abs_cubic_integral(f: [f64; 4]) -> f64 {
    let c = cubic_through_nodes(f);
    // Monotone pieces between the critical points of p (roots of 3c3 x² + 2c2 x + c1).
    let mut breaks = [0.0, 1.0, 1.0, 1.0];
    let mut n_breaks = 1;
    let (qa, qb, qc) = (3.0 * c[3], 2.0 * c[2], c[1]);
    let push_break = |x: f64, breaks: &mut [f64; 4], n: &mut usize| {
        if x > 0.0 && x < 1.0 {
            breaks[*n] = x;
            *n += 1;
        }
    };
    if qa != 0.0 {
        let disc = qb * qb - 4.0 * qa * qc;
        if disc > 0.0 {
            let r = disc.sqrt();
            // Numerically stable pair of roots.
            let q = -0.5 * (qb + qb.signum() * r);
            let (mut r1, mut r2) = (q / qa, if q != 0.0 { qc / q } else { q / qa });
            if r1 > r2 {
                std::mem::swap(&mut r1, &mut r2);
            }
            push_break(r1, &mut breaks, &mut n_breaks);
            push_break(r2, &mut breaks, &mut n_breaks);
        }
    } else if qb != 0.0 {
        push_break(-qc / qb, &mut breaks, &mut n_breaks);
    }
    breaks[n_breaks] = 1.0;
    // p keeps its sign between consecutive roots; each monotone piece holds at most one.
    let mut total = 0.0;
    let mut f_from = 0.0; // antiderivative at 0
    for i in 0..n_breaks {
        let (a, b) = (breaks[i], breaks[i + 1]);
        let (pa, pb) = (cubic_value(&c, a), cubic_value(&c, b));
        if pa != 0.0 && pb != 0.0 && (pa < 0.0) != (pb < 0.0) {
            let f_root = cubic_antiderivative(&c, bisect(&c, a, b));
            total += (f_root - f_from).abs();
            f_from = f_root;
        }
    }
    total + (cubic_antiderivative(&c, 1.0) - f_from).abs()
}

impl EnergyAccumulator {
    pub fn new() -> Self {
        Self::default()
    }

    /// Add the sample at time `t_s` [s] (times must increase), with the power terms at the
    /// [`INTERIOR_NODES`] of the interval from the previous sample (ignored for the first).
    #[inline]
    pub fn push(&mut self, t_s: f64, interior: &[PowerTerms; 2], terms: &PowerTerms) {
        if let Some((t0, p0)) = self.last {
            let dt = t_s - t0;
            let term = |i: usize| {
                abs_cubic_integral([p0[i], interior[0][i], interior[1][i], terms[i]]) * dt
            };
            self.energy.platform_j += term(0) + term(1);
            for i in 2..8 {
                self.energy.arm_j += term(i);
            }
        }
        self.last = Some((t_s, *terms));
    }
}
