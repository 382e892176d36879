//! The REST handlers of sweeps (docs/studies.md): `POST /api/sweeps`, `GET /api/sweeps`,
//! `GET /api/sweeps/{id}`, `DELETE /api/sweeps/{id}`.

use crate::api_error::ApiError;
use crate::body::read_body;
use crate::registry::App;
use crate::run::new_id;
use crate::run_id::RunId;
use crate::sweep_book::Sweep;
use crate::sweep_feed::{cancel, is_active, top_up};
use crate::sweep_plan::SweepPlan;
use crate::sweep_view::{sweep_detail, sweep_summary};
use axum::body::Body;
use axum::extract::State;
use axum::http::{header, HeaderMap, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::Json;
use serde_json::{json, Value};
use std::sync::Arc;

fn internal(e: impl std::fmt::Display) -> ApiError {
    ApiError::new(StatusCode::INTERNAL_SERVER_ERROR, e.to_string())
}

fn find(app: &App, id: &str) -> Result<Arc<Sweep>, ApiError> {
    app.sweeps.get(id).ok_or_else(|| {
        ApiError::new(StatusCode::NOT_FOUND, format!("no sweep with id {id}")).field("id")
    })
}

pub async fn list_sweeps(State(app): State<Arc<App>>) -> Json<Value> {
    let sweeps: Vec<Value> = app
        .sweeps
        .list()
        .iter()
        .map(|s| sweep_summary(&app, s))
        .collect();
    Json(json!({"sweeps": sweeps}))
}

pub async fn get_sweep(
    State(app): State<Arc<App>>,
    RunId(id): RunId,
) -> Result<Json<Value>, ApiError> {
    let sweep = find(&app, &id)?;
    // Reads the finished runs' summaries, and may run the analysis.
    let v = tokio::task::spawn_blocking(move || sweep_detail(&app, &sweep))
        .await
        .map_err(internal)?;
    Ok(Json(v))
}

/// Cancels a sweep that has runs to go (200); removes a finished or cancelled one (204; its
/// runs stay). An imported sweep is only forgotten until the next start.
pub async fn delete_sweep(
    State(app): State<Arc<App>>,
    RunId(id): RunId,
) -> Result<Response, ApiError> {
    let sweep = find(&app, &id)?;
    let app2 = app.clone();
    tokio::task::spawn_blocking(move || {
        let unfinished = sweep.imported.is_none()
            && !sweep.is_cancelled()
            && (is_active(&app2, &sweep)
                || crate::sync::lock(&sweep.points)
                    .iter()
                    .any(|p| p.run.is_none() && p.error.is_none()));
        if unfinished {
            cancel(&app2, &sweep);
            let mut v = sweep_summary(&app2, &sweep);
            v["cancel_requested"] = json!(true);
            return Ok((StatusCode::OK, Json(v)).into_response());
        }
        app2.sweeps.remove(&sweep).map_err(internal)?;
        Ok(StatusCode::NO_CONTENT.into_response())
    })
    .await
    .map_err(internal)?
}

pub async fn create_sweep(
    State(app): State<Arc<App>>,
    headers: HeaderMap,
    body: Body,
) -> Result<Response, ApiError> {
    let bytes = read_body(&app, &headers, body, "sweep").await?;
    let text = std::str::from_utf8(&bytes).map_err(|e| {
        ApiError::new(StatusCode::BAD_REQUEST, format!("not UTF-8: {e}")).field("sweep")
    })?;
    let plan = SweepPlan::parse(text, &app.limits(), app.settings.max_sweep_runs).map_err(|e| {
        let status = match e.malformed {
            true => StatusCode::BAD_REQUEST,
            false => StatusCode::UNPROCESSABLE_ENTITY,
        };
        ApiError::new(status, e.message).field(&e.field)
    })?;
    if app.is_shutting_down() {
        return Err(ApiError::new(
            StatusCode::SERVICE_UNAVAILABLE,
            "the server is shutting down",
        ));
    }
    let id = new_id();
    let sweep = Arc::new(Sweep::new(
        id.clone(),
        Some(app.sweeps.sweep_dir(&id)),
        plan,
    ));
    let app2 = app.clone();
    let created = tokio::task::spawn_blocking(move || {
        sweep.save().map_err(|e| {
            if let Some(dir) = &sweep.dir {
                let _ = std::fs::remove_dir_all(dir);
            }
            internal(format!("cannot write the sweep directory: {e}"))
        })?;
        app2.sweeps.insert(sweep.clone());
        top_up(&app2, &sweep);
        Ok::<Value, ApiError>(sweep_summary(&app2, &sweep))
    })
    .await
    .map_err(internal)??;
    let location = format!("/api/sweeps/{id}");
    Ok((
        StatusCode::CREATED,
        [(header::LOCATION, location)],
        Json(created),
    )
        .into_response())
}
