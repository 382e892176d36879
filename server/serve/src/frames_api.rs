//! `GET /api/runs/{id}/frames` and `GET /api/runs/{id}/frames/{index}`: the replay frames a
//! finished run stored ([`crate::replay`]), served from its `frames.json` and `frames.bin`.

use crate::api_error::ApiError;
use crate::lookup::{find, not_finished};
use crate::registry::App;
use crate::run_id::RunId;
use axum::extract::{Path, State};
use axum::http::{header, StatusCode};
use axum::response::{IntoResponse, Response};
use serde::Deserialize;
use std::collections::HashMap;
use std::io::{Read, Seek, SeekFrom};
use std::path::{Path as FsPath, PathBuf};
use std::sync::Arc;

#[derive(Deserialize)]
struct Entry {
    offset: u64,
    bytes: u64,
}

#[derive(Deserialize)]
struct Index {
    frames: Vec<Entry>,
}

/// The run directory of a finished run that has stored frames.
fn frames_dir(app: &App, id: &str) -> Result<PathBuf, ApiError> {
    let run = find(app, id)?;
    let state = run.state();
    if !state.is_terminal() {
        return Err(not_finished(state, "its frames are"));
    }
    let dir = run.dir.clone();
    if !dir.join("frames.json").is_file() {
        return Err(ApiError::new(
            StatusCode::NOT_FOUND,
            format!(
                "run {id} has no stored frames (it ended before the simulation ran, or an \
                 older server ran it)"
            ),
        )
        .field("id"));
    }
    Ok(dir)
}

fn internal(e: impl std::fmt::Display) -> ApiError {
    ApiError::new(StatusCode::INTERNAL_SERVER_ERROR, e.to_string())
}

/// The index: `{"frames": [{"step", "t", "offset", "bytes"}, ...]}` (t in R/c).
pub async fn get_index(
    State(app): State<Arc<App>>,
    RunId(id): RunId,
) -> Result<Response, ApiError> {
    let dir = frames_dir(&app, &id)?;
    let bytes = tokio::fs::read(dir.join("frames.json"))
        .await
        .map_err(internal)?;
    Ok(([(header::CONTENT_TYPE, "application/json")], bytes).into_response())
}

/// Frame `index` (0-based, in time order): one binary frame message (docs/protocol.md).
pub async fn get_frame(
    State(app): State<Arc<App>>,
    RunId(id): RunId,
    Path(params): Path<HashMap<String, String>>,
) -> Result<Response, ApiError> {
    let dir = frames_dir(&app, &id)?;
    let text = params.get("index").map(String::as_str).unwrap_or("");
    let index: usize = text.parse().map_err(|_| {
        ApiError::new(
            StatusCode::BAD_REQUEST,
            format!("index must be a frame number (0, 1, ...), got `{text}`"),
        )
        .field("index")
    })?;
    let bytes = tokio::task::spawn_blocking(move || read_frame(&dir, index))
        .await
        .map_err(internal)??;
    Ok(([(header::CONTENT_TYPE, "application/octet-stream")], bytes).into_response())
}

fn read_frame(dir: &FsPath, index: usize) -> Result<Vec<u8>, ApiError> {
    let text = std::fs::read(dir.join("frames.json")).map_err(internal)?;
    let list: Index = serde_json::from_slice(&text).map_err(internal)?;
    let n = list.frames.len();
    let e = list.frames.get(index).ok_or_else(|| {
        ApiError::new(
            StatusCode::NOT_FOUND,
            format!(
                "index must be in 0 ..= {}, got {index}",
                n.saturating_sub(1)
            ),
        )
        .field("index")
    })?;
    let mut f = std::fs::File::open(dir.join("frames.bin")).map_err(internal)?;
    f.seek(SeekFrom::Start(e.offset)).map_err(internal)?;
    let mut out = vec![0; e.bytes as usize];
    f.read_exact(&mut out).map_err(internal)?;
    Ok(out)
}
