//! The dashboard at `/`: a page, its scripts (`common.js`, `map.js`, `app.js`, loaded in
//! that order into one global scope) and a style sheet compiled into the binary (no CDN,
//! works offline). The script reads the figures' axis labels and colours from
//! `/api/v1/vocabulary`, so the browser colours classes and labels axes as `outcomes.svg` does.

use axum::extract::Path;
use axum::http::header;
use axum::response::{Html, IntoResponse, Response};
use utoipa::openapi::path::{Parameter, ParameterBuilder, ParameterIn};
use utoipa::openapi::schema::Type;
use utoipa::openapi::Required;
use utoipa::IntoParams;

use super::schemas::typed;
use crate::error::{ApiError, ErrorBody};

const INDEX_HTML: &str = include_str!("../../ui/index.html");

/// The files under `/ui/`: name, content type and text.
const ASSETS: [(&str, &str, &str); 4] = [
    ("common.js", "text/javascript; charset=utf-8", include_str!("../../ui/common.js")),
    ("map.js", "text/javascript; charset=utf-8", include_str!("../../ui/map.js")),
    ("app.js", "text/javascript; charset=utf-8", include_str!("../../ui/app.js")),
    ("style.css", "text/css; charset=utf-8", include_str!("../../ui/style.css")),
];

/// The dashboard
///
/// A browser dashboard (compiled into the binary, no external assets): sweeps with live
/// progress, outcome maps, runs with their figures, cancel and retry with the token, and a
/// submit form.
#[utoipa::path(
    get,
    path = "/",
    operation_id = "get",
    responses((status = 200, description = "The page", content_type = "text/html", body = String))
)]
pub async fn index() -> Html<&'static str> {
    Html(INDEX_HTML)
}

/// `{asset}` of `/ui/{asset}`: one of [`ASSETS`].
struct AssetPath;

impl IntoParams for AssetPath {
    fn into_params(_: impl Fn() -> Option<ParameterIn>) -> Vec<Parameter> {
        let names = ASSETS.iter().map(|(name, ..)| *name);
        vec![ParameterBuilder::new()
            .name("asset")
            .parameter_in(ParameterIn::Path)
            .required(Required::True)
            .schema(Some(typed(Type::String).enum_values(Some(names))))
            .build()]
    }
}

/// Dashboard assets
///
/// `common.js`, `map.js`, `app.js` and `style.css` (the scripts read the figures' axis labels
/// and colours from `/api/v1/vocabulary`).
#[utoipa::path(
    get,
    path = "/ui/{asset}",
    operation_id = "getUiAsset",
    params(AssetPath),
    responses(
        (status = 200, description = "The file", content((String = "text/javascript"), (String = "text/css"))),
        (status = 404, description = "No such asset", body = ErrorBody),
    )
)]
pub async fn asset(Path(name): Path<String>) -> Response {
    match ASSETS.iter().find(|(asset, ..)| *asset == name) {
        Some((_, content_type, text)) => {
            ([(header::CONTENT_TYPE, *content_type), (header::CACHE_CONTROL, "no-cache")], *text).into_response()
        }
        None => ApiError::not_found(format!("no dashboard file {name:?}")).into_response(),
    }
}
