//! The time law `s(t)` of a segment: the thesis' `s(t) = b2 t + b3 t²` (4.22)–(4.25), a
//! speed profile (time-optimal parametrisation), or the smooth law for jerk-limited robots.

use crate::robot::MotionLimits;

/// Intervals of the path coordinate in a [`SpeedProfile`]: `s_i = i / PROFILE_INTERVALS`.
pub const PROFILE_INTERVALS: usize = 100;

/// A time law given by the squared path speed `x_i = ṡ²` at the grid points `s_i`, with
/// constant path acceleration `u_i = (x_{i+1} − x_i) / (2 Δs)` on each interval — the form
/// time-optimal path parametrisation produces (TOPP-RA). Interval `i` lasts
/// `2 Δs / (√x_i + √x_{i+1})`.
/// Ranges of the path speed ṡ and acceleration s̈ over a time interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RateRanges {
    pub sd_min: f64,
    pub sd_max: f64,
    pub sdd_min: f64,
    pub sdd_max: f64,
    /// Range of the path jerk s⃛; infinite across a step of s̈ (a profile's knot).
    pub sddd_min: f64,
    pub sddd_max: f64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedProfile {
    x: [f64; PROFILE_INTERVALS + 1],
    /// Time at each grid point [s]; `t[0] = 0`.
    t: [f64; PROFILE_INTERVALS + 1],
}

impl SpeedProfile {
    /// The profile of squared path speeds `x` (all ≥ 0, no two consecutive zeros).
    pub fn new(x: [f64; PROFILE_INTERVALS + 1]) -> Option<Self> {
        let ds = 1.0 / PROFILE_INTERVALS as f64;
        let mut t = [0.0; PROFILE_INTERVALS + 1];
        for i in 0..PROFILE_INTERVALS {
            let v = x[i].max(0.0).sqrt() + x[i + 1].max(0.0).sqrt();
            if !(v > 0.0 && v.is_finite()) {
                return None;
            }
            t[i + 1] = t[i] + 2.0 * ds / v;
        }
        Some(SpeedProfile { x, t })
    }

    /// A profile from its squared path speeds `x` and the times `t_s` of its grid points, as
    /// [`Self::speeds_squared`] and [`Self::knot_times_s`] give them: all finite, `x ≥ 0`,
    /// `t_s[0] = 0` and strictly increasing.
    pub fn from_parts(
        x: [f64; PROFILE_INTERVALS + 1],
        t_s: [f64; PROFILE_INTERVALS + 1],
    ) -> Option<Self> {
        let valid = x.iter().all(|x| x.is_finite() && *x >= 0.0)
            && t_s.iter().all(|t| t.is_finite())
            && t_s[0] == 0.0
            && t_s.windows(2).all(|w| w[1] > w[0]);
        valid.then_some(SpeedProfile { x, t: t_s })
    }

    /// The squared path speeds `x_i = ṡ²` at `s_i = i / PROFILE_INTERVALS` [1/s²].
    pub fn speeds_squared(&self) -> &[f64; PROFILE_INTERVALS + 1] {
        &self.x
    }

    /// The time at each grid point `s_i` [s], `t_0 = 0`: `t_{i+1} = t_i + 2 Δs / (√x_i +
    /// √x_{i+1})`.
    pub fn knot_times_s(&self) -> &[f64; PROFILE_INTERVALS + 1] {
        &self.t
    }

    fn duration_s(&self) -> f64 {
        self.t[PROFILE_INTERVALS]
    }

    /// The same profile run `k` times slower.
    fn scaled(&self, k: f64) -> Self {
        SpeedProfile {
            x: self.x.map(|x| x / (k * k)),
            t: self.t.map(|t| t * k),
        }
    }

    /// Interval index, its start time and `(ṡ_i, u_i)`.
    fn interval(&self, t_s: f64) -> (usize, f64, f64) {
        let i = self
            .t
            .partition_point(|&ti| ti <= t_s)
            .clamp(1, PROFILE_INTERVALS)
            - 1;
        let ds = 1.0 / PROFILE_INTERVALS as f64;
        let u = (self.x[i + 1] - self.x[i]) / (2.0 * ds);
        (i, self.x[i].max(0.0).sqrt(), u)
    }

