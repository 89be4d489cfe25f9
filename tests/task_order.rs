//! The order of the tasks as a decision (`planner.order`), precedence (`tasks[i].after`) and
//! the end pose: the given order plans as before, the chosen order is the cost model's
//! optimum, every plan keeps the precedence, a cycle is refused naming its tasks (422 over
//! HTTP, exit 2 from the CLI), and a plan with an end pose ends there with the arm at rest.

use crate::common;

use mmplan::job::{Job, JobLimits, Precedence};
use mmplan::planning::sequence::{CostModel, best_order, choose_order};
use mmplan::planning::{Plan, PlanResult, ReachMaps, plan};
use mmplan::trajectory::SegmentKind;
use proptest::prelude::*;
use serde_json::{Value, json};
use std::f64::consts::TAU;
use std::time::Duration;

fn example(name: &str) -> Value {
    let path = format!("{}/examples/{name}.json", env!("CARGO_MANIFEST_DIR"));
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn job(doc: &Value) -> Job {
    Job::from_json_str(&doc.to_string(), &JobLimits::default())
        .unwrap_or_else(|e| panic!("{e}\n{doc}"))
}

fn planned(doc: &Value) -> PlanResult {
    plan(&job(doc), crate::shared_maps::control()).unwrap()
}

/// The plan without what differs between two runs of the same job (the wall times).
fn deterministic(mut p: Plan) -> Plan {
    p.optimization = p.optimization.map(|o| o.without_times());
    p
}

/// The best costs of every history entry (without their wall times).
fn costs(h: &mmplan::planning::optimized::ConvergenceHistory) -> Vec<(u64, f64, f64)> {
    let entries = h
        .stage1
        .iter()
        .chain(h.segments.iter().flat_map(|s| &s.entries));
    entries
        .map(|e| (e.iteration, e.best_cost, e.best_penalty))
        .collect()
}

/// `order` is a permutation of `n` tasks, and the plan serves its tasks in it: its stops and
/// its segments, each task's segments one run.
fn assert_serves_in_its_order(p: &Plan, n: usize) {
    let mut sorted = p.order.clone();
    sorted.sort_unstable();
    assert_eq!(sorted, (0..n).collect::<Vec<_>>(), "{:?}", p.order);
    let stops: Vec<usize> = p.stops.iter().map(|s| s.task).collect();
    assert_eq!(stops, p.order);
    let mut runs: Vec<usize> = p.segments.iter().map(|s| s.task).collect();
    runs.dedup();
    assert_eq!(runs, p.order, "each task's segments in one run, in order");
}

#[test]
fn the_given_order_plans_bit_for_bit_as_without_the_options() {
    // Thesis case 1 (benchmark planner) and case 2 (optimizer, few iterations): "given" and
    // a precedence the document's order keeps change nothing.
    for (name, iterations) in [("thesis-case1", None), ("thesis-case2", Some(15))] {
        let mut doc = example(name);
        if let Some(m) = iterations {
            doc["planner"]["max_iterations"] = json!(m);
        }
        let before = planned(&doc);
        doc["planner"]["order"] = json!("given");
        doc["tasks"][2]["after"] = json!([0, 1]);
        doc["tasks"][1]["after"] = json!([0]);
        let after = planned(&doc);
        assert_eq!(before.plan.order, [0, 1, 2]);
        assert_eq!(
            deterministic(after.plan),
            deterministic(before.plan),
            "{name}"
        );
        assert_eq!(costs(&after.history), costs(&before.history), "{name}");
    }
}

/// Every order of `n` tasks that keeps `precedence`, with its cost.
fn brute_force(model: &CostModel, precedence: &Precedence) -> (f64, Vec<Vec<usize>>) {
    fn permute(k: usize, order: &mut Vec<usize>, out: &mut Vec<Vec<usize>>) {
        if k == order.len() {
            out.push(order.clone());
            return;
        }
        for i in k..order.len() {
            order.swap(k, i);
            permute(k + 1, order, out);
            order.swap(k, i);
        }
    }
    let mut all = Vec::new();
    permute(0, &mut (0..model.tasks()).collect(), &mut all);
    let costs: Vec<(f64, Vec<usize>)> = all
        .into_iter()
        .filter(|o| precedence.allows(o))
        .map(|o| (model.order_cost(&o).0, o))
        .collect();
    let best = costs.iter().map(|c| c.0).fold(f64::INFINITY, f64::min);
    let optimal = costs
        .into_iter()
        .filter(|c| c.0 <= best * (1.0 + 1e-12))
        .map(|c| c.1)
        .collect();
    (best, optimal)
}

#[test]
fn on_eight_tasks_the_chosen_order_is_the_brute_force_optimum_of_the_cost_model() {
    // Eight tasks of the ten along one wall, given in a shuffled order, with an end pose.
    let mut doc = example("ten-tasks-one-wall");
    let tasks = doc["tasks"].as_array().unwrap().clone();
    doc["tasks"] = json!([3, 7, 0, 5, 1, 6, 2, 4].map(|k| tasks[k].clone()));
    doc["planner"]["order"] = json!("optimize");
    doc["end"] = doc["start"].clone();
    let job = job(&doc);
    let model = CostModel::new(&job, &job.collision_world(), &ReachMaps::default());
    for precedence in [
        Precedence::none(8),
        Precedence::parse(&[
            vec![],
            vec![0],
            vec![],
            vec![2, 5],
            vec![],
            vec![],
            vec![1],
            vec![],
        ])
        .unwrap(),
    ] {
        let chosen = best_order(&model, &precedence);
        let (best, optimal) = brute_force(&model, &precedence);
        assert!(
            optimal.contains(&chosen),
            "{chosen:?} is no optimum of {best}: {optimal:?}"
        );
        assert!(precedence.allows(&chosen));
        let kept = choose_order(&model, &precedence, 0);
        assert_eq!(model.order_cost(&kept).0, best);
    }
    // Along the wall the shuffled order costs far more than the best.
    let given: Vec<usize> = (0..8).collect();
    let (best, _) = brute_force(&model, &Precedence::none(8));
    assert!(model.order_cost(&given).0 > 1.5 * best);
}

/// A random precedence without cycle on `n` tasks: edges only from a later to an earlier
/// task of a random permutation.
fn random_dag(n: usize) -> impl Strategy<Value = Vec<Vec<usize>>> {
    (
        Just((0..n).collect::<Vec<usize>>()).prop_shuffle(),
        proptest::collection::vec(proptest::bool::weighted(0.2), n * n),
    )
        .prop_map(move |(perm, edges)| {
            (0..n)
                .map(|i| {
                    let pi = perm.iter().position(|&t| t == i).unwrap();
                    (0..n)
                        .filter(|&j| {
                            let pj = perm.iter().position(|&t| t == j).unwrap();
                            pj < pi && edges[i * n + j]
                        })
                        .collect()
                })
                .collect()
        })
}

/// The ten tasks along one wall with the benchmark planner and the order optimized.
fn ten_tasks_benchmark() -> Value {
    let mut doc = example("ten-tasks-one-wall");
    doc["planner"]["kind"] = json!("benchmark");
    doc["planner"]["order"] = json!("optimize");
    doc
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 6, ..ProptestConfig::default() })]

    #[test]
    fn every_plan_keeps_its_precedence(after in random_dag(10)) {
        let mut doc = ten_tasks_benchmark();
        for (i, list) in after.iter().enumerate() {
            doc["tasks"][i]["after"] = json!(list);
        }
        let p = planned(&doc).plan;
        let precedence = Precedence::parse(&after).unwrap();
        prop_assert!(precedence.allows(&p.order), "{:?} breaks {:?}", p.order, after);
        assert_serves_in_its_order(&p, 10);
        prop_assert!(p.feasible, "{}", p.feasibility.describe());
    }
}

