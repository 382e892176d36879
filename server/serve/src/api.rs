//! REST handlers and the JSON error type. Every endpoint is documented in docs/api.md.

use crate::accept::prefers_csv;
use crate::access::{close_session, cors_layer, open_session, require_token};
use crate::api_error::ApiError;
use crate::body::read_body;
use crate::frames_api;
use crate::lookup::{find, not_finished};
use crate::registry::{App, SubmitError};
use crate::retention::remove_finished;
use crate::run::Run;
use crate::run_id::RunId;
use crate::status::RunState;
use crate::stream;
use crate::sweeps_api::{create_sweep, delete_sweep, get_sweep, list_sweeps};
use axum::body::Body;
use axum::extract::State;
use axum::http::{header, HeaderMap, HeaderValue, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::routing::{any, get, post};
use axum::{Json, Router};
use serde_json::{json, Value};
use shellfrag_files::config::{body_text, load_product_config};
use shellfrag_files::series::{read_series, series_column_names};
use shellfrag_wire::protocol::PROTOCOL_VERSION;
use sim_core::RunConfig;
use std::sync::Arc;
use std::time::{Duration, Instant};
use tower_http::services::{ServeDir, ServeFile};
use tower_http::trace::TraceLayer;

pub fn router(app: Arc<App>) -> Router {
    let api = Router::new()
        .route("/health", get(health))
        .route("/schema", get(config_schema))
        .route("/runs", get(list_runs).post(create_run))
        .route("/runs/{id}", get(get_run).delete(delete_run))
        .route("/runs/{id}/fragments", get(get_fragments))
        .route("/runs/{id}/fragments.json", get(get_fragments))
        .route("/runs/{id}/events.json", get(get_events))
        .route("/runs/{id}/series", get(get_series))
        .route("/runs/{id}/series.csv", get(get_series_csv))
        .route("/runs/{id}/figure3.svg", get(get_figure3))
        .route("/runs/{id}/recording.rrd", get(get_recording))
        .route("/runs/{id}/summary.json", get(get_summary))
        .route("/runs/{id}/frames", get(frames_api::get_index))
        .route("/runs/{id}/frames/{index}", get(frames_api::get_frame))
        .route("/runs/{id}/stream", get(stream::handler))
        .route("/sweeps", get(list_sweeps).post(create_sweep))
        .route("/sweeps/{id}", get(get_sweep).delete(delete_sweep))
        .fallback(api_not_found)
        .method_not_allowed_fallback(method_not_allowed)
        .layer(axum::middleware::from_fn_with_state(
            app.clone(),
            require_token,
        ))
        .with_state(app.clone());
    // Trading the token for the page's cookie needs no token.
    let session = Router::new()
        .route("/session", post(open_session).delete(close_session))
        .with_state(app.clone());
    let web = ServeDir::new(&app.settings.web_dir).append_index_html_on_directories(true);
    // `/api/` is no page of the viewer: its 404 is JSON like every other API answer.
    let router = Router::new()
        .route(
            "/api/",
            any(api_not_found).layer(axum::middleware::from_fn_with_state(
                app.clone(),
                require_token,
            )),
        )
        .nest("/api", api.merge(session))
        .fallback_service(web)
        .layer(TraceLayer::new_for_http());
    match cors_layer(&app.settings.allow_origins) {
        Some(cors) => router.layer(cors),
        None => router,
    }
}

async fn api_not_found() -> ApiError {
    ApiError::new(StatusCode::NOT_FOUND, "no such endpoint")
}

async fn method_not_allowed() -> ApiError {
    ApiError::new(
        StatusCode::METHOD_NOT_ALLOWED,
        "method not allowed on this endpoint",
    )
}

async fn health(State(app): State<Arc<App>>) -> Json<Value> {
    let (running, queued) = app.load();
    let s = &app.settings;
    Json(json!({
        "status": if app.is_shutting_down() { "shutting_down" } else { "ok" },
        "version": env!("CARGO_PKG_VERSION"),
        "protocol": PROTOCOL_VERSION,
        "running": running,
        "queued": queued,
        "stream_clients": app.sessions.count(),
        "limits": {
            "max_concurrent": s.max_concurrent,
            "queue_len": s.queue_len,
            "max_nodes": s.max_nodes,
            "max_time": s.max_time,
            "max_body_bytes": s.max_body_bytes,
            "max_clients": s.max_clients,
            "max_connections": s.max_connections,
            "header_timeout_s": s.header_timeout_s,
            "max_steps": s.cost.max_steps,
            "max_series_rows": s.cost.max_series_rows,
            "max_recording_bytes": s.cost.max_recording_bytes,
            "max_data_bytes": s.max_data_bytes,
        },
    }))
}

/// The JSON Schema of a run config, from the fields' one declaration: with the defaults a run
/// gets for the fields it leaves out, the ranges the server checks, units and meanings. The
/// page builds its form from it.
async fn config_schema() -> Json<Value> {
    Json(sim_core::config::schema())
}

fn links(id: &str) -> Value {
    json!({
        "self": format!("/api/runs/{id}"),
        "stream": format!("/api/runs/{id}/stream"),
        "fragments": format!("/api/runs/{id}/fragments.json"),
        "events": format!("/api/runs/{id}/events.json"),
        "series": format!("/api/runs/{id}/series"),
        "series_csv": format!("/api/runs/{id}/series.csv"),
        "recording": format!("/api/runs/{id}/recording.rrd"),
        "figure3": format!("/api/runs/{id}/figure3.svg"),
        "summary": format!("/api/runs/{id}/summary.json"),
        "frames": format!("/api/runs/{id}/frames"),
    })
}

fn status_json(app: &App, run: &Run, with_detail: bool) -> Value {
    let s = run.snapshot();
    let mut v = json!({
        "id": s.id,
        "state": s.state,
        "progress": s.progress,
        "created_at": s.created_at,
        "started_at": s.started_at,
        "finished_at": s.finished_at,
        "error": s.error,
        "nodes": s.nodes,
        "record": s.record,
        "has_recording": s.has_recording,
        "result": s.result,
        "links": links(&run.id),
    });
    if s.state == RunState::Queued {
        v["queue_position"] = json!(app.queue_position(&run.id));
    }
    if with_detail {
        v["config"] = run.config.clone();
        v["summary"] = if s.state.is_terminal() {
            run.read_result("summary.json")
                .and_then(|b| serde_json::from_slice(&b).ok())
                .unwrap_or(Value::Null)
        } else {
            Value::Null
        };
    }
    v
}

async fn list_runs(State(app): State<Arc<App>>) -> Json<Value> {
    let runs: Vec<Value> = app
        .list()
        .iter()
        .map(|r| {
            let mut v = status_json(&app, r, false);
            v["config"] = r.config.clone();
            v
        })
        .collect();
    Json(json!({"runs": runs}))
}

async fn get_run(State(app): State<Arc<App>>, RunId(id): RunId) -> Result<Json<Value>, ApiError> {
    let run = find(&app, &id)?;
    let app2 = app.clone();
    // Reading summary.json may touch the disk.
    let v = tokio::task::spawn_blocking(move || status_json(&app2, &run, true))
        .await
        .map_err(|e| ApiError::new(StatusCode::INTERNAL_SERVER_ERROR, e.to_string()))?;
    Ok(Json(v))
}

async fn get_fragments(
    State(app): State<Arc<App>>,
    RunId(id): RunId,
) -> Result<Response, ApiError> {
    let bytes =
        finished_artifact(&app, &id, "fragments.json", "fragments are", "no fragments").await?;
    Ok(([(header::CONTENT_TYPE, "application/json")], bytes).into_response())
}

/// events.json of a finished run: its crack events and each crack's length against time.
async fn get_events(State(app): State<Arc<App>>, RunId(id): RunId) -> Result<Response, ApiError> {
    let bytes = finished_artifact(&app, &id, "events.json", "its events are", "no events").await?;
    Ok(([(header::CONTENT_TYPE, "application/json")], bytes).into_response())
}

/// summary.json of a finished run (the `summary` of `GET /api/runs/{id}`), as a file.
async fn get_summary(State(app): State<Arc<App>>, RunId(id): RunId) -> Result<Response, ApiError> {
    let bytes =
        finished_artifact(&app, &id, "summary.json", "its summary is", "no summary").await?;
    Ok(([(header::CONTENT_TYPE, "application/json")], bytes).into_response())
}

/// The paper's Figure 3 picture of a finished run (SVG).
async fn get_figure3(State(app): State<Arc<App>>, RunId(id): RunId) -> Result<Response, ApiError> {
    let bytes = finished_artifact(&app, &id, "figure3.svg", "its picture is", "no picture").await?;
    Ok(([(header::CONTENT_TYPE, "image/svg+xml")], bytes).into_response())
}

/// A finished run's artifact `name`: 409 while the run is going, 404 when it ended before the
/// simulation ran (`what` and `missing` word the errors).
async fn finished_artifact(
    app: &App,
    id: &str,
    name: &'static str,
    what: &str,
    missing: &str,
) -> Result<Vec<u8>, ApiError> {
    let run = find(app, id)?;
    let state = run.state();
    if !state.is_terminal() {
        return Err(not_finished(state, what));
    }
    tokio::task::spawn_blocking(move || run.read_result(name))
        .await
        .ok()
        .flatten()
        .ok_or_else(|| {
            ApiError::new(
                StatusCode::NOT_FOUND,
                format!("run {id} has {missing} (it ended before the simulation ran)"),
            )
            .field("id")
        })
}

/// The series as JSON, or as series.csv when the request's `Accept` ranks `text/csv` above
/// `application/json`.
async fn get_series(
    State(app): State<Arc<App>>,
    RunId(id): RunId,
    headers: HeaderMap,
) -> Result<Response, ApiError> {
    // The rows live in the simulation thread until it stops.
    let bytes = finished_artifact(&app, &id, "series.csv", "its series is", "no series").await?;
    let accept = headers.get(header::ACCEPT).and_then(|v| v.to_str().ok());
    let mut resp = if prefers_csv(accept.unwrap_or("")) {
        csv_response(&id, bytes)
    } else {
        let v = series_json(&bytes).map_err(|e| {
            ApiError::new(
                StatusCode::INTERNAL_SERVER_ERROR,
                format!("series.csv of run {id}: {e}"),
            )
        })?;
        Json(v).into_response()
    };
    resp.headers_mut()
        .insert(header::VARY, HeaderValue::from_static("accept"));
    Ok(resp)
}

/// series.csv of a finished run, the file `shellfrag run` writes.
async fn get_series_csv(
    State(app): State<Arc<App>>,
    RunId(id): RunId,
) -> Result<Response, ApiError> {
    let bytes = finished_artifact(&app, &id, "series.csv", "its series is", "no series").await?;
    Ok(csv_response(&id, bytes))
}

fn csv_response(id: &str, bytes: Vec<u8>) -> Response {
    let disposition = format!("attachment; filename=\"shellfrag-{id}-series.csv\"");
    let headers = [
        (header::CONTENT_TYPE, "text/csv; charset=utf-8".to_string()),
        (header::CONTENT_DISPOSITION, disposition),
    ];
    (headers, bytes).into_response()
}

/// series.csv as `{"columns": [...], "rows": [[...], ...]}`: integer columns as integers, the
/// others as numbers, a non-finite value (a diverged run) as null.
fn series_json(csv: &[u8]) -> Result<Value, String> {
    let text = std::str::from_utf8(csv).map_err(|e| e.to_string())?;
    let rows = read_series(text)?;
    Ok(json!({"columns": series_column_names(), "rows": rows}))
}

/// The recording through tower-http's ServeFile: Range requests (206), If-Modified-Since
/// (304) and If-Unmodified-Since (412) against its Last-Modified.
async fn get_recording(
    State(app): State<Arc<App>>,
    RunId(id): RunId,
    req: axum::extract::Request,
) -> Result<Response, ApiError> {
    let run = find(&app, &id)?;
    let no_recording = || {
        ApiError::new(
            StatusCode::NOT_FOUND,
            format!("run {id} has no recording (POST a config with \"record\": true)"),
        )
        .field("id")
    };
    let path = run.dir.join("recording.rrd");
    if !tokio::fs::try_exists(&path).await.unwrap_or(false) {
        return Err(no_recording());
    }
    let mut resp = ServeFile::new(&path)
        .try_call(req)
        .await
        .map_err(|e| {
            ApiError::new(
                StatusCode::INTERNAL_SERVER_ERROR,
                format!("recording.rrd of run {id}: {e}"),
            )
        })?
        .map(Body::new);
    if resp.status() == StatusCode::NOT_FOUND {
        return Err(no_recording()); // removed since the check
    }
    let h = resp.headers_mut();
    h.insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static("application/octet-stream"),
    );
    if let Ok(v) = HeaderValue::from_str(&format!("attachment; filename=\"shellfrag-{id}.rrd\"")) {
        h.insert(header::CONTENT_DISPOSITION, v);
    }
    Ok(resp)
}

