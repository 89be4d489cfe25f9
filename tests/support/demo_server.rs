//! `demo-server`: the service with the demo engine ([`demo_engine::DemoEngine`]) instead of the
//! planner, for the tests that run, kill and restart a real service process
//! (`tests/common/process.rs`). Test code only: a cargo example, never part of the product.
//! It takes the options of `mmplan serve` (`demo-server --listen … --database-url …`).
//!
//! Build it with `cargo build --profile test --example demo-server`; the tests do that
//! themselves before they start it.

mod demo_engine;

use clap::Parser;
use mmplan::config::ServeArgs;
use std::process::ExitCode;
use std::sync::Arc;

#[derive(Parser)]
#[command(
    name = "demo-server",
    about = "mmplan serve with the demo engine (tests only)"
)]
struct Cli {
    #[command(flatten)]
    args: ServeArgs,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let engine = Arc::new(demo_engine::DemoEngine::new(cli.args.job_limits()));
    match mmplan::app::serve_with_engine(cli.args, engine) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("demo-server: {e:#}");
            ExitCode::from(2)
        }
    }
}
