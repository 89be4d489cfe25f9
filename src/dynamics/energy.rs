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
pub struct Energy {
    pub arm_j: f64,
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

/// Integrates `|p(t)|` of every power term over successive samples (4.32), (4.38), (4.42):
/// trapezoidal, except that an interval where a term changes sign is split at the
/// linearly interpolated zero, so that the kink of |p| costs no accuracy. Allocation-free.
#[derive(Debug, Clone, Default)]
pub struct EnergyAccumulator {
    last: Option<(f64, PowerTerms)>,
    pub energy: Energy,
}

#[inline]
fn abs_integral(p0: f64, p1: f64, dt: f64) -> f64 {
    if p0 * p1 >= 0.0 {
        0.5 * (p0.abs() + p1.abs()) * dt
    } else {
        0.5 * (p0 * p0 + p1 * p1) / (p0.abs() + p1.abs()) * dt
    }
}

impl EnergyAccumulator {
    pub fn new() -> Self {
        Self::default()
    }

    /// Add the sample at time `t_s` [s] (times must increase).
    #[inline]
    pub fn push(&mut self, t_s: f64, terms: &PowerTerms) {
        if let Some((t0, p0)) = self.last {
            let dt = t_s - t0;
            self.energy.platform_j +=
                abs_integral(p0[0], terms[0], dt) + abs_integral(p0[1], terms[1], dt);
            for i in 2..8 {
                self.energy.arm_j += abs_integral(p0[i], terms[i], dt);
            }
        }
        self.last = Some((t_s, *terms));
    }
}
