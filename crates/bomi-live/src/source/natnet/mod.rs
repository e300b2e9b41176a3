//! OptiTrack Motive's NatNet stream:
//! `natnet://HOST[:CMDPORT][?multicast=GROUP&iface=IP&port=DATAPORT&map=FILE&up=AXIS&version=M.m&timeout_ms=MS]`.
//!
//! # Connection
//!
//! The source sends `NAT_CONNECT` to the server's command port (default 1510) and reads
//! the `SERVERINFO` reply: the protocol version (which fixes the frame layout) and
//! whether the server streams multicast or unicast. It then requests the model
//! definitions (`NAT_REQUEST_MODELDEF`) for the names of the rigid bodies and skeleton
//! bones. Both requests are repeated every 500 ms until `timeout_ms` (default 2000).
//!
//! * **Unicast** (the server says so, and no `multicast=` is given): frames come to the
//!   command socket, which sends `NAT_KEEPALIVE` every 250 ms to keep the stream alive.
//! * **Multicast**: a data socket bound to `0.0.0.0:DATAPORT` (the server's data port,
//!   default 1511, or `port=`) joins the server's group (or `multicast=GROUP`) on
//!   interface `iface` (default: any). `iface` also picks the command socket's address.
//!
//! `version=M.m` reads frames in that layout whatever SERVERINFO says (for servers that
//! report a version bomi does not list). Readable layouts: 3.0/3.1, 4.0, 4.1
//! ([`frame::Layout`]).
//!
//! # Bodies
//!
//! Rigid bodies and skeleton bones are matched to segments by their MODELDEF names
//! through the segment map ([`super::rigid`]: `map=FILE`, else the map suggested for the
//! names; a map may also name a rigid body by its numeric id). Each segment takes the
//! first body mapped to it, rigid bodies before bones. A body whose tracking-valid bit
//! is clear (occluded) is missing from the frame, never zero-filled; so is one whose pose
//! is not finite or whose quaternion is zero (counted as a bad message). Bodies the map
//! does not name are counted as ignored. The model is read once: a rigid body added in
//! Motive after the source opened is ignored until the source is opened again.
//!
//! Motive streams y-up by default (`up=y`); with Motive's *Up Axis* set to Z, give `up=z`.
//! The frame's source time is the server's timestamp, s.
//!
//! # Why bomi decodes frames itself
//!
//! The `natnet` crate (MIT/Apache-2.0, no dependencies) decodes NatNet 3.0–4.1
//! strictly and is used here for the command datagrams, SERVERINFO and MODELDEF. Its
//! FrameOfData decoder builds vectors for every section of every frame; bomi's frame
//! path allocates nothing, so frames go through [`frame::walk_frame`], which reads the
//! rigid bodies and bones in place. The tests check the two decoders agree on frames the
//! crate's synthetic server encodes.

pub mod frame;

use std::net::{Ipv4Addr, SocketAddr, SocketAddrV4, UdpSocket};
use std::time::{Duration, Instant};

use bomi_core::body::{BodyFrame, Segment};
use bomi_io::mocap::SignedAxis;
use natnet::{DataSet, ModelDef, ParsePolicy, ServerInfo, Version};

use self::frame::{walk_frame, BodyKind, Layout, WireBody};
use super::rigid::{RigidOptions, PARAMS as RIGID_PARAMS};
use super::{host_port, Source, SourceFrame, SourceStats};
use crate::error::{LiveError, Result};
use crate::spec::Spec;

/// Motive's default command port.
pub const COMMAND_PORT: u16 = 1510;
/// Motive's default data port.
pub const DATA_PORT: u16 = 1511;
/// How often a unicast client says it is still there.
pub const KEEPALIVE: Duration = Duration::from_millis(250);
/// The FrameOfData message id.
const NAT_FRAMEOFDATA: u16 = natnet::NAT_FRAMEOFDATA;

/// A streamed body's identity.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BodyKey {
    /// A rigid body by id.
    RigidBody(i32),
    /// A skeleton bone: the skeleton's id and the bone's id (low 16 bits).
    Bone {
        /// Skeleton id.
        skeleton: i32,
        /// Bone id, low 16 bits.
        bone: i32,
    },
}

impl BodyKey {
    fn of(kind: BodyKind, id: i32) -> BodyKey {
        match kind {
            BodyKind::RigidBody => BodyKey::RigidBody(id),
            BodyKind::Bone { skeleton } => BodyKey::Bone {
                skeleton,
                bone: id & 0xffff,
            },
        }
    }
}

