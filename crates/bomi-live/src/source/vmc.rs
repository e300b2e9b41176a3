//! The VMC protocol (Virtual Motion Capture, as sent by SlimeVR, webcam trackers and
//! VSeeFace) over OSC/UDP: `vmc://[ADDR]:PORT[?multicast=GROUP&iface=IP&bone_timeout_ms=MS]`,
//! default `0.0.0.0:39539`.
//!
//! # Messages used
//!
//! * `/VMC/Ext/Root/Pos` `s name, f px py pz, f qx qy qz qw` (optionally six more floats,
//!   scale and offset, ignored): the avatar root's pose in the world;
//! * `/VMC/Ext/Bone/Pos` `s name, f px py pz, f qx qy qz qw`: a Unity humanoid bone's
//!   pose **local to its parent bone** (Hips local to the root);
//! * `/VMC/Ext/T` `f time`: the sender's clock, s, kept as the frame's source time.
//!
//! Every other address (`/VMC/Ext/Blend/…`, `/VMC/Ext/OK`, trackers, …) and bones bomi
//! does not model (legs, fingers, eyes) are counted as ignored. A message with wrong
//! arguments, non-finite values or a zero quaternion is counted as bad and dropped; a
//! packet that is not valid OSC is counted as bad and changes nothing.
//!
//! # Frames
//!
//! Bone poses persist between packets (senders may split a frame over several). After
//! every valid packet that updated a bone or the root, a frame is emitted: each bone's
//! world pose is its parent's world pose composed with its local pose, the parent being
//! the nearest ancestor in the humanoid chain that this stream has sent (UpperChest,
//! Neck and the shoulders are optional in Unity's humanoid). A bone is missing from the
//! frame (`None`, never zero-filled) when it or one of its ancestors has not been updated
//! for `bone_timeout_ms` (default 100 ms). Without any root message the root is the
//! identity.
//!
//! Segments: Chest → torso (else UpperChest, else Spine, whichever the stream sends),
//! LeftShoulder / LeftUpperArm / LeftLowerArm / LeftHand → left shoulder, upper arm,
//! forearm, hand (and Right… likewise), Head → head, Hips → pelvis.
//!
//! # Coordinates
//!
//! Unity is left-handed, x right, y up, z forward; bomi is right-handed, x forward, y left,
//! z up (REP 103). Positions: `(x, y, z)_bomi = (z, −x, y)_unity`, the matrix
//! `M = [[0,0,1],[−1,0,0],[0,1,0]]` with det M = −1 (the handedness flip). Rotations are
//! conjugated, `R_bomi = M R_unity Mᵀ`; for a quaternion the axis is a pseudovector, so it
//! maps by `det(M)·M`: `(x, y, z, w)_bomi = (−z_u, x_u, −y_u, w_u)`. A rotation about
//! Unity's up axis by θ (turning right, seen from above) is a yaw of −θ in bomi. Because
//! conjugation preserves composition, converting each local pose and composing in bomi's
//! frame equals composing in Unity's and converting the result.

use std::net::{Ipv4Addr, SocketAddr, UdpSocket};
use std::time::{Duration, Instant};

use bomi_core::body::{BodyFrame, Segment};
use bomi_core::geometry::{quat_from_xyzw, Pose, Rotation, Vec3};

use super::{host_port, Source, SourceFrame, SourceStats};
use crate::error::{LiveError, Result};
use crate::osc::{for_each_message, OscArg, OscMessage};
use crate::spec::Spec;

/// The default VMC port (the one VMC performers send to).
pub const DEFAULT_PORT: u16 = 39539;

