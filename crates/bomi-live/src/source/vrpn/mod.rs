//! VRPN trackers — what Vicon Tracker, OptiTrack Motive, ART DTrack and Qualisys serve:
//! `vrpn://TRACKER[,TRACKER…]@HOST[:3883][?udp=true&sensors=SEG,SEG…&map=FILE&up=z&sensor_timeout_ms=100&timeout_ms=2000]`.
//!
//! bomi's own client of the VRPN connection protocol ([`wire`] has the byte layouts):
//!
//! 1. a TCP connection to `HOST:3883`; both sides send their 24-byte cookie, and the
//!    server's must have major version 07 (a different minor is accepted);
//! 2. with `udp=true` (the default, as in VRPN's own clients) a UDP socket on the
//!    connection's local address, announced with a UDP-description message, so that the
//!    server sends its low-latency reports (the poses) as datagrams; `udp=false` keeps
//!    everything on TCP;
//! 3. the client describes its senders (the tracker names) and the type it listens to
//!    (`vrpn_Tracker Pos_Quat`), as `vrpn_Tracker_Remote` does; the server's own
//!    descriptions map its ids to names. Messages of senders or types not described
//!    (velocity, buttons, pings, other devices) are counted as ignored.
//!
//! # Sensors and segments
//!
//! Motive and Vicon name one tracker per rigid body or subject, whose sensor 0 is the
//! body: the trackers listed before `@` are matched to segments by name through the
//! segment map ([`super::rigid`]: `map=FILE`, else the map suggested for the names).
//! A single tracker with several sensors (ART, Qualisys, Vicon segments) takes
//! `sensors=torso,left_hand,…`: sensor *i* is the *i*-th segment (`-` skips one).
//!
//! Reports arrive one sensor at a time. Each pose is kept until
//! `sensor_timeout_ms` (default 100 ms) passes without a new one; a frame is emitted
//! after every packet that brought a mapped report, holding each segment's latest
//! fresh pose — a segment whose tracker went quiet (occluded; VRPN servers stop
//! reporting a lost body) is missing, never zero-filled. A report with a non-finite
//! value or a zero quaternion is counted as a bad message and leaves its segment
//! missing. The frame's source time is the report's timestamp, s.
//!
//! Axes: `up=z` by default (Vicon, and Motive with its VRPN up axis set to Z); Motive's
//! y-up streams take `up=y`.
//!
//! # Errors
//!
//! A UDP datagram that does not parse is a bad packet and is dropped. A TCP stream is
//! one byte sequence: a frame length that makes no sense there leaves nothing to
//! resynchronise on, so it is counted as a bad packet and the source fails, naming the
//! server; so does a server that closes the connection or sends a disconnect.

pub mod wire;

use std::io::{ErrorKind, Read, Write};
use std::net::{SocketAddr, TcpStream, UdpSocket};
use std::time::{Duration, Instant};

use bomi_core::body::{BodyFrame, Segment};
use bomi_core::geometry::Pose;
use bomi_io::mocap::SignedAxis;

use self::wire::{Message, WireError};
use super::rigid::{RigidOptions, PARAMS as RIGID_PARAMS};
use super::{host_port, Source, SourceFrame, SourceStats};
use crate::error::{LiveError, Result};
use crate::spec::Spec;

/// VRPN's default port.
pub const DEFAULT_PORT: u16 = 3883;

/// The parameters of `vrpn://` besides [`RIGID_PARAMS`].
const PARAMS: [&str; 4] = ["udp", "sensors", "sensor_timeout_ms", "timeout_ms"];

/// Which (tracker, sensor) feeds which segment.
#[derive(Debug, Clone, PartialEq, Eq)]
struct Slot {
    tracker: usize,
    sensor: i32,
    segment: Segment,
}

/// Protocol state apart from the sockets, so that tests can feed messages.
#[derive(Debug, Clone)]
pub struct VrpnDecoder {
    trackers: Vec<String>,
    slots: Vec<Slot>,
    poses: Vec<Option<(Pose, Instant)>>,
    remote_senders: Vec<(i32, usize)>,
    pos_quat: Option<i32>,
    options: RigidOptions,
    sensor_timeout: Duration,
    source_time: Option<f64>,
    stats: SourceStats,
}

