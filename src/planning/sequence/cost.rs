//! The cost model the task order is chosen with. Each task has a few candidate stops (the
//! stage-1 stops at o2 = o3 = ½ and three values of o1 (4.4), those that serve the task —
//! the whole task line feasible and the robot at rest keeping the clearance — else the
//! reachability map's, [`crate::planning::map_stops`]). A visit costs the arm's moves at its
//! stop (rest → task start → rest, [`arm_moves_energy_j`]); a move between two stops (or from
//! the start, or to the end pose) costs the platform's energy on its path with the rule's
//! duration ([`platform_path_energy_j`]): the straight move where it keeps the clearance, else
//! the collision-free route of straight rest-to-rest moves ([`Router`]) between the tasks'
//! first stops, joined to the candidates. Under `objective: "time"` the same pieces cost
//! their rule durations instead. The cost of an order is the least over its stops of the
//! sum ([`CostModel::order_cost`]).
//!
//! On more than [`ALL_PAIRS_TASKS`] tasks only the moves between each task and its
//! [`NEAR_TASKS`] nearest are checked and routed; a move between farther tasks is costed
//! at its straight path. Every cost is then the cheapest chain of costed moves (a route may
//! pass through any stop), so that an order never pays for a detour a chain avoids.

use crate::collision::CollisionWorld;
use crate::job::{Job, Objective};
use crate::kinematics::forward_kinematics;
use crate::math::wrap_pi;
use crate::planning::check::continuous::TIGHTNESS_M;
use crate::planning::estimate::{arm_moves_energy_j, platform_path_energy_j};
use crate::planning::optimized::{TaskGeometry, platform_for};
use crate::planning::reach::maps::ReachMaps;
use crate::planning::reach::stop_search::map_stops;
use crate::planning::reach::stops::{TaskMargins, choose_task_configuration};
use crate::planning::route::pose_check::PoseCheck;
use crate::planning::route::router::{ROUTE_MARGIN_M, Router};
use crate::robot::RobotModel;
use crate::trajectory::{
    QuarticPath, arm_move_duration_s, platform_move_duration_s, task_line_duration_s,
};
use nalgebra::Vector3;
use rayon::prelude::*;

/// Candidate stops per task.
pub const CANDIDATES_PER_TASK: usize = 3;
/// Values of o1 (position of the arm base on its arc around the wrist, (4.4)) of the
/// candidate stops, the thesis' middle first.
const O1_VALUES: [f64; CANDIDATES_PER_TASK] = [0.5, 0.2, 0.8];
/// Up to this many tasks every move between two tasks is checked and routed.
pub const ALL_PAIRS_TASKS: usize = 16;
/// Beyond [`ALL_PAIRS_TASKS`], the nearest tasks each task's moves are checked and routed to.
pub const NEAR_TASKS: usize = 8;
/// Distance between the poses at which a straight move is checked for the cost model [m].
const CHECK_STEP_M: f64 = 0.05;
/// Cost of a move with no collision-free route: far above any real one, so that an order
/// avoids it where another exists.
pub const NO_ROUTE_COST: f64 = 1e9;

/// A place the platform stands: the start, a candidate stop of a task, or the end.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Node {
    /// The task (index in the job) whose stop this is; `None` for the start and the end.
    pub task: Option<usize>,
    pub pose: Vector3<f64>,
    /// Cost of the visit (the arm's moves and the task line); 0 for the start and the end.
    pub visit: f64,
}

/// Costs of every visit and every move between the places of one job.
#[derive(Debug, Clone, PartialEq)]
pub struct CostModel {
    /// The start, then the candidates of task 0, task 1, ..., then the end (if any).
    nodes: Vec<Node>,
    /// Per task, the range of its candidates in `nodes`.
    candidates: Vec<std::ops::Range<usize>>,
    /// The end pose's node, if the job has one.
    end: Option<usize>,
    /// `moves[u * nodes + v]`: cost of the move from node u to node v.
    moves: Vec<f64>,
}

impl CostModel {
    /// The model of `job` in `world`, the stops the thesis' variables cannot place taken
    /// from the slices of `maps`.
    pub fn new(job: &Job, world: &CollisionWorld, maps: &ReachMaps) -> CostModel {
        let n = job.tasks().len();
        let mut nodes = vec![Node {
            task: None,
            pose: job.start_platform(),
            visit: 0.0,
        }];
        let per_task: Vec<Vec<Node>> = (0..n)
            .into_par_iter()
            .map(|i| task_candidates(job, world, maps, i))
            .collect();
        let mut candidates = Vec::with_capacity(n);
        for list in per_task {
            candidates.push(nodes.len()..nodes.len() + list.len());
            nodes.extend(list);
        }
        let end = job.end_platform().map(|pose| {
            nodes.push(Node {
                task: None,
                pose,
                visit: 0.0,
            });
            nodes.len() - 1
        });
        let mut model = CostModel {
            moves: Vec::new(),
            nodes,
            candidates,
            end,
        };
        model.moves = model.move_costs(job, world);
        model
    }

