//! Who may use the server. With `--token` every `/api` request must show the token: as
//! `Authorization: Bearer <token>` (scripts, curl), as the HttpOnly, SameSite cookie the page
//! gets once from `POST /api/session` (a browser can put no header on a WebSocket upgrade or
//! a download link), or, on `recording.rrd` only, as `?token=` (the Rerun viewer opens a URL
//! and can send neither). The viewer page's own files are public. Without `--allow-origin`
//! no answer carries CORS headers, so another site's scripts cannot read them.

use crate::api_error::ApiError;
use crate::registry::App;
use crate::token::AccessToken;
use axum::body::Body;
use axum::extract::{Request, State};
use axum::http::{header, HeaderMap, HeaderValue, Method, StatusCode};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use std::sync::Arc;
use tower_http::cors::{AllowOrigin, CorsLayer};

/// The page's cookie that carries the token.
pub const SESSION_COOKIE: &str = "shellfrag_token";
/// How long the page's cookie lasts: 30 days, so the page asks about once a month.
const SESSION_MAX_AGE_S: u64 = 30 * 24 * 3600;
/// Largest body of `POST /api/session`.
const MAX_SESSION_BODY: usize = 8192;

/// Lets a request through when the server has no token or the request shows it; else 401.
pub async fn require_token(State(app): State<Arc<App>>, req: Request, next: Next) -> Response {
    match &app.settings.token {
        Some(token) if !shows_token(token, &req) => unauthorized(),
        _ => next.run(req).await,
    }
}

/// Whether any of the places a client may put the token holds it (each compared in constant
/// time, all of them compared).
fn shows_token(token: &AccessToken, req: &Request) -> bool {
    let headers = req.headers();
    let mut offered: Vec<&[u8]> = bearer(headers).into_iter().collect();
    offered.extend(cookies(headers, SESSION_COOKIE));
    let download = matches!(*req.method(), Method::GET | Method::HEAD)
        && req.uri().path().ends_with("/recording.rrd");
    if download {
        offered.extend(query_values(req.uri().query().unwrap_or(""), "token"));
    }
    offered
        .iter()
        .fold(false, |found, t| token.matches(t) | found)
}

/// The token of an `Authorization: Bearer <token>` header.
fn bearer(headers: &HeaderMap) -> Option<&[u8]> {
    let v = headers.get(header::AUTHORIZATION)?.as_bytes();
    let (scheme, rest) = v.split_at(v.iter().position(|&b| b == b' ')?);
    scheme
        .eq_ignore_ascii_case(b"bearer")
        .then(|| rest.trim_ascii())
}

/// The values of the cookies named `name` in every `Cookie` header.
fn cookies<'a>(headers: &'a HeaderMap, name: &'a str) -> impl Iterator<Item = &'a [u8]> + 'a {
    headers
        .get_all(header::COOKIE)
        .iter()
        .flat_map(|v| v.as_bytes().split(|&b| b == b';'))
        .filter_map(move |pair| {
            let pair = pair.trim_ascii();
            let eq = pair.iter().position(|&b| b == b'=')?;
            (&pair[..eq] == name.as_bytes()).then(|| &pair[eq + 1..])
        })
}

/// The values of the query parameter `name` (a token holds no character that needs
/// percent-encoding, so the raw value is compared).
fn query_values<'a>(query: &'a str, name: &'a str) -> impl Iterator<Item = &'a [u8]> + 'a {
    query
        .split('&')
        .filter_map(move |kv| kv.strip_prefix(name)?.strip_prefix('='))
        .map(str::as_bytes)
}

fn unauthorized() -> Response {
    let mut resp = ApiError::new(
        StatusCode::UNAUTHORIZED,
        "this server needs its access token: send `Authorization: Bearer <token>` \
         (the page asks for it once)",
    )
    .field("token")
    .into_response();
    resp.headers_mut().insert(
        header::WWW_AUTHENTICATE,
        HeaderValue::from_static("Bearer realm=\"shellfrag\""),
    );
    resp
}

