//! The energy of a continuous motion: `∫ |p_i(t)| dt` of every power term (4.32), (4.38),
//! (4.42) to a stated tolerance, by adaptive quadrature on the motion itself — not on a
//! sampling of it — so that the number a plan reports does not depend on how densely it is
//! stored, and no transient between samples goes uncounted.
//!
//! The motion is given as smooth pieces (between two breaks the power is a smooth function
//! of time: a time law's knots, where s̈ jumps, are breaks). On a piece of length h each term
//! is interpolated by the cubic through its values at `0, h/3, 2h/3, h`, and `|cubic|` is
//! integrated exactly, its sign changes located inside the piece ([`abs_cubic_integral`]), so
//! the kink of |p| where a drive switches from driving to braking costs no accuracy. The
//! piece is then halved: the two halves' cubics reuse the four values and need three more
//! (at `h/6, h/2, 5h/6`). Where the halves agree with the whole to [`RELATIVE_TOLERANCE`] of
//! their energy, the halves are kept; else each half is refined the same way, down to
//! `h / 2^MAX_DEPTH`. The rule is exact for power terms that are cubics in time, and its
//! local error is of fifth order in h for a smooth one; since every |p_i| ≥ 0, a relative
//! error of at most ε on every piece bounds the error of the sum by ε of the energy.

use super::energy::{Energy, PowerTerms, abs_cubic_integral, lagrange_basis, to_bernstein};

/// Largest relative disagreement `Σ_i |fine_i − coarse_i| / Σ_i fine_i` at which a piece's
/// halves are accepted. The error of the accepted halves is about a sixteenth of this
/// disagreement (fifth-order local error), so a segment's energy is good to well within
/// 1e-4 of itself.
pub const RELATIVE_TOLERANCE: f64 = 1e-5;

/// Energy rate [W] below which a piece's disagreement is accepted whatever its relative
/// size: the power of a motion at rest is zero, and a relative test alone would refine it
/// without end.
const ABSOLUTE_TOLERANCE_W: f64 = 1e-9;

/// Halvings of a piece at most.
const MAX_DEPTH: u32 = 14;

/// The cubic through four values at `0, 1/3, 2/3, 1` on the unit interval: its monomial
/// coefficients (row j: those of the j-th Lagrange basis polynomial) and its Bernstein
/// coefficients (row k: the weights of the four values in the k-th coefficient).
struct SpanningCubic {
    basis: [[f64; 4]; 4],
    bernstein: [[f64; 4]; 4],
}

static SPANNING: std::sync::LazyLock<SpanningCubic> = std::sync::LazyLock::new(|| {
    let basis = lagrange_basis(&[0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0]);
    let mut bernstein = [[0.0; 4]; 4];
    for (j, c) in basis.iter().enumerate() {
        for (k, b) in to_bernstein(c).into_iter().enumerate() {
            bernstein[k][j] = b;
        }
    }
    SpanningCubic { basis, bernstein }
});

/// `∫ |cubic_i|` over a piece of length `h_s` of every term, from the terms' values at
/// `0, h/3, 2h/3, h`.
fn piece_integral<const N: usize>(values: &[[f64; N]; 4], h_s: f64) -> [f64; N] {
    let mut out = [0.0; N];
    for (i, o) in out.iter_mut().enumerate() {
        *o = abs_cubic_on_piece(
            [values[0][i], values[1][i], values[2][i], values[3][i]],
            h_s,
        );
    }
    out
}

/// `∫ |cubic|` over a piece of length `h_s`, the cubic through `v` at `0, h/3, 2h/3, h`.
#[inline]
fn abs_cubic_on_piece(v: [f64; 4], h_s: f64) -> f64 {
    let cubic = &*SPANNING;
    let mut b = [0.0; 4];
    for (bk, row) in b.iter_mut().zip(&cubic.bernstein) {
        *bk = row.iter().zip(&v).map(|(w, x)| w * x).sum();
    }
    // The Bernstein coefficients enclose the cubic (convex hull): without a sign among them
    // other than the rest's it keeps its sign, and ∫₀¹ |p| = |mean of them|.
    if b.iter().all(|&x| x >= 0.0) || b.iter().all(|&x| x <= 0.0) {
        0.25 * b.iter().sum::<f64>().abs() * h_s
    } else {
        let mut c = [0.0; 4];
        for (row, x) in cubic.basis.iter().zip(&v) {
            for (ck, bk) in c.iter_mut().zip(row) {
                *ck += x * bk;
            }
        }
        abs_cubic_integral(c) * h_s
    }
}

/// A node of the quadrature: its `N` integrands and the caller's state there (handed back
/// as the state of the nearest earlier node when a later instant is evaluated, e.g. the arm
/// configuration that keeps an inverse-kinematics branch).
type Node<S, const N: usize> = ([f64; N], S);