/// Which streamed body feeds which segment, with the names for messages.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct BodyTable {
    entries: Vec<(BodyKey, Segment, String)>,
}

impl BodyTable {
    /// The table for a model: names mapped through `options`' segment map.
    pub fn from_model(model: &ModelDef, options: &RigidOptions) -> BodyTable {
        let mut bodies: Vec<(BodyKey, &str)> = Vec::new();
        for d in &model.datasets {
            if let DataSet::RigidBody(rb) = d {
                bodies.push((BodyKey::RigidBody(rb.id), &rb.name));
            }
        }
        for d in &model.datasets {
            if let DataSet::Skeleton(sk) = d {
                for b in &sk.rigid_bodies {
                    let key = BodyKey::Bone {
                        skeleton: sk.id,
                        bone: b.id & 0xffff,
                    };
                    bodies.push((key, &b.name));
                }
            }
        }
        let names: Vec<&str> = bodies.iter().map(|(_, n)| *n).collect();
        let map = options.segment_map(&names);
        let mut entries: Vec<(BodyKey, Segment, String)> = Vec::new();
        for (key, name) in bodies {
            let id = match key {
                BodyKey::RigidBody(id) => Some(id.to_string()),
                BodyKey::Bone { .. } => None,
            };
            let seg = map
                .segment_for(name)
                .or_else(|| id.and_then(|i| map.segment_for(&i)));
            if let Some(seg) = seg {
                if !entries.iter().any(|(_, s, _)| *s == seg) {
                    entries.push((key, seg, name.to_string()));
                }
            }
        }
        BodyTable { entries }
    }

    fn segment(&self, key: BodyKey) -> Option<Segment> {
        self.entries
            .iter()
            .find(|(k, _, _)| *k == key)
            .map(|(_, s, _)| *s)
    }

    /// The mapped bodies: `(segment, source name)`.
    pub fn mapped(&self) -> impl Iterator<Item = (Segment, &str)> {
        self.entries.iter().map(|(_, s, n)| (*s, n.as_str()))
    }

    /// Whether no body is mapped.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }
}

/// Frame decoding, apart from the sockets so that tests can feed datagrams.
#[derive(Debug, Clone)]
pub struct NatNetDecoder {
    layout: Layout,
    table: BodyTable,
    options: RigidOptions,
    stats: SourceStats,
}

impl NatNetDecoder {
    /// A decoder for frames of `layout`, bodies mapped by `table`, axes of `options`.
    pub fn new(layout: Layout, table: BodyTable, options: RigidOptions) -> NatNetDecoder {
        NatNetDecoder {
            layout,
            table,
            options,
            stats: SourceStats::default(),
        }
    }

    /// The counters.
    pub fn stats(&self) -> SourceStats {
        self.stats
    }

    /// Decodes one datagram. A FrameOfData gives the body (`frame.time` 0) and the
    /// server's timestamp; anything else gives `None` and is counted (other messages as
    /// ignored, malformed ones as bad packets). Never panics.
    pub fn feed(&mut self, datagram: &[u8]) -> Option<(BodyFrame, f64)> {
        self.stats.packets += 1;
        let Some((id, payload)) = split_header(datagram) else {
            self.stats.bad_packets += 1;
            return None;
        };
        if id != NAT_FRAMEOFDATA {
            self.stats.ignored_messages += 1;
            return None;
        }
        let mut body = BodyFrame::empty(0.0);
        let (mut bad, mut ignored) = (0u64, 0u64);
        let (table, options) = (&self.table, &self.options);
        let walked = walk_frame(payload, self.layout, |kind, b: &WireBody| {
            let Some(seg) = table.segment(BodyKey::of(kind, b.id)) else {
                ignored += 1;
                return;
            };
            if !b.tracking_valid {
                body.set(seg, None);
                return;
            }
            let p = b.position.map(f64::from);
            let q = b.orientation.map(f64::from);
            let pose = options.pose(p, q);
            if pose.is_none() {
                bad += 1;
            }
            body.set(seg, pose);
        });
        match walked {
            Ok(info) => {
                self.stats.bad_messages += bad;
                self.stats.ignored_messages += ignored;
                self.stats.frames += 1;
                Some((body, info.timestamp))
            }
            Err(_) => {
                self.stats.bad_packets += 1;
                None
            }
        }
    }
}

/// The message id and payload of a NatNet datagram; `None` when shorter than its header.
/// The header's declared size is not trusted (Motive's can be stale).
fn split_header(datagram: &[u8]) -> Option<(u16, &[u8])> {
    let id = u16::from_le_bytes([*datagram.first()?, *datagram.get(1)?]);
    Some((id, datagram.get(4..)?))
}

