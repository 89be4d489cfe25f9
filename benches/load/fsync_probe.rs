//! How long the disk takes to make a small append durable: the floor under every accepted
//! `POST /v1/jobs`, whose SQLite commit (`synchronous=FULL`, WAL) waits for one such sync.
//! Measured in a scratch file in the directory the service's database goes to.

use std::io::Write;
use std::path::Path;
use std::time::Instant;

/// Latency percentiles of `samples` syncs of a 4 kB append [ms].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct FsyncLatency {
    pub samples: usize,
    pub p50_ms: f64,
    pub p99_ms: f64,
    pub max_ms: f64,
}

/// Append 4 kB and `sync_data` it, `samples` times, in a scratch file under `dir`.
pub fn probe(dir: &Path, samples: usize) -> std::io::Result<FsyncLatency> {
    let scratch = tempfile::Builder::new()
        .prefix("mmplan-fsync-probe-")
        .tempfile_in(dir)?;
    let mut file = scratch.as_file();
    let block = [0x5au8; 4096];
    let mut ms = Vec::with_capacity(samples);
    for _ in 0..samples.max(1) {
        let started = Instant::now();
        file.write_all(&block)?;
        file.sync_data()?;
        ms.push(started.elapsed().as_secs_f64() * 1e3);
    }
    ms.sort_by(f64::total_cmp);
    let rank = |q: f64| ms[((q * ms.len() as f64).ceil() as usize).clamp(1, ms.len()) - 1];
    Ok(FsyncLatency {
        samples: ms.len(),
        p50_ms: rank(0.50),
        p99_ms: rank(0.99),
        max_ms: ms[ms.len() - 1],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_probe_reports_ordered_percentiles_of_every_sample() {
        let dir = tempfile::tempdir().unwrap();
        let l = probe(dir.path(), 5).unwrap();
        assert_eq!(l.samples, 5);
        assert!(
            0.0 <= l.p50_ms && l.p50_ms <= l.p99_ms && l.p99_ms <= l.max_ms,
            "{l:?}"
        );
        assert_eq!(
            std::fs::read_dir(dir.path()).unwrap().count(),
            0,
            "scratch removed"
        );
    }
}
