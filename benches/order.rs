//! The task order as a decision on generated plant layouts:
//! `cargo bench --bench order -- [--jobs N] [--threads N] [--big-tasks N]`.
//!
//! From the layouts of tests/support/layouts.rs with 8 to 12 tasks, each layout's tasks are
//! put in the order along the walls (counter-clockwise or clockwise round the room, from the
//! task nearest the start, whichever drives less: the order a planner of the plant would
//! write down, "generated"), then shuffled (seeded), and the shuffled document is planned
//! with the optimizer three ways: `order: "given"` (the shuffled order), `order: "optimize"`,
//! and the generated order given. Then once more with precedence pairs the shuffled order
//! keeps (each task after one earlier task with probability ⅓), given and optimized.
//! Printed: per layout the energies and wall times; the saving of "optimize" against the
//! shuffled order (median, worst) and how much worse than the generated order it is at
//! most; the same with precedence; the wall time of "optimize" against "given". Last, a
//! room with `--big-tasks` tasks along its walls, shuffled, planned both ways (wall time).

#[path = "../tests/support/layouts.rs"]
#[allow(dead_code)]
mod layouts;

#[path = "../tests/support/shared_maps.rs"]
mod shared_maps;
use clap::Parser;
use layouts::{CLEARANCE_M, Draw, Wall, layout};
use mmplan::job::{Job, JobLimits};
use mmplan::planning::PlanResult;
use serde_json::{Value, json};
use std::fmt::Write as _;
use std::process::ExitCode;
use std::time::Instant;

#[derive(Debug, Clone, Parser)]
#[command(name = "order", about = "Optimized task order against given orders")]
struct BenchArgs {
    /// Layouts with 8 to 12 tasks to plan (the first N such seeds).
    #[arg(long, default_value_t = 12)]
    jobs: usize,
    /// Threads of the pool the plans run on (one plan at a time).
    #[arg(long, default_value_t = 2)]
    threads: usize,
    /// Tasks of the big room (0: skip it).
    #[arg(long, default_value_t = 64)]
    big_tasks: usize,
    /// Passed by `cargo bench`; ignored.
    #[arg(long, hide = true)]
    bench: bool,
}

/// One plan: its energy (when feasible), order and wall time.
struct Run {
    energy_j: Option<f64>,
    order: Vec<usize>,
    wall_s: f64,
    why: Option<String>,
}

fn run(doc: &Value) -> Run {
    let job = Job::from_json_str(&doc.to_string(), &JobLimits::default())
        .unwrap_or_else(|e| panic!("{e}\n{doc}"));
    let t0 = Instant::now();
    let result: Result<PlanResult, _> = mmplan::planning::plan(&job, shared_maps::control());
    let wall_s = t0.elapsed().as_secs_f64();
    match result {
        Ok(r) if r.plan.feasible => Run {
            energy_j: Some(r.plan.energy.total_j()),
            order: r.plan.order.clone(),
            wall_s,
            why: None,
        },
        Ok(r) => Run {
            energy_j: None,
            order: r.plan.order.clone(),
            wall_s,
            why: Some(r.plan.feasibility.describe()),
        },
        Err(e) => Run {
            energy_j: None,
            order: Vec::new(),
            wall_s,
            why: Some(e.to_string()),
        },
    }
}

/// Position of a task spot on the loop round the room, counter-clockwise from the room's
/// (x0, y0) corner [m].
fn perimeter_m(room: &layouts::Room, wall: Wall, along: f64) -> f64 {
    let (w, h) = (room.x1 - room.x0, room.y1 - room.y0);
    match wall {
        Wall::YMin => along,
        Wall::XMax => w + along,
        Wall::YMax => w + h + (w - along),
        Wall::XMin => 2.0 * w + h + (h - along),
    }
}

/// The tasks of `doc` in the order along the walls from the task nearest the start, in the
/// direction round the room whose straight platform path through the tasks is shorter.
fn along_the_walls(doc: &Value, positions: &[f64]) -> Vec<usize> {
    let tasks = doc["tasks"].as_array().unwrap();
    let xy = |i: usize| {
        let p = &tasks[i]["position_m"];
        (p[0].as_f64().unwrap(), p[1].as_f64().unwrap())
    };
    let start = (
        doc["start"]["x_m"].as_f64().unwrap(),
        doc["start"]["y_m"].as_f64().unwrap(),
    );
    let mut ccw: Vec<usize> = (0..tasks.len()).collect();
    ccw.sort_by(|&a, &b| positions[a].total_cmp(&positions[b]));
    let distance = |a: (f64, f64), b: (f64, f64)| (a.0 - b.0).hypot(a.1 - b.1);
    let first = (0..ccw.len())
        .min_by(|&a, &b| distance(start, xy(ccw[a])).total_cmp(&distance(start, xy(ccw[b]))))
        .unwrap();
    ccw.rotate_left(first);
    let mut cw = ccw.clone();
    cw[1..].reverse();
    let length = |o: &[usize]| {
        let mut here = start;
        o.iter()
            .map(|&i| {
                let d = distance(here, xy(i));
                here = xy(i);
                d
            })
            .sum::<f64>()
    };
    if length(&cw) < length(&ccw) { cw } else { ccw }
}

