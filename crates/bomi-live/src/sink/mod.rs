//! Where commands go. Each sink is named by a URL-like spec (DESIGN.md §8):
//!
//! * `sim://ROBOT[?task=gates|peg&course=FILE]` — the simulator and a task ([`sim`]);
//! * `crazyflie://URI` — a Bitcraze Crazyflie (feature `crazyflie`, [`crazyflie`]); a
//!   **real robot**;
//! * `stdout://` — JSON lines on standard output ([`stdout`]);
//! * `udp://HOST:PORT[?format=json|binary]` — one datagram per command ([`udp`]);
//! * `mavlink://udpout:HOST:PORT[?mode=manual|velocity&…]` — MAVLink v2 to PX4 or
//!   ArduPilot ([`mavlink`]); a **real robot**;
//! * `ros2://TOPIC[?type=twist|twist_stamped&…]` — `geometry_msgs/Twist` over ROS 2
//!   (feature `ros2`, `ros2` module); a **real robot**.
//!
//! A real-robot sink sends nothing but the profile's safe values unless the state it is
//! given is [`ShaperState::Armed`], whatever the command vector says — a second guard
//! behind the shaper's own.

pub mod crazyflie;
pub mod mavlink;
#[cfg(feature = "ros2")]
pub mod ros2;
pub mod sim;
pub mod stdout;
pub mod udp;

use std::io::Write;

use bomi_core::robot::RobotProfile;

use crate::error::Result;
use crate::shaper::ShaperState;
use crate::spec::Spec;

/// Counters of a sink.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SinkStats {
    /// Commands sent.
    pub sent: u64,
    /// Sends that failed (no listener, full socket buffer); the command is dropped.
    pub errors: u64,
}

/// A command consumer.
pub trait Sink: Send {
    /// Sends the command `u` (robot DoF order) at session time `t` (s) in `state`.
    /// Transient failures are counted, not returned; errors are for a broken sink.
    fn send(&mut self, t: f64, u: &[f64], state: ShaperState) -> Result<()>;

    /// Whether this sink drives a real robot (commands then need an explicit arm).
    fn is_real_robot(&self) -> bool;

    /// The counters so far.
    fn stats(&self) -> SinkStats;

    /// One line saying what this sink is.
    fn describe(&self) -> String;

    /// Whether the sink is done (a simulated task finished or out of time); the session
    /// then ends.
    fn finished(&self) -> bool {
        false
    }

    /// The task's metrics so far, for a sink that runs a task (the simulator).
    fn task_metrics(&self) -> Option<bomi_sim::task::TaskMetrics> {
        None
    }
}

/// Opens the sink named by `spec` for `profile`.
pub fn open(spec: &str, profile: &RobotProfile) -> Result<Box<dyn Sink>> {
    let s = Spec::parse(spec)?;
    match s.scheme.as_str() {
        "stdout" => Ok(Box::new(stdout::StdoutSink::from_spec(&s)?)),
        "udp" => Ok(Box::new(udp::UdpSink::from_spec(&s)?)),
        "mavlink" => Ok(Box::new(mavlink::MavlinkSink::from_spec(&s, profile)?)),
        #[cfg(feature = "ros2")]
        "ros2" => Ok(Box::new(ros2::Ros2Sink::from_spec(&s, profile)?)),
        #[cfg(not(feature = "ros2"))]
        "ros2" => Err(s.error("bomi was built without ROS 2 (cargo feature `ros2`)")),
        "sim" => Ok(Box::new(sim::SimSink::from_spec(&s, profile)?)),
        "crazyflie" => Ok(Box::new(crazyflie::CrazyflieSink::from_spec(&s, profile)?)),
        other => Err(s.error(format!(
            "unknown sink scheme `{other}` (available: stdout://, udp://, mavlink://, ros2://, sim://, crazyflie://)"
        ))),
    }
}

/// The state's wire code: 0 disarmed, 1 armed, 2 failsafe (stale), 3 failsafe (invalid
/// frame), 4 failsafe (not calibrated).
pub fn state_code(state: ShaperState) -> u8 {
    use crate::shaper::FailsafeReason::*;
    match state {
        ShaperState::Disarmed => 0,
        ShaperState::Armed => 1,
        ShaperState::Failsafe { reason: Stale } => 2,
        ShaperState::Failsafe {
            reason: InvalidFrame,
        } => 3,
        ShaperState::Failsafe {
            reason: NotCalibrated,
        } => 4,
    }
}

/// Writes one JSON line (with `\n`) into `buf` (cleared first; its capacity is reused,
/// so after the first few calls nothing is allocated):
/// `{"seq":N,"t":T,"state":"armed","reason":null,"u":[…]}`. `reason` is the failsafe
/// reason (`"stale"`, `"invalid-frame"`, `"not-calibrated"`) or `null`. Numbers are
/// Rust's shortest round-trip form; a non-finite value (never produced by the shaper)
/// is written as `null`.
pub fn write_json_line(buf: &mut Vec<u8>, seq: u64, t: f64, state: ShaperState, u: &[f64]) {
    buf.clear();
    let _ = write!(buf, "{{\"seq\":{seq},\"t\":");
    write_num(buf, t);
    let _ = write!(buf, ",\"state\":\"{}\",\"reason\":", state.name());
    match state.reason() {
        Some(r) => {
            let _ = write!(buf, "\"{}\"", r.name());
        }
        None => buf.extend_from_slice(b"null"),
    }
    buf.extend_from_slice(b",\"u\":[");
    for (j, v) in u.iter().enumerate() {
        if j > 0 {
            buf.push(b',');
        }
        write_num(buf, *v);
    }
    buf.extend_from_slice(b"]}\n");
}

fn write_num(buf: &mut Vec<u8>, v: f64) {
    if v.is_finite() {
        let _ = write!(buf, "{v:?}");
    } else {
        buf.extend_from_slice(b"null");
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shaper::FailsafeReason;

    #[test]
    fn json_lines_parse_back() {
        let mut buf = Vec::new();
        write_json_line(&mut buf, 7, 1.25, ShaperState::Armed, &[0.1, -2.0, 1e-300]);
        let v: serde_json::Value = serde_json::from_slice(&buf).unwrap();
        assert_eq!(v["seq"], 7);
        assert_eq!(v["t"], 1.25);
        assert_eq!(v["state"], "armed");
        assert!(v["reason"].is_null());
        assert_eq!(v["u"][2].as_f64().unwrap(), 1e-300);
        let st = ShaperState::Failsafe {
            reason: FailsafeReason::Stale,
        };
        write_json_line(&mut buf, 8, 2.0, st, &[f64::NAN]);
        let v: serde_json::Value = serde_json::from_slice(&buf).unwrap();
        assert_eq!(v["reason"], "stale");
        assert!(v["u"][0].is_null());
    }

    #[test]
    fn unknown_and_unimplemented_sinks_are_clear_errors() {
        let p = RobotProfile::builtin("quadrotor").unwrap();
        let e = open("tcp://x:1", &p).err().unwrap().to_string();
        assert!(e.contains("unknown sink scheme"), "{e}");
        #[cfg(not(feature = "ros2"))]
        {
            let e = open("ros2://cmd_vel", &p).err().unwrap().to_string();
            assert!(e.contains("without ROS 2"), "{e}");
        }
    }
}
