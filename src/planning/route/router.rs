//! Collision-free platform routes between two poses for the benchmark planner.
//!
//! The search runs A* over a lattice of platform poses (x, y on [`CELL_M`] cells inside the
//! workspace, [`HEADINGS`] headings) with the arm at rest. A lattice pose is free when the
//! platform footprint and the arm's link capsules, each inflated by the required clearance,
//! are clear of walls and obstacles. Moves: one cell to any of the 8 neighbours (cost: the
//! distance) or one heading step in place (cost: the wheel arc `r·Δθ`, r the half diagonal
//! of the footprint, as in (4.30)). The end poses join the lattice through straight moves to
//! nearby lattice poses. Every lattice move is checked between its ends too (the arm at rest
//! sweeps far when the platform turns). The lattice path is then merged into straight runs
//! and shortcut greedily (from each waypoint, the farthest later waypoint reachable in a
//! straight move); every move of the route is checked at poses
//! [`super::pose_check::CHECK_STEP_M`] apart.
//!
//! Required clearance at a pose p: `min(c, ½·d)`, d the horizontal distance of p from the
//! nearer end pose. The end poses are given by the caller (a task's stop can stand closer to
//! the wall than c), so the route may start and end within c but must open up the clearance
//! as it leaves them.

use super::pose_check::{PoseCheck, move_length_m, turn_radius_m};
use crate::collision::{CollisionWorld, Walls};
use crate::math::wrap_pi;
use crate::robot::RobotModel;
use nalgebra::Vector3;
use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::f64::consts::TAU;

/// Lattice spacing in x and y [m].
pub const CELL_M: f64 = 0.05;
/// Lattice headings per turn.
pub const HEADINGS: usize = 16;
/// Largest distance between the poses checked along a lattice move [m of centre path or of
/// wheel arc]: coarser than the final check, whose clearance covers the poses in between; the
/// route's moves are checked at [`super::pose_check::CHECK_STEP_M`] after the shortcut.
const LATTICE_CHECK_STEP_M: f64 = 0.04;
/// Lattice cells (per axis) around an end pose that it may join directly.
const JOIN_CELLS: i64 = 2;
/// Extra clearance a routed platform path keeps where the room allows it [m], so that its
/// straight legs keep the clearance between the samples of their certificate too.
pub const ROUTE_MARGIN_M: f64 = 0.005;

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
        let step = TAU / HEADINGS as f64;
        let k0 = (pose.z.rem_euclid(TAU) / step).floor() as usize % HEADINGS;
        self.around(pose, JOIN_CELLS, &[k0, (k0 + 1) % HEADINGS])
    }

    /// Lattice states within `cells` of `pose` (per axis) at the headings `headings`.
    fn around(&self, pose: &Vector3<f64>, cells: i64, headings: &[usize]) -> Vec<usize> {
        let ci = ((pose.x - self.x0) / CELL_M).round() as i64;
        let cj = ((pose.y - self.y0) / CELL_M).round() as i64;
        let mut out = Vec::new();
        for &k in headings {
            for j in cj - cells..=cj + cells {
                for i in ci - cells..=ci + cells {
                    if (0..self.nx as i64).contains(&i) && (0..self.ny as i64).contains(&j) {
                        out.push(self.index(i as usize, j as usize, k));
                    }
                }
            }
        }
        out
    }
}

/// A collision-free platform route from `from` to `to` with the arm at rest, for the
/// footprint and the links inflated by `clearance_m` (relaxed near the end poses, see the
/// module documentation) — the shortest on the lattice, then shortcut: the poses between
/// straight platform moves, `from` first and `to` last. A straight move that is already
/// clear is the route `[from, to]`. The last pose's θ may differ from `to.z` by whole turns
/// when the route has to turn the long way. `None` when the lattice holds no route.
pub fn platform_route(
    model: &RobotModel,
    world: &CollisionWorld,
    walls: &Walls,
    from: &Vector3<f64>,
    to: &Vector3<f64>,
    clearance_m: f64,
) -> Option<Vec<Vector3<f64>>> {
    Router::new(model, world, walls, clearance_m).route(from, to)
}

