//! `mmplan reproduce`: the thesis' Chapter 5 on the six shipped cases — Table 5.4 (energy per
//! case), Table 5.6 (initial and optimized against the benchmark) and Table 5.7 (fixed vs
//! random initial solutions) — with our numbers beside the thesis'.

use super::plan::{InitialChoice, Overrides, parse_job_with};
use crate::job::{Durations, Job, PlannerKind, Stage1Cost};
use crate::planning::{Plan, PlanControl, ReachMaps, plan};
use std::fmt::Write as _;
use std::path::PathBuf;

/// Stage-1 cost on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Stage1CostChoice {
    PathLength,
    Energy,
}

/// Arguments of `mmplan reproduce`.
#[derive(Debug, Clone, clap::Args)]
pub struct ReproduceArgs {
    /// Folder holding thesis-case1.json … thesis-case6.json.
    #[arg(long, default_value = "examples")]
    pub cases: PathBuf,
    /// Seed of the optimizer runs.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Hide the progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Restrict stage 2 to the thesis' variables (no speed-shaping term).
    #[arg(long)]
    pub no_speed_shaping: bool,
    /// What stage 1 minimises: `path-length` (4.17, the thesis) or `energy`.
    #[arg(long, value_enum, default_value = "path-length")]
    pub stage1_cost: Stage1CostChoice,
    /// Allocate the segments' durations within the rule's cycle time for least energy (a
    /// job's default, `planner.durations` `allocated`) instead of the thesis' rule.
    #[arg(long)]
    pub allocated_durations: bool,
}

/// Thesis Table 5.4: total, arm, platform [J], wheel path [m].
const TABLE_5_4: [(f64, f64, f64, f64); 6] = [
    (398.59, 59.59, 339.01, 33.51),
    (240.69, 49.61, 191.07, 18.56),
    (271.83, 48.54, 223.29, 21.79),
    (512.85, 79.00, 433.85, 45.17),
    (322.57, 68.65, 253.92, 24.15),
    (336.67, 71.12, 265.55, 27.84),
];
/// Thesis Table 5.6: initial and optimized reductions [%] of cases 2, 3, 5, 6.
const TABLE_5_6: [(u32, f64, f64); 4] = [
    (2, 39.24, 39.62),
    (3, 24.88, 31.80),
    (5, 25.96, 37.10),
    (6, 13.48, 34.35),
];
/// Thesis Table 5.7: E_C(i,F) / E_C(i,R).
const TABLE_5_7: [(u32, f64); 4] = [(2, 0.9994), (3, 1.0003), (5, 0.9986), (6, 1.0002)];

fn load(
    args: &ReproduceArgs,
    case: u32,
    planner: PlannerKind,
    initial: InitialChoice,
) -> Result<Job, String> {
    let path = args.cases.join(format!("thesis-case{case}.json"));
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let overrides = Overrides {
        planner: Some(planner),
        seed: Some(args.seed),
        initial: Some(initial),
    };
    let job = parse_job_with(&text, &overrides).map_err(|e| format!("{}: {e}", path.display()))?;
    let stage1_cost = match args.stage1_cost {
        Stage1CostChoice::PathLength => Stage1Cost::PathLength,
        Stage1CostChoice::Energy => Stage1Cost::Energy,
    };
    let durations = if args.allocated_durations {
        Durations::Allocated
    } else {
        Durations::Rule
    };
    let options = job
        .planner()
        .with_speed_shaping(job.planner().speed_shaping() && !args.no_speed_shaping)
        .with_stage1_cost(stage1_cost)
        .with_durations(durations);
    job.with_planner(options)
        .map_err(|e| format!("{}: {e}", path.display()))
}

/// Plan case `case` of the thesis, the map slices shared with the other cases in `maps`.
fn plan_case(job: &Job, case: u32, maps: &ReachMaps) -> Result<Plan, String> {
    let control = PlanControl {
        reach: Some(maps),
        ..PlanControl::default()
    };
    plan(job, control)
        .map(|r| r.plan)
        .map_err(|e| format!("case {case}: {e}"))
}

fn initial_energy(plan: &Plan) -> Option<f64> {
    plan.optimization
        .as_ref()?
        .segments
        .iter()
        .map(|s| s.initial_energy_j)
        .sum()
}

/// The energy of the benchmark plan of an optimized plan's own job [J] and the saving
/// against it, or why there is none.
fn layout_baseline(plan: &Plan) -> Result<(f64, f64), String> {
    let o = plan
        .optimization
        .as_ref()
        .ok_or_else(|| "not an optimized plan".to_string())?;
    match o.benchmark_energy_j.zip(o.saving) {
        Some(pair) => Ok(pair),
        None => Err(o
            .benchmark_unavailable
            .clone()
            .unwrap_or_else(|| "no feasible benchmark plan".into())),
    }
}

