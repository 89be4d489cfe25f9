//! The parts of the operations' OpenAPI declarations that the handlers share: the answers
//! an operation gives besides its own (every error is problem+json), its parameters and
//! request bodies, and the response headers they name.

use super::error::PROBLEM_JSON;
use serde_json::{Value, json};
use std::collections::BTreeMap;
use utoipa::openapi::content::Content;
use utoipa::openapi::header::{Header as ResponseHeader, HeaderBuilder};
use utoipa::openapi::path::{Parameter, ParameterBuilder, ParameterIn};
use utoipa::openapi::response::{Response, ResponseBuilder};
use utoipa::openapi::schema::{Object, ObjectBuilder, Schema, SchemaFormat, SchemaType, Type};
use utoipa::openapi::{Ref, RefOr, Required};
use utoipa::{IntoParams, IntoResponses, PartialSchema, ToSchema};

pub(super) fn problem(description: &str) -> ResponseBuilder {
    ResponseBuilder::new().description(description).content(
        PROBLEM_JSON,
        Content::new(Some(Ref::from_schema_name("Problem"))),
    )
}

fn integer_at_least_1() -> Object {
    ObjectBuilder::new()
        .schema_type(Type::Integer)
        .minimum(Some(1))
        .build()
}

pub(super) fn retry_after(description: &str) -> ResponseHeader {
    HeaderBuilder::new()
        .schema(Some(integer_at_least_1()))
        .description(Some(description))
        .build()
}

pub(super) fn string_header(description: &str) -> ResponseHeader {
    HeaderBuilder::new()
        .schema(Some(Object::with_type(Type::String)))
        .description(Some(description))
        .build()
}

/// `ETag` of a download.
fn etag() -> ResponseHeader {
    string_header("Strong ETag of the representation")
}

/// The answers an operation may give besides its own, one type per status as the
/// `responses(...)` of the operations name them (every error is problem+json), and
/// [`answers::Download`], what every download answers besides its 200.
pub mod answers {
    use super::*;