/// The Unity humanoid bones bomi uses, in topological order (every parent before its
/// children), with the candidate parents (nearest first) and the bomi segment.
const BONES: [(&str, &[usize], Option<Segment>); 14] = [
    ("Hips", &[], Some(Segment::Pelvis)),         // 0, parent: root
    ("Spine", &[0], None),                        // 1
    ("Chest", &[1], None),                        // 2
    ("UpperChest", &[2, 1], None),                // 3
    ("Neck", &[3, 2, 1], None),                   // 4
    ("Head", &[4, 3, 2, 1], Some(Segment::Head)), // 5
    ("LeftShoulder", &[3, 2, 1], Some(Segment::LeftShoulder)), // 6
    ("LeftUpperArm", &[6, 3, 2, 1], Some(Segment::LeftUpperArm)), // 7
    ("LeftLowerArm", &[7], Some(Segment::LeftForearm)), // 8
    ("LeftHand", &[8], Some(Segment::LeftHand)),  // 9
    ("RightShoulder", &[3, 2, 1], Some(Segment::RightShoulder)), // 10
    (
        "RightUpperArm",
        &[10, 3, 2, 1],
        Some(Segment::RightUpperArm),
    ), // 11
    ("RightLowerArm", &[11], Some(Segment::RightForearm)), // 12
    ("RightHand", &[12], Some(Segment::RightHand)), // 13
];

/// Torso candidates, in order of preference: Chest, UpperChest, Spine.
const TORSO: [usize; 3] = [2, 3, 1];

/// Other Unity humanoid bones: understood, not modelled (counted as ignored).
const IGNORED_BONES: [&str; 41] = [
    "LeftUpperLeg",
    "RightUpperLeg",
    "LeftLowerLeg",
    "RightLowerLeg",
    "LeftFoot",
    "RightFoot",
    "LeftToes",
    "RightToes",
    "LeftEye",
    "RightEye",
    "Jaw",
    "LeftThumbProximal",
    "LeftThumbIntermediate",
    "LeftThumbDistal",
    "LeftIndexProximal",
    "LeftIndexIntermediate",
    "LeftIndexDistal",
    "LeftMiddleProximal",
    "LeftMiddleIntermediate",
    "LeftMiddleDistal",
    "LeftRingProximal",
    "LeftRingIntermediate",
    "LeftRingDistal",
    "LeftLittleProximal",
    "LeftLittleIntermediate",
    "LeftLittleDistal",
    "RightThumbProximal",
    "RightThumbIntermediate",
    "RightThumbDistal",
    "RightIndexProximal",
    "RightIndexIntermediate",
    "RightIndexDistal",
    "RightMiddleProximal",
    "RightMiddleIntermediate",
    "RightMiddleDistal",
    "RightRingProximal",
    "RightRingIntermediate",
    "RightRingDistal",
    "RightLittleProximal",
    "RightLittleIntermediate",
    "RightLittleDistal",
];

/// Unity position → bomi position: `(z, −x, y)`.
pub fn unity_to_bomi_position(p: [f64; 3]) -> Vec3 {
    Vec3::new(p[2], -p[0], p[1])
}

/// Unity quaternion `[x, y, z, w]` → bomi rotation: `[−z, x, −y, w]`, normalised;
/// non-finite or zero is an error.
pub fn unity_to_bomi_rotation(q: [f64; 4]) -> bomi_core::Result<Rotation> {
    quat_from_xyzw([-q[2], q[0], -q[1], q[3]])
}

/// A standing upper body as VMC bones (Unity frame, each local to its parent; metres,
/// identity rotations): what the torso-hands and full-angles representations need. For
/// senders in tests, benchmarks and tools.
pub const STANDING_BONES: [(&str, [f32; 3]); 12] = [
    ("Hips", [0.0, 1.0, 0.0]),
    ("Spine", [0.0, 0.1, 0.0]),
    ("Chest", [0.0, 0.2, 0.0]),
    ("Head", [0.0, 0.35, 0.0]),
    ("LeftShoulder", [-0.05, 0.15, 0.0]),
    ("LeftUpperArm", [-0.1, 0.0, 0.0]),
    ("LeftLowerArm", [-0.28, 0.0, 0.0]),
    ("LeftHand", [-0.25, 0.0, 0.0]),
    ("RightShoulder", [0.05, 0.15, 0.0]),
    ("RightUpperArm", [0.1, 0.0, 0.0]),
    ("RightLowerArm", [0.28, 0.0, 0.0]),
    ("RightHand", [0.25, 0.0, 0.0]),
];

