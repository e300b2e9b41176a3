//! Garbage on the wire, through real sockets: the NatNet source drops and counts
//! truncated, wrongly sized, random and non-finite datagrams and still delivers the good
//! frame after them; the VRPN source refuses a TCP stream whose framing is corrupt with
//! an error naming the server, having counted the bad packet.

use std::io::{Read, Write};
use std::net::{TcpListener, UdpSocket};
use std::thread;
use std::time::Duration;

use bomi_core::body::Segment;
use bomi_live::source::vrpn::wire;
use natnet::{
    ConnectionInfo, DataSet, ModelDef, PlannedBody, RigidBodyDef, ServerInfo, SyntheticServer,
    Version, NAT_CONNECT, NAT_REQUEST_MODELDEF,
};

#[test]
fn natnet_garbage_is_counted_and_dropped() {
    let socket = UdpSocket::bind("127.0.0.1:0").unwrap();
    let port = socket.local_addr().unwrap().port();
    let server = thread::spawn(move || {
        let v = Version::V4_1;
        let synth = SyntheticServer::new(v, 1_000_000);
        let info = ServerInfo {
            application_name: "garbage".into(),
            server_version: v,
            protocol_version: v,
            high_res_clock_frequency: 1_000_000,
            connection: ConnectionInfo {
                data_port: 1511,
                multicast: false,
                multicast_group: [0; 4],
            },
        };
        let model = ModelDef {
            datasets: vec![DataSet::RigidBody(RigidBodyDef {
                name: "Chest".into(),
                id: 1,
                parent_id: -1,
                offset: [0.0; 3],
                tail: 0i32.to_le_bytes().to_vec(),
            })],
        };
        let q = [0.0, 0.0, 0.0, 1.0];
        let good = synth
            .datagram(1, 0.5, &[PlannedBody::tracked(1, [0.0, 1.0, 0.0], q)])
            .unwrap();
        let nan = synth
            .datagram(2, 0.6, &[PlannedBody::tracked(1, [f32::NAN, 1.0, 0.0], q)])
            .unwrap();
        let mut wrong = good.clone();
        wrong[20..24].copy_from_slice(&(-5i32).to_le_bytes()); // a negative section size
        let mut noise = vec![7u8, 0];
        noise.extend((0..200u32).map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8));
        let mut buf = [0u8; 1024];
        loop {
            let (_, from) = socket.recv_from(&mut buf).unwrap();
            let id = u16::from_le_bytes([buf[0], buf[1]]);
            if id == NAT_CONNECT {
                socket.send_to(&info.to_datagram().unwrap(), from).unwrap();
            } else if id == NAT_REQUEST_MODELDEF {
                socket
                    .send_to(&synth.model_def_datagram(&model).unwrap(), from)
                    .unwrap();
                thread::sleep(Duration::from_millis(50));
                for d in [
                    &good[..good.len() - 5],
                    &[7u8][..],
                    &wrong,
                    &noise,
                    &nan,
                    &good,
                ] {
                    socket.send_to(d, from).unwrap();
                }
                return;
            }
        }
    });
    let mut src = bomi_live::source::open(&format!("natnet://127.0.0.1:{port}")).unwrap();
    let first = src.next_frame(Duration::from_secs(2)).unwrap().unwrap();
    assert!(
        first.frame.get(Segment::Torso).is_none(),
        "NaN: missing, not zero"
    );
    let second = src.next_frame(Duration::from_secs(2)).unwrap().unwrap();
    assert!(second.frame.get(Segment::Torso).is_some());
    assert_eq!(second.source_time, Some(0.5));
    server.join().unwrap();
    let s = src.stats();
    assert_eq!(
        (s.bad_packets, s.bad_messages, s.frames),
        (4, 1, 2),
        "{s:?}"
    );
}

#[test]
fn vrpn_corrupt_tcp_framing_is_an_error_naming_the_server() {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let port = listener.local_addr().unwrap().port();
    let server = thread::spawn(move || {
        let (mut conn, _) = listener.accept().unwrap();
        conn.write_all(&wire::cookie()).unwrap();
        let mut theirs = [0u8; wire::COOKIE_LEN];
        conn.read_exact(&mut theirs).unwrap();
        let mut out = Vec::new();
        wire::encode_message(
            &mut out,
            0,
            wire::SENDER_DESCRIPTION,
            &wire::description_body("Chest"),
        );
        out.extend_from_slice(&3u32.to_be_bytes()); // a length shorter than a header
        out.extend_from_slice(&[0u8; 20]);
        conn.write_all(&out).unwrap();
        thread::sleep(Duration::from_millis(300));
    });
    let mut src =
        bomi_live::source::open(&format!("vrpn://Chest@127.0.0.1:{port}?udp=false")).unwrap();
    let e = src
        .next_frame(Duration::from_secs(2))
        .expect_err("corrupt stream")
        .to_string();
    assert!(
        e.contains(&format!("127.0.0.1:{port}")) && e.contains("length 3"),
        "{e}"
    );
    assert_eq!(src.stats().bad_packets, 1);
    server.join().unwrap();
}
