//! The load benchmark (`cargo bench --bench load`, `benches/load/`) with tiny settings against
//! the real binary, so the benchmark keeps working; the numbers are not checked (speed belongs
//! in the benchmark, not in tests). This file includes the benchmark's source, so its unit
//! tests run here too.

// Its `fn main` and the parts only the benchmark uses are unused here: the file allows
// dead code under cfg(test).
#[path = "../benches/load/main.rs"]
mod load;

use clap::Parser;
use load::{Cli, LoadError, LoadtestArgs, run_benchmark};

fn args(extra: &[&str]) -> LoadtestArgs {
    let mut argv = vec!["load"];
    argv.extend_from_slice(extra);
    Cli::parse_from(argv).args
}

#[test]
fn a_tiny_run_measures_every_scenario_without_errors_and_stops_the_service() {
    let a = args(&[
        "--binary",
        env!("CARGO_BIN_EXE_mmplan"),
        "--post-rate",
        "20",
        "--download-rate",
        "20",
        "--livez-rate",
        "20",
        "--duration-seconds",
        "0.5",
        "--optimizer-jobs",
        "2",
        "--worker-threads",
        "2",
    ]);
    let report = run_benchmark(&a).unwrap();
    let names: Vec<&str> = report
        .scenarios
        .iter()
        .map(|r| r.scenario.as_str())
        .collect();
    assert_eq!(
        names,
        [
            "POST /v1/jobs (jobs planned meanwhile)",
            "POST /v1/jobs (planning paused: ingest only)",
            "GET trajectory (JSON)",
            "GET trajectory (gzip)",
            "GET /livez (2 optimizer jobs running)"
        ]
    );
    for row in &report.scenarios {
        assert_eq!(row.requests, 10, "{row:?}");
        assert_eq!(row.errors, 0, "{row:?}");
        assert!(row.p50_ms > 0.0 && row.p50_ms <= row.p99_ms && row.p99_ms <= row.max_ms);
    }
    let table = report.render();
    assert!(
        table.contains("| POST /v1/jobs (jobs planned meanwhile) | 20 | 10 | 0 |"),
        "{table}"
    );
    // How many notes say all of `parts`.
    let notes_saying = |parts: &[&str]| {
        report
            .notes
            .iter()
            .filter(|n| parts.iter().all(|p| n.contains(p)))
            .count()
    };
    // The service's own histogram, once per POST row: all 10 accepted POSTs counted.
    let wanted: [(&[&str], usize); 4] = [
        (
            &["as the service timed it", " of 10 answered within 5 ms"],
            2,
        ),
        (&["load generator threads at nice"], 1),
        (&["exited after SIGTERM"], 1),
        (
            &[
                "2 running when /livez started",
                "2 still running at its end",
            ],
            1,
        ),
    ];
    for (parts, count) in wanted {
        assert_eq!(
            notes_saying(parts),
            count,
            "{parts:?} in {:?}",
            report.notes
        );
    }
}

#[test]
fn a_service_that_exits_at_once_is_an_error_with_its_status() {
    let a = args(&["--binary", "/bin/false", "--duration-seconds", "0.1"]);
    match run_benchmark(&a) {
        Err(LoadError::ServerExited { status, .. }) => assert!(status.contains('1'), "{status}"),
        other => panic!("expected ServerExited, got {other:?}"),
    }
}

#[test]
fn a_missing_binary_is_an_error_naming_it() {
    let a = args(&[
        "--binary",
        "/nonexistent/mmplan",
        "--duration-seconds",
        "0.1",
    ]);
    let e = run_benchmark(&a).unwrap_err();
    assert!(e.to_string().contains("/nonexistent/mmplan"), "{e}");
}

#[test]
fn rates_and_durations_out_of_bounds_are_refused_by_the_parser() {
    for bad in [
        ["--post-rate", "0"],
        ["--post-rate", "NaN"],
        ["--duration-seconds", "601"],
        ["--optimizer-jobs", "5"],
    ] {
        let mut argv = vec!["load"];
        argv.extend_from_slice(&bad);
        assert!(Cli::try_parse_from(argv).is_err(), "{bad:?}");
    }
}

#[test]
fn the_flag_cargo_bench_appends_is_accepted() {
    let cli = Cli::try_parse_from(["load", "--post-rate", "10", "--bench"]).unwrap();
    assert!(cli.bench);
    assert_eq!(cli.args.post_rate, 10.0);
}
