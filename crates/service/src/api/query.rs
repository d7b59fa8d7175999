//! Query strings as typed structs. [`ApiQuery`] is axum's `Query` with the API's errors:
//! a parameter that does not parse is a 422 naming it, like a bad field of a body.

use axum::extract::FromRequestParts;
use axum::http::request::Parts;
use serde::de::DeserializeOwned;
use serde::Deserialize;
use utoipa::IntoParams;

use crate::error::{ApiError, ApiResult};
use crate::storage::RunState;

/// The query string of a request, deserialised into `T`.
pub struct ApiQuery<T>(pub T);

impl<T: DeserializeOwned, S: Send + Sync> FromRequestParts<S> for ApiQuery<T> {
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, _state: &S) -> Result<Self, ApiError> {
        parse(parts.uri.query().unwrap_or_default()).map(ApiQuery)
    }
}

/// Deserialise a query string; the error names the parameter that failed.
pub fn parse<T: DeserializeOwned>(query: &str) -> ApiResult<T> {
    let pairs = serde_urlencoded::Deserializer::new(form_urlencoded::parse(query.as_bytes()));
    serde_path_to_error::deserialize(pairs).map_err(|e| {
        let field = e.path().to_string();
        // A parameter absent from the path is the query as a whole (e.g. bad percent-encoding).
        let field = if field == "." { "query".to_string() } else { field };
        ApiError::invalid(field, crate::words::plain(&e.into_inner().to_string()))
    })
}

/// A number in a query struct that also holds a `#[serde(flatten)]` map: serde hands such
/// fields over as text, which the number types do not accept on their own.
pub fn from_text<'de, D, T>(de: D) -> Result<Option<T>, D::Error>
where
    D: serde::Deserializer<'de>,
    T: std::str::FromStr,
    T::Err: std::fmt::Display,
{
    let text: Option<String> = Option::deserialize(de)?;
    text.map(|t| t.parse().map_err(serde::de::Error::custom)).transpose()
}

pub(super) const DEFAULT_LIMIT: u32 = 100;

/// A page cursor (`before`, `after`): an id, so a positive integer.
pub fn cursor(value: Option<i64>, name: &str) -> ApiResult<Option<i64>> {
    match value {
        Some(n) if n < 1 => Err(ApiError::invalid(name, "must be a positive integer (an id)")),
        other => Ok(other),
    }
}

/// `?limit=` of a paginated list, from 1 to `max` (100 by default, or `max` if smaller).
pub fn limit(limit: Option<u32>, max: u32) -> ApiResult<u32> {
    match limit {
        None => Ok(DEFAULT_LIMIT.min(max)),
        Some(n) if (1..=max).contains(&n) => Ok(n),
        Some(_) => Err(ApiError::invalid("limit", format!("must be an integer from 1 to {max}"))),
    }
}

/// `GET /api/v1/sweeps`: a page of sweeps, newest first. The bounds in the document are
/// [`limit`]'s and [`cursor`]'s (a test in `api::openapi` compares them).
#[derive(Debug, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct SweepPageQuery {
    #[param(minimum = 1, maximum = 100, default = 100, nullable = false)]
    pub limit: Option<u32>,
    /// Cursor: `next_before` of the previous page (a sweep id: the page holds older sweeps)
    #[param(minimum = 1, maximum = 9223372036854775807_i64, nullable = false)]
    pub before: Option<i64>,
}

/// `GET /api/v1/sweeps/{id}/runs`: a page of a sweep's runs, in id order.
#[derive(Debug, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct RunPageQuery {
    #[param(nullable = false)]
    pub state: Option<RunState>,
    #[param(minimum = 1, maximum = 1000, default = 100, nullable = false)]
    pub limit: Option<u32>,
    /// Cursor: `next_after` of the previous page (a run id: the page holds later runs)
    #[param(minimum = 1, maximum = 9223372036854775807_i64, nullable = false)]
    pub after: Option<i64>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_parameter_that_does_not_parse_is_named() {
        let q: RunPageQuery = parse("limit=5&state=failed&after=7").unwrap();
        assert_eq!((q.limit, q.state, q.after), (Some(5), Some(RunState::Failed), Some(7)));
        let e = parse::<RunPageQuery>("limit=five").unwrap_err();
        assert_eq!((e.status.as_u16(), e.field.as_deref()), (422, Some("limit")));
        let e = parse::<RunPageQuery>("state=done").unwrap_err();
        assert_eq!(e.field.as_deref(), Some("state"));
        assert!(e.message.contains("pending"), "the message lists the states: {}", e.message);
        let e = parse::<SweepPageQuery>("before=x").unwrap_err();
        assert_eq!(e.field.as_deref(), Some("before"));
    }

    #[test]
    fn limits_are_bounded() {
        assert_eq!(limit(None, 1000).unwrap(), 100);
        assert_eq!(limit(None, 50).unwrap(), 50);
        assert_eq!(limit(Some(1000), 1000).unwrap(), 1000);
        assert_eq!(limit(Some(0), 1000).unwrap_err().field.as_deref(), Some("limit"));
        assert_eq!(limit(Some(101), 100).unwrap_err().field.as_deref(), Some("limit"));
    }
}
