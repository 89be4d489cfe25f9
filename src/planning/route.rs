//! Collision-free platform routes between two poses for the benchmark planner.
//!
//! The search runs A* over a lattice of platform poses (x, y on [`CELL_M`] cells inside the
//! workspace, [`HEADINGS`] headings) with the arm at rest. A lattice pose is free when the
//! platform footprint, inflated on every side by the required clearance, and the arm at rest
//! are clear of walls and obstacles. Moves: one cell to any of the 8 neighbours (cost: the
//! distance) or one heading step in place (cost: the wheel arc `r·Δθ`, r the half diagonal
//! of the footprint, as in (4.30)). The end poses join the lattice through straight moves to
//! nearby lattice poses; every move is checked at poses [`CHECK_STEP_M`] apart (the arm at
//! rest sweeps far when the platform turns). The lattice path is then merged into straight runs and shortcut
//! greedily (from each waypoint, the farthest later waypoint reachable in a straight move).
//!
//! Required clearance at a pose p: `min(c, ½·d)`, d the horizontal distance of p from the
//! nearer end pose. The end poses are given by the caller (a task's stop can stand closer to
//! the wall than c), so the route may start and end within c but must open up the clearance
//! as it leaves them.

use crate::collision::{CollisionWorld, Walls};
use crate::kinematics::forward_kinematics;
use crate::math::{world_from_platform, wrap_pi};
use crate::robot::{RobotData, RobotModel};
use nalgebra::Vector3;
use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::f64::consts::TAU;

/// Lattice spacing in x and y [m].
pub const CELL_M: f64 = 0.05;
/// Lattice headings per turn.
pub const HEADINGS: usize = 16;
/// Largest distance between the poses checked along a straight move [m of centre path or of
/// wheel arc].
pub const CHECK_STEP_M: f64 = 0.01;
/// Lattice cells (per axis) around an end pose that it may join directly.
const JOIN_CELLS: i64 = 2;

/// Checks platform poses (arm at rest) against a world with a given inflation of the
/// platform footprint and of the arm's link capsules.
pub struct Clearance<'a> {
    model: &'a RobotModel,
    /// The model with the footprint inflated (platform check).
    platform: RobotModel,
    /// The model with the link radii inflated and its own platform box shrunk to a point on
    /// the floor, so that the arm at rest is checked against the world only.
    arm: RobotModel,
    world: &'a CollisionWorld,
    data: RobotData,
}

impl<'a> Clearance<'a> {
    pub fn new(model: &'a RobotModel, world: &'a CollisionWorld) -> Self {
        let mut arm = model.clone();
        arm.platform.half_x_m = 1e-9;
        arm.platform.half_y_m = 1e-9;
        arm.platform.height_m = 1e-9;
        Clearance {
            model,
            platform: model.clone(),
            arm,
            world,
            data: model.create_data(),
        }
    }

    /// The platform at `pose` with its footprint grown by `inflation_m` on every side, and
    /// the arm at rest with its link capsules grown by `inflation_m`, are clear (touching
    /// counts as clear).
    pub fn pose_is_clear(&mut self, pose: &Vector3<f64>, inflation_m: f64) -> bool {
        self.platform.platform.half_x_m = self.model.platform.half_x_m + inflation_m;
        self.platform.platform.half_y_m = self.model.platform.half_y_m + inflation_m;
        let world_from_platform = world_from_platform(pose);
        if !self
            .world
            .platform_penetration(&self.platform, &world_from_platform)
            .is_clear()
        {
            return false;
        }
        for (link, real) in self.arm.links.iter_mut().zip(&self.model.links) {
            link.radius_m = real.radius_m + inflation_m;
        }
        forward_kinematics(self.model, &mut self.data, pose, &self.model.q_rest);
        if inflation_m == 0.0 {
            return self
                .world
                .arm_penetration(self.model, &self.data)
                .is_clear();
        }
        self.world.arm_penetration(&self.arm, &self.data).is_clear()
    }

