//! The two-stage energy optimizer (4.3, 4.4): stage 1 places the platform stops and shapes
//! the platform path; stage 2 optimizes every segment's path coefficients and time law for
//! energy, segments in parallel. The result is re-checked by the same feasibility pass as
//! the benchmark and compared with the benchmark plan of the same job.

mod anchors;
mod budget;
mod geometry;
mod penalty;
mod report;
mod resolution;
mod reversal;
mod seed;
mod stage1;
mod stage2;

pub use anchors::MapAnchors;
pub use geometry::{TaskGeometry, platform_for};
pub use penalty::PenaltyScale;
pub use report::{
    ConvergenceHistory, OptimizationReport, SegmentHistory, SegmentOptimization, StageReport,
    Truncation, TruncationReason,
};
pub use stage1::{Stage1, Stage1Block, Stage1Decoded, VARS_PER_TASK};
pub use stage2::SegmentProblem;

pub use resolution::{ARM_PATH_SAMPLES, PLATFORM_P5_MAX, VARIABLE_SAMPLES};

use crate::collision::CollisionWorld;
use crate::job::{InitialSolution as InitialKind, Job, OnTimeBudget, PlannerKind};
use crate::optimize::{
    DEFAULT_N_STOP, Executor, ExecutorConfig, GeneticSolver, HistoryEntry, InitialSolution,
    OptimizationResult, SolverConfig, StreamKey, TerminationReason, WallClock, seed_stream,
    uniform_below,
};
use crate::planning::assemble::assemble_plan;
use crate::planning::control::{PlanControl, Progress};
use crate::planning::error::PlanError;
use crate::planning::plan::Plan;
use crate::planning::reach::maps::ReachMaps;
use crate::planning::reach::stops::arm_segments_at_stop;
use crate::planning::result::{PlanResult, energy_saving};
use crate::trajectory::{
    MIN_MOVE_DURATION_S, QuarticPath, Segment, SegmentKind, SegmentMotion, TimeLaw,
    platform_move_duration_s,
};
use budget::JobBudget;
use nalgebra::{Vector3, Vector6};
use rayon::prelude::*;
use std::time::{Duration, Instant};

/// Stops of the reachability map tried for a task whose stage-1 stop no route reaches.
const ROUTE_STOPS: usize = 16;

/// A collision-free route from `here` into `stop` for task `i`, or else into one of the
/// task's map stops ([`crate::planning::map_stops`]): the poses between straight moves, the
/// last the stop reached (up to whole turns of θ). Each route keeps a margin
/// beyond the clearance where the room allows it
/// ([`crate::planning::ROUTE_MARGIN_M`]), so that its legs keep the clearance
/// between stage 2's samples too.
fn route_into(
    job: &Job,
    world: &CollisionWorld,
    maps: &ReachMaps,
    data: &mut crate::robot::RobotData,
    i: usize,
    here: &Vector3<f64>,
    stop: &Vector3<f64>,
) -> Option<Vec<Vector3<f64>>> {
    let model = job.robot().as_ref();
    let walls = job.workspace().walls();
    let clearance = job.required_clearance_m() + crate::planning::TIGHTNESS_M;
    let mut wide = crate::planning::Router::new(
        model,
        world,
        &walls,
        clearance + crate::planning::ROUTE_MARGIN_M,
    );
    let mut tight = crate::planning::Router::new(model, world, &walls, clearance);
    let mut route = |to: &Vector3<f64>| wide.route(here, to).or_else(|| tight.route(here, to));
    route(stop).or_else(|| {
        let stops = crate::planning::map_stops(job, maps, world, data, i, ROUTE_STOPS).ok()?;
        stops.iter().find_map(|s| {
            // θ continued from here, as the stage-1 stop's.
            let s = Vector3::new(s.x, s.y, here.z + crate::math::wrap_pi(s.z - here.z));
            route(&s)
        })
    })
}

/// The result of [`plan_optimized`].
pub type OptimizedPlan = PlanResult;

/// Stage 2 stops a segment's feasible search once its energy has fallen by less than 0.2 %
/// over the last 50 iterations. Past that point an arm move's search creeps on by grid steps
/// of its path coefficients to the iteration cap: on the six thesis cases and the ten-task
/// job the rule cuts a third of the planning time for at most 0.09 % more energy
/// (`cargo bench --bench cases`, docs/performance.md).
pub const STAGE2_STALL: crate::optimize::StallRule = crate::optimize::StallRule {
    iterations: 50,
    relative_improvement: 0.002,
};

/// The stopping parameters of stage 1 and of each stage-2 segment: `planner.max_iterations`,
/// searching on up to [`FEASIBILITY_ITERATIONS`] while the best candidate is penalized. No
/// time enters them: the job's budget is checked on its own clock ([`JobBudget`]).
fn executor_config(job: &Job) -> ExecutorConfig {
    ExecutorConfig {
        n_max: u64::from(job.planner().max_iterations()),
        n_max_infeasible: Some(FEASIBILITY_ITERATIONS),
        n_stop: DEFAULT_N_STOP,
        time_budget: None,
        stall: None,
    }
}

/// Iterations a search spends at least while its best candidate is still penalized (the
/// default `planner.max_iterations`): a small cap bounds how far a feasible plan is
/// optimized, not the search for one.
pub const FEASIBILITY_ITERATIONS: u64 = 400;

/// Run `exec`, a search of `stage`, with `control`'s cancellation token and the job's
/// budget, reporting every iteration. A search the budget ends is recorded as a cut; with
/// `planner.on_time_budget = fail` that ends the plan.
fn run_executor<'a, P: crate::optimize::Problem>(
    exec: Executor<'a, P>,
    control: PlanControl<'_>,
    (budget, stage): (&'a JobBudget<'a>, u8),
    report: impl Fn(&HistoryEntry) + Sync + 'a,
) -> Result<OptimizationResult, PlanError> {
    let mut exec = exec
        .observer(move |e: &HistoryEntry| report(e))
        .budget(budget.clock(), budget.limit(stage));
    if let Some(c) = control.cancel {
        exec = exec.cancel_token(c.clone());
    }
    let result = exec.run().map_err(|e| PlanError::Task {
        task: 0,
        reason: format!("optimizer: {e}"),
    })?;
    if result.termination == TerminationReason::Cancelled {
        return Err(PlanError::Cancelled);
    }
    budget.note(stage, &result);
    fail_if_cut(budget)?;
    Ok(result)
}

