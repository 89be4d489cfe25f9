//! Storage that cannot be used is a state of the service, not an internal error: a real
//! service process (the demo server) on storage the test breaks itself — SQLite on a small
//! tmpfs that the test fills up, and a PostgreSQL server of the test's own that it stops and
//! starts again. Clients get 503 `storage-unavailable` with Retry-After within the stated
//! bound, `/readyz` fails within 1 s and recovers by itself, `/metrics` shows the state, the
//! workers back off instead of spinning, and every accepted job still succeeds.
//!
//! The tmpfs needs `mount` (root); the PostgreSQL server needs the Debian PostgreSQL 15
//! binaries under /usr/lib/postgresql/15/bin and the `postgres` OS user (to run as root).
//! Each test prints what clients got and the CPU the service used (`--nocapture`).

use crate::common;

use common::process::ServerProcess;
use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

/// A stated bound of every answer while the storage is unavailable: the pool's acquire
/// timeout (2 s) plus slack for a loaded machine.
const ANSWER_BOUND: Duration = Duration::from_millis(3500);
/// The bound of `/readyz`.
const READY_BOUND: Duration = Duration::from_millis(1000);

/// CPU time (user + system) the process has used so far [s].
fn cpu_s(pid: u32) -> f64 {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap();
    let after_name = &stat[stat.rfind(')').unwrap() + 2..];
    let fields: Vec<&str> = after_name.split(' ').collect();
    // Fields 14 and 15 of proc(5), counted from the state (field 3) here.
    let ticks: f64 = fields[11].parse::<f64>().unwrap() + fields[12].parse::<f64>().unwrap();
    let hz = Command::new("getconf").arg("CLK_TCK").output().unwrap();
    ticks
        / String::from_utf8_lossy(&hz.stdout)
            .trim()
            .parse::<f64>()
            .unwrap()
}

/// One answer: status, problem type, Retry-After and how long it took.
#[derive(Debug)]
struct Answer {
    status: u16,
    problem: String,
    retry_after: Option<String>,
    took: Duration,
}

async fn answer(request: reqwest::RequestBuilder) -> Answer {
    let started = Instant::now();
    let r = request.send().await.unwrap();
    let status = r.status().as_u16();
    let retry_after = r
        .headers()
        .get("retry-after")
        .map(|v| v.to_str().unwrap().to_owned());
    let body: Value = r.json().await.unwrap_or(Value::Null);
    Answer {
        status,
        problem: body["type"].as_str().unwrap_or("").to_owned(),
        retry_after,
        took: started.elapsed(),
    }
}

/// A demo job that runs `iterations × 100 ms`.
fn demo_job(iterations: u32) -> Value {
    json!({ "tasks": [{ "x_m": 1.0, "y_m": 1.0 }], "iterations": iterations, "iteration_ms": 100 })
}

async fn submit(client: &reqwest::Client, base: &str, iterations: u32) -> (Answer, Option<String>) {
    let started = Instant::now();
    let r = client
        .post(format!("{base}/v1/jobs"))
        .json(&demo_job(iterations))
        .send()
        .await
        .unwrap();
    let status = r.status().as_u16();
    let retry_after = r
        .headers()
        .get("retry-after")
        .map(|v| v.to_str().unwrap().to_owned());
    let body: Value = r.json().await.unwrap();
    let id = (status == 202).then(|| body["id"].as_str().unwrap().to_owned());
    let answer = Answer {
        status,
        problem: body["type"].as_str().unwrap_or("").to_owned(),
        retry_after,
        took: started.elapsed(),
    };
    (answer, id)
}

/// The value of metric `name` (the first sample whose line starts with it).
async fn metric(client: &reqwest::Client, base: &str, name: &str) -> Option<f64> {
    let text = client
        .get(format!("{base}/metrics"))
        .send()
        .await
        .ok()?
        .text()
        .await
        .ok()?;
    text.lines()
        .find(|l| l.starts_with(name))
        .and_then(|l| l.rsplit(' ').next())
        .and_then(|v| v.parse().ok())
}

/// Every answer of `answers` is a 503 `storage-unavailable` with Retry-After within `bound`.
fn assert_unavailable(what: &str, answers: &[Answer], bound: Duration) {
    for a in answers {
        assert_eq!(a.status, 503, "{what}: {a:?}");
        assert_eq!(
            a.problem, "urn:mmplan:problem:storage-unavailable",
            "{what}: {a:?}"
        );
        assert!(a.retry_after.is_some(), "{what}: {a:?}");
        assert!(a.took <= bound, "{what}: {a:?} slower than {bound:?}");
    }
}

