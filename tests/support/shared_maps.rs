//! One set of reachability maps for a whole test or bench process, as `mmplan serve` keeps
//! one in its engine: each map slice is built once per process, not once per plan.

#![allow(dead_code)]

use mmplan::planning::{PlanControl, ReachMaps};
use std::sync::{Arc, OnceLock};

/// The process's maps.
pub fn maps() -> &'static Arc<ReachMaps> {
    static MAPS: OnceLock<Arc<ReachMaps>> = OnceLock::new();
    MAPS.get_or_init(Arc::default)
}

/// A control that neither cancels nor reports, planning with [`maps`].
pub fn control() -> PlanControl<'static> {
    PlanControl {
        reach: Some(maps().as_ref()),
        ..PlanControl::default()
    }
}