/// The adaptive rule over `N` integrands at once; `accept(h, values, integral)` receives
/// every accepted piece: its length, the integrands at its thirds and its integrals.
struct Integrator<S, E, F, A, const N: usize> {
    power: F,
    accept: A,
    marker: std::marker::PhantomData<fn(S) -> E>,
}

impl<S, E, F, A, const N: usize> Integrator<S, E, F, A, N>
where
    S: Copy,
    F: FnMut(f64, &S) -> Result<Node<S, N>, E>,
    A: FnMut(f64, &[[f64; N]; 4], &[f64; N]),
{
    /// Refine the piece `[a, a + h]` whose values at its thirds are `nodes` and whose
    /// whole-piece integral is `coarse`.
    fn refine(
        &mut self,
        a_s: f64,
        h_s: f64,
        nodes: &[Node<S, N>; 4],
        coarse: &[f64; N],
        depth: u32,
    ) -> Result<(), E> {
        let sixth = (self.power)(a_s + h_s / 6.0, &nodes[0].1)?;
        let half = (self.power)(a_s + h_s / 2.0, &nodes[1].1)?;
        let five_sixths = (self.power)(a_s + h_s * 5.0 / 6.0, &nodes[2].1)?;
        let left = [nodes[0], sixth, nodes[1], half];
        let right = [half, nodes[2], five_sixths, nodes[3]];
        let values = |n: &[Node<S, N>; 4]| [n[0].0, n[1].0, n[2].0, n[3].0];
        let (left_v, right_v) = (values(&left), values(&right));
        let (left_j, right_j) = (
            piece_integral(&left_v, 0.5 * h_s),
            piece_integral(&right_v, 0.5 * h_s),
        );
        let (mut fine, mut disagreement) = (0.0, 0.0);
        for i in 0..N {
            let f = left_j[i] + right_j[i];
            fine += f;
            disagreement += (f - coarse[i]).abs();
        }
        let tolerance = (RELATIVE_TOLERANCE * fine).max(ABSOLUTE_TOLERANCE_W * h_s);
        if disagreement <= tolerance || depth >= MAX_DEPTH || !disagreement.is_finite() {
            (self.accept)(0.5 * h_s, &left_v, &left_j);
            (self.accept)(0.5 * h_s, &right_v, &right_j);
            return Ok(());
        }
        self.refine(a_s, 0.5 * h_s, &left, &left_j, depth + 1)?;
        self.refine(a_s + 0.5 * h_s, 0.5 * h_s, &right, &right_j, depth + 1)
    }

    /// Every piece between consecutive `breaks`, each first split into `splits` parts.
    fn run(
        &mut self,
        breaks: impl IntoIterator<Item = f64>,
        splits: usize,
        start: S,
    ) -> Result<(), E> {
        let mut breaks = breaks.into_iter();
        let Some(mut a_s) = breaks.next() else {
            return Ok(());
        };
        let mut first = (self.power)(a_s, &start)?;
        let splits = splits.max(1);
        for b_s in breaks {
            let h_s = (b_s - a_s) / splits as f64;
            if h_s.is_nan() || h_s <= 0.0 {
                continue;
            }
            for k in 0..splits {
                let a = a_s + h_s * k as f64;
                let end = if k + 1 == splits {
                    b_s
                } else {
                    a_s + h_s * (k + 1) as f64
                };
                let h = end - a;
                let third = (self.power)(a + h / 3.0, &first.1)?;
                let two_thirds = (self.power)(a + h * 2.0 / 3.0, &third.1)?;
                let last = (self.power)(end, &two_thirds.1)?;
                let nodes = [first, third, two_thirds, last];
                let coarse = piece_integral(&[first.0, third.0, two_thirds.0, last.0], h);
                self.refine(a, h, &nodes, &coarse, 0)?;
                first = last;
            }
            a_s = b_s;
        }
        Ok(())
    }
}

/// The energy `∫|p_i| dt` of a motion made of smooth pieces between consecutive `breaks`
/// (increasing times [s]), each piece first split into `splits` equal parts. `power(t, s)`
/// gives the power terms at time `t` and the caller's state there, `s` being the state at
/// the nearest earlier instant already evaluated (`start` before the first). Instants are
/// evaluated piece by piece in increasing order of their pieces; the result depends on the
/// motion and the breaks only. Allocation-free.
pub fn integrate_power<S: Copy, E>(
    breaks: impl IntoIterator<Item = f64>,
    splits: usize,
    start: S,
    power: impl FnMut(f64, &S) -> Result<(PowerTerms, S), E>,
) -> Result<Energy, E> {
    let mut energy = Energy::default();
    let mut it = Integrator {
        power,
        accept: |_: f64, _: &[PowerTerms; 4], j: &PowerTerms| {
            energy.platform_j += j[0] + j[1];
            energy.arm_j += j[2..].iter().sum::<f64>();
        },
        marker: std::marker::PhantomData,
    };
    it.run(breaks, splits, start)?;
    Ok(energy)
}