    fn eval(&self, t_s: f64) -> (f64, f64, f64) {
        let t = t_s.clamp(0.0, self.duration_s());
        let (i, sd0, u) = self.interval(t);
        let tau = t - self.t[i];
        let ds = 1.0 / PROFILE_INTERVALS as f64;
        let s = (i as f64 * ds + sd0 * tau + 0.5 * u * tau * tau).min((i + 1) as f64 * ds);
        ((s).min(1.0), (sd0 + u * tau).max(0.0), u)
    }

    fn rate_ranges(&self, t_a: f64, t_b: f64) -> RateRanges {
        let (ia, _, _) = self.interval(t_a);
        let (ib, _, _) = self.interval(t_b);
        let (_, sd_a, _) = self.eval(t_a);
        let (_, sd_b, _) = self.eval(t_b);
        let mut r = RateRanges {
            sd_min: sd_a.min(sd_b),
            sd_max: sd_a.max(sd_b),
            sdd_min: f64::INFINITY,
            sdd_max: f64::NEG_INFINITY,
            // s̈ is constant within an interval and steps at its knots.
            sddd_min: if ia == ib { 0.0 } else { f64::NEG_INFINITY },
            sddd_max: if ia == ib { 0.0 } else { f64::INFINITY },
        };
        let ds = 1.0 / PROFILE_INTERVALS as f64;
        // ṡ is linear within an interval: its extremes are at t_a, t_b or the knots between.
        for i in ia..=ib.min(PROFILE_INTERVALS - 1) {
            if i > ia {
                let knot = self.x[i].max(0.0).sqrt();
                r.sd_min = r.sd_min.min(knot);
                r.sd_max = r.sd_max.max(knot);
            }
            let u = (self.x[i + 1] - self.x[i]) / (2.0 * ds);
            r.sdd_min = r.sdd_min.min(u);
            r.sdd_max = r.sdd_max.max(u);
        }
        r
    }
}

// The profile is carried inline (1.6 kB) so that segments stay `Copy` and allocation-free in
// the optimizer's hot loop.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, Copy, PartialEq)]
enum Law {
    /// `s(t) = b2 t + b3 t²` (4.22)–(4.25).
    Quadratic {
        duration_s: f64,
        b2: f64,
        b3: f64,
    },
    Profile(SpeedProfile),
    /// `s = (1 − f) σ + f σ²` with `σ = 3τ² − 2τ³`, `τ = t / duration_s` ([`SmoothLaw`]).
    Smooth(SmoothLaw),
}

/// The smooth time law `s(τ) = (1 − f) σ(τ) + f σ(τ)²` with `σ = 3τ² − 2τ³` and
/// `τ = t / T` — beyond the thesis, for robots with jerk limits. Its path speed
/// `ṡ = σ'(τ) ((1 − f) + 2 f σ) / T` vanishes at both ends, so on the zero-slope paths of
/// (4.12) and (4.20) `q̈ = q'' ṡ² + q' s̈` is 0 when a segment leaves and reaches rest: the
/// accelerations of consecutive segments meet continuously, and the jerk
/// `q⃛ = q''' ṡ³ + 3 q'' ṡ s̈ + q' s⃛` is bounded (0 at the ends too). `f ∈ [−1, 1]` keeps
/// `ṡ ≥ 0` (as (4.25) does for b3) and shifts the motion later (f > 0) or earlier (f < 0);
/// f = 0 is the rest-to-rest cubic `σ` itself.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SmoothLaw {
    duration_s: f64,
    fraction: f64,
}

impl SmoothLaw {
    /// Monomial coefficients in τ of `s'(τ)`, `s''(τ)` and `s'''(τ)`, degree ≤ 5 each.
    fn derivative_monomials(&self) -> [[f64; 6]; 3] {
        let f = self.fraction;
        let g = 1.0 - f;
        [
            [0.0, 6.0 * g, -6.0 * g, 36.0 * f, -60.0 * f, 24.0 * f],
            [6.0 * g, -12.0 * g, 108.0 * f, -240.0 * f, 120.0 * f, 0.0],
            [-12.0 * g, 216.0 * f, -720.0 * f, 480.0 * f, 0.0, 0.0],
        ]
    }

    /// `(s, ṡ, s̈, s⃛)` at `t_s`, clamped to `[0, T]`.
    fn eval(&self, t_s: f64) -> (f64, f64, f64, f64) {
        let tf = self.duration_s;
        let tau = (t_s / tf).clamp(0.0, 1.0);
        let sigma = tau * tau * (3.0 - 2.0 * tau);
        let s = (1.0 - self.fraction) * sigma + self.fraction * sigma * sigma;
        let [d1, d2, d3] = self.derivative_monomials().map(|c| horner(&c, tau));
        (s, d1 / tf, d2 / (tf * tf), d3 / (tf * tf * tf))
    }

