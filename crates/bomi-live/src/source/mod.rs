//! Where body frames come from. Each source is named by a URL-like spec (DESIGN.md §8):
//!
//! * `synthetic://ID?robot=R&seed=S&rate=HZ&script=protocol|rest&realtime=true|false` —
//!   synthetic participant `ID` of cohort `seed` ([`synthetic`]);
//! * `vmc://[ADDR]:PORT[?multicast=GROUP&iface=IP&bone_timeout_ms=MS]` — the VMC
//!   protocol over OSC/UDP, default `0.0.0.0:39539` ([`vmc`]);
//! * `natnet://HOST[:1510][?multicast=GROUP&iface=IP&port=1511&map=FILE&up=y]` —
//!   OptiTrack Motive ([`natnet`]);
//! * `vrpn://TRACKER[,TRACKER…]@HOST[:3883][?udp=true&map=FILE&sensors=…&up=z]` — VRPN
//!   trackers ([`vrpn`]); [`rigid`] holds what the rigid-body streams share;
//! * `replay://FILE[?speed=1&loop=false&segments=MAP.toml]` — a recording or a
//!   motion-capture file, in real time or faster ([`replay`]).
//!
//! Occluded or missing segments are `None` in the frame, never zero-filled. Malformed
//! packets are counted in [`SourceStats`] and dropped.

pub mod natnet;
pub mod replay;
pub mod rigid;
#[cfg(feature = "ros2")]
pub mod ros2;
pub mod synthetic;
pub mod vmc;
pub mod vrpn;

use std::time::{Duration, Instant};

use bomi_core::body::BodyFrame;

use crate::error::Result;
use crate::spec::Spec;

/// One frame from a source, with both clocks.
#[derive(Debug, Clone)]
pub struct SourceFrame {
    /// The segment poses; `frame.time` is seconds since the source was opened (the
    /// session clock of this source).
    pub frame: BodyFrame,
    /// The source's own timestamp, s, when it sends one (VMC `/VMC/Ext/T`, the synthetic
    /// participant's clock).
    pub source_time: Option<f64>,
    /// When the frame was received (or produced) locally.
    pub receive_time: Instant,
}

/// Counters of a source.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SourceStats {
    /// Packets (datagrams) received.
    pub packets: u64,
    /// Frames delivered.
    pub frames: u64,
    /// Packets dropped because they were not valid (truncated, wrong lengths, …).
    pub bad_packets: u64,
    /// Messages inside valid packets with wrong arguments (types, counts, NaN, zero
    /// quaternions); dropped.
    pub bad_messages: u64,
    /// Messages understood but not used (other addresses, bones bomi does not model).
    pub ignored_messages: u64,
}

/// A stream of body frames.
pub trait Source: Send {
    /// Waits at most `timeout` for the next frame: `Ok(None)` when none came in time.
    /// Bad packets are counted, never returned as errors; errors are for a broken
    /// socket or an exhausted or failing generator.
    fn next_frame(&mut self, timeout: Duration) -> Result<Option<SourceFrame>>;

    /// The counters so far.
    fn stats(&self) -> SourceStats;

    /// One line saying what this source is (for status output).
    fn describe(&self) -> String;

    /// Whether the source has nothing more to give (a replay at its end); the session
    /// then ends. Live sources never finish.
    fn finished(&self) -> bool {
        false
    }

    /// The protocol phase (`rest`, `<dof>+`, `<dof>-`) and repetition the last frame
    /// belongs to, for a source that follows a protocol (a replayed recording).
    fn phase(&self) -> Option<(&str, u32)> {
        None
    }
}

/// Opens the source named by `spec`.
pub fn open(spec: &str) -> Result<Box<dyn Source>> {
    let s = Spec::parse(spec)?;
    match s.scheme.as_str() {
        "synthetic" => Ok(Box::new(synthetic::SyntheticSource::from_spec(&s)?)),
        "vmc" => Ok(Box::new(vmc::VmcSource::from_spec(&s)?)),
        "natnet" => Ok(Box::new(natnet::NatNetSource::from_spec(&s)?)),
        "vrpn" => Ok(Box::new(vrpn::VrpnSource::from_spec(&s)?)),
        #[cfg(feature = "ros2")]
        "ros2" => Ok(Box::new(ros2::Ros2Source::from_spec(&s)?)),
        #[cfg(not(feature = "ros2"))]
        "ros2" => Err(s.error("bomi was built without ROS 2 (cargo feature `ros2`)")),
        "replay" => Ok(Box::new(replay::ReplaySource::from_spec(&s)?)),
        other => Err(s.error(format!(
            "unknown source scheme `{other}` (available: synthetic://, vmc://, natnet://, vrpn://, ros2://, replay://)"
        ))),
    }
}

/// Parses `HOST:PORT` with defaults (empty host → `default_host`, no port →
/// `default_port`), for the network sources.
pub(crate) fn host_port(
    spec: &Spec,
    default_host: &str,
    default_port: u16,
) -> Result<std::net::SocketAddr> {
    use std::net::ToSocketAddrs;
    let t = spec.target.trim_end_matches('/');
    let (host, port) = match t.rsplit_once(':') {
        Some((h, p)) => (
            h,
            p.parse::<u16>()
                .map_err(|_| spec.error(format!("invalid port `{p}`")))?,
        ),
        None => (t, default_port),
    };
    let host = if host.is_empty() { default_host } else { host };
    let host = host.trim_start_matches('[').trim_end_matches(']');
    (host, port)
        .to_socket_addrs()
        .map_err(|e| spec.error(format!("cannot resolve `{host}:{port}`: {e}")))?
        .next()
        .ok_or_else(|| spec.error(format!("`{host}:{port}` resolves to no address")))
}