/// Encodes what a VMC performer sends for one frame (allocates: for senders in tests,
/// benchmarks and tools, never the frame path): one OSC bundle with the root at the
/// origin, every bone of `bones` (name, position, quaternion `[x, y, z, w]`, Unity
/// frame, local to its parent) and the sender's clock `time` (`/VMC/Ext/T`).
pub fn encode_frame(bones: &[(&str, [f32; 3], [f32; 4])], time: f32) -> Vec<u8> {
    use crate::osc::encode::{bundle, message, Arg};
    let pose = |name: &str, p: [f32; 3], q: [f32; 4]| {
        let mut args = vec![Arg::Str(name.to_string())];
        args.extend(p.iter().chain(&q).map(|&v| Arg::Float(v)));
        args
    };
    let mut elements = vec![message(
        "/VMC/Ext/Root/Pos",
        &pose("root", [0.0; 3], [0.0, 0.0, 0.0, 1.0]),
    )];
    for &(name, p, q) in bones {
        elements.push(message("/VMC/Ext/Bone/Pos", &pose(name, p, q)));
    }
    elements.push(message("/VMC/Ext/T", &[Arg::Float(time)]));
    bundle(&elements)
}

/// [`encode_frame`] of [`STANDING_BONES`] with the chest rotated by `chest_angle` radians
/// about Unity's z axis (a roll of the torso) and every other bone at identity: a moving
/// but simple performer for senders in tests and benchmarks.
pub fn standing_frame(chest_angle: f64, time: f32) -> Vec<u8> {
    let half = (chest_angle / 2.0) as f32;
    let bones: Vec<(&str, [f32; 3], [f32; 4])> = STANDING_BONES
        .iter()
        .map(|&(name, p)| {
            let q = if name == "Chest" {
                [0.0, 0.0, half.sin(), half.cos()]
            } else {
                [0.0, 0.0, 0.0, 1.0]
            };
            (name, p, q)
        })
        .collect();
    encode_frame(&bones, time)
}

#[derive(Debug, Clone, Copy)]
struct BoneState {
    local: Pose,
    seen: bool,
    updated: Option<Instant>,
}

/// Decoding state, separate from the socket so tests can feed packets directly.
#[derive(Debug, Clone)]
pub struct VmcDecoder {
    bones: [BoneState; BONES.len()],
    root: Option<(Pose, Instant)>,
    bone_timeout: Duration,
    source_time: Option<f64>,
    stats: SourceStats,
}

impl VmcDecoder {
    /// A decoder whose bones expire after `bone_timeout`.
    pub fn new(bone_timeout: Duration) -> VmcDecoder {
        VmcDecoder {
            bones: [BoneState {
                local: Pose::identity(),
                seen: false,
                updated: None,
            }; BONES.len()],
            root: None,
            bone_timeout,
            source_time: None,
            stats: SourceStats::default(),
        }
    }

    /// The counters.
    pub fn stats(&self) -> SourceStats {
        self.stats
    }

    /// Decodes one datagram received at `now`; returns whether it updated the body (a
    /// frame is due). Never panics; bad input is counted.
    pub fn feed(&mut self, packet: &[u8], now: Instant) -> bool {
        self.stats.packets += 1;
        let mut updated = false;
        let mut bad = 0u64;
        let mut ignored = 0u64;
        let bones = &mut self.bones;
        let root = &mut self.root;
        let source_time = &mut self.source_time;
        let r = for_each_message(packet, |m| match handle(m, bones, root, source_time, now) {
            Handled::Used => updated = true,
            Handled::Time => {}
            Handled::Ignored => ignored += 1,
            Handled::Bad => bad += 1,
        });
        if r.is_err() {
            self.stats.bad_packets += 1;
            return false;
        }
        self.stats.bad_messages += bad;
        self.stats.ignored_messages += ignored;
        updated
    }

