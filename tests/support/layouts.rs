//! Generated plant layouts and a reference search for their task stops.
//!
//! [`layout`] turns a seed into a job document: a walled room of some size and position,
//! box obstacles (racks along walls, pillars, corridors of two racks, scattered boxes) that
//! leave every task's wall spot free and the room connected for the platform, tasks on the
//! walls above the wall top, and a free start pose. The same seed always gives the same
//! document: the random numbers are drawn by this file's own helpers from a ChaCha8 stream,
//! so a `rand` upgrade cannot change a layout.
//!
//! [`ReferenceSearch`] decides, by brute force over a grid of platform poses and every IK
//! branch, whether a task has a valid stop: the whole task line within the joint limits and
//! above the singularity margin, the arm clear of the world along the line, the platform and
//! the arm at rest clear at the stop — all with [`CLEARANCE_M`] to the world.
//!
//! Only the planning core is used (no service modules), so that the tests build with
//! `--no-default-features`.

use mmplan::collision::CollisionWorld;
use mmplan::job::{
    Job, JobDocument, JobLimits, ObstacleDoc, StartDoc, Task, TaskDoc, WorkspaceDoc,
};
use mmplan::kinematics::{IkBranch, forward_kinematics, inverse_kinematics_world};
use mmplan::planning::check_task_line;
use mmplan::robot::{RobotData, RobotModel};
use mmplan::trajectory::TaskLine;
use nalgebra::{IsometryMatrix3, Translation3, Vector3, Vector6};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::{FRAC_PI_2, PI, TAU};

/// Clearance the planner is asked to keep from walls and obstacles, and the reference
/// search keeps at its stops and along its task lines [m].
pub const CLEARANCE_M: f64 = 0.02;

/// The clearance the reference keeps: the planner's, plus the margin its certificate keeps
/// at the samples so that the motion between them is certified too.
pub const REFERENCE_CLEARANCE_M: f64 = CLEARANCE_M + mmplan::planning::TIGHTNESS_M;

/// Whether the job validator accepts `planner.clearance_m`. While it does not, the jobs are
/// planned without it (and the reference search still keeps [`CLEARANCE_M`]); the test
/// `the_clearance_option_constant_matches_the_validator` says when to switch.
pub const PLANNER_HAS_CLEARANCE_OPTION: bool = true;

/// Ranges of the generated layouts.
pub const ROOM_X_M: (f64, f64) = (3.0, 10.0);
pub const ROOM_Y_M: (f64, f64) = (3.0, 8.0);
pub const WALL_HEIGHT_M: (f64, f64) = (0.2, 0.5);
pub const WALL_THICKNESS_M: (f64, f64) = (0.08, 0.15);
/// A task stands at least this far above its wall's top [m].
pub const TASK_ABOVE_WALL_M: f64 = 0.05;
pub const TASK_Z_M: (f64, f64) = (0.25, 0.90);
/// Largest deviation of a task heading from the wall normal [rad] (20°).
pub const MAX_HEADING_DEVIATION_RAD: f64 = 20.0 * PI / 180.0;
pub const APPROACH_M: (f64, f64) = (0.05, 0.15);
pub const MAX_TASKS: usize = 12;
pub const MAX_OBSTACLES: usize = 8;
pub const OBSTACLE_HEIGHT_M: (f64, f64) = (0.2, 1.5);
/// Distance of a corner task from the corner along its wall [m].
pub const CORNER_TASK_M: (f64, f64) = (0.3, 0.7);
/// Narrowest corridor between two racks [m].
pub const MIN_CORRIDOR_M: f64 = 1.2;
/// The wall spot of a task kept free of obstacles: along the wall ± this [m] ...
pub const SPOT_HALF_LENGTH_M: f64 = 0.6;
/// ... and this deep into the room [m].
pub const SPOT_DEPTH_M: f64 = 1.0;
/// Cell of the connectivity grid [m].
pub const GRID_M: f64 = 0.1;
/// Margin of the platform footprint on the connectivity grid [m].
pub const GRID_MARGIN_M: f64 = 0.1;
/// Margin the start footprint and the arm at rest keep to walls and obstacles [m].
pub const START_MARGIN_M: f64 = 0.03;

// ---------------------------------------------------------------------------------------
// Random numbers

/// Uniform numbers drawn from a ChaCha8 stream by this file's own helpers.
pub struct Draw(ChaCha8Rng);

impl Draw {
    pub fn new(seed: u64) -> Self {
        Draw(ChaCha8Rng::seed_from_u64(seed))
    }
    /// Uniform in `[0, 1)` with 53 random bits.
    pub fn unit(&mut self) -> f64 {
        (self.0.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
    /// Uniform in `[lo, hi)`.
    pub fn range(&mut self, (lo, hi): (f64, f64)) -> f64 {
        lo + (hi - lo) * self.unit()
    }
    /// Uniform in `0..n` (`n > 0`).
    pub fn below(&mut self, n: usize) -> usize {
        ((self.unit() * n as f64) as usize).min(n - 1)
    }
    pub fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }
}

// ---------------------------------------------------------------------------------------
// Plane geometry of footprints

/// A rectangle in the floor plane: centre, half extents along its own axes, yaw.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rect2 {
    pub c: [f64; 2],
    pub half: [f64; 2],
    pub yaw: f64,
}

impl Rect2 {
    pub fn axis_aligned(x0: f64, x1: f64, y0: f64, y1: f64) -> Self {
        Rect2 {
            c: [0.5 * (x0 + x1), 0.5 * (y0 + y1)],
            half: [0.5 * (x1 - x0).abs(), 0.5 * (y1 - y0).abs()],
            yaw: 0.0,
        }
    }