/// `PlanError::TimeBudget` when the budget has cut a search and the job asks to fail then.
fn fail_if_cut(budget: &JobBudget<'_>) -> Result<(), PlanError> {
    match budget.truncation() {
        Some(t) if budget.on_cut() == OnTimeBudget::Fail => Err(PlanError::TimeBudget(t)),
        _ => Ok(()),
    }
}

/// A plan that ended before the optimizer's plan was assembled: why, and stage 1's result
/// if stage 1 had ended.
struct Unfinished {
    error: PlanError,
    stage1: Option<Box<OptimizationResult>>,
}

impl From<PlanError> for Unfinished {
    fn from(error: PlanError) -> Self {
        Unfinished {
            error,
            stage1: None,
        }
    }
}

/// Stage 1: the platform stops and paths, and per task whether its path into the stop is to
/// be routed around the world (see [`require_feasible_stage1`]).
fn run_stage1(
    job: &Job,
    world: &CollisionWorld,
    maps: &ReachMaps,
    control: PlanControl<'_>,
    budget: &JobBudget<'_>,
) -> Result<(Stage1Decoded, OptimizationResult, Vec<bool>), Unfinished> {
    let mut problem = Stage1::new(job, world);
    // The stops are the same for C(i,F) and C(i,R): only stage 2 starts at random (5.6).
    let seed = seed::stage1_seed(job, world, maps, &mut problem);
    let initial = seed.initial;
    let key = StreamKey::new(job.planner().seed(), 1, 0);
    // A stage-1 generation is a dozen short evaluations: a crew evaluates them.
    let exec = Executor::new(&problem, GeneticSolver::new(SolverConfig::stage1()))
        .config(executor_config(job))
        .initial(initial)
        .stream(key)
        .crew(true);
    let result = run_executor(exec, control, (budget, 1), |e| {
        control.report(&Progress::stop_optimization(e))
    })?;
    match require_feasible_stage1(&problem, &result, &seed.no_stop) {
        Ok(routed) => Ok((problem.decode(&result.best_x), result, routed)),
        Err(error) => Err(Unfinished {
            error,
            stage1: Some(Box::new(result)),
        }),
    }
}

/// The segments of a plan through `stops` with stage-1 path coefficients, before stage 2.
/// A task whose path into the stop is `routed` drives a collision-free route of straight
/// moves around the world instead ([`crate::planning::platform_route`], footprint and arm at
/// rest kept the clearance away), each move a platform segment of its own for stage 2.
fn initial_segments(
    job: &Job,
    world: &CollisionWorld,
    maps: &ReachMaps,
    decoded: &Stage1Decoded,
    routed: &[bool],
) -> Result<Vec<Segment>, PlanError> {
    let model = job.robot().as_ref();
    let mut data = model.create_data();
    let a_max = job.planner().a_max_m_s2();
    let mut segments = Vec::new();
    let mut here = job.start_platform();
    let clearance = job.required_clearance_m() + crate::planning::TIGHTNESS_M;
    let mut decoded_previous_theta = here.z;
    for (i, &route_it) in routed.iter().enumerate() {
        let mut stop = decoded.stops[i].ok_or_else(|| PlanError::Task {
            task: i,
            reason: "no arm-base position found from which joint 1 can follow the task line".into(),
        })?;
        // Stage 1 continued θ from its own previous stop; where a route ended that stop whole
        // turns away, this stop moves by the same turns, so that its path turns as decoded.
        let turns = ((here.z - decoded_previous_theta) / std::f64::consts::TAU).round();
        decoded_previous_theta = stop.z;
        stop.z += turns * std::f64::consts::TAU;
        let legs: Vec<(Vector3<f64>, Vector3<f64>, Vector3<f64>)> = if route_it {
            let route =
                route_into(job, world, maps, &mut data, i, &here, &stop).ok_or_else(|| {
                    PlanError::Blocked {
                        task: i,
                        check: crate::planning::BlockingCheck::Path,
                        amount: clearance,
                        reason: format!(
                            "no route for the platform into a stop of the task keeps \
                         planner.clearance_m = {:.3} m from the walls and obstacles",
                            job.required_clearance_m()
                        ),
                    }
                })?;
            // The route's last pose is the stop, up to whole turns of θ.
            stop = *route.last().unwrap_or(&stop);
            route
                .windows(2)
                .map(|w| (w[0], w[1], Vector3::zeros()))
                .collect()
        } else {
            vec![(here, stop, decoded.path_p5[i])]
        };
        segments.extend(
            legs.into_iter()
                .filter_map(|(from, to, p5)| platform_leg(model, i, from, to, p5, a_max)),
        );
        segments.extend(arm_segments_at_stop(job, world, &mut data, i, &stop)?);
        here = stop;
    }
    if let Some(end) = job.end_platform() {
        let last = routed.len() - 1;
        segments.extend(
            end_legs(job, world, &here, &end)?
                .into_iter()
                .filter_map(|(from, to)| {
                    platform_leg(model, last, from, to, Vector3::zeros(), a_max)
                }),
        );
    }
    Ok(segments)
}

/// The platform move of task `task` from `from` to `to` with free coefficients `p5`, the arm
/// at rest, at the rule's duration (4.29)–(4.31); `None` for a move too short to make.
fn platform_leg(
    model: &crate::robot::RobotModel,
    task: usize,
    from: Vector3<f64>,
    to: Vector3<f64>,
    p5: Vector3<f64>,
    a_max: f64,
) -> Option<Segment> {
    let tf = platform_move_duration_s(model, &from, &to, a_max);
    (tf > MIN_MOVE_DURATION_S).then(|| Segment {
        task,
        kind: SegmentKind::PlatformMove,
        motion: SegmentMotion::Platform {
            path: QuarticPath::new(from, to, p5),
            q: model.q_rest,
        },
        time_law: TimeLaw::for_limits(&model.limits, tf, 0.0),
    })
}

/// A straight platform move: from, to.
type Leg = (Vector3<f64>, Vector3<f64>);

