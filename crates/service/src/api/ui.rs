//! The dashboard at `/`: a page, a script and a style sheet compiled into the binary (no
//! CDN, works offline). The script reads the figures' axis labels and colours from
//! `/api/v1/vocabulary`, so the browser colours classes and labels axes as `outcomes.svg` does.

use axum::extract::Path;
use axum::http::header;
use axum::response::{Html, IntoResponse, Response};

use crate::error::ApiError;

const INDEX_HTML: &str = include_str!("../../ui/index.html");
const APP_JS: &str = include_str!("../../ui/app.js");
const STYLE_CSS: &str = include_str!("../../ui/style.css");

pub async fn index() -> Html<&'static str> {
    Html(INDEX_HTML)
}

pub async fn asset(Path(name): Path<String>) -> Response {
    let js = "text/javascript; charset=utf-8";
    match name.as_str() {
        "app.js" => ([(header::CONTENT_TYPE, js), (header::CACHE_CONTROL, "no-cache")], APP_JS).into_response(),
        "style.css" => {
            ([(header::CONTENT_TYPE, "text/css; charset=utf-8"), (header::CACHE_CONTROL, "no-cache")], STYLE_CSS)
                .into_response()
        }
        _ => ApiError::not_found(format!("no dashboard file {name:?}")).into_response(),
    }
}
