//! The front end, embedded at build time.
//!
//! `build.rs` builds `web/` with npm when `web/dist` is missing or older than its
//! sources and copies the result to `$OUT_DIR/web`; without npm it puts there a page
//! that says how to build the front end. Either way the binary serves what is there.

use axum::http::header::{CACHE_CONTROL, CONTENT_TYPE};
use axum::http::{StatusCode, Uri};
use axum::response::{IntoResponse, Response};
use include_dir::{include_dir, Dir};

static WEB: Dir<'_> = include_dir!("$OUT_DIR/web");

/// Whether the real front end is embedded (false: the fallback page).
pub fn front_end_built() -> bool {
    WEB.get_file("participant.html").is_some()
}

/// The embedded file at `path` (no leading slash), if any.
pub fn file(path: &str) -> Option<&'static [u8]> {
    WEB.get_file(path).map(|f| f.contents())
}

/// The media type for a file name.
pub fn content_type(path: &str) -> &'static str {
    match path.rsplit('.').next().unwrap_or("") {
        "html" => "text/html; charset=utf-8",
        "js" | "mjs" => "text/javascript; charset=utf-8",
        "css" => "text/css; charset=utf-8",
        "json" => "application/json",
        "svg" => "image/svg+xml",
        "png" => "image/png",
        "ico" => "image/x-icon",
        "wasm" => "application/wasm",
        _ => "application/octet-stream",
    }
}

/// Serves the embedded file for `uri`: `/` is the console, `/participant` the
/// participant display; unknown paths are 404.
pub async fn serve(uri: Uri) -> Response {
    let path = match uri.path().trim_start_matches('/') {
        "" | "console" => "index.html",
        "participant" => "participant.html",
        p => p,
    };
    let path = if file(path).is_none() && !front_end_built() && path.ends_with(".html") {
        "index.html"
    } else {
        path
    };
    match file(path) {
        Some(bytes) => {
            let cache = if path.starts_with("assets/") {
                "public, max-age=31536000, immutable"
            } else {
                "no-cache"
            };
            (
                [(CONTENT_TYPE, content_type(path)), (CACHE_CONTROL, cache)],
                bytes,
            )
                .into_response()
        }
        None => (StatusCode::NOT_FOUND, format!("no such page: /{path}\n")).into_response(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_index_page_is_always_embedded() {
        let index = std::str::from_utf8(file("index.html").unwrap()).unwrap();
        assert!(index.contains("bomi studio"));
        assert_eq!(
            content_type("assets/a.js"),
            "text/javascript; charset=utf-8"
        );
    }
}
