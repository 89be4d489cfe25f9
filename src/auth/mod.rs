//! Access control of the HTTP API: bearer tokens configured by their SHA-256 digests
//! ([`tokens`]), each with a [`Role`]; when access control is on ([`mode`]) and a
//! per-caller token-bucket rate limit ([`rate_limit`]). The HTTP side (the middleware and the
//! 401/403/429 answers) is in `http::auth`.
//!
//! Roles: `submit` may submit and cancel jobs and read its own jobs and their results; `read`
//! may read everything but change nothing; `admin` may do everything.

pub mod command;
pub mod mode;
pub mod rate_limit;
pub mod tokens;

#[cfg(test)]
mod tests;

pub use mode::{AuthConfig, AuthConfigError, AuthMode, AuthSettings, resolve_auth};
pub use rate_limit::{RateLimit, RateLimiter};
pub use tokens::{TokenConfigError, TokenEntry, TokenSet, hash_token};

use serde::{Deserialize, Serialize};

/// What a token may do.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Role {
    /// Submit and cancel jobs; read only its own jobs.
    Submit,
    /// Read every job and the fleet metrics; change nothing.
    Read,
    /// Everything.
    Admin,
}

impl Role {
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Submit => "submit",
            Self::Read => "read",
            Self::Admin => "admin",
        }
    }

    pub fn parse(s: &str) -> Option<Self> {
        [Self::Submit, Self::Read, Self::Admin]
            .into_iter()
            .find(|r| r.as_str() == s)
    }
}

/// Who sent a request, once authenticated.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Caller {
    /// Access control is off: every request may do everything, and jobs have no owner.
    Anonymous,
    /// A configured token, by name.
    Token { name: String, role: Role },
}

impl Caller {
    /// The owner recorded on the jobs this caller submits.
    pub fn owner(&self) -> Option<&str> {
        match self {
            Self::Anonymous => None,
            Self::Token { name, .. } => Some(name),
        }
    }

    /// Whether this caller sees every job (else only the jobs it owns).
    pub fn sees_all_jobs(&self) -> bool {
        match self {
            Self::Anonymous => true,
            Self::Token { role, .. } => matches!(role, Role::Read | Role::Admin),
        }
    }

    /// The owner `GET /v1/jobs` is restricted to, if any.
    pub fn owner_filter(&self) -> Option<&str> {
        if self.sees_all_jobs() {
            None
        } else {
            self.owner()
        }
    }

    /// Whether this caller may see a job owned by `owner`.
    pub fn may_see(&self, owner: Option<&str>) -> bool {
        self.sees_all_jobs() || (owner.is_some() && owner == self.owner())
    }

    /// Whether this caller may submit and cancel jobs.
    pub fn may_write(&self) -> bool {
        match self {
            Self::Anonymous => true,
            Self::Token { role, .. } => matches!(role, Role::Submit | Role::Admin),
        }
    }

    /// Whether this caller may read fleet-wide data (energy metrics over every job).
    pub fn may_read_fleet(&self) -> bool {
        self.sees_all_jobs()
    }
}