    fn axes(&self) -> [[f64; 2]; 2] {
        let (s, c) = self.yaw.sin_cos();
        [[c, s], [-s, c]]
    }

    /// Half the extent of the projection onto the unit vector `u`.
    fn radius_along(&self, u: [f64; 2]) -> f64 {
        let [a, b] = self.axes();
        self.half[0] * (a[0] * u[0] + a[1] * u[1]).abs()
            + self.half[1] * (b[0] * u[0] + b[1] * u[1]).abs()
    }

    pub fn corners(&self) -> [[f64; 2]; 4] {
        let [a, b] = self.axes();
        let [hx, hy] = self.half;
        let p = |sx: f64, sy: f64| {
            [
                self.c[0] + sx * hx * a[0] + sy * hy * b[0],
                self.c[1] + sx * hx * a[1] + sy * hy * b[1],
            ]
        };
        [p(-1., -1.), p(1., -1.), p(1., 1.), p(-1., 1.)]
    }

    /// Whether the two rectangles, each grown by `margin` along its own axes, overlap
    /// (separating axes).
    pub fn overlaps(&self, other: &Rect2, margin: f64) -> bool {
        let d = [other.c[0] - self.c[0], other.c[1] - self.c[1]];
        self.axes().into_iter().chain(other.axes()).all(|u| {
            (d[0] * u[0] + d[1] * u[1]).abs()
                < self.radius_along(u) + other.radius_along(u) + 2.0 * margin
        })
    }

    /// Distance from the point to the rectangle (0 inside).
    pub fn distance_to(&self, p: [f64; 2]) -> f64 {
        let [a, b] = self.axes();
        let d = [p[0] - self.c[0], p[1] - self.c[1]];
        let u = ((d[0] * a[0] + d[1] * a[1]).abs() - self.half[0]).max(0.0);
        let v = ((d[0] * b[0] + d[1] * b[1]).abs() - self.half[1]).max(0.0);
        u.hypot(v)
    }

    /// Whether every corner lies inside the room shrunk by `margin`.
    pub fn inside(&self, room: &Room, margin: f64) -> bool {
        self.corners().iter().all(|p| {
            (room.x0 + margin..=room.x1 - margin).contains(&p[0])
                && (room.y0 + margin..=room.y1 - margin).contains(&p[1])
        })
    }
}

/// The floor rectangle of the room.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Room {
    pub x0: f64,
    pub x1: f64,
    pub y0: f64,
    pub y1: f64,
}

/// The four walls, by the edge of the room they stand outside.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Wall {
    XMin,
    XMax,
    YMin,
    YMax,
}

impl Wall {
    pub const ALL: [Wall; 4] = [Wall::XMin, Wall::XMax, Wall::YMin, Wall::YMax];

    /// Heading of a tool pointing straight into the wall [rad].
    pub fn into_wall_heading(self) -> f64 {
        match self {
            Wall::XMin => PI,
            Wall::XMax => 0.0,
            Wall::YMin => -FRAC_PI_2,
            Wall::YMax => FRAC_PI_2,
        }
    }

    /// Length of the wall along the room [m].
    pub fn length(self, room: &Room) -> f64 {
        match self {
            Wall::XMin | Wall::XMax => room.y1 - room.y0,
            Wall::YMin | Wall::YMax => room.x1 - room.x0,
        }
    }

    /// The floor point `along` the wall (from its low-coordinate end) at `depth` from the
    /// room edge, positive into the wall, negative into the room.
    pub fn point(self, room: &Room, along: f64, depth: f64) -> [f64; 2] {
        match self {
            Wall::XMin => [room.x0 - depth, room.y0 + along],
            Wall::XMax => [room.x1 + depth, room.y0 + along],
            Wall::YMin => [room.x0 + along, room.y0 - depth],
            Wall::YMax => [room.x0 + along, room.y1 + depth],
        }
    }

    /// The rectangle `along ± half_length` on the room side of the wall, from `gap` to
    /// `gap + depth` off the edge.
    pub fn band(self, room: &Room, along: f64, half_length: f64, gap: f64, depth: f64) -> Rect2 {
        let a = self.point(room, along - half_length, -gap);
        let b = self.point(room, along + half_length, -(gap + depth));
        Rect2::axis_aligned(a[0], b[0], a[1], b[1])
    }
}

// ---------------------------------------------------------------------------------------
// Layouts

/// Where a generated task sits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskSpot {
    pub wall: Wall,
    /// Distance along the wall from its low-coordinate end [m].
    pub along_m: f64,
    /// Distance from the nearer end of the wall [m].
    pub corner_distance_m: f64,
}

/// What kind of obstacle a generated box is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ObstacleKind {
    Rack,
    Pillar,
    Corridor,
    Scattered,
}

/// A generated job document and what the generator knows about it.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    pub seed: u64,
    pub room: Room,
    pub spots: Vec<TaskSpot>,
    pub obstacle_kinds: Vec<ObstacleKind>,
    /// The start pose is the free one nearest a corner.
    pub start_near_corner: bool,
    /// The document with default planner options.
    pub document: JobDocument,
}

impl Layout {
    /// The document as JSON with the given `planner` object (and `planner.clearance_m` =
    /// [`CLEARANCE_M`] when the validator knows it).
    pub fn json(&self, mut planner: serde_json::Value) -> String {
        let mut doc = serde_json::to_value(&self.document).expect("documents serialise");
        if PLANNER_HAS_CLEARANCE_OPTION {
            planner["clearance_m"] = serde_json::json!(CLEARANCE_M);
        }
        doc["planner"] = planner;
        doc.to_string()
    }

