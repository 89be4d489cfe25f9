//! Stage 1 (4.3): platform stops and the platform path between them, minimising the centre
//! plus wheel path length (4.17), with graded penalties in the order of 4.3.2 — arm base
//! position, platform configuration, path — decreasing in magnitude and given per task.

use super::anchors::MapAnchors;
use super::geometry::{TaskGeometry, platform_for};
use super::penalty::PenaltyScale;
use super::resolution::{PLATFORM_P5_MAX, VARIABLE_SAMPLES};
use crate::collision::CollisionWorld;
use crate::collision::{Clearance, Object};
use crate::job::Job;
use crate::kinematics::{forward_kinematics, forward_kinematics_base, place_frames_in_world};
use crate::optimize::{
    CombineRecipe, CombineTools, Evaluation, GenerationView, Problem, SegmentCombiner,
    SegmentScore, VariableSpec,
};
use crate::planning::TIGHTNESS_M;
use crate::planning::estimate::{arm_moves_energy_j, platform_path_energy_j};
use crate::planning::reach::stops::{
    TaskConfigurationError, TaskMargins, choose_task_configuration,
};
use crate::robot::{RobotData, RobotModel};
use crate::trajectory::QuarticPath;
use nalgebra::{Vector3, Vector6};
use quick_cache::sync::Cache;

/// Variables per task: o1 (θ_m), o2 (radius), o3 (θ_mrp), then p5 of x, y, θ of the path
/// leading to the stop (4.4), (4.7), (4.12).
pub const VARS_PER_TASK: usize = 6;

/// Gaps beyond the clearance up to which path distances are resolved for the interval rule
/// [m]: more than the sweep between two of the path's samples.
const PATH_SWEEP_CAP_M: f64 = 0.3;

/// Most (task, stop) outcomes kept by the arm-check cache of one stage-1 run.
const ARM_CACHE_CAPACITY: usize = 16_384;

/// A task index and the bit patterns of a stop `[x, y, θ]`.
type StopKey = (usize, [u64; 3]);

/// A task index and the bit patterns of the previous stop, the task's stop and its path
/// coefficients p5: everything a task's score depends on.
type TaskKey = (usize, [u64; 9]);

/// Most task scores kept per stage-1 problem.
const TASK_CACHE_CAPACITY: usize = 65_536;

/// The stage-1 problem for one job.
pub struct Stage1<'a> {
    job: &'a Job,
    world: &'a CollisionWorld,
    geometry: Vec<TaskGeometry>,
    /// Per task, the map stops its variables choose among where the thesis' parametrisation
    /// cannot express a stop that serves it ([`MapAnchors`]); `None`: (4.3)–(4.8).
    anchors: Vec<Option<MapAnchors>>,
    variables: Vec<VariableSpec>,
    path_samples: usize,
    penalties: PenaltyScale,
    sweep: crate::planning::SweepBounds,
    /// Minimise estimated energy instead of path length (`Stage1Cost::Energy`).
    energy_cost: bool,
    /// Forward kinematics of the rest pose in frame 0 (the arm on a moving platform).
    rest: RobotData,
    /// Per (task, stop): the arm-position penalty, or the estimated arm energy when feasible.
    /// It memoizes a pure function, so results do not depend on the thread schedule or on
    /// what the bounded cache has evicted. The cache is sharded: a lookup or an insert locks
    /// one shard only, and an insert costs about as much as a hash-map insert (stage 1 stores
    /// two or three task scores per evaluation).
    arm_cache: Cache<StopKey, Result<f64, (f64, Stage1Block)>>,
    /// Per task, previous stop, stop and path coefficients: the task's score. Children of a
    /// generation often keep some tasks of a parent unchanged; their scores are taken from
    /// here (a pure function again, as `arm_cache`).
    task_cache: Cache<TaskKey, (SegmentScore, Option<Stage1Block>)>,
}