/// The energy of a motion for every uniform slow-down `k` of it, from one pass over it.
///
/// Run `k` times slower, a motion's velocities scale by `1/k` and its accelerations by
/// `1/k²`, and since the Newton–Euler forces (4.33) are `M(q) q̈ + C(q, q̇) + g(q)` with `C`
/// quadratic in `q̇`, `τ(k) = g + (τ − g)/k²`; so each power term is `(A + B/k²)/k` at the
/// base motion's state, with the static part `A = g·q̇` and the dynamic part
/// `B = (τ − g)·q̇`, and over the slowed time `E_i(k) = ∫ |A_i + B_i/k²| dt` over the base
/// motion's time (4.32)–(4.42). The pieces are chosen by the adaptive rule on both ends of
/// the range of `k` at once (`A + B/k_min²` and `A`), so every `k ≥ k_min` is integrated to
/// the same tolerance; evaluating `E(k)` needs no dynamics.
#[derive(Debug, Clone, PartialEq)]
pub struct ScaledEnergy {
    /// Per accepted piece: its length [s] and, at its thirds, `A` then `B` of every term.
    pieces: Vec<(f64, [[f64; 16]; 4])>,
}

impl ScaledEnergy {
    /// Tabulate a motion over its `breaks` (as [`integrate_power`]); `parts(t, s)` gives the
    /// static and dynamic power terms `(A, B)` at the base motion's time `t`, valid for every
    /// slow-down from `k_min` on.
    pub fn tabulate<S: Copy, E>(
        breaks: impl IntoIterator<Item = f64>,
        splits: usize,
        start: S,
        k_min: f64,
        mut parts: impl FnMut(f64, &S) -> Result<(PowerTerms, PowerTerms, S), E>,
    ) -> Result<Self, E> {
        let u_max = 1.0 / (k_min * k_min);
        let mut pieces = Vec::new();
        // Integrands: A + B/k_min² (the fastest end), then A (the slow end).
        let power = |t: f64, s: &S| {
            let (a, b, state) = parts(t, s)?;
            let mut v = [0.0; 16];
            for i in 0..8 {
                v[i] = a[i] + b[i] * u_max;
                v[8 + i] = a[i];
            }
            Ok((v, state))
        };
        let mut it = Integrator {
            power,
            accept: |h: f64, v: &[[f64; 16]; 4], _: &[f64; 16]| {
                let mut ab = [[0.0; 16]; 4];
                for (out, node) in ab.iter_mut().zip(v) {
                    for i in 0..8 {
                        out[i] = node[8 + i];
                        out[8 + i] = (node[i] - node[8 + i]) / u_max;
                    }
                }
                pieces.push((h, ab));
            },
            marker: std::marker::PhantomData,
        };
        it.run(breaks, splits, start)?;
        Ok(ScaledEnergy { pieces })
    }

