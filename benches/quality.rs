//! Plan quality against a reference table kept in the repository:
//! `cargo bench --bench quality -- [OPTIONS]` (`-- --help` lists them).
//!
//! Plans the example jobs (`examples/*.json`, the six thesis cases among them) and the
//! generated plant layouts of tests/support/layouts.rs with their default planner options,
//! one job at a time on a pool of `--threads` threads (the time budget measured on that
//! pool's CPU time, as `mmplan plan` does), and compares each job's energy with the
//! `energy_j` column of `benches/reference/plan-energy.tsv`. A job more than `--tolerance`
//! (1 %) worse than its reference, or infeasible where the reference is feasible, fails the
//! comparison (exit code 1). The table's other columns — the same documents planned by other
//! builds of the planner, written with `--binary B --write-reference --column NAME` — are
//! printed beside it, with every job where one of them beats this build by more than the
//! tolerance.
//!
//! `--write-reference` writes this build's energies into the column instead of comparing
//! (regenerate on purpose, and give the reason in the commit); `--write-jobs DIR` writes the
//! job documents to DIR, so that any build's `mmplan plan DIR/<job>.json --json` plans the
//! same documents; `--binary B` plans each document with the CLI `B` instead of in-process.
//! Test code, not part of the product.

#[path = "../tests/support/layouts.rs"]
#[allow(dead_code)]
mod layouts;

#[path = "../tests/support/shared_maps.rs"]
mod shared_maps;
use clap::Parser;
use mmplan::job::{Job, JobLimits};
use mmplan::planning::JobPool;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};
use std::time::Instant;

/// Options of the benchmark.
#[derive(Debug, Clone, Parser)]
#[command(name = "quality", about = "Plan energies against the reference table")]
struct BenchArgs {
    /// Generated layouts in the job set (seeds 0..N).
    #[arg(long, default_value_t = 200)]
    layouts: u64,
    /// Only the jobs whose name contains one of these (comma-separated).
    #[arg(long, value_delimiter = ',')]
    only: Vec<String>,
    /// Threads of the pool each job is planned on (0: one per core).
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// The reference table.
    #[arg(long, default_value = "benches/reference/plan-energy.tsv")]
    reference: PathBuf,
    /// Largest relative excess over the reference energy that passes.
    #[arg(long, default_value_t = 0.01)]
    tolerance: f64,
    /// Write the energies into `--column` of the reference table instead of comparing.
    #[arg(long)]
    write_reference: bool,
    /// The column `--write-reference` writes.
    #[arg(long, default_value = REFERENCE_COLUMN)]
    column: String,
    /// Write the job documents to this folder and stop.
    #[arg(long)]
    write_jobs: Option<PathBuf>,
    /// Plan each document with this `mmplan` binary (`plan FILE --json`) instead of this build.
    #[arg(long)]
    binary: Option<PathBuf>,
    /// Passed by `cargo bench`; ignored.
    #[arg(long, hide = true)]
    bench: bool,
}

/// The column a build is compared with.
const REFERENCE_COLUMN: &str = "energy_j";
/// How a job without a feasible plan appears in the table.
const NO_PLAN: &str = "-";

/// A job of the set: its name and its document.
struct JobDoc {
    name: String,
    text: String,
}

