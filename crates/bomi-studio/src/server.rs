//! The axum application: the embedded pages, `/ws` for the pages' sockets, the token
//! check on everything ([`crate::auth`]), and a clean end (the engine disarms and sends
//! the safe values).

use std::future::Future;
use std::net::SocketAddr;
use std::sync::mpsc::Sender;

use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::extract::State;
use axum::http::{HeaderMap, StatusCode, Uri};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use axum::Router;
use tokio::net::TcpListener;
use tokio::sync::oneshot;

use crate::auth;
use crate::config::{url_for, StudioConfig};
use crate::engine::{self, Channels, EngineHandle, EngineSettings, Request};
use crate::messages::{reply_json, Action, Role};
use crate::{assets, StudioError};

/// What every socket task shares.
#[derive(Clone)]
struct App {
    engine: Sender<Request>,
    state: tokio::sync::watch::Receiver<std::sync::Arc<str>>,
    session: tokio::sync::watch::Receiver<std::sync::Arc<str>>,
}

/// A bound studio, ready to [`Studio::run`].
pub struct Studio {
    listener: TcpListener,
    token: Option<String>,
    engine: EngineHandle,
    app: App,
}

impl Studio {
    /// Binds the address and starts the engine.
    pub async fn bind(config: StudioConfig) -> Result<Studio, StudioError> {
        let listener = TcpListener::bind(config.listen)
            .await
            .map_err(|e| StudioError::io(format!("listening on {}", config.listen), e))?;
        let (engine, Channels { state, session }) = engine::spawn(EngineSettings {
            source: config.source,
            sink: config.sink,
            study: config.study,
        })?;
        Ok(Studio {
            listener,
            token: config.token,
            app: App {
                engine: engine.sender(),
                state,
                session,
            },
            engine,
        })
    }

    /// The address it listens on.
    pub fn local_addr(&self) -> Result<SocketAddr, StudioError> {
        self.listener
            .local_addr()
            .map_err(|e| StudioError::io("reading the bound address", e))
    }

    /// The console's URL (with the token, when there is one).
    pub fn url(&self) -> Result<String, StudioError> {
        Ok(url_for(self.local_addr()?, self.token.as_deref(), ""))
    }

    /// The participant display's URL (with the token, when there is one).
    pub fn participant_url(&self) -> Result<String, StudioError> {
        Ok(url_for(
            self.local_addr()?,
            self.token.as_deref(),
            "participant",
        ))
    }

    /// Serves until `shutdown` completes, then ends the session safely.
    pub async fn run(
        self,
        shutdown: impl Future<Output = ()> + Send + 'static,
    ) -> Result<(), StudioError> {
        let router = Router::new()
            .route("/ws", get(socket))
            .fallback(get(|uri: Uri| assets::serve(uri)))
            .with_state(self.app)
            .layer(axum::middleware::from_fn_with_state(
                self.token,
                auth::require_token,
            ));
        let served = axum::serve(self.listener, router)
            .with_graceful_shutdown(shutdown)
            .await;
        tokio::task::spawn_blocking(move || self.engine.shutdown())
            .await
            .map_err(|e| StudioError::Config(format!("stopping the engine: {e}")))?;
        served.map_err(|e| StudioError::io("serving", e))
    }
}

/// Runs a studio until Ctrl-C, on a runtime of its own; `ready` is called once it
/// listens (to print its URLs).
pub fn serve_until_ctrl_c(
    config: StudioConfig,
    ready: impl FnOnce(&Studio) -> Result<(), StudioError>,
) -> Result<(), StudioError> {
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .map_err(|e| StudioError::io("starting the async runtime", e))?;
    runtime.block_on(async move {
        let studio = Studio::bind(config).await?;
        ready(&studio)?;
        studio
            .run(async {
                let _ = tokio::signal::ctrl_c().await;
            })
            .await
    })
}

/// `/ws?role=…`: checks the Origin and the role, then upgrades.
async fn socket(
    State(app): State<App>,
    headers: HeaderMap,
    uri: Uri,
    upgrade: WebSocketUpgrade,
) -> Response {
    if let Err(why) = auth::check_origin(&headers) {
        return (StatusCode::FORBIDDEN, format!("bomi studio: {why}\n")).into_response();
    }
    let role = uri
        .query()
        .and_then(|q| auth::query_param(q, "role"))
        .unwrap_or("console");
    let role = match Role::parse(role) {
        Ok(r) => r,
        Err(why) => return (StatusCode::BAD_REQUEST, format!("{why}\n")).into_response(),
    };
    upgrade.on_upgrade(move |ws| client(ws, role, app))
}

/// One page's socket: the session once and on change, every live state, and the
/// page's actions passed to the engine (refused for a participant page).
async fn client(mut ws: WebSocket, role: Role, mut app: App) {
    let first = app.session.borrow_and_update().clone();
    if ws.send(Message::Text(first.as_ref().into())).await.is_err() {
        return;
    }
    loop {
        tokio::select! {
            incoming = ws.recv() => {
                let text = match incoming {
                    Some(Ok(Message::Text(t))) => t,
                    Some(Ok(Message::Close(_))) | None | Some(Err(_)) => return,
                    Some(Ok(_)) => continue,
                };
                let (name, result) = act(&app, role, text.as_str()).await;
                let quiet = name == "gamepad" && result.is_ok();
                if !quiet && ws.send(Message::Text(reply_json(&name, &result).into())).await.is_err() {
                    return;
                }
            }
            changed = app.session.changed() => {
                if changed.is_err() { return; }
                let text = app.session.borrow_and_update().clone();
                if ws.send(Message::Text(text.as_ref().into())).await.is_err() { return; }
            }
            changed = app.state.changed() => {
                if changed.is_err() { return; }
                let text = app.state.borrow_and_update().clone();
                if ws.send(Message::Text(text.as_ref().into())).await.is_err() { return; }
            }
        }
    }
}

/// Parses and checks an action and has the engine do it.
async fn act(app: &App, role: Role, text: &str) -> (String, Result<(), String>) {
    let action: Action = match serde_json::from_str(text) {
        Ok(a) => a,
        Err(e) => return ("unknown".into(), Err(format!("not an action: {e}"))),
    };
    let name = action.name().to_string();
    if !action.allowed_for(role) {
        let why = format!(
            "the {} page cannot {name}: only the operator console acts",
            role.name()
        );
        return (name, Err(why));
    }
    let (tx, rx) = oneshot::channel();
    if app.engine.send(Request::Act(action, tx)).is_err() {
        return (name, Err("the studio is shutting down".into()));
    }
    let result = rx
        .await
        .unwrap_or_else(|_| Err("the studio is shutting down".into()));
    (name, result)
}
