//! Cursor pagination of `GET /v1/jobs`: the cursor is the id of the last job of a page (ids
//! are time-ordered), and the next page is announced in a `Link: <...>; rel="next"` header.

/// Percent-encode a query component (RFC 3986 unreserved characters pass).
pub fn encode_component(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for b in s.bytes() {
        if b.is_ascii_alphanumeric() || matches!(b, b'-' | b'.' | b'_' | b'~') {
            out.push(b as char);
        } else {
            out.push_str(&format!("%{b:02X}"));
        }
    }
    out
}

/// `Link` header value pointing at `path` with `params` (empty values left out).
pub fn next_link(path: &str, params: &[(&str, Option<String>)]) -> String {
    let query: Vec<String> = params
        .iter()
        .filter_map(|(k, v)| v.as_ref().map(|v| format!("{k}={}", encode_component(v))))
        .collect();
    format!("<{path}?{}>; rel=\"next\"", query.join("&"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn link_headers_encode_their_parameters() {
        let link = next_link(
            "/v1/jobs",
            &[
                ("status", Some("queued".into())),
                ("created_after", Some("2026-01-01T00:00:00+01:00".into())),
                ("created_before", None),
                ("cursor", Some("abc".into())),
            ],
        );
        assert_eq!(
            link,
            "</v1/jobs?status=queued&created_after=2026-01-01T00%3A00%3A00%2B01%3A00&cursor=abc>; rel=\"next\""
        );
    }
}