    /// The straight platform move `from → to` (x, y and θ interpolated together, the path of
    /// a quartic with p5 = 0) is clear at poses at most [`CHECK_STEP_M`] apart, with the
    /// inflation `inflation(pose)` at each.
    pub fn move_is_clear(
        &mut self,
        from: &Vector3<f64>,
        to: &Vector3<f64>,
        inflation: impl Fn(&Vector3<f64>) -> f64,
    ) -> bool {
        let n = (move_length_m(self.model, from, to) / CHECK_STEP_M)
            .ceil()
            .max(1.0) as usize;
        (0..=n).all(|k| {
            let pose = from + (to - from) * (k as f64 / n as f64);
            self.pose_is_clear(&pose, inflation(&pose))
        })
    }
}

/// Half diagonal of the footprint: the wheel's lever arm when the platform turns.
fn turn_radius_m(model: &RobotModel) -> f64 {
    model.platform.half_x_m.hypot(model.platform.half_y_m)
}

/// The larger of the centre path and the wheel arc of a straight move (4.30).
fn move_length_m(model: &RobotModel, from: &Vector3<f64>, to: &Vector3<f64>) -> f64 {
    (to.xy() - from.xy())
        .norm()
        .max(turn_radius_m(model) * (to.z - from.z).abs())
}

/// The straight move `from → to` is clear for the real footprint and the arm at rest.
pub fn straight_move_is_clear(
    model: &RobotModel,
    world: &CollisionWorld,
    from: &Vector3<f64>,
    to: &Vector3<f64>,
) -> bool {
    Clearance::new(model, world).move_is_clear(from, to, |_| 0.0)
}

/// A* queue entry: smallest estimate first, then smallest state index.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Entry {
    estimate: f64,
    cost: f64,
    state: usize,
}
impl Eq for Entry {}
impl Ord for Entry {
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .estimate
            .total_cmp(&self.estimate)
            .then_with(|| other.state.cmp(&self.state))
    }
}
impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// The pose lattice inside the workspace rectangle.
struct Lattice {
    x0: f64,
    y0: f64,
    nx: usize,
    ny: usize,
}

impl Lattice {
    fn new(walls: &Walls) -> Self {
        let count = |lo: f64, hi: f64| ((hi - lo) / CELL_M).floor() as usize + 1;
        Lattice {
            x0: walls.x_min_m,
            y0: walls.y_min_m,
            nx: count(walls.x_min_m, walls.x_max_m),
            ny: count(walls.y_min_m, walls.y_max_m),
        }
    }
    fn len(&self) -> usize {
        self.nx * self.ny * HEADINGS
    }
    fn index(&self, i: usize, j: usize, k: usize) -> usize {
        (k * self.ny + j) * self.nx + i
    }
    fn cell(&self, state: usize) -> (usize, usize, usize) {
        let (i, rest) = (state % self.nx, state / self.nx);
        (i, rest % self.ny, rest / self.ny)
    }
    fn pose(&self, state: usize) -> Vector3<f64> {
        let (i, j, k) = self.cell(state);
        Vector3::new(
            self.x0 + i as f64 * CELL_M,
            self.y0 + j as f64 * CELL_M,
            k as f64 * TAU / HEADINGS as f64,
        )
    }
    /// Lattice states within [`JOIN_CELLS`] of `pose` at the two headings around its θ.
    fn near(&self, pose: &Vector3<f64>) -> Vec<usize> {
        let ci = ((pose.x - self.x0) / CELL_M).round() as i64;
        let cj = ((pose.y - self.y0) / CELL_M).round() as i64;
        let step = TAU / HEADINGS as f64;
        let k0 = (pose.z.rem_euclid(TAU) / step).floor() as usize % HEADINGS;
        let mut out = Vec::new();
        for k in [k0, (k0 + 1) % HEADINGS] {
            for j in cj - JOIN_CELLS..=cj + JOIN_CELLS {
                for i in ci - JOIN_CELLS..=ci + JOIN_CELLS {
                    if (0..self.nx as i64).contains(&i) && (0..self.ny as i64).contains(&j) {
                        out.push(self.index(i as usize, j as usize, k));
                    }
                }
            }
        }
        out
    }
}

