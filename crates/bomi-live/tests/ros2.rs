//! ROS 2 interoperability (feature `ros2`) with Cyclone DDS, a DDS implementation bomi
//! did not write (`tests/peers/ros2_peer.py`, PyPI `cyclonedds`): a Cyclone subscriber
//! reads bomi's `geometry_msgs/Twist` and `TwistStamped` on `rt/cmd_vel`, and a Cyclone
//! publisher feeds `geometry_msgs/PoseStamped` to the ROS 2 source. Each test uses its
//! own DDS domain and skips, saying why, when `cyclonedds` is not importable.
#![cfg(feature = "ros2")]

use std::io::{BufRead, BufReader, Read};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use bomi_core::body::Segment;
use bomi_core::geometry::{Euler, Vec3};
use bomi_core::robot::RobotProfile;
use bomi_live::shaper::ShaperState;

const PEER: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/peers/ros2_peer.py");

fn cyclone() -> bool {
    let ok = Command::new("python3")
        .args(["-c", "import cyclonedds.domain"])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    if !ok {
        eprintln!("SKIPPED: cyclonedds is not importable (pip install cyclonedds)");
    }
    ok
}

fn domain(offset: u32) -> u16 {
    (100 + (std::process::id() + offset) % 100) as u16
}

/// Publishes (armed and disarmed in turn) until the listener has its samples.
fn twist_samples(kind: &str, offset: u32) -> Vec<serde_json::Value> {
    let d = domain(offset);
    let mut child = Command::new("python3")
        .args([PEER, "listen", &d.to_string(), kind, "12"])
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut out = BufReader::new(child.stdout.take().unwrap());
    let mut line = String::new();
    out.read_line(&mut line).unwrap();
    assert_eq!(line.trim(), "READY");
    let q = RobotProfile::builtin("quadrotor").unwrap();
    let spec = format!("ros2://cmd_vel?domain={d}&type={kind}");
    let mut sink = bomi_live::sink::open(&spec, &q).unwrap();
    assert!(sink.is_real_robot());
    let start = Instant::now();
    let mut k = 0u32;
    while child.try_wait().unwrap().is_none() && start.elapsed() < Duration::from_secs(40) {
        let state = if k.is_multiple_of(2) {
            ShaperState::Armed
        } else {
            ShaperState::Disarmed
        };
        sink.send(1.25, &[1.0, 0.5, -0.25, 0.3], state).unwrap();
        k += 1;
        std::thread::sleep(Duration::from_millis(20));
    }
    assert!(
        child.wait().unwrap().success(),
        "the listener got its samples"
    );
    let mut json = String::new();
    out.read_to_string(&mut json).unwrap();
    assert!(sink.stats().sent > 0 && sink.stats().errors == 0);
    serde_json::from_str(&json).unwrap()
}

fn check_twists(samples: &[serde_json::Value]) {
    let (mut armed, mut safe) = (0, 0);
    for s in samples {
        let v = |k: &str, i: usize| s[k][i].as_f64().unwrap();
        let got = [
            v("linear", 0),
            v("linear", 1),
            v("linear", 2),
            v("angular", 0),
            v("angular", 1),
            v("angular", 2),
        ];
        if got == [1.0, 0.5, -0.25, 0.0, 0.0, 0.3] {
            armed += 1;
        } else {
            assert_eq!(got, [0.0; 6], "disarmed: the safe zero twist");
            safe += 1;
        }
    }
    assert!(armed > 0 && safe > 0, "{armed} armed, {safe} safe");
}

#[test]
fn cyclone_reads_bomi_twist_on_cmd_vel() {
    if !cyclone() {
        return;
    }
    let s = twist_samples("twist", 0);
    assert_eq!(s.len(), 12);
    check_twists(&s);
}

#[test]
fn cyclone_reads_bomi_twist_stamped() {
    if !cyclone() {
        return;
    }
    let s = twist_samples("twist_stamped", 1);
    check_twists(&s);
    assert!((s[0]["stamp"].as_f64().unwrap() - 1.25).abs() < 1e-9);
    assert_eq!(s[0]["frame_id"], "base_link");
}

#[test]
fn cyclone_pose_stamped_feeds_the_source() {
    if !cyclone() {
        return;
    }
    let d = domain(2);
    let mut src = bomi_live::source::open(&format!("ros2://mocap/Chest/pose?domain={d}")).unwrap();
    let mut child = Command::new("python3")
        .args([PEER, "publish", &d.to_string(), "mocap/Chest/pose", "30"])
        .spawn()
        .unwrap();
    let mut frame = None;
    let start = Instant::now();
    while frame.is_none() && start.elapsed() < Duration::from_secs(30) {
        frame = src.next_frame(Duration::from_millis(500)).unwrap();
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let f = frame.expect("a frame from Cyclone");
    let torso = f.frame.get(Segment::Torso).expect("Chest → torso");
    assert!((torso.position - Vec3::new(1.0, 2.0, 3.0)).norm() < 1e-12);
    let e = Euler::from_rotation(&torso.rotation);
    assert!((e.yaw - std::f64::consts::FRAC_PI_2).abs() < 1e-9, "{e:?}");
    assert_eq!(f.source_time, Some(7.5));
    assert!(f.frame.get(Segment::LeftHand).is_none());
}