/// Cancels a queued or running run (its files stay); removes a finished one and its files.
async fn delete_run(State(app): State<Arc<App>>, RunId(id): RunId) -> Result<Response, ApiError> {
    let run = find(&app, &id)?;
    let before = app.cancel(&run, "cancelled by request");
    if before.is_terminal() {
        let run2 = run.clone();
        let app2 = app.clone();
        let removed = tokio::task::spawn_blocking(move || remove_finished(&app2, &run2)).await;
        return match removed
            .map_err(|e| e.to_string())
            .map(|r| r.map_err(|e| e.to_string()))
        {
            Ok(Ok(())) => Ok(StatusCode::NO_CONTENT.into_response()),
            Ok(Err(e)) | Err(e) => Err(ApiError::new(StatusCode::INTERNAL_SERVER_ERROR, e)),
        };
    }
    // The simulation checks the flag every step; wait (up to 2 s) for it to stop.
    let t0 = Instant::now();
    while !run.state().is_terminal() && t0.elapsed() < Duration::from_secs(2) {
        tokio::time::sleep(Duration::from_millis(2)).await;
    }
    let terminal = run.state().is_terminal();
    let mut v = status_json(&app, &run, false);
    v["cancel_requested"] = json!(true);
    let code = if terminal {
        StatusCode::OK
    } else {
        StatusCode::ACCEPTED
    };
    Ok((code, Json(v)).into_response())
}

