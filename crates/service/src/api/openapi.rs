//! The OpenAPI document, generated with utoipa: the request and response types derive
//! `ToSchema` (their doc comments are the descriptions), each handler carries
//! `#[utoipa::path]`, and [`routes`] registers the handlers through utoipa-axum's `routes!`,
//! which takes each route's path and method from that attribute, so the router and the
//! document are made from one list. utoipa rather than aide: it describes plain axum
//! handlers and extractors as the service has them, where aide would replace the router and
//! every handler's signature with its own; and it is the more widely used and kept of the two.
//!
//! What the middleware answers on every route (load shedding, the time limit, the token,
//! the browser checks and the body limit) is added by the middleware's own rules
//! ([`describe_middleware`]). `api/openapi.json` is this document, committed for readers,
//! the fuzzer and clients; a test fails when it is stale.

use std::sync::LazyLock;

use axum::http::{header, Method};
use axum::response::IntoResponse;
use utoipa::openapi::header::HeaderBuilder;
use utoipa::openapi::path::{Operation, PathItem};
use utoipa::openapi::schema::{AdditionalProperties, ArrayItems, Schema, Type};
use utoipa::openapi::security::{HttpAuthScheme, HttpBuilder, SecurityRequirement, SecurityScheme};
use utoipa::openapi::{ContentBuilder, Ref, RefOr, Response, ResponseBuilder};
use utoipa::OpenApi;
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

use super::schemas::typed;
use super::{artifacts, docs, export, figures, health, limits, outcomes, runs, sweeps, ui, vocabulary, AppState};
use crate::error::ErrorBody;

#[derive(OpenApi)]
#[openapi(
    info(
        title = "accrete sweep service",
        version = "1",
        description = "Parameter sweeps of SPH collisions of porous ice agglomerates: submit a grid, workers run \
                       every point, read results and outcome maps. Mutating endpoints need `Authorization: Bearer \
                       TOKEN` when the server has a token."
    ),
    components(schemas(ErrorBody))
)]
struct ApiDoc;

/// Every route of the service with its description. Routes are added here and only with
/// `routes!`, so each is in the document.
pub(super) fn routes() -> OpenApiRouter<AppState> {
    OpenApiRouter::with_openapi(ApiDoc::openapi())
        .routes(routes!(sweeps::create, sweeps::list))
        .routes(routes!(sweeps::get))
        .routes(routes!(runs::list))
        .routes(routes!(outcomes::get))
        .routes(routes!(figures::svg))
        .routes(routes!(figures::png))
        .routes(routes!(export::get))
        .routes(routes!(sweeps::cancel))
        .routes(routes!(sweeps::retry_failed))
        .routes(routes!(runs::get))
        .routes(routes!(runs::retry))
        .routes(routes!(artifacts::list))
        .routes(routes!(artifacts::get))
        .routes(routes!(sweeps::presets))
        .routes(routes!(vocabulary::get))
        .routes(routes!(health::healthz))
        .routes(routes!(health::readyz))
        .routes(routes!(health::metrics))
        .routes(routes!(serve))
        .routes(routes!(docs::page))
        .routes(routes!(ui::index))
        .routes(routes!(ui::asset))
}

/// The document: the routes' descriptions and what the middleware answers on them.
pub fn document() -> utoipa::openapi::OpenApi {
    let (_, mut doc) = routes().split_for_parts();
    describe_middleware(&mut doc);
    for item in doc.paths.paths.values_mut() {
        for (_, op) in operations(item) {
            op.tags = None;
            unwrap_lines(&mut op.summary);
            unwrap_lines(&mut op.description);
            for p in op.parameters.iter_mut().flatten() {
                if let RefOr::T(p) = p {
                    unwrap_lines(&mut p.description);
                }
            }
        }
    }
    if let Some(components) = &mut doc.components {
        components.schemas.values_mut().for_each(tidy_schema);
    }
    doc
}

/// The document as JSON, as served and as `api/openapi.json` holds it.
pub fn json() -> String {
    let mut text = document().to_pretty_json().expect("the OpenAPI document serialises");
    text.push('\n');
    text
}

/// The operations of a path, by method.
fn operations(item: &mut PathItem) -> impl Iterator<Item = (Method, &mut Operation)> {
    [
        (Method::GET, &mut item.get),
        (Method::POST, &mut item.post),
        (Method::PUT, &mut item.put),
        (Method::DELETE, &mut item.delete),
        (Method::PATCH, &mut item.patch),
        (Method::HEAD, &mut item.head),
        (Method::OPTIONS, &mut item.options),
        (Method::TRACE, &mut item.trace),
    ]
    .into_iter()
    .filter_map(|(method, op)| op.as_mut().map(|op| (method, op)))
}

