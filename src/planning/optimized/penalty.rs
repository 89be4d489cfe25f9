//! Graded penalties (4.3.2 with thesis 6.2): three bands per task — arm base position,
//! platform configuration, path — each far above any real cost and above the sum of all
//! lower bands over all tasks, and inside each band growing with how far the check is
//! violated, so that the search can tell bad from worse.

use crate::planning::reach::stops::TaskConfigurationError;

/// Penalty bands for a job with `n` tasks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PenaltyScale {
    path: f64,
    configuration: f64,
    arm_position: f64,
}

/// `base · (1 + 0.5 · min(amount, 1))`: a band [base, 1.5 base).
fn graded(base: f64, amount: f64) -> f64 {
    base * (1.0 + 0.5 * amount.clamp(0.0, 1.0))
}

impl PenaltyScale {
    pub fn new(n_tasks: usize) -> Self {
        let n = n_tasks.max(1) as f64;
        // Path penalties of all tasks stay below one configuration penalty, and so on.
        let path = 1e3;
        let configuration = path * 1.5 * n + 1e3;
        let arm_position = configuration * 1.5 * n + 1e3;
        PenaltyScale {
            path,
            configuration,
            arm_position,
        }
    }

    /// Path collision: deepest penetration [m] and fraction of the path's samples in contact.
    pub fn path(&self, depth_m: f64, fraction: f64) -> f64 {
        graded(self.path, 0.5 * (depth_m / 0.1).min(1.0) + 0.5 * fraction)
    }

    /// Platform (or resting arm) in collision at the stop, by penetration depth [m].
    pub fn configuration(&self, depth_m: f64) -> f64 {
        graded(self.configuration, depth_m / 0.1)
    }

    /// The energy estimate of the arm's moves at a stop could not be computed: the top of
    /// the arm-position band, so that such a stop never ranks as feasible.
    pub fn arm_estimate_failed(&self) -> f64 {
        graded(self.arm_position, 1.0)
    }

    /// The energy estimate of a platform path could not be computed: the top of the path
    /// band, so that such a path never ranks as feasible.
    pub fn path_estimate_failed(&self) -> f64 {
        graded(self.path, 1.0)
    }

    /// The arm cannot perform the task from this base; worse kinds rank higher.
    pub fn arm_position(&self, e: &TaskConfigurationError) -> f64 {
        let (kind, amount) = match e {
            TaskConfigurationError::Unreachable { residual_m } => (3.0, residual_m / 0.5),
            TaskConfigurationError::JointLimits { excess_rad } => {
                (2.0, excess_rad / std::f64::consts::PI)
            }
            TaskConfigurationError::Singular { sigma_min } => {
                (1.0, 1.0 - sigma_min.clamp(0.0, 1.0))
            }
            TaskConfigurationError::Collision { shortfall_m, .. } => (0.0, shortfall_m / 0.1),
        };
        graded(self.arm_position, (kind + amount.clamp(0.0, 1.0)) / 4.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_band_exceeds_the_sum_of_the_lower_bands_over_all_tasks() {
        for n in [1, 3, 4, 10] {
            let p = PenaltyScale::new(n);
            let worst_paths = n as f64 * p.path(1.0, 1.0);
            assert!(p.configuration(0.0) > worst_paths);
            let worst_configs = n as f64 * p.configuration(1.0);
            let mildest_arm = p.arm_position(&TaskConfigurationError::Collision {
                shortfall_m: 0.0,
                object: None,
            });
            assert!(mildest_arm > worst_configs);
        }
    }

    #[test]
    fn deeper_violations_cost_more_and_worse_kinds_rank_higher() {
        let p = PenaltyScale::new(3);
        assert!(p.path(0.05, 0.1) > p.path(0.01, 0.1));
        assert!(p.configuration(0.05) > p.configuration(0.01));
        let coll = p.arm_position(&TaskConfigurationError::Collision {
            shortfall_m: 0.05,
            object: None,
        });
        let sing = p.arm_position(&TaskConfigurationError::Singular { sigma_min: 0.005 });
        let lim = p.arm_position(&TaskConfigurationError::JointLimits { excess_rad: 0.1 });
        let far = p.arm_position(&TaskConfigurationError::Unreachable { residual_m: 0.1 });
        assert!(coll < sing && sing < lim && lim < far);
    }
}
