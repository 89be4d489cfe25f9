//! The `mmplan` command: inspection of the robot model, planning, the thesis tables, the
//! planning service and access-control helpers. Benchmarks live in `benches/`, not here.

use clap::{Parser, Subcommand};
use mmplan::cli::model::Evaluation;
use mmplan::robot::{RobotModel, RobotSpec};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "mmplan",
    version,
    about = "Energy-optimal planning for a mobile manipulator"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Print the robot model as JSON, or evaluate fk|ik|id on JSON lines from stdin.
    Model {
        /// Evaluation to run on each stdin line; without it, print the model.
        evaluation: Option<Evaluation>,
        /// A robot model JSON file (default: the built-in VinciTech model of Appendix B).
        #[arg(long)]
        robot: Option<std::path::PathBuf>,
    },
    /// Plan a job file and print its summary (table, or --json); -o writes the full plan.
    #[command(after_help = mmplan::cli::plan::EXIT_CODES_HELP)]
    Plan(mmplan::cli::plan::PlanArgs),
    /// Plan a job and print its energy–cycle-time curve (--points N), with the plan's and the
    /// benchmark's points.
    Pareto(mmplan::cli::pareto::ParetoArgs),
    /// Reproduce the thesis' Chapter 5 tables (5.4, 5.6, 5.7) on the six shipped cases.
    Reproduce(mmplan::cli::reproduce::ReproduceArgs),
    /// Run the planning service (HTTP API, job queue, SQLite storage).
    Serve(mmplan::config::ServeArgs),
    /// Access-control helpers: `token hash` prints the SHA-256 of a token read on stdin.
    Token(mmplan::auth::command::TokenArgs),
}

fn load_model(path: Option<&std::path::Path>) -> Result<RobotModel, String> {
    let Some(path) = path else {
        return Ok(RobotModel::vincitech());
    };
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let spec: RobotSpec =
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
    RobotModel::from_spec(spec).map_err(|e| format!("{}: {e}", path.display()))
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    if let Command::Plan(args) = &cli.command {
        return match mmplan::cli::plan::run(args) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("mmplan: {e}");
                ExitCode::from(e.exit_code())
            }
        };
    }
    let result = match cli.command {
        Command::Serve(args) => mmplan::app::serve_command(args).map_err(|e| format!("{e:#}")),
        Command::Model { evaluation, robot } => {
            load_model(robot.as_deref()).and_then(|model| match evaluation {
                None => {
                    println!(
                        "{}",
                        serde_json::to_string_pretty(&model.spec).expect("a model serialises")
                    );
                    Ok(())
                }
                Some(ev) => {
                    let stdin = std::io::stdin().lock();
                    let stdout = std::io::stdout().lock();
                    mmplan::cli::model::run(&model, ev, stdin, stdout).map_err(|e| e.to_string())
                }
            })
        }
        Command::Plan(_) => unreachable!("handled above"),
        Command::Reproduce(args) => mmplan::cli::reproduce::run(&args),
        Command::Pareto(args) => mmplan::cli::pareto::run(&args),
        Command::Token(args) => {
            mmplan::auth::command::run(&args, std::io::stdin().lock(), std::io::stdout().lock())
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("mmplan: {e}");
            ExitCode::from(2)
        }
    }
}
