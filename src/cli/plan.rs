//! `mmplan plan JOB.json`: plan a job file and print a summary table (or `--json`), writing
//! the full plan with `-o` (its samples every 1/R s with `--rate-hz R`).

use crate::job::{InitialSolution, Job, JobLimits, PlannerKind};
use crate::planning::optimized::ConvergenceHistory;
use crate::planning::{
    JobPool, Plan, PlanControl, PlanError, PlanResult, SampleRate, plan_at_rate,
};
use std::fmt::Write as _;
use std::path::PathBuf;

/// Arguments of `mmplan plan`.
#[derive(Debug, Clone, clap::Args)]
pub struct PlanArgs {
    /// The job document (JSON), as an MES would POST it.
    pub job: PathBuf,
    /// Override the job's planner.
    #[arg(long, value_enum)]
    pub planner: Option<PlannerChoice>,
    /// Override the job's seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Override the optimizer's initial solution: fixed (mid-range, C(i,F)) or random (C(i,R)).
    #[arg(long, value_enum)]
    pub initial: Option<InitialChoice>,
    /// Print the summary as one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Write the full plan (stops, segments, samples, feasibility) as JSON to this file.
    #[arg(short = 'o', long = "output")]
    pub output: Option<PathBuf>,
    /// With -o: the plan's samples every 1/R s from its start to its end (the last one at the
    /// end), evaluated from the continuous motion; R from 1 to 1000 Hz.
    #[arg(long = "rate-hz", value_name = "R")]
    pub rate_hz: Option<String>,
    /// Write the optimizer's convergence histories (per stage and segment) as JSON here.
    #[arg(long)]
    pub history: Option<PathBuf>,
}

/// Initial solution on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum InitialChoice {
    Fixed,
    Random,
}

/// Planner selection on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum PlannerChoice {
    Benchmark,
    Optimized,
}

impl From<PlannerChoice> for PlannerKind {
    fn from(c: PlannerChoice) -> Self {
        match c {
            PlannerChoice::Benchmark => PlannerKind::Benchmark,
            PlannerChoice::Optimized => PlannerKind::Optimized,
        }
    }
}

impl From<InitialChoice> for InitialSolution {
    fn from(c: InitialChoice) -> Self {
        match c {
            InitialChoice::Fixed => InitialSolution::Fixed,
            InitialChoice::Random => InitialSolution::Random,
        }
    }
}

/// Parse and validate a job document, then override its planner kind and seed.
pub fn parse_job_with_overrides(
    text: &str,
    planner: Option<PlannerKind>,
    seed: Option<u64>,
) -> Result<Job, String> {
    parse_job_with(
        text,
        &Overrides {
            planner,
            seed,
            initial: None,
        },
    )
}

/// Command-line overrides of a job's planner options.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Overrides {
    pub planner: Option<PlannerKind>,
    pub seed: Option<u64>,
    pub initial: Option<InitialChoice>,
}

impl Overrides {
    /// The job with these overrides applied to its planner options.
    pub fn apply(&self, job: Job) -> Result<Job, String> {
        let mut options = *job.planner();
        if let Some(kind) = self.planner {
            options = options.with_kind(kind);
        }
        if let Some(seed) = self.seed {
            options = options.with_seed(seed);
        }
        if let Some(initial) = self.initial {
            options = options.with_initial(initial.into());
        }
        job.with_planner(options).map_err(|e| e.to_string())
    }
}

/// Parse and validate a job document with `overrides` applied to its planner options.
pub fn parse_job_with(text: &str, overrides: &Overrides) -> Result<Job, String> {
    let job = Job::from_json_str(text, &JobLimits::default()).map_err(|e| e.to_string())?;
    overrides.apply(job)
}

/// Load and validate a job file, applying command-line overrides.
pub fn load_job(args: &PlanArgs) -> Result<Job, String> {
    let text =
        std::fs::read_to_string(&args.job).map_err(|e| format!("{}: {e}", args.job.display()))?;
    let overrides = Overrides {
        planner: args.planner.map(Into::into),
        seed: args.seed,
        initial: args.initial,
    };
    parse_job_with(&text, &overrides).map_err(|e| format!("{}: {e}", args.job.display()))
}

/// Plan a job with the planner it names.
pub fn plan_job(job: &Job) -> Result<Plan, String> {
    plan_job_with_history(job).map(|(plan, _)| plan)
}

/// Plan `job` as `mmplan plan` does: on a pool of its own of `RAYON_NUM_THREADS` or one
/// thread per core, its time budget measured on the pool's CPU time. `Err` is the error of
/// the planner, or (outer) why no pool could be started.
pub fn plan_on_own_pool(job: &Job) -> Result<Result<PlanResult, PlanError>, String> {
    let pool = JobPool::new(0, "mmplan-plan", || {}).map_err(|e| format!("thread pool: {e}"))?;
    Ok(pool.plan(job, PlanControl::default()))
}

