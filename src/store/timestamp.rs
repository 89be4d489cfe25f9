//! Timestamps as stored: UTC, microseconds, fixed width.

/// Current time in the stored format: UTC, microseconds, fixed width.
pub fn now_text() -> String {
    time_text(chrono::Utc::now())
}

/// `t` in the stored format `YYYY-MM-DDTHH:MM:SS.ffffffZ`.
pub fn time_text(t: chrono::DateTime<chrono::Utc>) -> String {
    t.format("%Y-%m-%dT%H:%M:%S%.6fZ").to_string()
}
