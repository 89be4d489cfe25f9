//! Stage 2 (4.4): each segment's path coefficients and time law, stops fixed, minimising the
//! segment's energy from the Newton–Euler model, with the joint-limit penalty (4.40) and
//! graded collision and tipping penalties.
//!
//! Variables: platform move `[p5_x, p5_y, p5_θ, c, b3]`, arm moves `[p5_1..p5_6, c, b3]`,
//! task lines `[b3]` — the thesis' 4, 7 and 1 variables plus the speed-shaping coefficient c
//! of the path (see [`QuarticPath::with_shape`]); b3 is given as a fraction of 1/tf².

use crate::collision::CollisionWorld;
use crate::job::Job;
use crate::optimize::{Evaluation, Problem, VariableSpec};
use crate::robot::{N_JOINTS, RobotData, RobotModel};
use crate::trajectory::{LINE_TABLE_INTERVALS, LineTable, QuarticPath, Segment, SegmentMotion};
use nalgebra::{Vector3, Vector6};

use super::resolution::{ARM_PATH_SAMPLES, PLATFORM_P5_MAX, VARIABLE_SAMPLES};
use crate::planning::check::segment::{SegmentCheck, check_segment, check_segment_with};
/// Range of the speed-shaping coefficient c of [`QuarticPath::with_shape`] (an extension
/// beyond the thesis' variables, its 6.2: higher-order polynomials); c = 0 is the thesis'
/// quartic and the middle of the range, so the fixed initial solution is the thesis' one.
const SHAPE_MAX: f64 = 3.0;

/// The stage-2 problem of one segment: the template's path end points and duration fixed.
pub struct SegmentProblem<'a> {
    job: &'a Job,
    world: &'a CollisionWorld,
    template: Segment,
    q_hint: Vector6<f64>,
    variables: Vec<VariableSpec>,
    samples: usize,
    /// A task line's joint path, tabulated once for the evaluations (only the time law
    /// varies); `None` for other segments and for a line that cannot be followed, whose
    /// evaluations then walk it exactly and fail as it does.
    line_table: Option<LineTable>,
}

impl<'a> SegmentProblem<'a> {
    /// `template` gives the kind, end points and duration; `q_hint` the arm configuration
    /// just before the segment.
    pub fn new(
        job: &'a Job,
        world: &'a CollisionWorld,
        template: Segment,
        q_hint: Vector6<f64>,
    ) -> Self {
        let model = job.robot().as_ref();
        let b3 = VariableSpec::new(-1.0, 1.0, VARIABLE_SAMPLES);
        // Without speed shaping the c variable has a single sample at 0 (the thesis' path).
        let shape = if job.planner().speed_shaping() {
            VariableSpec::new(-SHAPE_MAX, SHAPE_MAX, VARIABLE_SAMPLES)
        } else {
            VariableSpec::new(0.0, 0.0, 1)
        };
        let variables = match &template.motion {
            SegmentMotion::Platform { .. } => {
                let p5 = VariableSpec::new(-PLATFORM_P5_MAX, PLATFORM_P5_MAX, VARIABLE_SAMPLES);
                vec![p5, p5, p5, shape, b3]
            }
            SegmentMotion::Arm { .. } => {
                let mut v: Vec<VariableSpec> = (0..N_JOINTS)
                    .map(|i| {
                        let range = (model.q_upper[i] - model.q_lower[i]) / 0.0625;
                        VariableSpec::new(-range, range, ARM_PATH_SAMPLES)
                    })
                    .collect();
                v.push(shape);
                v.push(b3);
                v
            }
            SegmentMotion::Line { .. } => vec![b3],
        };
        let line_table = match &template.motion {
            SegmentMotion::Line { line, outward } => LineTable::new(
                model,
                &mut model.create_data(),
                line,
                *outward,
                &q_hint,
                LINE_TABLE_INTERVALS,
            )
            .ok(),
            _ => None,
        };
        SegmentProblem {
            job,
            world,
            template,
            q_hint,
            variables,
            samples: job.planner().samples_per_segment(),
            line_table,
        }
    }

    /// The same problem evaluated over `samples` samples per segment (at least 4, the energy
    /// rule's stencil).
    pub fn with_samples(mut self, samples: usize) -> Self {
        self.samples = samples.max(4);
        self
    }

    /// Samples per segment of the evaluation.
    pub fn samples(&self) -> usize {
        self.samples
    }

