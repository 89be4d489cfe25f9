//! The benchmark's jobs and their solo runs: each job planned by `mmplan plan` alone on one
//! thread (`RAYON_NUM_THREADS=1`) and on every core, timed from outside, its plan the
//! reference every service plan of it is compared with.

use super::layouts::layout;
use serde_json::Value;
use std::path::Path;
use std::process::Command;
use std::time::Instant;

/// One job of the benchmark.
pub struct BenchJob {
    pub name: String,
    pub document: Value,
    /// `mmplan plan` on one thread [s].
    pub solo1_s: f64,
    /// `mmplan plan` on every core [s].
    pub solo_s: f64,
    /// The solo plan's deterministic part ([`fingerprint`]).
    pub fingerprint: Value,
}

/// What two runs of the same job and seed must have in common, bit for bit: the plan
/// without its samples, its continuous motion and its wall times.
pub fn fingerprint(plan: &Value) -> Value {
    let mut keep = serde_json::Map::new();
    for field in [
        "planner",
        "seed",
        "feasible",
        "energy",
        "wheel_path_m",
        "centre_path_m",
        "duration_s",
        "stops",
        "segments",
        "feasibility",
        "optimization",
    ] {
        keep.insert(field.into(), plan[field].clone());
    }
    if let Some(o) = keep["optimization"].as_object_mut() {
        o.remove("wall_time_s");
        o.remove("stage1_wall_time_s");
    }
    Value::Object(keep)
}

fn thesis_case(n: u32) -> Value {
    let path = format!(
        "{}/examples/thesis-case{n}.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let mut doc: Value = serde_json::from_str(&text).expect("an example job");
    doc["planner"]["kind"] = "optimized".into();
    doc
}

/// `mmplan plan` of `doc` with `threads` threads (0: every core): wall time and plan.
fn solo(
    binary: &Path,
    dir: &Path,
    name: &str,
    doc: &Value,
    threads: usize,
) -> Result<(f64, Value), String> {
    let job = dir.join(format!("{name}.json"));
    let out = dir.join(format!("{name}-{threads}-plan.json"));
    std::fs::write(&job, doc.to_string()).map_err(|e| e.to_string())?;
    let mut command = Command::new(binary);
    command
        .arg("plan")
        .arg(&job)
        .arg("--json")
        .arg("-o")
        .arg(&out);
    if threads > 0 {
        command.env("RAYON_NUM_THREADS", threads.to_string());
    } else {
        command.env_remove("RAYON_NUM_THREADS");
    }
    let started = Instant::now();
    let output = command
        .output()
        .map_err(|e| format!("{}: {e}", binary.display()))?;
    let wall_s = started.elapsed().as_secs_f64();
    if !output.status.success() {
        return Err(format!(
            "mmplan plan {name}: {}: {}",
            output.status,
            String::from_utf8_lossy(&output.stderr)
        ));
    }
    let text = std::fs::read_to_string(&out).map_err(|e| e.to_string())?;
    let plan: Value = serde_json::from_str(&text).map_err(|e| e.to_string())?;
    Ok((wall_s, plan))
}

/// Plan `doc` alone on one thread and on every core; `Err` when it has no plan that is not
/// cut short, or its two plans differ.
fn bench_job(binary: &Path, dir: &Path, name: String, document: Value) -> Result<BenchJob, String> {
    let (solo1_s, one) = solo(binary, dir, &name, &document, 1)?;
    let (solo_s, all) = solo(binary, dir, &name, &document, 0)?;
    if all["feasible"] != true || all["optimization"].get("truncated").is_some() {
        return Err(format!("{name}: no feasible plan within the budget"));
    }
    let fingerprint = fingerprint(&all);
    if fingerprint != self::fingerprint(&one) {
        return Err(format!(
            "{name}: the plans on one thread and on every core differ"
        ));
    }
    eprintln!("solo {name}: {solo1_s:.2} s on one thread, {solo_s:.2} s on every core");
    Ok(BenchJob {
        name,
        document,
        solo1_s,
        solo_s,
        fingerprint,
    })
}

/// The thesis cases 6, 4, 5, 3, 2, 1 with `layouts` generated layouts (the first seeds
/// from 1 on that the CLI plans feasibly) after the first and the fourth, planned solo.
pub fn job_set(binary: &Path, dir: &Path, layouts: usize) -> Result<Vec<BenchJob>, String> {
    let mut jobs = Vec::new();
    for n in [6, 4, 5, 3, 2, 1] {
        jobs.push(bench_job(binary, dir, format!("case{n}"), thesis_case(n))?);
    }
    let mut seed = 1;
    let mut generated = Vec::new();
    while generated.len() < layouts && seed < 50 {
        let text = layout(seed).json(serde_json::json!({}));
        let doc: Value = serde_json::from_str(&text).map_err(|e| e.to_string())?;
        match bench_job(binary, dir, format!("layout{seed}"), doc) {
            Ok(job) => generated.push(job),
            Err(e) => eprintln!("skipped: {e}"),
        }
        seed += 1;
    }
    for (i, job) in generated.into_iter().enumerate() {
        jobs.insert(1 + 3 * i, job);
    }
    Ok(jobs)
}
