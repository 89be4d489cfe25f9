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

/// Integrates `|p(t)|` of every power term over successive samples (4.32), (4.38), (4.42).
///
/// On each interval between two samples the term is interpolated by the cubic through its
/// values at the four nearest samples — the interval's two ends and one sample on each side,
/// or the first or last four samples for the first and last interval — and `|cubic|` is
/// integrated exactly, its sign changes inside the interval located piece by piece, so the
/// kink of |p| costs no accuracy. The rule is exact for any power term that is a cubic in time
/// over the whole segment, e.g. `m a·v` of the rest-to-rest cubic platform move, and its error
/// is of fourth order in the sample spacing for a smooth one; it needs the power at the
/// samples only (one Newton–Euler pass per sample). With fewer than four samples the
/// polynomial through all of them is used. Deterministic and allocation-free; call
/// [`EnergyAccumulator::finish`] after the last sample.
#[derive(Debug, Clone, Default)]
pub struct EnergyAccumulator {
    /// The last (up to) four samples, oldest first.
    window: [(f64, PowerTerms); 4],
    /// Samples pushed so far.
    count: usize,
    energy: Energy,
}

/// The Lagrange basis of the abscissae `nodes` (at most four) in monomial form: row j holds
/// the coefficients `[c0, c1, c2, c3]` of `L_j(x) = Π_{m≠j} (x − x_m) / (x_j − x_m)`, so the
/// polynomial of degree `nodes.len() − 1` through values `f` at `nodes` is `Σ_j f_j L_j`.
#[inline]
pub(super) fn lagrange_basis(nodes: &[f64]) -> [[f64; 4]; 4] {
    let n = nodes.len();
    let mut basis = [[0.0; 4]; 4];
    for (j, row) in basis.iter_mut().enumerate().take(n) {
        // Π_{m≠j} (x − x_m), built up one factor at a time.
        let mut c = [0.0; 4];
        c[0] = 1.0;
        let mut degree = 0;
        let mut denominator = 1.0;
        for (m, &x_m) in nodes.iter().enumerate() {
            if m == j {
                continue;
            }
            for k in (0..=degree).rev() {
                c[k + 1] += c[k];
                c[k] *= -x_m;
            }
            degree += 1;
            denominator *= nodes[j] - x_m;
        }
        for (r, v) in row.iter_mut().zip(c) {
            *r = v / denominator;
        }
    }
    basis
}

#[inline]
fn cubic_value(c: &[f64; 4], x: f64) -> f64 {
    ((c[3] * x + c[2]) * x + c[1]) * x + c[0]
}

#[inline]
fn cubic_antiderivative(c: &[f64; 4], x: f64) -> f64 {
    (((0.25 * c[3] * x + c[2] / 3.0) * x + 0.5 * c[1]) * x + c[0]) * x
}

/// The root of `c` in `[a, b]`, where `c` is monotone and changes sign: Newton's method from
/// the secant point, kept inside the shrinking bracket (a bisection step where Newton would
/// leave it), to the resolution of f64. An error δ in the root changes `∫|p|` by O(p′ δ²).
#[inline]
fn root_between(c: &[f64; 4], mut a: f64, mut b: f64) -> f64 {
    let (pa, pb) = (cubic_value(c, a), cubic_value(c, b));
    let negative_at_a = pa < 0.0;
    let mut x = a - pa * (b - a) / (pb - pa);
    if !(x > a && x < b) {
        x = 0.5 * (a + b);
    }
    for _ in 0..64 {
        let p = cubic_value(c, x);
        if p == 0.0 {
            return x;
        }
        if (p < 0.0) == negative_at_a {
            a = x;
        } else {
            b = x;
        }
        let slope = (3.0 * c[3] * x + 2.0 * c[2]) * x + c[1];
        let newton = x - p / slope;
        let next = if newton > a && newton < b {
            newton
        } else {
            0.5 * (a + b)
        };
        if (next - x).abs() <= 2.0 * f64::EPSILON * x.abs().max(f64::MIN_POSITIVE)
            || next <= a
            || next >= b
        {
            return next;
        }
        x = next;
    }
    x
}

/// The Bernstein coefficients on [0, 1] of the cubic with monomial coefficients `c`:
/// `b0 = c0, b1 = c0 + c1/3, b2 = c0 + (2c1 + c2)/3, b3 = c0 + c1 + c2 + c3`.
#[inline]
pub(super) fn to_bernstein(c: &[f64; 4]) -> [f64; 4] {
    [
        c[0],
        c[0] + c[1] / 3.0,
        c[0] + (2.0 * c[1] + c[2]) / 3.0,
        c[0] + c[1] + c[2] + c[3],
    ]
}