/// `doc` with its tasks in `order` (task k of the result is task `order[k]` of `doc`).
fn reordered(doc: &Value, order: &[usize]) -> Value {
    let tasks = doc["tasks"].as_array().unwrap();
    let mut out = doc.clone();
    out["tasks"] = Value::Array(order.iter().map(|&i| tasks[i].clone()).collect());
    out
}

/// A seeded permutation of `0..n`.
fn shuffled(n: usize, draw: &mut Draw) -> Vec<usize> {
    let mut p: Vec<usize> = (0..n).collect();
    for k in (1..n).rev() {
        p.swap(k, draw.below(k + 1));
    }
    p
}

/// With the planner options of the bench: the optimizer's defaults, the layouts' clearance.
fn with_order(doc: &Value, order: &str) -> Value {
    let mut out = doc.clone();
    out["planner"] = json!({ "clearance_m": CLEARANCE_M, "order": order });
    out
}

struct Row {
    seed: u64,
    tasks: usize,
    given: Run,
    optimized: Run,
    generated: Run,
    given_p: Run,
    optimized_p: Run,
}

fn layout_row(seed: u64) -> Option<Row> {
    let l = layout(seed);
    let n = l.document.tasks.len();
    if n < 8 {
        return None;
    }
    let doc = serde_json::to_value(&l.document).unwrap();
    let positions: Vec<f64> = l
        .spots
        .iter()
        .map(|s| perimeter_m(&l.room, s.wall, s.along_m))
        .collect();
    let generated = reordered(&doc, &along_the_walls(&doc, &positions));
    let mut draw = Draw::new(seed ^ 0x5eed);
    let shuffled_doc = reordered(&generated, &shuffled(n, &mut draw));
    let mut with_precedence = shuffled_doc.clone();
    for i in 1..n {
        if draw.chance(1.0 / 3.0) {
            with_precedence["tasks"][i]["after"] = json!([draw.below(i)]);
        }
    }
    Some(Row {
        seed,
        tasks: n,
        given: run(&with_order(&shuffled_doc, "given")),
        optimized: run(&with_order(&shuffled_doc, "optimize")),
        generated: run(&with_order(&generated, "given")),
        given_p: run(&with_order(&with_precedence, "given")),
        optimized_p: run(&with_order(&with_precedence, "optimize")),
    })
}