/// The check that penalizes a task of a stage-1 candidate, with how far it is violated —
/// what a plant engineer has to change (the task, the room, the obstacles).
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum Stage1Block {
    /// No arm-base position on the candidate's circle lets joint 1 follow the task line.
    #[error("reach: no arm-base position from which joint 1 can follow the task line")]
    NoStop,
    /// The arm cannot perform the task from the stop: reach, joint limits, singularity
    /// margin or collision along the task line.
    #[error("{0}")]
    Arm(TaskConfigurationError),
    /// The arm's energy estimate at the stop could not be computed.
    #[error("the arm's moves at the stop cannot be followed (energy estimate failed)")]
    ArmEstimate,
    /// The platform or the resting arm at the stop comes closer to the world than the
    /// clearance: by how much [m] (its penetration plus the clearance) and to what.
    #[error(
        "at the stop the robot comes within the clearance of {} (short by {shortfall_m:.3} m)",
        describe(object)
    )]
    StopCollision {
        shortfall_m: f64,
        object: Option<Object>,
    },
    /// The platform path into the stop comes closer to the world than the clearance.
    #[error(
        "on the platform path into the stop the robot comes within the clearance of {} (short by {shortfall_m:.3} m on {percent:.0} % of the path)",
        describe(object)
    )]
    PathCollision {
        shortfall_m: f64,
        percent: f64,
        object: Option<Object>,
    },
    /// The platform path's energy estimate could not be computed.
    #[error("the platform path into the stop cannot be followed (energy estimate failed)")]
    PathEstimate,
}

fn describe(object: &Option<Object>) -> String {
    object.map_or_else(|| "the world".to_string(), |o| o.to_string())
}

/// Per-worker scratch.
pub struct Stage1Scratch {
    data: RobotData,
}

/// A decoded stage-1 candidate.
#[derive(Debug, Clone, PartialEq)]
pub struct Stage1Decoded {
    /// Platform stop per task `[x, y, θ]`; `None` where o1..o3 do not give a stop.
    pub stops: Vec<Option<Vector3<f64>>>,
    /// p5 of the path into each stop.
    pub path_p5: Vec<Vector3<f64>>,
}

impl<'a> Stage1<'a> {
    pub fn new(job: &'a Job, world: &'a CollisionWorld) -> Self {
        let model = job.robot().as_ref();
        let geometry: Vec<TaskGeometry> = job
            .tasks()
            .iter()
            .map(|t| TaskGeometry::new(model, job.workspace(), t))
            .collect();
        let unit = VariableSpec::new(0.0, 1.0, VARIABLE_SAMPLES);
        let p5 = VariableSpec::new(-PLATFORM_P5_MAX, PLATFORM_P5_MAX, VARIABLE_SAMPLES);
        let variables = geometry
            .iter()
            .flat_map(|_| [unit, unit, unit, p5, p5, p5])
            .collect();
        Stage1 {
            job,
            world,
            anchors: vec![None; geometry.len()],
            geometry,
            variables,
            path_samples: 41,
            penalties: PenaltyScale::new(job.tasks().len()),
            sweep: crate::planning::SweepBounds::new(model).with_arm_at(
                model,
                &mut model.create_data(),
                &model.q_rest,
            ),
            energy_cost: job.planner().stage1_cost() == crate::job::Stage1Cost::Energy,
            rest: {
                let mut rest = model.create_data();
                forward_kinematics_base(model, &mut rest, &model.q_rest);
                rest
            },
            arm_cache: Cache::new(ARM_CACHE_CAPACITY),
            task_cache: Cache::new(TASK_CACHE_CAPACITY),
        }
    }

    fn model(&self) -> &RobotModel {
        self.job.robot().as_ref()
    }

    /// Per task, the geometry its variables are decoded with.
    pub fn geometry(&self) -> &[TaskGeometry] {
        &self.geometry
    }

    /// Let task `i`'s variables choose among `anchors` instead of (4.3)–(4.8).
    pub fn anchor_task(&mut self, i: usize, anchors: MapAnchors) {
        self.anchors[i] = Some(anchors);
    }

    /// Per task, the map stops its variables choose among, where they do.
    pub fn anchors(&self) -> &[Option<MapAnchors>] {
        &self.anchors
    }

    /// Decode variable values into stops and path coefficients.
    pub fn decode(&self, x: &[f64]) -> Stage1Decoded {
        let model = self.model();
        let mut prev_theta = self.job.start_platform().z;
        let mut stops = Vec::with_capacity(self.geometry.len());
        let mut path_p5 = Vec::with_capacity(self.geometry.len());
        for (i, g) in self.geometry.iter().enumerate() {
            let o = &x[i * VARS_PER_TASK..(i + 1) * VARS_PER_TASK];
            let stop = match &self.anchors[i] {
                Some(a) => Some(a.decode(model, o, prev_theta)),
                None => {
                    let base = g.arm_base(o[0], o[1]);
                    g.heading_range(model, &base).ok().map(|(lo, hi)| {
                        platform_for(model, &base, lo + o[2] * (hi - lo), prev_theta)
                    })
                }
            };
            if let Some(s) = stop {
                prev_theta = s.z;
            }
            stops.push(stop);
            path_p5.push(Vector3::new(o[3], o[4], o[5]));
        }
        Stage1Decoded { stops, path_p5 }
    }

