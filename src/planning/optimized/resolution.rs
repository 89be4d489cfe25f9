//! The optimizer's resolution (Appendix B): the samples of each variable's range, and the
//! range of the platform path coefficient.

/// Appendix B: samples per variable of the platform stops, the platform paths and the time
/// laws.
pub const VARIABLE_SAMPLES: u32 = 501;
/// Appendix B: samples per path coefficient of an arm move.
pub const ARM_PATH_SAMPLES: u32 = 10001;
/// Appendix B: platform path coefficients p5 lie in [−20, 20].
pub const PLATFORM_P5_MAX: f64 = 20.0;