/// `p`-quantile (nearest rank) of sorted `v`.
fn quantile(v: &[f64], p: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let k = ((p * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1;
    v[k]
}

fn sorted(mut v: Vec<f64>) -> Vec<f64> {
    v.sort_by(f64::total_cmp);
    v
}

fn energy(r: &Run) -> String {
    r.energy_j
        .map_or_else(|| "   --   ".into(), |e| format!("{e:8.1}"))
}

/// A room with `n` tasks spread evenly along its four walls (1 m clear of the corners),
/// shuffled, no obstacles, the end pose at the start.
fn big_room(n: usize) -> Value {
    let (w, h) = (16.0, 10.0);
    let (lw, lh) = (w - 2.0, h - 2.0);
    let usable = 2.0 * (lw + lh);
    let half_pi = std::f64::consts::FRAC_PI_2;
    let mut tasks = Vec::with_capacity(n);
    for k in 0..n {
        let p = (k as f64 + 0.5) / n as f64 * usable;
        let (x, y, heading) = if p < lw {
            (1.0 + p, -0.05, -half_pi)
        } else if p < lw + lh {
            (w + 0.05, 1.0 + (p - lw), 0.0)
        } else if p < 2.0 * lw + lh {
            (w - 1.0 - (p - lw - lh), h + 0.05, half_pi)
        } else {
            (-0.05, h - 1.0 - (p - 2.0 * lw - lh), std::f64::consts::PI)
        };
        tasks.push(json!({ "position_m": [x, y, 0.7], "heading_rad": heading }));
    }
    let mut draw = Draw::new(64);
    let order = shuffled(n, &mut draw);
    json!({
        "workspace": { "x_min_m": 0.0, "x_max_m": w, "y_min_m": 0.0, "y_max_m": h,
                       "wall_height_m": 0.5 },
        "start": { "x_m": w / 2.0, "y_m": h / 2.0, "theta_rad": 0.0 },
        "tasks": order.iter().map(|&k| tasks[k].clone()).collect::<Vec<_>>(),
        "end": { "x_m": w / 2.0, "y_m": h / 2.0, "theta_rad": 0.0 },
    })
}

fn bench(args: &BenchArgs) -> Result<String, String> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads)
        .build()
        .map_err(|e| e.to_string())?;
    let t0 = Instant::now();
    let mut rows = Vec::new();
    let mut seed = 0;
    while rows.len() < args.jobs && seed < 10_000 {
        if let Some(row) = pool.install(|| layout_row(seed)) {
            eprintln!(
                "seed {seed}: {} tasks, {:.0} s so far",
                row.tasks,
                t0.elapsed().as_secs_f64()
            );
            rows.push(row);
        }
        seed += 1;
    }
    let mut s = String::new();
    let _ = writeln!(
        s,
        "order: {} layouts with 8-12 tasks, optimizer defaults, clearance {CLEARANCE_M} m, {} \
         threads, {:.0} s",
        rows.len(),
        args.threads,
        t0.elapsed().as_secs_f64()
    );
    let _ = writeln!(
        s,
        "\n seed tasks | given [J]  optimize  generated | saving  vs gen | prec: given  \
         optimize saving | wall given  opt  ratio"
    );
    let (mut saving, mut vs_generated, mut saving_p, mut ratio) = (vec![], vec![], vec![], vec![]);
    for r in &rows {
        let pct = |a: Option<f64>, b: Option<f64>| a.zip(b).map(|(a, b)| 1.0 - b / a);
        let sv = pct(r.given.energy_j, r.optimized.energy_j);
        let vg = pct(r.generated.energy_j, r.optimized.energy_j).map(|x| -x);
        let sp = pct(r.given_p.energy_j, r.optimized_p.energy_j);
        saving.extend(sv);
        vs_generated.extend(vg);
        saving_p.extend(sp);
        let q = r.optimized.wall_s / r.given.wall_s;
        ratio.push(q);
        let show =
            |x: Option<f64>| x.map_or_else(|| "   -- ".into(), |x| format!("{:6.1}%", 100.0 * x));
        let _ = writeln!(
            s,
            " {:4} {:5} | {} {} {} | {} {} | {} {} {} | {:6.2} {:6.2} {:5.2}",
            r.seed,
            r.tasks,
            energy(&r.given),
            energy(&r.optimized),
            energy(&r.generated),
            show(sv),
            show(vg),
            energy(&r.given_p),
            energy(&r.optimized_p),
            show(sp),
            r.given.wall_s,
            r.optimized.wall_s,
            q
        );
        for (what, run) in [
            ("given", &r.given),
            ("optimize", &r.optimized),
            ("generated", &r.generated),
            ("given with precedence", &r.given_p),
            ("optimize with precedence", &r.optimized_p),
        ] {
            if let Some(why) = &run.why {
                let _ = writeln!(s, "      {what}: not planned: {why}");
            }
        }
        let _ = writeln!(s, "      optimized order {:?}", r.optimized.order);
    }
    let summary = |v: &[f64]| {
        let v = sorted(v.to_vec());
        format!(
            "n {}, median {:.1} %, worst {:.1} %, best {:.1} %",
            v.len(),
            100.0 * quantile(&v, 0.5),
            100.0 * v.first().copied().unwrap_or(f64::NAN),
            100.0 * v.last().copied().unwrap_or(f64::NAN)
        )
    };
    let _ = writeln!(
        s,
        "\nsaving of optimize against the shuffled order: {}",
        summary(&saving)
    );
    let worse = sorted(vs_generated.clone());
    let _ = writeln!(
        s,
        "optimize against the generated order (positive: more energy): median {:.2} %, worst \
         {:.2} % (n {})",
        100.0 * quantile(&worse, 0.5),
        100.0 * worse.last().copied().unwrap_or(f64::NAN),
        worse.len()
    );
    let _ = writeln!(
        s,
        "with precedence, saving against the shuffled order: {}",
        summary(&saving_p)
    );
    let ratio = sorted(ratio);
    let _ = writeln!(
        s,
        "wall time optimize / given: median {:.2}, max {:.2}",
        quantile(&ratio, 0.5),
        ratio.last().copied().unwrap_or(f64::NAN)
    );
    if args.big_tasks > 0 {
        let doc = big_room(args.big_tasks);
        let given = pool.install(|| run(&with_order(&doc, "given")));
        let optimized = pool.install(|| run(&with_order(&doc, "optimize")));
        let _ = writeln!(
            s,
            "\n{} tasks shuffled along the walls of a 16 x 10 m room, back to the start: given \
             {} J in {:.1} s, optimize {} J in {:.1} s ({} threads)",
            args.big_tasks,
            energy(&given).trim(),
            given.wall_s,
            energy(&optimized).trim(),
            optimized.wall_s,
            args.threads
        );
        for (what, run) in [("given", &given), ("optimize", &optimized)] {
            if let Some(why) = &run.why {
                let _ = writeln!(s, "  {what}: not planned: {why}");
            }
        }
    }
    Ok(s)
}

fn main() -> ExitCode {
    match bench(&BenchArgs::parse()) {
        Ok(report) => {
            print!("{report}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("order benchmark: {e}");
            ExitCode::from(2)
        }
    }
}