/// Plan a job; the optimizer also returns its convergence histories.
pub fn plan_job_with_history(job: &Job) -> Result<(Plan, Option<ConvergenceHistory>), String> {
    let result = plan_on_own_pool(job)?.map_err(|e| e.to_string())?;
    Ok(match job.planner().kind() {
        PlannerKind::Benchmark => (result.plan, None),
        PlannerKind::Optimized => (result.plan, Some(result.history)),
    })
}

/// The human-readable summary table.
pub fn summary_table(plan: &Plan) -> String {
    let mut s = String::new();
    let e = plan.energy;
    let _ = writeln!(s, "planner        {:?}", plan.planner);
    let _ = writeln!(
        s,
        "feasible       {}",
        if plan.feasible {
            "yes".to_string()
        } else {
            format!("NO: {}", plan.feasibility.describe())
        }
    );
    let _ = writeln!(s, "energy total   {:9.2} J", e.total_j());
    let _ = writeln!(s, "  arm          {:9.2} J", e.arm_j);
    let _ = writeln!(s, "  platform     {:9.2} J", e.platform_j);
    let _ = writeln!(
        s,
        "wheel path     {:9.2} m   (centre path {:.2} m)",
        plan.wheel_path_m, plan.centre_path_m
    );
    let _ = writeln!(s, "duration       {:9.2} s", plan.duration_s);
    if plan.order.iter().enumerate().any(|(k, &i)| k != i) {
        let tasks: Vec<String> = plan.order.iter().map(|i| (i + 1).to_string()).collect();
        let _ = writeln!(s, "order          {}", tasks.join(" → "));
    }
    if let Some(o) = plan.optimization.as_ref() {
        if let Some((b, saving)) = o.benchmark_energy_j.zip(o.saving) {
            let _ = writeln!(
                s,
                "benchmark      {b:9.2} J   (saving {:.1} %)",
                100.0 * saving
            );
        } else if let Some(why) = &o.benchmark_unavailable {
            let _ = writeln!(s, "benchmark      none, no saving: {why}");
        }
        if let Some(t) = &o.truncated {
            let _ = writeln!(s, "TRUNCATED      {}", t.describe());
        }
        if let Some(why) = &o.fallback {
            let _ = writeln!(s, "fallback       {why}");
        }
        if let Some((b, saving)) = o.benchmark_in_order_energy_j.zip(o.saving_in_order) {
            let _ = writeln!(
                s,
                "  in order     {b:9.2} J   (saving {:.1} % at the plan's order)",
                100.0 * saving
            );
        }
    }
    let _ = writeln!(
        s,
        "\n task  segment          duration [s]   arm [J]  platform [J]   total [J]  bound [J]"
    );
    for seg in &plan.segments {
        let kind = serde_json::to_value(seg.kind)
            .ok()
            .and_then(|v| v.as_str().map(String::from))
            .unwrap_or_default();
        let _ = writeln!(
            s,
            " {:>4}  {:<16} {:>12.3} {:>9.2} {:>13.2} {:>11.2} {:>10.2}",
            seg.task + 1,
            kind,
            seg.duration_s,
            seg.energy.arm_j,
            seg.energy.platform_j,
            seg.energy.total_j(),
            seg.lower_bound_j
        );
    }
    s
}

/// Why `mmplan plan` failed, and the exit code it reports: 2 for a document that cannot be
/// read or is invalid or an option value breaking its rule, 3 when no feasible plan exists (the planner gave up, or its plan fails
/// the feasibility pass), 1 for anything else (an internal error, an output file that
/// cannot be written).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanCommandError {
    #[error("invalid job document: {0}")]
    InvalidDocument(String),
    #[error("no feasible plan: {0}")]
    NoFeasiblePlan(String),
    /// An option's value breaks its rule.
    #[error("{0}")]
    InvalidOption(String),
    #[error("{0}")]
    Internal(String),
}

impl PlanCommandError {
    /// The process exit code of `mmplan plan` for this failure.
    pub fn exit_code(&self) -> u8 {
        match self {
            PlanCommandError::InvalidDocument(_) | PlanCommandError::InvalidOption(_) => 2,
            PlanCommandError::NoFeasiblePlan(_) => 3,
            PlanCommandError::Internal(_) => 1,
        }
    }
}

/// The exit codes of `mmplan plan`, for its `--help`.
pub const EXIT_CODES_HELP: &str = "Exit codes:\n  \
    0  a feasible plan was found\n  \
    1  internal error (e.g. an output file cannot be written)\n  \
    2  the job document cannot be read or is invalid, or --rate-hz is not from 1 to 1000\n  \
    3  no feasible plan: the planner found none, or its plan fails the feasibility check \
    (the message names tasks[i] / segments[k], the check and by how much, or the fastest \
    cycle time when planner.cycle_time_s is shorter; the summary and \
    -o output are still written for an infeasible plan)";

