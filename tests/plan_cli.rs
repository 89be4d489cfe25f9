//! `mmplan plan` as a plant engineer's script uses it: the real binary and its exit codes —
//! 0 feasible plan, 1 internal error, 2 invalid document, 3 no feasible plan.

use std::path::Path;
use std::process::Command;

fn case1() -> serde_json::Value {
    let path = format!("{}/examples/thesis-case1.json", env!("CARGO_MANIFEST_DIR"));
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn plan(doc: &str, extra: &[&str]) -> (Option<i32>, String, String) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("job.json");
    std::fs::write(&path, doc).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_mmplan"))
        .arg("plan")
        .arg(&path)
        .args(extra)
        .output()
        .unwrap();
    (
        out.status.code(),
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

#[test]
fn a_feasible_plan_exits_0() {
    let (code, out, err) = plan(&case1().to_string(), &[]);
    assert_eq!(code, Some(0), "{err}");
    assert!(out.contains("feasible       yes"), "{out}");
}

#[test]
fn an_invalid_document_exits_2() {
    let (code, _, err) = plan("{\"workspace\": 3}", &[]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("invalid job document"), "{err}");
    let mut doc = case1();
    doc["planner"]["samples_per_segment"] = 3.into();
    let (code, _, err) = plan(&doc.to_string(), &[]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("samples_per_segment"), "{err}");
}

#[test]
fn an_infeasible_job_exits_3_naming_the_task_the_check_and_the_amount() {
    // A tipping margin above the static load of an edge (36 kg · 9.81 / 2 ≈ 177 N) cannot be
    // kept at any stop: the benchmark tries its stops and names the first task and why.
    let mut doc = case1();
    doc["planner"]["tipping_margin_n"] = 1000.0.into();
    let dir = tempfile::tempdir().unwrap();
    let output = dir.path().join("plan.json");
    let (code, _, err) = plan(&doc.to_string(), &["-o", output.to_str().unwrap()]);
    assert_eq!(code, Some(3), "{err}");
    assert!(err.contains("no feasible plan"), "{err}");
    assert!(err.contains("tasks[0]"), "{err}");
    assert!(err.contains("tipping margin"), "{err}");
    assert!(!Path::new(&output).exists(), "no plan is written");
}

#[test]
fn an_output_that_cannot_be_written_exits_1() {
    let (code, _, err) = plan(&case1().to_string(), &["-o", "/nonexistent-dir/plan.json"]);
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("/nonexistent-dir/plan.json"), "{err}");
}

#[test]
fn the_exit_codes_are_documented_in_the_help() {
    let out = Command::new(env!("CARGO_BIN_EXE_mmplan"))
        .args(["plan", "--help"])
        .output()
        .unwrap();
    let help = String::from_utf8(out.stdout).unwrap();
    for line in [
        "Exit codes:",
        "1  internal error",
        "2  the job document",
        "3  no feasible plan",
    ] {
        assert!(help.contains(line), "{help}");
    }
}

#[test]
fn mmplan_pareto_prints_the_curve_and_refuses_a_bad_point_count_in_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("job.json");
    std::fs::write(
        &path,
        crate::common::with_realistic_limits(case1()).to_string(),
    )
    .unwrap();
    let run = |points: &str| {
        Command::new(env!("CARGO_BIN_EXE_mmplan"))
            .args(["pareto", path.to_str().unwrap(), "--points", points])
            .output()
            .unwrap()
    };
    let out = run("3");
    assert_eq!(out.status.code(), Some(0));
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.starts_with("  takt [s]"), "{text}");
    assert_eq!(text.lines().count(), 1 + 3 + 2, "{text}");
    assert!(
        text.contains("fastest cycle:") && text.contains("plan:"),
        "{text}"
    );
    let bad = run("1");
    assert_ne!(bad.status.code(), Some(0));
    let err = String::from_utf8(bad.stderr).unwrap();
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains("--points"), "{err}");
    // Without the robot's limits: refused in one line naming them, exit 2.
    std::fs::write(&path, case1().to_string()).unwrap();
    let unbounded = run("3");
    assert_eq!(unbounded.status.code(), Some(2));
    let err = String::from_utf8(unbounded.stderr).unwrap();
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains("robot.limits"), "{err}");
}

#[test]
fn a_plan_written_at_a_rate_holds_its_samples_every_1_over_r_seconds_to_the_end() {
    let dir = tempfile::tempdir().unwrap();
    let output = dir.path().join("plan.json");
    let out = output.to_str().unwrap();
    let (code, _, err) = plan(&case1().to_string(), &["-o", out, "--rate-hz", "20"]);
    assert_eq!(code, Some(0), "{err}");
    let written: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&output).unwrap()).unwrap();
    let duration_s = written["duration_s"].as_f64().unwrap();
    let samples = written["samples"].as_array().unwrap();
    let (last, grid) = samples.split_last().unwrap();
    assert_eq!(last["t_s"].as_f64().unwrap(), duration_s);
    for (k, s) in grid.iter().enumerate() {
        assert_eq!(s["t_s"].as_f64().unwrap(), k as f64 / 20.0);
    }
    assert_eq!(grid.len(), (duration_s * 20.0).ceil() as usize);
    // The continuous form goes into the file too, one entry per segment.
    let motion = written["motion"].as_array().unwrap();
    assert_eq!(motion.len(), written["segments"].as_array().unwrap().len());
    assert_eq!(motion[0]["start_s"], 0.0);
}

#[test]
fn a_rate_outside_1_to_1000_hz_or_without_an_output_exits_2_in_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let output = dir.path().join("plan.json");
    let out = output.to_str().unwrap();
    for args in [
        vec!["-o", out, "--rate-hz", "0"],
        vec!["-o", out, "--rate-hz", "1000.5"],
        vec!["-o", out, "--rate-hz", "fast"],
        vec!["--rate-hz", "50"],
    ] {
        let (code, _, err) = plan(&case1().to_string(), &args);
        assert_eq!(code, Some(2), "{args:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(err.contains("--rate-hz"), "{err}");
        assert!(!output.exists(), "no plan is written");
    }
}