/// The shortest collision-free platform route from `from` to `to` with the arm at rest, for
/// the footprint inflated by `clearance_m` (relaxed near the end poses, see the module
/// documentation): the poses between straight platform moves, `from` first and `to` last.
/// A straight move that is already clear is the route `[from, to]`. The last pose's θ may
/// differ from `to.z` by whole turns when the route has to turn the long way. `None` when
/// the lattice holds no route.
pub fn platform_route(
    model: &RobotModel,
    world: &CollisionWorld,
    walls: &Walls,
    from: &Vector3<f64>,
    to: &Vector3<f64>,
    clearance_m: f64,
) -> Option<Vec<Vector3<f64>>> {
    let mut check = Clearance::new(model, world);
    let (a, b) = (from.xy(), to.xy());
    let required = |p: &Vector3<f64>| {
        let d = (p.xy() - a).norm().min((p.xy() - b).norm());
        clearance_m.min(0.5 * d)
    };
    if check.move_is_clear(from, to, required) {
        return Some(vec![*from, *to]);
    }
    let lattice = Lattice::new(walls);
    let states = search(&lattice, &mut check, from, to, &required)?;
    // Lattice headings lie in [0, 2π): follow θ continuously from `from`.
    let mut poses = vec![*from];
    for s in states {
        let p = lattice.pose(s);
        let prev = poses[poses.len() - 1].z;
        poses.push(Vector3::new(p.x, p.y, prev + wrap_pi(p.z - prev)));
    }
    // Arrive at `to.z`, or whole turns off it when the route turned the long way.
    let prev = poses[poses.len() - 1].z;
    let turns = ((prev + wrap_pi(to.z - prev) - to.z) / TAU).round();
    poses.push(Vector3::new(to.x, to.y, to.z + turns * TAU));
    let r = turn_radius_m(model);
    poses.dedup_by(|b, a| move_length_m(model, a, b) < 1e-9);
    let poses = merge_straight_runs(&poses, r);
    shortcut(&mut check, &poses, &required)
}

/// A* from `from` to `to` over the lattice; the lattice states of the route in order.
fn search(
    lattice: &Lattice,
    check: &mut Clearance<'_>,
    from: &Vector3<f64>,
    to: &Vector3<f64>,
    required: &dyn Fn(&Vector3<f64>) -> f64,
) -> Option<Vec<usize>> {
    let r = turn_radius_m(check.model);
    let step = TAU / HEADINGS as f64;
    let n = lattice.len();
    let goal = n;
    let (start, unknown, free, blocked) = (usize::MAX, 0u8, 1u8, 2u8);
    let mut status = vec![unknown; n];
    let mut cost = vec![f64::INFINITY; n + 1];
    let mut parent = vec![start; n + 1];
    let mut open = BinaryHeap::new();
    // Cost of a move: centre distance plus wheel arc; the estimate below never exceeds it.
    let move_cost = |p: &Vector3<f64>, q: &Vector3<f64>| {
        (q.xy() - p.xy()).norm() + r * wrap_pi(q.z - p.z).abs()
    };
    let estimate = |p: &Vector3<f64>| move_cost(p, to);
    let mut is_free = |s: usize, check: &mut Clearance<'_>| {
        if status[s] == unknown {
            let p = lattice.pose(s);
            status[s] = if check.pose_is_clear(&p, required(&p)) {
                free
            } else {
                blocked
            };
        }
        status[s] == free
    };
    // Join a lattice pose to an end pose by a straight move turning the short way.
    let joined =
        |p: &Vector3<f64>, end: &Vector3<f64>| Vector3::new(p.x, p.y, end.z + wrap_pi(p.z - end.z));
    for s in lattice.near(from) {
        let p = lattice.pose(s);
        if is_free(s, check) && check.move_is_clear(from, &joined(&p, from), required) {
            let c = move_cost(from, &p);
            if c < cost[s] {
                cost[s] = c;
                open.push(Entry {
                    estimate: c + estimate(&p),
                    cost: c,
                    state: s,
                });
            }
        }
    }
    let mut goal_near = lattice.near(to);
    goal_near.sort_unstable();
    while let Some(Entry { cost: c, state, .. }) = open.pop() {
        if c > cost[state] {
            continue;
        }
        if state == goal {
            break;
        }
        let p = lattice.pose(state);
        if goal_near.binary_search(&state).is_ok() {
            let end = joined(to, &p);
            if check.move_is_clear(&p, &end, required) {
                let g = c + move_cost(&p, to);
                if g < cost[goal] {
                    cost[goal] = g;
                    parent[goal] = state;
                    open.push(Entry {
                        estimate: g,
                        cost: g,
                        state: goal,
                    });
                }
            }
        }
        let (i, j, k) = lattice.cell(state);
        let mut relax = |next: usize, step_cost: f64, check: &mut Clearance<'_>| {
            let g = c + step_cost;
            if g < cost[next]
                && is_free(next, check)
                && check.move_is_clear(&p, &joined(&lattice.pose(next), &p), required)
            {
                cost[next] = g;
                parent[next] = state;
                open.push(Entry {
                    estimate: g + estimate(&lattice.pose(next)),
                    cost: g,
                    state: next,
                });
            }
        };
        for (di, dj) in [
            (-1, -1),
            (0, -1),
            (1, -1),
            (-1, 0),
            (1, 0),
            (-1, 1),
            (0, 1),
            (1, 1),
        ] {
            let (ni, nj) = (i as i64 + di, j as i64 + dj);
            if (0..lattice.nx as i64).contains(&ni) && (0..lattice.ny as i64).contains(&nj) {
                let d = CELL_M * ((di * di + dj * dj) as f64).sqrt();
                relax(lattice.index(ni as usize, nj as usize, k), d, check);
            }
        }
        for nk in [(k + HEADINGS - 1) % HEADINGS, (k + 1) % HEADINGS] {
            relax(lattice.index(i, j, nk), r * step, check);
        }
    }
    if cost[goal].is_infinite() {
        return None;
    }
    let mut states = Vec::new();
    let mut s = parent[goal];
    while s != start {
        states.push(s);
        s = parent[s];
    }
    states.reverse();
    Some(states)
}