fn job_set(args: &BenchArgs) -> Result<Vec<JobDoc>, String> {
    let examples = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&examples)
        .map_err(|e| format!("{}: {e}", examples.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    files.sort();
    let mut jobs = Vec::new();
    for path in files {
        let text =
            std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        let name = path.file_stem().unwrap_or_default().to_string_lossy();
        jobs.push(JobDoc {
            name: format!("example-{name}"),
            text,
        });
    }
    for seed in 0..args.layouts {
        jobs.push(JobDoc {
            name: format!("layout-{seed:03}"),
            text: layouts::layout(seed).json(serde_json::json!({})),
        });
    }
    jobs.retain(|j| args.only.is_empty() || args.only.iter().any(|o| j.name.contains(o)));
    Ok(jobs)
}

/// What planning one job gave: the energy of a feasible plan, else why there is none.
type Outcome = Result<f64, String>;

/// Plan `doc` on a pool of its own (`threads`), its budget on that pool's CPU time.
fn plan_here(threads: usize, doc: &JobDoc) -> Outcome {
    let job = Job::from_json_str(&doc.text, &JobLimits::default()).map_err(|e| e.to_string())?;
    let pool = JobPool::new(threads, "quality", || {}).map_err(|e| e.to_string())?;
    let result = pool
        .plan(&job, shared_maps::control())
        .map_err(|e| e.to_string())?;
    let truncated = result
        .plan
        .optimization
        .as_ref()
        .and_then(|o| o.truncated.clone());
    if let Some(why) = truncated {
        return Err(format!("cut short: {why:?}"));
    }
    if !result.plan.feasible {
        return Err(result.plan.feasibility.describe());
    }
    Ok(result.plan.energy.total_j())
}

/// Plan `doc` with the CLI `binary`, reading the energy from its `--json` summary. A build
/// that rejects a field it does not know (``malformed job document at `a.b`: unknown field``)
/// plans the document without that field: an option it has not got.
fn plan_with(binary: &Path, scratch: &Path, doc: &JobDoc) -> Outcome {
    let path = scratch.join(format!("{}.json", doc.name));
    let mut document: serde_json::Value =
        serde_json::from_str(&doc.text).map_err(|e| e.to_string())?;
    let out = loop {
        std::fs::write(&path, document.to_string())
            .map_err(|e| format!("{}: {e}", path.display()))?;
        let out = Command::new(binary)
            .arg("plan")
            .arg(&path)
            .arg("--json")
            .output()
            .map_err(|e| format!("{}: {e}", binary.display()))?;
        let stderr = String::from_utf8_lossy(&out.stderr);
        if out.status.success() {
            break out;
        }
        match unknown_field(&stderr) {
            Some(field) if remove_field(&mut document, &field) => {
                eprintln!("{}: planned without `{field}`", doc.name);
            }
            _ => return Err(stderr.trim().to_owned()),
        }
    };
    let summary: serde_json::Value =
        serde_json::from_slice(&out.stdout).map_err(|e| format!("summary: {e}"))?;
    if summary["feasible"] != serde_json::Value::Bool(true) {
        return Err(summary["infeasibility"]
            .as_str()
            .unwrap_or("infeasible")
            .to_owned());
    }
    let energy = &summary["energy_j"];
    energy
        .as_f64()
        .or_else(|| energy["total_j"].as_f64())
        .or_else(|| energy["total"].as_f64())
        .or_else(|| Some(energy["arm_j"].as_f64()? + energy["platform_j"].as_f64()?))
        .ok_or_else(|| format!("no energy in the summary: {energy}"))
}

/// The field path of ``at `a.b`: unknown field`` in a CLI's error.
fn unknown_field(stderr: &str) -> Option<String> {
    let at = stderr.find("malformed job document at `")? + "malformed job document at `".len();
    let rest = &stderr[at..];
    let path = &rest[..rest.find('`')?];
    rest.contains("unknown field").then(|| path.to_owned())
}

/// Remove the member at dotted `path` of `doc`; whether there was one.
fn remove_field(doc: &mut serde_json::Value, path: &str) -> bool {
    let mut parts: Vec<&str> = path.split('.').collect();
    let Some(last) = parts.pop() else {
        return false;
    };
    let mut node = doc;
    for p in parts {
        node = match node {
            serde_json::Value::Object(m) => match m.get_mut(p) {
                Some(v) => v,
                None => return false,
            },
            serde_json::Value::Array(a) => match p.parse::<usize>().ok().and_then(|i| a.get_mut(i))
            {
                Some(v) => v,
                None => return false,
            },
            _ => return false,
        };
    }
    node.as_object_mut()
        .is_some_and(|m| m.remove(last).is_some())
}

/// The reference table: its column names (after `job`) and per job a value per column.
#[derive(Default)]
struct Table {
    columns: Vec<String>,
    rows: BTreeMap<String, Vec<Option<f64>>>,
}

impl Table {
    fn read(path: &Path) -> Result<Table, String> {
        let Ok(text) = std::fs::read_to_string(path) else {
            return Ok(Table::default());
        };
        let mut table = Table::default();
        for line in text
            .lines()
            .filter(|l| !l.starts_with('#') && !l.is_empty())
        {
            let mut fields = line.split('\t');
            let key = fields.next().unwrap_or_default().to_owned();
            if key == "job" {
                table.columns = fields.map(str::to_owned).collect();
                continue;
            }
            let values = fields
                .map(|f| match f {
                    NO_PLAN => Ok(None),
                    f => f.parse().map(Some).map_err(|e| format!("{key}: {f}: {e}")),
                })
                .collect::<Result<Vec<_>, _>>()?;
            table.rows.insert(key, values);
        }
        Ok(table)
    }

    fn get(&self, job: &str, column: &str) -> Option<f64> {
        let c = self.columns.iter().position(|x| x == column)?;
        self.rows.get(job)?.get(c).copied().flatten()
    }

    fn has(&self, job: &str, column: &str) -> bool {
        let c = self.columns.iter().position(|x| x == column);
        c.is_some_and(|c| self.rows.get(job).is_some_and(|r| r.len() > c))
    }

    fn set(&mut self, job: &str, column: &str, value: Option<f64>) {
        let c = match self.columns.iter().position(|x| x == column) {
            Some(c) => c,
            None => {
                self.columns.push(column.to_owned());
                self.columns.len() - 1
            }
        };
        let row = self.rows.entry(job.to_owned()).or_default();
        row.resize(row.len().max(c + 1), None);
        row[c] = value;
    }

    fn write(&self, path: &Path) -> Result<(), String> {
        let mut s = String::from(
            "# Plan energies [J] of the jobs of `cargo bench --bench quality`, one column per\n\
             # build of the planner; energy_j is the one a build is compared with. `-`: no\n\
             # feasible plan. Regenerated with `-- --write-reference [--binary B --column C]`.\n",
        );
        let _ = writeln!(s, "job\t{}", self.columns.join("\t"));
        for (job, values) in &self.rows {
            let cells: Vec<String> = (0..self.columns.len())
                .map(|c| match values.get(c).copied().flatten() {
                    Some(v) => format!("{v:.3}"),
                    None => NO_PLAN.to_owned(),
                })
                .collect();
            let _ = writeln!(s, "{job}\t{}", cells.join("\t"));
        }
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        }
        std::fs::write(path, s).map_err(|e| format!("{}: {e}", path.display()))
    }
}