/// The straight platform moves from the last stop `here` to the job's `end` pose (θ turned
/// the short way), the arm at rest: the straight move where stage 2's check finds it clear,
/// else a collision-free route of straight moves keeping the clearance.
fn end_legs(
    job: &Job,
    world: &CollisionWorld,
    here: &Vector3<f64>,
    end: &Vector3<f64>,
) -> Result<Vec<Leg>, PlanError> {
    let model = job.robot().as_ref();
    let end = Vector3::new(end.x, end.y, here.z + crate::math::wrap_pi(end.z - here.z));
    let straight = Segment {
        task: 0,
        kind: SegmentKind::PlatformMove,
        motion: SegmentMotion::Platform {
            path: QuarticPath::new(*here, end, Vector3::zeros()),
            q: model.q_rest,
        },
        time_law: TimeLaw::for_limits(
            &model.limits,
            platform_move_duration_s(model, here, &end, job.planner().a_max_m_s2()),
            0.0,
        ),
    };
    let problem = SegmentProblem::new(job, world, straight, model.q_rest);
    if problem
        .check(&straight, &mut model.create_data())
        .collision_depth_m
        <= 0.0
    {
        return Ok(vec![(*here, end)]);
    }
    let walls = job.workspace().walls();
    let clearance = job.required_clearance_m() + crate::planning::TIGHTNESS_M;
    let wide = crate::planning::Router::new(
        model,
        world,
        &walls,
        clearance + crate::planning::ROUTE_MARGIN_M,
    )
    .route(here, &end);
    let route = wide
        .or_else(|| crate::planning::Router::new(model, world, &walls, clearance).route(here, &end))
        .ok_or_else(|| PlanError::End {
            reason: format!(
                "no collision-free platform route from the last task's stop ({:.2}, {:.2}) to \
                 the end pose ({:.2}, {:.2}) keeps planner.clearance_m = {:.3} m from the \
                 walls and obstacles",
                here.x,
                here.y,
                end.x,
                end.y,
                job.required_clearance_m()
            ),
        })?;
    Ok(route.windows(2).map(|w| (w[0], w[1])).collect())
}

/// The tasks whose (unrouted) platform path into the stop, as stage 2 checks it, comes
/// within the clearance of the world.
fn unclear_paths(
    job: &Job,
    world: &CollisionWorld,
    templates: &[Segment],
    routed: &[bool],
) -> Vec<usize> {
    let model = job.robot().as_ref();
    let mut data = model.create_data();
    let mut tasks: Vec<usize> = templates
        .iter()
        .filter(|t| t.kind == SegmentKind::PlatformMove && !routed[t.task])
        .filter(|t| {
            let problem = SegmentProblem::new(job, world, **t, model.q_rest);
            problem.check(t, &mut data).collision_depth_m > 0.0
        })
        .map(|t| t.task)
        .collect();
    tasks.dedup();
    tasks
}

/// Stage 1 must end with a feasible solution; otherwise the error names the first task
/// (`tasks[i]`) whose stop or path is still penalized in the best candidate, the check that
/// blocks it and by how much.
///
/// A candidate penalized only for the paths into its stops (every stop itself serves its
/// task) is accepted: those paths are routed around the world instead; the flags say which.
fn require_feasible_stage1(
    problem: &Stage1<'_>,
    stage1: &OptimizationResult,
    no_stop: &[Option<crate::planning::NoStop>],
) -> Result<Vec<bool>, PlanError> {
    let n = no_stop.len();
    if stage1.is_feasible() {
        return Ok(vec![false; n]);
    }
    let blocks = problem.blocks(&stage1.best_x);
    if blocks.iter().all(|b| b.is_none_or(|b| !b.is_at_stop())) {
        return Ok(blocks.iter().map(Option::is_some).collect());
    }
    // A task the reachability map found no stop for: that is the reason.
    if let Some((task, e)) = no_stop
        .iter()
        .enumerate()
        .find_map(|(i, e)| e.map(|e| (i, e)))
    {
        return Err(e.plan_error(task));
    }
    // The first task blocked at its stop: paths alone would have been routed.
    let (task, block) = blocks
        .iter()
        .enumerate()
        .find_map(|(i, b)| b.filter(Stage1Block::is_at_stop).map(|b| (i, b)))
        .map_or((0, None), |(i, b)| (i, Some(b)));
    let reason = |why: String| {
        format!(
            "stage 1 found no feasible platform stop and path: {why} ({:?})",
            stage1.termination
        )
    };
    Err(match block {
        Some(b) => {
            let (check, amount) = b.blocking();
            PlanError::Blocked {
                task,
                check,
                amount,
                reason: reason(b.to_string()),
            }
        }
        None => PlanError::Task {
            task,
            reason: reason("the best candidate is penalized".into()),
        },
    })
}

/// The initial solution of segment `k`'s stage-2 run: the template's variables (the
/// stage-1 path for platform moves) for C(i,F); for C(i,R) the stage-1 path with a random
/// time law for platform moves, uniformly random variables otherwise (5.6).
fn segment_initial_solution(
    job: &Job,
    problem: &SegmentProblem<'_>,
    template: &Segment,
    k: usize,
) -> InitialSolution {
    let p5 = match &template.motion {
        SegmentMotion::Platform { path, .. } => path.p5().as_slice().to_vec(),
        _ => Vec::new(),
    };
    let given = problem.template_indices(&p5);
    match (job.planner().initial(), &template.motion) {
        (InitialKind::Fixed, _) => InitialSolution::Given(given),
        (InitialKind::Random, SegmentMotion::Platform { .. }) => {
            let mut idx = given;
            let mut rng = seed_stream(job.planner().seed(), 2, k as u32, 0, u32::MAX);
            let last = idx.len() - 1;
            idx[last] = uniform_below(&mut rng, u64::from(VARIABLE_SAMPLES)) as u32;
            InitialSolution::Given(idx)
        }
        (InitialKind::Random, _) => InitialSolution::Random,
    }
}

/// One segment's stage-2 outcome: the optimized segment, its report and its history.
type SegmentOutcome = (Segment, SegmentOptimization, SegmentHistory);

/// What stage 2 works from: the stage-1 result, the segment templates through its stops and
/// the arm configuration before each segment.
struct Stage2Input<'a> {
    world: &'a CollisionWorld,
    templates: &'a [Segment],
    hints: &'a [Vector6<f64>],
    budget: &'a JobBudget<'a>,
}