    macro_rules! answer {
        ($(#[$doc:meta])* $name:ident: $status:literal => $response:expr) => {
            $(#[$doc])*
            pub struct $name;

            impl IntoResponses for $name {
                fn responses() -> BTreeMap<String, RefOr<Response>> {
                    BTreeMap::from([($status.to_owned(), RefOr::T($response.build()))])
                }
            }
        };
    }

    answer!(
        /// 304 of a conditional download.
        NotModified: "304" => ResponseBuilder::new()
            .description("Not modified (If-None-Match matched)")
            .header("ETag", etag())
    );
    answer!(BadRequest: "400" => problem(
        "Malformed request: a body that is not JSON (type malformed-body, with line and \
         column), an unknown or unparsable parameter",
    ));
    answer!(NotFound: "404" => problem(
        "No such job (or one the caller may not see), or no such resource"
    ));
    answer!(NotAcceptable: "406" => problem("None of the accepted media types can be produced"));
    answer!(Conflict: "409" => problem(
        "The job is not in a state that has this resource or allows this"
    ));
    answer!(PayloadTooLarge: "413" => problem("Request body larger than the configured limit"));
    answer!(UnsupportedMediaType: "415" => problem("The body is not application/json"));
    answer!(Unprocessable: "422" => problem(
        "JSON that breaks a rule: errors[] names each field path and the rule it breaks",
    ));
    answer!(Internal: "500" => problem(
        "An error inside the service (logged with the reference in detail)"
    ));
    answer!(
        /// 503 of an operation the request timeout applies to.
        Unavailable: "503" => problem(
            "Unavailable: the storage cannot be read or written (type storage-unavailable), \
             the service is shutting down (shutting-down), the queue is full (queue-full), or \
             the answer did not start within the request timeout (request-timeout)",
        )
        .header("Retry-After", retry_after("Seconds after which a retry may succeed"))
    );
    answer!(
        /// 503 of the event stream, which no request timeout cuts.
        StreamUnavailable: "503" => problem(
            "Unavailable: the storage cannot be read or written (type storage-unavailable) or \
             the service is shutting down (shutting-down)",
        )
        .header("Retry-After", retry_after("Seconds after which a retry may succeed"))
    );
    answer!(
        /// 503 of `/readyz`.
        NotReady: "503" => problem(
            "Not ready: draining (shutting-down) or the database does not answer within 1 s \
             (storage-unavailable)",
        )
        .header("Retry-After", retry_after("Seconds after which a retry may succeed"))
    );

    /// What every download answers besides its 200: 304 for a matching `If-None-Match`, 400,
    /// 404, 409 for a job that has not succeeded, 500 and 503.
    pub struct Download;

    impl IntoResponses for Download {
        fn responses() -> BTreeMap<String, RefOr<Response>> {
            let mut all = NotModified::responses();
            all.extend(BadRequest::responses());
            all.extend(NotFound::responses());
            all.extend(Conflict::responses());
            all.extend(Internal::responses());
            all.extend(Unavailable::responses());
            all
        }
    }
}

/// A schema of the values `values` (strings) without a type of its own.
pub fn one_of_names(values: &[&str]) -> RefOr<Schema> {
    ObjectBuilder::new()
        .schema_type(SchemaType::AnyValue)
        .enum_values(Some(values.iter().copied()))
        .build()
        .into()
}

/// The parameters operations share: the job id of the path, and the request headers of
/// submissions and of conditional and compressed downloads.
pub mod params {
    use super::*;

    fn header(name: &str, schema: Object, description: Option<&str>) -> Parameter {
        ParameterBuilder::new()
            .name(name)
            .parameter_in(ParameterIn::Header)
            .required(Required::False)
            .schema(Some(schema))
            .description(description)
            .build()
    }

    /// `Idempotency-Key` of a submission.
    pub struct IdempotencyKey;

    impl IntoParams for IdempotencyKey {
        fn into_params(_: impl Fn() -> Option<ParameterIn>) -> Vec<Parameter> {
            let key = ObjectBuilder::new()
                .schema_type(Type::String)
                .min_length(Some(1))
                .max_length(Some(255))
                .build();
            vec![header(
                "Idempotency-Key",
                key,
                Some("Same key and body return the same job; same key with another body is 422"),
            )]
        }
    }

    /// `{id}`: the job id.
    pub struct JobId;

    impl IntoParams for JobId {
        fn into_params(_: impl Fn() -> Option<ParameterIn>) -> Vec<Parameter> {
            vec![
                ParameterBuilder::new()
                    .name("id")
                    .parameter_in(ParameterIn::Path)
                    .required(Required::True)
                    .schema(Some(
                        ObjectBuilder::new()
                            .schema_type(Type::String)
                            .format(Some(SchemaFormat::Custom("uuid".into()))),
                    ))
                    .description(Some("Job id (UUID v7)"))
                    .build(),
            ]
        }
    }

    /// `If-None-Match`, then `Accept-Encoding`, of a conditional download.
    pub struct Conditional;

    impl IntoParams for Conditional {
        fn into_params(_: impl Fn() -> Option<ParameterIn>) -> Vec<Parameter> {
            let mut all = vec![header(
                "If-None-Match",
                Object::with_type(Type::String),
                None,
            )];
            all.extend(AcceptEncoding::into_params(|| None));
            all
        }
    }

    /// `Accept-Encoding` of a compressed download.
    pub struct AcceptEncoding;

    impl IntoParams for AcceptEncoding {
        fn into_params(_: impl Fn() -> Option<ParameterIn>) -> Vec<Parameter> {
            vec![header(
                "Accept-Encoding",
                Object::with_type(Type::String),
                Some("gzip is honoured"),
            )]
        }
    }
}

/// Schemas of bodies that are not JSON.
pub mod bodies {
    use super::*;

    macro_rules! text {
        ($(#[$doc:meta])* $name:ident => $schema:expr) => {
            $(#[$doc])*
            pub struct $name;

            impl PartialSchema for $name {
                fn schema() -> RefOr<Schema> {
                    RefOr::T(Schema::Object($schema.build()))
                }
            }

            impl ToSchema for $name {}
        };
    }

    fn text(description: &str) -> ObjectBuilder {
        ObjectBuilder::new()
            .schema_type(Type::String)
            .description(Some(description))
    }

    text!(
        /// The CSV form of the trajectory.
        TrajectoryCsv => text("Header row, SI units in the column names")
    );
    text!(
        /// An SVG plot.
        Svg => text("The SVG document (UTF-8 XML)").content_media_type("image/svg+xml")
    );
    text!(
        /// The event stream of a job.
        EventStream => text(
            "Server-Sent Events; each event is a JobEvent (#/components/schemas/JobEvent): event \
             status or end with the job resource as JSON in data, or shutdown or error with a text",
        )
    );
}

/// An accepted example job: thesis case 1 with the benchmark planner, a small iteration and
/// time budget (the example of `POST /v1/jobs`).
pub fn example_job() -> Value {
    json!({
        "workspace": { "x_min_m": -3.0, "x_max_m": 3.0, "y_min_m": -1.0, "y_max_m": 5.0,
                       "wall_height_m": 0.5 },
        "start": { "x_m": -2.25, "y_m": 3.0, "theta_rad": std::f64::consts::FRAC_PI_2 },
        "tasks": [{ "position_m": [-2.0, 5.05, 0.7], "heading_rad": std::f64::consts::FRAC_PI_2 }],
        "planner": { "kind": "optimized", "max_iterations": 5, "time_budget_s": 10.0 },
    })
}