fn error_response(description: &str) -> Response {
    let content = ContentBuilder::new().schema(Some(Ref::from_schema_name("Error"))).build();
    ResponseBuilder::new().description(description).content("application/json", content).build()
}

/// The answers of the middleware, shared by the operations that can get them.
fn shared_responses() -> [(&'static str, Response); 6] {
    let mut overloaded =
        error_response("The service is at its concurrent-request limit; retry after the `Retry-After` seconds");
    let retry_after = HeaderBuilder::new().schema(Some(typed(Type::Integer))).description(Some("Seconds to wait"));
    overloaded.headers.insert("Retry-After".into(), RefOr::T(retry_after.build()));
    [
        ("Overloaded", overloaded),
        (
            "BadRequest",
            error_response("Malformed request: the body is not one JSON document, or the path is not valid UTF-8"),
        ),
        ("Forbidden", error_response("A browser request from a foreign `Origin` (see --allowed-origins)")),
        ("Timeout", error_response("The request (body included) was not complete within --request-timeout-seconds")),
        ("TooLarge", error_response("The body is larger than the limit (2 MiB)")),
        ("NotJson", error_response("A body that is not `Content-Type: application/json`")),
    ]
}

/// Add what the middleware answers to each operation, by the middleware's rules: load
/// shedding on every route but `/healthz` (`limits::shed_load`), malformed requests and
/// the time limit on the API's routes, and on mutating requests the token
/// (`super::require_token`), the browser checks and the body limit (`limits::read_body`).
/// An answer the operation documents itself is kept.
fn describe_middleware(doc: &mut utoipa::openapi::OpenApi) {
    let components = doc.components.get_or_insert_with(Default::default);
    components.responses.extend(shared_responses().map(|(name, r)| (name.to_string(), RefOr::T(r))));
    let bearer = HttpBuilder::new().scheme(HttpAuthScheme::Bearer).description(Some(
        "`Authorization: Bearer TOKEN` on every POST when the service has a token. The scheme name is \
         case-insensitive (RFC 9110 §11.1) and one or more spaces may follow it (RFC 6750 §2.1).",
    ));
    components.security_schemes.insert("bearer".into(), RefOr::T(SecurityScheme::Http(bearer.build())));
    for (path, item) in doc.paths.paths.iter_mut() {
        for (method, op) in operations(item) {
            let mut add = |code: &str, response: RefOr<Response>| {
                op.responses.responses.entry(code.to_string()).or_insert(response);
            };
            let shared = |name: &str| RefOr::Ref(Ref::new(format!("#/components/responses/{name}")));
            if path != limits::UNSHED_PATH {
                add("503", shared("Overloaded"));
            }
            if path.starts_with("/api/v1/") {
                add("400", shared("BadRequest"));
                add("408", shared("Timeout"));
            }
            if limits::mutating(&method) {
                add("401", RefOr::T(error_response("Token missing or wrong (when the server has one)")));
                add("403", shared("Forbidden"));
                add("413", shared("TooLarge"));
                add("415", shared("NotJson"));
                op.security = Some(vec![SecurityRequirement::new("bearer", Vec::<String>::new())]);
            }
        }
    }
}

/// Doc comments are wrapped at the source's width: one line per paragraph in the document.
fn unwrapped(text: &str) -> String {
    text.split("\n\n").map(|p| p.replace('\n', " ")).collect::<Vec<_>>().join("\n\n")
}

fn unwrap_lines(text: &mut Option<String>) {
    if let Some(t) = text {
        *t = unwrapped(t);
    }
}

/// Descriptions unwrapped; an `Option<T>` field's description moved from inside its
/// `oneOf` (where utoipa puts it) to the field.
fn tidy_schema(schema: &mut RefOr<Schema>) {
    let schema = match schema {
        RefOr::Ref(r) => {
            r.description = unwrapped(&r.description);
            return;
        }
        RefOr::T(schema) => schema,
    };
    match schema {
        Schema::Object(o) => {
            unwrap_lines(&mut o.description);
            o.properties.values_mut().for_each(tidy_schema);
            if let Some(AdditionalProperties::RefOr(values)) = o.additional_properties.as_deref_mut() {
                tidy_schema(values);
            }
        }
        Schema::Array(a) => {
            unwrap_lines(&mut a.description);
            if let ArrayItems::RefOrSchema(items) = &mut a.items {
                tidy_schema(items);
            }
        }
        Schema::OneOf(o) => {
            if o.description.is_none()
                && o.items
                    .iter()
                    .any(|i| matches!(i, RefOr::T(Schema::Object(n)) if n.schema_type == Type::Null.into()))
            {
                o.description = o.items.iter_mut().find_map(|item| match item {
                    RefOr::Ref(r) if !r.description.is_empty() => Some(std::mem::take(&mut r.description)),
                    RefOr::T(Schema::Object(n)) => n.description.take(),
                    _ => None,
                });
            }
            unwrap_lines(&mut o.description);
            o.items.iter_mut().for_each(tidy_schema);
        }
        Schema::AllOf(o) => {
            unwrap_lines(&mut o.description);
            o.items.iter_mut().for_each(tidy_schema);
        }
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use serde_json::Value;

    use super::*;
    use crate::plan::refinement::{MAX_AXES, MAX_DEPTH};
    use crate::plan::sweep::{MAX_ATTEMPTS_LIMIT, MAX_NAME_LEN};

    fn doc() -> Value {
        serde_json::from_str(&json()).unwrap()
    }

    fn param<'a>(doc: &'a Value, method: &str, path: &str, name: &str) -> &'a Value {
        let op = &doc["paths"][path][method];
        let params = op["parameters"].as_array().unwrap();
        &params.iter().find(|p| p["name"] == name).unwrap_or_else(|| panic!("{path} has no {name}"))["schema"]
    }

    /// The bounds written as literals in the types' attributes are the checks' constants.
    #[test]
    fn bounds_are_the_checks() {
        let doc = doc();
        let schemas = &doc["components"]["schemas"];
        let request = &schemas["SweepRequest"]["properties"];
        let refine = &schemas["RefineRequest"]["properties"];
        let limit = |path: &str| param(&doc, "get", path, "limit").clone();
        for (what, got, want) in [
            ("name", &request["name"]["maxLength"], MAX_NAME_LEN as u64),
            ("max_attempts", &request["max_attempts"]["maximum"], MAX_ATTEMPTS_LIMIT.into()),
            ("refine.axes", &refine["axes"]["maxItems"], MAX_AXES as u64),
            ("refine.max_depth", &refine["max_depth"]["maximum"], MAX_DEPTH.into()),
            ("sweeps limit", &limit("/api/v1/sweeps")["maximum"], sweeps::MAX_SWEEPS_PER_PAGE.into()),
            ("sweeps limit", &limit("/api/v1/sweeps")["default"], super::super::query::DEFAULT_LIMIT.into()),
            ("runs limit", &limit("/api/v1/sweeps/{id}/runs")["maximum"], runs::MAX_LIMIT.into()),
            ("runs limit", &limit("/api/v1/sweeps/{id}/runs")["default"], super::super::query::DEFAULT_LIMIT.into()),
            ("key", &param(&doc, "post", "/api/v1/sweeps", "Idempotency-Key")["maxLength"], sweeps::MAX_KEY_LEN as u64),
        ] {
            assert_eq!(got.as_u64(), Some(want), "{what}: {got}");
        }
    }

    /// What the middleware answers is on the operations it applies to, and only there.
    #[test]
    fn the_middlewares_answers_are_described() {
        let doc = doc();
        let create = &doc["paths"]["/api/v1/sweeps"]["post"];
        for code in ["400", "401", "403", "408", "413", "415", "503"] {
            assert!(create["responses"][code].is_object(), "POST /api/v1/sweeps lacks {code}");
        }
        assert_eq!(create["responses"]["400"]["description"], "Malformed JSON or header", "its own 400 is kept");
        assert_eq!(create["security"][0]["bearer"], serde_json::json!([]));
        let health = &doc["paths"]["/healthz"]["get"];
        assert!(health["responses"]["503"].is_null(), "/healthz is not shed");
        assert!(health["security"].is_null());
        let read = &doc["paths"]["/api/v1/runs/{id}"]["get"];
        assert!(read["responses"]["401"].is_null() && read["responses"]["503"].is_object());
        assert_eq!(doc["paths"]["/readyz"]["get"]["responses"]["503"]["description"], "Database unavailable");
    }
}

/// The document as served, made once.
static OPENAPI_JSON: LazyLock<String> = LazyLock::new(json);

/// This document
#[utoipa::path(
    get,
    path = "/api/openapi.json",
    operation_id = "openapi",
    responses((status = 200, description = "OpenAPI 3.1", body = Object))
)]
pub async fn serve() -> axum::response::Response {
    ([(header::CONTENT_TYPE, "application/json")], OPENAPI_JSON.as_str()).into_response()
}