fn bench(args: &BenchArgs) -> Result<bool, String> {
    let jobs = job_set(args)?;
    if let Some(dir) = &args.write_jobs {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        for j in &jobs {
            let path = dir.join(format!("{}.json", j.name));
            std::fs::write(&path, &j.text).map_err(|e| format!("{}: {e}", path.display()))?;
        }
        println!("{} job documents in {}", jobs.len(), dir.display());
        return Ok(true);
    }
    let reference_path = Path::new(env!("CARGO_MANIFEST_DIR")).join(&args.reference);
    let mut table = Table::read(&reference_path)?;
    let scratch = std::env::temp_dir().join(format!("mmplan-quality-{}", std::process::id()));
    if args.binary.is_some() {
        std::fs::create_dir_all(&scratch).map_err(|e| format!("{}: {e}", scratch.display()))?;
    }
    let t0 = Instant::now();
    let mut outcomes = Vec::with_capacity(jobs.len());
    for (k, doc) in jobs.iter().enumerate() {
        let outcome = match &args.binary {
            Some(b) => plan_with(b, &scratch, doc),
            None => plan_here(args.threads, doc),
        };
        if let Err(why) = &outcome {
            eprintln!("{}: no plan: {why}", doc.name);
        }
        if (k + 1) % 20 == 0 {
            eprintln!(
                "{} of {} jobs after {:.0} s",
                k + 1,
                jobs.len(),
                t0.elapsed().as_secs_f64()
            );
        }
        outcomes.push(outcome);
    }
    let _ = std::fs::remove_dir_all(&scratch);
    if args.write_reference {
        for (doc, outcome) in jobs.iter().zip(&outcomes) {
            table.set(&doc.name, &args.column, outcome.as_ref().ok().copied());
        }
        table.write(&reference_path)?;
        println!(
            "wrote column {} of {} for {} jobs ({:.0} s)",
            args.column,
            reference_path.display(),
            jobs.len(),
            t0.elapsed().as_secs_f64()
        );
        return Ok(true);
    }
    let (report, passed) = compare(args, &table, &jobs, &outcomes);
    print!("{report}");
    println!("{:.0} s in all", t0.elapsed().as_secs_f64());
    Ok(passed)
}

