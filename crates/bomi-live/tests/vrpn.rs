//! The VRPN client against `tests/peers/vrpn_server.py`, a tracker server written from
//! the protocol documentation: cookie and version exchange, sender and type
//! descriptions (with ids that differ from the client's), reports over UDP and over
//! TCP, several trackers and sensors, messages to ignore, garbage datagrams, a minor
//! and a major version mismatch. Skips, saying why, without `python3`.

use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

use bomi_core::body::Segment;
use bomi_core::geometry::{Euler, Vec3};
use bomi_live::source::{Source, SourceFrame};

fn python() -> bool {
    Command::new("python3")
        .arg("--version")
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false)
}

/// Starts the server; returns it and its port.
fn server(args: &[&str]) -> (Child, u16) {
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/peers/vrpn_server.py");
    let mut child = Command::new("python3")
        .arg(script)
        .args(args)
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut line = String::new();
    BufReader::new(child.stdout.as_mut().unwrap())
        .read_line(&mut line)
        .unwrap();
    let port = line.trim().strip_prefix("PORT ").unwrap().parse().unwrap();
    (child, port)
}

/// Frames until the server disconnects (the source then fails, naming it).
fn frames(src: &mut dyn Source) -> Vec<SourceFrame> {
    let mut out = Vec::new();
    loop {
        match src.next_frame(Duration::from_secs(5)) {
            Ok(Some(f)) => out.push(f),
            Ok(None) => panic!("no frame within 5 s"),
            Err(e) => {
                let e = e.to_string();
                assert!(e.contains("VRPN server 127.0.0.1"), "{e}");
                return out;
            }
        }
    }
}

/// Checks a segment's report: position (x, 0.01 k, 1.5) for some frame k, yaw `deg`.
fn check(f: &SourceFrame, seg: Segment, x: f64, deg: f64) {
    let p = f
        .frame
        .get(seg)
        .unwrap_or_else(|| panic!("{seg:?} missing"));
    let k = (p.position.y / 0.01).round();
    assert!(
        (p.position - Vec3::new(x, 0.01 * k, 1.5)).norm() < 1e-9,
        "{seg:?}: {:?}",
        p.position
    );
    let e = Euler::from_rotation(&p.rotation);
    assert!((e.yaw - deg.to_radians()).abs() < 1e-9, "{seg:?}: {e:?}");
}

#[test]
fn udp_reports_from_two_trackers() {
    if !python() {
        eprintln!("SKIPPED: python3 is not available");
        return;
    }
    let (child, port) = server(&[
        "--trackers",
        "Chest,LHand",
        "--sensors",
        "2",
        "--frames",
        "60",
        "--garbage",
    ]);
    let spec = format!("vrpn://Chest,LHand@127.0.0.1:{port}");
    let mut src = bomi_live::source::open(&spec).unwrap();
    assert!(src.describe().contains("TCP+UDP"), "{}", src.describe());
    let got = frames(src.as_mut());
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success());
    let described = String::from_utf8_lossy(&out.stdout);
    assert!(
        described.contains("Chest,LHand,vrpn_Tracker Pos_Quat"),
        "the client describes its senders and type: {described}"
    );
    assert!(got.len() >= 50, "{} frames", got.len());
    let last = got.last().unwrap();
    // Tracker t: 10° (t + 1) about z; up=z is the identity.
    check(last, Segment::Torso, 0.0, 10.0);
    check(last, Segment::LeftHand, 1.0, 20.0);
    assert!(last.frame.get(Segment::RightHand).is_none());
    assert!(last.source_time.unwrap() > 1e9, "the server's wall clock");
    let s = src.stats();
    assert_eq!(s.bad_packets, 2, "two garbage datagrams: {s:?}");
    assert_eq!(s.bad_messages, 0, "{s:?}");
    // Per UDP packet: sensor 1 of each tracker and a velocity report are ignored.
    assert!(s.ignored_messages >= 3 * 55, "{s:?}");
}

#[test]
fn tcp_only_with_sensors_and_another_minor_version() {
    if !python() {
        eprintln!("SKIPPED: python3 is not available");
        return;
    }
    let (mut child, port) = server(&[
        "--trackers",
        "Body",
        "--sensors",
        "2",
        "--frames",
        "40",
        "--version",
        "07.10",
    ]);
    let spec = format!("vrpn://Body@127.0.0.1:{port}?udp=false&sensors=torso,right_hand");
    let mut src = bomi_live::source::open(&spec).unwrap();
    let d = src.describe();
    assert!(d.contains("07.10") && d.contains("over TCP;"), "{d}");
    let got = frames(src.as_mut());
    assert!(child.wait().unwrap().success());
    assert!(got.len() >= 30, "{} frames", got.len());
    let last = got.last().unwrap();
    check(last, Segment::Torso, 0.0, 10.0);
    check(last, Segment::RightHand, 0.1, 10.0);
    assert_eq!(src.stats().bad_packets, 0);
}

#[test]
fn a_major_version_mismatch_is_refused() {
    if !python() {
        eprintln!("SKIPPED: python3 is not available");
        return;
    }
    let (mut child, port) = server(&["--trackers", "Chest", "--version", "08.00"]);
    let e = bomi_live::source::open(&format!("vrpn://Chest@127.0.0.1:{port}"))
        .err()
        .expect("refused")
        .to_string();
    assert!(e.contains("version mismatch") && e.contains("08.00"), "{e}");
    child.wait().unwrap();
}
