//! A studio running in the test process, on a free loopback port.

use std::net::SocketAddr;
use std::path::Path;

use bomi_studio::{Studio, StudioConfig};
use tokio::sync::oneshot;

/// A running studio; dropping it does not stop it — call [`Running::stop`].
pub struct Running {
    pub addr: SocketAddr,
    pub url: String,
    stop: Option<oneshot::Sender<()>>,
    done: Option<tokio::task::JoinHandle<()>>,
}

impl Running {
    /// Stops the studio and waits for it to end.
    pub async fn stop(mut self) {
        if let Some(tx) = self.stop.take() {
            let _ = tx.send(());
        }
        if let Some(done) = self.done.take() {
            done.await.expect("the studio task ended cleanly");
        }
    }
}

/// Starts a studio with `token` on 127.0.0.1, its study in `study`.
pub async fn start(study: &Path, token: Option<&str>) -> Running {
    let config = StudioConfig {
        listen: "127.0.0.1:0".parse().unwrap(),
        source: "synthetic://1".into(),
        sink: None,
        study: study.to_path_buf(),
        token: token.map(str::to_string),
    };
    let studio = Studio::bind(config).await.expect("the studio binds");
    let addr = studio.local_addr().unwrap();
    let url = studio.url().unwrap();
    let (tx, rx) = oneshot::channel::<()>();
    let done = tokio::spawn(async move {
        studio
            .run(async {
                let _ = rx.await;
            })
            .await
            .expect("the studio serves");
    });
    Running {
        addr,
        url,
        stop: Some(tx),
        done: Some(done),
    }
}
