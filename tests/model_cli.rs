//! `mmplan model` as a robot engineer uses it: the real binary, JSON lines in and out; and the
//! subcommands the binary offers.

use std::io::Write;
use std::process::{Command, Stdio};

fn run(args: &[&str], input: &str) -> (String, String, bool) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_mmplan"))
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(input.as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    (
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
        out.status.success(),
    )
}

#[test]
fn model_prints_the_default_model_which_loads_back_as_a_robot_file() {
    let (out, _, ok) = run(&["model"], "");
    assert!(ok);
    let spec: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(spec["platform"]["mass_kg"], 30.0);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("robot.json");
    std::fs::write(&path, &out).unwrap();
    let (out2, _, ok) = run(&["model", "--robot", path.to_str().unwrap()], "");
    assert!(ok);
    assert_eq!(out, out2);
}

#[test]
fn an_invalid_robot_file_gets_a_one_line_error_naming_the_field() {
    let (out, _, _) = run(&["model"], "");
    let bad = out.replace("\"mass_kg\": 30.0", "\"mass_kg\": -30.0");
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("robot.json");
    std::fs::write(&path, bad).unwrap();
    let (_, err, ok) = run(&["model", "--robot", path.to_str().unwrap()], "");
    assert!(!ok);
    assert!(err.contains("platform.mass_kg: must be positive"), "{err}");
    assert_eq!(err.trim().lines().count(), 1);
}

#[test]
fn fk_ik_and_id_answer_one_line_per_input_line_and_survive_bad_lines() {
    let fk_in = "{\"platform\":[0.5,1,0.3],\"q\":[0.3,-1.0,2.2,0.4,0.9,0.2]}\n{\"platform\":[0,0],\"q\":[]}\n";
    let (out, _, ok) = run(&["model", "fk"], fk_in);
    assert!(ok);
    let lines: Vec<serde_json::Value> = out
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 2);
    assert!(lines[1]["error"].is_string());
    let ik_in =
        serde_json::json!({"platform": [0.5, 1, 0.3], "tool": lines[0]["tool"]}).to_string();
    let (out, _, _) = run(&["model", "ik"], &format!("{ik_in}\nnonsense\n"));
    let ik: Vec<serde_json::Value> = out
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let sols = ik[0]["solutions"].as_array().unwrap();
    assert_eq!(sols.len(), 8);
    assert!(sols.iter().any(|s| {
        let q: Vec<f64> = serde_json::from_value(s["q"].clone()).unwrap();
        q.iter()
            .zip([0.3, -1.0, 2.2, 0.4, 0.9, 0.2])
            .all(|(a, b)| (a - b).abs() < 1e-9)
    }));
    assert!(ik[1]["error"].is_string());
    let (out, _, _) = run(
        &["model", "id"],
        "{\"platform\":[0,0,0],\"q\":[0,0,1.5707963267948966,0,0,0],\"qd\":[0,0,0,0,0,0]}\n",
    );
    let id: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    assert!((id["forces"][4].as_f64().unwrap() + 1.6 * 9.81).abs() < 1e-9);
}

#[test]
fn the_binary_offers_the_product_commands_and_no_benchmarks() {
    let (out, _, ok) = run(&["--help"], "");
    assert!(ok);
    let commands: Vec<&str> = out
        .lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next())
        .collect();
    assert_eq!(
        commands,
        [
            "model",
            "plan",
            "pareto",
            "reproduce",
            "serve",
            "token",
            "help"
        ],
        "{out}"
    );
}
