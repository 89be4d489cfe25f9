//! Fourth-order polynomial paths in the path coordinate s ∈ [0, 1] (4.9)–(4.12), (4.20).

use nalgebra::SVector;

/// `q(s) = p1 + p2 s + p3 s² + p4 s³ + p5 s⁴` with `q(0) = q0`, `q(1) = qf` and zero slope at
/// both ends; `p5` is the free (optimisation) coefficient per coordinate.
///
/// Coefficients by NOTES 7 (the printed (4.12) is misprinted): `p1 = q0`, `p2 = 0`,
/// `p3 = 3Δ + p5`, `p4 = −2Δ − 2 p5`, Δ = qf − q0. The deviation from the cubic (p5 = 0) is
/// `p5 s²(1 − s)²`, at most `0.0625 p5` at s = ½ (Appendix B).
///
/// Beyond the thesis (its 6.2 recommends higher-order polynomials), an optional quintic
/// term `p6 · s²(1 − s)²(2s − 1)` with `p6 = c·Δ` reshapes the speed along the path without
/// moving its ends or end slopes: c < 0 flattens the speed profile (the peak speed of the
/// cubic, 1.5 Δ, drops to (1.5 + c/8) Δ at s = ½), which lowers the kinetic energy a move
/// without regeneration pays twice. c = 0 is the thesis' quartic.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuarticPath<const N: usize> {
    q0: SVector<f64, N>,
    p3: SVector<f64, N>,
    p4: SVector<f64, N>,
    p5: SVector<f64, N>,
    p6: SVector<f64, N>,
}

impl<const N: usize> QuarticPath<N> {
    /// The path from `q0` to `qf` with free coefficients `p5` (0 gives the cubic).
    pub fn new(q0: SVector<f64, N>, qf: SVector<f64, N>, p5: SVector<f64, N>) -> Self {
        let delta = qf - q0;
        QuarticPath {
            q0,
            p3: delta * 3.0 + p5,
            p4: delta * -2.0 - p5 * 2.0,
            p5,
            p6: SVector::zeros(),
        }
    }

    /// The path with the speed-shaping quintic term of coefficient `c` (see the type doc).
    pub fn with_shape(
        q0: SVector<f64, N>,
        qf: SVector<f64, N>,
        p5: SVector<f64, N>,
        c: f64,
    ) -> Self {
        let mut p = Self::new(q0, qf, p5);
        p.p6 = (qf - q0) * c;
        p
    }

    /// The coefficients `[q0, p3, p4, p5, p6]` of
    /// `q(s) = q0 + p3 s² + p4 s³ + p5 s⁴ + p6 (−s² + 4s³ − 5s⁴ + 2s⁵)` (4.12), (4.20) with
    /// the quintic term of the type doc.
    pub fn coefficients(&self) -> [SVector<f64, N>; 5] {
        [self.q0, self.p3, self.p4, self.p5, self.p6]
    }

    /// The path of the coefficients `[q0, p3, p4, p5, p6]` ([`Self::coefficients`]), taken as
    /// they are: `q(1) = q0 + p3 + p4 + p5` with zero end slopes only when they came from
    /// [`Self::new`] or [`Self::with_shape`].
    pub fn from_coefficients([q0, p3, p4, p5, p6]: [SVector<f64, N>; 5]) -> Self {
        QuarticPath { q0, p3, p4, p5, p6 }
    }

    /// The free coefficients p5.
    pub fn p5(&self) -> SVector<f64, N> {
        self.p5
    }

    /// The shape coefficient c (0 for the thesis' quartic).
    pub fn shape(&self) -> f64 {
        // p3 = 3Δ + p5 and p4 = −2Δ − 2p5 give Δ = p3·2 + p4 ... recover via q(1) − q0.
        let delta = self.p3 + self.p4 + self.p5;
        let (i, d) = delta.iter().enumerate().fold((0, 0.0f64), |acc, (i, d)| {
            if d.abs() > acc.1.abs() { (i, *d) } else { acc }
        });
        if d == 0.0 { 0.0 } else { self.p6[i] / d }
    }

