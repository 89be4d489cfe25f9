//! A real service process: the `demo-server` example (`tests/support/demo_server.rs`, the
//! service of `mmplan serve` with the demo engine: jobs sleep `iterations × iteration_ms`,
//! deterministic results) as a child process, with its JSON logs captured line by line.

use serde_json::Value;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::OnceLock;
use std::sync::mpsc::Receiver;
use std::time::{Duration, Instant};

/// The `demo-server` executable, where cargo puts examples of the profile this test was built
/// with: `target/<profile>/deps/<test>` → `target/<profile>/examples/demo-server`. Once per
/// test process it is built or brought up to date with the cargo that runs the tests
/// (`cargo test --test NAME` does not build examples, and a stale server would test old
/// code); without cargo (a test executable run directly) an existing build is used.
pub fn demo_server() -> &'static Path {
    static PATH: OnceLock<PathBuf> = OnceLock::new();
    PATH.get_or_init(|| {
        let exe = std::env::current_exe().expect("the path of the test executable");
        let profile_dir = exe
            .parent()
            .and_then(Path::parent)
            .expect("the test executable lies in target/<profile>/deps");
        let path = profile_dir
            .join("examples")
            .join(format!("demo-server{}", std::env::consts::EXE_SUFFIX));
        // `target/debug` holds the test profile's artifacts, other directories their
        // profile's.
        let profile = match profile_dir.file_name().and_then(|n| n.to_str()) {
            Some("debug") | None => "test",
            Some(other) => other,
        };
        let build = format!("cargo build --profile {profile} --example demo-server");
        if let Some(cargo) = std::env::var_os("CARGO") {
            let mut command = Command::new(cargo);
            // Without the variables cargo sets for this test (the package's manifest, name,
            // version…): build scripts that watch them would see another environment than the
            // `cargo test` that built this test, and every crate above them would be rebuilt.
            for (name, _) in std::env::vars_os() {
                let name = name.to_string_lossy();
                let set_for_the_test = name.starts_with("CARGO_PKG_")
                    || name.starts_with("CARGO_MANIFEST_")
                    || [
                        "CARGO_CRATE_NAME",
                        "CARGO_BIN_NAME",
                        "CARGO_PRIMARY_PACKAGE",
                        "CARGO_TARGET_TMPDIR",
                        "OUT_DIR",
                    ]
                    .contains(&name.as_ref());
                if set_for_the_test {
                    command.env_remove(name.as_ref());
                }
            }
            let output = command
                .args(["build", "--profile", profile, "--example", "demo-server"])
                .current_dir(env!("CARGO_MANIFEST_DIR"))
                .env("CARGO_TARGET_DIR", profile_dir.parent().unwrap())
                .stdin(Stdio::null())
                .output()
                .unwrap_or_else(|e| panic!("`{build}` does not start: {e}"));
            assert!(
                output.status.success(),
                "`{build}` failed:\n{}",
                String::from_utf8_lossy(&output.stderr)
            );
        }
        assert!(
            path.is_file(),
            "the test server {} is missing: build it with `{build}`",
            path.display()
        );
        path
    })
}

pub struct ServerProcess {
    pub child: Child,
    /// `http://127.0.0.1:PORT`
    pub base: String,
    pub log: Receiver<String>,
}

impl Drop for ServerProcess {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl ServerProcess {
    /// Start the demo server on a free loopback port against `database_url` and wait for its
    /// "listening" log line. `extra` are further `serve` options (replacing the defaults of
    /// the same flags).
    pub fn start(database_url: &str, extra: &[&str]) -> ServerProcess {
        let mut args: Vec<&str> = vec!["--listen", "127.0.0.1:0"];
        let defaults = [
            ("--worker-threads", "2"),
            ("--concurrent-jobs", "2"),
            ("--log-format", "json"),
            ("--drain-seconds", "2"),
            // The tests poll job states faster than the default per-client rate limit.
            ("--rate-limit-per-minute", "0"),
        ];
        for (flag, value) in defaults {
            if !extra.contains(&flag) {
                args.extend([flag, value]);
            }
        }
        args.extend(extra);
        let mut child = Command::new(demo_server())
            .args(&args)
            .arg("--database-url")
            .arg(database_url)
            .env("RUST_LOG", "info")
            .stderr(Stdio::piped())
            .stdout(Stdio::null())
            .spawn()
            .expect("the demo server starts");
        let stderr = child.stderr.take().unwrap();
        let (tx, rx) = std::sync::mpsc::channel();
        let mut server = ServerProcess {
            child,
            base: String::new(),
            log: rx,
        };
        std::thread::spawn(move || {
            for line in BufReader::new(stderr).lines().map_while(Result::ok) {
                let _ = tx.send(line);
            }
        });
        let deadline = Instant::now() + Duration::from_secs(60);
        loop {
            let line = server
                .log
                .recv_timeout(deadline.saturating_duration_since(Instant::now()))
                .expect("the server logs its address");
            let Ok(entry) = serde_json::from_str::<Value>(&line) else {
                continue;
            };
            if entry["fields"]["message"] == "mmplan service listening" {
                let address = entry["fields"]["address"].as_str().unwrap().to_owned();
                server.base = format!("http://{address}");
                return server;
            }
        }
    }

    /// SIGKILL and reap.
    pub fn kill(&mut self) {
        self.child.kill().unwrap();
        self.child.wait().unwrap();
    }

    /// Send a signal by name (`STOP`, `CONT`, `TERM`) with kill(1).
    pub fn signal(&self, name: &str) {
        let status = Command::new("kill")
            .args([&format!("-{name}"), &self.child.id().to_string()])
            .status()
            .unwrap();
        assert!(status.success(), "kill -{name}");
    }

    /// The log lines received so far, parsed (non-JSON lines skipped).
    pub fn drain_log(&self) -> Vec<Value> {
        self.log
            .try_iter()
            .filter_map(|l| serde_json::from_str(&l).ok())
            .collect()
    }
}

/// `GET {url}` as JSON.
pub async fn get_json(client: &reqwest::Client, url: &str) -> Value {
    client.get(url).send().await.unwrap().json().await.unwrap()
}

/// `GET /v1/jobs/{id}` as JSON.
pub async fn job_state(client: &reqwest::Client, base: &str, id: &str) -> Value {
    get_json(client, &format!("{base}/v1/jobs/{id}")).await
}
