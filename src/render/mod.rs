//! Every representation of a finished plan, each a pure function of the job and its
//! [`PlanResult`]: the stored record ([`record`]), the plan, motion and history resources and the
//! energy figures ([`resources`]), the trajectory table and its JSON/CSV/ROS layouts
//! ([`trajectory`], [`trajectory_format`]), the SVG plots ([`plots`]) and the VDA 5050 order
//! ([`vda5050_order`]). The service stores only the record and renders the rest from it.
//!
//! [`PlanResult`]: crate::planning::PlanResult

pub mod plots;
pub mod record;
pub mod resources;
pub mod trajectory;
pub mod trajectory_format;

pub use record::{EncodedRecord, PlanRecord, RecordError, gunzip, gzip};
pub use resources::{
    EnergySummary, MotionBody, PlanBody, energy_summary, history_json, motion_json, plan_json,
};
pub use trajectory::{TrajectorySample, TrajectoryTable};
pub use trajectory_format::{ROS_MEDIA_TYPE, TrajectoryFormat};

use crate::fleet::{ExportError, ExportOptions, Order, OrderIds, order_from_plan_with};

/// The VDA 5050 order of a plan: the platform path as NURBS edges, the tasks as actions.
pub fn vda5050_order(
    record: &PlanRecord,
    ids: &OrderIds,
    options: &ExportOptions,
) -> Result<Order, ExportError> {
    order_from_plan_with(&record.job, &record.result.plan, ids, options)
}