    /// q(s), dq/ds, d²q/ds².
    #[inline]
    pub fn eval(&self, s: f64) -> (SVector<f64, N>, SVector<f64, N>, SVector<f64, N>) {
        let (s2, s3) = (s * s, s * s * s);
        let s4 = s2 * s2;
        let mut q = self.q0 + self.p3 * s2 + self.p4 * s3 + self.p5 * s4;
        let mut dq = self.p3 * (2.0 * s) + self.p4 * (3.0 * s2) + self.p5 * (4.0 * s3);
        let mut ddq = self.p3 * 2.0 + self.p4 * (6.0 * s) + self.p5 * (12.0 * s2);
        // e(s) = s²(1−s)²(2s−1) = −s² + 4s³ − 5s⁴ + 2s⁵
        q += self.p6 * (-s2 + 4.0 * s3 - 5.0 * s4 + 2.0 * s4 * s);
        dq += self.p6 * (-2.0 * s + 12.0 * s2 - 20.0 * s3 + 10.0 * s4);
        ddq += self.p6 * (-2.0 + 24.0 * s - 60.0 * s2 + 40.0 * s3);
        (q, dq, ddq)
    }

    /// Monomial coefficients `c0..c5` of q(s) = Σ c_j s^j per coordinate.
    fn monomials(&self) -> [SVector<f64, N>; 6] {
        [
            self.q0,
            SVector::zeros(),
            self.p3 - self.p6,
            self.p4 + self.p6 * 4.0,
            self.p5 - self.p6 * 5.0,
            self.p6 * 2.0,
        ]
    }

    /// Certified bounds `(lo, hi)` per coordinate of q(s) over `s ∈ [s_a, s_b]`: the extreme
    /// Bernstein coefficients of the path on that interval (the convex-hull property of the
    /// Bernstein form), widened by the rounding of their computation. They converge to the
    /// exact range as the interval shrinks; at the ends they are exact.
    pub fn range_on(&self, s_a: f64, s_b: f64) -> (SVector<f64, N>, SVector<f64, N>) {
        bernstein_range(&self.monomials(), s_a, s_b)
    }

    /// Bounds `(lo, hi)` per coordinate that contain [`Self::range_on`] of every interval
    /// within `[0, 1]`: the Bernstein coefficients of a sub-interval are convex combinations
    /// of those on `[0, 1]` (de Casteljau), so only the rounding widening can differ; it is
    /// covered by `1e-12 Σ_j 2^j |c_j|`, ten times the largest widening of any sub-interval
    /// (`1e-13 Σ_j |c_j| Σ_k C(j, k) s_a^(j−k) h^k ≤ 1e-13 Σ_j 2^j |c_j|`).
    pub fn range_bound(&self) -> (SVector<f64, N>, SVector<f64, N>) {
        let c = self.monomials();
        let (lo, hi) = bernstein_range(&c, 0.0, 1.0);
        let mut scale = SVector::<f64, N>::repeat(1e-14);
        for (j, cj) in c.iter().enumerate() {
            scale += cj.abs() * (1e-12 * f64::from(1u32 << j));
        }
        (lo - scale, hi + scale)
    }

    /// Certified ranges `((lo, hi) of dq/ds, (lo, hi) of d²q/ds²)` per coordinate over
    /// `s ∈ [s_a, s_b]` (Bernstein enclosures of the derivative polynomials, as
    /// [`Self::range_on`]).
    #[allow(clippy::type_complexity)]
    pub fn derivative_ranges_on(
        &self,
        s_a: f64,
        s_b: f64,
    ) -> (
        (SVector<f64, N>, SVector<f64, N>),
        (SVector<f64, N>, SVector<f64, N>),
    ) {
        let c = self.monomials();
        let zero = SVector::<f64, N>::zeros();
        let d1 = [c[1], c[2] * 2.0, c[3] * 3.0, c[4] * 4.0, c[5] * 5.0, zero];
        let d2 = [c[2] * 2.0, c[3] * 6.0, c[4] * 12.0, c[5] * 20.0, zero, zero];
        (
            bernstein_range(&d1, s_a, s_b),
            bernstein_range(&d2, s_a, s_b),
        )
    }

    /// d³q/ds³ at `s`.
    #[inline]
    pub fn third_derivative(&self, s: f64) -> SVector<f64, N> {
        let c = self.monomials();
        c[3] * 6.0 + c[4] * (24.0 * s) + c[5] * (60.0 * s * s)
    }

    /// Certified range `(lo, hi)` of d³q/ds³ per coordinate over `s ∈ [s_a, s_b]`.
    pub fn third_derivative_range_on(
        &self,
        s_a: f64,
        s_b: f64,
    ) -> (SVector<f64, N>, SVector<f64, N>) {
        let c = self.monomials();
        let zero = SVector::<f64, N>::zeros();
        let d3 = [c[3] * 6.0, c[4] * 24.0, c[5] * 60.0, zero, zero, zero];
        bernstein_range(&d3, s_a, s_b)
    }