/// What a message did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Handled {
    /// A mapped sensor's pose was updated.
    Pose,
    /// Understood; nothing for bomi.
    Other,
    /// The server said it disconnects.
    Disconnect,
}

impl VrpnDecoder {
    /// A decoder for `trackers`, sensors mapped per `sensors` (segment per sensor of the
    /// single tracker) or by tracker name through `options`.
    pub fn new(
        trackers: Vec<String>,
        sensors: Option<Vec<Option<Segment>>>,
        options: RigidOptions,
        sensor_timeout: Duration,
    ) -> std::result::Result<VrpnDecoder, String> {
        let slots: Vec<Slot> = match sensors {
            Some(list) => {
                if trackers.len() != 1 {
                    return Err("`sensors` needs exactly one tracker".into());
                }
                list.iter()
                    .enumerate()
                    .filter_map(|(i, s)| {
                        s.map(|segment| Slot {
                            tracker: 0,
                            sensor: i as i32,
                            segment,
                        })
                    })
                    .collect()
            }
            None => {
                let map = options.segment_map(&trackers);
                let mut slots: Vec<Slot> = Vec::new();
                for (i, t) in trackers.iter().enumerate() {
                    if let Some(segment) = map.segment_for(t) {
                        if !slots.iter().any(|s| s.segment == segment) {
                            slots.push(Slot {
                                tracker: i,
                                sensor: 0,
                                segment,
                            });
                        }
                    }
                }
                slots
            }
        };
        if slots.is_empty() {
            return Err(format!(
                "no tracker maps to a segment (trackers: {}); give map=FILE or sensors=…",
                trackers.join(", ")
            ));
        }
        Ok(VrpnDecoder {
            poses: vec![None; slots.len()],
            trackers,
            slots,
            remote_senders: Vec::new(),
            pos_quat: None,
            options,
            sensor_timeout,
            source_time: None,
            stats: SourceStats::default(),
        })
    }

    /// The counters.
    pub fn stats(&self) -> SourceStats {
        self.stats
    }

    /// Handles one message received at `now`; a bad body is counted, never an error.
    pub fn handle(&mut self, m: &Message<'_>, now: Instant) -> Handled {
        match m.kind {
            wire::SENDER_DESCRIPTION => match wire::parse_description(m.body) {
                Ok(name) => {
                    self.remote_senders.retain(|(id, _)| *id != m.sender);
                    if let Some(i) = self.trackers.iter().position(|t| t == name) {
                        self.remote_senders.push((m.sender, i));
                    }
                    Handled::Other
                }
                Err(_) => self.bad(),
            },
            wire::TYPE_DESCRIPTION => match wire::parse_description(m.body) {
                Ok(name) => {
                    if name == wire::POS_QUAT {
                        self.pos_quat = Some(m.sender);
                    } else if self.pos_quat == Some(m.sender) {
                        self.pos_quat = None;
                    }
                    Handled::Other
                }
                Err(_) => self.bad(),
            },
            wire::DISCONNECT => Handled::Disconnect,
            k if Some(k) == self.pos_quat => {
                let Some(&(_, tracker)) =
                    self.remote_senders.iter().find(|(id, _)| *id == m.sender)
                else {
                    return self.ignored();
                };
                let Ok((sensor, p, q)) = wire::parse_pos_quat(m.body) else {
                    return self.bad();
                };
                let Some(slot) = self
                    .slots
                    .iter()
                    .position(|s| s.tracker == tracker && s.sensor == sensor)
                else {
                    return self.ignored();
                };
                match self.options.pose(p, q) {
                    Some(pose) => {
                        self.poses[slot] = Some((pose, now));
                        self.source_time = Some(m.time());
                        Handled::Pose
                    }
                    None => {
                        self.poses[slot] = None;
                        self.bad()
                    }
                }
            }
            _ => self.ignored(),
        }
    }

    fn bad(&mut self) -> Handled {
        self.stats.bad_messages += 1;
        Handled::Other
    }

