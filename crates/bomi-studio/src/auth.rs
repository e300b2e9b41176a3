//! Access control: the token on every HTTP and WebSocket request, and the WebSocket's
//! Origin.
//!
//! A request carries the token as the query parameter `token` or the cookie
//! [`COOKIE_NAME`]; a page opened with a correct `?token=` gets the cookie, so its assets and
//! its WebSocket pass too. The WebSocket upgrade also needs an `Origin` header whose
//! host and port are the `Host` the studio is served from, so that no other web site
//! open in the operator's browser can drive the session.

use axum::extract::{Request, State};
use axum::http::header::{COOKIE, HOST, ORIGIN, SET_COOKIE};
use axum::http::{HeaderMap, HeaderValue, StatusCode};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};

/// The cookie that carries the token.
pub const COOKIE_NAME: &str = "bomi_token";

/// Compares two strings in time independent of where they differ.
fn same(a: &str, b: &str) -> bool {
    a.len() == b.len()
        && a.bytes()
            .zip(b.bytes())
            .fold(0u8, |acc, (x, y)| acc | (x ^ y))
            == 0
}

/// The value of query parameter `key` in `query` (tokens are hex: no decoding needed).
pub fn query_param<'a>(query: &'a str, key: &str) -> Option<&'a str> {
    query
        .split('&')
        .filter_map(|kv| kv.split_once('='))
        .find(|(k, _)| *k == key)
        .map(|(_, v)| v)
}

/// The token cookie's value among the request's cookies.
fn cookie_token(headers: &HeaderMap) -> Option<&str> {
    headers
        .get_all(COOKIE)
        .iter()
        .filter_map(|v| v.to_str().ok())
        .flat_map(|v| v.split(';'))
        .filter_map(|c| c.trim().split_once('='))
        .find(|(k, _)| *k == COOKIE_NAME)
        .map(|(_, v)| v)
}

/// Middleware: refuses (401) a request without the right token when the studio has
/// one; sets the cookie when the token came in the query.
pub async fn require_token(
    State(token): State<Option<String>>,
    request: Request,
    next: Next,
) -> Response {
    let Some(token) = token else {
        return next.run(request).await;
    };
    let from_query = request
        .uri()
        .query()
        .and_then(|q| query_param(q, "token"))
        .is_some_and(|t| same(t, &token));
    let from_cookie = cookie_token(request.headers()).is_some_and(|t| same(t, &token));
    if !(from_query || from_cookie) {
        return (
            StatusCode::UNAUTHORIZED,
            "bomi studio: missing or wrong access token. Open the URL that `bomi studio` \
             printed at start (it ends in ?token=…).\n",
        )
            .into_response();
    }
    let mut response = next.run(request).await;
    if from_query && !from_cookie {
        let cookie = format!("{COOKIE_NAME}={token}; Path=/; HttpOnly; SameSite=Strict");
        if let Ok(v) = HeaderValue::from_str(&cookie) {
            response.headers_mut().append(SET_COOKIE, v);
        }
    }
    response
}

/// Checks that the request's `Origin` is the studio itself (its host and port equal
/// the `Host` header): `Err` says why not.
pub fn check_origin(headers: &HeaderMap) -> Result<(), String> {
    let host = headers
        .get(HOST)
        .and_then(|v| v.to_str().ok())
        .ok_or("the request has no Host header")?;
    let origin = headers
        .get(ORIGIN)
        .and_then(|v| v.to_str().ok())
        .ok_or("the WebSocket request has no Origin header")?;
    let authority = origin
        .strip_prefix("http://")
        .or_else(|| origin.strip_prefix("https://"))
        .ok_or_else(|| format!("Origin `{origin}` is not an http(s) origin"))?;
    if authority.eq_ignore_ascii_case(host) {
        Ok(())
    } else {
        Err(format!(
            "Origin `{origin}` is not this studio (`{host}`): only the studio's own pages may connect"
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn headers(pairs: &[(&'static str, &str)]) -> HeaderMap {
        let mut h = HeaderMap::new();
        for (k, v) in pairs {
            h.append(*k, HeaderValue::from_str(v).unwrap());
        }
        h
    }

    #[test]
    fn origin_must_be_the_host() {
        let ok = headers(&[
            ("host", "127.0.0.1:8750"),
            ("origin", "http://127.0.0.1:8750"),
        ]);
        assert!(check_origin(&ok).is_ok());
        for bad in [
            headers(&[
                ("host", "127.0.0.1:8750"),
                ("origin", "http://evil.example"),
            ]),
            headers(&[
                ("host", "127.0.0.1:8750"),
                ("origin", "http://127.0.0.1:8751"),
            ]),
            headers(&[("host", "127.0.0.1:8750"), ("origin", "null")]),
            headers(&[("host", "127.0.0.1:8750")]),
        ] {
            assert!(check_origin(&bad).is_err(), "{bad:?}");
        }
    }

    #[test]
    fn tokens_come_from_query_or_cookie() {
        assert_eq!(
            query_param("role=console&token=ab12", "token"),
            Some("ab12")
        );
        assert_eq!(query_param("role=console", "token"), None);
        let h = headers(&[("cookie", "a=1; bomi_token=xyz; b=2")]);
        assert_eq!(cookie_token(&h), Some("xyz"));
        assert!(same("abc", "abc") && !same("abc", "abd") && !same("abc", "ab"));
    }
}
