//! The OpenAPI document (generated from the handlers and types, `super::openapi`; the
//! committed `api/openapi.json` is a copy a test keeps current) and a self-contained page
//! that renders it: no scripts or styles from elsewhere, so `/docs` works offline.

use std::sync::LazyLock;

use axum::http::header;
use axum::response::{Html, IntoResponse, Response};

const DOCS_HTML: &str = include_str!("../../../../api/docs.html");

/// The document as served, made once.
static OPENAPI_JSON: LazyLock<String> = LazyLock::new(super::openapi::json);

/// This document
#[utoipa::path(
    get,
    path = "/api/openapi.json",
    operation_id = "openapi",
    responses((status = 200, description = "OpenAPI 3.1", body = Object))
)]
pub async fn openapi() -> Response {
    ([(header::CONTENT_TYPE, "application/json")], OPENAPI_JSON.as_str()).into_response()
}

/// Browsable rendering of this document (works offline)
#[utoipa::path(
    get,
    path = "/docs",
    operation_id = "docs",
    responses((status = 200, description = "HTML page", content_type = "text/html", body = String))
)]
pub async fn page() -> Html<&'static str> {
    Html(DOCS_HTML)
}
