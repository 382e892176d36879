//! A request's body, at most `--max-body-bytes` (413 above, whether its `Content-Length`
//! says so or a chunked body grows past it).

use crate::api_error::ApiError;
use crate::registry::App;
use axum::body::{Body, Bytes};
use axum::http::{header, HeaderMap, StatusCode};

/// The body's bytes; a body over the limit is a 413 naming `field`.
pub async fn read_body(
    app: &App,
    headers: &HeaderMap,
    body: Body,
    field: &str,
) -> Result<Bytes, ApiError> {
    let max = app.settings.max_body_bytes;
    let too_big = || {
        ApiError::new(
            StatusCode::PAYLOAD_TOO_LARGE,
            format!("the request body exceeds {max} bytes (--max-body-bytes)"),
        )
        .field(field)
    };
    if let Some(len) = headers
        .get(header::CONTENT_LENGTH)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.parse::<u64>().ok())
    {
        if len > max as u64 {
            return Err(too_big());
        }
    }
    axum::body::to_bytes(body, max).await.map_err(|_| too_big())
}
