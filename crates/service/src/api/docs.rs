//! The OpenAPI description (`api/openapi.json`, checked against the router by a test) and
//! a self-contained page that renders it: no scripts or styles from elsewhere, so `/docs`
//! works offline.

use axum::http::header;
use axum::response::{Html, IntoResponse, Response};

pub const OPENAPI_JSON: &str = include_str!("../../../../api/openapi.json");
const DOCS_HTML: &str = include_str!("../../../../api/docs.html");

pub async fn openapi() -> Response {
    ([(header::CONTENT_TYPE, "application/json")], OPENAPI_JSON).into_response()
}

pub async fn page() -> Html<&'static str> {
    Html(DOCS_HTML)
}
