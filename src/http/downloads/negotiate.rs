//! Conditional and compressed downloads: a strong ETag per representation (SHA-256 of the
//! bytes sent, `-gzip` appended for the gzip coding), `If-None-Match` → 304, and gzip when
//! `Accept-Encoding` allows it. The answers themselves are built by `download_cache::Prepared`.

use axum::http::{HeaderMap, header};
use sha2::{Digest, Sha256};

/// Whether `Accept-Encoding` accepts gzip (an explicit `q=0` refuses it).
pub fn accepts_gzip(headers: &HeaderMap) -> bool {
    let Some(value) = headers
        .get(header::ACCEPT_ENCODING)
        .and_then(|v| v.to_str().ok())
    else {
        return false;
    };
    value.split(',').any(|item| {
        let mut parts = item.split(';').map(str::trim);
        let coding = parts.next().unwrap_or("").to_ascii_lowercase();
        let refused = parts.any(|p| {
            p.strip_prefix("q=")
                .and_then(|q| q.parse::<f64>().ok())
                .is_some_and(|q| q <= 0.0)
        });
        (coding == "gzip" || coding == "x-gzip" || coding == "*") && !refused
    })
}

/// Whether `If-None-Match` matches `etag` (weak comparison, as RFC 9110 requires for it).
pub fn none_match(headers: &HeaderMap, etag: &str) -> bool {
    let Some(value) = headers
        .get(header::IF_NONE_MATCH)
        .and_then(|v| v.to_str().ok())
    else {
        return false;
    };
    let bare = |t: &str| t.trim().trim_start_matches("W/").to_owned();
    value
        .split(',')
        .any(|t| t.trim() == "*" || bare(t) == bare(etag))
}

/// Strong ETag of `bytes` in coding `gzip` or identity.
pub fn etag(bytes: &[u8], gzip: bool) -> String {
    let digest = Sha256::digest(bytes);
    let hex: String = digest[..16].iter().map(|b| format!("{b:02x}")).collect();
    if gzip {
        format!("\"{hex}-gzip\"")
    } else {
        format!("\"{hex}\"")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn headers(pairs: &[(header::HeaderName, &str)]) -> HeaderMap {
        let mut h = HeaderMap::new();
        for (k, v) in pairs {
            h.insert(k.clone(), axum::http::HeaderValue::from_str(v).unwrap());
        }
        h
    }

    #[test]
    fn gzip_is_used_unless_refused() {
        assert!(accepts_gzip(&headers(&[(
            header::ACCEPT_ENCODING,
            "br, gzip;q=0.5"
        )])));
        assert!(!accepts_gzip(&headers(&[(
            header::ACCEPT_ENCODING,
            "gzip;q=0"
        )])));
        assert!(!accepts_gzip(&HeaderMap::new()));
    }

    #[test]
    fn if_none_match_compares_weakly_and_accepts_lists_and_stars() {
        let tag = etag(b"abc", false);
        let h = headers(&[(header::IF_NONE_MATCH, &format!("\"x\", W/{tag}"))]);
        assert!(none_match(&h, &tag));
        assert!(!none_match(
            &headers(&[(header::IF_NONE_MATCH, "\"other\"")]),
            &tag
        ));
        assert!(none_match(&headers(&[(header::IF_NONE_MATCH, "*")]), &tag));
        assert!(!none_match(&HeaderMap::new(), &tag));
    }

    #[test]
    fn each_coding_has_its_own_strong_etag() {
        assert_ne!(etag(b"abc", true), etag(b"abc", false));
        assert_ne!(etag(b"abc", false), etag(b"abd", false));
    }
}