    /// The validated job with the given `planner` object.
    pub fn job(&self, planner: serde_json::Value) -> Job {
        let text = self.json(planner);
        Job::from_json_str(&text, &JobLimits::default())
            .unwrap_or_else(|e| panic!("layout {}: {e}\n{text}", self.seed))
    }

    /// The rectangles kept free for the tasks' wall spots.
    pub fn spot_rects(&self) -> Vec<Rect2> {
        self.spots
            .iter()
            .map(|s| {
                s.wall
                    .band(&self.room, s.along_m, SPOT_HALF_LENGTH_M, 0.0, SPOT_DEPTH_M)
            })
            .collect()
    }

    pub fn obstacle_rects(&self) -> Vec<Rect2> {
        self.document.obstacles.iter().map(obstacle_rect).collect()
    }
}

pub fn obstacle_rect(o: &ObstacleDoc) -> Rect2 {
    Rect2 {
        c: o.center_m,
        half: [0.5 * o.size_m[0], 0.5 * o.size_m[1]],
        yaw: o.yaw_rad,
    }
}

/// The layout of `seed`.
pub fn layout(seed: u64) -> Layout {
    let mut d = Draw::new(seed);
    let model = RobotModel::vincitech();
    let room = draw_room(&mut d);
    let wall_height = d.range(WALL_HEIGHT_M);
    let wall_thickness = d.range(WALL_THICKNESS_M);
    let (spots, tasks) = draw_tasks(&mut d, &room, wall_height, wall_thickness);
    let spot_rects: Vec<Rect2> = spots
        .iter()
        .map(|s| {
            s.wall
                .band(&room, s.along_m, SPOT_HALF_LENGTH_M, 0.0, SPOT_DEPTH_M)
        })
        .collect();
    let (obstacles, obstacle_kinds) = draw_obstacles(&mut d, &model, &room, &spot_rects);
    let mut document = JobDocument {
        workspace: WorkspaceDoc {
            x_min_m: room.x0,
            x_max_m: room.x1,
            y_min_m: room.y0,
            y_max_m: room.y1,
            wall_height_m: wall_height,
            wall_thickness_m: wall_thickness,
        },
        obstacles,
        start: StartDoc {
            x_m: 0.0,
            y_m: 0.0,
            theta_rad: 0.0,
        },
        tasks,
        end: None,
        robot: None,
        planner: Default::default(),
    };
    let start_near_corner = draw_start(&mut d, &model, &room, &mut document);
    Layout {
        seed,
        room,
        spots,
        obstacle_kinds,
        start_near_corner,
        document,
    }
}

fn draw_room(d: &mut Draw) -> Room {
    let (w, h) = (d.range(ROOM_X_M), d.range(ROOM_Y_M));
    // Some rooms have a corner at the origin, the others lie anywhere around it.
    let (x0, y0) = if d.chance(0.25) {
        (0.0, 0.0)
    } else {
        (d.range((-8.0, 4.0)), d.range((-6.0, 3.0)))
    };
    let r = |v: f64| (v * 100.0).round() / 100.0;
    Room {
        x0: r(x0),
        x1: r(x0 + w),
        y0: r(y0),
        y1: r(y0 + h),
    }
}

fn draw_tasks(
    d: &mut Draw,
    room: &Room,
    wall_height: f64,
    wall_thickness: f64,
) -> (Vec<TaskSpot>, Vec<TaskDoc>) {
    let n = 1 + d.below(MAX_TASKS);
    let z_range = (TASK_Z_M.0.max(wall_height + TASK_ABOVE_WALL_M), TASK_Z_M.1);
    let mut spots = Vec::with_capacity(n);
    let mut tasks = Vec::with_capacity(n);
    for _ in 0..n {
        let wall = Wall::ALL[d.below(4)];
        let len = wall.length(room);
        let along = if d.chance(0.35) {
            let c = d.range(CORNER_TASK_M);
            if d.chance(0.5) { c } else { len - c }
        } else {
            d.range((CORNER_TASK_M.0, len - CORNER_TASK_M.0))
        };
        let depth = d.range((0.02, wall_thickness - 0.02));
        let [x, y] = wall.point(room, along, depth);
        let z = d.range(z_range);
        let heading = wall.into_wall_heading() + d.range((-1.0, 1.0)) * MAX_HEADING_DEVIATION_RAD;
        spots.push(TaskSpot {
            wall,
            along_m: along,
            corner_distance_m: along.min(len - along),
        });
        tasks.push(TaskDoc {
            position_m: [x, y, z],
            heading_rad: heading,
            approach_distance_m: d.range(APPROACH_M),
            after: Vec::new(),
        });
    }
    (spots, tasks)
}

fn obstacle(rect: Rect2, height: f64) -> ObstacleDoc {
    ObstacleDoc {
        center_m: rect.c,
        size_m: [2.0 * rect.half[0], 2.0 * rect.half[1], height],
        yaw_rad: rect.yaw,
    }
}