    /// `Ok(arm energy estimate [J])` when `task` can be performed from `stop`, else
    /// `Err(penalty)` of the arm-base position.
    fn arm_check(
        &self,
        task: usize,
        stop: &Vector3<f64>,
        data: &mut RobotData,
    ) -> Result<f64, (f64, Stage1Block)> {
        let key = (task, [stop.x.to_bits(), stop.y.to_bits(), stop.z.to_bits()]);
        if let Some(hit) = self.arm_cache.get(&key) {
            return hit;
        }
        let model = self.model();
        let result = choose_task_configuration(
            model,
            data,
            stop,
            &self.job.tasks()[task],
            &TaskMargins::of(self.job),
            Some(self.world),
            &model.q_rest,
        );
        let outcome = match result {
            Err(e) => Err((self.penalties.arm_position(&e), Stage1Block::Arm(e))),
            Ok(config) if self.energy_cost => self
                .arm_energy(task, stop, &config.q_start, data)
                .ok_or_else(|| {
                    (
                        self.penalties.arm_estimate_failed(),
                        Stage1Block::ArmEstimate,
                    )
                }),
            Ok(_) => Ok(0.0),
        };
        self.arm_cache.insert(key, outcome);
        outcome
    }

    /// Estimated energy of the arm's moves from rest to the task start `q_start` and back
    /// with the thesis' initial solution [J]; `None` when it cannot be computed.
    fn arm_energy(
        &self,
        task: usize,
        stop: &Vector3<f64>,
        q_start: &Vector6<f64>,
        data: &mut RobotData,
    ) -> Option<f64> {
        let a_max = self.job.planner().a_max_m_s2();
        arm_moves_energy_j(self.model(), a_max, task, stop, q_start, data)
    }

    /// Estimated energy of the platform path `path` with the thesis' initial time law [J];
    /// `None` when it cannot be computed.
    fn platform_energy(&self, path: &QuarticPath<3>, data: &mut RobotData) -> Option<f64> {
        let a_max = self.job.planner().a_max_m_s2();
        platform_path_energy_j(self.model(), a_max, path, data)
    }

    /// Distance of the platform with the arm at rest at `pose` from the world and from its
    /// own platform, capped just above what the clearance needs.
    fn platform_clearance(&self, pose: &Vector3<f64>, data: &mut RobotData) -> Clearance {
        let model = self.model();
        forward_kinematics(model, data, pose, &model.q_rest);
        self.world
            .robot_clearance(model, data, self.required_m() + PATH_SWEEP_CAP_M)
    }

    /// [`Self::platform_clearance`] from the world alone (a platform motion leaves the arm's
    /// distance from its own platform unchanged), at a sample of a platform path: the rest
    /// pose's frames moved with the platform.
    fn path_clearance(&self, pose: &Vector3<f64>, data: &mut RobotData) -> Clearance {
        let model = self.model();
        data.parent_from_child = self.rest.parent_from_child;
        data.base_from_frame = self.rest.base_from_frame;
        place_frames_in_world(model, data, pose);
        self.world
            .robot_world_clearance(model, data, self.required_m() + PATH_SWEEP_CAP_M)
    }

    /// The clearance a stop and the path samples must keep: `planner.clearance_m` plus the
    /// certificate's tightness, so that the motion between samples is certified too [m].
    fn required_m(&self) -> f64 {
        self.job.required_clearance_m() + TIGHTNESS_M
    }
}

/// Centre and wheel path length between two samples (4.13), (4.17).
pub fn path_length_step(model: &RobotModel, a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    let mut len = (b.xy() - a.xy()).norm();
    for w in &model.platform.wheels_in_platform {
        let wa = crate::math::rot_z(a.z) * w + Vector3::new(a.x, a.y, 0.0);
        let wb = crate::math::rot_z(b.z) * w + Vector3::new(b.x, b.y, 0.0);
        len += (wb - wa).xy().norm();
    }
    len
}