fn report(fault: &str, what: &str, answers: &[Answer]) {
    let slowest = answers.iter().map(|a| a.took).max().unwrap_or_default();
    let mean = answers.iter().map(|a| a.took.as_secs_f64()).sum::<f64>() / answers.len() as f64;
    let first = &answers[0];
    println!(
        "MEASURED {fault}: {what}: {n} answers {status} {problem} Retry-After {retry:?}, \
         mean {mean:.3} s, slowest {slowest:.3} s",
        n = answers.len(),
        status = first.status,
        problem = first.problem,
        retry = first.retry_after,
        slowest = slowest.as_secs_f64(),
    );
}

/// Wait until every job of `ids` has ended; all must have succeeded.
async fn all_succeed(client: &reqwest::Client, base: &str, ids: &[String], within: Duration) {
    let started = Instant::now();
    for id in ids {
        loop {
            let job: Value = match client.get(format!("{base}/v1/jobs/{id}")).send().await {
                Ok(r) if r.status() == 200 => r.json().await.unwrap(),
                _ => Value::Null,
            };
            if job["state"] == "succeeded" {
                break;
            }
            assert!(
                job["state"] != "failed" && job["state"] != "cancelled",
                "accepted job {id} did not succeed: {job}"
            );
            assert!(started.elapsed() < within, "job {id} did not end: {job}");
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
    }
}

async fn wait_ready(client: &reqwest::Client, base: &str, within: Duration) -> Duration {
    let started = Instant::now();
    loop {
        if let Ok(r) = client.get(format!("{base}/readyz")).send().await
            && r.status() == 200
        {
            return started.elapsed();
        }
        assert!(started.elapsed() < within, "/readyz did not recover");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

/// A tmpfs of `size` mounted on a fresh directory, unmounted on drop.
struct Tmpfs {
    dir: tempfile::TempDir,
}

impl Tmpfs {
    fn mount(size: &str) -> Tmpfs {
        let dir = tempfile::tempdir().unwrap();
        let status = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"])
            .arg(dir.path())
            .status()
            .expect("mount runs");
        assert!(
            status.success(),
            "mount -t tmpfs failed: this test makes its own small file system and needs root"
        );
        Tmpfs { dir }
    }

    fn path(&self) -> &Path {
        self.dir.path()
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = Command::new("umount")
            .arg("-l")
            .arg(self.dir.path())
            .status();
    }
}

/// Fill the file system of `dir` with one file until it is full.
fn fill(dir: &Path) -> PathBuf {
    use std::io::Write;
    let path = dir.join("filler");
    let mut f = std::fs::File::create(&path).unwrap();
    let block = vec![0u8; 64 * 1024];
    loop {
        if f.write_all(&block).is_err() {
            break;
        }
    }
    // Also the last partial block.
    while f.write_all(&[0u8; 512]).is_ok() {}
    let _ = f.sync_all();
    path
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_full_disk_under_sqlite_answers_503_and_loses_no_accepted_job() {
    let fs = Tmpfs::mount("8m");
    let url = format!("sqlite://{}", fs.path().join("jobs.db").display());
    let server = ServerProcess::start(&url, &["--concurrent-jobs", "2"]);
    let (base, pid) = (server.base.clone(), server.child.id());
    let client = reqwest::Client::new();
    // Jobs that end during the fault (their outcomes wait for the storage), and some queued
    // behind them (their claims wait too).
    let mut accepted = Vec::new();
    let (a, id) = submit(&client, &base, 20).await;
    assert_eq!(a.status, 202);
    accepted.extend(id);
    for _ in 0..5 {
        accepted.extend(submit(&client, &base, 5).await.1);
    }
    assert_eq!(accepted.len(), 6);

    let filler = fill(fs.path());
    // Submissions until the database cannot grow any more: the WAL may still have room for
    // a few commits; each accepted one must survive.
    let mut answers = Vec::new();
    for _ in 0..2000 {
        let (a, id) = submit(&client, &base, 1).await;
        match id {
            Some(id) => accepted.push(id),
            None => {
                answers.push(a);
                break;
            }
        }
    }
    assert!(
        !answers.is_empty(),
        "the full disk never failed a submission"
    );
    let cpu_before = cpu_s(pid);
    let fault_started = Instant::now();
    for _ in 0..10 {
        answers.push(submit(&client, &base, 1).await.0);
    }
    assert_unavailable("POST /v1/jobs on a full disk", &answers, ANSWER_BOUND);
    report("full disk (SQLite)", "POST /v1/jobs", &answers);
    let ready: Vec<Answer> = answers_of(&client, &base, "/readyz", 5).await;
    assert_unavailable("/readyz on a full disk", &ready, READY_BOUND);
    report("full disk (SQLite)", "GET /readyz", &ready);
    assert_eq!(
        metric(&client, &base, "mmplan_storage_available").await,
        Some(0.0)
    );
    assert!(
        metric(&client, &base, "mmplan_storage_unavailable_total")
            .await
            .unwrap_or(0.0)
            > 0.0
    );
    // The service waits, it does not spin: over 5 s of the fault, well under a core.
    tokio::time::sleep(Duration::from_secs(5)).await;
    let cpu = cpu_s(pid) - cpu_before;
    let wall = fault_started.elapsed().as_secs_f64();
    let (claims, outcomes) = retries(&server);
    println!(
        "MEASURED full disk (SQLite): service CPU {cpu:.2} s over {wall:.1} s of the fault \
         ({:.0} % of one core); {claims} failed claims and {outcomes} failed outcome writes \
         retried with backoff meanwhile",
        100.0 * cpu / wall
    );
    assert!(cpu < 0.25 * wall, "{cpu} s of CPU in {wall} s");

    std::fs::remove_file(filler).unwrap();
    let recovered = wait_ready(&client, &base, Duration::from_secs(10)).await;
    println!(
        "MEASURED full disk (SQLite): /readyz ready {:.2} s after space was freed",
        recovered.as_secs_f64()
    );
    assert_eq!(
        metric(&client, &base, "mmplan_storage_available").await,
        Some(1.0)
    );
    let (a, id) = submit(&client, &base, 1).await;
    assert_eq!(a.status, 202, "{a:?}");
    accepted.extend(id);
    all_succeed(&client, &base, &accepted, Duration::from_secs(90)).await;
    println!(
        "MEASURED full disk (SQLite): all {} accepted jobs succeeded",
        accepted.len()
    );
}

/// Failed claims and failed outcome writes the service has logged so far.
fn retries(server: &ServerProcess) -> (usize, usize) {
    let log = server.drain_log();
    let count = |message: &str| {
        log.iter()
            .filter(|l| l["fields"]["message"] == message)
            .count()
    };
    (
        count("worker could not process a job"),
        count("outcome not stored"),
    )
}

/// `n` sequential answers of `GET path`.
async fn answers_of(client: &reqwest::Client, base: &str, path: &str, n: usize) -> Vec<Answer> {
    let mut out = Vec::new();
    for _ in 0..n {
        out.push(answer(client.get(format!("{base}{path}"))).await);
    }
    out
}

const PG_BIN: &str = "/usr/lib/postgresql/15/bin";

/// A PostgreSQL server of this test's own: its own data directory, port and socket
/// directory, run as the `postgres` OS user when the test runs as root.
struct OwnPostgres {
    dir: tempfile::TempDir,
    port: u16,
}

impl OwnPostgres {
    fn as_postgres(command: &str, args: &[&str]) -> Command {
        let program = format!("{PG_BIN}/{command}");
        let root = Command::new("id")
            .arg("-u")
            .output()
            .map(|o| o.stdout == b"0\n")
            .unwrap_or(false);
        if root {
            let mut c = Command::new("runuser");
            c.args(["-u", "postgres", "--", &program]).args(args);
            c
        } else {
            let mut c = Command::new(program);
            c.args(args);
            c
        }
    }

    fn init() -> OwnPostgres {
        let dir = tempfile::tempdir().unwrap();
        let _ = Command::new("chown")
            .args(["postgres:postgres"])
            .arg(dir.path())
            .status();
        let data = dir.path().join("data");
        let status = Self::as_postgres(
            "initdb",
            &[
                "-D",
                data.to_str().unwrap(),
                "-A",
                "trust",
                "-U",
                "postgres",
            ],
        )
        .stdout(std::process::Stdio::null())
        .status()
        .expect("initdb runs");
        assert!(status.success(), "initdb");
        let port = std::net::TcpListener::bind("127.0.0.1:0")
            .unwrap()
            .local_addr()
            .unwrap()
            .port();
        let pg = OwnPostgres { dir, port };
        pg.start();
        pg
    }

    fn ctl(&self, args: &[&str]) {
        let data = self.dir.path().join("data");
        let log = self.dir.path().join("log");
        let options = format!(
            "-p {} -k {} -c listen_addresses=127.0.0.1",
            self.port,
            self.dir.path().display()
        );
        let mut all = vec![
            "-D",
            data.to_str().unwrap(),
            "-l",
            log.to_str().unwrap(),
            "-o",
            &options,
        ];
        all.extend(args);
        let status = Self::as_postgres("pg_ctl", &all)
            .stdout(std::process::Stdio::null())
            .status()
            .expect("pg_ctl runs");
        assert!(status.success(), "pg_ctl {args:?}");
    }

    fn start(&self) {
        self.ctl(&["-w", "start"]);
    }

    fn stop(&self) {
        self.ctl(&["-w", "-m", "fast", "stop"]);
    }

    /// The server's processes: the postmaster (first line of `postmaster.pid`) and its
    /// children.
    fn pids(&self) -> Vec<u32> {
        let pid_file = self.dir.path().join("data/postmaster.pid");
        let text = std::fs::read_to_string(pid_file).unwrap();
        let main: u32 = text.lines().next().unwrap().trim().parse().unwrap();
        let mut pids = vec![main];
        for entry in std::fs::read_dir("/proc").unwrap().flatten() {
            let Ok(pid) = entry.file_name().to_string_lossy().parse::<u32>() else {
                continue;
            };
            let Ok(stat) = std::fs::read_to_string(format!("/proc/{pid}/stat")) else {
                continue;
            };
            let after_name = &stat[stat.rfind(')').unwrap() + 2..];
            if after_name.split(' ').nth(1) == Some(main.to_string().as_str()) {
                pids.push(pid);
            }
        }
        pids
    }

    /// Send `signal` (STOP, CONT) to every process of the server.
    fn signal(&self, signal: &str) {
        for pid in self.pids() {
            let _ = Command::new("kill")
                .args([&format!("-{signal}"), &pid.to_string()])
                .status();
        }
    }

    fn url(&self) -> String {
        format!("postgres://postgres@127.0.0.1:{}/postgres", self.port)
    }
}

impl Drop for OwnPostgres {
    fn drop(&mut self) {
        let data = self.dir.path().join("data");
        let _ = Self::as_postgres(
            "pg_ctl",
            &["-D", data.to_str().unwrap(), "-m", "immediate", "stop"],
        )
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .status();
    }
}

/// PostgreSQL stopped for `outage` while a job runs and others are queued.
async fn postgres_outage(outage: Duration) {
    let pg = OwnPostgres::init();
    let server = ServerProcess::start(&pg.url(), &["--concurrent-jobs", "1"]);
    let (base, pid) = (server.base.clone(), server.child.id());
    let client = reqwest::Client::new();
    let mut accepted = Vec::new();
    accepted.extend(submit(&client, &base, 40).await.1);
    for _ in 0..3 {
        accepted.extend(submit(&client, &base, 1).await.1);
    }
    assert_eq!(accepted.len(), 4);
    let fault = format!("PostgreSQL down {} s", outage.as_secs());

    pg.stop();
    let stopped = Instant::now();
    let cpu_before = cpu_s(pid);
    let mut posts = Vec::new();
    let mut gets = Vec::new();
    let mut ready = Vec::new();
    let id = accepted[0].clone();
    // Clients keep asking through the outage.
    while stopped.elapsed() + ANSWER_BOUND < outage {
        posts.push(submit(&client, &base, 1).await.0);
        gets.push(answer(client.get(format!("{base}/v1/jobs/{id}"))).await);
        ready.push(answer(client.get(format!("{base}/readyz"))).await);
    }
    let cpu = cpu_s(pid) - cpu_before;
    let wall = stopped.elapsed().as_secs_f64();
    let (claims, outcomes) = retries(&server);
    assert_unavailable(&format!("{fault}: POST /v1/jobs"), &posts, ANSWER_BOUND);
    assert_unavailable(
        &format!("{fault}: GET /v1/jobs/{{id}}"),
        &gets,
        ANSWER_BOUND,
    );
    assert_unavailable(&format!("{fault}: GET /readyz"), &ready, READY_BOUND);
    report(&fault, "POST /v1/jobs", &posts);
    report(&fault, "GET /v1/jobs/{id}", &gets);
    report(&fault, "GET /readyz", &ready);
    assert_eq!(
        metric(&client, &base, "mmplan_storage_available").await,
        Some(0.0)
    );
    println!(
        "MEASURED {fault}: service CPU {cpu:.2} s over {wall:.1} s of the outage \
         ({:.0} % of one core) while clients kept asking; {claims} failed claims and \
         {outcomes} failed outcome writes retried with backoff meanwhile",
        100.0 * cpu / wall
    );
    assert!(cpu < 0.25 * wall, "{cpu} s of CPU in {wall} s");
    tokio::time::sleep(outage.saturating_sub(stopped.elapsed())).await;

    pg.start();
    let recovered = wait_ready(&client, &base, Duration::from_secs(15)).await;
    println!(
        "MEASURED {fault}: /readyz ready {:.2} s after PostgreSQL was back",
        recovered.as_secs_f64()
    );
    let (a, id) = submit(&client, &base, 1).await;
    assert_eq!(a.status, 202, "{a:?}");
    accepted.extend(id);
    all_succeed(&client, &base, &accepted, Duration::from_secs(120)).await;
    println!(
        "MEASURED {fault}: all {} accepted jobs succeeded",
        accepted.len()
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn postgres_down_for_a_few_seconds_answers_503_and_loses_no_accepted_job() {
    postgres_outage(Duration::from_secs(8)).await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn postgres_down_for_longer_than_a_lease_answers_503_and_loses_no_accepted_job() {
    postgres_outage(Duration::from_secs(40)).await;
}

/// A database that accepts nothing and answers nothing (every PostgreSQL process stopped with
/// SIGSTOP): `/readyz` and `/metrics` answer within their bound, requests that need the
/// database 503 within the pool's acquire timeout, and readiness returns after SIGCONT.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_postgres_that_stops_answering_fails_readiness_within_a_second() {
    let pg = OwnPostgres::init();
    let server = ServerProcess::start(&pg.url(), &["--concurrent-jobs", "1"]);
    let base = server.base.clone();
    let client = reqwest::Client::builder()
        .timeout(Duration::from_secs(10))
        .build()
        .unwrap();
    let (_, id) = submit(&client, &base, 1).await;
    let id = id.unwrap();
    let pid = server.child.id();
    pg.signal("STOP");
    let (stopped, cpu_before) = (Instant::now(), cpu_s(pid));
    let fault = "PostgreSQL paused (SIGSTOP)";
    let ready = answers_of(&client, &base, "/readyz", 3).await;
    assert_unavailable(&format!("{fault}: GET /readyz"), &ready, READY_BOUND);
    report(fault, "GET /readyz", &ready);
    let started = Instant::now();
    let metrics = client.get(format!("{base}/metrics")).send().await.unwrap();
    assert_eq!(metrics.status(), 200);
    assert!(started.elapsed() <= READY_BOUND + Duration::from_millis(200));
    // The pool checks a connection before handing it out, within its acquire timeout.
    let mut gets = Vec::new();
    for _ in 0..3 {
        gets.push(answer(client.get(format!("{base}/v1/jobs/{id}"))).await);
    }
    assert_unavailable(
        &format!("{fault}: GET /v1/jobs/{{id}}"),
        &gets,
        ANSWER_BOUND,
    );
    report(fault, "GET /v1/jobs/{id}", &gets);
    let (cpu, wall) = (cpu_s(pid) - cpu_before, stopped.elapsed().as_secs_f64());
    println!(
        "MEASURED {fault}: service CPU {cpu:.2} s over {wall:.1} s of the pause ({:.0} % of one core)",
        100.0 * cpu / wall
    );
    assert!(cpu < 0.25 * wall, "{cpu} s of CPU in {wall} s");
    pg.signal("CONT");
    let recovered = wait_ready(&client, &base, Duration::from_secs(15)).await;
    println!(
        "MEASURED {fault}: /readyz ready {:.2} s after SIGCONT",
        recovered.as_secs_f64()
    );
}