/// One candidate obstacle (two for a corridor).
fn draw_obstacle_group(d: &mut Draw, room: &Room) -> (ObstacleKind, Vec<ObstacleDoc>) {
    let (w, h) = (room.x1 - room.x0, room.y1 - room.y0);
    let kind = match d.below(20) {
        0..=5 => ObstacleKind::Rack,
        6..=9 => ObstacleKind::Pillar,
        10..=12 => ObstacleKind::Corridor,
        _ => ObstacleKind::Scattered,
    };
    let inside = |d: &mut Draw, half: f64, lo: f64, hi: f64| {
        if hi - lo <= 2.0 * half {
            0.5 * (lo + hi)
        } else {
            d.range((lo + half, hi - half))
        }
    };
    let boxes = match kind {
        ObstacleKind::Rack => {
            let wall = Wall::ALL[d.below(4)];
            let len = wall.length(room);
            let length = d.range((0.8, 2.5)).min(len - 0.2);
            let along = inside(d, 0.5 * length, 0.0, len);
            let rect = wall.band(
                room,
                along,
                0.5 * length,
                d.range((0.0, 0.1)),
                d.range((0.3, 0.6)),
            );
            vec![obstacle(rect, d.range((0.4, OBSTACLE_HEIGHT_M.1)))]
        }
        ObstacleKind::Pillar => {
            let side = d.range((0.2, 0.5));
            let r = side * std::f64::consts::FRAC_1_SQRT_2;
            let rect = Rect2 {
                c: [
                    inside(d, r, room.x0, room.x1),
                    inside(d, r, room.y0, room.y1),
                ],
                half: [0.5 * side; 2],
                yaw: d.range((0.0, FRAC_PI_2)),
            };
            vec![obstacle(rect, d.range((0.8, OBSTACLE_HEIGHT_M.1)))]
        }
        ObstacleKind::Corridor => {
            let along_x = d.chance(0.5);
            let (span, across) = if along_x { (w, h) } else { (h, w) };
            let length = d.range((1.5, 3.0)).min(span - 0.4);
            let depth = d.range((0.3, 0.5));
            let gap = d.range((MIN_CORRIDOR_M, 1.8));
            let total = 2.0 * depth + gap;
            let height = d.range((0.5, OBSTACLE_HEIGHT_M.1));
            let (lo_s, lo_a) = if along_x {
                (room.x0, room.y0)
            } else {
                (room.y0, room.x0)
            };
            let cs = inside(d, 0.5 * length, lo_s, lo_s + span);
            let ca = inside(d, 0.5 * total, lo_a, lo_a + across);
            let off = 0.5 * (gap + depth);
            [-off, off]
                .into_iter()
                .map(|o| {
                    let rect = if along_x {
                        Rect2 {
                            c: [cs, ca + o],
                            half: [0.5 * length, 0.5 * depth],
                            yaw: 0.0,
                        }
                    } else {
                        Rect2 {
                            c: [ca + o, cs],
                            half: [0.5 * depth, 0.5 * length],
                            yaw: 0.0,
                        }
                    };
                    obstacle(rect, height)
                })
                .collect()
        }
        ObstacleKind::Scattered => {
            let (sx, sy) = (d.range((0.2, 0.8)), d.range((0.2, 0.8)));
            let r = 0.5 * sx.hypot(sy);
            let rect = Rect2 {
                c: [
                    inside(d, r, room.x0, room.x1),
                    inside(d, r, room.y0, room.y1),
                ],
                half: [0.5 * sx, 0.5 * sy],
                yaw: d.range((0.0, PI)),
            };
            vec![obstacle(
                rect,
                d.range((OBSTACLE_HEIGHT_M.0, 1.0_f64.min(OBSTACLE_HEIGHT_M.1))),
            )]
        }
    };
    (kind, boxes)
}

fn draw_obstacles(
    d: &mut Draw,
    model: &RobotModel,
    room: &Room,
    spots: &[Rect2],
) -> (Vec<ObstacleDoc>, Vec<ObstacleKind>) {
    let target = d.below(MAX_OBSTACLES + 1);
    let mut obstacles: Vec<ObstacleDoc> = Vec::new();
    let mut kinds = Vec::new();
    let mut attempts = 0;
    while obstacles.len() < target && attempts < 40 {
        attempts += 1;
        let (kind, group) = draw_obstacle_group(d, room);
        if obstacles.len() + group.len() > MAX_OBSTACLES {
            continue;
        }
        let fits = group.iter().all(|o| {
            let r = obstacle_rect(o);
            r.inside(room, 0.0)
                && spots.iter().all(|s| !r.overlaps(s, 0.0))
                && obstacles
                    .iter()
                    .all(|p| !r.overlaps(&obstacle_rect(p), 0.05))
        });
        if !fits {
            continue;
        }
        let mut with: Vec<Rect2> = obstacles.iter().map(obstacle_rect).collect();
        with.extend(group.iter().map(obstacle_rect));
        if !ConnectivityGrid::new(model, room, &with).is_connected() {
            continue;
        }
        for o in group {
            obstacles.push(o);
            kinds.push(kind);
        }
    }
    (obstacles, kinds)
}

/// The platform footprint at `[x, y, θ]`, grown by `margin`.
pub fn footprint(model: &RobotModel, pose: [f64; 3], margin: f64) -> Rect2 {
    Rect2 {
        c: [pose[0], pose[1]],
        half: [
            model.platform.half_x_m + margin,
            model.platform.half_y_m + margin,
        ],
        yaw: pose[2],
    }
}

/// Free platform positions on a grid of [`GRID_M`] in the two axis-aligned headings
/// (0 and 90°), the footprint grown by [`GRID_MARGIN_M`]; neighbours of the same heading
/// are joined, and the two headings of one cell where the platform can turn in place.
pub struct ConnectivityGrid {
    nx: usize,
    ny: usize,
    x0: f64,
    y0: f64,
    /// `free[(o * ny + j) * nx + i]`.
    free: Vec<bool>,
    turn: Vec<bool>,
}