/// Samples per segment of stage 2's search for a segment of `kind`: every other one of the
/// plan's samples on the arm's moves and task lines. The energy rule is of fourth order in the
/// spacing and the joint limits are enclosed between the samples at any spacing, so the search
/// ranks those candidates as at full resolution at half the cost; its best is checked at full
/// resolution, and searched on from there at full resolution where that check fails. Platform
/// moves keep every sample: their paths pass the obstacles, where the clearance's interval
/// rule, which widens with the sweep between samples, would keep a coarser search farther
/// away than the plan needs (1.3 % more energy on thesis case 6's platform moves).
fn search_samples(kind: SegmentKind, samples: usize) -> usize {
    match kind {
        SegmentKind::PlatformMove => samples,
        _ => samples.div_ceil(2),
    }
}

/// Searches of a stage-2 segment after the first one that ended penalized.
pub const STAGE2_RESTARTS: u32 = 2;

/// The run `first` continued by `then`: `then`'s result, the iterations, evaluations and
/// history of both (`then`'s numbered on from `first`'s).
fn followed_by(mut first: OptimizationResult, then: OptimizationResult) -> OptimizationResult {
    let (iterations, evaluations) = (first.iterations, first.evaluations);
    let mut history = std::mem::take(&mut first.history);
    history.extend(then.history.iter().map(|e| HistoryEntry {
        iteration: e.iteration + iterations + 1,
        evaluations: e.evaluations + evaluations,
        ..*e
    }));
    OptimizationResult {
        iterations: iterations + 1 + then.iterations,
        evaluations: evaluations + then.evaluations,
        history,
        ..then
    }
}

/// Stage 2 for segment `k` of `input.templates`.
fn optimize_segment(
    job: &Job,
    input: &Stage2Input<'_>,
    k: usize,
    control: PlanControl<'_>,
) -> Result<SegmentOutcome, PlanError> {
    let template = &input.templates[k];
    let n = input.templates.len();
    let problem = SegmentProblem::new(job, input.world, *template, input.hints[k]);
    let initial = segment_initial_solution(job, &problem, template, k);
    let search = |problem: &SegmentProblem<'_>, initial: InitialSolution, key: StreamKey| {
        let exec = Executor::new(problem, GeneticSolver::new(SolverConfig::stage2()))
            .config(ExecutorConfig {
                stall: Some(STAGE2_STALL),
                ..executor_config(job)
            })
            .initial(initial)
            .stream(key);
        run_executor(exec, control, (input.budget, 2), |e| {
            control.report(&Progress::segment_optimization(e, k, n))
        })
    };
    // The search resolution does not grow with the plan's `samples_per_segment`, so that a
    // job sampled more densely is searched as it is at the default and comes out the same
    // wherever that plan passes the full-resolution check.
    let search_base = problem.samples().min(super::TIMING_SAMPLES);
    let coarse = SegmentProblem::new(job, input.world, *template, input.hints[k])
        .with_samples(search_samples(template.kind, search_base));
    // One attempt: the search at the coarse samples, on at full resolution where its best
    // fails there.
    let attempt = |key: StreamKey| -> Result<OptimizationResult, PlanError> {
        let mut result = search(&coarse, initial.clone(), key)?;
        if result.is_feasible() {
            let mut data = problem.model().create_data();
            let full = problem.check(&problem.decode(&result.best_x), &mut data);
            if full.penalty() > 0.0 {
                let refined = search(
                    &problem,
                    InitialSolution::Given(result.best.indices.clone()),
                    key,
                )?;
                result = followed_by(result, refined);
            }
        }
        Ok(result)
    };
    let mut result = attempt(StreamKey::new(job.planner().seed(), 2, k as u32))?;
    // A search that ends penalized starts again from the same initial solution on other
    // random streams (stage numbers 3, 4, …): deterministic, and only where it failed.
    for restart in 1..=STAGE2_RESTARTS {
        if result.is_feasible() || result.termination == TerminationReason::Cancelled {
            break;
        }
        if input.budget.exhausted(2) {
            // A restart left out for the budget: the segment's search was cut short.
            input.budget.record_cut(2);
            fail_if_cut(input.budget)?;
            break;
        }
        let key = StreamKey::new(job.planner().seed(), 2 + restart, k as u32);
        result = followed_by(result, attempt(key)?);
    }
    let best = problem.decode(&result.best_x);
    let first = result.history.iter().find(|e| !e.penalized);
    let mut data = problem.model().create_data();
    let optimized = problem.check(&best, &mut data);
    let report = SegmentOptimization {
        segment: k,
        task: template.task,
        kind: template.kind,
        termination: result.termination,
        iterations: result.iterations,
        evaluations: result.evaluations,
        variables: result.best_x.clone(),
        initial_energy_j: first.map(|e| e.best_cost),
        optimized_energy_j: optimized.energy_j,
        feasible: result.is_feasible(),
        reversal_of: None,
    };
    let history = SegmentHistory {
        segment: k,
        task: template.task,
        kind: template.kind,
        entries: result.history,
    };
    Ok((best, report, history))
}

/// Segment `k` as the time reversal of segment `j`'s outcome ([`reversal`]), if the reversed
/// candidate passes segment `k`'s own check.
fn reversed_outcome(
    job: &Job,
    input: &Stage2Input<'_>,
    k: usize,
    j: usize,
    (_, source, history): &SegmentOutcome,
) -> Option<SegmentOutcome> {
    let template = &input.templates[k];
    let problem = SegmentProblem::new(job, input.world, *template, input.hints[k]);
    let variables = reversal::reversed_variables(&source.variables);
    let segment = problem.decode(&variables);
    let mut data = problem.model().create_data();
    let check = problem.check(&segment, &mut data);
    if !source.feasible || check.penalty() > 0.0 {
        return None;
    }
    let report = SegmentOptimization {
        segment: k,
        task: template.task,
        kind: template.kind,
        termination: source.termination,
        iterations: 0,
        evaluations: 1,
        variables,
        initial_energy_j: source.initial_energy_j,
        optimized_energy_j: check.energy_j,
        feasible: true,
        reversal_of: Some(j),
    };
    let history = SegmentHistory {
        segment: k,
        task: template.task,
        kind: template.kind,
        entries: history.entries.clone(),
    };
    Some((segment, report, history))
}