    fn ignored(&mut self) -> Handled {
        self.stats.ignored_messages += 1;
        Handled::Other
    }

    /// Handles every message of one UDP datagram: [`Handled::Pose`] when a pose was
    /// updated, [`Handled::Disconnect`] at a disconnect. A datagram that does not parse
    /// whole is a bad packet, and none of its messages is used.
    pub fn feed_datagram(&mut self, d: &[u8], now: Instant) -> Handled {
        self.stats.packets += 1;
        let mut at = 0;
        while at < d.len() {
            match wire::next_message(&d[at..]) {
                Ok(Some((_, n))) => at += n,
                _ => {
                    self.stats.bad_packets += 1;
                    return Handled::Other;
                }
            }
        }
        let (mut at, mut result) = (0, Handled::Other);
        while let Ok(Some((m, n))) = wire::next_message(&d[at..]) {
            match self.handle(&m, now) {
                Handled::Pose => result = Handled::Pose,
                Handled::Other => {}
                Handled::Disconnect => return Handled::Disconnect,
            }
            at += n;
        }
        result
    }

    /// The body at `now` from the fresh poses (`frame.time` 0).
    pub fn frame(&self, now: Instant) -> BodyFrame {
        let mut f = BodyFrame::empty(0.0);
        for (slot, pose) in self.slots.iter().zip(&self.poses) {
            let fresh = pose
                .filter(|(_, t)| now.saturating_duration_since(*t) <= self.sensor_timeout)
                .map(|(p, _)| p);
            f.set(slot.segment, fresh);
        }
        f
    }

    /// The mapped sensors, for messages: `segment ← tracker#sensor`.
    fn describe_slots(&self) -> String {
        let v: Vec<String> = self
            .slots
            .iter()
            .map(|s| {
                format!(
                    "{} ← {}#{}",
                    s.segment.name(),
                    self.trackers[s.tracker],
                    s.sensor
                )
            })
            .collect();
        v.join(", ")
    }
}

/// The VRPN source: the TCP connection, the optional UDP socket, a [`VrpnDecoder`].
pub struct VrpnSource {
    tcp: TcpStream,
    udp: Option<UdpSocket>,
    server: SocketAddr,
    /// Bytes read from TCP not yet parsed into whole messages.
    pending: Vec<u8>,
    buf: Vec<u8>,
    decoder: VrpnDecoder,
    start: Instant,
    version: String,
}

/// How long a UDP wait lasts before TCP is looked at again.
const TCP_POLL: Duration = Duration::from_millis(2);

