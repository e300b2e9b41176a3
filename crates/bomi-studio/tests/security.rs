//! The studio's access control: the token on every HTTP and WebSocket request, the
//! WebSocket's Origin, and a participant page that can never arm.

mod common;

use std::time::Duration;

use futures_util::{SinkExt, StreamExt};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::TcpStream;
use tokio_tungstenite::tungstenite::client::IntoClientRequest;
use tokio_tungstenite::tungstenite::http::HeaderValue;
use tokio_tungstenite::tungstenite::{Error as WsError, Message};

const TOKEN: &str = "0123456789abcdef0123456789abcdef";

/// A plain HTTP/1.1 GET; returns the status code and the response head.
async fn get(addr: std::net::SocketAddr, path: &str, cookie: Option<&str>) -> (u16, String) {
    let mut s = TcpStream::connect(addr).await.unwrap();
    let cookie = cookie.map_or(String::new(), |c| format!("Cookie: {c}\r\n"));
    let req = format!("GET {path} HTTP/1.1\r\nHost: {addr}\r\n{cookie}Connection: close\r\n\r\n");
    s.write_all(req.as_bytes()).await.unwrap();
    let mut buf = Vec::new();
    s.read_to_end(&mut buf).await.unwrap();
    let text = String::from_utf8_lossy(&buf).into_owned();
    let status = text
        .split_whitespace()
        .nth(1)
        .and_then(|c| c.parse().ok())
        .expect("an HTTP status line");
    (status, text)
}

type Ws = tokio_tungstenite::WebSocketStream<tokio_tungstenite::MaybeTlsStream<TcpStream>>;

/// Opens `/ws` with `query` and `origin`.
async fn ws(addr: std::net::SocketAddr, query: &str, origin: &str) -> Result<Ws, WsError> {
    let mut req = format!("ws://{addr}/ws?{query}")
        .into_client_request()
        .unwrap();
    req.headers_mut()
        .insert("Origin", HeaderValue::from_str(origin).unwrap());
    tokio_tungstenite::connect_async(req).await.map(|(s, _)| s)
}

fn status_of(e: &WsError) -> u16 {
    match e {
        WsError::Http(r) => r.status().as_u16(),
        other => panic!("expected an HTTP refusal, got {other}"),
    }
}

/// Sends an action and returns the answer (skipping state and session messages).
async fn act(ws: &mut Ws, action: &str) -> serde_json::Value {
    ws.send(Message::Text(action.into())).await.unwrap();
    let deadline = tokio::time::Instant::now() + Duration::from_secs(10);
    loop {
        let msg = tokio::time::timeout_at(deadline, ws.next())
            .await
            .expect("an answer within 10 s")
            .expect("the socket stays open")
            .unwrap();
        if let Message::Text(t) = msg {
            let v: serde_json::Value = serde_json::from_str(&t).unwrap();
            if v["type"] == "ok" || v["type"] == "error" {
                return v;
            }
        }
    }
}

/// The next state message.
async fn next_state(ws: &mut Ws) -> serde_json::Value {
    loop {
        if let Message::Text(t) = ws.next().await.unwrap().unwrap() {
            let v: serde_json::Value = serde_json::from_str(&t).unwrap();
            if v["type"] == "state" {
                return v;
            }
        }
    }
}

/// A session of participant 1 with the quadrotor.
const SETUP: &str = r#"{"action":"setup","participant":"1","robot":"quadrotor"}"#;