impl ConnectivityGrid {
    pub fn new(model: &RobotModel, room: &Room, obstacles: &[Rect2]) -> Self {
        let nx = ((room.x1 - room.x0) / GRID_M).floor() as usize + 1;
        let ny = ((room.y1 - room.y0) / GRID_M).floor() as usize + 1;
        let (x0, y0) = (room.x0, room.y0);
        let turn_radius = model.platform.half_x_m.hypot(model.platform.half_y_m) + GRID_MARGIN_M;
        let mut free = vec![false; 2 * nx * ny];
        let mut turn = vec![false; nx * ny];
        for j in 0..ny {
            for i in 0..nx {
                let (x, y) = (x0 + i as f64 * GRID_M, y0 + j as f64 * GRID_M);
                for o in 0..2 {
                    let f = footprint(model, [x, y, o as f64 * FRAC_PI_2], GRID_MARGIN_M);
                    free[(o * ny + j) * nx + i] =
                        f.inside(room, 0.0) && obstacles.iter().all(|b| !f.overlaps(b, 0.0));
                }
                turn[j * nx + i] = x - turn_radius >= room.x0
                    && x + turn_radius <= room.x1
                    && y - turn_radius >= room.y0
                    && y + turn_radius <= room.y1
                    && obstacles
                        .iter()
                        .all(|b| b.distance_to([x, y]) >= turn_radius);
            }
        }
        ConnectivityGrid {
            nx,
            ny,
            x0,
            y0,
            free,
            turn,
        }
    }

    /// Label of the connected component of every node (`usize::MAX` when not free).
    fn components(&self) -> (Vec<usize>, usize) {
        let (nx, ny) = (self.nx, self.ny);
        let mut label = vec![usize::MAX; self.free.len()];
        let mut count = 0;
        let mut stack = Vec::new();
        for seed in 0..self.free.len() {
            if !self.free[seed] || label[seed] != usize::MAX {
                continue;
            }
            label[seed] = count;
            stack.push(seed);
            while let Some(n) = stack.pop() {
                let (o, rest) = (n / (nx * ny), n % (nx * ny));
                let (j, i) = (rest / nx, rest % nx);
                let mut next = Vec::with_capacity(5);
                if i > 0 {
                    next.push(n - 1);
                }
                if i + 1 < nx {
                    next.push(n + 1);
                }
                if j > 0 {
                    next.push(n - nx);
                }
                if j + 1 < ny {
                    next.push(n + nx);
                }
                if self.turn[rest] {
                    next.push((1 - o) * nx * ny + rest);
                }
                for m in next {
                    if self.free[m] && label[m] == usize::MAX {
                        label[m] = count;
                        stack.push(m);
                    }
                }
            }
            count += 1;
        }
        (label, count)
    }

    /// Whether every free node is reachable from every other one (and there is one).
    pub fn is_connected(&self) -> bool {
        self.components().1 == 1
    }

    /// The free poses `[x, y, θ]` of the grid.
    pub fn free_poses(&self) -> Vec<[f64; 3]> {
        let (nx, ny) = (self.nx, self.ny);
        (0..self.free.len())
            .filter(|&n| self.free[n])
            .map(|n| {
                let (o, rest) = (n / (nx * ny), n % (nx * ny));
                let (j, i) = (rest / nx, rest % nx);
                [
                    self.x0 + i as f64 * GRID_M,
                    self.y0 + j as f64 * GRID_M,
                    o as f64 * FRAC_PI_2,
                ]
            })
            .collect()
    }
}

/// Place the start on a free grid pose — with some chance the one nearest a corner — turned
/// and shifted a little where that stays clear, the arm at rest clear by
/// [`START_MARGIN_M`]. Returns whether the start is near a corner.
fn draw_start(d: &mut Draw, model: &RobotModel, room: &Room, doc: &mut JobDocument) -> bool {
    let rects: Vec<Rect2> = doc.obstacles.iter().map(obstacle_rect).collect();
    let mut poses = ConnectivityGrid::new(model, room, &rects).free_poses();
    assert!(!poses.is_empty(), "a layout without free platform poses");
    let near_corner = d.chance(0.3);
    if near_corner {
        let corners = [
            [room.x0, room.y0],
            [room.x1, room.y0],
            [room.x1, room.y1],
            [room.x0, room.y1],
        ];
        let k = corners[d.below(4)];
        poses.sort_by(|a, b| {
            let da = (a[0] - k[0]).hypot(a[1] - k[1]);
            let db = (b[0] - k[0]).hypot(b[1] - k[1]);
            da.total_cmp(&db)
        });
    } else {
        // Shuffle (Fisher–Yates) so that the first clear pose is a random one.
        for i in (1..poses.len()).rev() {
            poses.swap(i, d.below(i + 1));
        }
    }
    let arm = with_clearance(model, START_MARGIN_M).links;
    let world = mmplan::job::collision_world(
        &mmplan::job::Workspace::try_from(doc.workspace).expect("a valid workspace"),
        &doc.obstacles
            .iter()
            .map(|o| mmplan::job::BoxObstacle::try_from(*o).expect("a valid obstacle"))
            .collect::<Vec<_>>(),
    );
    let mut data = model.create_data();
    for p in poses.iter().take(200) {
        let flip = if d.chance(0.5) { PI } else { 0.0 };
        let (dx, dy, dt) = (
            d.range((-0.05, 0.05)),
            d.range((-0.05, 0.05)),
            d.range((-0.4, 0.4)),
        );
        let candidates = [
            [p[0] + dx, p[1] + dy, p[2] + flip + dt],
            [p[0], p[1], p[2] + flip],
            [p[0], p[1], p[2] + PI - flip],
        ];
        for c in candidates {
            let f = footprint(model, c, START_MARGIN_M);
            if !f.inside(room, 0.0) || rects.iter().any(|b| f.overlaps(b, 0.0)) {
                continue;
            }
            let theta = c[2].rem_euclid(TAU);
            if arm_clear(
                model,
                &arm,
                &world,
                &mut data,
                &Vector3::new(c[0], c[1], theta),
                None,
            ) {
                doc.start = StartDoc {
                    x_m: c[0],
                    y_m: c[1],
                    theta_rad: theta,
                };
                return near_corner;
            }
        }
    }
    panic!("no free start pose found");
}