    /// The jerk in time for `s(t)` with `ṡ`, `s̈`, `s⃛`:
    /// `q⃛ = q''' ṡ³ + 3 q'' ṡ s̈ + q' s⃛` (chain rule on (4.10)).
    #[inline]
    pub fn jerk_time(&self, s: f64, s_dot: f64, s_ddot: f64, s_dddot: f64) -> SVector<f64, N> {
        let (_, dq, ddq) = self.eval(s);
        self.third_derivative(s) * (s_dot * s_dot * s_dot)
            + ddq * (3.0 * s_dot * s_ddot)
            + dq * s_dddot
    }

    /// Certified bounds of `|dq/ds|` and `|d²q/ds²|` per coordinate over `s ∈ [s_a, s_b]`.
    pub fn derivative_bounds_on(&self, s_a: f64, s_b: f64) -> (SVector<f64, N>, SVector<f64, N>) {
        let (r1, r2) = self.derivative_ranges_on(s_a, s_b);
        let abs_max = |(lo, hi): (SVector<f64, N>, SVector<f64, N>)| lo.abs().sup(&hi.abs());
        (abs_max(r1), abs_max(r2))
    }

    /// Position, velocity and acceleration in time for `s(t)` with `ṡ`, `s̈` (chain rule (4.10)).
    #[inline]
    pub fn eval_time(
        &self,
        s: f64,
        s_dot: f64,
        s_ddot: f64,
    ) -> (SVector<f64, N>, SVector<f64, N>, SVector<f64, N>) {
        let (q, dq, ddq) = self.eval(s);
        (q, dq * s_dot, ddq * (s_dot * s_dot) + dq * s_ddot)
    }
}