/// `∫₀¹ |p(x)| dx` for the cubic `p` with monomial coefficients `c`.
#[inline]
pub(super) fn abs_cubic_integral(c: [f64; 4]) -> f64 {
    // Without a sign change in [0, 1] the integral is |P(1)|. The Bernstein coefficients of
    // p on [0, 1] enclose it (convex hull), so when they share a strict sign there is none.
    if c == [0.0; 4] {
        return 0.0;
    }
    let bernstein = to_bernstein(&c);
    if bernstein.iter().all(|&b| b > 0.0) || bernstein.iter().all(|&b| b < 0.0) {
        return cubic_antiderivative(&c, 1.0).abs();
    }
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
            let f_root = cubic_antiderivative(&c, root_between(&c, a, b));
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

    /// Add the sample at time `t_s` [s] (times must increase) with its power terms.
    #[inline]
    pub fn push(&mut self, t_s: f64, terms: &PowerTerms) {
        if self.count < 4 {
            self.window[self.count] = (t_s, *terms);
        } else {
            self.window.rotate_left(1);
            self.window[3] = (t_s, *terms);
        }
        self.count += 1;
        match self.count {
            // The first interval from the first four samples, the second centred on them.
            4 => {
                self.integrate(self.window, 0);
                self.integrate(self.window, 1);
            }
            // The interval before the newest sample's predecessor, centred.
            c if c > 4 => self.integrate(self.window, 1),
            _ => {}
        }
    }

    /// The energy of all samples pushed: adds the intervals that were waiting for later
    /// samples (the last one, or all of them with fewer than four samples).
    pub fn finish(mut self) -> Energy {
        match self.count {
            0 | 1 => {}
            2 | 3 => {
                for interval in 0..self.count - 1 {
                    self.integrate(self.window, interval);
                }
            }
            _ => self.integrate(self.window, 2),
        }
        self.energy
    }

    /// Add `∫|p|` over the interval from `window[interval]` to `window[interval + 1]`, `p` the
    /// polynomial through the first `min(count, 4)` samples of `window`.
    #[inline]
    fn integrate(&mut self, window: [(f64, PowerTerms); 4], interval: usize) {
        let n = self.count.min(4);
        let (t0, t1) = (window[interval].0, window[interval + 1].0);
        let dt = t1 - t0;
        let mut nodes = [0.0; 4];
        for (x, (t, _)) in nodes.iter_mut().zip(&window[..n]) {
            *x = (t - t0) / dt;
        }
        if n == 4 {
            let uniform = &UNIFORM[interval];
            if nodes
                .iter()
                .zip(&uniform.nodes)
                .all(|(x, u)| (x - u).abs() <= UNIFORM_TOLERANCE)
            {
                self.integrate_uniform(window, uniform, dt);
                return;
            }
        }
        let basis = lagrange_basis(&nodes[..n]);
        let term = |i: usize| {
            let mut c = [0.0; 4];
            for (row, (_, p)) in basis.iter().zip(&window[..n]) {
                for (ck, bk) in c.iter_mut().zip(row) {
                    *ck += p[i] * bk;
                }
            }
            abs_cubic_integral(c) * dt
        };
        self.add_terms(term);
    }

    /// Add the interval's energy of every power term, `term(i)` of term i: terms 0 and 1 to
    /// the platform, 2–7 to the arm.
    #[inline]
    fn add_terms(&mut self, term: impl Fn(usize) -> f64) {
        self.energy.platform_j += term(0) + term(1);
        for i in 2..8 {
            self.energy.arm_j += term(i);
        }
    }

    /// [`Self::integrate`] on four uniformly spaced samples: the Bernstein coefficients of
    /// each term's cubic on the interval are fixed combinations of its four values, and where
    /// none is of the other sign than the rest the cubic keeps its sign on the interval
    /// (convex hull), so `∫₀¹ |p| = |mean of the coefficients|`; only a term that may change
    /// sign is integrated piece by piece ([`abs_cubic_integral`]).
    #[inline]
    fn integrate_uniform(
        &mut self,
        window: [(f64, PowerTerms); 4],
        uniform: &UniformInterval,
        dt: f64,
    ) {
        // b[k][i]: the k-th Bernstein coefficient of term i, all terms at once.
        let mut b = [[0.0; 8]; 4];
        for (bk, row) in b.iter_mut().zip(&uniform.bernstein) {
            for (weight, (_, values)) in row.iter().zip(&window) {
                for (x, v) in bk.iter_mut().zip(values) {
                    *x += weight * v;
                }
            }
        }
        let term = |i: usize| {
            let coefficients = [b[0][i], b[1][i], b[2][i], b[3][i]];
            if coefficients.iter().all(|&x| x >= 0.0) || coefficients.iter().all(|&x| x <= 0.0) {
                return 0.25 * coefficients.iter().sum::<f64>().abs() * dt;
            }
            let mut c = [0.0; 4];
            for (row, (_, values)) in uniform.basis.iter().zip(&window) {
                for (ck, bk) in c.iter_mut().zip(row) {
                    *ck += values[i] * bk;
                }
            }
            abs_cubic_integral(c) * dt
        };
        self.add_terms(term);
    }
}

/// Largest deviation of a sample's relative abscissa from the uniform pattern for which
/// [`UNIFORM`] stands in for the exact Lagrange basis (samples at `dt · k` deviate by
/// rounding only, ~1e-15; the cubic through the values moves by that relative amount).
const UNIFORM_TOLERANCE: f64 = 1e-9;

/// The cubic through four uniformly spaced samples, for one of the three intervals of the
/// window: the samples' abscissae relative to the interval (`[0, 1, 2, 3]`, `[−1, 0, 1, 2]`,
/// `[−2, −1, 0, 1]` for intervals 0, 1, 2), its Lagrange basis in monomial form, and the
/// Bernstein coefficients on the interval of each basis polynomial (row k: the weights of
/// the four values in the k-th coefficient).
struct UniformInterval {
    nodes: [f64; 4],
    basis: [[f64; 4]; 4],
    bernstein: [[f64; 4]; 4],
}

impl UniformInterval {
    fn new(first: f64) -> Self {
        let nodes = [first, first + 1.0, first + 2.0, first + 3.0];
        let basis = lagrange_basis(&nodes);
        let mut bernstein = [[0.0; 4]; 4];
        for (j, c) in basis.iter().enumerate() {
            for (k, bk) in to_bernstein(c).into_iter().enumerate() {
                bernstein[k][j] = bk;
            }
        }
        UniformInterval {
            nodes,
            basis,
            bernstein,
        }
    }
}

static UNIFORM: std::sync::LazyLock<[UniformInterval; 3]> = std::sync::LazyLock::new(|| {
    [
        UniformInterval::new(0.0),
        UniformInterval::new(-1.0),
        UniformInterval::new(-2.0),
    ]
});