impl Problem for Stage1<'_> {
    type Scratch = Stage1Scratch;

    fn variables(&self) -> &[VariableSpec] {
        &self.variables
    }

    fn new_scratch(&self) -> Stage1Scratch {
        Stage1Scratch {
            data: self.model().create_data(),
        }
    }

    fn segments(&self) -> usize {
        self.geometry.len()
    }

    fn combiner(&self) -> Option<&dyn SegmentCombiner> {
        Some(self)
    }

    fn evaluate(&self, x: &[f64], scratch: &mut Stage1Scratch) -> Evaluation {
        let decoded = self.decode(x);
        let mut prev = self.job.start_platform();
        let mut scores = Vec::with_capacity(self.geometry.len());
        for (i, stop) in decoded.stops.iter().enumerate() {
            scores.push(
                self.score_task(i, stop.as_ref(), &prev, &decoded, &mut scratch.data)
                    .0,
            );
            if let Some(stop) = stop {
                prev = *stop;
            }
        }
        let penalty: f64 = scores.iter().map(|s| s.penalty).sum();
        let cost: f64 = scores.iter().map(|s| s.cost).sum();
        let eval = if penalty > 0.0 {
            Evaluation::penalized(penalty)
        } else {
            Evaluation::feasible(cost)
        };
        eval.with_segments(scores)
    }
}

impl Stage1<'_> {
    /// Score task `i` of a decoded candidate whose previous stop is `prev`; the block names
    /// the check that penalizes it (None when it is feasible).
    fn score_task(
        &self,
        i: usize,
        stop: Option<&Vector3<f64>>,
        prev: &Vector3<f64>,
        decoded: &Stage1Decoded,
        data: &mut RobotData,
    ) -> (SegmentScore, Option<Stage1Block>) {
        let Some(at) = stop else {
            return self.compute_task_score(i, stop, prev, decoded, data);
        };
        let p5 = &decoded.path_p5[i];
        let bits = [prev.x, prev.y, prev.z, at.x, at.y, at.z, p5.x, p5.y, p5.z].map(f64::to_bits);
        let key = (i, bits);
        if let Some(hit) = self.task_cache.get(&key) {
            return hit;
        }
        let score = self.compute_task_score(i, stop, prev, decoded, data);
        self.task_cache.insert(key, score);
        score
    }

    /// [`Self::score_task`] without the cache.
    fn compute_task_score(
        &self,
        i: usize,
        stop: Option<&Vector3<f64>>,
        prev: &Vector3<f64>,
        decoded: &Stage1Decoded,
        data: &mut RobotData,
    ) -> (SegmentScore, Option<Stage1Block>) {
        let model = self.model();
        let mut score = SegmentScore::default();
        let Some(stop) = stop else {
            // o1, o2 put the base where joint 1 cannot span the task line.
            score.penalty = self
                .penalties
                .arm_position(&TaskConfigurationError::JointLimits {
                    excess_rad: std::f64::consts::PI,
                });
            return (score, Some(Stage1Block::NoStop));
        };
        let arm = match self.arm_check(i, stop, data) {
            Ok(e) => e,
            Err((p, block)) => {
                score.penalty = p;
                return (score, Some(block));
            }
        };
        let required = self.required_m();
        let at_stop = self.platform_clearance(stop, data);
        let shortfall = at_stop.deficit_m(required);
        if shortfall > 0.0 {
            score.penalty = self.penalties.configuration(shortfall);
            let block = Stage1Block::StopCollision {
                shortfall_m: shortfall,
                object: at_stop.hit.map(|h| h.object),
            };
            return (score, Some(block));
        }
        let path = QuarticPath::new(*prev, *stop, decoded.path_p5[i]);
        let n = self.path_samples;
        let (mut worst, mut hits, mut len) = (0.0f64, 0usize, 0.0);
        let mut nearest = Clearance::beyond(f64::INFINITY);
        let mut last = *prev;
        let mut last_distance = self.path_clearance(prev, data).distance_m;
        for k in 1..n {
            let p = path.eval(k as f64 / (n - 1) as f64).0;
            len += path_length_step(model, &last, &p);
            // The arm rests on the moving platform: only its distance from the world changes.
            let c = self.path_clearance(&p, data);
            // At the sample, and between it and the previous one by the midpoint rule.
            let delta = (p - last).abs();
            let sweep =
                self.sweep
                    .displacement_m(&Vector6::zeros(), delta.x.hypot(delta.y), delta.z);
            let between = required - 0.5 * (last_distance + c.distance_m - sweep);
            let d = c.deficit_m(required).max(between);
            last_distance = c.distance_m;
            if d > 0.0 {
                worst = worst.max(d);
                hits += 1;
                nearest = nearest.min(c);
            }
            last = p;
        }
        if hits > 0 {
            let fraction = hits as f64 / (n - 1) as f64;
            score.penalty = self.penalties.path(worst, fraction);
            let block = Stage1Block::PathCollision {
                shortfall_m: worst,
                percent: 100.0 * fraction,
                object: nearest.hit.map(|h| h.object),
            };
            return (score, Some(block));
        }
        if self.energy_cost {
            match self.platform_energy(&path, data) {
                Some(e) => score.cost = e + arm,
                None => {
                    score.penalty = self.penalties.path_estimate_failed();
                    return (score, Some(Stage1Block::PathEstimate));
                }
            }
        } else {
            score.cost = len;
        }
        if i + 1 == self.geometry.len()
            && let Some(end) = self.job.end_platform()
        {
            score.cost += self.end_leg_cost(stop, &end, data);
        }
        (score, None)
    }

    /// The cost of the straight platform move from the last stop to the job's end pose (θ
    /// turned the short way), as the paths into the stops are costed; stage 2 shapes it and a
    /// move that does not keep the clearance is routed.
    fn end_leg_cost(&self, stop: &Vector3<f64>, end: &Vector3<f64>, data: &mut RobotData) -> f64 {
        let end = Vector3::new(end.x, end.y, stop.z + crate::math::wrap_pi(end.z - stop.z));
        let path = QuarticPath::new(*stop, end, Vector3::zeros());
        if self.energy_cost {
            return self.platform_energy(&path, data).unwrap_or(0.0);
        }
        let n = self.path_samples;
        let mut last = *stop;
        let mut len = 0.0;
        for k in 1..n {
            let p = path.eval(k as f64 / (n - 1) as f64).0;
            len += path_length_step(self.model(), &last, &p);
            last = p;
        }
        len
    }

    /// Per task of candidate `x`, the check that penalizes it (None where it is feasible).
    pub fn blocks(&self, x: &[f64]) -> Vec<Option<Stage1Block>> {
        let decoded = self.decode(x);
        let mut data = self.model().create_data();
        let mut prev = self.job.start_platform();
        let mut out = Vec::with_capacity(decoded.stops.len());
        for (i, stop) in decoded.stops.iter().enumerate() {
            out.push(
                self.score_task(i, stop.as_ref(), &prev, &decoded, &mut data)
                    .1,
            );
            if let Some(stop) = stop {
                prev = *stop;
            }
        }
        out
    }
}