    /// Certified ranges of ṡ, s̈ and s⃛ over `[t_a, t_b]`: the Bernstein enclosures of the
    /// derivative polynomials in τ, scaled by `1/T`, `1/T²`, `1/T³`.
    fn rate_ranges(&self, t_a: f64, t_b: f64) -> RateRanges {
        let tf = self.duration_s;
        let (tau_a, tau_b) = ((t_a / tf).clamp(0.0, 1.0), (t_b / tf).clamp(0.0, 1.0));
        let [r1, r2, r3] = self.derivative_monomials().map(|c| {
            let c = c.map(nalgebra::Vector1::new);
            let (lo, hi) = super::path::bernstein_range(&c, tau_a, tau_b);
            (lo.x, hi.x)
        });
        RateRanges {
            sd_min: (r1.0 / tf).max(0.0),
            sd_max: r1.1 / tf,
            sdd_min: r2.0 / (tf * tf),
            sdd_max: r2.1 / (tf * tf),
            sddd_min: r3.0 / (tf * tf * tf),
            sddd_max: r3.1 / (tf * tf * tf),
        }
    }
}

/// `Σ c_j x^j`.
fn horner(c: &[f64; 6], x: f64) -> f64 {
    c.iter().rev().fold(0.0, |acc, c| acc * x + c)
}

/// The time law `s(t)` of a segment: the thesis' `s(t) = b2 t + b3 t²` on `[0, tf]` with
/// `s(0) = 0`, `s(tf) = 1`, `b2 = (1 − b3 tf²)/tf` (4.23) and `|b3| ≤ 1/tf²` keeping `ṡ ≥ 0`
/// (4.25) — the benchmark uses b3 = 0 (linear s) — or a [`SpeedProfile`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimeLaw {
    law: Law,
}

impl TimeLaw {
    /// A time law of duration `duration_s` > 0 whose `b3` is `fraction · 1/tf²`, with the
    /// fraction clamped to [−1, 1] so that the law is always monotone.
    pub fn new(duration_s: f64, b3_fraction: f64) -> Self {
        let tf = duration_s;
        let b3 = b3_fraction.clamp(-1.0, 1.0) / (tf * tf);
        TimeLaw {
            law: Law::Quadratic {
                duration_s: tf,
                b2: (1.0 - b3 * tf * tf) / tf,
                b3,
            },
        }
    }

    /// The linear time law (b3 = 0) of the benchmark (5.1).
    pub fn linear(duration_s: f64) -> Self {
        Self::new(duration_s, 0.0)
    }

    /// The smooth law ([`SmoothLaw`]) of duration `duration_s` > 0 with shift `fraction`,
    /// clamped to [−1, 1] so that the law is always monotone.
    pub fn smooth(duration_s: f64, fraction: f64) -> Self {
        TimeLaw {
            law: Law::Smooth(SmoothLaw {
                duration_s,
                fraction: fraction.clamp(-1.0, 1.0),
            }),
        }
    }

    /// The law of the family a robot asks for: the smooth law where it states a jerk limit
    /// (`smooth`), else the thesis' quadratic law, with duration `duration_s` and shape
    /// `fraction` (b3 in units of `1/tf²`, or the smooth law's shift).
    pub fn of_family(smooth: bool, duration_s: f64, fraction: f64) -> Self {
        if smooth {
            Self::smooth(duration_s, fraction)
        } else {
            Self::new(duration_s, fraction)
        }
    }

    /// The law of the family `limits` ask for ([`Self::of_family`]: smooth where a jerk
    /// limit is stated).
    pub fn for_limits(limits: &MotionLimits, duration_s: f64, fraction: f64) -> Self {
        Self::of_family(limits.jerk_limited(), duration_s, fraction)
    }

    /// The law of the same family and duration with shape `fraction`: a smooth law stays
    /// smooth, any other law becomes the quadratic law with that b3 fraction.
    pub fn with_fraction(&self, fraction: f64) -> Self {
        Self::of_family(self.is_smooth(), self.duration_s(), fraction)
    }

    /// `(duration_s, fraction)` of the smooth law; `None` for another law.
    pub fn smooth_parts(&self) -> Option<(f64, f64)> {
        match self.law {
            Law::Smooth(l) => Some((l.duration_s, l.fraction)),
            _ => None,
        }
    }