// ---------------------------------------------------------------------------------------
// Reference search

/// Models grown by a clearance: the platform footprint, and the arm link capsules.
pub struct Grown {
    pub platform: RobotModel,
    pub links: RobotModel,
}

/// `model` with the platform footprint and the link capsules grown by `clearance`.
pub fn with_clearance(model: &RobotModel, clearance: f64) -> Grown {
    let mut platform = model.clone();
    platform.platform.half_x_m += clearance;
    platform.platform.half_y_m += clearance;
    let mut links = model.clone();
    for l in &mut links.links {
        l.radius_m += clearance;
    }
    Grown { platform, links }
}

/// Whether the arm at `q` (the rest pose when `None`) with the platform at `platform`
/// keeps the clearance of the grown `links` model to the walls, the obstacles and the floor,
/// and does not penetrate its own platform. The clearance is kept to the world only: the
/// arm folds close to its own platform by design.
pub fn arm_clear(
    model: &RobotModel,
    links: &RobotModel,
    world: &CollisionWorld,
    data: &mut RobotData,
    platform: &Vector3<f64>,
    q: Option<&Vector6<f64>>,
) -> bool {
    let q = q.unwrap_or(&model.q_rest);
    forward_kinematics(model, data, platform, q);
    if !world.arm_penetration(model, data).is_clear() {
        return false;
    }
    // The same frames with the platform box moved out of the way: only the world is met.
    let real = data.world_from_platform;
    data.world_from_platform = IsometryMatrix3::from_parts(
        Translation3::new(1e6, 1e6, 0.0),
        nalgebra::Rotation3::identity(),
    );
    let clear = world.arm_penetration(links, data).is_clear();
    data.world_from_platform = real;
    clear
}

/// Points at which the reference follows a task line.
pub const REFERENCE_LINE_POINTS: usize = 51;
/// Grid of the reference's platform positions [m] and headings [rad].
pub const REFERENCE_XY_M: f64 = 0.05;
pub const REFERENCE_HEADING_RAD: f64 = 10.0 * PI / 180.0;

/// A valid stop found by the reference search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferenceStop {
    pub platform: Vector3<f64>,
    pub q_start: Vector6<f64>,
    pub branch: IkBranch,
}

/// The exhaustive reference search for the stops of one job's tasks.
pub struct ReferenceSearch {
    model: RobotModel,
    grown: Grown,
    world: CollisionWorld,
    room: Room,
    /// Floor rectangles of the obstacles.
    obstacles: Vec<Rect2>,
    singularity_margin: f64,
    clearance: f64,
}

impl ReferenceSearch {
    pub fn new(job: &Job) -> Self {
        let model = job.robot().as_ref().clone();
        let ws = job.workspace();
        ReferenceSearch {
            grown: with_clearance(&model, REFERENCE_CLEARANCE_M),
            model,
            world: job.collision_world(),
            room: Room {
                x0: ws.x_min_m(),
                x1: ws.x_max_m(),
                y0: ws.y_min_m(),
                y1: ws.y_max_m(),
            },
            obstacles: job
                .obstacles()
                .iter()
                .map(|o| Rect2 {
                    c: [o.center_xy_m().x, o.center_xy_m().y],
                    half: [0.5 * o.size_m().x, 0.5 * o.size_m().y],
                    yaw: o.yaw_rad(),
                })
                .collect(),
            singularity_margin: job.planner().singularity_margin(),
            clearance: REFERENCE_CLEARANCE_M,
        }
    }

    /// Every task's first valid stop that the platform can reach from the job's start pose
    /// (see [`Reachability`]), or the first task (in document order) without one.
    pub fn job_stops(&self, job: &Job) -> Result<Vec<ReferenceStop>, Unsolvable> {
        let mut reach = Reachability::new(self, job.start_platform());
        job.tasks()
            .iter()
            .enumerate()
            .map(|(task, t)| {
                let mut any = false;
                self.stop_where(t, |p| {
                    any = true;
                    reach.reaches(self, p)
                })
                .ok_or(Unsolvable {
                    task,
                    stop_exists: any,
                })
            })
            .collect()
    }