/// Run all cases and render the tables.
pub fn reproduce(args: &ReproduceArgs) -> Result<String, String> {
    let bar = if args.quiet {
        indicatif::ProgressBar::hidden()
    } else {
        let b = indicatif::ProgressBar::new(10);
        b.set_style(
            indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} {msg}")
                .map_err(|e| e.to_string())?,
        );
        b
    };
    let maps = ReachMaps::default();
    let mut plans: Vec<Plan> = Vec::new(); // cases 1..6 (fixed initial)
    let mut random: Vec<(u32, Plan)> = Vec::new();
    for case in 1..=6u32 {
        bar.set_message(format!("case {case}"));
        // Cases 1 and 4 are the benchmarks of Table 5.4.
        let planner = if case == 1 || case == 4 {
            PlannerKind::Benchmark
        } else {
            PlannerKind::Optimized
        };
        let plan = plan_case(
            &load(args, case, planner, InitialChoice::Fixed)?,
            case,
            &maps,
        )?;
        plans.push(plan);
        bar.inc(1);
    }
    for case in [2u32, 3, 5, 6] {
        bar.set_message(format!("case {case}, random initial"));
        let job = load(args, case, PlannerKind::Optimized, InitialChoice::Random)?;
        let plan = plan_case(&job, case, &maps)?;
        random.push((case, plan));
        bar.inc(1);
    }
    bar.finish_and_clear();

    let mut s = String::new();
    let _ = writeln!(s, "Table 5.4 — energy per case (ours / thesis)\n");
    let _ = writeln!(
        s,
        "| case | planner | feasible | total [J] | arm [J] | platform [J] | wheel path [m] |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|");
    for (i, p) in plans.iter().enumerate() {
        let t = TABLE_5_4[i];
        let e = p.energy;
        let _ = writeln!(
            s,
            "| {} | {:?} | {} | {:.2} / {:.2} | {:.2} / {:.2} | {:.2} / {:.2} | {:.2} / {:.2} |",
            i + 1,
            p.planner,
            if p.feasible { "yes" } else { "no" },
            e.total_j(),
            t.0,
            e.arm_j,
            t.1,
            e.platform_j,
            t.2,
            p.wheel_path_m,
            t.3
        );
    }
    let _ = writeln!(
        s,
        "\nTable 5.6 — reduction against the benchmark (ours / thesis)\n"
    );
    let _ = writeln!(
        s,
        "| case | benchmark [J] | initial [J] | reduction | optimized [J] | reduction | \
         layout baseline [J] | reduction |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|");
    let mut unavailable = Vec::new();
    for (case, t_init, t_opt) in TABLE_5_6 {
        let p = &plans[case as usize - 1];
        let bench = plans[if case <= 3 { 0 } else { 3 }].energy.total_j();
        let opt = p.energy.total_j();
        let init = initial_energy(p);
        let pct = |e: f64| 100.0 * (bench - e) / bench;
        let (layout_j, layout_pct) = match layout_baseline(p) {
            Ok((b, saving)) => (format!("{b:.2}"), format!("{:.2} %", 100.0 * saving)),
            Err(why) => {
                unavailable.push((case, why));
                ("—".into(), "—".into())
            }
        };
        let _ = writeln!(
            s,
            "| {case} | {bench:.2} | {} | {} / {t_init:.2} % | {opt:.2} | {:.2} / {t_opt:.2} % \
             | {layout_j} | {layout_pct} |",
            init.map_or("—".into(), |e| format!("{e:.2}")),
            init.map_or("—".into(), |e| format!("{:.2}", pct(e))),
            pct(opt)
        );
    }
    let _ = writeln!(
        s,
        "\nThe benchmark column is the thesis' yardstick: the obstacle-free benchmark of cases 1 \
         and 4. The layout baseline is the benchmark planner on the same job, driving around \
         its obstacles."
    );
    for (case, why) in unavailable {
        let _ = writeln!(s, "case {case}: no layout baseline: {why}");
    }
    let _ = writeln!(
        s,
        "\nTable 5.7 — fixed vs random initial solutions (ours / thesis)\n"
    );
    let _ = writeln!(s, "| case | E fixed [J] | E random [J] | ratio |");
    let _ = writeln!(s, "|---|---|---|---|");
    for ((case, r), (_, t)) in random.iter().zip(TABLE_5_7) {
        let f = plans[*case as usize - 1].energy.total_j();
        let e = r.energy.total_j();
        let _ = writeln!(s, "| {case} | {f:.2} | {e:.2} | {:.4} / {t:.4} |", f / e);
    }
    Ok(s)
}

/// Run `mmplan reproduce`.
pub fn run(args: &ReproduceArgs) -> Result<(), String> {
    print!("{}", reproduce(args)?);
    Ok(())
}