/// The NatNet source: command and data sockets and a [`NatNetDecoder`].
pub struct NatNetSource {
    command: UdpSocket,
    data: Option<UdpSocket>,
    decoder: NatNetDecoder,
    buf: Vec<u8>,
    start: Instant,
    last_keepalive: Instant,
    description: String,
}

/// Spec parameters of `natnet://`.
const PARAMS: [&str; 5] = ["multicast", "iface", "port", "version", "timeout_ms"];

impl NatNetSource {
    /// Connects as a `natnet://` spec says (see the module docs).
    pub fn from_spec(spec: &Spec) -> Result<NatNetSource> {
        let allowed: Vec<&str> = PARAMS.iter().chain(&RIGID_PARAMS).copied().collect();
        spec.allow_only(&allowed)?;
        let options = RigidOptions::from_spec(spec, SignedAxis::PosY)?;
        let server = match host_port(spec, "127.0.0.1", COMMAND_PORT)? {
            SocketAddr::V4(a) => a,
            SocketAddr::V6(_) => return Err(spec.error("NatNet servers are reached over IPv4")),
        };
        let iface: Ipv4Addr = spec.get_or("iface", Ipv4Addr::UNSPECIFIED)?;
        let timeout_ms: u64 = spec.get_or("timeout_ms", 2000)?;
        if timeout_ms == 0 {
            return Err(spec.error("timeout_ms must be positive"));
        }
        let timeout = Duration::from_millis(timeout_ms);
        let command = UdpSocket::bind(SocketAddrV4::new(iface, 0))
            .and_then(|s| s.connect(server).map(|_| s))
            .map_err(|e| {
                LiveError::io(format!("opening a NatNet command socket to {server}"), e)
            })?;
        let mut buf = vec![0u8; 65_536];

        let connect = natnet::command::connect_request()
            .map_err(|e| spec.error(format!("building NAT_CONNECT: {e}")))?;
        let n = exchange(
            &command,
            connect.as_bytes(),
            natnet::NAT_SERVERINFO,
            timeout,
            &mut buf,
        )
        .map_err(|e| spec.error(format!("no SERVERINFO from {server}: {e}")))?;
        let info = ServerInfo::parse_with_policy(&buf[..n], ParsePolicy::Compatible)
            .map_err(|e| spec.error(format!("SERVERINFO from {server}: {e}")))?;
        let version = match spec.get("version") {
            Some(v) => parse_version(v)
                .ok_or_else(|| spec.error(format!("version must be `M.m`, got `{v}`")))?,
            None => info.protocol_version,
        };
        let layout = Layout::for_version(version.major, version.minor).ok_or_else(|| {
            spec.error(format!(
                "the server speaks NatNet {version}; bomi reads 3.0, 3.1, 4.0 and 4.1 \
                 (give version=4.1 to read its frames as 4.1)"
            ))
        })?;

        let request = natnet::command::request_modeldef()
            .map_err(|e| spec.error(format!("building NAT_REQUEST_MODELDEF: {e}")))?;
        let n = exchange(
            &command,
            request.as_bytes(),
            natnet::NAT_MODELDEF,
            timeout,
            &mut buf,
        )
        .map_err(|e| spec.error(format!("no MODELDEF from {server}: {e}")))?;
        let parse_as = Version::new(version.major, version.minor, 0, 0);
        let model = ModelDef::parse_with_policy(&buf[..n], parse_as, ParsePolicy::Compatible)
            .map_err(|e| spec.error(format!("MODELDEF from {server}: {e}")))?;
        let table = BodyTable::from_model(&model, &options);
        if table.is_empty() {
            return Err(spec.error(format!(
                "no rigid body or bone of the server's model maps to a segment (names: {}); \
                 give map=FILE",
                model_names(&model).join(", ")
            )));
        }

        let multicast = match spec.get("multicast") {
            Some(g) => Some(g.parse::<Ipv4Addr>().map_err(|_| {
                spec.error(format!("multicast group `{g}` is not an IPv4 address"))
            })?),
            None if info.connection.multicast => {
                Some(Ipv4Addr::from(info.connection.multicast_group))
            }
            None => None,
        };
        let default_port = match info.connection.data_port {
            0 => DATA_PORT,
            p => p,
        };
        let data = match multicast {
            Some(group) => {
                let port: u16 = spec.get_or("port", default_port)?;
                let s = UdpSocket::bind(SocketAddrV4::new(Ipv4Addr::UNSPECIFIED, port))
                    .and_then(|s| s.join_multicast_v4(&group, &iface).map(|_| s))
                    .map_err(|e| {
                        LiveError::io(format!("joining NatNet multicast {group}:{port}"), e)
                    })?;
                Some(s)
            }
            None if spec.get("port").is_some() => {
                return Err(spec.error("`port` only applies to a multicast stream"))
            }
            None => None,
        };
        let mode = match (&data, multicast) {
            (Some(s), Some(g)) => format!(
                "multicast {g}:{}",
                s.local_addr().map(|a| a.port()).unwrap_or(0)
            ),
            _ => "unicast".to_string(),
        };
        let mapped: Vec<String> = table
            .mapped()
            .map(|(s, n)| format!("{} ← {n}", s.name()))
            .collect();
        let description = format!(
            "NatNet {version} from {} {} at {server}, {mode}; {}",
            info.application_name,
            info.server_version,
            mapped.join(", ")
        );
        Ok(NatNetSource {
            command,
            data,
            decoder: NatNetDecoder::new(layout, table, options),
            buf,
            start: Instant::now(),
            last_keepalive: Instant::now(),
            description,
        })
    }
}