/// Stage 2 for every segment, in parallel (moves claimed before task lines); the outcomes in segment order (the first error,
/// in segment order, if any). A return to rest that is the time reversal of its move to the
/// task ([`reversal`]) takes that move's optimum reversed instead of a search of its own.
fn run_stage2(
    job: &Job,
    input: &Stage2Input<'_>,
    control: PlanControl<'_>,
) -> Result<Vec<SegmentOutcome>, PlanError> {
    let n = input.templates.len();
    let sources: Vec<Option<usize>> = (0..n)
        .map(|k| reversal::reversal_source(input.templates, k))
        .collect();
    // A task line's search has one variable and ends within a few ms, a move's takes tens:
    // the workers claim the moves first, one at a time, and the lines fill the end, so that
    // no worker is left with a long search while the others have nothing to claim.
    let mut order: Vec<usize> = (0..n).filter(|&k| sources[k].is_none()).collect();
    order.sort_by_key(|&k| matches!(input.templates[k].motion, SegmentMotion::Line { .. }));
    let mut searched: Vec<(usize, Result<SegmentOutcome, PlanError>)> = order
        .into_iter()
        .par_bridge()
        .map(|k| (k, optimize_segment(job, input, k, control)))
        .collect();
    searched.sort_unstable_by_key(|&(k, _)| k);
    let mut outcomes: Vec<Option<SegmentOutcome>> = (0..n).map(|_| None).collect();
    for (k, outcome) in searched {
        outcomes[k] = Some(outcome?);
    }
    for (k, source) in sources.iter().enumerate() {
        let Some(j) = *source else { continue };
        let reversed = outcomes[j]
            .as_ref()
            .and_then(|o| reversed_outcome(job, input, k, j, o));
        outcomes[k] = Some(match reversed {
            Some(outcome) => outcome,
            None => optimize_segment(job, input, k, control)?,
        });
    }
    Ok(outcomes.into_iter().flatten().collect())
}

/// The benchmark plan of `job` when it is feasible, else why there is none.
fn feasible_benchmark(job: &Job, maps: &ReachMaps) -> Result<Plan, String> {
    match crate::planning::benchmark::plan_benchmark_with(job, maps) {
        Ok(plan) if plan.feasible => Ok(plan),
        Ok(plan) => Err(format!(
            "the benchmark plan is infeasible: {}",
            plan.feasibility.describe()
        )),
        Err(e) => Err(format!("the benchmark planner found no plan: {e}")),
    }
}

/// The optimizer's record of a plan of total energy `total_j` against `benchmark` (or why
/// there is no benchmark), and against the benchmark serving the plan's own order where that
/// is another (`in_order`).
fn optimization_report(
    job: &Job,
    stage1: &OptimizationResult,
    segments: Vec<SegmentOptimization>,
    benchmark: Result<&Plan, &str>,
    in_order: Option<&Plan>,
    total_j: f64,
) -> OptimizationReport {
    let benchmark_j = benchmark.ok().map(|b| b.energy.total_j());
    let in_order_j = in_order.map(|b| b.energy.total_j());
    OptimizationReport {
        initial: job.planner().initial(),
        stage1: StageReport {
            termination: stage1.termination,
            iterations: stage1.iterations,
            evaluations: stage1.evaluations,
            variables: stage1.best_x.clone(),
            cost: stage1.best_eval.cost,
        },
        segments,
        benchmark_energy_j: benchmark_j,
        saving: benchmark_j.map(|b| energy_saving(b, total_j)),
        benchmark_unavailable: benchmark.err().map(str::to_string),
        fallback: None,
        truncated: None,
        benchmark_in_order_energy_j: in_order_j,
        saving_in_order: in_order_j.map(|b| energy_saving(b, total_j)),
        wall_time_s: 0.0,
        stage1_wall_time_s: 0.0,
    }
}

/// Rounds in which segments the plan's checks refuse are given back for their templates.
const FALLBACK_ROUNDS: usize = 4;

/// Stages 1 and 2 and the assembled plan of their segments.
fn optimize(
    job: &Job,
    maps: &ReachMaps,
    control: PlanControl<'_>,
    budget: &JobBudget<'_>,
) -> Result<Optimized, Unfinished> {
    let started = Instant::now();
    let world = job.collision_world();
    let (decoded, stage1, routed) = run_stage1(job, &world, maps, control, budget)?;
    let stage1_s = started.elapsed().as_secs_f64();
    match optimize_segments(job, maps, control, budget, &world, &decoded, routed) {
        Ok((plan, segments, reports, histories)) => Ok(Optimized {
            plan,
            segments,
            stage1,
            stage1_s,
            reports,
            histories,
        }),
        Err(error) => Err(Unfinished {
            error,
            stage1: Some(Box::new(stage1)),
        }),
    }
}

/// What stage 2 makes of the plan: the plan, its segments, and per segment the report and
/// the history of its search.
type Stage2Plan = (
    Plan,
    Vec<Segment>,
    Vec<SegmentOptimization>,
    Vec<SegmentHistory>,
);