    /// The segment for variable values `x`.
    pub fn decode(&self, x: &[f64]) -> Segment {
        let mut seg = self.template;
        let b3 = *x.last().expect("at least the time-law variable");
        seg.time_law = seg.time_law.with_fraction(b3);
        match &mut seg.motion {
            SegmentMotion::Platform { path, .. } => {
                let (q0, qf) = (path.eval(0.0).0, path.eval(1.0).0);
                *path = QuarticPath::with_shape(q0, qf, Vector3::new(x[0], x[1], x[2]), x[3]);
            }
            SegmentMotion::Arm { path, .. } => {
                let (q0, qf) = (path.eval(0.0).0, path.eval(1.0).0);
                *path = QuarticPath::with_shape(q0, qf, Vector6::from_fn(|i, _| x[i]), x[6]);
            }
            SegmentMotion::Line { .. } => {}
        }
        seg
    }

    /// Grid indices reproducing the template (its p5 and b3 = 0) as closely as the grid allows.
    pub fn template_indices(&self, p5: &[f64]) -> Vec<u32> {
        self.variables
            .iter()
            .enumerate()
            .map(|(i, v)| {
                let value = p5.get(i).copied().unwrap_or(0.0);
                let span = v.upper - v.lower;
                let t = if span > 0.0 {
                    ((value - v.lower) / span).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                (t * f64::from(v.max_index())).round() as u32
            })
            .collect()
    }

    pub fn job(&self) -> &Job {
        self.job
    }

    pub fn model(&self) -> &RobotModel {
        self.job.robot().as_ref()
    }

    /// Check a decoded segment exactly (a task line by inverse kinematics at every sample).
    pub fn check(&self, segment: &Segment, data: &mut RobotData) -> SegmentCheck {
        check_segment(
            self.job,
            self.world,
            data,
            segment,
            self.samples,
            &self.q_hint,
        )
    }

    /// Check a decoded segment as the search does: [`Self::check`], a task line's joints
    /// from its tabulated joint path ([`LineTable`]).
    pub fn evaluate_segment(&self, segment: &Segment, data: &mut RobotData) -> SegmentCheck {
        check_segment_with(
            self.job,
            self.world,
            data,
            segment,
            self.samples,
            &self.q_hint,
            self.line_table.as_ref(),
        )
    }
}

impl Problem for SegmentProblem<'_> {
    type Scratch = RobotData;

    fn variables(&self) -> &[VariableSpec] {
        &self.variables
    }

    fn new_scratch(&self) -> RobotData {
        self.model().create_data()
    }