/// `POST /api/session` with `{"token": "..."}`: the page trades the token for its cookie
/// (204 and `Set-Cookie`); 401 for a wrong token, 404 when the server has none.
pub async fn open_session(State(app): State<Arc<App>>, body: Body) -> Result<Response, ApiError> {
    let Some(token) = &app.settings.token else {
        return Err(ApiError::new(
            StatusCode::NOT_FOUND,
            "this server needs no token (it was started without --token)",
        ));
    };
    let bytes = axum::body::to_bytes(body, MAX_SESSION_BODY)
        .await
        .map_err(|_| {
            ApiError::new(
                StatusCode::PAYLOAD_TOO_LARGE,
                format!("the body exceeds {MAX_SESSION_BODY} bytes"),
            )
            .field("token")
        })?;
    let offered: serde_json::Value = serde_json::from_slice(&bytes).map_err(|e| {
        ApiError::new(
            StatusCode::BAD_REQUEST,
            format!("the body must be {{\"token\": \"...\"}}: {e}"),
        )
        .field("token")
    })?;
    let Some(offered) = offered.get("token").and_then(|t| t.as_str()) else {
        return Err(ApiError::new(
            StatusCode::BAD_REQUEST,
            "the body must be {\"token\": \"...\"} with the token as a string",
        )
        .field("token"));
    };
    if !token.matches(offered.trim().as_bytes()) {
        return Ok(unauthorized());
    }
    let cookie = format!(
        "{SESSION_COOKIE}={}; Path=/api; HttpOnly; SameSite=Strict; Max-Age={SESSION_MAX_AGE_S}",
        token.as_str()
    );
    Ok(with_cookie(cookie))
}

/// `DELETE /api/session`: the page forgets the token (its cookie expires).
pub async fn close_session() -> Response {
    with_cookie(format!(
        "{SESSION_COOKIE}=; Path=/api; HttpOnly; SameSite=Strict; Max-Age=0"
    ))
}

fn with_cookie(cookie: String) -> Response {
    let mut resp = StatusCode::NO_CONTENT.into_response();
    if let Ok(v) = HeaderValue::from_str(&cookie) {
        resp.headers_mut().insert(header::SET_COOKIE, v);
    }
    resp
}

/// The CORS layer for the origins of `--allow-origin` (none: no layer, so no CORS headers).
/// Pages of those origins send the token as a bearer header (the cookie is SameSite).
pub fn cors_layer(origins: &[String]) -> Option<CorsLayer> {
    if origins.is_empty() {
        return None;
    }
    let list: Vec<HeaderValue> = origins
        .iter()
        .filter_map(|o| HeaderValue::from_str(o).ok())
        .collect();
    Some(
        CorsLayer::new()
            .allow_origin(AllowOrigin::list(list))
            .allow_methods([Method::GET, Method::POST, Method::DELETE])
            .allow_headers([header::AUTHORIZATION, header::CONTENT_TYPE, header::ACCEPT])
            .expose_headers([header::LOCATION, header::CONTENT_DISPOSITION]),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_token_is_found_in_a_bearer_header_a_cookie_or_a_download_query() {
        let t = AccessToken::parse("0123456789abcdef", "--token").unwrap();
        let req = |uri: &str, h: &[(&str, &str)]| {
            let mut b = Request::builder().uri(uri);
            for (k, v) in h {
                b = b.header(*k, *v);
            }
            b.body(Body::empty()).unwrap()
        };
        let bearer = [("authorization", "Bearer 0123456789abcdef")];
        assert!(shows_token(&t, &req("/api/runs", &bearer)));
        let lower = [("authorization", "bearer   0123456789abcdef ")];
        assert!(shows_token(&t, &req("/api/runs", &lower)));
        let basic = [("authorization", "Basic 0123456789abcdef")];
        assert!(!shows_token(&t, &req("/api/runs", &basic)));
        let cookie = [("cookie", "a=b; shellfrag_token=0123456789abcdef")];
        assert!(shows_token(&t, &req("/api/runs", &cookie)));
        let other = [("cookie", "xshellfrag_token=0123456789abcdef")];
        assert!(!shows_token(&t, &req("/api/runs", &other)));
        let rrd = "/api/runs/x/recording.rrd?token=0123456789abcdef";
        assert!(shows_token(&t, &req(rrd, &[])));
        let series = "/api/runs/x/series.csv?token=0123456789abcdef";
        assert!(!shows_token(&t, &req(series, &[])));
        assert!(!shows_token(&t, &req("/api/runs", &[])));
    }
}
