//! Least energy within a takt time on the six thesis cases: `cargo bench --bench takt --
//! [OPTIONS]`. Per case: the benchmark's cycle time and energy; the optimized plan at the
//! benchmark's own cycle time (`planner.cycle_time_s`, same limits) and its saving; the
//! fastest feasible cycle time (`planner.objective = "time"`, which needs the robot's limits:
//! only with `--limits`); the planning wall time of the takt plan against the plain optimized
//! plan (durations by the thesis' rule). `--limits` gives the built-in robot a realistic limit
//! set (joint velocities 2, 2, 2, 3, 3, 3 rad/s; joint torques 10, 30, 12, 3, 3, 2 N·m;
//! platform 1 m/s, 1 m/s², 1 rad/s, 2 rad/s²); `--jerk` adds jerk limits to it (joints 20,
//! 20, 20, 40, 40, 40 rad/s³, platform 5 m/s³: every plan with continuous accelerations). Run
//! it on a quiet machine, in the package root.

#[path = "../tests/support/shared_maps.rs"]
mod shared_maps;
use clap::Parser;
use mmplan::job::{Job, JobLimits};
use mmplan::planning::{Plan, plan};
use serde_json::Value;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

#[derive(Debug, Clone, Parser)]
#[command(
    name = "takt",
    about = "Least energy within the benchmark's cycle time, and the fastest plan"
)]
struct BenchArgs {
    /// Folder holding thesis-case1.json … thesis-case6.json.
    #[arg(long, default_value = "examples")]
    cases: PathBuf,
    /// Cases to run.
    #[arg(long, value_delimiter = ',', default_value = "1,2,3,4,5,6")]
    case: Vec<u32>,
    /// Give the robot the realistic limit set (see the module doc).
    #[arg(long)]
    limits: bool,
    /// With `--limits`, add the jerk limits (see the module doc).
    #[arg(long, requires = "limits")]
    jerk: bool,
    /// Passed by `cargo bench`; ignored.
    #[arg(long, hide = true)]
    bench: bool,
}

fn run(doc: &Value) -> Result<(Plan, f64), String> {
    let job =
        Job::from_json_str(&doc.to_string(), &JobLimits::default()).map_err(|e| e.to_string())?;
    let t0 = Instant::now();
    let result = plan(&job, shared_maps::control()).map_err(|e| e.to_string())?;
    Ok((result.plan, t0.elapsed().as_secs_f64()))
}

fn bench(args: &BenchArgs) -> Result<String, String> {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "| case | benchmark [s] | benchmark [J] | at its cycle [s] | at its cycle [J] | saving | \
         fastest [s] | fastest / benchmark | wall takt [s] | wall plain [s] | ratio |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|");
    for &case in &args.case {
        let path = args.cases.join(format!("thesis-case{case}.json"));
        let text =
            std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        let mut base: Value = serde_json::from_str(&text).map_err(|e| e.to_string())?;
        if args.limits {
            base["robot"] = serde_json::to_value(mmplan::robot::RobotSpec::vincitech())
                .map_err(|e| e.to_string())?;
            base["robot"]["limits"] = serde_json::json!({
                "platform_speed_m_s": 1.0,
                "platform_acceleration_m_s2": 1.0,
                "platform_yaw_rate_rad_s": 1.0,
                "platform_yaw_acceleration_rad_s2": 2.0,
                "joint_velocity_rad_s": [2.0, 2.0, 2.0, 3.0, 3.0, 3.0],
                "joint_torque_n_m": [10.0, 30.0, 12.0, 3.0, 3.0, 2.0]
            });
            if args.jerk {
                base["robot"]["limits"]["joint_jerk_rad_s3"] =
                    serde_json::json!([20.0, 20.0, 20.0, 40.0, 40.0, 40.0]);
                base["robot"]["limits"]["platform_jerk_m_s3"] = serde_json::json!(5.0);
            }
        }
        let with = |options: Value| {
            let mut doc = base.clone();
            for (k, v) in options.as_object().into_iter().flatten() {
                doc["planner"][k] = v.clone();
            }
            doc
        };
        let (bench, _) = run(&with(serde_json::json!({"kind": "benchmark"})))?;
        let (plain, wall_plain) = run(&with(serde_json::json!({"kind": "optimized"})))?;
        let (takt, wall_takt) = run(&with(
            serde_json::json!({"kind": "optimized", "cycle_time_s": bench.duration_s}),
        ))?;
        let fast = if args.limits {
            Some(
                run(&with(
                    serde_json::json!({"kind": "optimized", "objective": "time"}),
                ))?
                .0,
            )
        } else {
            None
        };
        let (eb, et) = (bench.energy.total_j(), takt.energy.total_j());
        let feasible = |p: &Plan| if p.feasible { "" } else { " (infeasible)" };
        let _ = writeln!(
            s,
            "| {case} | {:.2} | {eb:.2} | {:.2}{} | {et:.2} | {:.1} % | {} | {} | {wall_takt:.2} | {wall_plain:.2} | {:.2} |",
            bench.duration_s,
            takt.duration_s,
            feasible(&takt),
            100.0 * (eb - et) / eb,
            fast.as_ref()
                .map_or("needs limits".to_string(), |f| format!(
                    "{:.2}{}",
                    f.duration_s,
                    feasible(f)
                )),
            fast.as_ref().map_or("–".to_string(), |f| format!(
                "{:.2}",
                f.duration_s / bench.duration_s
            )),
            wall_takt / wall_plain,
        );
        eprintln!(
            "case {case}: plain optimized {:.2} s, {:.2} J",
            plain.duration_s,
            plain.energy.total_j()
        );
    }
    Ok(s)
}

fn main() -> ExitCode {
    let args = BenchArgs::parse();
    match bench(&args) {
        Ok(table) => {
            print!("{table}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("takt: {e}");
            ExitCode::FAILURE
        }
    }
}
