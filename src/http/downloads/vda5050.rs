//! `GET /v1/jobs/{id}/vda5050`: the plan of a succeeded job as a VDA 5050 2.0.0 order,
//! generated per request from the job's plan record ([`crate::render::vda5050_order`] on a
//! blocking thread) with a fresh `headerId` and `timestamp`; `orderId` is the job id.
//!
//! Query parameters (all optional, VDA 5050 names):
//! - `manufacturer` (default [`DEFAULT_MANUFACTURER`]) and `mapId` (default
//!   [`DEFAULT_MAP_ID`]): 1–128 characters, no control characters, not blank;
//! - `serialNumber` (default [`DEFAULT_SERIAL_NUMBER`]): 1–128 of `A-Z a-z 0-9 _ . : -`, as
//!   VDA 5050 allows for it;
//! - `allowedDeviationXY` [m] (default [`crate::fleet::DEFAULT_TOLERANCE_M`]): the largest
//!   distance of an edge's NURBS from the planned path, in `[0.0001, 1]`;
//! - `allowedDeviationTheta` [rad] (default 0.01): in `(0, π]`.
//!
//! An unknown parameter or a value that is not a number is 400, a value breaking its rule
//! 422 with `errors: [{field, rule}]` naming the parameter (also when the path cannot be
//! fitted within `allowedDeviationXY`).

use super::download_cache::Prepared;
use super::results::require_succeeded;
use crate::auth::Caller;
use crate::fleet::vda5050::Order;
use crate::fleet::{DEFAULT_TOLERANCE_M, ExportError, ExportOptions, OrderIds};
use crate::http::AppState;
use crate::http::describe::{answers, params};
use crate::http::error::ApiError;
use crate::http::jobs::resource::parse_id;
use crate::render::{PlanRecord, vda5050_order};
use crate::validation::{FieldError, ValidationErrors};
use axum::extract::rejection::QueryRejection;
use axum::extract::{Path, Query, State};
use axum::http::{HeaderMap, HeaderValue, header};
use axum::response::Response;
use serde::Deserialize;
use std::sync::atomic::{AtomicU32, Ordering};
use utoipa::IntoParams;

/// `manufacturer` when the query names none.
pub const DEFAULT_MANUFACTURER: &str = "mmplan";
/// `serialNumber` when the query names none.
pub const DEFAULT_SERIAL_NUMBER: &str = "mm-1";
/// `mapId` when the query names none: the job's world frame.
pub const DEFAULT_MAP_ID: &str = "workspace";
const DEFAULT_THETA_RAD: f64 = 0.01;
const MAX_TEXT: usize = 128;

/// `headerId` of the next order this process generates (VDA 5050: incremented per message).
static HEADER_ID: AtomicU32 = AtomicU32::new(0);

/// Query of `GET /v1/jobs/{id}/vda5050` (numbers as text: one that is not a number is 400,
/// one breaking its rule 422).
#[derive(Debug, Deserialize, IntoParams)]
#[serde(deny_unknown_fields, rename_all = "camelCase")]
#[into_params(parameter_in = Query)]
pub struct OrderQuery {
    /// VDA 5050 manufacturer, 1-128 characters (default mmplan)
    #[param(value_type = Option<String>, min_length = 1, max_length = 128, pattern = r"^[^\u0000-\u001f\u007f-\u009f]*[^\s\u0000-\u001f\u007f-\u009f][^\u0000-\u001f\u007f-\u009f]*$")]
    manufacturer: Option<String>,
    /// VDA 5050 serialNumber, 1-128 of A-Z a-z 0-9 _ . : - (default mm-1)
    #[param(value_type = Option<String>, pattern = "^[A-Za-z0-9_.:-]{1,128}$")]
    serial_number: Option<String>,
    /// mapId of every node, 1-128 characters (default workspace: the job's world frame)
    #[param(value_type = Option<String>, min_length = 1, max_length = 128, pattern = r"^[^\u0000-\u001f\u007f-\u009f]*[^\s\u0000-\u001f\u007f-\u009f][^\u0000-\u001f\u007f-\u009f]*$")]
    map_id: Option<String>,
    /// Largest distance of an edge's NURBS from the planned path [m], 0.0001..1 (default 0.01)
    #[serde(rename = "allowedDeviationXY")]
    #[param(value_type = Option<f64>, minimum = 0.0001, maximum = 1.0)]
    allowed_deviation_xy: Option<String>,
    /// allowedDeviationTheta of every node [rad], (0, pi] (default 0.01)
    #[param(inline, value_type = Option<DeviationTheta>)]
    allowed_deviation_theta: Option<String>,
}

/// The values of `allowedDeviationTheta`: a number in (0, π].
struct DeviationTheta;

