//! The front end, embedded at build time.
//!
//! `build.rs` builds `web/` with npm when `web/dist` is missing or older than its
//! sources and copies the result to `$OUT_DIR/web`; without npm it embeds nothing and
//! says why, and the studio serves a page that says how to build the front end
//! ([`fallback_page`]). Either way the crate builds and the server runs.

use axum::http::header::{CACHE_CONTROL, CONTENT_TYPE};
use axum::http::{StatusCode, Uri};
use axum::response::{IntoResponse, Response};
use include_dir::{include_dir, Dir};

static WEB: Dir<'_> = include_dir!("$OUT_DIR/web");

/// Why the front end is not embedded (the build script's reason), empty when it is.
const MISSING: &str = env!("BOMI_STUDIO_FRONT_END_MISSING");

/// Whether the real front end is embedded (false: the fallback page).
pub fn front_end_built() -> bool {
    MISSING.is_empty()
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
/// participant display; unknown paths are 404. Without a front end every page is the
/// [`fallback_page`].
pub async fn serve(uri: Uri) -> Response {
    respond(&WEB, MISSING, uri.path())
}

/// The response for `path` from `web`; `missing` is why there is no front end (empty
/// when there is one).
fn respond(web: &Dir<'static>, missing: &str, path: &str) -> Response {
    let path = match path.trim_start_matches('/') {
        "" | "console" => "index.html",
        "participant" => "participant.html",
        p => p,
    };
    if !missing.is_empty() && path.ends_with(".html") {
        let headers = [
            (CONTENT_TYPE, content_type(path)),
            (CACHE_CONTROL, "no-cache"),
        ];
        return (headers, fallback_page(missing)).into_response();
    }
    match web.get_file(path) {
        Some(f) => {
            let cache = if path.starts_with("assets/") {
                "public, max-age=31536000, immutable"
            } else {
                "no-cache"
            };
            let headers = [(CONTENT_TYPE, content_type(path)), (CACHE_CONTROL, cache)];
            (headers, f.contents()).into_response()
        }
        None => (StatusCode::NOT_FOUND, format!("no such page: /{path}\n")).into_response(),
    }
}

/// The page served instead of the front end when the binary was built without it:
/// `why` (HTML-escaped) and how to build it.
pub fn fallback_page(why: &str) -> String {
    let why = why
        .replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;");
    format!(
        r#"<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>bomi studio — front end not built</title>
<style>body{{font-family:system-ui,sans-serif;max-width:44em;margin:3em auto;line-height:1.5}}code,pre{{background:#eee;padding:.1em .3em}}</style>
</head><body>
<h1>bomi studio</h1>
<p>The server is running, but this binary was built without its front end ({why}).</p>
<p>Install Node.js 20 or newer with npm, then build the front end and the binary again:</p>
<pre>cd web
npm ci
npm run build
cd ..
cargo build --release -p bomi-cli</pre>
<p>(The crate's build script does the same by itself whenever npm is on the PATH.)</p>
</body></html>
"#
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use include_dir::{DirEntry, File};

    /// A front end of two files.
    static BUILT: Dir<'_> = Dir::new(
        "",
        &[
            DirEntry::File(File::new("index.html", b"<title>bomi studio</title>")),
            DirEntry::File(File::new("assets/a.js", b"export {}")),
        ],
    );

    async fn body(r: Response) -> (StatusCode, String) {
        let status = r.status();
        let bytes = axum::body::to_bytes(r.into_body(), 1 << 20).await.unwrap();
        (status, String::from_utf8(bytes.to_vec()).unwrap())
    }

    #[tokio::test]
    async fn without_a_front_end_every_page_says_how_to_build_it() {
        let empty = Dir::new("", &[]);
        let why = "npm is not available (No such file or directory)";
        for page in ["/", "/console", "/participant", "/other.html"] {
            let (status, text) = body(respond(&empty, why, page)).await;
            assert_eq!(status, StatusCode::OK, "{page}");
            assert!(text.contains(why), "{page}: {text}");
            assert!(text.contains("npm ci") && text.contains("npm run build"));
        }
        let (status, _) = body(respond(&empty, why, "/assets/a.js")).await;
        assert_eq!(status, StatusCode::NOT_FOUND);
        assert!(fallback_page("a <b> & c").contains("a &lt;b&gt; &amp; c"));
    }

    #[tokio::test]
    async fn a_built_front_end_is_served_with_its_media_types() {
        let (status, text) = body(respond(&BUILT, "", "/")).await;
        assert_eq!(
            (status, text.as_str()),
            (StatusCode::OK, "<title>bomi studio</title>")
        );
        let r = respond(&BUILT, "", "/assets/a.js");
        assert_eq!(r.headers()[CONTENT_TYPE], "text/javascript; charset=utf-8");
        assert!(r.headers()[CACHE_CONTROL]
            .to_str()
            .unwrap()
            .contains("immutable"));
        let (status, _) = body(respond(&BUILT, "", "/participant")).await;
        assert_eq!(status, StatusCode::NOT_FOUND);
    }

    #[test]
    fn the_build_said_whether_the_front_end_is_embedded() {
        assert_eq!(
            front_end_built(),
            WEB.get_file("participant.html").is_some()
        );
    }
}
