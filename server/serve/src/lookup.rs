//! The run a request names, and the answers for one that is not there or not finished yet
//! (shared by the API's routes and the stored frames' routes).

use crate::api_error::ApiError;
use crate::registry::App;
use crate::run::{valid_id, Run};
use crate::status::RunState;
use axum::http::StatusCode;
use serde_json::json;
use std::sync::Arc;

/// The run `id` names: 404 for an id of the wrong form or one the registry does not hold.
pub(crate) fn find(app: &App, id: &str) -> Result<Arc<Run>, ApiError> {
    if !valid_id(id) {
        return Err(ApiError::not_found_run(id));
    }
    app.get(id).ok_or_else(|| ApiError::not_found_run(id))
}

/// 409 `{"error", "field": "state", "state"}` for a run that has not finished yet.
pub(crate) fn not_finished(state: RunState, what: &str) -> ApiError {
    ApiError {
        status: StatusCode::CONFLICT,
        error: format!(
            "run is {}; {what} available once it has finished",
            state.as_str()
        ),
        field: Some("state".into()),
        extra: Some(json!({"state": state})),
    }
}
