//! `GET /`: the dashboard, one self-contained HTML page ([`PAGE`], inline CSS and JS, no
//! external resources) that fetches `/v1/jobs`, `/v1/metrics/energy`, a job's plan and its
//! SVG plots with plain `fetch`. The page itself is public; its requests carry the bearer
//! token typed into its token field (kept in `sessionStorage`), so with access control off
//! (loopback default) it just works, and with it on it sees what the token may see.
//!
//! The Content-Security-Policy allows only the page's own inline script and style (by their
//! SHA-256), requests to this origin and images from `blob:` URLs (plots are fetched with
//! the token and shown as blobs, so `<img>` never needs credentials).

use axum::http::{HeaderValue, header};
use axum::response::{IntoResponse, Response};
use sha2::{Digest, Sha256};
use std::sync::LazyLock;

/// The dashboard page.
pub const PAGE: &str = include_str!("dashboard.html");

/// The text between the first `<tag>` and `</tag>` of the page.
fn inline(tag: &str) -> &'static str {
    let open = format!("<{tag}>");
    let close = format!("</{tag}>");
    let start = PAGE.find(&open).expect("the page has the element") + open.len();
    let end = start + PAGE[start..].find(&close).expect("the element is closed");
    &PAGE[start..end]
}

/// Standard base64 with padding (RFC 4648 §4), as CSP hash sources are written.
fn base64(bytes: &[u8]) -> String {
    use base64::Engine;
    base64::engine::general_purpose::STANDARD.encode(bytes)
}

fn hash_source(text: &str) -> String {
    format!("'sha256-{}'", base64(&Sha256::digest(text.as_bytes())))
}

/// The page's Content-Security-Policy.
pub static CONTENT_SECURITY_POLICY: LazyLock<String> = LazyLock::new(|| {
    format!(
        "default-src 'none'; script-src {}; style-src {}; img-src 'self' blob:; \
         connect-src 'self'; base-uri 'none'; form-action 'none'; frame-ancestors 'none'",
        hash_source(inline("script")),
        hash_source(inline("style")),
    )
});

/// The dashboard: recent jobs, fleet energy, a job's plots and downloads
#[utoipa::path(
    get,
    path = "/",
    operation_id = "dashboard",
    responses((
        status = 200,
        description = "One self-contained HTML page (inline CSS and JS, Content-Security-Policy); \
                       its own requests send the bearer token typed into it",
        body = String,
        content_type = "text/html",
    )),
)]
pub async fn page() -> Response {
    let mut response = (
        [
            (header::CONTENT_TYPE, "text/html; charset=utf-8"),
            (header::CACHE_CONTROL, "no-cache"),
            (header::X_CONTENT_TYPE_OPTIONS, "nosniff"),
            (header::REFERRER_POLICY, "no-referrer"),
        ],
        PAGE,
    )
        .into_response();
    response.headers_mut().insert(
        header::CONTENT_SECURITY_POLICY,
        HeaderValue::from_str(&CONTENT_SECURITY_POLICY).expect("the policy is ASCII"),
    );
    response
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_the_rfc_4648_test_vectors() {
        for (input, expected) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64(input.as_bytes()), expected, "{input}");
        }
        // Every 6-bit value and both paddings: the bytes 0..=255 (RFC 4648 §4 alphabet).
        let all: Vec<u8> = (0..=255).collect();
        assert_eq!(
            base64(&all),
            "AAECAwQFBgcICQoLDA0ODxAREhMUFRYXGBkaGxwdHh8gISIjJCUmJygpKissLS4vMDEyMzQ1Njc4OTo7PD0+P0BBQkNERUZHSElKS0xNTk9QUVJTVFVWV1hZWltcXV5fYGFiY2RlZmdoaWprbG1ub3BxcnN0dXZ3eHl6e3x9fn+AgYKDhIWGh4iJiouMjY6PkJGSk5SVlpeYmZqbnJ2en6ChoqOkpaanqKmqq6ytrq+wsbKztLW2t7i5uru8vb6/wMHCw8TFxsfIycrLzM3Oz9DR0tPU1dbX2Nna29zd3t/g4eLj5OXm5+jp6uvs7e7v8PHy8/T19vf4+fr7/P3+/w=="
        );
    }

    #[test]
    fn a_hash_source_is_the_padded_base64_of_the_sha256() {
        // SHA-256 of the empty string, as CSP Level 3 writes it.
        assert_eq!(
            hash_source(""),
            "'sha256-47DEQpj8HBSa+/TImW+5JCeuQeRkm5NMpJWZG3hSuFU='"
        );
    }

    #[test]
    fn the_page_loads_nothing_from_elsewhere_and_its_policy_names_its_inline_code() {
        assert!(!PAGE.contains("http://") && !PAGE.contains("https://"));
        assert!(
            !PAGE.contains(" style=\""),
            "inline style attributes break the CSP"
        );
        assert_eq!(PAGE.matches("<script>").count(), 1);
        assert_eq!(PAGE.matches("<style>").count(), 1);
        let csp = CONTENT_SECURITY_POLICY.as_str();
        assert!(
            csp.starts_with("default-src 'none'; script-src 'sha256-"),
            "{csp}"
        );
        assert!(inline("script").contains("/v1/jobs"));
    }
}