    /// Platform poses of the grid from which the shoulder may reach both wrist ends of the
    /// task line, the most promising (shoulder nearest a comfortable distance from the
    /// wrist) first.
    fn candidates(&self, task: &Task) -> Vec<Vector3<f64>> {
        let m = &self.model;
        let tool = m.tool_length_m();
        let wrist_end = task.wrist_center_at_m(&task.position_m(), tool);
        let wrist_start = task.wrist_center_at_m(&task.start_point_m(), tool);
        let shoulder_z = m.arm_base_height_m() + m.dh[0].d_m;
        let reach = m.dh[1].a_m + m.dh[3].d_m;
        let dz = wrist_end.z - shoulder_z;
        if dz.abs() >= reach {
            return Vec::new();
        }
        let rho = (reach * reach - dz * dz).sqrt();
        let base = m.platform.arm_base_in_platform;
        let mut out: Vec<(f64, Vector3<f64>)> = Vec::new();
        let n_heading = (TAU / REFERENCE_HEADING_RAD).round() as usize;
        for k in 0..n_heading {
            let theta = k as f64 * REFERENCE_HEADING_RAD;
            let (s, c) = theta.sin_cos();
            let b = [c * base.x - s * base.y, s * base.x + c * base.y];
            // Centres whose shoulder lies within rho of the end wrist.
            let (cx, cy) = (wrist_end.x - b[0], wrist_end.y - b[1]);
            let lo_i = ((cx - rho) / REFERENCE_XY_M).floor() as i64;
            let hi_i = ((cx + rho) / REFERENCE_XY_M).ceil() as i64;
            let lo_j = ((cy - rho) / REFERENCE_XY_M).floor() as i64;
            let hi_j = ((cy + rho) / REFERENCE_XY_M).ceil() as i64;
            for i in lo_i..=hi_i {
                for j in lo_j..=hi_j {
                    let (x, y) = (i as f64 * REFERENCE_XY_M, j as f64 * REFERENCE_XY_M);
                    let sh = [x + b[0], y + b[1]];
                    let de = (sh[0] - wrist_end.x).hypot(sh[1] - wrist_end.y);
                    let ds = (sh[0] - wrist_start.x).hypot(sh[1] - wrist_start.y);
                    if de > rho || ds > rho {
                        continue;
                    }
                    let f = footprint(&self.model, [x, y, theta], self.clearance);
                    if !f.inside(&self.room, 0.0) {
                        continue;
                    }
                    out.push(((de - 0.6 * rho).abs(), Vector3::new(x, y, theta)));
                }
            }
        }
        out.sort_by(|a, b| a.0.total_cmp(&b.0));
        out.into_iter().map(|(_, p)| p).collect()
    }

    /// A valid stop of `task`, if the grid has one.
    pub fn stop(&self, task: &Task) -> Option<ReferenceStop> {
        self.stop_where(task, |_| true)
    }

    /// The first valid stop of `task` on the grid that `accept` accepts; `accept` is asked
    /// about valid stops only.
    fn stop_where(
        &self,
        task: &Task,
        mut accept: impl FnMut(&Vector3<f64>) -> bool,
    ) -> Option<ReferenceStop> {
        let m = &self.model;
        let mut data = m.create_data();
        let start = task.world_from_tool_start();
        let end = task.position_m();
        for platform in self.candidates(task) {
            forward_kinematics(m, &mut data, &platform, &m.q_rest);
            if !self
                .world
                .platform_penetration(&self.grown.platform, &data.world_from_platform)
                .is_clear()
            {
                continue;
            }
            let Ok(sols) = inverse_kinematics_world(m, &platform, &start) else {
                continue;
            };
            let mut rest_checked = false;
            for s in sols.iter() {
                if !m.within_limits(&s.q) {
                    continue;
                }
                let line = TaskLine::new(m, platform, &start, &end, s.q, s.branch);
                let Ok(check) = check_task_line(m, &mut data, &line, REFERENCE_LINE_POINTS, None)
                else {
                    continue;
                };
                if check.limit_excess_rad > 0.0 || check.sigma_min < self.singularity_margin {
                    continue;
                }
                if !rest_checked {
                    if !arm_clear(
                        m,
                        &self.grown.links,
                        &self.world,
                        &mut data,
                        &platform,
                        None,
                    ) {
                        break;
                    }
                    rest_checked = true;
                }
                if self.line_clear(&mut data, &line) {
                    if !accept(&platform) {
                        break;
                    }
                    return Some(ReferenceStop {
                        platform,
                        q_start: s.q,
                        branch: s.branch,
                    });
                }
            }
        }
        None
    }

    /// The arm keeps its clearance at every point of the task line.
    fn line_clear(&self, data: &mut RobotData, line: &TaskLine) -> bool {
        let m = &self.model;
        let mut q_prev = line.q_start;
        for k in 0..REFERENCE_LINE_POINTS {
            let sigma = k as f64 / (REFERENCE_LINE_POINTS - 1) as f64;
            let Ok(j) = line.joint_state(m, data, sigma, 0.0, 0.0, &q_prev) else {
                return false;
            };
            if !arm_clear(
                m,
                &self.grown.links,
                &self.world,
                data,
                &line.platform,
                Some(&j.q),
            ) {
                return false;
            }
            q_prev = j.q;
        }
        true
    }
}

/// A job whose task has no valid stop the platform can reach.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Unsolvable {
    /// Index of the task in the document.
    pub task: usize,
    /// Whether the task has valid stops, none of them reachable from the start.
    pub stop_exists: bool,
}

/// Headings of the reference grid.
const LATTICE_HEADINGS: usize = 36;

/// Platform poses reachable from a start pose with the arm at rest, searched breadth first
/// (lazily, as far as each question needs) on the reference's grid of positions and headings:
/// a pose is free when the platform footprint and the arm at rest keep [`CLEARANCE_M`] to the
/// world; each pose is joined to its 26 neighbours (steps of one grid cell in x, y and
/// heading, alone or combined). The moves between poses are not checked, so the search may
/// call a pose reachable that a continuous motion cannot reach, never the reverse at this
/// grid: it errs towards calling a layout solvable.
pub struct Reachability {
    /// Grid index of `x = 0`, `y = 0` shifted so that the room starts at index 0.
    i0: i64,
    j0: i64,
    nx: usize,
    ny: usize,
    /// 0 not yet checked, 1 blocked, 2 free and not yet reached, 3 reached.
    state: Vec<u8>,
    queue: std::collections::VecDeque<usize>,
    platform: RobotModel,
    links: RobotModel,
    obstacles: Vec<Rect2>,
    /// Radius of a circle about the platform centre holding the footprint and the arm at
    /// rest, grown by the clearance [m].
    radius_m: f64,
    data: RobotData,
}