fn model_names(model: &ModelDef) -> Vec<String> {
    let mut names = Vec::new();
    for d in &model.datasets {
        match d {
            DataSet::RigidBody(rb) => names.push(rb.name.clone()),
            DataSet::Skeleton(sk) => names.extend(sk.rigid_bodies.iter().map(|b| b.name.clone())),
            _ => {}
        }
    }
    names
}

fn parse_version(s: &str) -> Option<Version> {
    let (a, b) = s.split_once('.')?;
    Some(Version::new(a.parse().ok()?, b.parse().ok()?, 0, 0))
}

/// Sends `request` every 500 ms until a datagram with message id `want` arrives on
/// `socket` (its length in `buf`), or `timeout` passes.
fn exchange(
    socket: &UdpSocket,
    request: &[u8],
    want: u16,
    timeout: Duration,
    buf: &mut [u8],
) -> std::io::Result<usize> {
    let deadline = Instant::now() + timeout;
    let resend = Duration::from_millis(500);
    let mut next_send = Instant::now();
    loop {
        let now = Instant::now();
        if now >= deadline {
            return Err(std::io::Error::new(
                std::io::ErrorKind::TimedOut,
                format!("no reply within {} ms", timeout.as_millis()),
            ));
        }
        if now >= next_send {
            // A refused send (nothing listening yet) is retried like a lost one.
            let _ = socket.send(request);
            next_send = now + resend;
        }
        let wait = next_send.min(deadline).saturating_duration_since(now);
        socket.set_read_timeout(Some(wait.max(Duration::from_millis(1))))?;
        match socket.recv(buf) {
            Ok(n) if split_header(&buf[..n]).is_some_and(|(id, _)| id == want) => return Ok(n),
            Ok(_) => {}
            Err(e) if is_transient(&e) => {}
            Err(e) => return Err(e),
        }
    }
}

/// Timeouts, interrupts and ICMP "port unreachable" on a UDP socket: not fatal.
fn is_transient(e: &std::io::Error) -> bool {
    use std::io::ErrorKind::*;
    matches!(
        e.kind(),
        WouldBlock | TimedOut | Interrupted | ConnectionRefused
    )
}

impl Source for NatNetSource {
    fn next_frame(&mut self, timeout: Duration) -> Result<Option<SourceFrame>> {
        let deadline = Instant::now() + timeout;
        loop {
            let now = Instant::now();
            if self.data.is_none() && now.duration_since(self.last_keepalive) >= KEEPALIVE {
                let _ = self.command.send(&natnet::command::keepalive_datagram());
                self.last_keepalive = now;
            }
            if now >= deadline {
                return Ok(None);
            }
            let wait = (deadline - now)
                .min(KEEPALIVE)
                .max(Duration::from_micros(100));
            let socket = self.data.as_ref().unwrap_or(&self.command);
            socket
                .set_read_timeout(Some(wait))
                .map_err(|e| LiveError::io("setting the NatNet socket timeout", e))?;
            let n = match socket.recv(&mut self.buf) {
                Ok(n) => n,
                Err(e) if is_transient(&e) => continue,
                Err(e) => return Err(LiveError::io("receiving NatNet", e)),
            };
            let receive_time = Instant::now();
            if let Some((mut frame, stamp)) = self.decoder.feed(&self.buf[..n]) {
                frame.time = receive_time.duration_since(self.start).as_secs_f64();
                return Ok(Some(SourceFrame {
                    frame,
                    source_time: Some(stamp),
                    receive_time,
                }));
            }
        }
    }