impl VrpnSource {
    /// Connects as a `vrpn://` spec says (see the module docs).
    pub fn from_spec(spec: &Spec) -> Result<VrpnSource> {
        let allowed: Vec<&str> = PARAMS.iter().chain(&RIGID_PARAMS).copied().collect();
        spec.allow_only(&allowed)?;
        let (trackers, host) = spec
            .target
            .split_once('@')
            .ok_or_else(|| spec.error("expected `vrpn://TRACKER@HOST[:PORT]`"))?;
        let trackers: Vec<String> = trackers.split(',').map(|t| t.trim().to_string()).collect();
        if trackers.iter().any(|t| t.is_empty()) {
            return Err(spec.error("a tracker name is empty"));
        }
        let mut at_host = spec.clone();
        at_host.target = host.to_string();
        let server = host_port(&at_host, "127.0.0.1", DEFAULT_PORT)?;
        let udp: bool = spec.get_or("udp", true)?;
        let sensors = match spec.get("sensors") {
            Some(list) => Some(
                list.split(',')
                    .map(|s| match s.trim() {
                        "-" | "" => Ok(None),
                        name => Segment::parse(name).map(Some),
                    })
                    .collect::<std::result::Result<Vec<_>, _>>()
                    .map_err(|e| spec.error(format!("sensors: {e}")))?,
            ),
            None => None,
        };
        let sensor_timeout_ms: f64 = spec.get_or("sensor_timeout_ms", 100.0)?;
        if !(sensor_timeout_ms.is_finite() && sensor_timeout_ms > 0.0) {
            return Err(spec.error("sensor_timeout_ms must be positive"));
        }
        let timeout_ms: u64 = spec.get_or("timeout_ms", 2000)?;
        if timeout_ms == 0 {
            return Err(spec.error("timeout_ms must be positive"));
        }
        let options = RigidOptions::from_spec(spec, SignedAxis::PosZ)?;
        let decoder = VrpnDecoder::new(
            trackers,
            sensors,
            options,
            Duration::from_secs_f64(sensor_timeout_ms / 1000.0),
        )
        .map_err(|e| spec.error(e))?;
        let timeout = Duration::from_millis(timeout_ms);
        let io = |what: &str, e| LiveError::io(format!("VRPN server {server}: {what}"), e);
        let mut tcp =
            TcpStream::connect_timeout(&server, timeout).map_err(|e| io("connecting", e))?;
        let _ = tcp.set_nodelay(true);
        tcp.set_read_timeout(Some(timeout))
            .map_err(|e| io("setting a timeout", e))?;
        tcp.write_all(&wire::cookie())
            .map_err(|e| io("sending the cookie", e))?;
        let mut theirs = [0u8; wire::COOKIE_LEN];
        tcp.read_exact(&mut theirs)
            .map_err(|e| io("reading the cookie", e))?;
        let version = wire::check_cookie(&theirs).map_err(|e| spec.error(e.to_string()))?;

        let mut hello = Vec::new();
        let udp = if udp {
            let local = tcp.local_addr().map_err(|e| io("local address", e))?;
            let sock = UdpSocket::bind(SocketAddr::new(local.ip(), 0))
                .map_err(|e| io("binding the UDP socket", e))?;
            let port = sock.local_addr().map_err(|e| io("UDP address", e))?.port();
            let mut ip = local.ip().to_string().into_bytes();
            ip.push(0);
            wire::encode_message(&mut hello, i32::from(port), wire::UDP_DESCRIPTION, &ip);
            Some(sock)
        } else {
            None
        };
        for (i, t) in decoder.trackers.iter().enumerate() {
            let body = wire::description_body(t);
            wire::encode_message(&mut hello, i as i32, wire::SENDER_DESCRIPTION, &body);
        }
        let body = wire::description_body(wire::POS_QUAT);
        wire::encode_message(&mut hello, 0, wire::TYPE_DESCRIPTION, &body);
        tcp.write_all(&hello)
            .map_err(|e| io("sending the descriptions", e))?;
        Ok(VrpnSource {
            tcp,
            udp,
            server,
            pending: Vec::with_capacity(64 * 1024),
            buf: vec![0u8; 64 * 1024],
            decoder,
            start: Instant::now(),
            version,
        })
    }

    /// Reads what TCP has (waiting at most `wait`; zero: not at all) and handles every
    /// whole message; returns whether a pose was updated.
    fn pump_tcp(&mut self, wait: Option<Duration>) -> Result<bool> {
        let io = |what: &str, e| LiveError::io(format!("VRPN server {}: {what}", self.server), e);
        match wait {
            Some(w) => {
                self.tcp
                    .set_nonblocking(false)
                    .map_err(|e| io("socket mode", e))?;
                self.tcp
                    .set_read_timeout(Some(w.max(Duration::from_micros(100))))
                    .map_err(|e| io("socket timeout", e))?;
            }
            None => self
                .tcp
                .set_nonblocking(true)
                .map_err(|e| io("socket mode", e))?,
        }
        let n = match self.tcp.read(&mut self.buf) {
            Ok(0) => {
                return Err(LiveError::io(
                    format!("VRPN server {}", self.server),
                    std::io::Error::new(ErrorKind::UnexpectedEof, "closed the connection"),
                ))
            }
            Ok(n) => n,
            Err(e)
                if matches!(
                    e.kind(),
                    ErrorKind::WouldBlock | ErrorKind::TimedOut | ErrorKind::Interrupted
                ) =>
            {
                return Ok(false)
            }
            Err(e) => return Err(io("reading", e)),
        };
        self.decoder.stats.packets += 1;
        self.pending.extend_from_slice(&self.buf[..n]);
        let now = Instant::now();
        let (mut at, mut pose) = (0, false);
        loop {
            match wire::next_message(&self.pending[at..]) {
                Ok(Some((m, len))) => {
                    match self.decoder.handle(&m, now) {
                        Handled::Pose => pose = true,
                        Handled::Other => {}
                        Handled::Disconnect => return Err(self.disconnected()),
                    }
                    at += len;
                }
                Ok(None) => break,
                Err(e) => {
                    self.decoder.stats.bad_packets += 1;
                    return Err(self.corrupt(at, e));
                }
            }
        }
        self.pending.drain(..at);
        Ok(pose)
    }

