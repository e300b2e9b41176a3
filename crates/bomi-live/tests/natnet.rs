//! The NatNet source against a server bomi did not write: the `natnet` crate's encoders
//! (SERVERINFO, MODELDEF) and its `SyntheticServer` (FrameOfData) behind a UDP socket,
//! answering NAT_CONNECT and NAT_REQUEST_MODELDEF as Motive does and streaming unicast
//! frames to the client's command socket, in the 3.1, 4.0 and 4.1 layouts.

use std::net::UdpSocket;
use std::thread;
use std::time::{Duration, Instant};

use bomi_core::body::Segment;
use bomi_core::geometry::Vec3;
use natnet::{
    ConnectionInfo, DataSet, ModelDef, PlannedBody, PlannedSections, RigidBody, RigidBodyDef,
    ServerInfo, Skeleton, SkeletonDef, SyntheticServer, Version, NAT_CONNECT, NAT_REQUEST_MODELDEF,
};

fn rb_def(name: &str, id: i32) -> RigidBodyDef {
    RigidBodyDef {
        name: name.into(),
        id,
        parent_id: -1,
        offset: [0.0; 3],
        // The marker description: no markers.
        tail: 0i32.to_le_bytes().to_vec(),
    }
}

/// Chest and LHand as rigid bodies, a Wand nobody maps, and a skeleton whose RHand bone
/// feeds the right hand.
fn model() -> ModelDef {
    ModelDef {
        datasets: vec![
            DataSet::RigidBody(rb_def("Chest", 1)),
            DataSet::RigidBody(rb_def("LHand", 2)),
            DataSet::RigidBody(rb_def("Wand", 3)),
            DataSet::Skeleton(SkeletonDef {
                name: "Skel".into(),
                id: 5,
                rigid_bodies: vec![rb_def("Skel_RHand", 7)],
            }),
        ],
    }
}

const FRAMES: i32 = 60;

/// Serves one client; frame k has Chest at (0.1, 1.2 + 0.001 k, 0.3) (Motive y-up),
/// LHand occluded every 10th frame, the Wand, and the skeleton's RHand.
fn serve(socket: UdpSocket, version: Version) {
    let server = SyntheticServer::new(version, 1_000_000);
    let info = ServerInfo {
        application_name: "Motive".into(),
        server_version: Version::new(3, 1, 0, 0),
        protocol_version: version,
        high_res_clock_frequency: 1_000_000,
        connection: ConnectionInfo {
            data_port: 1511,
            multicast: false,
            multicast_group: [239, 255, 42, 99],
        },
    };
    let mut buf = [0u8; 2048];
    let mut client = None;
    let deadline = Instant::now() + Duration::from_secs(10);
    socket
        .set_read_timeout(Some(Duration::from_millis(20)))
        .unwrap();
    let mut k = 0;
    while Instant::now() < deadline && k < FRAMES {
        if let Ok((n, from)) = socket.recv_from(&mut buf) {
            let id = u16::from_le_bytes([buf[0], buf[1]]);
            if n >= 4 && id == NAT_CONNECT {
                socket.send_to(&info.to_datagram().unwrap(), from).unwrap();
            } else if id == NAT_REQUEST_MODELDEF {
                let dg = server.model_def_datagram(&model()).unwrap();
                socket.send_to(&dg, from).unwrap();
                client = Some(from);
            }
        }
        let Some(to) = client else { continue };
        let q = [0.0, 0.0, 0.0, 1.0];
        let lhand = if k % 10 == 0 {
            PlannedBody::dropout(2)
        } else {
            PlannedBody::tracked(2, [0.4, 1.0, 0.5], q)
        };
        let bodies = [
            PlannedBody::tracked(1, [0.1, 1.2 + 0.001 * k as f32, 0.3], q),
            lhand,
            PlannedBody::tracked(3, [9.0; 3], q),
        ];
        let sections = PlannedSections {
            skeletons: vec![Skeleton {
                id: 5,
                rigid_bodies: vec![RigidBody {
                    id: (5 << 16) | 7,
                    position: [-0.4, 1.0, 0.5],
                    orientation: q,
                    mean_marker_error: 0.0,
                    params: 1,
                }],
            }],
            ..PlannedSections::default()
        };
        let dg = server
            .datagram_with_sections(k, f64::from(k) / 240.0, &bodies, &sections)
            .unwrap();
        socket.send_to(&dg, to).unwrap();
        k += 1;
        thread::sleep(Duration::from_millis(4));
    }
}

fn run(version: Version) {
    let socket = UdpSocket::bind("127.0.0.1:0").unwrap();
    let port = socket.local_addr().unwrap().port();
    let server = thread::spawn(move || serve(socket, version));
    let mut src = bomi_live::source::open(&format!("natnet://127.0.0.1:{port}")).unwrap();
    let d = src.describe();
    assert!(
        d.contains(&format!("NatNet {version}")) && d.contains("unicast"),
        "{d}"
    );
    let mut frames = Vec::new();
    while let Some(f) = src.next_frame(Duration::from_millis(500)).unwrap() {
        frames.push(f);
    }
    server.join().unwrap();
    assert!(
        frames.len() >= FRAMES as usize - 5,
        "{} frames",
        frames.len()
    );
    let mut occluded = 0;
    for f in &frames {
        let k = (f.source_time.unwrap() * 240.0).round();
        let torso = f.frame.get(Segment::Torso).expect("chest tracked");
        // Motive (x, y, z) → bomi (z, x, y).
        let want = Vec3::new(0.3, 0.1, 1.2 + 0.001 * k);
        assert!(
            (torso.position - want).norm() < 1e-6,
            "{k}: {:?}",
            torso.position
        );
        let rh = f.frame.get(Segment::RightHand).expect("skeleton bone");
        assert!((rh.position - Vec3::new(0.5, -0.4, 1.0)).norm() < 1e-6);
        match f.frame.get(Segment::LeftHand) {
            None => {
                occluded += 1;
                assert_eq!(k % 10.0, 0.0, "only the dropouts are missing");
            }
            Some(p) => assert!((p.position - Vec3::new(0.5, 0.4, 1.0)).norm() < 1e-6),
        }
    }
    assert!(occluded >= 4, "{occluded} occluded frames");
    let s = src.stats();
    assert_eq!(s.bad_packets, 0, "{s:?}");
    assert_eq!(
        s.ignored_messages, s.frames,
        "the Wand, once per frame: {s:?}"
    );
}

#[test]
fn natnet_4_1_unicast() {
    run(Version::V4_1);
}

#[test]
fn natnet_4_0_unicast() {
    run(Version::new(4, 0, 0, 0));
}

#[test]
fn natnet_3_1_unicast() {
    run(Version::new(3, 1, 0, 0));
}