/// Stage 2 on the stops and paths `decoded` by stage 1, and the plan assembled from it.
fn optimize_segments(
    job: &Job,
    maps: &ReachMaps,
    control: PlanControl<'_>,
    budget: &JobBudget<'_>,
    world: &CollisionWorld,
    decoded: &Stage1Decoded,
    mut routed: Vec<bool>,
) -> Result<Stage2Plan, PlanError> {
    let mut templates = initial_segments(job, world, maps, decoded, &routed)?;
    super::stretch_all(job, &mut templates)?;
    // Stage 1 checks its paths at fewer samples with a midpoint rule between them; a path
    // that stage 2's check finds within the clearance is routed instead, so that stage 2
    // starts every platform move from a feasible one.
    // (A route changes where the next path starts: checked again until none is left.)
    loop {
        let unclear = unclear_paths(job, world, &templates, &routed);
        if unclear.is_empty() {
            break;
        }
        for task in unclear {
            routed[task] = true;
        }
        templates = initial_segments(job, world, maps, decoded, &routed)?;
        super::stretch_all(job, &mut templates)?;
    }
    let time_objective = job.planner().objective() == crate::job::Objective::Time;
    // The takt the durations are allocated within: the job's, or (allocated durations) the
    // cycle of the rule's durations on the stage-1 stops and paths, so that the plan is never
    // slower than the rule's and spends its time where it saves the most energy.
    let rule_cycle_s: f64 = templates.iter().map(|s| s.time_law.duration_s()).sum();
    let mut takt = job.planner().allocation_cycle_s(rule_cycle_s);
    // A takt time: durations allocated on the stage-1 shapes, stage 2 shapes within them.
    if !time_objective {
        match super::retime_within(job, templates.clone(), takt) {
            Ok(allocated) => templates = allocated,
            // The rule's own cycle shorter than the fastest the limits allow (rounding in
            // the time-optimal laws): the rule's durations are kept.
            Err(PlanError::CycleTime { .. }) if job.planner().cycle_time_s().is_none() => {
                takt = None;
            }
            Err(e) => return Err(e),
        }
    }
    let hints = super::q_hints(job, &templates)?;
    let input = Stage2Input {
        world,
        templates: &templates,
        hints: &hints,
        budget,
    };
    let outcomes = run_stage2(job, &input, control)?;
    let n = outcomes.len();
    let (mut segments, mut reports, mut histories) = (
        Vec::with_capacity(n),
        Vec::with_capacity(n),
        Vec::with_capacity(n),
    );
    for ((s, r, h), template) in outcomes.into_iter().zip(&templates) {
        // A time-optimal template (a takt below what its shape allows) stays as it is where
        // stage 2 found no admissible shape within its duration.
        let keep_template = template.time_law.is_profile() && !r.feasible;
        segments.push(if keep_template { *template } else { s });
        reports.push(r);
        histories.push(h);
    }
    if control.is_cancelled() {
        return Err(PlanError::Cancelled);
    }
    super::stretch_all(job, &mut segments)?;
    // The durations on the optimized shapes: the time-optimal law of every shape for the
    // fastest plan; for a takt time once more by marginal energy (never worse than stage 2's
    // own durations, the allocation's starting point, and back within the takt where
    // stretching to the limits lengthened a segment).
    let retimed = time_objective || takt.is_some();
    // Within the rule's own cycle a path stage 2 changed may not fit (its fastest law longer
    // than the rule's): the segments keep stage 2's durations then.
    let own_takt = job.planner().cycle_time_s().is_none();
    let timed = |segments: Vec<Segment>| match super::retime_within(job, segments.clone(), takt) {
        Err(PlanError::CycleTime { .. }) if own_takt && !time_objective => Ok(segments),
        other => other,
    };
    if retimed {
        segments = timed(segments)?;
    }
    let mut plan = assemble_plan(job, PlannerKind::Optimized, &segments, world)?;
    // Stage 2 checks its candidates at fewer samples than the plan: a shape it accepted that
    // the plan's checks refuse is given back for its template (same path class, same
    // duration), as often as that removes a failing segment.
    for _ in 0..FALLBACK_ROUNDS {
        if plan.feasible {
            break;
        }
        let mut changed = false;
        for v in &plan.feasibility.violations {
            if let Some(template) = templates.get(v.segment)
                && segments[v.segment].motion != template.motion
            {
                segments[v.segment].motion = template.motion;
                changed = true;
            }
        }
        if !changed {
            break;
        }
        super::stretch_all(job, &mut segments)?;
        if retimed {
            segments = timed(segments)?;
        }
        plan = assemble_plan(job, PlannerKind::Optimized, &segments, world)?;
    }
    Ok((plan, segments, reports, histories))
}

/// The optimizer's part of a plan: the optimized segments assembled into a plan, with what
/// the stages reported.
struct Optimized {
    plan: Plan,
    segments: Vec<Segment>,
    stage1: OptimizationResult,
    stage1_s: f64,
    reports: Vec<SegmentOptimization>,
    histories: Vec<SegmentHistory>,
}

/// The benchmark's waypoints retimed as the job asks (takt, fastest), as the plan of an
/// optimizer job, with their segments; `None` when that plan is not feasible.
fn benchmark_instead(job: &Job, maps: &ReachMaps) -> Option<(Plan, Vec<Segment>)> {
    let (plan, segments) = super::benchmark::retimed_benchmark(job, maps).ok()?;
    plan.feasible.then(|| {
        let plan = Plan {
            planner: PlannerKind::Optimized,
            ..plan
        };
        (plan, segments)
    })
}

/// Whether `a` is better than `b` by the job's objective: less energy, or for the fastest
/// plan a shorter cycle.
fn better_than(job: &Job, a: &Plan, b: &Plan) -> bool {
    match job.planner().objective() {
        crate::job::Objective::Time => a.duration_s < b.duration_s,
        crate::job::Objective::Energy => a.energy.total_j() < b.energy.total_j(),
    }
}

/// Plan `job` with the two-stage optimizer: stage 1 on half the time budget, stage 2 on
/// the rest of it, then the plan assembled and checked and compared with the benchmark plan.
/// The benchmark plan does not depend on the optimizer and is planned alongside it, by
/// whichever worker is free.
///
/// The budget is measured on `control.clock` (wall time from now without one). Where it
/// cuts a search short the plan records it (`optimization.truncated`) and is never worse
/// than the benchmark's feasible plan, retimed as the job asks, which it is then replaced
/// by; with `planner.on_time_budget = fail` the plan ends in [`PlanError::TimeBudget`].
/// The map slices the plan needs come from `control.reach` (maps of the plan's own without).
pub fn plan_optimized(job: &Job, control: PlanControl<'_>) -> Result<OptimizedPlan, PlanError> {
    plan_optimized_against(job, None, control)
}