    fn disconnected(&self) -> LiveError {
        LiveError::io(
            format!("VRPN server {}", self.server),
            std::io::Error::new(ErrorKind::ConnectionAborted, "sent a disconnect"),
        )
    }

    fn corrupt(&self, at: usize, e: WireError) -> LiveError {
        LiveError::io(
            format!("VRPN server {}", self.server),
            std::io::Error::new(
                ErrorKind::InvalidData,
                format!("TCP stream corrupt {at} bytes into the unread data: {e}"),
            ),
        )
    }

    fn emit(&mut self, receive_time: Instant) -> SourceFrame {
        let mut frame = self.decoder.frame(receive_time);
        frame.time = receive_time.duration_since(self.start).as_secs_f64();
        self.decoder.stats.frames += 1;
        SourceFrame {
            frame,
            source_time: self.decoder.source_time,
            receive_time,
        }
    }
}

impl Source for VrpnSource {
    fn next_frame(&mut self, timeout: Duration) -> Result<Option<SourceFrame>> {
        let deadline = Instant::now() + timeout;
        loop {
            let now = Instant::now();
            if now >= deadline {
                return Ok(None);
            }
            let left = deadline - now;
            let Some(udp) = &self.udp else {
                if self.pump_tcp(Some(left))? {
                    return Ok(Some(self.emit(Instant::now())));
                }
                continue;
            };
            udp.set_read_timeout(Some(left.min(TCP_POLL).max(Duration::from_micros(100))))
                .map_err(|e| LiveError::io("setting the VRPN UDP timeout", e))?;
            match udp.recv(&mut self.buf) {
                Ok(n) => {
                    let receive_time = Instant::now();
                    let d = &self.buf[..n];
                    match self.decoder.feed_datagram(d, receive_time) {
                        Handled::Pose => return Ok(Some(self.emit(receive_time))),
                        Handled::Other => {}
                        Handled::Disconnect => return Err(self.disconnected()),
                    }
                }
                Err(e)
                    if matches!(
                        e.kind(),
                        ErrorKind::WouldBlock | ErrorKind::TimedOut | ErrorKind::Interrupted
                    ) => {}
                Err(e) => return Err(LiveError::io("receiving VRPN over UDP", e)),
            }
            if self.pump_tcp(None)? {
                return Ok(Some(self.emit(Instant::now())));
            }
        }
    }

    fn stats(&self) -> SourceStats {
        self.decoder.stats()
    }

