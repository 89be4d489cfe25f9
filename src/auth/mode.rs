//! When access control is on: `--auth auto` (the default) turns it on whenever the service
//! binds a non-loopback address or tokens are configured, and leaves it off on loopback
//! without tokens (so a first `mmplan serve` needs no token). `required` always turns it on,
//! `off` never. With access control on and no token configured the service refuses to start.

use super::rate_limit::RateLimit;
use super::tokens::{TokenConfigError, TokenSet};
use clap::ValueEnum;
use std::net::SocketAddr;

/// `--auth` / `MMPLAN_AUTH`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum AuthMode {
    /// On for a non-loopback address or when tokens are configured, off otherwise.
    Auto,
    /// Always on: every API request needs a valid token.
    Required,
    /// Always off: every request may do everything (only behind a trusted proxy).
    Off,
}

/// Access control as the service runs it.
#[derive(Debug, Clone)]
pub struct AuthConfig {
    /// Whether API requests need a token.
    pub required: bool,
    /// The configured tokens (digests only); empty when access control is off.
    pub tokens: TokenSet,
    pub rate_limit: RateLimit,
}

/// Why the access-control configuration cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum AuthConfigError {
    #[error(transparent)]
    Tokens(#[from] TokenConfigError),
    #[error(
        "refusing to listen on the non-loopback address {listen} without access control: \
         configure tokens (--tokens-file or MMPLAN_TOKENS; hash them with `mmplan token hash`) \
         or pass --auth off"
    )]
    NonLoopbackWithoutTokens { listen: SocketAddr },
    #[error(
        "--auth required needs at least one token (--tokens-file or MMPLAN_TOKENS; hash them \
         with `mmplan token hash`)"
    )]
    RequiredWithoutTokens,
    #[error("--rate-limit-burst must be at least 1 while --rate-limit-per-minute is not 0")]
    ZeroBurst,
}

/// Whether `listen` only accepts connections from this machine (127.0.0.0/8, ::1, and
/// IPv4-mapped loopback). The unspecified addresses 0.0.0.0 and :: are not loopback.
pub fn is_loopback(listen: &SocketAddr) -> bool {
    listen.ip().to_canonical().is_loopback()
}

/// Whether requests need a token: the decision of the module doc. Errors when they do and
/// `tokens` is empty.
pub fn resolve_auth(
    mode: AuthMode,
    listen: SocketAddr,
    tokens: &TokenSet,
) -> Result<bool, AuthConfigError> {
    match mode {
        AuthMode::Off => Ok(false),
        AuthMode::Required if tokens.is_empty() => Err(AuthConfigError::RequiredWithoutTokens),
        AuthMode::Required => Ok(true),
        AuthMode::Auto if !is_loopback(&listen) && tokens.is_empty() => {
            Err(AuthConfigError::NonLoopbackWithoutTokens { listen })
        }
        AuthMode::Auto => Ok(!is_loopback(&listen) || !tokens.is_empty()),
    }
}

/// What access control is configured from: the mode, the address the service listens on,
/// where its tokens come from, and the per-caller rate limit.
#[derive(Debug, Clone, PartialEq)]
pub struct AuthSettings {
    pub mode: AuthMode,
    pub listen: SocketAddr,
    /// Tokens file (JSON, or TOML when named `*.toml`).
    pub tokens_file: Option<std::path::PathBuf>,
    /// Inline tokens `name:role:sha256hex,…`.
    pub tokens: Option<String>,
    pub rate_limit_per_minute: u32,
    pub rate_limit_burst: u32,
}

impl AuthConfig {
    /// Read the token configuration of `args` (file and inline) and resolve the mode.
    pub fn from_settings(args: &AuthSettings) -> Result<Self, AuthConfigError> {
        let mut tokens = TokenSet::default();
        if let Some(path) = &args.tokens_file {
            tokens = TokenSet::from_file(path)?;
        }
        if let Some(inline) = &args.tokens {
            tokens = tokens.merged(TokenSet::parse_inline(inline)?)?;
        }
        let required = resolve_auth(args.mode, args.listen, &tokens)?;
        let rate_limit = RateLimit {
            per_minute: args.rate_limit_per_minute,
            burst: args.rate_limit_burst,
        };
        if rate_limit.per_minute > 0 && rate_limit.burst == 0 {
            return Err(AuthConfigError::ZeroBurst);
        }
        if !required {
            if !is_loopback(&args.listen) {
                tracing::warn!(listen = %args.listen, "--auth off on a non-loopback address: every client may do everything");
            }
            tokens = TokenSet::default();
        }
        Ok(Self {
            required,
            tokens,
            rate_limit,
        })
    }

    /// Access control off, default rate limit (for tests and embedding).
    pub fn open() -> Self {
        Self {
            required: false,
            tokens: TokenSet::default(),
            rate_limit: RateLimit::default(),
        }
    }
}
