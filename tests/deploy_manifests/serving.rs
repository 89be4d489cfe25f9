//! The real `mmplan serve` binary and the image's health-check script, run on loopback.

use super::support::*;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The real binary, stopped on drop.
pub struct Served {
    pub child: std::process::Child,
    pub address: String,
    pub log: PathBuf,
}

impl Drop for Served {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

pub fn free_loopback_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// `mmplan serve` with exactly `env` (nothing inherited), its stderr in `log`.
fn spawn(env: &BTreeMap<String, String>, log: &Path) -> std::process::Child {
    Command::new(env!("CARGO_BIN_EXE_mmplan"))
        .arg("serve")
        .env_clear()
        .envs(env)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(log).unwrap())
        .spawn()
        .expect("mmplan serve starts")
}

/// Start `mmplan serve` with exactly `env` (nothing inherited) and wait until /livez answers.
pub async fn serve(place: &str, env: &BTreeMap<String, String>, dir: &Path) -> Served {
    let log = dir.join("serve.log");
    let child = spawn(env, &log);
    let mut served = Served {
        child,
        address: env["MMPLAN_LISTEN"].clone(),
        log,
    };
    let client = reqwest::Client::new();
    let deadline = Instant::now() + Duration::from_secs(60);
    loop {
        if let Some(status) = served.child.try_wait().unwrap() {
            let log = std::fs::read_to_string(&served.log).unwrap_or_default();
            panic!("{place}: mmplan serve exited ({status}) with its environment:\n{log}");
        }
        let url = format!("http://{}/livez", served.address);
        if let Ok(r) = client.get(&url).send().await
            && r.status() == 200
        {
            return served;
        }
        assert!(Instant::now() < deadline, "{place}: /livez never answered");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

pub fn healthcheck(listen: &str) -> std::process::ExitStatus {
    Command::new("bash")
        .arg(root().join("docker/healthcheck.sh"))
        .env_clear()
        .env("MMPLAN_LISTEN", listen)
        .stderr(Stdio::null())
        .status()
        .expect("bash runs the health check")
}
