//! Interoperability with peers bomi did not write: python-osc sends VMC bundles to the
//! VMC source; pymavlink decodes what the MAVLink sink sends. Each test skips, saying
//! why, when its Python package is not importable (`pip install python-osc pymavlink`).

use std::net::UdpSocket;
use std::process::Command;
use std::time::Duration;

use bomi_core::body::Segment;
use bomi_core::geometry::{Euler, Vec3};
use bomi_core::robot::RobotProfile;
use bomi_live::shaper::ShaperState;
use bomi_live::source::vmc::VmcSource;
use bomi_live::source::Source;
use bomi_live::spec::Spec;

fn python_has(module: &str) -> bool {
    Command::new("python3")
        .args(["-c", &format!("import {module}")])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false)
}

const OSC_SENDER: &str = r##"
import sys, time, math
from pythonosc.udp_client import SimpleUDPClient
from pythonosc.osc_bundle_builder import OscBundleBuilder, IMMEDIATELY
from pythonosc.osc_message_builder import OscMessageBuilder
port = int(sys.argv[1])
c = SimpleUDPClient("127.0.0.1", port)
def msg(addr, *args):
    m = OscMessageBuilder(address=addr)
    for a in args:
        m.add_arg(a)
    return m.build()
h = math.radians(20) / 2
ident = (0.0, 0.0, 0.0, 1.0)
bones = [
    ("Hips", (0.0, 1.0, 0.0), ident),
    ("Spine", (0.0, 0.1, 0.0), ident),
    ("Chest", (0.0, 0.2, 0.0), (0.0, math.sin(h), 0.0, math.cos(h))),
    ("LeftShoulder", (-0.05, 0.1, 0.0), ident),
    ("LeftUpperArm", (-0.1, 0.0, 0.0), ident),
    ("LeftLowerArm", (-0.3, 0.0, 0.0), ident),
    ("LeftHand", (-0.25, 0.0, 0.0), ident),
    ("LeftUpperLeg", (0.1, -0.1, 0.0), ident),
]
for k in range(40):
    b = OscBundleBuilder(IMMEDIATELY)
    b.add_content(msg("/VMC/Ext/Root/Pos", "root", 1.0, 0.0, 2.0, *ident))
    for name, p, q in bones:
        b.add_content(msg("/VMC/Ext/Bone/Pos", name, *p, *q))
    b.add_content(msg("/VMC/Ext/T", float(k) * 0.01))
    c.send(b.build())
    if k == 20:
        c._sock.sendto(b"#bundle\0garbage", ("127.0.0.1", port))
    time.sleep(0.005)
"##;

#[test]
fn python_osc_sends_vmc_bundles() {
    if !python_has("pythonosc") {
        eprintln!("SKIPPED: python-osc is not importable (pip install python-osc)");
        return;
    }
    let spec = Spec::parse("vmc://127.0.0.1:0").unwrap();
    let mut src = VmcSource::from_spec(&spec).unwrap();
    let port = src.local_addr().port().to_string();
    let mut child = Command::new("python3")
        .args(["-c", OSC_SENDER, &port])
        .spawn()
        .unwrap();
    let mut frames = Vec::new();
    while frames.len() < 30 {
        match src.next_frame(Duration::from_secs(5)).unwrap() {
            Some(f) => frames.push(f),
            None => break,
        }
    }
    assert!(child.wait().unwrap().success());
    while let Some(f) = src.next_frame(Duration::from_millis(200)).unwrap() {
        frames.push(f);
    }
    assert!(frames.len() >= 30, "{} frames", frames.len());
    let f = &frames.last().unwrap().frame;
    let torso = f.get(Segment::Torso).expect("torso present");
    // Unity root (1, 0, 2) + hips (0, 1, 0) + spine (0, .1, 0) + chest (0, .2, 0)
    // = (1, 1.3, 2) in Unity = (2, −1, 1.3) in bomi.
    assert!(
        (torso.position - Vec3::new(2.0, -1.0, 1.3)).norm() < 1e-5,
        "{:?}",
        torso.position
    );
    // +20° about Unity's up axis = yaw −20° in bomi.
    let e = Euler::from_rotation(&torso.rotation);
    assert!((e.yaw + 20f64.to_radians()).abs() < 1e-5, "{e:?}");
    assert!(f.get(Segment::LeftHand).is_some());
    assert!(
        f.get(Segment::RightHand).is_none(),
        "never sent: missing, not zero-filled"
    );
    let s = src.stats();
    assert_eq!(s.bad_packets, 1, "{s:?}");
    assert!(s.ignored_messages >= 40, "LeftUpperLeg is ignored: {s:?}");
    assert_eq!(frames.last().unwrap().source_time, Some(0.39f32 as f64));
}