    fn stats(&self) -> SourceStats {
        self.decoder.stats()
    }

    fn describe(&self) -> String {
        self.description.clone()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use natnet::{PlannedBody, RigidBodyDef, SyntheticServer};

    fn model() -> ModelDef {
        let rb = |name: &str, id| {
            DataSet::RigidBody(RigidBodyDef {
                name: name.into(),
                id,
                parent_id: -1,
                offset: [0.0; 3],
                tail: Vec::new(),
            })
        };
        ModelDef {
            datasets: vec![rb("Chest", 1), rb("LHand", 2), rb("Wand", 3)],
        }
    }

    fn decoder() -> NatNetDecoder {
        let s = Spec::parse("natnet://h").unwrap();
        let o = RigidOptions::from_spec(&s, SignedAxis::PosY).unwrap();
        let t = BodyTable::from_model(&model(), &o);
        NatNetDecoder::new(Layout::V4_1, t, o)
    }

    #[test]
    fn decodes_synthetic_frames_and_marks_occlusion() {
        let mut d = decoder();
        let server = SyntheticServer::new(Version::V4_1, 1_000_000);
        let bodies = [
            PlannedBody::tracked(1, [0.1, 1.2, 0.3], [0.0, 0.0, 0.0, 1.0]),
            PlannedBody::dropout(2),
            PlannedBody::tracked(3, [0.0; 3], [0.0, 0.0, 0.0, 1.0]),
        ];
        let dg = server.datagram(10, 2.5, &bodies).unwrap();
        let (f, stamp) = d.feed(&dg).unwrap();
        assert_eq!(stamp, 2.5);
        let torso = f.get(Segment::Torso).unwrap();
        // y-up (0.1, 1.2, 0.3) → bomi (0.3, 0.1, 1.2).
        assert!((torso.position - bomi_core::geometry::Vec3::new(0.3, 0.1, 1.2)).norm() < 1e-6);
        assert!(f.get(Segment::LeftHand).is_none(), "occluded: missing");
        let s = d.stats();
        assert_eq!((s.frames, s.ignored_messages, s.bad_messages), (1, 1, 0));
    }

    #[test]
    fn malformed_datagrams_are_counted_and_dropped() {
        let mut d = decoder();
        let server = SyntheticServer::new(Version::V4_1, 1_000_000);
        let good = server
            .datagram(
                1,
                0.0,
                &[PlannedBody::tracked(1, [0.0; 3], [0.0, 0.0, 0.0, 1.0])],
            )
            .unwrap();
        assert!(d.feed(&good[..good.len() - 3]).is_none(), "truncated");
        assert!(d.feed(&[7]).is_none(), "shorter than a header");
        let mut wrong = good.clone();
        wrong[12..16].copy_from_slice(&1000i32.to_le_bytes()); // rigid-body section size
        assert!(d.feed(&wrong).is_none(), "wrong length");
        let nan = server
            .datagram(
                2,
                0.0,
                &[PlannedBody::tracked(
                    1,
                    [f32::NAN, 0.0, 0.0],
                    [0.0, 0.0, 0.0, 1.0],
                )],
            )
            .unwrap();
        let (f, _) = d.feed(&nan).unwrap();
        assert!(f.get(Segment::Torso).is_none(), "NaN: missing, not zero");
        let zero_q = server
            .datagram(3, 0.0, &[PlannedBody::tracked(1, [0.0; 3], [0.0; 4])])
            .unwrap();
        assert!(d.feed(&zero_q).unwrap().0.get(Segment::Torso).is_none());
        let s = d.stats();
        assert_eq!(
            (s.bad_packets, s.bad_messages, s.frames),
            (3, 2, 2),
            "{s:?}"
        );
    }

    #[test]
    fn spec_errors_are_clear() {
        for (spec, needle) in [
            ("natnet://127.0.0.1:1?foo=1", "unknown parameter"),
            ("natnet://127.0.0.1:1?up=w", "up must be"),
            ("natnet://127.0.0.1:1?timeout_ms=0", "timeout_ms"),
            ("natnet://127.0.0.1:9?timeout_ms=50", "no SERVERINFO"),
        ] {
            let e = super::super::open(spec).err().expect(spec).to_string();
            assert!(e.contains(needle), "{spec}: {e}");
        }
    }
}