    /// A model of given costs: `visits[i]` the visit costs of task i's candidates, `moves`
    /// the move costs between the nodes — the start, the candidates in task order, the end
    /// when `has_end` — row by row. The nodes' poses are the origin.
    pub fn from_costs(visits: &[Vec<f64>], has_end: bool, moves: Vec<f64>) -> CostModel {
        let mut nodes = vec![Node {
            task: None,
            pose: Vector3::zeros(),
            visit: 0.0,
        }];
        let mut candidates = Vec::new();
        for (i, list) in visits.iter().enumerate() {
            candidates.push(nodes.len()..nodes.len() + list.len());
            nodes.extend(list.iter().map(|&visit| Node {
                task: Some(i),
                pose: Vector3::zeros(),
                visit,
            }));
        }
        let end = has_end.then(|| {
            nodes.push(Node {
                task: None,
                pose: Vector3::zeros(),
                visit: 0.0,
            });
            nodes.len() - 1
        });
        assert_eq!(moves.len(), nodes.len() * nodes.len(), "a cost per pair");
        CostModel {
            nodes,
            candidates,
            end,
            moves,
        }
    }

    /// Number of tasks.
    pub fn tasks(&self) -> usize {
        self.candidates.len()
    }

    /// The nodes of task `i`'s candidate stops.
    pub fn candidates(&self, i: usize) -> std::ops::Range<usize> {
        self.candidates[i].clone()
    }

    /// The node `u`.
    pub fn node(&self, u: usize) -> &Node {
        &self.nodes[u]
    }

    /// The start's node.
    pub fn start(&self) -> usize {
        0
    }

    /// Cost of the move from node `u` to node `v`.
    pub fn move_cost(&self, u: usize, v: usize) -> f64 {
        self.moves[u * self.nodes.len() + v]
    }

    /// Cost of ending at node `u`: the move to the end pose, or nothing without one.
    pub fn finish_cost(&self, u: usize) -> f64 {
        self.end.map_or(0.0, |e| self.move_cost(u, e))
    }

    /// The cost of serving the tasks in `order` (indices in the job) at their best
    /// candidates (a shortest path through the candidates, in `order`), and those
    /// candidates' nodes.
    pub fn order_cost(&self, order: &[usize]) -> (f64, Vec<usize>) {
        if order.is_empty() {
            return (self.finish_cost(self.start()), Vec::new());
        }
        // best[c]: cheapest cost of reaching candidate c of the current task, visit included.
        let mut best: Vec<(usize, f64)> = vec![(self.start(), 0.0)];
        let mut back: Vec<Vec<usize>> = Vec::with_capacity(order.len());
        for &task in order {
            let mut next = Vec::with_capacity(self.candidates[task].len());
            let mut from = Vec::with_capacity(self.candidates[task].len());
            for v in self.candidates(task) {
                let (k, cost) = cheapest(best.iter().map(|&(u, c)| c + self.move_cost(u, v)));
                next.push((v, cost + self.nodes[v].visit));
                from.push(k);
            }
            back.push(from);
            best = next;
        }
        let (mut k, total) = cheapest(best.iter().map(|&(u, c)| c + self.finish_cost(u)));
        let mut chosen = vec![0; order.len()];
        for step in (0..order.len()).rev() {
            chosen[step] = self.candidates[order[step]].start + k;
            k = back[step][k];
        }
        (total, chosen)
    }

    /// The cost of `order` as [`CostModel::order_cost`] computes it (the same sums in the
    /// same order, so the same bits), without the candidates' nodes and allocating nothing:
    /// the local search evaluates it for every move it tries.
    pub fn order_total(&self, order: &[usize]) -> f64 {
        const MAX: usize = 8;
        if order.iter().any(|&t| self.candidates[t].len() > MAX) {
            return self.order_cost(order).0;
        }
        let mut best = [(0usize, 0.0f64); MAX];
        best[0] = (self.start(), 0.0);
        let mut len = 1;
        for &task in order {
            let mut next = [(0usize, 0.0f64); MAX];
            let mut m = 0;
            for v in self.candidates(task) {
                let (_, cost) =
                    cheapest(best[..len].iter().map(|&(u, c)| c + self.move_cost(u, v)));
                next[m] = (v, cost + self.nodes[v].visit);
                m += 1;
            }
            (best, len) = (next, m);
        }
        cheapest(best[..len].iter().map(|&(u, c)| c + self.finish_cost(u))).1
    }