    /// The body at `now` from the bones received so far (`frame.time` left at 0).
    pub fn frame(&self, now: Instant) -> BodyFrame {
        let mut frame = BodyFrame::empty(0.0);
        let root = self.root.map(|(p, _)| p).unwrap_or_else(Pose::identity);
        let fresh = |b: &BoneState| {
            b.updated
                .is_some_and(|t| now.saturating_duration_since(t) <= self.bone_timeout)
        };
        let mut world: [Option<Pose>; BONES.len()] = [None; BONES.len()];
        for (i, (_, parents, _)) in BONES.iter().enumerate() {
            let b = &self.bones[i];
            if !fresh(b) {
                continue;
            }
            let parent = if parents.is_empty() {
                Some(root)
            } else {
                match parents.iter().find(|&&p| self.bones[p].seen) {
                    Some(&p) => world[p],
                    None => None,
                }
            };
            world[i] = parent.map(|p| p.compose(&b.local));
        }
        for (i, (_, _, seg)) in BONES.iter().enumerate() {
            if let Some(seg) = seg {
                frame.set(*seg, world[i]);
            }
        }
        if let Some(&t) = TORSO.iter().find(|&&t| self.bones[t].seen) {
            frame.set(Segment::Torso, world[t]);
        }
        frame
    }
}

enum Handled {
    Used,
    Time,
    Ignored,
    Bad,
}

/// Reads `s name` then `n` numbers into `out`; false on a type mismatch or a non-finite
/// value. Extra trailing arguments are allowed.
fn name_and_floats<'a>(m: &OscMessage<'a>, out: &mut [f64]) -> Option<&'a str> {
    let mut args = m.args();
    let name = match args.next() {
        Some(Ok(OscArg::Str(s))) => s,
        _ => return None,
    };
    for o in out.iter_mut() {
        match args.next() {
            Some(Ok(a)) => match a.as_f64() {
                Some(v) if v.is_finite() => *o = v,
                _ => return None,
            },
            _ => return None,
        }
    }
    Some(name)
}

fn pose_from(v: &[f64; 7]) -> Option<Pose> {
    let r = unity_to_bomi_rotation([v[3], v[4], v[5], v[6]]).ok()?;
    Some(Pose::new(unity_to_bomi_position([v[0], v[1], v[2]]), r))
}

fn handle(
    m: OscMessage<'_>,
    bones: &mut [BoneState; BONES.len()],
    root: &mut Option<(Pose, Instant)>,
    source_time: &mut Option<f64>,
    now: Instant,
) -> Handled {
    let mut v = [0.0; 7];
    match m.address {
        "/VMC/Ext/Bone/Pos" => {
            let Some(name) = name_and_floats(&m, &mut v) else {
                return Handled::Bad;
            };
            let Some(i) = BONES.iter().position(|(n, _, _)| *n == name) else {
                return if IGNORED_BONES.contains(&name) {
                    Handled::Ignored
                } else {
                    Handled::Bad
                };
            };
            let Some(pose) = pose_from(&v) else {
                return Handled::Bad;
            };
            bones[i] = BoneState {
                local: pose,
                seen: true,
                updated: Some(now),
            };
            Handled::Used
        }
        "/VMC/Ext/Root/Pos" => {
            if name_and_floats(&m, &mut v).is_none() {
                return Handled::Bad;
            }
            let Some(pose) = pose_from(&v) else {
                return Handled::Bad;
            };
            *root = Some((pose, now));
            Handled::Used
        }
        "/VMC/Ext/T" => match m.args().next() {
            Some(Ok(a)) => match a.as_f64() {
                Some(t) if t.is_finite() => {
                    *source_time = Some(t);
                    Handled::Time
                }
                _ => Handled::Bad,
            },
            _ => Handled::Bad,
        },
        _ => Handled::Ignored,
    }
}

/// The VMC source: a UDP socket and a [`VmcDecoder`].
pub struct VmcSource {
    socket: UdpSocket,
    buf: Vec<u8>,
    decoder: VmcDecoder,
    start: Instant,
    local: SocketAddr,
}