    /// Whether the law is the smooth law, whose accelerations are continuous.
    pub fn is_smooth(&self) -> bool {
        matches!(self.law, Law::Smooth(_))
    }

    /// The law's shape parameter: b3 in units of `1/tf²` for the quadratic law, the shift of
    /// the smooth law, 0 for a profile.
    pub fn shape_fraction(&self) -> f64 {
        match self.law {
            Law::Quadratic { duration_s, b3, .. } => b3 * duration_s * duration_s,
            Law::Smooth(l) => l.fraction,
            Law::Profile(_) => 0.0,
        }
    }

    /// A time law following `profile`.
    pub fn profile(profile: SpeedProfile) -> Self {
        TimeLaw {
            law: Law::Profile(profile),
        }
    }

    /// The quadratic law `s = b2 t + b3 t²` on `[0, duration_s]` from its coefficients as
    /// [`Self::quadratic_parts`] gives them; `None` unless all are finite and the duration
    /// positive.
    pub fn from_quadratic_parts(duration_s: f64, b2: f64, b3: f64) -> Option<Self> {
        let valid = duration_s > 0.0 && duration_s.is_finite() && b2.is_finite() && b3.is_finite();
        valid.then_some(TimeLaw {
            law: Law::Quadratic { duration_s, b2, b3 },
        })
    }

    /// `(duration_s, b2, b3)` of the quadratic law (4.22); `None` for a profile.
    pub fn quadratic_parts(&self) -> Option<(f64, f64, f64)> {
        match self.law {
            Law::Quadratic { duration_s, b2, b3 } => Some((duration_s, b2, b3)),
            _ => None,
        }
    }

    /// The [`SpeedProfile`] the law follows; `None` for the quadratic law.
    pub fn speed_profile(&self) -> Option<&SpeedProfile> {
        match &self.law {
            Law::Profile(p) => Some(p),
            _ => None,
        }
    }

    /// Whether the law is a [`SpeedProfile`].
    pub fn is_profile(&self) -> bool {
        matches!(self.law, Law::Profile(_))
    }

    pub fn duration_s(&self) -> f64 {
        match &self.law {
            Law::Quadratic { duration_s, .. } => *duration_s,
            Law::Profile(p) => p.duration_s(),
            Law::Smooth(l) => l.duration_s,
        }
    }

    /// b3 of (4.22) [1/s²]; 0 for another law.
    pub fn b3(&self) -> f64 {
        match &self.law {
            Law::Quadratic { b3, .. } => *b3,
            _ => 0.0,
        }
    }

    /// The same law run `k` times slower (`k` > 0): `s(t/k)`, so ṡ scales by `1/k` and s̈ by
    /// `1/k²`; a quadratic law keeps its b3 fraction.
    pub fn scaled(&self, k: f64) -> Self {
        match &self.law {
            Law::Quadratic { duration_s, b3, .. } => {
                TimeLaw::new(duration_s * k, b3 * duration_s * duration_s)
            }
            Law::Profile(p) => TimeLaw::profile(p.scaled(k)),
            Law::Smooth(l) => TimeLaw::smooth(l.duration_s * k, l.fraction),
        }
    }

    /// The ranges of ṡ, s̈ and s⃛ over `[t_a, t_b]`: for the quadratic law ṡ is linear in t
    /// and s̈ constant; a profile's ṡ is piecewise linear and its s̈ piecewise constant; the
    /// smooth law's are polynomials in t ([`SmoothLaw`]).
    pub fn rate_ranges(&self, t_a: f64, t_b: f64) -> RateRanges {
        match &self.law {
            Law::Quadratic { .. } => {
                let (_, sd_a, sdd) = self.eval(t_a);
                let (_, sd_b, _) = self.eval(t_b);
                RateRanges {
                    sd_min: sd_a.min(sd_b),
                    sd_max: sd_a.max(sd_b),
                    sdd_min: sdd,
                    sdd_max: sdd,
                    sddd_min: 0.0,
                    sddd_max: 0.0,
                }
            }
            Law::Profile(p) => p.rate_ranges(t_a, t_b),
            Law::Smooth(l) => l.rate_ranges(t_a, t_b),
        }
    }