/// The `--rate-hz` of `args`: a number from 1 to 1000, and only with `-o`.
pub fn rate_of(args: &PlanArgs) -> Result<Option<SampleRate>, PlanCommandError> {
    let Some(raw) = &args.rate_hz else {
        return Ok(None);
    };
    let bad = || {
        PlanCommandError::InvalidOption(format!(
            "--rate-hz: must be a number from 1 to 1000 Hz, got `{raw}`"
        ))
    };
    let hz: f64 = raw.trim().parse().map_err(|_| bad())?;
    let rate = SampleRate::new(hz).map_err(|_| bad())?;
    if args.output.is_none() {
        return Err(PlanCommandError::InvalidOption(
            "--rate-hz: sets the samples of the -o file; give -o FILE too".into(),
        ));
    }
    Ok(Some(rate))
}

/// Run `mmplan plan`.
pub fn run(args: &PlanArgs) -> Result<(), PlanCommandError> {
    let rate = rate_of(args)?;
    let job = load_job(args).map_err(PlanCommandError::InvalidDocument)?;
    let result = match plan_on_own_pool(&job).map_err(PlanCommandError::Internal)? {
        Ok(result) => result,
        Err(
            e @ (PlanError::Task { .. }
            | PlanError::Blocked { .. }
            | PlanError::Segment { .. }
            | PlanError::CycleTime { .. }
            | PlanError::TimeBudget(_)
            | PlanError::End { .. }),
        ) => {
            return Err(PlanCommandError::NoFeasiblePlan(e.to_string()));
        }
        Err(e) => return Err(PlanCommandError::Internal(e.to_string())),
    };
    let history = match job.planner().kind() {
        PlannerKind::Benchmark => None,
        PlannerKind::Optimized => Some(result.history),
    };
    let plan = result.plan;
    let internal = PlanCommandError::Internal;
    if let Some(path) = &args.history {
        // `null` for the benchmark planner, which keeps no history.
        let text = serde_json::to_string(&history).map_err(|e| internal(e.to_string()))?;
        std::fs::write(path, text).map_err(|e| internal(format!("{}: {e}", path.display())))?;
    }
    if let Some(path) = &args.output {
        let text = match rate {
            None => serde_json::to_string(&plan),
            Some(rate) => {
                let at_rate = plan_at_rate(job.robot(), &plan, rate)
                    .map_err(|e| internal(format!("--rate-hz: {e}")))?;
                serde_json::to_string(&at_rate)
            }
        }
        .map_err(|e| internal(e.to_string()))?;
        std::fs::write(path, text).map_err(|e| internal(format!("{}: {e}", path.display())))?;
    }
    if args.json {
        println!(
            "{}",
            serde_json::to_string(&plan.summary()).map_err(|e| internal(e.to_string()))?
        );
    } else {
        print!("{}", summary_table(&plan));
    }
    if plan.feasible {
        Ok(())
    } else {
        Err(PlanCommandError::NoFeasiblePlan(
            plan.feasibility.describe(),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optimize::TerminationReason;
    use crate::planning::optimized::{OptimizationReport, StageReport};

    #[test]
    fn the_summary_says_why_there_is_no_saving() {
        let path = format!("{}/examples/thesis-case1.json", env!("CARGO_MANIFEST_DIR"));
        let job = parse_job_with(
            &std::fs::read_to_string(path).unwrap(),
            &Overrides::default(),
        )
        .unwrap();
        let mut plan = plan_job(&job).unwrap();
        plan.optimization = Some(OptimizationReport {
            initial: InitialSolution::Fixed,
            stage1: StageReport {
                termination: TerminationReason::IterationCap,
                iterations: 0,
                evaluations: 0,
                variables: vec![],
                cost: 0.0,
            },
            segments: vec![],
            benchmark_energy_j: None,
            saving: None,
            benchmark_unavailable: Some("tasks[1]: no feasible benchmark stop".into()),
            fallback: None,
            truncated: None,
            benchmark_in_order_energy_j: None,
            saving_in_order: None,
            wall_time_s: 0.0,
            stage1_wall_time_s: 0.0,
        });
        let table = summary_table(&plan);
        assert!(
            table.contains("benchmark      none, no saving: tasks[1]: no feasible benchmark stop"),
            "{table}"
        );
        let summary = serde_json::to_value(plan.summary()).unwrap();
        assert_eq!(
            summary["benchmark_unavailable"],
            "tasks[1]: no feasible benchmark stop"
        );
    }
}
