//! The `{id}` of a run's path as an extractor whose rejection is the API's JSON error.

use crate::api_error::ApiError;
use axum::extract::{FromRequestParts, Path};
use axum::http::request::Parts;
use axum::http::StatusCode;

/// The `{id}` of a run's path. One that does not decode (`/api/runs/%ff`) is a JSON 404 like
/// any unknown id, rather than axum's plain-text 400.
pub struct RunId(pub String);

impl<S: Send + Sync> FromRequestParts<S> for RunId {
    type Rejection = ApiError;
    async fn from_request_parts(parts: &mut Parts, state: &S) -> Result<RunId, ApiError> {
        match Path::<String>::from_request_parts(parts, state).await {
            Ok(Path(id)) => Ok(RunId(id)),
            Err(_) => Err(ApiError::new(
                StatusCode::NOT_FOUND,
                "no such run: the id in the path does not decode to text",
            )
            .field("id")),
        }
    }
}