#[test]
fn a_chosen_order_is_served_and_its_savings_are_both_reported() {
    // Case 5's four tasks on two walls, given back to front.
    let mut doc = example("thesis-case5");
    let tasks = doc["tasks"].as_array().unwrap().clone();
    doc["tasks"] = json!([tasks[2], tasks[0], tasks[3], tasks[1]]);
    doc["planner"]["max_iterations"] = json!(20);
    let given = planned(&doc).plan;
    doc["planner"]["order"] = json!("optimize");
    let result = planned(&doc);
    let p = &result.plan;
    assert_ne!(p.order, [0, 1, 2, 3]);
    assert_serves_in_its_order(p, 4);
    assert!(p.feasible, "{}", p.feasibility.describe());
    assert!(p.energy.total_j() < given.energy.total_j());
    let o = p.optimization.as_ref().unwrap();
    let g = given.optimization.as_ref().unwrap();
    // The benchmark is the given order's; the benchmark in the plan's order saves less.
    assert_eq!(o.benchmark_energy_j, g.benchmark_energy_j);
    assert!(o.saving.unwrap() > g.saving.unwrap());
    let in_order = o.benchmark_in_order_energy_j.unwrap();
    assert!(in_order < o.benchmark_energy_j.unwrap());
    assert!(o.saving_in_order.unwrap() < o.saving.unwrap());
    assert_eq!(g.benchmark_in_order_energy_j, None);
    let benchmark = result.benchmark.as_ref().unwrap();
    assert_eq!(
        benchmark.order,
        [0, 1, 2, 3],
        "the baseline serves the given order"
    );
    // Every per-task label is the document's: the stop of task i stands by task i.
    let job = job(&doc);
    for s in &p.stops {
        let task = job.tasks()[s.task].position_m();
        assert!((s.platform.xy() - task.xy()).norm() < 1.5, "{s:?}");
    }
    for (o, s) in o.segments.iter().zip(&p.segments) {
        assert_eq!(o.task, s.task);
    }
    // The same job plans the same on one thread.
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let alone = pool.install(|| planned(&doc)).plan;
    assert_eq!(deterministic(alone), deterministic(p.clone()));
}