    /// The energy of the motion run `k` times slower [J].
    pub fn energy(&self, k: f64) -> Energy {
        let u = 1.0 / (k * k);
        let mut energy = Energy::default();
        for (h, ab) in &self.pieces {
            for i in 0..8 {
                let v = std::array::from_fn(|j| ab[j][i] + ab[j][8 + i] * u);
                let e = abs_cubic_on_piece(v, *h);
                if i < 2 {
                    energy.platform_j += e;
                } else {
                    energy.arm_j += e;
                }
            }
        }
        energy
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::convert::Infallible;

    fn terms_of(p: f64) -> PowerTerms {
        let mut t = [0.0; 8];
        t[0] = p;
        t[2] = -0.5 * p;
        t
    }

    fn energy_of(f: impl Fn(f64) -> f64, breaks: &[f64], splits: usize) -> (Energy, usize) {
        let mut calls = 0;
        let e = integrate_power(breaks.iter().copied(), splits, (), |t, _| {
            calls += 1;
            Ok::<_, Infallible>((terms_of(f(t)), ()))
        })
        .unwrap();
        (e, calls)
    }

    #[test]
    fn a_cubic_power_is_integrated_exactly_with_its_sign_change() {
        // p = (t − 0.3)(t + 1)(t − 2): roots at 0.3 inside [0, 1]; ∫|p| in closed form.
        let p = |t: f64| (t - 0.3) * (t + 1.0) * (t - 2.0);
        let antiderivative =
            |t: f64| t.powi(4) / 4.0 - 1.3 * t.powi(3) / 3.0 - 1.7 * t * t / 2.0 + 0.6 * t;
        let exact = (antiderivative(0.3) - antiderivative(0.0)).abs()
            + (antiderivative(1.0) - antiderivative(0.3)).abs();
        let (e, calls) = energy_of(p, &[0.0, 1.0], 1);
        assert!(
            (e.platform_j - exact).abs() < 1e-13,
            "{} vs {exact}",
            e.platform_j
        );
        assert!((e.arm_j - 0.5 * exact).abs() < 1e-13);
        // Accepted at the first halving: four nodes, then three more.
        assert_eq!(calls, 7);
    }

    #[test]
    fn a_short_transient_is_counted_whatever_the_pieces_it_falls_in() {
        // A 2 ms burst peaking at 937.5 W (1 J) at t = 0.5 s on a 1 W background: 2 J in all.
        // A sampled rule at 101 samples over 1 s would see at most one sample of it.
        let burst = |t: f64| {
            let x = (t - 0.5) / 1e-3;
            1.0 + if x.abs() < 1.0 {
                1000.0 * (1.0 - x * x).powi(2) * 15.0 / 16.0
            } else {
                0.0
            }
        };
        let exact = 2.0;
        let (e, _) = energy_of(burst, &[0.0, 0.25, 0.5, 0.75, 1.0], 1);
        assert!(
            (e.platform_j - exact).abs() <= 1e-4 * exact,
            "{} vs {exact}",
            e.platform_j
        );
    }

    #[test]
    fn a_smooth_power_with_many_sign_changes_meets_the_tolerance() {
        // ∫₀^{2π} |sin(5t)| dt = 4; ∫|cos(3t) + 0.2| closed form is not needed: the same
        // rule on a ten times finer first split must agree.
        let (e, _) = energy_of(|t| (5.0 * t).sin(), &[0.0, std::f64::consts::TAU], 4);
        assert!((e.platform_j - 4.0).abs() <= 1e-5 * 4.0, "{}", e.platform_j);
        let f = |t: f64| (3.0 * t).cos() + 0.2 * (7.0 * t).sin() + 0.05;
        let (coarse, _) = energy_of(f, &[0.0, 5.0], 1);
        let (fine, _) = energy_of(f, &[0.0, 5.0], 64);
        assert!((coarse.platform_j - fine.platform_j).abs() <= 1e-5 * fine.platform_j);
    }

    #[test]
    fn each_instant_gets_the_state_of_the_nearest_earlier_node() {
        // The state is the time itself: every call must see an earlier time as its state.
        let mut seen = 0;
        integrate_power([0.0, 1.0, 3.0], 2, -1.0, |t, &prev: &f64| {
            assert!(prev < t, "{prev} ≥ {t}");
            seen += 1;
            Ok::<_, Infallible>((terms_of((t * 4.0).sin()), t))
        })
        .unwrap();
        assert!(seen > 7);
    }

    #[test]
    fn the_scaled_energy_of_every_slow_down_is_the_energy_integrated_at_it() {
        // A = sin t, B = 3 cos 2t on [0, 4] with breaks: the table's E(k) against the
        // integral of |A + B/k²| itself, from the fastest end k_min = 0.8 to a slow one.
        let parts = |t: f64| -> (PowerTerms, PowerTerms) {
            let (mut a, mut b) = ([0.0; 8], [0.0; 8]);
            a[0] = t.sin();
            b[0] = 3.0 * (2.0 * t).cos();
            a[5] = 0.5;
            b[5] = -0.2 * t;
            (a, b)
        };
        let breaks = [0.0, 1.0, 2.5, 4.0];
        let table = ScaledEnergy::tabulate(breaks, 2, (), 0.8, |t, _| {
            let (a, b) = parts(t);
            Ok::<_, Infallible>((a, b, ()))
        })
        .unwrap();
        for k in [0.8, 1.0, 1.7, 5.0, 100.0] {
            let direct = integrate_power(breaks, 2, (), |t, _| {
                let (a, b) = parts(t);
                Ok::<_, Infallible>((std::array::from_fn(|i| a[i] + b[i] / (k * k)), ()))
            })
            .unwrap();
            let e = table.energy(k);
            assert!(
                (e.platform_j - direct.platform_j).abs() <= 1e-6 * direct.platform_j,
                "k = {k}: {} vs {}",
                e.platform_j,
                direct.platform_j
            );
            assert!(
                (e.arm_j - direct.arm_j).abs() <= 1e-6 * direct.arm_j,
                "k = {k}"
            );
        }
    }

    #[test]
    fn a_motion_at_rest_draws_nothing_and_is_not_refined() {
        let (e, calls) = energy_of(|_| 0.0, &[0.0, 2.0], 8);
        assert_eq!(e, Energy::default());
        assert_eq!(calls, 1 + 8 * 6);
    }
}
