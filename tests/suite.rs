//! The integration tests, one test binary: each module is one concern (its own doc comment
//! says which), with the helpers they share (`common`, the plan fixtures and the VDA 5050
//! checks) compiled and linked once. Run one concern with a filter on its module name, e.g.
//! `cargo test --test suite openapi::`. The allocation test (`collision_alloc.rs`) installs
//! a counting global allocator and stays a binary of its own.

#[path = "common/mod.rs"]
mod common;
#[path = "plan_fixtures/mod.rs"]
mod plan_fixtures;
#[path = "support/shared_maps.rs"]
mod shared_maps;
#[path = "vda5050_geometry/mod.rs"]
mod vda5050_geometry;
#[path = "vda5050_schema/mod.rs"]
mod vda5050_schema;

#[path = "api_auth.rs"]
mod api_auth;
#[path = "api_auth_logs.rs"]
mod api_auth_logs;
#[path = "api_auth_ops.rs"]
mod api_auth_ops;
#[path = "api_bad_requests.rs"]
mod api_bad_requests;
#[path = "api_errors.rs"]
mod api_errors;
#[path = "api_jobs.rs"]
mod api_jobs;
#[path = "api_planner.rs"]
mod api_planner;
#[path = "api_plots.rs"]
mod api_plots;
#[path = "api_rate.rs"]
mod api_rate;
#[path = "api_timeout.rs"]
mod api_timeout;
#[path = "benchmark_planner.rs"]
mod benchmark_planner;
#[path = "crash.rs"]
mod crash;
#[path = "dashboard_browser.rs"]
mod dashboard_browser;
#[path = "deploy_manifests.rs"]
mod deploy_manifests;
#[path = "examples.rs"]
mod examples;
#[path = "job_seam.rs"]
mod job_seam;
#[path = "layouts.rs"]
mod layouts;
#[path = "load_determinism.rs"]
mod load_determinism;
#[path = "loadtest.rs"]
mod loadtest;
#[path = "model_cli.rs"]
mod model_cli;
#[path = "module_layers.rs"]
mod module_layers;
#[path = "motion_energy.rs"]
mod motion_energy;
#[path = "motion_limits.rs"]
mod motion_limits;
#[path = "openapi.rs"]
mod openapi;
#[path = "optimizer.rs"]
mod optimizer;
#[path = "plan_cli.rs"]
mod plan_cli;
#[path = "plots.rs"]
mod plots;
#[path = "replicas.rs"]
mod replicas;
#[path = "storage_faults.rs"]
mod storage_faults;
#[path = "takt.rs"]
mod takt;
#[path = "task_order.rs"]
mod task_order;
#[path = "two_stage_optimizer.rs"]
mod two_stage_optimizer;
#[path = "vda5050_order.rs"]
mod vda5050_order;
