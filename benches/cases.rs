//! The optimizer on the six thesis cases and a ten-task job along one wall, with 1 and 2
//! worker threads — wall time, evaluations per second per stage, final energy, speed-up, and
//! the cost of one stage-2 evaluation per sample against forward kinematics plus
//! Newton–Euler: `cargo bench --bench cases -- [OPTIONS]` (`-- --help` lists them). Each job
//! runs `--repeat` times per thread count and the fastest run counts; run it on a quiet
//! machine all the same; cargo builds it with the bench profile (release settings) and runs it in
//! the package root, where `examples/` holds the jobs.

#[path = "../tests/support/shared_maps.rs"]
mod shared_maps;
use clap::Parser;
use mmplan::cli::plan::{InitialChoice, Overrides, parse_job_with};
use mmplan::dynamics::Coords;
use mmplan::dynamics::rnea;
use mmplan::job::{Job, PlannerKind};
use mmplan::kinematics::forward_kinematics;
use mmplan::planning::optimized::SegmentProblem;
use mmplan::planning::{BenchmarkRules, PlanResult, ReachMaps, benchmark_segments, q_hints};
use mmplan::robot::{RobotData, RobotModel};
use mmplan::trajectory::{Segment, segment_state};
use nalgebra::{Vector3, Vector6};
use std::fmt::Write as _;
use std::hint::black_box;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

/// Options of the benchmark.
#[derive(Debug, Clone, Parser)]
#[command(
    name = "cases",
    about = "Benchmark the optimizer on the six thesis cases and a ten-task job with 1 and 2 threads"
)]
struct BenchArgs {
    /// Folder holding thesis-case1.json … thesis-case6.json and ten-tasks-one-wall.json.
    #[arg(long, default_value = "examples")]
    cases: PathBuf,
    /// Thread counts to compare.
    #[arg(long, value_delimiter = ',', default_value = "1,2")]
    threads: Vec<usize>,
    /// Jobs to run: thesis case numbers 1–6 and `ten` (the ten-task job), each with the
    /// optimized planner.
    #[arg(long, value_delimiter = ',', default_value = "1,2,3,4,5,6,ten")]
    case: Vec<String>,
    /// Runs of each job and thread count, alternating between the thread counts; the table
    /// shows the fastest run of each (the least disturbed by the rest of the machine).
    #[arg(long, default_value_t = 3)]
    repeat: usize,
    /// Instead of the table: run `--rounds` rounds of only the stage-2 evaluation (`eval`)
    /// or only FK + Newton–Euler (`model`) of each job's benchmark segments, `--kind` of them,
    /// and print the count of samples — for instruction counts under
    /// `valgrind --tool=callgrind` (the difference to `--rounds 0`, per sample and round).
    #[arg(long, value_parser = ["eval", "model"])]
    only: Option<String>,
    /// Rounds of `--only`.
    #[arg(long, default_value_t = 5)]
    rounds: usize,
    /// Segment kind for `--only` (`platform_move`, `arm_to_task`, `task_in`, `task_out`,
    /// `arm_to_rest`); all kinds without it.
    #[arg(long)]
    kind: Option<String>,
    /// Passed by `cargo bench`; ignored.
    #[arg(long, hide = true)]
    bench: bool,
}

/// The job file of a case name.
fn job_file(args: &BenchArgs, case: &str) -> Result<PathBuf, String> {
    match case {
        "ten" => Ok(args.cases.join("ten-tasks-one-wall.json")),
        "1" | "2" | "3" | "4" | "5" | "6" => Ok(args.cases.join(format!("thesis-case{case}.json"))),
        other => Err(format!("--case: `{other}` is not one of 1–6 or ten")),
    }
}

/// Seconds per call of `f` and of `g`, each the best of fifteen rounds of `reps` calls, the
/// rounds of the two alternating so that both see the same state of the machine.
fn seconds_per_call_of_both(reps: usize, mut f: impl FnMut(), mut g: impl FnMut()) -> (f64, f64) {
    let round = |h: &mut dyn FnMut()| {
        let t0 = Instant::now();
        for _ in 0..reps {
            h();
        }
        t0.elapsed().as_secs_f64() / reps as f64
    };
    let (mut best_f, mut best_g) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..15 {
        best_f = best_f.min(round(&mut f));
        best_g = best_g.min(round(&mut g));
    }
    (best_f, best_g)
}

