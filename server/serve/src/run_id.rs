//! The `{id}` of a run's path as an extractor whose rejection is the API's JSON error.

use crate::api_error::ApiError;
use axum::extract::{FromRequestParts, Path};
use axum::http::request::Parts;
use axum::http::StatusCode;
use std::collections::HashMap;

/// The `{id}` of a run's path. One that does not decode (`/api/runs/%ff`) is a JSON 404 like
/// any unknown id, rather than axum's plain-text 400.
pub struct RunId(pub String);

impl<S: Send + Sync> FromRequestParts<S> for RunId {
    type Rejection = ApiError;
    async fn from_request_parts(parts: &mut Parts, state: &S) -> Result<RunId, ApiError> {
        // By name, so that routes with more parameters (`/runs/{id}/frames/{index}`) share it.
        let params = Path::<HashMap<String, String>>::from_request_parts(parts, state).await;
        match params.map(|Path(mut p)| p.remove("id")) {
            Ok(Some(id)) => Ok(RunId(id)),
            _ => Err(ApiError::new(
                StatusCode::NOT_FOUND,
                "no such run: the id in the path does not decode to text",
            )
            .field("id")),
        }
    }
}
