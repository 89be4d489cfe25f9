//! The energy–cycle-time curve of a plan.

/// One point of the energy–cycle-time curve.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct ParetoPoint {
    /// Takt time allowed [s].
    pub cycle_time_s: f64,
    /// Duration of the plan found for it [s] (at most the takt time).
    pub duration_s: f64,
    /// Its energy [J].
    pub energy_j: f64,
}

/// The energy–cycle-time curve of a plan, stored with its result.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct ParetoCurve {
    /// Takt times from the fastest cycle on the plan's paths upwards, each with the least
    /// energy found for it.
    pub points: Vec<ParetoPoint>,
    /// The fastest cycle time the robot's limits allow on the plan's paths [s].
    pub fastest_cycle_s: f64,
    /// The plan itself: its duration [s].
    pub plan_duration_s: f64,
    /// The plan's energy [J].
    pub plan_energy_j: f64,
    /// The duration of the benchmark plan of the same job [s], when there is one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "service", schema(value_type = f64))]
    pub benchmark_duration_s: Option<f64>,
    /// The energy of the benchmark plan [J], when there is one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "service", schema(value_type = f64))]
    pub benchmark_energy_j: Option<f64>,
}