impl utoipa::PartialSchema for DeviationTheta {
    fn schema() -> utoipa::openapi::RefOr<utoipa::openapi::schema::Schema> {
        utoipa::openapi::ObjectBuilder::new()
            .schema_type(utoipa::openapi::Type::Number)
            .exclusive_minimum(Some(0.0))
            .maximum(Some(std::f64::consts::PI))
            .build()
            .into()
    }
}

impl utoipa::ToSchema for DeviationTheta {}

/// The validated parameters of an order request.
#[derive(Debug, Clone, PartialEq)]
struct OrderParams {
    manufacturer: String,
    serial_number: String,
    map_id: String,
    options: ExportOptions,
}

fn number(name: &str, raw: Option<&str>, default: f64) -> Result<f64, ApiError> {
    match raw {
        None => Ok(default),
        Some(text) => text
            .trim()
            .parse::<f64>()
            .map_err(|_| ApiError::BadRequest(format!("{name}: `{text}` is not a number"))),
    }
}

fn text_rule(value: &str, serial: bool) -> Option<String> {
    let n = value.chars().count();
    if value.trim().is_empty() || n > MAX_TEXT {
        return Some(format!("must be 1 to {MAX_TEXT} characters, not blank"));
    }
    if serial
        && !value
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b"_.:-".contains(&b))
    {
        return Some("may contain only A-Z a-z 0-9 _ . : -".into());
    }
    if value.chars().any(char::is_control) {
        return Some("must not contain control characters".into());
    }
    None
}

impl OrderQuery {
    /// Defaults filled in; 400 for a non-number, 422 listing every rule broken.
    fn params(self) -> Result<OrderParams, ApiError> {
        let xy = number(
            "allowedDeviationXY",
            self.allowed_deviation_xy.as_deref(),
            DEFAULT_TOLERANCE_M,
        )?;
        let theta = number(
            "allowedDeviationTheta",
            self.allowed_deviation_theta.as_deref(),
            DEFAULT_THETA_RAD,
        )?;
        let params = OrderParams {
            manufacturer: self
                .manufacturer
                .unwrap_or_else(|| DEFAULT_MANUFACTURER.into()),
            serial_number: self
                .serial_number
                .unwrap_or_else(|| DEFAULT_SERIAL_NUMBER.into()),
            map_id: self.map_id.unwrap_or_else(|| DEFAULT_MAP_ID.into()),
            options: ExportOptions {
                tolerance_m: xy,
                allowed_deviation_theta_rad: theta,
            },
        };
        let mut errors = Vec::new();
        let mut rule = |field: &str, broken: Option<String>| {
            if let Some(rule) = broken {
                errors.push(FieldError {
                    field: field.into(),
                    rule,
                });
            }
        };
        rule("manufacturer", text_rule(&params.manufacturer, false));
        rule("serialNumber", text_rule(&params.serial_number, true));
        rule("mapId", text_rule(&params.map_id, false));
        rule(
            "allowedDeviationXY",
            (!(1e-4..=1.0).contains(&xy)).then(|| format!("must lie in [0.0001, 1] m, got {xy}")),
        );
        rule(
            "allowedDeviationTheta",
            (!(theta > 0.0 && theta <= std::f64::consts::PI))
                .then(|| format!("must lie in (0, π] rad, got {theta}")),
        );
        if errors.is_empty() {
            Ok(params)
        } else {
            Err(ApiError::Validation(ValidationErrors(errors)))
        }
    }
}

/// The API error of an export failure: rules of the request as 422 naming the parameter,
/// anything else is a stored plan the exporter refuses (500).
fn export_error(e: ExportError) -> ApiError {
    let field = |field: &str, rule: String| {
        ApiError::Validation(ValidationErrors(vec![FieldError {
            field: field.into(),
            rule,
        }]))
    };
    match e {
        ExportError::Fit { .. } => field(
            "allowedDeviationXY",
            format!("the planned path cannot be fitted within this tolerance: {e}"),
        ),
        ExportError::Ids { field: f, rule } => {
            let name = match f {
                "serial_number" => "serialNumber",
                "map_id" => "mapId",
                other => other,
            };
            field(name, rule.into())
        }
        ExportError::Options { field: f, value } => {
            let name = if f == "tolerance_m" {
                "allowedDeviationXY"
            } else {
                "allowedDeviationTheta"
            };
            field(name, format!("must be finite and positive, got {value}"))
        }
        other => ApiError::Internal(format!("exporting the stored plan: {other}")),
    }
}

/// The order as JSON bytes (CPU work: run on a blocking thread).
fn order_json(
    record: &PlanRecord,
    ids: &OrderIds,
    options: &ExportOptions,
) -> Result<Vec<u8>, ApiError> {
    let order = vda5050_order(record, ids, options).map_err(export_error)?;
    serde_json::to_vec(&order).map_err(|e| ApiError::Internal(e.to_string()))
}