/// The job's benchmark segments of `kind` (all without one), the arm configuration before
/// each and the generalized states at their samples.
#[allow(clippy::type_complexity)]
fn benchmark_samples(
    job: &Job,
    world: &mmplan::collision::CollisionWorld,
    kind: Option<&str>,
) -> Result<
    (
        Vec<Segment>,
        Vec<Vector6<f64>>,
        Vec<(Coords, Coords, Coords)>,
    ),
    String,
> {
    let model = job.robot().as_ref();
    let all: Vec<Segment> = benchmark_segments(
        job,
        &BenchmarkRules::default(),
        world,
        &ReachMaps::default(),
    )
    .map_err(|e| e.to_string())?;
    let all_hints = q_hints(job, &all).map_err(|e| e.to_string())?;
    let (mut segments, mut hints) = (Vec::new(), Vec::new());
    for (seg, hint) in all.iter().zip(&all_hints) {
        let name = serde_json::to_value(seg.kind).map_err(|e| e.to_string())?;
        if kind.is_none_or(|k| name.as_str() == Some(k)) {
            segments.push(*seg);
            hints.push(*hint);
        }
    }
    let n = job.planner().samples_per_segment();
    let mut data = model.create_data();
    let mut states = Vec::new();
    for (seg, hint) in segments.iter().zip(&hints) {
        let tf = seg.time_law.duration_s();
        let mut q_prev: Vector6<f64> = *hint;
        for k in 0..n {
            let t = tf * k as f64 / (n - 1) as f64;
            let state =
                segment_state(model, &mut data, seg, t, &q_prev).map_err(|e| e.to_string())?;
            q_prev = state.0.fixed_rows::<6>(3).into_owned();
            states.push(state);
        }
    }
    Ok((segments, hints, states))
}

