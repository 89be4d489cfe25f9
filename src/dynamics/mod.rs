//! Dynamics of the whole chain — three planar platform coordinates, then the six arm
//! joints — by recursive Newton–Euler (3.38)–(3.41), the power and energy drawn without
//! regeneration (4.32)–(4.42) integrated on the continuous motion, and the wheel-edge normal forces for tipping (Appendix A).

mod energy;
mod quadrature;
mod rnea;
mod tipping;

pub use energy::{Energy, EnergyAccumulator, PowerTerms, arm_power, platform_power, power_terms};
pub use quadrature::{
    RELATIVE_TOLERANCE as ENERGY_RELATIVE_TOLERANCE, ScaledEnergy, integrate_power,
};
pub use rnea::{Coords, rnea};
pub use tipping::{EdgeForces, edge_normal_forces, tipping_deficit};

#[cfg(test)]
mod tests;