/// Certified bounds `(lo, hi)` per coordinate of the quintic `Σ c_j s^j` over
/// `s ∈ [s_a, s_b]`: the extreme Bernstein coefficients on that interval (convex-hull
/// property), widened by the rounding of their computation.
pub(super) fn bernstein_range<const N: usize>(
    c: &[SVector<f64, N>; 6],
    s_a: f64,
    s_b: f64,
) -> (SVector<f64, N>, SVector<f64, N>) {
    const BINOMIAL: [[f64; 6]; 6] = [
        [1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [1.0, 1.0, 0.0, 0.0, 0.0, 0.0],
        [1.0, 2.0, 1.0, 0.0, 0.0, 0.0],
        [1.0, 3.0, 3.0, 1.0, 0.0, 0.0],
        [1.0, 4.0, 6.0, 4.0, 1.0, 0.0],
        [1.0, 5.0, 10.0, 10.0, 5.0, 1.0],
    ];
    let h = s_b - s_a;
    // Coefficients in u of q(s_a + h u): d_k = h^k Σ_{j ≥ k} C(j, k) c_j s_a^(j−k).
    let mut d = [SVector::<f64, N>::zeros(); 6];
    let mut scale = SVector::<f64, N>::zeros();
    let mut h_k: f64 = 1.0;
    for (k, dk) in d.iter_mut().enumerate() {
        let mut a_pow: f64 = 1.0;
        for j in k..6 {
            *dk += c[j] * (BINOMIAL[j][k] * a_pow);
            // The magnitude of the summands bounds the rounding of their cancellation.
            scale += c[j].abs() * (BINOMIAL[j][k] * a_pow.abs() * h_k.abs());
            a_pow *= s_a;
        }
        *dk *= h_k;
        h_k *= h;
    }
    // Bernstein coefficients of degree 5: b_i = Σ_{k ≤ i} C(i, k) / C(5, k) d_k.
    let mut lo = SVector::<f64, N>::repeat(f64::INFINITY);
    let mut hi = SVector::<f64, N>::repeat(f64::NEG_INFINITY);
    for (i, row) in BINOMIAL.iter().enumerate() {
        let mut b = SVector::<f64, N>::zeros();
        for (k, dk) in d.iter().enumerate().take(i + 1) {
            b += dk * (row[k] / BINOMIAL[5][k]);
        }
        lo = lo.inf(&b);
        hi = hi.sup(&b);
    }
    let rounding = scale * 1e-13 + SVector::repeat(1e-15);
    (lo - rounding, hi + rounding)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::Vector3;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn the_quartic_reaches_its_ends_with_zero_slope(
            q0 in proptest::array::uniform3(-5.0f64..5.0),
            qf in proptest::array::uniform3(-5.0f64..5.0),
            p5 in proptest::array::uniform3(-40.0f64..40.0),
        ) {
            let path = QuarticPath::new(Vector3::from(q0), Vector3::from(qf), Vector3::from(p5));
            let (a, da, _) = path.eval(0.0);
            let (b, db, _) = path.eval(1.0);
            prop_assert!((a - Vector3::from(q0)).abs().max() < 1e-12);
            prop_assert!((b - Vector3::from(qf)).abs().max() < 1e-12);
            prop_assert!(da.abs().max() < 1e-12 && db.abs().max() < 1e-10);
            // Deviation from the cubic is p5 s²(1−s)².
            let cubic = QuarticPath::new(Vector3::from(q0), Vector3::from(qf), Vector3::zeros());
            let (m, _, _) = path.eval(0.5);
            let (mc, _, _) = cubic.eval(0.5);
            prop_assert!(((m - mc) - Vector3::from(p5) * 0.0625).abs().max() < 1e-10);
        }
    }

    proptest! {
        #[test]
        fn the_third_derivative_is_the_slope_of_the_second_and_its_range_holds_it(
            q0 in proptest::array::uniform3(-5.0f64..5.0),
            qf in proptest::array::uniform3(-5.0f64..5.0),
            p5 in proptest::array::uniform3(-40.0f64..40.0),
            c in -3.0f64..3.0,
            s in 0.001f64..0.999,
            w in 0.0f64..0.2,
        ) {
            let path = QuarticPath::with_shape(
                Vector3::from(q0), Vector3::from(qf), Vector3::from(p5), c);
            let h = 1e-5;
            let fd = (path.eval(s + h).2 - path.eval(s - h).2) / (2.0 * h);
            let d3 = path.third_derivative(s);
            prop_assert!((fd - d3).abs().max() < 1e-5 * (1.0 + d3.abs().max()), "{fd} {d3}");
            let (a, b) = (s, (s + w).min(1.0));
            let (lo, hi) = path.third_derivative_range_on(a, b);
            for k in 0..=20 {
                let v = path.third_derivative(a + (b - a) * k as f64 / 20.0);
                prop_assert!((v - lo).min() >= 0.0 && (hi - v).min() >= 0.0);
            }
        }
    }

    proptest! {
        #[test]
        fn the_shape_term_keeps_the_ends_and_lowers_the_mid_speed(
            q0 in proptest::array::uniform3(-5.0f64..5.0),
            qf in proptest::array::uniform3(-5.0f64..5.0),
            c in -3.0f64..3.0,
        ) {
            let (a, b) = (Vector3::from(q0), Vector3::from(qf));
            let path = QuarticPath::with_shape(a, b, Vector3::zeros(), c);
            let (p0, d0, _) = path.eval(0.0);
            let (p1, d1, _) = path.eval(1.0);
            prop_assert!((p0 - a).abs().max() < 1e-12 && (p1 - b).abs().max() < 1e-10);
            prop_assert!(d0.abs().max() < 1e-12 && d1.abs().max() < 1e-10);
            // dq/ds at s = ½ is (1.5 + c/8) Δ.
            let (_, dm, _) = path.eval(0.5);
            prop_assert!((dm - (b - a) * (1.5 + c / 8.0)).abs().max() < 1e-10);
        }
    }

    proptest! {
        #[test]
        fn the_range_bound_contains_the_enclosure_of_every_sub_interval(
            q0 in proptest::array::uniform3(-5.0f64..5.0),
            qf in proptest::array::uniform3(-5.0f64..5.0),
            p5 in proptest::array::uniform3(-40.0f64..40.0),
            c in -3.0f64..3.0,
            a in 0.0f64..1.0,
            h in 0.0f64..1.0,
        ) {
            let path = QuarticPath::with_shape(
                Vector3::from(q0), Vector3::from(qf), Vector3::from(p5), c,
            );
            let (lo, hi) = path.range_bound();
            let b = (a + h).min(1.0);
            let (sub_lo, sub_hi) = path.range_on(a, b);
            for i in 0..3 {
                prop_assert!(lo[i] <= sub_lo[i] && sub_hi[i] <= hi[i]);
            }
            // And it is an enclosure of the path itself, close to the range on [0, 1].
            let (whole_lo, whole_hi) = path.range_on(0.0, 1.0);
            prop_assert!((whole_lo - lo).max() < 1e-6 && (hi - whole_hi).max() < 1e-6);
        }
    }

    #[test]
    fn a_negative_shape_flattens_the_speed_profile_and_stays_monotone() {
        let path = QuarticPath::with_shape(
            Vector3::zeros(),
            Vector3::new(1.0, 0.0, 0.0),
            Vector3::zeros(),
            -2.0,
        );
        let peak = (0..=1000)
            .map(|k| path.eval(k as f64 / 1000.0).1.x)
            .fold(0.0, f64::max);
        assert!((peak - 1.25).abs() < 1e-3, "peak dq/ds {peak}");
        for c in [-3.0, -1.0, 0.0, 1.0, 2.5] {
            let p = QuarticPath::with_shape(
                Vector3::zeros(),
                Vector3::new(1.0, 0.0, 0.0),
                Vector3::zeros(),
                c,
            );
            assert!(
                (0..=1000).all(|k| p.eval(k as f64 / 1000.0).1.x >= -1e-12),
                "c = {c}"
            );
            assert!((p.shape() - c).abs() < 1e-12);
        }
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let path = QuarticPath::with_shape(
            Vector3::new(0.1, -2.0, 1.0),
            Vector3::new(1.0, 0.5, -1.0),
            Vector3::new(3.0, -1.0, 0.5),
            -1.3,
        );
        let h = 1e-6;
        for s in [0.1, 0.4, 0.9] {
            let (_, d, dd) = path.eval(s);
            let (qp, dp, _) = path.eval(s + h);
            let (qm, dm, _) = path.eval(s - h);
            assert_relative_eq!(d, (qp - qm) / (2.0 * h), epsilon = 1e-8);
            assert_relative_eq!(dd, (dp - dm) / (2.0 * h), epsilon = 1e-7);
        }
    }

    proptest! {
        #[test]
        fn the_range_on_an_interval_encloses_the_path_and_is_exact_at_its_ends(
            q0 in proptest::array::uniform3(-5.0f64..5.0),
            qf in proptest::array::uniform3(-5.0f64..5.0),
            p5 in proptest::array::uniform3(-40.0f64..40.0),
            c in -3.0f64..3.0,
            a in 0.0f64..1.0,
            w in 0.0f64..1.0,
        ) {
            let path = QuarticPath::with_shape(
                Vector3::from(q0), Vector3::from(qf), Vector3::from(p5), c);
            let b = a + w * (1.0 - a);
            let (lo, hi) = path.range_on(a, b);
            let (mut seen_lo, mut seen_hi) = (Vector3::repeat(f64::INFINITY), Vector3::repeat(f64::NEG_INFINITY));
            let mut curvature = 0.0f64;
            for k in 0..=400 {
                let (q, _, ddq) = path.eval(a + (b - a) * k as f64 / 400.0);
                seen_lo = seen_lo.inf(&q);
                seen_hi = seen_hi.sup(&q);
                curvature = curvature.max(ddq.abs().max());
            }
            prop_assert!((lo - seen_lo).max() <= 0.0 && (seen_hi - hi).max() <= 0.0);
            // Tight: within the second-order term of the width.
            let slack = (seen_lo - lo).max().max((hi - seen_hi).max());
            prop_assert!(slack <= (b - a) * (b - a) * curvature + 1e-9, "slack {slack}");
        }
    }

    proptest! {
        #[test]
        fn the_derivative_bounds_enclose_the_slope_and_curvature_on_the_interval(
            q0 in proptest::array::uniform3(-5.0f64..5.0),
            qf in proptest::array::uniform3(-5.0f64..5.0),
            p5 in proptest::array::uniform3(-40.0f64..40.0),
            c in -3.0f64..3.0,
            a in 0.0f64..1.0,
            w in 0.0f64..1.0,
        ) {
            let path = QuarticPath::with_shape(
                Vector3::from(q0), Vector3::from(qf), Vector3::from(p5), c);
            let b = a + w * (1.0 - a);
            let (d1, d2) = path.derivative_bounds_on(a, b);
            for k in 0..=400 {
                let (_, dq, ddq) = path.eval(a + (b - a) * k as f64 / 400.0);
                prop_assert!((dq.abs() - d1).max() <= 0.0, "{dq} vs {d1}");
                prop_assert!((ddq.abs() - d2).max() <= 0.0, "{ddq} vs {d2}");
            }
            // At a point the bounds are the derivatives themselves.
            let (p1, p2) = path.derivative_bounds_on(a, a);
            let (_, dq, ddq) = path.eval(a);
            prop_assert!((p1 - dq.abs()).abs().max() < 1e-9 && (p2 - ddq.abs()).abs().max() < 1e-9);
        }
    }
}