/// One round of stage-2 evaluations of `segments`.
fn evaluate_all(segments: &[Segment], problems: &[SegmentProblem<'_>], data: &mut RobotData) {
    for (seg, problem) in segments.iter().zip(problems) {
        black_box(problem.evaluate_segment(seg, data));
    }
}

/// One round of FK + Newton–Euler at `states`.
fn model_all(model: &RobotModel, states: &[(Coords, Coords, Coords)], data: &mut RobotData) {
    for (q, qd, qdd) in states {
        let platform = Vector3::new(q[0], q[1], q[2]);
        let arm = q.fixed_rows::<6>(3).into_owned();
        forward_kinematics(model, data, &platform, &arm);
        black_box(rnea(model, data, q, qd, qdd)[0]);
    }
}

/// `--only`: rounds of one of the two parts of the per-sample comparison.
fn only(args: &BenchArgs, what: &str) -> Result<String, String> {
    let mut s = String::new();
    for case in &args.case {
        let job = load(args, case)?;
        let model = job.robot().as_ref();
        let world = job.collision_world();
        let (segments, hints, states) = benchmark_samples(&job, &world, args.kind.as_deref())?;
        let problems: Vec<SegmentProblem<'_>> = segments
            .iter()
            .zip(&hints)
            .map(|(seg, hint)| SegmentProblem::new(&job, &world, *seg, *hint))
            .collect();
        let mut data = model.create_data();
        for _ in 0..args.rounds {
            if what == "eval" {
                evaluate_all(&segments, &problems, &mut data);
            } else {
                model_all(model, &states, &mut data);
            }
        }
        let _ = writeln!(
            s,
            "{case}: {} samples, {} rounds of {what}",
            states.len(),
            args.rounds
        );
    }
    Ok(s)
}

/// The job of a case name, with the optimized planner from the fixed initial solution.
fn load(args: &BenchArgs, case: &str) -> Result<Job, String> {
    let path = job_file(args, case)?;
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let overrides = Overrides {
        planner: Some(PlannerKind::Optimized),
        seed: None,
        initial: Some(InitialChoice::Fixed),
    };
    parse_job_with(&text, &overrides)
}

/// Per sample: a stage-2 evaluation of the job's benchmark segments (every check, as the
/// optimizer runs it: [`SegmentProblem::evaluate_segment`], a task line from the joint path
/// its problem tabulated once) and forward kinematics plus Newton–Euler at the same samples
/// [µs].
fn per_sample_cost(job: &Job) -> Result<(f64, f64), String> {
    let model = job.robot().as_ref();
    let world = job.collision_world();
    let (segments, hints, states) = benchmark_samples(job, &world, None)?;
    let problems: Vec<SegmentProblem<'_>> = segments
        .iter()
        .zip(&hints)
        .map(|(seg, hint)| SegmentProblem::new(job, &world, *seg, *hint))
        .collect();
    let (mut data, mut data_eval) = (model.create_data(), model.create_data());
    let (eval, model_cost) = seconds_per_call_of_both(
        20,
        || evaluate_all(&segments, &problems, &mut data_eval),
        || model_all(model, &states, &mut data),
    );
    let samples = states.len() as f64;
    Ok((1e6 * eval / samples, 1e6 * model_cost / samples))
}

/// Run the benchmark and render its table.
fn bench(args: &BenchArgs) -> Result<String, String> {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "| job | threads | wall [s] | stage 1 evals/s | stage 2 evals/s | energy [J] | saving | feasible |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|");
    let mut walls: Vec<(String, usize, f64)> = Vec::new();
    let mut costs = Vec::new();
    for case in &args.case {
        let job = load(args, case)?;
        costs.push((case.clone(), per_sample_cost(&job)?));
        let pools = args
            .threads
            .iter()
            .map(|&threads| {
                rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .map_err(|e| e.to_string())
            })
            .collect::<Result<Vec<_>, _>>()?;
        // The fastest of `repeat` runs per thread count, the thread counts taking turns.
        let mut fastest: Vec<Option<(f64, PlanResult)>> =
            args.threads.iter().map(|_| None).collect();
        for _ in 0..args.repeat.max(1) {
            for (pool, best) in pools.iter().zip(&mut fastest) {
                let t0 = Instant::now();
                let out = pool
                    .install(|| mmplan::planning::plan(&job, shared_maps::control()))
                    .map_err(|e| format!("case {case}: {e}"))?;
                let wall = t0.elapsed().as_secs_f64();
                if let Some((first_wall, first)) = best.as_ref() {
                    if out.plan.energy.total_j().to_bits() != first.plan.energy.total_j().to_bits()
                    {
                        return Err(format!("case {case}: a rerun planned another energy"));
                    }
                    if wall >= *first_wall {
                        continue;
                    }
                }
                *best = Some((wall, out));
            }
        }
        // The same plan on any thread count, bit for bit.
        let energies: Vec<u64> = fastest
            .iter()
            .flatten()
            .map(|(_, out)| out.plan.energy.total_j().to_bits())
            .collect();
        if energies.windows(2).any(|w| w[0] != w[1]) {
            return Err(format!(
                "case {case}: the thread counts planned other energies"
            ));
        }
        for (&threads, best) in args.threads.iter().zip(fastest) {
            let Some((wall, out)) = best else { continue };
            let r = out
                .plan
                .optimization
                .as_ref()
                .ok_or("no optimization report")?;
            let s1 = r.stage1.evaluations as f64 / r.stage1_wall_time_s.max(1e-9);
            let s2 =
                r.stage2_evaluations() as f64 / (r.wall_time_s - r.stage1_wall_time_s).max(1e-9);
            let _ = writeln!(
                s,
                "| {case} | {threads} | {wall:.2} | {s1:.0} | {s2:.0} | {:.2} | {} | {} |",
                out.plan.energy.total_j(),
                r.saving
                    .map_or("—".into(), |x| format!("{:.1} %", 100.0 * x)),
                out.plan.feasible,
            );
            walls.push((case.clone(), threads, wall));
        }
    }
    let _ = writeln!(s);
    for case in &args.case {
        let w = |n: usize| walls.iter().find(|x| &x.0 == case && x.1 == n).map(|x| x.2);
        if let (Some(a), Some(b)) = (w(1), w(2)) {
            let _ = writeln!(s, "{case}: speed-up 1 → 2 threads {:.2}×", a / b);
        }
    }
    let _ = writeln!(s);
    let _ = writeln!(
        s,
        "| job | stage-2 evaluation per sample [µs] | FK + Newton–Euler per sample [µs] | ratio |"
    );
    let _ = writeln!(s, "|---|---|---|---|");
    for (case, (eval, model)) in &costs {
        let _ = writeln!(
            s,
            "| {case} | {eval:.3} | {model:.3} | {:.2} |",
            eval / model
        );
    }
    Ok(s)
}

fn main() -> ExitCode {
    let args = BenchArgs::parse();
    let run = match args.only.as_deref() {
        Some(what) => only(&args, what),
        None => bench(&args),
    };
    match run {
        Ok(table) => {
            print!("{table}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("cases benchmark: {e}");
            ExitCode::from(2)
        }
    }
}