/// The last sample of `p` stands at `end` (θ up to whole turns) with the arm at rest and
/// everything still.
fn assert_ends_at_rest(p: &Plan, job: &Job, end: [f64; 3]) {
    let last = p.samples.last().unwrap();
    assert!(
        (last.platform.x - end[0]).abs() < 1e-9,
        "{:?}",
        last.platform
    );
    assert!(
        (last.platform.y - end[1]).abs() < 1e-9,
        "{:?}",
        last.platform
    );
    let turns = (last.platform.z - end[2]) / TAU;
    assert!((turns - turns.round()).abs() < 1e-9, "{:?}", last.platform);
    assert!((last.q - job.robot().q_rest).norm() < 1e-9, "{:?}", last.q);
    assert!(last.platform_velocity.norm() < 1e-9 && last.qd.norm() < 1e-9);
    let moves = p
        .segments
        .iter()
        .rev()
        .take_while(|s| s.kind == SegmentKind::PlatformMove);
    assert!(
        moves.count() >= 1,
        "the plan ends with the move to the end pose"
    );
}

#[test]
fn a_plan_with_an_end_pose_ends_there_with_the_arm_at_rest() {
    for (kind, order) in [
        ("benchmark", "given"),
        ("optimized", "given"),
        ("optimized", "optimize"),
    ] {
        let mut doc = example("thesis-case1");
        doc["planner"]["kind"] = json!(kind);
        doc["planner"]["order"] = json!(order);
        doc["planner"]["max_iterations"] = json!(15);
        let end = [1.5, 1.0, -2.0];
        doc["end"] = json!({"x_m": end[0], "y_m": end[1], "theta_rad": end[2]});
        let job = job(&doc);
        let p = plan(&job, crate::shared_maps::control()).unwrap().plan;
        assert!(p.feasible, "{kind}: {}", p.feasibility.describe());
        assert_ends_at_rest(&p, &job, end);
    }
}