    /// The costs of every move between two nodes, closed under chaining.
    fn move_costs(&self, job: &Job, world: &CollisionWorld) -> Vec<f64> {
        let count = self.nodes.len();
        let n = self.tasks();
        // The places a task's moves are checked and routed between: the start, the first
        // candidate of each task, the end.
        let anchors: Vec<usize> = std::iter::once(0)
            .chain(self.candidates.iter().map(|r| r.start))
            .chain(self.end)
            .collect();
        let pairs: Vec<(usize, usize)> = (0..anchors.len())
            .flat_map(|a| (a + 1..anchors.len()).map(move |b| (a, b)))
            .filter(|&(a, b)| n <= ALL_PAIRS_TASKS || self.near(&anchors, a, b))
            .collect();
        let ways: Vec<Way> = pairs
            .par_iter()
            .map(|&(a, b)| {
                let (u, v) = (anchors[a], anchors[b]);
                route_between(job, world, &self.nodes[u].pose, &self.nodes[v].pose)
            })
            .collect();
        // way[a][b]: the waypoints between anchors a and b (in a → b order), when checked.
        let mut way: Vec<Vec<Option<Way>>> = vec![vec![None; anchors.len()]; anchors.len()];
        for (&(a, b), w) in pairs.iter().zip(ways) {
            way[b][a] = Some(w.as_ref().map(|w| w.iter().rev().copied().collect()));
            way[a][b] = Some(w);
        }
        let anchor_of = |u: usize| match self.nodes[u].task {
            Some(i) => i + 1,
            None if u == 0 => 0,
            None => anchors.len() - 1,
        };
        let measure = Measure::of(job);
        let rows: Vec<Vec<f64>> = (0..count)
            .into_par_iter()
            .map(|u| {
                let mut data = job.robot().create_data();
                (0..count)
                    .map(|v| {
                        let (a, b) = (anchor_of(u), anchor_of(v));
                        let (from, to) = (self.nodes[u].pose, self.nodes[v].pose);
                        match &way[a][b] {
                            _ if u == v => 0.0,
                            _ if a == b => measure.chain(job, &mut data, &from, &[], &to),
                            Some(Some(w)) => measure.chain(job, &mut data, &from, w, &to),
                            Some(None) => NO_ROUTE_COST,
                            None => measure.chain(job, &mut data, &from, &[], &to),
                        }
                    })
                    .collect()
            })
            .collect();
        let mut moves: Vec<f64> = rows.into_iter().flatten().collect();
        close_under_chaining(&mut moves, count);
        moves
    }

    /// Whether anchors `a` and `b` (the start, the tasks' first candidates, the end) are
    /// near: one is among the other's [`NEAR_TASKS`] nearest anchors.
    fn near(&self, anchors: &[usize], a: usize, b: usize) -> bool {
        let distance = |x: usize, y: usize| {
            (self.nodes[anchors[x]].pose.xy() - self.nodes[anchors[y]].pose.xy()).norm()
        };
        let is_near = |x: usize, y: usize| {
            let d = distance(x, y);
            let closer = (0..anchors.len())
                .filter(|&z| z != x && z != y)
                .filter(|&z| (distance(x, z), z) < (d, y))
                .count();
            closer < NEAR_TASKS
        };
        is_near(a, b) || is_near(b, a)
    }
}

/// The waypoints of a collision-free path between two places (none for the straight move);
/// `None` when no route exists.
type Way = Option<Vec<Vector3<f64>>>;

/// The index and value of the smallest of `costs` (the first of equal ones).
fn cheapest(costs: impl Iterator<Item = f64>) -> (usize, f64) {
    costs.enumerate().fold(
        (0, f64::INFINITY),
        |best, (k, c)| {
            if c < best.1 { (k, c) } else { best }
        },
    )
}

/// Floyd–Warshall: every cost becomes the cheapest chain of moves between its two nodes.
fn close_under_chaining(moves: &mut [f64], count: usize) {
    for w in 0..count {
        for u in 0..count {
            let uw = moves[u * count + w];
            if uw >= NO_ROUTE_COST {
                continue;
            }
            for v in 0..count {
                let chained = uw + moves[w * count + v];
                if chained < moves[u * count + v] {
                    moves[u * count + v] = chained;
                }
            }
        }
    }
}

/// What a cost measures.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Measure {
    /// Energy [J] with the rule's durations.
    Energy,
    /// The rule's durations [s].
    Time,
}

impl Measure {
    fn of(job: &Job) -> Measure {
        match job.planner().objective() {
            Objective::Energy => Measure::Energy,
            Objective::Time => Measure::Time,
        }
    }

