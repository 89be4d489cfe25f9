//! The access-control middleware: authenticates the bearer token, applies the caller's rate
//! limit and the role a route needs, and leaves the [`Caller`] in the request extensions for
//! the handlers, which restrict `submit` tokens to their own jobs (a job of another owner
//! answers 404, as if it did not exist, so ids of other clients' jobs are not disclosed).
//!
//! `/livez`, `/readyz` and `/metrics` are public: no token, no rate limit (probes and
//! scrapers); so is the dashboard page `/` (static HTML: its own requests carry a token). The token itself is never logged or stored: only its SHA-256 is compared, and
//! log lines name the token by its configured name.

use super::AppState;
use super::error::ApiError;
use crate::auth::Caller;
use axum::extract::connect_info::ConnectInfo;
use axum::extract::{FromRequestParts, MatchedPath, Request, State};
use axum::http::request::Parts;
use axum::http::{HeaderMap, Method, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use std::net::SocketAddr;

/// What a route needs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Access {
    /// Anyone, without a token and without a rate limit.
    Public,
    /// Any valid token; `submit` tokens see only their own jobs.
    Read,
    /// A `submit` or `admin` token.
    Write,
    /// A `read` or `admin` token (data over every client's jobs).
    Fleet,
}

/// Paths answered without a token.
pub const PUBLIC_PATHS: [&str; 4] = ["/livez", "/readyz", "/metrics", "/"];

/// What `method path` needs (`path` is the matched route template; None for a path no route
/// serves, which needs a valid token before it gets its 404).
pub fn access_for(method: &Method, path: Option<&str>) -> Access {
    match path {
        Some(p) if PUBLIC_PATHS.contains(&p) => Access::Public,
        Some("/v1/metrics/energy") if is_read(method) => Access::Fleet,
        _ if is_read(method) => Access::Read,
        _ => Access::Write,
    }
}

fn is_read(method: &Method) -> bool {
    matches!(*method, Method::GET | Method::HEAD | Method::OPTIONS)
}

/// The token of an `Authorization: Bearer <token>` header: `Ok(None)` without the header,
/// `Err` for another scheme or an unreadable value.
fn bearer(headers: &HeaderMap) -> Result<Option<&str>, ApiError> {
    let Some(value) = headers.get(header::AUTHORIZATION) else {
        return Ok(None);
    };
    let malformed = || ApiError::Unauthorized {
        detail: "the Authorization header must be `Bearer <token>`".into(),
        invalid_token: true,
    };
    let text = value.to_str().map_err(|_| malformed())?.trim();
    let (scheme, token) = text.split_once(' ').ok_or_else(malformed)?;
    let token = token.trim();
    if !scheme.eq_ignore_ascii_case("bearer") || token.is_empty() {
        return Err(malformed());
    }
    Ok(Some(token))
}

/// The caller of a request (or why it has none).
fn authenticate(state: &AppState, headers: &HeaderMap) -> Result<Caller, ApiError> {
    if !state.auth.required {
        return Ok(Caller::Anonymous);
    }
    let token = bearer(headers)?.ok_or_else(|| ApiError::Unauthorized {
        detail: "this API needs a bearer token (Authorization: Bearer <token>)".into(),
        invalid_token: false,
    })?;
    let entry = state
        .auth
        .tokens
        .verify(token)
        .ok_or_else(|| ApiError::Unauthorized {
            detail: "the bearer token is not valid".into(),
            invalid_token: true,
        })?;
    Ok(Caller::Token {
        name: entry.name.clone(),
        role: entry.role,
    })
}

/// The role check of [`Access`].
fn authorize(caller: &Caller, access: Access) -> Result<(), ApiError> {
    let role = match caller {
        Caller::Token { role, .. } => role.as_str(),
        Caller::Anonymous => "anonymous",
    };
    match access {
        Access::Write if !caller.may_write() => Err(ApiError::Forbidden(format!(
            "a {role} token cannot submit or cancel jobs"
        ))),
        Access::Fleet if !caller.may_read_fleet() => Err(ApiError::Forbidden(format!(
            "a {role} token cannot read fleet-wide metrics"
        ))),
        _ => Ok(()),
    }
}

