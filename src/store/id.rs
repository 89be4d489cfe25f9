//! `JobId`: a UUID v7 (time-ordered, so ids sort by creation time).

use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;
use uuid::Uuid;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(transparent)]
pub struct JobId(Uuid);

/// A string that is not a job id.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("`{0}` is not a job id (expected a UUID such as 0190b5c2-6d1e-7a3b-8c4d-5e6f7a8b9c0d)")]
pub struct BadJobId(pub String);

impl JobId {
    /// A fresh id for a job created now.
    pub fn new() -> Self {
        Self(Uuid::now_v7())
    }
    pub fn as_uuid(&self) -> Uuid {
        self.0
    }
}

impl Default for JobId {
    fn default() -> Self {
        Self::new()
    }
}

impl fmt::Display for JobId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.0.hyphenated().fmt(f)
    }
}

impl FromStr for JobId {
    type Err = BadJobId;
    /// Accepts the hyphenated form only, so each job has one spelling in URLs.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        if s.len() != 36 {
            return Err(BadJobId(s.chars().take(64).collect()));
        }
        Uuid::parse_str(s)
            .map(Self)
            .map_err(|_| BadJobId(s.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_round_trip_and_sort_by_creation() {
        let a = JobId::new();
        let b = JobId::new();
        assert_eq!(a.to_string().parse::<JobId>().unwrap(), a);
        assert!(a.to_string() < b.to_string());
        assert_eq!(a.as_uuid().get_version_num(), 7);
    }

    #[test]
    fn non_uuids_are_rejected() {
        assert!("42".parse::<JobId>().is_err());
        assert!("0190b5c26d1e7a3b8c4d5e6f7a8b9c0d".parse::<JobId>().is_err());
        assert!(
            "zz90b5c2-6d1e-7a3b-8c4d-5e6f7a8b9c0d"
                .parse::<JobId>()
                .is_err()
        );
    }
}