    /// Cost of the platform driving `from`, through `via`, to `to` in straight rest-to-rest
    /// moves (θ turned the short way at each).
    fn chain(
        &self,
        job: &Job,
        data: &mut crate::robot::RobotData,
        from: &Vector3<f64>,
        via: &[Vector3<f64>],
        to: &Vector3<f64>,
    ) -> f64 {
        let model = job.robot().as_ref();
        let a_max = job.planner().a_max_m_s2();
        let mut here = *from;
        let mut total = 0.0;
        for p in via.iter().chain(std::iter::once(to)) {
            let next = Vector3::new(p.x, p.y, here.z + wrap_pi(p.z - here.z));
            total += match self {
                Measure::Energy => {
                    let path = QuarticPath::new(here, next, Vector3::zeros());
                    platform_path_energy_j(model, a_max, &path, data).unwrap_or(NO_ROUTE_COST)
                }
                Measure::Time => platform_move_duration_s(model, &here, &next, a_max),
            };
            here = next;
        }
        total
    }
}

/// The waypoints between `from` and `to` of a collision-free platform path of straight
/// moves (empty for the straight move itself), checked at poses [`CHECK_STEP_M`] apart;
/// `None` when there is no route.
fn route_between(
    job: &Job,
    world: &CollisionWorld,
    from: &Vector3<f64>,
    to: &Vector3<f64>,
) -> Option<Vec<Vector3<f64>>> {
    let model = job.robot().as_ref();
    let clearance = job.required_clearance_m() + TIGHTNESS_M;
    let to = Vector3::new(to.x, to.y, from.z + wrap_pi(to.z - from.z));
    if PoseCheck::new(model, world).between_is_clear(from, &to, CHECK_STEP_M, |_| clearance) {
        return Some(Vec::new());
    }
    let walls = job.workspace().walls();
    let route = Router::new(model, world, &walls, clearance + ROUTE_MARGIN_M)
        .route(from, &to)
        .or_else(|| Router::new(model, world, &walls, clearance).route(from, &to))?;
    Some(route[1..route.len() - 1].to_vec())
}

/// Task `i`'s candidate stops and their visit costs.
fn task_candidates(job: &Job, world: &CollisionWorld, maps: &ReachMaps, i: usize) -> Vec<Node> {
    let model = job.robot().as_ref();
    let task = &job.tasks()[i];
    let geometry = TaskGeometry::new(model, job.workspace(), task);
    let mut data = model.create_data();
    let theta0 = job.start_platform().z;
    let poses: Vec<Vector3<f64>> = O1_VALUES
        .iter()
        .filter_map(|&o1| {
            let base = geometry.arm_base(o1, 0.5);
            let (lo, hi) = geometry.heading_range(model, &base).ok()?;
            Some(platform_for(model, &base, 0.5 * (lo + hi), theta0))
        })
        .collect();
    let mut nodes: Vec<Node> = poses
        .iter()
        .filter_map(|pose| visit_at(job, world, model, i, pose, &mut data))
        .collect();
    if nodes.is_empty()
        && let Ok(stops) = map_stops(job, maps, world, &mut data, i, CANDIDATES_PER_TASK)
    {
        nodes = stops
            .iter()
            .filter_map(|pose| visit_at(job, world, model, i, pose, &mut data))
            .collect();
    }
    if nodes.is_empty() {
        // No stop serves the task: the planner reports why; the order still places it, by
        // where its thesis stop would be.
        let pose = poses.first().copied().unwrap_or_else(|| {
            let w = geometry.wrist_final;
            Vector3::new(w.x, w.y, task.heading_rad())
        });
        nodes.push(Node {
            task: Some(i),
            pose,
            visit: 0.0,
        });
    }
    nodes
}

/// Task `i` served from `pose`, when it can be: the task line feasible and the robot at rest
/// keeping the clearance there.
fn visit_at(
    job: &Job,
    world: &CollisionWorld,
    model: &RobotModel,
    i: usize,
    pose: &Vector3<f64>,
    data: &mut crate::robot::RobotData,
) -> Option<Node> {
    let margins = TaskMargins::of(job);
    forward_kinematics(model, data, pose, &model.q_rest);
    let rest = world.robot_clearance(model, data, margins.clearance_m + 0.1);
    if rest.distance_m < margins.clearance_m + TIGHTNESS_M {
        return None;
    }
    let task = &job.tasks()[i];
    let config = choose_task_configuration(
        model,
        data,
        pose,
        task,
        &margins,
        Some(world),
        &model.q_rest,
    )
    .ok()?;
    let a_max = job.planner().a_max_m_s2();
    let visit = match Measure::of(job) {
        Measure::Energy => arm_moves_energy_j(model, a_max, i, pose, &config.q_start, data)?,
        Measure::Time => {
            2.0 * arm_move_duration_s(model, &model.q_rest, &config.q_start, a_max)
                + 2.0 * task_line_duration_s(task.approach_distance_m(), a_max)
        }
    };
    Some(Node {
        task: Some(i),
        pose: *pose,
        visit,
    })
}