#[test]
fn an_end_pose_no_route_reaches_fails_naming_the_end() {
    // A closed pen of four boxes around the end pose, 0.2 m from the footprint on every
    // side (the resting arm's tool hangs about 0.1 m beyond it).
    let mut doc = example("thesis-case1");
    doc["end"] = json!({"x_m": 0.0, "y_m": 1.0, "theta_rad": 0.0});
    doc["obstacles"] = json!([
        {"center_m": [0.0, 1.7], "size_m": [1.4, 0.1, 0.6]},
        {"center_m": [0.0, 0.3], "size_m": [1.4, 0.1, 0.6]},
        {"center_m": [0.6, 1.0], "size_m": [0.1, 1.5, 0.6]},
        {"center_m": [-0.6, 1.0], "size_m": [0.1, 1.5, 0.6]}
    ]);
    doc["planner"]["clearance_m"] = json!(0.01);
    let err = plan(&job(&doc), crate::shared_maps::control()).unwrap_err();
    let failure = err.failure().unwrap();
    assert_eq!(
        serde_json::to_value(failure.kind).unwrap(),
        "end-unreachable"
    );
    let text = err.to_string();
    assert!(text.starts_with("end: "), "{text}");
    assert!(text.contains("end pose"), "{text}");
}

fn cycle_document() -> Value {
    let mut doc = example("thesis-case1");
    doc["planner"]["order"] = json!("optimize");
    doc["tasks"][0]["after"] = json!([2]);
    doc["tasks"][2]["after"] = json!([0]);
    doc
}

const CYCLE_RULE: &str = "precedence cycle: tasks[0] after tasks[2] after tasks[0]";

#[test]
fn a_cycle_makes_the_cli_exit_2_naming_the_tasks_on_it() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("job.json");
    std::fs::write(&path, cycle_document().to_string()).unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_mmplan"))
        .arg("plan")
        .arg(&path)
        .output()
        .unwrap();
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains(&format!("tasks[0].after: {CYCLE_RULE}")),
        "{err}"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_cycle_is_a_422_naming_the_tasks_on_it_and_a_chosen_order_is_served() {
    let app = common::spawn_planner_app(|_| {}).await;
    let r = app.submit(&cycle_document()).await;
    assert_eq!(r.status(), 422);
    let problem: Value = r.json().await.unwrap();
    let errors = problem["errors"].as_array().unwrap();
    assert_eq!(errors.len(), 1, "{problem}");
    assert_eq!(errors[0]["field"], "tasks[0].after");
    assert!(
        errors[0]["rule"].as_str().unwrap().starts_with(CYCLE_RULE),
        "{problem}"
    );
    // Case 1's tasks given back to front: the plan, its VDA 5050 order and its top view
    // follow the order served.
    let mut doc = example("thesis-case1");
    let tasks = doc["tasks"].as_array().unwrap().clone();
    doc["tasks"] = json!([tasks[1], tasks[2], tasks[0]]);
    doc["planner"]["order"] = json!("optimize");
    let id = app.submit_ok(&doc).await;
    let end = app.wait_for_end(&id, Duration::from_secs(120)).await;
    assert_eq!(end["state"], "succeeded", "{end}");
    let body = app.get_json(&format!("/v1/jobs/{id}/plan")).await;
    let order: Vec<u64> = serde_json::from_value(body["order"].clone()).unwrap();
    assert_eq!(order, [2, 0, 1], "{}", body["order"]);
    let stops: Vec<u64> = body["stops"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["task"].as_u64().unwrap())
        .collect();
    assert_eq!(stops, order);
    let vda = app.get_json(&format!("/v1/jobs/{id}/vda5050")).await;
    let visited: Vec<String> = vda["nodes"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|n| n["nodeDescription"].as_str())
        .filter(|d| d.starts_with("stop of task"))
        .map(str::to_string)
        .collect();
    assert_eq!(
        visited,
        ["stop of task 2", "stop of task 0", "stop of task 1"]
    );
    let svg = app
        .get_text(&format!("/v1/jobs/{id}/plots/top-view.svg"))
        .await;
    assert!(
        svg.contains("T3 #1") && svg.contains("T1 #2"),
        "task labels name the visit"
    );
}