/// A studio without a token (its study in `study`) and a console and a participant
/// socket to it.
async fn console_and_participant(study: &std::path::Path) -> (common::Running, Ws, Ws) {
    let s = common::start(study, None).await;
    let own = format!("http://{}", s.addr);
    let console = ws(s.addr, "role=console", &own).await.unwrap();
    let participant = ws(s.addr, "role=participant", &own).await.unwrap();
    (s, console, participant)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn http_needs_the_token() {
    let dir = tempfile::tempdir().unwrap();
    let s = common::start(dir.path(), Some(TOKEN)).await;
    assert!(s.url.ends_with(&format!("/?token={TOKEN}")), "{}", s.url);
    let (code, body) = get(s.addr, "/", None).await;
    assert_eq!(code, 401, "{body}");
    assert!(body.contains("access token"), "{body}");
    assert_eq!(get(s.addr, "/?token=wrong", None).await.0, 401);
    assert_eq!(
        get(s.addr, "/participant", Some("bomi_token=nope")).await.0,
        401
    );
    let (code, head) = get(s.addr, &format!("/?token={TOKEN}"), None).await;
    assert_eq!(code, 200);
    // The console, or — in a build without npm — the page saying how to build it.
    assert_eq!(
        head.contains("npm run build"),
        !bomi_studio::assets::front_end_built(),
        "{head}"
    );
    assert!(
        head.to_ascii_lowercase()
            .contains(&format!("set-cookie: bomi_token={TOKEN}")),
        "{head}"
    );
    let (code, _) = get(s.addr, "/", Some(&format!("other=1; bomi_token={TOKEN}"))).await;
    assert_eq!(code, 200);
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn websocket_needs_the_token_and_its_own_origin() {
    let dir = tempfile::tempdir().unwrap();
    let s = common::start(dir.path(), Some(TOKEN)).await;
    let own = format!("http://{}", s.addr);
    let e = ws(s.addr, "role=console", &own).await.expect_err("refused");
    assert_eq!(status_of(&e), 401);
    let e = ws(s.addr, "role=console&token=bad", &own)
        .await
        .expect_err("refused");
    assert_eq!(status_of(&e), 401);
    let q = format!("role=console&token={TOKEN}");
    for foreign in ["http://evil.example", "http://127.0.0.1:1", "null"] {
        let e = ws(s.addr, &q, foreign).await.expect_err("refused");
        assert_eq!(status_of(&e), 403, "{foreign}");
    }
    let mut c = ws(s.addr, &q, &own).await.expect("accepted");
    let first = c.next().await.unwrap().unwrap();
    let v: serde_json::Value = serde_json::from_str(first.to_text().unwrap()).unwrap();
    assert_eq!(v["type"], "session");
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_participant_page_can_never_arm() {
    let dir = tempfile::tempdir().unwrap();
    let (s, mut console, mut participant) = console_and_participant(dir.path()).await;
    let r = act(&mut participant, SETUP).await;
    assert_eq!(r["type"], "error", "{r}");
    assert_eq!(act(&mut console, SETUP).await["type"], "ok");
    let r = act(&mut console, r#"{"action":"trial","condition":"gamepad"}"#).await;
    assert_eq!(r["type"], "ok", "{r}");
    act(&mut console, r#"{"action":"disarm"}"#).await;
    for _ in 0..3 {
        let r = act(&mut participant, r#"{"action":"arm"}"#).await;
        assert_eq!(r["type"], "error");
        assert!(
            r["message"]
                .as_str()
                .unwrap()
                .contains("participant page cannot arm"),
            "{r}"
        );
    }
    // The console's own disarm holds: the shaper reports disarmed, not armed.
    let st = next_state(&mut participant).await;
    assert_eq!(st["activity"], "trial");
    assert_ne!(st["shaper"], "armed", "{st}");
    assert_eq!(
        act(&mut console, r#"{"action":"stop"}"#).await["type"],
        "ok"
    );
    assert!(dir.path().join("trials.tsv").exists());
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn only_the_console_answers_questionnaires_and_only_for_conditions_run() {
    let dir = tempfile::tempdir().unwrap();
    let (s, mut console, mut participant) = console_and_participant(dir.path()).await;
    assert_eq!(act(&mut console, SETUP).await["type"], "ok");
    let tlx = r#"{"action":"tlx","condition":"remote","ratings":[10,20,30,40,50,60]}"#;
    let r = act(&mut console, tlx).await;
    assert!(
        r["message"].as_str().unwrap().contains("trial block first"),
        "{r}"
    );
    let trial = r#"{"action":"trial","condition":"gamepad"}"#;
    assert_eq!(act(&mut console, trial).await["type"], "ok");
    assert_eq!(
        act(&mut console, r#"{"action":"stop"}"#).await["type"],
        "ok"
    );
    let r = act(&mut participant, tlx).await;
    assert!(
        r["message"]
            .as_str()
            .unwrap()
            .contains("participant page cannot tlx"),
        "{r}"
    );
    let path = dir.path().join("questionnaires.tsv");
    assert!(!path.exists(), "the participant's answer was stored");
    let bad = r#"{"action":"tlx","condition":"remote","ratings":[10,20,30,140,50,60]}"#;
    let r = act(&mut console, bad).await;
    assert!(
        r["message"].as_str().unwrap().contains("performance"),
        "{r}"
    );
    let r = act(
        &mut console,
        r#"{"action":"preference","preferred":"synergy-reduced"}"#,
    )
    .await;
    assert!(
        r["message"]
            .as_str()
            .unwrap()
            .contains("conditions run: remote"),
        "{r}"
    );
    assert_eq!(act(&mut console, tlx).await["type"], "ok");
    let text = std::fs::read_to_string(&path).unwrap();
    let rows: Vec<&str> = text.lines().skip(1).collect();
    assert_eq!(rows.len(), 1, "{text}");
    assert!(
        rows[0].starts_with("sub-01\tses-01\tquadrotor\tremote\tnasa-tlx\t10\t20\t30\t40\t50\t60"),
        "{text}"
    );
    assert!(rows[0].contains("\t35\t"), "raw TLX 35: {text}");
    s.stop().await;
}
