//! `bomi studio`: the web application — an operator console and a participant display
//! served on localhost (or, with a token, on another address).

use std::net::SocketAddr;
use std::path::PathBuf;

use anyhow::Result;
use bomi_studio::config::{DEFAULT_LISTEN, DEFAULT_SOURCE};
use bomi_studio::StudioConfig;
use clap::Args;

use crate::exit::BadInput;

/// `bomi studio` flags.
#[derive(Debug, Args)]
pub struct StudioArgs {
    /// Address and port to listen on. Any address other than loopback needs the access
    /// token printed at start.
    #[arg(long, default_value = DEFAULT_LISTEN, value_name = "ADDR:PORT")]
    pub listen: SocketAddr,
    /// The motion-capture source the console offers (any source spec: synthetic://ID,
    /// vmc://…); `synthetic://1` runs the studio with no hardware.
    #[arg(long, default_value = DEFAULT_SOURCE, value_name = "SPEC")]
    pub source: String,
    /// Also send the trials' commands to this sink (udp://…, mavlink://…); a real robot
    /// moves only once armed on the console.
    #[arg(long, value_name = "SPEC")]
    pub sink: Option<String>,
    /// The study folder (participants, sessions, recordings, trials).
    #[arg(long, default_value = "bomi-study", value_name = "DIR")]
    pub study: PathBuf,
}

/// Serves the studio until Ctrl-C; the running trial, if any, ends safely (disarmed,
/// safe command sent) and is saved.
pub fn run(args: StudioArgs) -> Result<()> {
    bomi_live::spec::Spec::parse(&args.source).map_err(|e| BadInput(format!("--source: {e}")))?;
    if let Some(sink) = &args.sink {
        bomi_live::spec::Spec::parse(sink).map_err(|e| BadInput(format!("--sink: {e}")))?;
    }
    let config = StudioConfig::new(args.listen, args.source, args.sink, args.study)?;
    let token_needed = config.token.is_some();
    let study = config.study.clone();
    let (source, sink) = (config.source.clone(), config.sink.clone());
    bomi_studio::server::serve_until_ctrl_c(config, |studio| {
        println!("bomi studio — open {}", studio.url()?);
        println!("participant display: {}", studio.participant_url()?);
        if token_needed {
            println!("(not a loopback address: every request needs the token in these URLs)");
        }
        println!("study folder: {}", study.display());
        println!(
            "source: {source}; sink: {}",
            sink.as_deref().unwrap_or("simulator only")
        );
        if !bomi_studio::assets::front_end_built() {
            println!("note: this binary has no front end built in; the page says how to build it");
        }
        println!("Ctrl-C to stop");
        Ok(())
    })?;
    println!("bomi studio stopped");
    Ok(())
}