    /// For a [`SpeedProfile`], the time of each knot and of the middle of each interval;
    /// nothing for the quadratic law.
    pub fn knot_times(&self) -> impl Iterator<Item = f64> + '_ {
        let t: &[f64] = match &self.law {
            Law::Profile(p) => &p.t,
            _ => &[],
        };
        t.windows(2)
            .flat_map(|w| [w[0], 0.5 * (w[0] + w[1])])
            .chain(t.last().copied())
    }

    /// Bounds `(max ṡ, max |s̈|)` over `[t_a, t_b]`.
    pub fn rate_bounds(&self, t_a: f64, t_b: f64) -> (f64, f64) {
        let r = self.rate_ranges(t_a, t_b);
        (r.sd_max, r.sdd_min.abs().max(r.sdd_max.abs()))
    }

    /// `(s, ṡ, s̈)` at time `t_s` ∈ [0, tf].
    #[inline]
    pub fn eval(&self, t_s: f64) -> (f64, f64, f64) {
        match &self.law {
            Law::Quadratic { duration_s, b2, b3 } => {
                let t = t_s.clamp(0.0, *duration_s);
                (b2 * t + b3 * t * t, b2 + 2.0 * b3 * t, 2.0 * b3)
            }
            Law::Profile(p) => p.eval(t_s),
            Law::Smooth(l) => {
                let (s, sd, sdd, _) = l.eval(t_s);
                (s, sd, sdd)
            }
        }
    }

    /// The path jerk s⃛ at `t_s` ∈ [0, tf]: 0 for the quadratic law and within a profile's
    /// intervals (whose s̈ steps at the knots and at the ends).
    pub fn jerk(&self, t_s: f64) -> f64 {
        match &self.law {
            Law::Smooth(l) => l.eval(t_s).3,
            _ => 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn s_runs_from_0_to_1_and_never_decreases(tf in 0.05f64..20.0, frac in -1.5f64..1.5) {
            let law = TimeLaw::new(tf, frac);
            prop_assert!(law.eval(0.0).0.abs() < 1e-12);
            prop_assert!((law.eval(tf).0 - 1.0).abs() < 1e-12);
            let mut last = -1.0;
            for k in 0..=200 {
                let (s, sd, _) = law.eval(tf * k as f64 / 200.0);
                prop_assert!(sd >= -1e-12, "ṡ = {sd}");
                prop_assert!(s >= last - 1e-15);
                last = s;
            }
        }
    }

    proptest! {
        #[test]
        fn the_smooth_law_rises_from_rest_to_rest_and_its_rates_are_its_derivatives(
            tf in 0.05f64..20.0,
            f in -1.0f64..1.0,
            tau in 0.0f64..1.0,
            width in 0.0f64..0.3,
        ) {
            let law = TimeLaw::smooth(tf, f);
            let (s0, sd0, _) = law.eval(0.0);
            let (s1, sd1, _) = law.eval(tf);
            prop_assert!(s0.abs() < 1e-15 && (s1 - 1.0).abs() < 1e-12);
            prop_assert!(sd0.abs() < 1e-15 && sd1.abs() < 1e-12);
            // Central differences of s, ṡ and s̈ give ṡ, s̈ and s⃛.
            let t = (tau * tf).clamp(1e-3 * tf, 0.999 * tf);
            let h = 1e-6 * tf;
            let (a, b) = (law.eval(t - h), law.eval(t + h));
            let (_, sd, sdd) = law.eval(t);
            let sddd = law.jerk(t);
            let scale = 1.0 / tf.powi(3);
            prop_assert!(((b.0 - a.0) / (2.0 * h) - sd).abs() < 1e-6 / tf);
            prop_assert!(((b.1 - a.1) / (2.0 * h) - sdd).abs() < 1e-6 / (tf * tf));
            prop_assert!(((b.2 - a.2) / (2.0 * h) - sddd).abs() < 1e-5 * scale);
            // The certified ranges hold every sampled value of the interval.
            let (t_a, t_b) = (tau * tf, ((tau + width) * tf).min(tf));
            let r = law.rate_ranges(t_a, t_b);
            let mut last = law.eval(t_a).0;
            for k in 0..=50 {
                let t = t_a + (t_b - t_a) * k as f64 / 50.0;
                let (s, sd, sdd) = law.eval(t);
                let sddd = law.jerk(t);
                prop_assert!(sd >= -1e-12 / tf && s >= last - 1e-15, "ṡ {sd}, s {s} after {last}");
                last = s;
                let eps = 1e-12;
                prop_assert!(sd >= r.sd_min - eps / tf && sd <= r.sd_max + eps / tf);
                prop_assert!(sdd >= r.sdd_min - eps * scale * tf && sdd <= r.sdd_max + eps * scale * tf);
                prop_assert!(sddd >= r.sddd_min - eps * scale && sddd <= r.sddd_max + eps * scale);
            }
        }
    }

    #[test]
    fn the_smooth_law_at_no_shift_is_the_rest_to_rest_cubic_and_scales_like_it() {
        let law = TimeLaw::smooth(2.0, 0.0);
        // σ(½) = ½, σ'(½) = 3/2 per unit τ, σ''(0) = 6, σ''' = −12.
        let (s, sd, sdd) = law.eval(1.0);
        assert!((s - 0.5).abs() < 1e-15 && (sd - 0.75).abs() < 1e-15 && sdd.abs() < 1e-15);
        assert!((law.eval(0.0).2 - 1.5).abs() < 1e-15);
        assert!((law.jerk(0.3) + 1.5).abs() < 1e-15);
        let slow = law.scaled(2.0);
        assert_eq!(slow.smooth_parts(), Some((4.0, 0.0)));
        assert!(TimeLaw::of_family(true, 1.0, 0.3).is_smooth());
        assert!(!TimeLaw::of_family(false, 1.0, 0.3).is_smooth());
        assert_eq!(TimeLaw::smooth(1.0, 3.0).shape_fraction(), 1.0);
    }

    #[test]
    fn the_b3_bounds_make_the_speed_vanish_at_one_end() {
        let tf = 2.0;
        // b3 = +1/tf²: ṡ(0) = 0; b3 = −1/tf²: ṡ(tf) = 0 (4.24)–(4.25).
        assert!(TimeLaw::new(tf, 1.0).eval(0.0).1.abs() < 1e-15);
        assert!(TimeLaw::new(tf, -1.0).eval(tf).1.abs() < 1e-15);
        assert_eq!(TimeLaw::linear(tf).eval(1.0), (0.5, 0.5, 0.0));
    }

    #[test]
    fn a_constant_speed_profile_is_the_linear_law_and_scales_like_it() {
        let profile = SpeedProfile::new([0.25; PROFILE_INTERVALS + 1]).unwrap();
        let law = TimeLaw::profile(profile);
        // ṡ = 0.5 everywhere: s = t/2 over 2 s.
        assert!((law.duration_s() - 2.0).abs() < 1e-12);
        for t in [0.0, 0.3, 1.0, 1.7, 2.0] {
            let (s, sd, sdd) = law.eval(t);
            assert!((s - t / 2.0).abs() < 1e-12 && (sd - 0.5).abs() < 1e-12 && sdd == 0.0);
        }
        let slow = law.scaled(2.0);
        assert!((slow.duration_s() - 4.0).abs() < 1e-12);
        assert!((slow.eval(1.0).0 - 0.25).abs() < 1e-12);
        assert!(SpeedProfile::new([0.0; PROFILE_INTERVALS + 1]).is_none());
    }

    proptest! {
        #[test]
        fn a_profile_runs_from_0_to_1_and_its_speed_integrates_to_its_path(
            x in proptest::collection::vec(0.05f64..4.0, PROFILE_INTERVALS + 1),
        ) {
            let law = TimeLaw::profile(SpeedProfile::new(std::array::from_fn(|i| x[i])).unwrap());
            let tf = law.duration_s();
            prop_assert!(law.eval(0.0).0.abs() < 1e-12);
            prop_assert!((law.eval(tf).0 - 1.0).abs() < 1e-9);
            // ∫ ṡ dt over a fine grid matches s, and s never decreases.
            let n = 4000;
            let (mut s_int, mut last) = (0.0, 0.0);
            for k in 1..=n {
                let (t0, t1) = (tf * (k - 1) as f64 / n as f64, tf * k as f64 / n as f64);
                s_int += 0.5 * (law.eval(t0).1 + law.eval(t1).1) * (t1 - t0);
                let s = law.eval(t1).0;
                prop_assert!(s >= last - 1e-12);
                last = s;
            }
            prop_assert!((s_int - 1.0).abs() < 1e-3, "{s_int}");
            let (sd_max, _) = law.rate_bounds(0.0, tf);
            let peak = x.iter().cloned().fold(0.0f64, f64::max).sqrt();
            prop_assert!((sd_max - peak).abs() < 1e-12);
        }
    }
}