/// [`plan_optimized`] of `job`, the tasks of `document` served in another order
/// ([`Job::in_order`]) when `document` is given: the saving is then measured against the
/// benchmark plan of `document` (its own order), and also reported against the benchmark
/// plan serving `job`'s order.
pub fn plan_optimized_against(
    job: &Job,
    document: Option<&Job>,
    control: PlanControl<'_>,
) -> Result<OptimizedPlan, PlanError> {
    control.with_reach(|control, maps| {
        let started = Instant::now();
        let allocated = optimize_against(job, document, maps, control)?;
        let own = allocated.plan.feasible
            && allocated
                .plan
                .optimization
                .as_ref()
                .is_none_or(|o| o.fallback.is_none());
        if own || !allocates_within_rule_cycle(job) || control.is_cancelled() {
            return Ok(allocated);
        }
        // Durations allocated within the rule's own cycle are an improvement on the rule,
        // never a reason to have no plan or the benchmark's: where the optimizer's plan with
        // them fails its checks, the rule's durations are planned instead, and kept when
        // their plan passes and draws less than the plan there is.
        let Some(rule_job) = with_rule_durations(job) else {
            return Ok(allocated);
        };
        let rule_document = document.and_then(with_rule_durations);
        match optimize_against(&rule_job, rule_document.as_ref(), maps, control) {
            Ok(mut rule)
                if rule.plan.feasible
                    && (!allocated.plan.feasible
                        || rule.plan.energy.total_j() < allocated.plan.energy.total_j()) =>
            {
                let why = match allocated
                    .plan
                    .optimization
                    .as_ref()
                    .and_then(|o| o.fallback.as_ref())
                {
                    Some(fallback) if allocated.plan.feasible => fallback.clone(),
                    _ => allocated.plan.feasibility.describe(),
                };
                if let Some(report) = rule.plan.optimization.as_mut() {
                    report.fallback = Some(format!(
                        "the optimizer's plan with durations allocated within the rule's cycle \
                         is not the job's ({why}); planned with the rule's durations"
                    ));
                    report.wall_time_s = started.elapsed().as_secs_f64();
                }
                Ok(rule)
            }
            _ => Ok(allocated),
        }
    })
}

/// Whether `job`'s durations are allocated within the cycle of the rule's (no takt time of
/// its own, energy objective, `planner.durations` allocated).
fn allocates_within_rule_cycle(job: &Job) -> bool {
    let options = job.planner();
    options.cycle_time_s().is_none()
        && options.objective() == crate::job::Objective::Energy
        && options.durations() == crate::job::Durations::Allocated
}

/// `job` with `planner.durations` rule.
fn with_rule_durations(job: &Job) -> Option<Job> {
    let options = job.planner().with_durations(crate::job::Durations::Rule);
    job.clone().with_planner(options).ok()
}

fn optimize_against(
    job: &Job,
    document: Option<&Job>,
    maps: &ReachMaps,
    control: PlanControl<'_>,
) -> Result<OptimizedPlan, PlanError> {
    let started = Instant::now();
    let wall = WallClock::start();
    let limit = Duration::from_secs_f64(job.planner().time_budget_s());
    let budget = JobBudget::new(
        control.clock.unwrap_or(&wall),
        limit,
        job.planner().on_time_budget(),
    );
    let ((benchmark, in_order), optimized) = rayon::join(
        || {
            let in_order = document.map(|_| feasible_benchmark(job, maps).ok());
            (feasible_benchmark(document.unwrap_or(job), maps), in_order)
        },
        || optimize(job, maps, control, &budget),
    );
    let truncated = budget.truncation();
    let (mut plan, mut segments, stage1, stage1_s, reports, histories, mut fallback) =
        match optimized {
            Ok(o) => (
                o.plan,
                o.segments,
                o.stage1,
                o.stage1_s,
                o.reports,
                o.histories,
                None,
            ),
            // A search cut before the optimizer had a plan: the benchmark's, if feasible.
            Err(Unfinished {
                error,
                stage1: Some(stage1),
            }) if truncated.is_some()
                && !matches!(error, PlanError::Cancelled | PlanError::TimeBudget(_)) =>
            {
                let Some((plan, segments)) = benchmark_instead(job, maps) else {
                    return Err(PlanError::TimeBudget(truncated.expect("checked above")));
                };
                let why = format!(
                    "the time budget cut the optimization short before it had a plan ({error})"
                );
                (
                    plan,
                    segments,
                    *stage1,
                    0.0,
                    Vec::new(),
                    Vec::new(),
                    Some(why),
                )
            }
            Err(Unfinished { error, .. }) => return Err(error),
        };
    // A plan called feasible is certified: where the optimizer's fails its checks and the
    // benchmark's waypoints, retimed as the job asks (takt, fastest), pass them, the job
    // gets those, with the reason in the report. A plan cut short by the budget gets them
    // too where they are better.
    if fallback.is_none()
        && (!plan.feasible || truncated.is_some())
        && let Some((retimed, retimed_segments)) = benchmark_instead(job, maps)
        && (!plan.feasible || better_than(job, &retimed, &plan))
    {
        fallback = Some(if plan.feasible {
            "the time budget cut the optimization short and the benchmark's plan is better"
                .to_string()
        } else {
            format!(
                "the optimized plan fails its checks: {}",
                plan.feasibility.describe()
            )
        });
        plan = retimed;
        segments = retimed_segments;
    }
    plan.pareto = super::pareto_for(job, &segments, &plan, benchmark.as_ref().ok())?;
    let total_j = plan.energy.total_j();
    let report = optimization_report(
        job,
        &stage1,
        reports,
        benchmark.as_ref().map_err(String::as_str),
        in_order.flatten().as_ref(),
        total_j,
    );
    plan.optimization = Some(OptimizationReport {
        fallback,
        truncated,
        wall_time_s: started.elapsed().as_secs_f64(),
        stage1_wall_time_s: stage1_s,
        ..report
    });
    Ok(PlanResult {
        plan,
        history: ConvergenceHistory {
            stage1: stage1.history,
            segments: histories,
        },
        benchmark: benchmark.ok(),
    })
}