impl SegmentCombiner for Stage1<'_> {
    /// Appendix B's problem-specific children: configurations (o1..o3) and paths (p5) of the
    /// best solution or of the best solution per segment, combined.
    fn combine(
        &self,
        recipe: CombineRecipe,
        generation: &GenerationView<'_>,
        tools: &mut CombineTools<'_>,
        child: &mut [u32],
    ) -> bool {
        let mid = |v: &VariableSpec| v.mid_index();
        let n = self.geometry.len();
        for i in 0..n {
            let (cfg, path) = (
                i * VARS_PER_TASK..i * VARS_PER_TASK + 3,
                i * VARS_PER_TASK + 3..(i + 1) * VARS_PER_TASK,
            );
            let seg_best = generation.best_for_segment(i);
            match recipe {
                CombineRecipe::StraightLinePaths => {
                    for v in path {
                        child[v] = mid(&self.variables[v]);
                    }
                }
                CombineRecipe::BestConfigsWithBestSegmentPaths { vary_paths } => {
                    let Some(m) = seg_best else { return false };
                    for v in path {
                        child[v] = m.indices[v];
                        if vary_paths {
                            tools.vary(child, v);
                        }
                    }
                }
                CombineRecipe::BestPerSegment { vary_paths } => {
                    let Some(m) = seg_best else { return false };
                    for v in cfg {
                        child[v] = m.indices[v];
                    }
                    for v in path {
                        child[v] = m.indices[v];
                        if vary_paths {
                            tools.vary(child, v);
                        }
                    }
                }
                CombineRecipe::BestConfigPerSegmentRandomPaths => {
                    let Some(m) = seg_best else { return false };
                    for v in cfg {
                        child[v] = m.indices[v];
                    }
                    for v in path {
                        tools.randomize(child, v);
                    }
                }
            }
        }
        true
    }
}
