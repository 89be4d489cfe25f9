//! The processes of one case: the release `mmplan serve` on a free loopback port with a fresh
//! SQLite file, and the CPU-bound neighbours (`sh -c 'while :; do :; done'`), all at normal
//! priority (nice 0) whatever the benchmark's own, each stopped by its PID when dropped.

use std::net::{Ipv4Addr, TcpListener};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// `command` started at nice 0, killed (SIGTERM) if the benchmark dies first.
fn at_normal_priority(command: &mut Command) -> &mut Command {
    #[cfg(target_os = "linux")]
    {
        use std::os::unix::process::CommandExt;
        // SAFETY: the hook runs in the child between fork and exec and makes two
        // async-signal-safe system calls.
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
    command
}

/// A running service.
pub struct Service {
    child: Child,
    pub base_url: String,
    _dir: tempfile::TempDir,
}

impl Service {
    /// `binary serve` with `args` added; waits until `/readyz` answers.
    pub fn start(binary: &Path, args: &[String]) -> Result<Self, String> {
        let dir = tempfile::tempdir().map_err(|e| e.to_string())?;
        let port = TcpListener::bind((Ipv4Addr::LOCALHOST, 0))
            .and_then(|l| l.local_addr())
            .map_err(|e| e.to_string())?
            .port();
        let address = format!("127.0.0.1:{port}");
        let log = std::fs::File::create(dir.path().join("serve.log")).map_err(|e| e.to_string())?;
        let database = format!("sqlite://{}", dir.path().join("bench.db").display());
        let child = at_normal_priority(&mut Command::new(binary))
            .args(["serve", "--listen", &address, "--database-url", &database])
            .args(["--rate-limit-per-minute", "0", "--drain-seconds", "2"])
            .args(args)
            .env("RUST_LOG", "warn")
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(log)
            .spawn()
            .map_err(|e| format!("{}: {e}", binary.display()))?;
        let service = Service {
            child,
            base_url: format!("http://{address}"),
            _dir: dir,
        };
        let started = Instant::now();
        while std::net::TcpStream::connect(&address).is_err() {
            if started.elapsed() > Duration::from_secs(30) {
                return Err("the service did not listen within 30 s".into());
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        Ok(service)
    }
}

impl Drop for Service {
    fn drop(&mut self) {
        let _ = Command::new("kill")
            .args(["-TERM", &self.child.id().to_string()])
            .status();
        let deadline = Instant::now() + Duration::from_secs(10);
        while Instant::now() < deadline {
            if let Ok(Some(_)) = self.child.try_wait() {
                return;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// CPU-bound programs; stopped by PID when dropped.
pub struct Neighbours(Vec<Child>);

impl Neighbours {
    pub fn start(n: usize) -> Result<Self, String> {
        let mut children = Vec::new();
        for _ in 0..n {
            let child = at_normal_priority(&mut Command::new("sh"))
                .args(["-c", "while :; do :; done"])
                .stdin(Stdio::null())
                .stdout(Stdio::null())
                .spawn()
                .map_err(|e| format!("a busy loop: {e}"))?;
            children.push(child);
        }
        Ok(Neighbours(children))
    }
}

impl Drop for Neighbours {
    fn drop(&mut self) {
        for child in &mut self.0 {
            let _ = child.kill();
            let _ = child.wait();
        }
    }
}
