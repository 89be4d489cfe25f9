//! Where the platform can stop for a task: the arm's configuration at a stop and along the
//! task line, the reachability map of the arm (its slices and the maps that keep them), and
//! the search of the map for verified stops.

pub(super) mod map;
pub(super) mod maps;
pub(super) mod stop_search;
pub(super) mod stops;
