//! The real `mmplan serve` binary as a child process, with the test-only demo engine
//! (`MMPLAN_TEST_ENGINE=1`: jobs sleep `iterations × iteration_ms`, deterministic results)
//! and JSON logs captured line by line.

use serde_json::Value;
use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc::Receiver;
use std::time::{Duration, Instant};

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
    /// Start the binary on a free loopback port against `database_url` and wait for its
    /// "listening" log line. `extra` are further `serve` options (replacing the defaults of
    /// the same flags).
    pub fn start(database_url: &str, extra: &[&str]) -> ServerProcess {
        let mut args: Vec<&str> = vec!["serve", "--listen", "127.0.0.1:0"];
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
        let mut child = Command::new(env!("CARGO_BIN_EXE_mmplan"))
            .args(&args)
            .arg("--database-url")
            .arg(database_url)
            .env("MMPLAN_TEST_ENGINE", "1")
            .env("RUST_LOG", "info")
            .stderr(Stdio::piped())
            .stdout(Stdio::null())
            .spawn()
            .expect("the mmplan binary starts");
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
