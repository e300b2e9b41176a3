//! # bomi-studio — the web application
//!
//! The HTTP + WebSocket server and the browser front end for imitation, fitting and
//! teleoperation (DESIGN.md §9). It holds no method logic the CLI lacks: the server
//! fits (`bomi_core` methods, [`bomi_core::eval::compare`]), runs the protocol, the
//! simulator, the tasks and the live pipeline; the browser only renders and sends the
//! operator's actions.
//!
//! * [`config`] — what a studio serves (address, source, sink, study folder) and its
//!   access token;
//! * [`auth`] — the token check on every request and the WebSocket's Origin check;
//! * [`assets`] — the front end embedded at build time (`web/dist`, or a page saying how
//!   to build it);
//! * [`messages`] — the WebSocket protocol: roles, operator actions, state and session
//!   messages;
//! * [`gamepad`] — which gamepad axis or buttons drive each DoF (remote condition);
//! * [`questionnaire`] — the console's NASA-TLX and preference answers;
//! * [`engine`] — the thread that owns the session: imitation, fitting and review,
//!   teleoperation trials;
//! * [`server`] — the axum application tying it together.

#![warn(missing_docs)]

pub mod assets;
pub mod auth;
pub mod config;
pub mod engine;
pub mod gamepad;
pub mod messages;
pub mod questionnaire;
pub mod server;

pub use config::StudioConfig;
pub use server::Studio;

/// Errors of the studio.
#[derive(Debug, thiserror::Error)]
pub enum StudioError {
    /// A configuration value is unusable (the message names it).
    #[error("{0}")]
    Config(String),
    /// An I/O operation failed (`what` says which).
    #[error("{what}: {source}")]
    Io {
        /// What was being done.
        what: String,
        /// The underlying error.
        source: std::io::Error,
    },
}

impl StudioError {
    /// An [`StudioError::Io`] saying what failed.
    pub fn io(what: impl Into<String>, source: std::io::Error) -> StudioError {
        StudioError::Io {
            what: what.into(),
            source,
        }
    }
}