    fn evaluate(&self, x: &[f64], data: &mut RobotData) -> Evaluation {
        let seg = self.decode(x);
        let check = self.evaluate_segment(&seg, data);
        let penalty = check.penalty();
        if penalty > 0.0 {
            Evaluation::penalized(penalty)
        } else {
            Evaluation::feasible(check.energy_j)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::job::JobLimits;
    use crate::kinematics::forward_kinematics;
    use crate::trajectory::SegmentKind;
    use crate::trajectory::TimeLaw;
    use std::f64::consts::FRAC_PI_2;

    fn case1(clearance_m: f64) -> Job {
        let path = format!("{}/examples/thesis-case1.json", env!("CARGO_MANIFEST_DIR"));
        let mut doc: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
        doc["planner"]["clearance_m"] = clearance_m.into();
        Job::from_json_str(&doc.to_string(), &JobLimits::default()).unwrap()
    }

    fn platform_move(model: &RobotModel, from: Vector3<f64>, to: Vector3<f64>) -> Segment {
        Segment {
            task: 0,
            kind: SegmentKind::PlatformMove,
            motion: SegmentMotion::Platform {
                path: QuarticPath::new(from, to, Vector3::zeros()),
                q: model.q_rest,
            },
            time_law: TimeLaw::linear(4.0),
        }
    }

    /// The robot's smallest distance from the world over `n` + 1 path coordinates.
    fn dense_min(job: &Job, segment: &Segment, n: usize) -> f64 {
        let model = job.robot().as_ref();
        let world = job.collision_world();
        let mut data = model.create_data();
        let SegmentMotion::Platform { path, q } = &segment.motion else {
            unreachable!()
        };
        (0..=n)
            .map(|k| {
                forward_kinematics(model, &mut data, &path.eval(k as f64 / n as f64).0, q);
                world.robot_world_clearance(model, &data, 1.0).distance_m
            })
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn a_platform_move_along_a_wall_just_beyond_the_clearance_is_not_penalized() {
        // 3 m along the x = 3 wall, 1 cm beyond what stage 2 requires: the midpoint rule
        // alone (a sweep of 3–6 cm between samples) would call it short.
        let job = case1(0.02);
        let model = job.robot().as_ref();
        let world = job.collision_world();
        let required = job.required_clearance_m() + crate::planning::TIGHTNESS_M;
        let probe = platform_move(
            model,
            Vector3::new(2.5, 1.0, FRAC_PI_2),
            Vector3::new(2.5, 4.0, FRAC_PI_2),
        );
        // Near the wall (the arm at rest stands 0.275 m above the floor).
        let shift = dense_min(&job, &probe, 10) - (required + 0.01);
        let segment = platform_move(
            model,
            Vector3::new(2.5 + shift, 1.0, FRAC_PI_2),
            Vector3::new(2.5 + shift, 4.0, FRAC_PI_2),
        );
        let truth = dense_min(&job, &segment, 3000);
        assert!((truth - required - 0.01).abs() < 1e-6, "{truth}");
        let mut data = model.create_data();
        let check = check_segment(&job, &world, &mut data, &segment, 101, &model.q_rest);
        assert_eq!(check.collision_depth_m, 0.0, "{check:?}");
        assert_eq!(check.penalty(), 0.0, "{check:?}");
    }

    #[test]
    fn a_platform_turn_clear_at_its_samples_but_not_between_them_is_penalized() {
        // A quarter turn in place near the x = 3 wall: the footprint's corner reaches
        // furthest towards the wall between the samples at 0°, 45° and 90°.
        let probe_job = case1(0.0);
        let model = probe_job.robot().as_ref();
        let turn = platform_move(
            model,
            Vector3::new(3.0 - 0.58, 2.0, 0.0),
            Vector3::new(3.0 - 0.58, 2.0, FRAC_PI_2),
        );
        let truth = dense_min(&probe_job, &turn, 20_000);
        let at_samples = dense_min(&probe_job, &turn, 2);
        assert!(at_samples > truth + 0.003, "{at_samples} vs {truth}");
        // Required 2 mm beyond the true closest approach: the samples keep it.
        let job = case1(truth + 0.002 - crate::planning::TIGHTNESS_M);
        let world = job.collision_world();
        let mut data = model.create_data();
        let check = check_segment(&job, &world, &mut data, &turn, 3, &model.q_rest);
        assert!(check.collision_depth_m > 0.0, "{check:?}");
    }

    #[test]
    fn a_tabulated_task_line_gives_the_joints_and_the_energy_of_the_exact_walk() {
        // Case 1's task lines under the thesis' time law and under both extremes of b3.
        let job = case1(0.02);
        let world = job.collision_world();
        let model = job.robot().as_ref();
        let mut data = model.create_data();
        let segments = crate::planning::benchmark_segments(
            &job,
            &crate::planning::BenchmarkRules::default(),
            &world,
            &crate::planning::ReachMaps::default(),
        )
        .unwrap();
        let hints = crate::planning::q_hints(&job, &segments).unwrap();
        let mut lines = 0;
        for (segment, hint) in segments.iter().zip(&hints) {
            let SegmentMotion::Line { line, outward } = &segment.motion else {
                continue;
            };
            lines += 1;
            let table =
                LineTable::new(model, &mut data, line, *outward, hint, LINE_TABLE_INTERVALS)
                    .unwrap();
            // Joints at fractions between the knots, against inverse kinematics.
            let mut q_prev = *hint;
            for k in 0..=997 {
                let step = if *outward { 997 - k } else { k };
                let sigma = step as f64 / 997.0;
                let exact = line
                    .joint_state(model, &mut data, sigma, 0.7, -1.3, &q_prev)
                    .unwrap();
                let tabulated = table.joint_state(sigma, 0.7, -1.3);
                assert!((exact.q - tabulated.q).abs().max() < 1e-9, "σ {sigma}");
                let rel = |a: Vector6<f64>, b: Vector6<f64>| (a - b).norm() / a.norm().max(1e-3);
                assert!(rel(exact.qd, tabulated.qd) < 1e-7, "σ {sigma}");
                assert!(rel(exact.qdd, tabulated.qdd) < 1e-6, "σ {sigma}");
                q_prev = exact.q;
            }
            for b3 in [-1.0, 0.0, 1.0] {
                let mut timed = *segment;
                timed.time_law = TimeLaw::new(timed.time_law.duration_s(), b3);
                let exact = check_segment(&job, &world, &mut data, &timed, 101, hint);
                let fast =
                    check_segment_with(&job, &world, &mut data, &timed, 101, hint, Some(&table));
                assert!(
                    (exact.energy_j - fast.energy_j).abs() < 1e-7 * exact.energy_j,
                    "b3 {b3}: {} vs {} J",
                    exact.energy_j,
                    fast.energy_j
                );
                assert_eq!(exact.penalty(), fast.penalty(), "b3 {b3}");
            }
        }
        assert_eq!(lines, 2 * job.tasks().len());
    }
}