/// The clearance required at a pose of a move `from → to`: `clearance_m`, relaxed to half
/// the distance from the nearer end (the larger of the centre distance and the wheel arc,
/// so that a turn in place is held to the clearance too), where a move leaves or enters a
/// tight pose.
fn tapered<'m>(
    model: &'m RobotModel,
    from: &Vector3<f64>,
    to: &Vector3<f64>,
    clearance_m: f64,
) -> impl Fn(&Vector3<f64>) -> f64 + use<'m> {
    let (a, b, r) = (*from, *to, turn_radius_m(model));
    // The footprint at θ and θ + 2π is the same: the turn is measured the short way.
    let travelled = move |e: &Vector3<f64>, p: &Vector3<f64>| {
        (p.xy() - e.xy()).norm().max(r * wrap_pi(p.z - e.z).abs())
    };
    move |p: &Vector3<f64>| clearance_m.min(0.5 * travelled(&a, p).min(travelled(&b, p)))
}

/// Routes in one world, remembering which lattice states a start pose reaches once a search
/// from it has run out of states: a later goal from that start with no reached state within
/// [`JOIN_CELLS`] + 2 cells has no route either (the required clearance differs only within
/// 2c of the goal, less than two cells more than a join reaches).
pub struct Router<'a> {
    model: &'a RobotModel,
    check: PoseCheck<'a>,
    lattice: Lattice,
    clearance_m: f64,
    reached_from: Option<(Vector3<f64>, Vec<bool>)>,
}

impl<'a> Router<'a> {
    pub fn new(
        model: &'a RobotModel,
        world: &'a CollisionWorld,
        walls: &Walls,
        clearance_m: f64,
    ) -> Self {
        Router {
            model,
            check: PoseCheck::new(model, world),
            lattice: Lattice::new(walls),
            clearance_m,
            reached_from: None,
        }
    }

    /// The straight move `from → to` is clear for the real footprint and the arm at rest.
    pub fn straight_is_clear(&mut self, from: &Vector3<f64>, to: &Vector3<f64>) -> bool {
        self.check.move_is_clear(from, to, |_| 0.0)
    }

    /// The straight move `from → to` keeps the router's clearance (relaxed to half the
    /// distance from either end, where a move leaves or enters a tight stop).
    pub fn straight_keeps_clearance(&mut self, from: &Vector3<f64>, to: &Vector3<f64>) -> bool {
        let required = tapered(self.model, from, to, self.clearance_m);
        self.check.move_is_clear(from, to, required)
    }

    /// See [`platform_route`].
    pub fn route(&mut self, from: &Vector3<f64>, to: &Vector3<f64>) -> Option<Vec<Vector3<f64>>> {
        let required = tapered(self.model, from, to, self.clearance_m);
        if self.check.move_is_clear(from, to, &required) {
            return Some(vec![*from, *to]);
        }
        if let Some((start, reached)) = &self.reached_from {
            let all: Vec<usize> = (0..HEADINGS).collect();
            let near = self.lattice.around(to, JOIN_CELLS + 2, &all);
            if start == from && !near.iter().any(|&s| reached[s]) {
                return None;
            }
        }
        let lattice = &self.lattice;
        let states = match search(lattice, &mut self.check, from, to, &required) {
            Ok(states) => states,
            Err(reached) => {
                self.reached_from = Some((*from, reached));
                return None;
            }
        };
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
        let model = self.model;
        poses.dedup_by(|b, a| move_length_m(model, a, b) < 1e-9);
        let poses = merge_straight_runs(&poses, turn_radius_m(model));
        shortcut(&mut self.check, &poses, &required)
    }
}

/// A* from `from` to `to` over the lattice; the lattice states of the route in order, or,
/// when there is none, which states `from` reaches.
fn search(
    lattice: &Lattice,
    check: &mut PoseCheck<'_>,
    from: &Vector3<f64>,
    to: &Vector3<f64>,
    required: &dyn Fn(&Vector3<f64>) -> f64,
) -> Result<Vec<usize>, Vec<bool>> {
    let r = turn_radius_m(check.model());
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
    let mut is_free = |s: usize, check: &mut PoseCheck<'_>| {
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
        let mut relax = |next: usize, step_cost: f64, check: &mut PoseCheck<'_>| {
            let g = c + step_cost;
            if g < cost[next]
                && is_free(next, check)
                && check.between_is_clear(
                    &p,
                    &joined(&lattice.pose(next), &p),
                    LATTICE_CHECK_STEP_M,
                    required,
                )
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
        return Err(cost[..n].iter().map(|c| c.is_finite()).collect());
    }
    let mut states = Vec::new();
    let mut s = parent[goal];
    while s != start {
        states.push(s);
        s = parent[s];
    }
    states.reverse();
    Ok(states)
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
    check: &mut PoseCheck<'_>,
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
#[path = "router_tests.rs"]
mod tests;