/// The comparison of `outcomes` with `table`: the report and whether every job passed.
fn compare(
    args: &BenchArgs,
    table: &Table,
    jobs: &[JobDoc],
    outcomes: &[Outcome],
) -> (String, bool) {
    let others: Vec<&String> = table
        .columns
        .iter()
        .filter(|c| *c != REFERENCE_COLUMN)
        .collect();
    let mut s = String::new();
    let _ = write!(
        s,
        "{:<32} {:>10} {:>10} {:>8}",
        "job", "energy_j", "reference", "ratio"
    );
    for c in &others {
        let _ = write!(s, " {c:>12}");
    }
    s.push('\n');
    let mut worse = Vec::new();
    let mut beaten = Vec::new();
    let mut ratios = Vec::new();
    for (doc, outcome) in jobs.iter().zip(outcomes) {
        let reference = table.get(&doc.name, REFERENCE_COLUMN);
        let now = outcome.as_ref().ok().copied();
        let cell = |v: Option<f64>| v.map_or(NO_PLAN.to_owned(), |v| format!("{v:.3}"));
        let ratio = now.zip(reference).map(|(n, r)| n / r);
        let _ = write!(
            s,
            "{:<32} {:>10} {:>10} {:>8}",
            doc.name,
            cell(now),
            cell(reference),
            ratio.map_or(NO_PLAN.to_owned(), |r| format!("{r:.4}"))
        );
        for c in &others {
            let v = table.get(&doc.name, c);
            let _ = write!(s, " {:>12}", cell(v));
            if let (Some(v), Some(n)) = (v, now)
                && v < n * (1.0 - args.tolerance)
            {
                beaten.push(format!("{} ({c} {v:.3} J against {n:.3} J)", doc.name));
            }
        }
        s.push('\n');
        ratios.extend(ratio);
        match (now, reference) {
            (Some(n), Some(r)) if n > r * (1.0 + args.tolerance) => {
                worse.push(format!("{}: {n:.3} J against {r:.3} J", doc.name));
            }
            (None, Some(r)) => worse.push(format!(
                "{}: no plan ({}) against {r:.3} J",
                doc.name,
                outcome.as_ref().err().map_or("", String::as_str)
            )),
            (_, None) if !table.has(&doc.name, REFERENCE_COLUMN) => {
                worse.push(format!("{}: not in the reference table", doc.name));
            }
            _ => {}
        }
    }
    ratios.sort_by(f64::total_cmp);
    if let (Some(lo), Some(hi)) = (ratios.first(), ratios.last()) {
        let _ = writeln!(
            s,
            "energy / reference over {} jobs: min {lo:.4}, median {:.4}, max {hi:.4}",
            ratios.len(),
            ratios[ratios.len() / 2]
        );
    }
    let _ = writeln!(
        s,
        "jobs where another column is more than {:.1} % lower: {}",
        100.0 * args.tolerance,
        beaten.len()
    );
    for b in &beaten {
        let _ = writeln!(s, "  {b}");
    }
    let _ = writeln!(
        s,
        "jobs more than {:.1} % worse than the reference: {}",
        100.0 * args.tolerance,
        worse.len()
    );
    for w in &worse {
        let _ = writeln!(s, "  {w}");
    }
    (s, worse.is_empty())
}

fn main() -> ExitCode {
    let args = BenchArgs::parse();
    match bench(&args) {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::FAILURE,
        Err(e) => {
            eprintln!("quality: {e}");
            ExitCode::from(2)
        }
    }
}