/// Middleware: authenticate, rate-limit, authorize, then run the handler with the caller.
pub async fn access_control(
    State(state): State<AppState>,
    mut request: Request,
    next: Next,
) -> Response {
    let path = request
        .extensions()
        .get::<MatchedPath>()
        .map(|p| p.as_str());
    let access = access_for(request.method(), path);
    if access == Access::Public {
        return next.run(request).await;
    }
    let client = request
        .extensions()
        .get::<ConnectInfo<SocketAddr>>()
        .map_or_else(|| "unknown".to_owned(), |c| c.0.ip().to_string());
    let caller = authenticate(&state, request.headers());
    // A valid token is limited by its name; everything else by the client address, so
    // guessing tokens is limited too.
    let key = match &caller {
        Ok(Caller::Token { name, .. }) => format!("token:{name}"),
        _ => format!("ip:{client}"),
    };
    if let Err(retry_after_s) = state.limiter.check(&key) {
        tracing::info!(caller = %key, retry_after_s, "rate limit exceeded");
        return ApiError::RateLimited {
            per_minute: state.limiter.limit().per_minute,
            retry_after_s,
        }
        .into_response();
    }
    let caller = match caller {
        Ok(c) => c,
        Err(e) => {
            tracing::info!(%client, reason = %e, "request without a valid bearer token");
            return e.into_response();
        }
    };
    if let Err(e) = authorize(&caller, access) {
        tracing::info!(caller = %key, reason = %e, "request refused");
        return e.into_response();
    }
    request.extensions_mut().insert(caller);
    next.run(request).await
}

/// Handlers take the [`Caller`] the middleware found (500 if it did not run: fail closed).
impl<S: Send + Sync> FromRequestParts<S> for Caller {
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, _state: &S) -> Result<Self, ApiError> {
        parts
            .extensions
            .get::<Caller>()
            .cloned()
            .ok_or_else(|| ApiError::Internal("the access-control middleware did not run".into()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_route_needs_what_its_method_and_data_imply() {
        for (method, path) in super::super::route_table() {
            let method = Method::from_bytes(method.as_bytes()).unwrap();
            let path = path.as_str();
            let expected = match (method.as_str(), path) {
                (_, "/livez" | "/readyz" | "/metrics" | "/") => Access::Public,
                ("GET", "/v1/metrics/energy") => Access::Fleet,
                ("GET", _) => Access::Read,
                _ => Access::Write,
            };
            assert_eq!(access_for(&method, Some(path)), expected, "{method} {path}");
        }
        assert_eq!(access_for(&Method::DELETE, None), Access::Write);
        assert_eq!(access_for(&Method::GET, None), Access::Read);
    }

    #[test]
    fn only_the_bearer_scheme_is_accepted() {
        let mut h = HeaderMap::new();
        assert!(matches!(bearer(&h), Ok(None)));
        h.insert(header::AUTHORIZATION, "Bearer abc".parse().unwrap());
        assert_eq!(bearer(&h).unwrap(), Some("abc"));
        h.insert(header::AUTHORIZATION, "bearer  abc ".parse().unwrap());
        assert_eq!(bearer(&h).unwrap(), Some("abc"));
        for bad in ["Basic abc", "Bearer", "Bearer ", "abc"] {
            h.insert(header::AUTHORIZATION, bad.parse().unwrap());
            assert!(bearer(&h).is_err(), "{bad}");
        }
    }

    #[test]
    fn read_tokens_cannot_write_and_submit_tokens_cannot_read_the_fleet() {
        use crate::auth::Role;
        let token = |role| Caller::Token {
            name: "t".into(),
            role,
        };
        assert!(authorize(&token(Role::Read), Access::Write).is_err());
        assert!(authorize(&token(Role::Read), Access::Fleet).is_ok());
        assert!(authorize(&token(Role::Submit), Access::Write).is_ok());
        assert!(authorize(&token(Role::Submit), Access::Fleet).is_err());
        assert!(authorize(&token(Role::Admin), Access::Write).is_ok());
        assert!(authorize(&token(Role::Admin), Access::Fleet).is_ok());
        assert!(authorize(&Caller::Anonymous, Access::Write).is_ok());
    }
}