/// Platform pose type used by stage decoding.
pub type PlatformPose = Vector3<f64>;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planning::benchmark::plan_benchmark;

    fn case1_with_obstacles(obstacles: serde_json::Value) -> Job {
        let path = format!("{}/examples/thesis-case1.json", env!("CARGO_MANIFEST_DIR"));
        let mut doc: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
        doc["obstacles"] = obstacles;
        Job::from_json_str(&doc.to_string(), &crate::job::JobLimits::default()).unwrap()
    }

    #[test]
    fn allocated_durations_never_draw_more_nor_take_longer_than_the_rule() {
        // The same stops (stage 1 on path length for both): the durations of the rule, and
        // the rule's cycle spent where it saves the most energy.
        let path = format!("{}/examples/thesis-case2.json", env!("CARGO_MANIFEST_DIR"));
        let mut doc: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
        doc["planner"]["max_iterations"] = 40.into();
        doc["planner"]["stage1_cost"] = "path_length".into();
        let plan_with = |durations: &str| {
            let mut d = doc.clone();
            d["planner"]["durations"] = durations.into();
            let job =
                Job::from_json_str(&d.to_string(), &crate::job::JobLimits::default()).unwrap();
            plan_optimized(&job, PlanControl::default()).unwrap().plan
        };
        let (rule, allocated) = (plan_with("rule"), plan_with("allocated"));
        assert!(rule.feasible && allocated.feasible);
        assert!(
            allocated.duration_s <= rule.duration_s * (1.0 + 1e-9),
            "{} s against {} s",
            allocated.duration_s,
            rule.duration_s
        );
        let (e_rule, e_allocated) = (rule.energy.total_j(), allocated.energy.total_j());
        assert!(
            e_allocated < 0.8 * e_rule,
            "{e_allocated} J against {e_rule} J"
        );
    }

    #[test]
    fn a_stop_behind_a_rack_is_reached_by_a_route_around_it() {
        // A rack from the wall 2.5 m into the room between the first two tasks: no quartic
        // path (its bend is at most 0.0625 · p5 = 1.25 m) gets the footprint around it.
        let path = format!("{}/examples/thesis-case2.json", env!("CARGO_MANIFEST_DIR"));
        let mut doc: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
        doc["obstacles"] = serde_json::json!([
            {"center_m": [-1.0, 3.75], "size_m": [0.3, 2.5, 1.0]}
        ]);
        doc["planner"]["max_iterations"] = 40.into();
        let job = Job::from_json_str(&doc.to_string(), &crate::job::JobLimits::default()).unwrap();
        let control = PlanControl {
            cancel: None,
            progress: None,
            clock: None,
            reach: None,
        };
        let result = plan_optimized(&job, control).unwrap();
        let plan = &result.plan;
        assert!(plan.feasible, "{}", plan.feasibility.describe());
        let moves_into_task_1 = plan
            .segments
            .iter()
            .filter(|s| s.task == 1 && s.kind == SegmentKind::PlatformMove)
            .count();
        assert!(moves_into_task_1 > 1, "{moves_into_task_1} platform moves");
        assert!(plan.feasibility.min_clearance_m.unwrap() >= 0.02);
    }

    /// A clock past any budget: every search is cut after its first iteration.
    struct Spent;
    impl crate::optimize::WorkClock for Spent {
        fn elapsed(&self) -> Duration {
            Duration::from_secs(4000)
        }
        fn kind(&self) -> crate::optimize::ClockKind {
            crate::optimize::ClockKind::Cpu
        }
    }

    fn case1_optimized(on_time_budget: &str) -> Job {
        let path = format!("{}/examples/thesis-case1.json", env!("CARGO_MANIFEST_DIR"));
        let mut doc: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
        doc["planner"]["kind"] = "optimized".into();
        doc["planner"]["on_time_budget"] = on_time_budget.into();
        Job::from_json_str(&doc.to_string(), &crate::job::JobLimits::default()).unwrap()
    }

    #[test]
    fn a_plan_cut_short_by_its_budget_says_so_and_is_no_worse_than_the_benchmark() {
        let job = case1_optimized("truncate");
        let control = PlanControl {
            clock: Some(&Spent),
            ..PlanControl::default()
        };
        let result = plan_optimized(&job, control).unwrap();
        let report = result.plan.optimization.as_ref().unwrap();
        let cut = report.truncated.as_ref().expect("marked as cut");
        assert_eq!((cut.stage, cut.reason), (1, TruncationReason::TimeBudget));
        assert_eq!(cut.clock, crate::optimize::ClockKind::Cpu);
        assert_eq!(report.stage1.termination, TerminationReason::TimeBudget);
        assert!(result.plan.feasible);
        let benchmark = result.benchmark.as_ref().unwrap().energy.total_j();
        assert!(result.plan.energy.total_j() <= benchmark);
    }

    #[test]
    fn a_job_that_asks_to_fail_when_cut_fails_with_the_budget() {
        let job = case1_optimized("fail");
        let control = PlanControl {
            clock: Some(&Spent),
            ..PlanControl::default()
        };
        match plan_optimized(&job, control) {
            Err(PlanError::TimeBudget(t)) => assert_eq!((t.stage, t.searches), (1, 1)),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn without_a_benchmark_plan_the_reason_names_the_task() {
        let free = case1_with_obstacles(serde_json::json!([]));
        assert!(feasible_benchmark(&free, &ReachMaps::default()).is_ok());
        // A box filling the room in front of the second task's wall.
        let job = case1_with_obstacles(serde_json::json!([
            {"center_m": [0.4, 4.2], "size_m": [1.6, 1.4, 0.2]}
        ]));
        let why = feasible_benchmark(&job, &ReachMaps::default()).unwrap_err();
        assert!(why.contains("tasks[1]"), "{why}");
        assert!(why.contains("no feasible benchmark stop"), "{why}");
    }

    #[test]
    fn the_report_without_a_benchmark_has_no_saving_but_the_reason() {
        let job = case1_with_obstacles(serde_json::json!([]));
        let stage1 = OptimizationResult {
            best: crate::optimize::Candidate { indices: vec![] },
            best_x: vec![],
            best_eval: crate::optimize::Evaluation::feasible(1.0),
            termination: TerminationReason::IterationCap,
            iterations: 1,
            evaluations: 1,
            history: vec![],
        };
        let report = optimization_report(&job, &stage1, vec![], Err("no plan"), None, 100.0);
        assert_eq!(report.saving, None);
        assert_eq!(report.benchmark_energy_j, None);
        assert_eq!(report.benchmark_unavailable.as_deref(), Some("no plan"));
        let json = serde_json::to_value(&report).unwrap();
        assert_eq!(json["saving"], serde_json::Value::Null);
        assert_eq!(json["benchmark_unavailable"], "no plan");
        let benchmark = plan_benchmark(&job).unwrap();
        let report = optimization_report(&job, &stage1, vec![], Ok(&benchmark), None, 100.0);
        assert!(report.saving.is_some());
        let json = serde_json::to_value(&report).unwrap();
        assert!(json.get("benchmark_unavailable").is_none());
        let back: OptimizationReport = serde_json::from_value(json).unwrap();
        assert_eq!(back, report);
    }
}
