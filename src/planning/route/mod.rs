//! The platform's path between stops: collision checks of a platform pose and of a straight
//! move, and the shortest collision-free route with a clearance around the footprint.

pub(super) mod pose_check;
pub(super) mod router;
