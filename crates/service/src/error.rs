//! API errors: every failure leaves as JSON `{"error": CODE, "message": ..., "field": ...}`
//! with a 4xx status for the client's mistakes. Storage trouble is a 503/500 and is logged.

use axum::http::{header, HeaderValue, StatusCode};
use axum::response::{IntoResponse, Response};
use serde::Serialize;

use crate::plan::PlanError;
use crate::storage::StoreError;

/// An error as the API answers it.
#[derive(Debug, Clone, PartialEq)]
pub struct ApiError {
    /// The HTTP status.
    pub status: StatusCode,
    /// The machine-readable code, `error` in the body.
    pub code: &'static str,
    /// For a person.
    pub message: String,
    /// The offending field of the request, as a JSON path or a query parameter name.
    pub field: Option<String>,
}

/// The body of every error answer.
#[derive(Serialize, utoipa::ToSchema)]
#[schema(as = Error)]
pub(crate) struct ErrorBody<'a> {
    /// Machine-readable code
    error: &'a str,
    message: &'a str,
    /// The offending field: JSON path in the body, query parameter or header name
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false)]
    field: Option<&'a str>,
}

impl ApiError {
    /// An error without a field.
    pub fn new(status: StatusCode, code: &'static str, message: impl Into<String>) -> Self {
        ApiError { status, code, message: message.into(), field: None }
    }

    /// A request value that is out of range or of the wrong kind (422).
    pub fn invalid(field: impl Into<String>, problem: impl Into<String>) -> Self {
        let field = field.into();
        let message = format!("{field}: {}", problem.into());
        ApiError { status: StatusCode::UNPROCESSABLE_ENTITY, code: "invalid_request", message, field: Some(field) }
    }

    /// A body that is not JSON at all (400), with the path where reading stopped.
    pub fn bad_json(field: impl Into<String>, problem: impl Into<String>) -> Self {
        let field = field.into();
        let message = format!("{field}: {}", problem.into());
        ApiError { status: StatusCode::BAD_REQUEST, code: "malformed_json", message, field: Some(field) }
    }

    /// No such resource (404).
    pub fn not_found(what: impl Into<String>) -> Self {
        ApiError::new(StatusCode::NOT_FOUND, "not_found", what)
    }

    /// The resource is in a state that does not allow this (409).
    pub fn conflict(message: impl Into<String>) -> Self {
        ApiError::new(StatusCode::CONFLICT, "conflict", message)
    }

    /// A mutating request without the service's token (401).
    pub fn unauthorized() -> Self {
        ApiError::new(StatusCode::UNAUTHORIZED, "unauthorized", "this endpoint needs `Authorization: Bearer TOKEN`")
    }
}

/// A request planning refused: 422, the field named.
impl From<PlanError> for ApiError {
    fn from(e: PlanError) -> Self {
        ApiError::invalid(e.field, e.problem)
    }
}

impl From<StoreError> for ApiError {
    fn from(e: StoreError) -> Self {
        tracing::error!("storage: {e}");
        let status = match &e {
            StoreError::Database(sqlx::Error::PoolTimedOut | sqlx::Error::Io(_) | sqlx::Error::PoolClosed) => {
                StatusCode::SERVICE_UNAVAILABLE
            }
            _ => StatusCode::INTERNAL_SERVER_ERROR,
        };
        ApiError::new(status, "storage_error", "the database could not serve this request; see the server log")
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let body = ErrorBody { error: self.code, message: &self.message, field: self.field.as_deref() };
        let mut response = (self.status, axum::Json(body)).into_response();
        if self.status == StatusCode::UNAUTHORIZED {
            response.headers_mut().insert(header::WWW_AUTHENTICATE, HeaderValue::from_static("Bearer"));
        }
        response
    }
}

/// What handlers return.
pub type ApiResult<T> = Result<T, ApiError>;
