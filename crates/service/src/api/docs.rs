//! A self-contained page that renders the OpenAPI document (served by `super::openapi`):
//! no scripts or styles from elsewhere, so `/docs` works offline.

use axum::response::Html;

const DOCS_HTML: &str = include_str!("../../../../api/docs.html");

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
