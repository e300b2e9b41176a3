//! What a studio serves, and its access token.
//!
//! On a loopback address (the default, `127.0.0.1:8750`) the studio needs no token. On
//! any other address it generates a random one, printed in the URL at start (as Jupyter
//! does) and checked on every HTTP and WebSocket request ([`crate::auth`]).

use std::net::SocketAddr;
use std::path::PathBuf;

use crate::StudioError;

/// The default address: loopback only.
pub const DEFAULT_LISTEN: &str = "127.0.0.1:8750";

/// The default source: synthetic participant 1 (the demo mode).
pub const DEFAULT_SOURCE: &str = "synthetic://1";

/// A studio's settings.
#[derive(Debug, Clone, PartialEq)]
pub struct StudioConfig {
    /// Where to listen.
    pub listen: SocketAddr,
    /// The default source spec offered on the console (any `bomi_live::source` spec).
    pub source: String,
    /// A sink for the teleoperation commands besides the simulator (`udp://…`,
    /// `mavlink://…`), if any.
    pub sink: Option<String>,
    /// The study folder.
    pub study: PathBuf,
    /// The access token; `None` on loopback ([`StudioConfig::new`] decides).
    pub token: Option<String>,
}

impl StudioConfig {
    /// Settings for `listen`, with a fresh random token unless the address is loopback.
    pub fn new(
        listen: SocketAddr,
        source: String,
        sink: Option<String>,
        study: PathBuf,
    ) -> Result<StudioConfig, StudioError> {
        let token = if listen.ip().is_loopback() {
            None
        } else {
            Some(random_token()?)
        };
        Ok(StudioConfig {
            listen,
            source,
            sink,
            study,
            token,
        })
    }
}

/// 128 random bits from the operating system, as 32 hex digits.
pub fn random_token() -> Result<String, StudioError> {
    let mut bytes = [0u8; 16];
    getrandom::fill(&mut bytes).map_err(|e| {
        StudioError::Config(format!(
            "cannot draw a random access token from the operating system: {e}"
        ))
    })?;
    Ok(bytes.iter().map(|b| format!("{b:02x}")).collect())
}

/// The URL of `page` (`""` for the console, `participant`) of a studio bound at `addr`
/// with `token`: an unspecified address (`0.0.0.0`, `::`) is shown as this machine's
/// loopback, which reaches it too.
pub fn url_for(addr: SocketAddr, token: Option<&str>, page: &str) -> String {
    let host = match addr.ip() {
        ip if ip.is_unspecified() && ip.is_ipv4() => "127.0.0.1".to_string(),
        ip if ip.is_unspecified() => "[::1]".to_string(),
        std::net::IpAddr::V6(ip) => format!("[{ip}]"),
        std::net::IpAddr::V4(ip) => ip.to_string(),
    };
    match token {
        Some(t) => format!("http://{host}:{}/{page}?token={t}", addr.port()),
        None => format!("http://{host}:{}/{page}", addr.port()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn loopback_needs_no_token_other_addresses_do() {
        let c = StudioConfig::new(
            "127.0.0.1:0".parse().unwrap(),
            DEFAULT_SOURCE.into(),
            None,
            "s".into(),
        )
        .unwrap();
        assert!(c.token.is_none());
        let c = StudioConfig::new(
            "0.0.0.0:0".parse().unwrap(),
            DEFAULT_SOURCE.into(),
            None,
            "s".into(),
        )
        .unwrap();
        let t = c.token.unwrap();
        assert_eq!(t.len(), 32);
        assert_ne!(t, random_token().unwrap());
    }

    #[test]
    fn urls_carry_the_token() {
        let a: SocketAddr = "0.0.0.0:8750".parse().unwrap();
        assert_eq!(
            url_for(a, Some("ab"), ""),
            "http://127.0.0.1:8750/?token=ab"
        );
        assert_eq!(
            url_for(a, Some("ab"), "participant"),
            "http://127.0.0.1:8750/participant?token=ab"
        );
        let a: SocketAddr = "[::1]:9".parse().unwrap();
        assert_eq!(url_for(a, None, ""), "http://[::1]:9/");
    }
}