impl VmcSource {
    /// From a parsed `vmc://` spec.
    pub fn from_spec(spec: &Spec) -> Result<VmcSource> {
        spec.allow_only(&["multicast", "iface", "bone_timeout_ms"])?;
        let addr = host_port(spec, "0.0.0.0", DEFAULT_PORT)?;
        let timeout_ms: f64 = spec.get_or("bone_timeout_ms", 100.0)?;
        if !(timeout_ms.is_finite() && timeout_ms > 0.0 && timeout_ms <= 10_000.0) {
            return Err(spec.error(format!(
                "bone_timeout_ms must be in (0, 10000], got {timeout_ms}"
            )));
        }
        let socket = UdpSocket::bind(addr)
            .map_err(|e| LiveError::io(format!("binding {addr} for {}", spec.raw), e))?;
        if let Some(group) = spec.get("multicast") {
            let group: Ipv4Addr = group.parse().map_err(|_| {
                spec.error(format!("multicast group `{group}` is not an IPv4 address"))
            })?;
            let iface: Ipv4Addr = spec.get_or("iface", Ipv4Addr::UNSPECIFIED)?;
            socket
                .join_multicast_v4(&group, &iface)
                .map_err(|e| LiveError::io(format!("joining multicast group {group}"), e))?;
        } else if spec.get("iface").is_some() {
            return Err(spec.error("`iface` only applies with `multicast`"));
        }
        let local = socket
            .local_addr()
            .map_err(|e| LiveError::io("reading the socket's address", e))?;
        Ok(VmcSource {
            socket,
            buf: vec![0; 65_536],
            decoder: VmcDecoder::new(Duration::from_secs_f64(timeout_ms / 1000.0)),
            start: Instant::now(),
            local,
        })
    }

    /// The address the socket is bound to (useful with port 0).
    pub fn local_addr(&self) -> SocketAddr {
        self.local
    }
}

impl Source for VmcSource {
    fn next_frame(&mut self, timeout: Duration) -> Result<Option<SourceFrame>> {
        let deadline = Instant::now() + timeout;
        loop {
            let now = Instant::now();
            if now >= deadline {
                return Ok(None);
            }
            let wait = (deadline - now).max(Duration::from_micros(100));
            self.socket
                .set_read_timeout(Some(wait))
                .map_err(|e| LiveError::io("setting the VMC socket timeout", e))?;
            let n = match self.socket.recv_from(&mut self.buf) {
                Ok((n, _)) => n,
                Err(e)
                    if matches!(
                        e.kind(),
                        std::io::ErrorKind::WouldBlock
                            | std::io::ErrorKind::TimedOut
                            | std::io::ErrorKind::Interrupted
                    ) =>
                {
                    continue
                }
                Err(e) => return Err(LiveError::io("receiving VMC", e)),
            };
            let receive_time = Instant::now();
            if self.decoder.feed(&self.buf[..n], receive_time) {
                let mut frame = self.decoder.frame(receive_time);
                frame.time = receive_time.duration_since(self.start).as_secs_f64();
                self.decoder.stats.frames += 1;
                return Ok(Some(SourceFrame {
                    frame,
                    source_time: self.decoder.source_time,
                    receive_time,
                }));
            }
        }
    }

    fn stats(&self) -> SourceStats {
        self.decoder.stats()
    }

