//! What a collision query reports: how deep, and which robot part met which object.

use crate::robot::RobotModel;
use std::fmt;

/// An edge of the workspace rectangle; its wall stands just outside it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Edge {
    XMin,
    XMax,
    YMin,
    YMax,
}

impl Edge {
    pub const ALL: [Edge; 4] = [Edge::XMin, Edge::XMax, Edge::YMin, Edge::YMax];

    pub fn name(self) -> &'static str {
        match self {
            Edge::XMin => "x_min",
            Edge::XMax => "x_max",
            Edge::YMin => "y_min",
            Edge::YMax => "y_max",
        }
    }
}

/// A thing in the world the robot can run into.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Object {
    /// The wall along one edge of the workspace.
    Wall(Edge),
    /// `job.obstacles()[i]`.
    Obstacle(usize),
    /// The floor plane z = 0.
    Floor,
    /// The robot's own platform box (met by an arm link).
    Platform,
}

/// The part of the robot that intrudes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum RobotPart {
    /// The platform box (footprint × height).
    Platform,
    /// Arm link `model.links[i]` (an index, so that queries need not allocate; see
    /// [`Hit::describe`] for its name).
    Link(usize),
}

/// One robot part meeting one object.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Hit {
    pub part: RobotPart,
    pub object: Object,
}

impl Hit {
    /// Human-readable form with the link name, e.g. `link4 in wall y_max`.
    pub fn describe(&self, model: &RobotModel) -> String {
        format!("{} in {}", self.part_name(model), self.object)
    }

    /// The robot part's name: `platform`, or the link's name from the model.
    pub fn part_name(&self, model: &RobotModel) -> String {
        match self.part {
            RobotPart::Platform => "platform".to_string(),
            RobotPart::Link(i) => model
                .links
                .get(i)
                .map_or_else(|| format!("link #{i}"), |l| l.name.clone()),
        }
    }
}

impl fmt::Display for Object {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Object::Wall(e) => write!(f, "wall {}", e.name()),
            Object::Obstacle(i) => write!(f, "obstacles[{i}]"),
            Object::Floor => write!(f, "floor"),
            Object::Platform => write!(f, "platform"),
        }
    }
}

/// The deepest intrusion found by a query.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Penetration {
    /// Penetration depth [m]: the shortest translation that would separate the deepest pair;
    /// 0 when everything is clear (touching counts as clear).
    pub depth_m: f64,
    /// The deepest pair; `None` exactly when `depth_m == 0`.
    pub hit: Option<Hit>,
}

impl Penetration {
    pub const CLEAR: Penetration = Penetration {
        depth_m: 0.0,
        hit: None,
    };

    pub fn is_clear(&self) -> bool {
        self.hit.is_none()
    }

    /// Keep the deeper of `self` and (`depth_m`, `hit`).
    #[inline]
    pub(crate) fn record(&mut self, depth_m: f64, part: RobotPart, object: Object) {
        if depth_m > self.depth_m {
            self.depth_m = depth_m;
            self.hit = Some(Hit { part, object });
        }
    }

    /// The deeper of two results (the first on a tie).
    pub fn max(self, other: Penetration) -> Penetration {
        if other.depth_m > self.depth_m {
            other
        } else {
            self
        }
    }
}

impl Default for Penetration {
    fn default() -> Self {
        Penetration::CLEAR
    }
}

/// The smallest signed distance found by a clearance query: how far the robot is from
/// touching anything (negative: how deep it intrudes), and the nearest pair.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Clearance {
    /// Signed distance [m]; a certified lower bound on the true distance. Queries are capped:
    /// a query with cap c reports c when nothing lies within c.
    pub distance_m: f64,
    /// The nearest pair; `None` when nothing lies within the cap.
    pub hit: Option<Hit>,
}

impl Clearance {
    /// Nothing within `cap_m`.
    pub fn beyond(cap_m: f64) -> Self {
        Clearance {
            distance_m: cap_m,
            hit: None,
        }
    }

    /// Keep the nearer of `self` and (`distance_m`, `hit`).
    #[inline]
    pub(crate) fn record(&mut self, distance_m: f64, part: RobotPart, object: Object) {
        if distance_m < self.distance_m {
            self.distance_m = distance_m;
            self.hit = Some(Hit { part, object });
        }
    }

    /// The nearer of two results (the first on a tie).
    pub fn min(self, other: Clearance) -> Clearance {
        if other.distance_m < self.distance_m {
            other
        } else {
            self
        }
    }

    /// How far the distance falls short of `required_m` [m]; 0 when it does not.
    pub fn deficit_m(&self, required_m: f64) -> f64 {
        (required_m - self.distance_m).max(0.0)
    }
}