/// Drop the poses inside runs of moves in the same direction of (x, y, r·θ).
fn merge_straight_runs(poses: &[Vector3<f64>], r: f64) -> Vec<Vector3<f64>> {
    let direction = |a: &Vector3<f64>, b: &Vector3<f64>| {
        let d = Vector3::new(b.x - a.x, b.y - a.y, r * (b.z - a.z));
        d / d.norm()
    };
    let mut out = vec![poses[0]];
    for w in poses.windows(3) {
        if (direction(&w[0], &w[1]) - direction(&w[1], &w[2])).norm() > 1e-9 {
            out.push(w[1]);
        }
    }
    out.push(poses[poses.len() - 1]);
    out
}

/// From each pose, the farthest later pose a straight move reaches with the required
/// clearance; a single lattice move that the clearance rejects must at least be clear for
/// the real footprint. `None` if one is not.
fn shortcut(
    check: &mut Clearance<'_>,
    poses: &[Vector3<f64>],
    required: &dyn Fn(&Vector3<f64>) -> f64,
) -> Option<Vec<Vector3<f64>>> {
    let last = poses.len() - 1;
    let mut out = vec![poses[0]];
    let mut i = 0;
    while i < last {
        let mut j = last;
        while j > i + 1 && !check.move_is_clear(&poses[i], &poses[j], required) {
            j -= 1;
        }
        if j == i + 1
            && !check.move_is_clear(&poses[i], &poses[j], required)
            && !check.move_is_clear(&poses[i], &poses[j], |_| 0.0)
        {
            return None;
        }
        out.push(poses[j]);
        i = j;
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collision::FloorBox;
    use crate::math::Pose;
    use crate::trajectory::QuarticPath;
    use nalgebra::Translation3;
    use std::f64::consts::FRAC_PI_2;

    /// The thesis workspace x ∈ [−3, 3], y ∈ [−1, 5] with floor boxes `(x, y, half x, half y)`,
    /// 0.4 m high.
    fn room(boxes: &[[f64; 4]]) -> (Walls, CollisionWorld) {
        let walls = Walls {
            x_min_m: -3.0,
            x_max_m: 3.0,
            y_min_m: -1.0,
            y_max_m: 5.0,
            height_m: 0.5,
            thickness_m: 0.1,
        };
        let boxes = boxes.iter().map(|b| FloorBox {
            world_from_box: Pose::from_parts(
                Translation3::new(b[0], b[1], 0.2),
                nalgebra::Rotation3::identity(),
            ),
            half_extents_m: Vector3::new(b[2], b[3], 0.2),
        });
        let world = CollisionWorld::new(&walls, boxes);
        (walls, world)
    }

    /// Every route move, sampled densely as the quartic with p5 = 0 the planner drives, is
    /// clear for the real footprint with the arm at rest.
    fn assert_clear_at_dense_samples(
        model: &RobotModel,
        world: &CollisionWorld,
        r: &[Vector3<f64>],
    ) {
        let mut check = Clearance::new(model, world);
        for w in r.windows(2) {
            let path = QuarticPath::new(w[0], w[1], Vector3::zeros());
            for k in 0..=400 {
                let pose = path.eval(k as f64 / 400.0).0;
                assert!(check.pose_is_clear(&pose, 0.0), "collides at {pose:?}");
            }
        }
    }

    #[test]
    fn a_free_straight_move_stays_one_move() {
        let model = RobotModel::vincitech();
        let (walls, world) = room(&[]);
        let (from, to) = (
            Vector3::new(-1.5, 2.0, 0.0),
            Vector3::new(1.5, 2.5, FRAC_PI_2),
        );
        let route = platform_route(&model, &world, &walls, &from, &to, 0.02).unwrap();
        assert_eq!(route, vec![from, to]);
    }

    #[test]
    fn a_box_in_the_way_is_driven_around_with_the_clearance() {
        let model = RobotModel::vincitech();
        let (walls, world) = room(&[[0.0, 2.0, 0.3, 0.3]]);
        let (from, to) = (Vector3::new(-1.8, 2.0, 0.0), Vector3::new(1.8, 2.0, 0.0));
        assert!(!straight_move_is_clear(&model, &world, &from, &to));
        let route = platform_route(&model, &world, &walls, &from, &to, 0.05).unwrap();
        assert!(route.len() >= 3, "{route:?}");
        assert_eq!((route[0], route[route.len() - 1]), (from, to));
        assert_clear_at_dense_samples(&model, &world, &route);
        // Away from the ends the footprint keeps the clearance.
        let mut check = Clearance::new(&model, &world);
        for w in &route[1..route.len() - 1] {
            assert!(check.pose_is_clear(w, 0.049), "{w:?}");
        }
        // The detour is short: around a 0.6 m box with a 0.9 m wide platform.
        let length: f64 = route
            .windows(2)
            .map(|w| (w[1].xy() - w[0].xy()).norm())
            .sum();
        assert!(length < 3.6 + 1.2, "route length {length} m");
    }

    #[test]
    fn a_route_is_deterministic() {
        let model = RobotModel::vincitech();
        let (walls, world) = room(&[[0.0, 2.0, 0.3, 0.3], [0.8, 3.0, 0.1, 0.6]]);
        let (from, to) = (
            Vector3::new(-1.8, 2.0, 0.3),
            Vector3::new(1.8, 2.4, FRAC_PI_2),
        );
        let a = platform_route(&model, &world, &walls, &from, &to, 0.02).unwrap();
        let b = platform_route(&model, &world, &walls, &from, &to, 0.02).unwrap();
        assert_eq!(a, b);
        assert_clear_at_dense_samples(&model, &world, &a);
    }

    #[test]
    fn a_closed_off_goal_has_no_route() {
        let model = RobotModel::vincitech();
        // A full-width barrier across the room at y = 2.
        let (walls, world) = room(&[[0.0, 2.0, 3.1, 0.05]]);
        let (from, to) = (Vector3::new(0.0, 0.5, 0.0), Vector3::new(0.0, 3.5, 0.0));
        assert_eq!(
            platform_route(&model, &world, &walls, &from, &to, 0.02),
            None
        );
    }
}
