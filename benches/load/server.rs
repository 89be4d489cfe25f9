//! The service under test: the real `mmplan serve` binary started on a free loopback port
//! with a fresh SQLite file in a temporary directory, and stopped (SIGTERM, then SIGKILL after
//! [`STOP_GRACE`]) when the guard is dropped — on success, on error and on panic alike.

use super::LoadError;
use std::net::{Ipv4Addr, SocketAddr, TcpListener};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// Time the service gets to exit after SIGTERM before it is killed.
pub const STOP_GRACE: Duration = Duration::from_secs(25);
/// Time the service gets to answer `/readyz` after it is started.
const READY_TIMEOUT: Duration = Duration::from_secs(30);

/// Options passed to `mmplan serve`.
#[derive(Debug, Clone)]
pub struct ServerOptions {
    /// The `mmplan` binary.
    pub binary: PathBuf,
    /// `--worker-threads` (0: one per core).
    pub worker_threads: usize,
    /// `--queue-capacity`: the open-loop POST scenario must not fill the queue.
    pub queue_capacity: u64,
    /// `--concurrent-jobs` (`None`: the service's default; `Some(0)`: nothing is planned).
    pub concurrent_jobs: Option<usize>,
}

/// A running `mmplan serve` child process; dropping it stops the process.
pub struct ServerProcess {
    child: Option<Child>,
    base_url: String,
    log_path: PathBuf,
    // Removed (with the database) after the child has exited: declared last, dropped last.
    _dir: tempfile::TempDir,
}

/// A free loopback port: bind port 0, read the port, release it.
pub fn free_loopback_port() -> Result<u16, LoadError> {
    let listener = TcpListener::bind((Ipv4Addr::LOCALHOST, 0)).map_err(LoadError::Io)?;
    Ok(listener.local_addr().map_err(LoadError::Io)?.port())
}

impl ServerProcess {
    /// Start the service and wait until `/readyz` answers 200.
    pub async fn start(options: &ServerOptions) -> Result<Self, LoadError> {
        let dir = tempfile::Builder::new()
            .prefix("mmplan-loadtest-")
            .tempdir()
            .map_err(LoadError::Io)?;
        let address = SocketAddr::from((Ipv4Addr::LOCALHOST, free_loopback_port()?));
        let log_path = dir.path().join("serve.log");
        let log = std::fs::File::create(&log_path).map_err(LoadError::Io)?;
        let database_url = format!("sqlite://{}", dir.path().join("loadtest.db").display());
        let mut command = Command::new(&options.binary);
        #[cfg(target_os = "linux")]
        {
            use std::os::unix::process::CommandExt;
            // SAFETY: the hook runs in the child between fork and exec and makes two
            // async-signal-safe system calls. The service runs at normal priority whatever
            // the generator's, and gets SIGTERM when the thread that started it (the
            // benchmark's main thread) ends, so a killed benchmark does not leave it planning
            // its queue in the background.
            unsafe {
                command.pre_exec(|| {
                    let normal = libc::setpriority(libc::PRIO_PROCESS, 0, 0) == 0;
                    if normal && libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM) == 0 {
                        Ok(())
                    } else {
                        Err(std::io::Error::last_os_error())
                    }
                });
            }
        }
        command.arg("serve");
        if let Some(n) = options.concurrent_jobs {
            command.args(["--concurrent-jobs", &n.to_string()]);
        }
        let child = command
            .args(["--listen", &address.to_string()])
            .args(["--database-url", &database_url])
            .args(["--worker-threads", &options.worker_threads.to_string()])
            .args(["--queue-capacity", &options.queue_capacity.to_string()])
            .args(["--drain-seconds", "5"])
            // The load comes from one client address; the per-client rate limit would
            // answer it with 429s instead of measuring the service.
            .args(["--rate-limit-per-minute", "0"])
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(log)
            .spawn()
            .map_err(|e| LoadError::Spawn {
                binary: options.binary.display().to_string(),
                source: e,
            })?;
        let mut server = Self {
            child: Some(child),
            base_url: format!("http://{address}"),
            log_path,
            _dir: dir,
        };
        server.wait_until_ready().await?;
        Ok(server)
    }

    pub fn base_url(&self) -> &str {
        &self.base_url
    }

    fn log_tail(&self) -> String {
        let text = std::fs::read_to_string(&self.log_path).unwrap_or_default();
        let lines: Vec<&str> = text.lines().collect();
        lines[lines.len().saturating_sub(10)..].join("\n")
    }

    async fn wait_until_ready(&mut self) -> Result<(), LoadError> {
        let client = reqwest::Client::builder()
            .timeout(Duration::from_secs(2))
            .build()
            .map_err(LoadError::Http)?;
        let url = format!("{}/readyz", self.base_url);
        let started = Instant::now();
        loop {
            if let Some(child) = self.child.as_mut()
                && let Ok(Some(status)) = child.try_wait()
            {
                self.child = None;
                return Err(LoadError::ServerExited {
                    status: status.to_string(),
                    log: self.log_tail(),
                });
            }
            if let Ok(r) = client.get(&url).send().await
                && r.status() == reqwest::StatusCode::OK
            {
                return Ok(());
            }
            if started.elapsed() > READY_TIMEOUT {
                return Err(LoadError::NotReady {
                    url,
                    waited_s: READY_TIMEOUT.as_secs_f64(),
                    log: self.log_tail(),
                });
            }
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
    }

    /// SIGTERM, wait up to [`STOP_GRACE`], then SIGKILL. Returns how the process ended.
    pub fn stop(&mut self) -> String {
        let Some(mut child) = self.child.take() else {
            return "already exited".into();
        };
        let term = Command::new("kill")
            .args(["-TERM", &child.id().to_string()])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status();
        if term.is_ok_and(|s| s.success()) {
            let deadline = Instant::now() + STOP_GRACE;
            while Instant::now() < deadline {
                match child.try_wait() {
                    Ok(Some(status)) => return format!("exited after SIGTERM ({status})"),
                    Ok(None) => std::thread::sleep(Duration::from_millis(50)),
                    Err(_) => break,
                }
            }
        }
        let _ = child.kill();
        let _ = child.wait();
        "killed (SIGKILL)".into()
    }
}

impl Drop for ServerProcess {
    fn drop(&mut self) {
        self.stop();
    }
}