impl Reachability {
    fn new(search: &ReferenceSearch, start: Vector3<f64>) -> Self {
        let m = &search.model;
        let grown = with_clearance(m, CLEARANCE_M);
        let mut data = m.create_data();
        forward_kinematics(m, &mut data, &Vector3::zeros(), &m.q_rest);
        let arm_radius = m
            .links
            .iter()
            .flat_map(|l| {
                let pose = &data.world_from_frame[l.body];
                [pose * l.start_in_body, pose * l.end_in_body]
                    .map(|p| p.x.hypot(p.y) + l.radius_m + CLEARANCE_M)
            })
            .fold(0.0, f64::max);
        let radius_m = (m.platform.half_x_m + CLEARANCE_M)
            .hypot(m.platform.half_y_m + CLEARANCE_M)
            .max(arm_radius);
        let room = &search.room;
        let i0 = (room.x0 / REFERENCE_XY_M).floor() as i64;
        let j0 = (room.y0 / REFERENCE_XY_M).floor() as i64;
        let nx = ((room.x1 / REFERENCE_XY_M).ceil() as i64 - i0 + 1) as usize;
        let ny = ((room.y1 / REFERENCE_XY_M).ceil() as i64 - j0 + 1) as usize;
        let mut r = Reachability {
            i0,
            j0,
            nx,
            ny,
            state: vec![0; nx * ny * LATTICE_HEADINGS],
            queue: Default::default(),
            platform: grown.platform,
            links: grown.links,
            obstacles: search.obstacles.clone(),
            radius_m,
            data,
        };
        // The start joins the grid poses of the cell and heading interval around it (and,
        // where all of those are blocked, the next ring around them).
        let fi = start.x / REFERENCE_XY_M - i0 as f64;
        let fj = start.y / REFERENCE_XY_M - j0 as f64;
        let fk = start.z.rem_euclid(TAU) / REFERENCE_HEADING_RAD;
        for ring in [0i64, 1] {
            for di in -ring..=1 + ring {
                for dj in -ring..=1 + ring {
                    for dk in -ring..=1 + ring {
                        let n = r.node(
                            fi.floor() as i64 + di,
                            fj.floor() as i64 + dj,
                            fk.floor() as i64 + dk,
                        );
                        if let Some(n) = n
                            && r.state[n] != 3
                            && r.free(search, n)
                        {
                            r.state[n] = 3;
                            r.queue.push_back(n);
                        }
                    }
                }
            }
            if !r.queue.is_empty() {
                break;
            }
        }
        r
    }

    /// The node of grid cell `(i, j)` (from the room's first cell) and heading `k`
    /// (wrapped), if inside the grid.
    fn node(&self, i: i64, j: i64, k: i64) -> Option<usize> {
        let k = k.rem_euclid(LATTICE_HEADINGS as i64) as usize;
        (i >= 0 && j >= 0 && (i as usize) < self.nx && (j as usize) < self.ny)
            .then(|| (k * self.ny + j as usize) * self.nx + i as usize)
    }

    fn pose(&self, n: usize) -> Vector3<f64> {
        let (k, rest) = (n / (self.nx * self.ny), n % (self.nx * self.ny));
        let (j, i) = (rest / self.nx, rest % self.nx);
        Vector3::new(
            (i as i64 + self.i0) as f64 * REFERENCE_XY_M,
            (j as i64 + self.j0) as f64 * REFERENCE_XY_M,
            k as f64 * REFERENCE_HEADING_RAD,
        )
    }

    /// Whether node `n` is free, checked once.
    fn free(&mut self, search: &ReferenceSearch, n: usize) -> bool {
        if self.state[n] == 0 {
            let p = self.pose(n);
            let room = &search.room;
            let r = self.radius_m;
            let far = p.x - r >= room.x0
                && p.x + r <= room.x1
                && p.y - r >= room.y0
                && p.y + r <= room.y1
                && self.obstacles.iter().all(|b| b.distance_to([p.x, p.y]) > r);
            let free = far || {
                forward_kinematics(&search.model, &mut self.data, &p, &search.model.q_rest);
                search
                    .world
                    .platform_penetration(&self.platform, &self.data.world_from_platform)
                    .is_clear()
                    && arm_clear(
                        &search.model,
                        &self.links,
                        &search.world,
                        &mut self.data,
                        &p,
                        None,
                    )
            };
            self.state[n] = if free { 2 } else { 1 };
        }
        self.state[n] >= 2
    }

    /// Whether the grid pose `platform` is reachable from the start.
    fn reaches(&mut self, search: &ReferenceSearch, platform: &Vector3<f64>) -> bool {
        let Some(target) = self.node(
            (platform.x / REFERENCE_XY_M).round() as i64 - self.i0,
            (platform.y / REFERENCE_XY_M).round() as i64 - self.j0,
            (platform.z.rem_euclid(TAU) / REFERENCE_HEADING_RAD).round() as i64,
        ) else {
            return false;
        };
        while self.state[target] != 3 {
            let Some(n) = self.queue.pop_front() else {
                return false;
            };
            let (k, rest) = (n / (self.nx * self.ny), n % (self.nx * self.ny));
            let (j, i) = ((rest / self.nx) as i64, (rest % self.nx) as i64);
            for dk in -1..=1 {
                for dj in -1..=1 {
                    for di in -1..=1 {
                        let Some(m) = self.node(i + di, j + dj, k as i64 + dk) else {
                            continue;
                        };
                        if self.state[m] != 3 && self.free(search, m) {
                            self.state[m] = 3;
                            self.queue.push_back(m);
                        }
                    }
                }
            }
        }
        true
    }
}