    fn describe(&self) -> String {
        format!("VMC over OSC/UDP on {}", self.local)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::osc::encode::{bundle, message, Arg};
    use bomi_core::geometry::Euler;
    use nalgebra::Matrix3;

    fn bone(address: &str, name: &str, p: [f32; 3], q: [f32; 4]) -> Vec<u8> {
        let mut args = vec![Arg::Str(name.into())];
        args.extend(p.iter().chain(&q).map(|&v| Arg::Float(v)));
        message(address, &args)
    }

    #[test]
    fn position_and_rotation_conversion_agree_with_the_matrix() {
        let m = Matrix3::<f64>::new(0.0, 0.0, 1.0, -1.0, 0.0, 0.0, 0.0, 1.0, 0.0);
        assert!((m.determinant() + 1.0).abs() < 1e-12);
        assert_eq!(
            unity_to_bomi_position([1.0, 2.0, 3.0]),
            Vec3::new(3.0, -1.0, 2.0)
        );
        let mut g = bomi_core::rng::Rng::new(3);
        for _ in 0..100 {
            let q = [g.normal(), g.normal(), g.normal(), g.normal()];
            let ru = quat_from_xyzw(q).unwrap().to_rotation_matrix().into_inner();
            let want = m * ru * m.transpose();
            let got = unity_to_bomi_rotation(q)
                .unwrap()
                .to_rotation_matrix()
                .into_inner();
            assert!((want - got).abs().max() < 1e-12);
        }
        // Unity: +30° about y (up) turns right; bomi: yaw −30°.
        let h = 15f64.to_radians();
        let r = unity_to_bomi_rotation([0.0, h.sin(), 0.0, h.cos()]).unwrap();
        let e = Euler::from_rotation(&r);
        assert!((e.yaw + 30f64.to_radians()).abs() < 1e-12 && e.roll.abs() < 1e-12);
    }

    #[test]
    fn bundles_build_world_poses_through_the_chain() {
        let mut d = VmcDecoder::new(Duration::from_millis(100));
        let now = Instant::now();
        let id = [0.0, 0.0, 0.0, 1.0];
        let p = bundle(&[
            bone("/VMC/Ext/Root/Pos", "root", [1.0, 0.0, 2.0], id),
            bone("/VMC/Ext/Bone/Pos", "Hips", [0.0, 1.0, 0.0], id),
            bone("/VMC/Ext/Bone/Pos", "Spine", [0.0, 0.1, 0.0], id),
            bone("/VMC/Ext/Bone/Pos", "Chest", [0.0, 0.2, 0.0], id),
            bone("/VMC/Ext/Bone/Pos", "LeftUpperLeg", [0.0, 0.0, 0.0], id),
            message("/VMC/Ext/T", &[Arg::Float(12.5)]),
            message("/VMC/Ext/OK", &[Arg::Int(1)]),
        ]);
        assert!(d.feed(&p, now));
        let f = d.frame(now);
        let torso = f.get(Segment::Torso).unwrap();
        // Unity (1, 1.3, 2) → bomi (2, −1, 1.3).
        assert!((torso.position - Vec3::new(2.0, -1.0, 1.3)).norm() < 1e-6);
        assert!(f.get(Segment::Pelvis).is_some());
        assert!(
            f.get(Segment::LeftHand).is_none(),
            "never sent: missing, not zero"
        );
        assert_eq!(d.source_time, Some(12.5));
        let s = d.stats();
        assert_eq!(
            (s.packets, s.bad_packets, s.bad_messages, s.ignored_messages),
            (1, 0, 0, 2)
        );
        // Stale bones drop out.
        let later = now + Duration::from_millis(150);
        assert!(d.frame(later).get(Segment::Torso).is_none());
    }

    #[test]
    fn bad_packets_and_messages_are_counted() {
        let mut d = VmcDecoder::new(Duration::from_millis(100));
        let now = Instant::now();
        let id = [0.0, 0.0, 0.0, 1.0];
        let good = bone("/VMC/Ext/Bone/Pos", "Chest", [0.0, 0.0, 0.0], id);
        assert!(!d.feed(&good[..good.len() - 2], now), "truncated");
        assert!(!d.feed(b"garbage!", now));
        let zero_q = bone("/VMC/Ext/Bone/Pos", "Chest", [0.0; 3], [0.0; 4]);
        let nan = bone("/VMC/Ext/Bone/Pos", "Chest", [f32::NAN, 0.0, 0.0], id);
        let few = message(
            "/VMC/Ext/Bone/Pos",
            &[Arg::Str("Chest".into()), Arg::Float(1.0)],
        );
        let unknown = bone("/VMC/Ext/Bone/Pos", "Tail", [0.0; 3], id);
        assert!(!d.feed(&bundle(&[zero_q, nan, few, unknown]), now));
        let s = d.stats();
        assert_eq!(s.bad_packets, 2);
        assert_eq!(s.bad_messages, 4);
        assert!(d.frame(now).get(Segment::Torso).is_none());
    }

    #[test]
    fn spec_errors() {
        for (spec, needle) in [
            ("vmc://0.0.0.0:notaport", "invalid port"),
            ("vmc://:0?iface=1.2.3.4", "multicast"),
            ("vmc://:0?bone_timeout_ms=0", "bone_timeout_ms"),
            ("vmc://:0?foo=1", "unknown parameter"),
        ] {
            let e = super::super::open(spec).err().expect(spec).to_string();
            assert!(e.contains(needle), "{spec}: {e}");
        }
    }
}