const MAV_DECODER: &str = r#"
import os, sys, json
os.environ["MAVLINK20"] = "1"
from pymavlink.dialects.v20 import common as mav
data = open(sys.argv[1], "rb").read()
m = mav.MAVLink(None)
out = []
for msg in m.parse_buffer(data) or []:
    d = msg.to_dict()
    d["_seq"] = msg.get_seq()
    d["_crc_ok"] = not msg.get_header().__dict__.get("bad_crc", False)
    out.append(d)
print(json.dumps(out))
"#;

#[test]
fn pymavlink_decodes_the_mavlink_sink() {
    if !python_has("pymavlink") {
        eprintln!("SKIPPED: pymavlink is not importable (pip install pymavlink)");
        return;
    }
    let rx = UdpSocket::bind("127.0.0.1:0").unwrap();
    rx.set_read_timeout(Some(Duration::from_secs(2))).unwrap();
    let port = rx.local_addr().unwrap().port();
    let q = RobotProfile::builtin("quadrotor").unwrap();
    let mut bytes = Vec::new();
    let mut buf = [0u8; 512];
    let mut capture = |spec: &str, sends: &[(f64, [f64; 4], ShaperState)]| {
        let mut sink = bomi_live::sink::open(spec, &q).unwrap();
        for (t, u, st) in sends {
            sink.send(*t, u, *st).unwrap();
        }
        while let Ok(n) = rx.recv(&mut buf) {
            bytes.extend_from_slice(&buf[..n]);
            if rx.peek(&mut [0u8; 1]).is_err() {
                break;
            }
        }
    };
    rx.set_read_timeout(Some(Duration::from_millis(300)))
        .unwrap();
    let armed = ShaperState::Armed;
    let u = [1.0, 0.5, -0.75, 0.5];
    capture(
        &format!("mavlink://udpout:127.0.0.1:{port}?mode=manual&target=7"),
        &[(0.0, u, armed), (0.5, u, ShaperState::Disarmed)],
    );
    capture(
        &format!("mavlink://udpout:127.0.0.1:{port}?mode=velocity"),
        &[(1.0, u, armed)],
    );
    let dir = tempfile_dir();
    let path = dir.join("mav.bin");
    std::fs::write(&path, &bytes).unwrap();
    let o = Command::new("python3")
        .args(["-c", MAV_DECODER, path.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let msgs: Vec<serde_json::Value> = serde_json::from_slice(&o.stdout).unwrap();
    let types: Vec<&str> = msgs
        .iter()
        .map(|m| m["mavpackettype"].as_str().unwrap())
        .collect();
    assert_eq!(
        types,
        [
            "HEARTBEAT",
            "MANUAL_CONTROL",
            "MANUAL_CONTROL",
            "HEARTBEAT",
            "SET_POSITION_TARGET_LOCAL_NED"
        ],
        "{msgs:?}"
    );
    assert_eq!(msgs[0]["type"], 6);
    let mc = &msgs[1];
    // forward 1.0 of ±2 → x 500; lateral 0.5 (left) of ±2 → y −250 (y is positive to
    // the right); vertical −0.75 of ±1.5 → −500 → throttle 500 − 250 = 250 (z is thrust,
    // 0…1000, 500 = hold); yaw_rate 0.5 of ±π/2 (counter-clockwise, yaw left) → r −318
    // (r is positive for yaw right, clockwise seen from above).
    assert_eq!(
        (mc["x"].as_i64(), mc["y"].as_i64()),
        (Some(500), Some(-250))
    );
    assert_eq!(
        (mc["z"].as_i64(), mc["r"].as_i64()),
        (Some(250), Some(-318))
    );
    assert_eq!(mc["target"], 7);
    let safe = &msgs[2];
    assert_eq!(
        (
            safe["x"].as_i64(),
            safe["y"].as_i64(),
            safe["z"].as_i64(),
            safe["r"].as_i64()
        ),
        (Some(0), Some(0), Some(500), Some(0)),
        "disarmed: safe values only"
    );
    let sp = &msgs[4];
    assert_eq!(sp["coordinate_frame"], 8);
    assert_eq!(sp["type_mask"], 1479);
    assert_eq!(sp["time_boot_ms"], 1000);
    let f = |k: &str| sp[k].as_f64().unwrap();
    assert!((f("vx") - 1.0).abs() < 1e-6 && (f("vy") + 0.5).abs() < 1e-6);
    assert!((f("vz") - 0.75).abs() < 1e-6 && (f("yaw_rate") + 0.5).abs() < 1e-6);
    std::fs::remove_dir_all(&dir).unwrap();
}

fn tempfile_dir() -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("bomi-live-mav-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}
