//! The dashboard in a real browser: headless Chromium loads `GET /` from a test server with
//! a finished job, the DOM it dumps has the job's row and a loaded SVG plot, and a
//! screenshot is saved to `target/dashboard.png`.
//!
//! Needs `/usr/bin/chromium` (Debian's `chromium` package); without it the test fails.

use crate::common;

use common::auth::{READER, spawn_app_with_tokens};
use common::{TestApp, spawn_planner_app};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::time::Duration;

const CHROMIUM: &str = "/usr/bin/chromium";

fn chromium_present() {
    assert!(
        Path::new(CHROMIUM).exists(),
        "{CHROMIUM} is missing: this test drives a real browser; install it with \
         `apt-get install -y chromium` (Debian's chromium package)"
    );
}

/// Run headless Chromium on `url` with `extra` flags; returns its stdout.
async fn chromium(url: &str, extra: &[String]) -> String {
    let profile = tempfile::tempdir().unwrap();
    let mut command = tokio::process::Command::new(CHROMIUM);
    command
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--disable-dev-shm-usage",
            "--hide-scrollbars",
            "--virtual-time-budget=10000",
        ])
        .arg(format!("--user-data-dir={}", profile.path().display()))
        .args(extra)
        .arg(url)
        .kill_on_drop(true)
        .stdin(std::process::Stdio::null());
    let output = tokio::time::timeout(Duration::from_secs(90), command.output())
        .await
        .expect("chromium finished within 90 s")
        .expect("chromium started");
    assert!(
        output.status.success(),
        "chromium failed ({}): {}",
        output.status,
        String::from_utf8_lossy(&output.stderr)
    );
    String::from_utf8(output.stdout).expect("the DOM is UTF-8")
}

/// Case 1 planned with `kind` (the optimizer with a small budget) to success.
async fn finished_job(app: &TestApp, kind: &str) -> String {
    let path = format!("{}/examples/thesis-case1.json", env!("CARGO_MANIFEST_DIR"));
    let mut doc: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    doc["planner"]["kind"] = kind.into();
    doc["planner"]["max_iterations"] = 10.into();
    let id = app.submit_ok(&doc).await;
    let end = app.wait_for_end(&id, Duration::from_secs(120)).await;
    assert_eq!(end["state"], "succeeded", "{end}");
    id
}

/// The start tag of the first element whose start tag contains `marker`.
fn tag_with<'a>(dom: &'a str, marker: &str) -> Option<&'a str> {
    let at = dom.find(marker)?;
    let start = dom[..at].rfind('<')?;
    let end = at + dom[at..].find('>')?;
    Some(&dom[start..=end])
}

fn screenshot_path() -> PathBuf {
    // CARGO_TARGET_TMPDIR is <target>/tmp.
    Path::new(env!("CARGO_TARGET_TMPDIR"))
        .parent()
        .expect("the target directory")
        .join("dashboard.png")
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn headless_chromium_shows_the_job_list_and_a_plot_and_saves_a_screenshot() {
    chromium_present();
    let app = spawn_planner_app(|_| {}).await;
    let benchmark = finished_job(&app, "benchmark").await;
    let id = finished_job(&app, "optimized").await;
    let url = app.url("/");

    let dom = chromium(&url, &["--dump-dom".to_string()]).await;
    for job in [&benchmark, &id] {
        let row = tag_with(&dom, &format!("data-job-id=\"{job}\""))
            .unwrap_or_else(|| panic!("no row of job {job} in the DOM:\n{dom}"));
        assert!(
            row.starts_with("<tr") && row.contains("data-state=\"succeeded\""),
            "{row}"
        );
    }
    // The newest succeeded job is shown with its plots, each loaded into its <img>.
    assert!(
        dom.contains(&format!("Job {id}")),
        "the job's page is shown"
    );
    for name in [
        "top-view.svg",
        "energy.svg",
        "motion.svg",
        "convergence.svg",
    ] {
        let plot = tag_with(&dom, &format!("data-plot=\"{name}\""))
            .unwrap_or_else(|| panic!("no {name} plot in the DOM:\n{dom}"));
        assert!(plot.starts_with("<img"), "{plot}");
        assert!(
            plot.contains("data-loaded=\"true\""),
            "{name} did not load: {plot}"
        );
        assert!(plot.contains("src=\"blob:"), "{plot}");
    }
    assert!(
        dom.contains("succeeded jobs"),
        "the fleet metrics are shown"
    );

    let png = screenshot_path();
    let _ = std::fs::remove_file(&png);
    chromium(
        &format!("{url}#{id}"),
        &[
            format!("--screenshot={}", png.display()),
            "--window-size=1280,900".to_string(),
        ],
    )
    .await;
    let bytes = std::fs::read(&png).expect("chromium wrote the screenshot");
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "a PNG file");
    let width = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
    let height = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
    assert_eq!((width, height), (1280, 900));
    assert!(
        bytes.len() > 30_000,
        "a {} byte screenshot is too small to show the page",
        bytes.len()
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_page_is_public_with_access_control_on_and_allows_only_its_own_code() {
    let app = spawn_app_with_tokens(&[READER], |_| {}).await;
    let r = app.client.get(app.url("/")).send().await.unwrap();
    assert_eq!(r.status(), 200);
    assert_eq!(r.headers()["content-type"], "text/html; charset=utf-8");
    let csp = r.headers()["content-security-policy"]
        .to_str()
        .unwrap()
        .to_owned();
    assert!(csp.starts_with("default-src 'none'"), "{csp}");
    assert!(
        csp.contains("script-src 'sha256-") && !csp.contains("unsafe-inline"),
        "{csp}"
    );
    let page = r.text().await.unwrap();
    assert!(page.contains("Authorization") && page.contains("sessionStorage"));
    // What the page fetches still needs the token.
    assert_eq!(
        app.client
            .get(app.url("/v1/jobs"))
            .send()
            .await
            .unwrap()
            .status(),
        401
    );
    assert_eq!(app.get_as(&READER, "/v1/jobs").await.status(), 200);
}