/// Parses and checks a POSTed run config ([`shellfrag_files::config`]): 400 for a body that is
/// not a JSON object or has a wrong shape (types, unknown fields), 422 for values out of range
/// or over the server's limits.
pub fn parse_config(bytes: &[u8], app: &App) -> Result<RunConfig, ApiError> {
    body_text(bytes)
        .and_then(|text| load_product_config(text, &[], &app.limits()))
        .map_err(|e| {
            let status = match e.is_malformed() {
                true => StatusCode::BAD_REQUEST,
                false => StatusCode::UNPROCESSABLE_ENTITY,
            };
            ApiError::new(status, e.message()).field(e.field())
        })
}

async fn create_run(
    State(app): State<Arc<App>>,
    headers: HeaderMap,
    body: Body,
) -> Result<Response, ApiError> {
    let bytes = read_body(&app, &headers, body, "config").await?;
    let cfg = parse_config(&bytes, &app)?;
    let app2 = app.clone();
    let submitted = tokio::task::spawn_blocking(move || app2.submit(cfg))
        .await
        .map_err(|e| ApiError::new(StatusCode::INTERNAL_SERVER_ERROR, e.to_string()))?;
    let run = submitted.map_err(|e| match e {
        SubmitError::QueueFull => ApiError::new(
            StatusCode::SERVICE_UNAVAILABLE,
            format!(
                "the run queue is full ({} running, {} waiting); retry later",
                app.settings.max_concurrent, app.settings.queue_len
            ),
        ),
        SubmitError::ShuttingDown => ApiError::new(
            StatusCode::SERVICE_UNAVAILABLE,
            "the server is shutting down",
        ),
        SubmitError::Io(m) => ApiError::new(StatusCode::INTERNAL_SERVER_ERROR, m),
    })?;
    let v = status_json(&app, &run, false);
    let location = format!("/api/runs/{}", run.id);
    Ok((StatusCode::CREATED, [(header::LOCATION, location)], Json(v)).into_response())
}