    fn describe(&self) -> String {
        format!(
            "VRPN {} at {} over {}; {}",
            self.version,
            self.server,
            if self.udp.is_some() { "TCP+UDP" } else { "TCP" },
            self.decoder.describe_slots()
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn decoder() -> VrpnDecoder {
        let s = Spec::parse("vrpn://t@h").unwrap();
        let o = RigidOptions::from_spec(&s, SignedAxis::PosZ).unwrap();
        let sensors = vec![Some(Segment::Torso), None, Some(Segment::RightHand)];
        VrpnDecoder::new(
            vec!["Body".into()],
            Some(sensors),
            o,
            Duration::from_millis(100),
        )
        .unwrap()
    }

    fn pos_quat(sensor: i32, p: [f64; 3], q: [f64; 4]) -> Vec<u8> {
        let mut b = sensor.to_be_bytes().to_vec();
        b.extend([0u8; 4]);
        for v in p.iter().chain(&q) {
            b.extend(v.to_be_bytes());
        }
        b
    }

    fn hello() -> Vec<u8> {
        let mut d = Vec::new();
        wire::encode_message(
            &mut d,
            4,
            wire::SENDER_DESCRIPTION,
            &wire::description_body("Body"),
        );
        wire::encode_message(
            &mut d,
            9,
            wire::TYPE_DESCRIPTION,
            &wire::description_body(wire::POS_QUAT),
        );
        d
    }

    #[test]
    fn sensors_map_to_segments_and_go_stale() {
        let mut d = decoder();
        let now = Instant::now();
        assert_eq!(d.feed_datagram(&hello(), now), Handled::Other);
        let mut m = Vec::new();
        wire::encode_message(
            &mut m,
            4,
            9,
            &pos_quat(0, [1.0, 2.0, 3.0], [0.0, 0.0, 0.0, 1.0]),
        );
        wire::encode_message(&mut m, 4, 9, &pos_quat(1, [0.0; 3], [0.0, 0.0, 0.0, 1.0]));
        wire::encode_message(&mut m, 5, 9, &pos_quat(0, [0.0; 3], [0.0, 0.0, 0.0, 1.0]));
        assert_eq!(d.feed_datagram(&m, now), Handled::Pose);
        let f = d.frame(now);
        assert_eq!(
            f.get(Segment::Torso).unwrap().position,
            bomi_core::geometry::Vec3::new(1.0, 2.0, 3.0)
        );
        assert!(
            f.get(Segment::RightHand).is_none(),
            "never reported: missing"
        );
        assert_eq!(
            d.stats().ignored_messages,
            2,
            "unmapped sensor, unknown sender"
        );
        assert!(d
            .frame(now + Duration::from_millis(150))
            .get(Segment::Torso)
            .is_none());
    }

    #[test]
    fn malformed_datagrams_and_bodies_are_counted() {
        let mut d = decoder();
        let now = Instant::now();
        d.feed_datagram(&hello(), now);
        let mut good = Vec::new();
        wire::encode_message(
            &mut good,
            4,
            9,
            &pos_quat(0, [1.0; 3], [0.0, 0.0, 0.0, 1.0]),
        );
        assert_eq!(
            d.feed_datagram(&good[..good.len() - 8], now),
            Handled::Other,
            "truncated"
        );
        let mut wrong = good.clone();
        wrong[..4].copy_from_slice(&4u32.to_be_bytes());
        assert_eq!(d.feed_datagram(&wrong, now), Handled::Other, "wrong length");
        let mut short = Vec::new();
        wire::encode_message(&mut short, 4, 9, &[0u8; 16]);
        let mut nan = Vec::new();
        wire::encode_message(
            &mut nan,
            4,
            9,
            &pos_quat(0, [f64::NAN, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]),
        );
        let mut zero = Vec::new();
        wire::encode_message(&mut zero, 4, 9, &pos_quat(2, [0.0; 3], [0.0; 4]));
        for m in [&short, &nan, &zero] {
            assert_eq!(d.feed_datagram(m, now), Handled::Other);
        }
        assert!(d.frame(now).get(Segment::Torso).is_none());
        let s = d.stats();
        assert_eq!((s.bad_packets, s.bad_messages), (2, 3), "{s:?}");
        let mut bye = Vec::new();
        wire::encode_message(&mut bye, 0, wire::DISCONNECT, &[]);
        assert_eq!(d.feed_datagram(&bye, now), Handled::Disconnect);
    }

    #[test]
    fn spec_errors_are_clear() {
        for (spec, needle) in [
            ("vrpn://127.0.0.1:1", "TRACKER@HOST"),
            ("vrpn://a,@127.0.0.1:1", "empty"),
            ("vrpn://Body@127.0.0.1:1?sensors=torso,elbow", "sensors"),
            (
                "vrpn://A,B@127.0.0.1:1?sensors=torso",
                "exactly one tracker",
            ),
            ("vrpn://Wand@127.0.0.1:1", "no tracker maps"),
            ("vrpn://Chest@127.0.0.1:1?udp=maybe", "udp"),
            ("vrpn://Chest@127.0.0.1:1?timeout_ms=200", "connecting"),
        ] {
            let e = super::super::open(spec).err().expect(spec).to_string();
            assert!(e.contains(needle), "{spec}: {e}");
        }
    }
}