/// The plan as a VDA 5050 2.0.0 order
///
/// Generated per request: a fresh headerId and timestamp, orderId = the job id, orderUpdateId 0. A node at the start and after every platform move, an edge per platform move with its path as a NURBS within allowedDeviationXY, arm motions as HARD-blocking actions (mmplan.armTrajectory) and the timed platform motion as edge actions (mmplan.platformTrajectory). Not cacheable (Cache-Control: no-store). An unknown parameter or a non-number is 400; a value breaking its rule 422 with errors[].field naming the parameter.
#[utoipa::path(
    get,
    path = "/v1/jobs/{id}/vda5050",
    operation_id = "getVda5050Order",
    params(params::JobId, params::AcceptEncoding, OrderQuery),
    responses(
        (status = 200, description = "The order", body = Order),
        answers::BadRequest,
        answers::NotFound,
        answers::Conflict,
        answers::Unprocessable,
        answers::Internal,
        answers::Unavailable,
    ),
)]
pub async fn order(
    State(state): State<AppState>,
    caller: Caller,
    Path(raw_id): Path<String>,
    query: Result<Query<OrderQuery>, QueryRejection>,
    headers: HeaderMap,
) -> Result<Response, ApiError> {
    parse_id(&raw_id)?;
    let Query(query) = query.map_err(|e| ApiError::BadRequest(e.body_text()))?;
    let params = query.params()?;
    let id = require_succeeded(&state, &caller, &raw_id).await?.id;
    let record = state
        .downloads
        .record(&state.store, &state.engine, id)
        .await?;
    let ids = OrderIds {
        header_id: HEADER_ID.fetch_add(1, Ordering::Relaxed),
        timestamp: chrono::Utc::now(),
        manufacturer: params.manufacturer,
        serial_number: params.serial_number,
        order_id: id.to_string(),
        order_update_id: 0,
        map_id: params.map_id,
    };
    let options = params.options;
    let prepared = tokio::task::spawn_blocking(move || {
        order_json(&record, &ids, &options).map(|body| Prepared::new("application/json", body))
    })
    .await
    .map_err(|e| ApiError::Internal(format!("export task: {e}")))??;
    // Every order is new (header id, timestamp): negotiate gzip only, never a 304.
    let mut coding = HeaderMap::new();
    if let Some(v) = headers.get(header::ACCEPT_ENCODING) {
        coding.insert(header::ACCEPT_ENCODING, v.clone());
    }
    let mut response = prepared.respond(&coding);
    let h = response.headers_mut();
    h.remove(header::ETAG);
    h.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-store"));
    h.insert(header::VARY, HeaderValue::from_static("Accept-Encoding"));
    Ok(response)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn query(pairs: &[(&str, &str)]) -> Result<OrderParams, ApiError> {
        let text = pairs
            .iter()
            .map(|(k, v)| format!("{k}={v}"))
            .collect::<Vec<_>>()
            .join("&");
        let uri: axum::http::Uri = format!("/x?{text}").parse().unwrap();
        let Query(q) = Query::<OrderQuery>::try_from_uri(&uri)
            .map_err(|e| ApiError::BadRequest(e.body_text()))?;
        q.params()
    }

    fn fields(e: ApiError) -> Vec<String> {
        match e {
            ApiError::Validation(v) => v.0.into_iter().map(|f| f.field).collect(),
            other => panic!("not a validation error: {other}"),
        }
    }

    #[test]
    fn without_parameters_the_documented_defaults_are_used() {
        let p = query(&[]).unwrap();
        assert_eq!(p.manufacturer, DEFAULT_MANUFACTURER);
        assert_eq!(p.serial_number, DEFAULT_SERIAL_NUMBER);
        assert_eq!(p.map_id, DEFAULT_MAP_ID);
        assert_eq!(p.options, ExportOptions::default());
    }

    #[test]
    fn every_broken_rule_is_listed_under_its_parameter_name() {
        let e = query(&[
            ("serialNumber", "robot%201"),
            ("mapId", "%20"),
            ("allowedDeviationXY", "0"),
            ("allowedDeviationTheta", "4"),
        ])
        .unwrap_err();
        assert_eq!(
            fields(e),
            [
                "serialNumber",
                "mapId",
                "allowedDeviationXY",
                "allowedDeviationTheta"
            ]
        );
        let long = "m".repeat(129);
        assert_eq!(
            fields(query(&[("manufacturer", &long)]).unwrap_err()),
            ["manufacturer"]
        );
    }

    #[test]
    fn a_non_number_or_an_unknown_parameter_is_a_bad_request_naming_it() {
        let e = query(&[("allowedDeviationXY", "wide")]).unwrap_err();
        assert!(
            matches!(&e, ApiError::BadRequest(m) if m.starts_with("allowedDeviationXY")),
            "{e}"
        );
        let e = query(&[("serial", "x")]).unwrap_err();
        assert!(
            matches!(&e, ApiError::BadRequest(m) if m.contains("serial")),
            "{e}"
        );
    }
}
