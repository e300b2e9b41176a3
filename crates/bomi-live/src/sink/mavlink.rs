//! `mavlink://udpout:HOST:PORT[?mode=manual|velocity&sysid=255&compid=190&target=1&target_comp=1&throttle=positive|symmetric]`
//! — MAVLink v2 over UDP to a PX4 or ArduPilot vehicle (or a ground station / router),
//! encoded by [`crate::mavlink`]. A **real robot** sink.
//!
//! It sends a GCS `HEARTBEAT` once per second of session time (and with the first
//! command), and per command either:
//!
//! * `mode=manual` (default): `MANUAL_CONTROL` to system `target`. Axes by DoF name,
//!   each scaled by the DoF's largest magnitude `max(|min|, |max|)` to ±1000 and rounded:
//!   `x` ← `pitch` (bomi's positive pitch is nose down = stick forward) or `forward`;
//!   `y` ← `roll` (positive = bank right) or −`lateral` (bomi's lateral is positive to the
//!   left, MAVLink's y to the right); `r` ← −`yaw_rate` (bomi's yaw rate is positive
//!   counter-clockwise seen from above, z up; MAVLink's `r` is positive for yaw to the
//!   right, clockwise seen from above, as QGroundControl sends it and PX4 and ArduPilot
//!   read it — `common.xml` said the opposite until mavlink/mavlink#2398 corrected its
//!   description to match them); `z` ← `vertical` or `speed`, with
//!   `throttle=positive` (default, the PX4/ArduPilot stick convention) mapping −max…max
//!   to 0…1000 (500 = hold), `throttle=symmetric` to −1000…1000. An axis with no DoF
//!   is sent as `INT16_MAX`, "invalid" by the definition.
//! * `mode=velocity` (profiles with `forward`, `lateral`, `vertical`, `yaw_rate`, i.e.
//!   the quadrotor): `SET_POSITION_TARGET_LOCAL_NED` in `MAV_FRAME_BODY_NED`, velocities
//!   and yaw rate only: `vx = forward`, `vy = −lateral`, `vz = −vertical`,
//!   `yaw_rate = −yaw_rate` (NED is forward-right-down, yaw clockwise).
//!
//! **Unless the state is [`ShaperState::Armed`] the profile's safe values are sent,
//! whatever `u` holds** (neutral sticks / zero velocity = hover). Sending never blocks;
//! failures are counted.

use std::net::{SocketAddr, UdpSocket};

use bomi_core::robot::RobotProfile;

use super::{Sink, SinkStats};
use crate::error::{LiveError, Result};
use crate::mavlink::{Encoder, MAX_FRAME};
use crate::shaper::ShaperState;
use crate::source::host_port;
use crate::spec::Spec;

/// Most DoFs the MAVLink sink handles.
const MAX_DOFS: usize = 16;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mode {
    Manual,
    Velocity,
}

/// One MANUAL_CONTROL axis: which DoF, with which sign; `None` = invalid axis.
type Axis = Option<(usize, f64)>;

/// The MAVLink sink.
pub struct MavlinkSink {
    socket: UdpSocket,
    encoder: Encoder,
    mode: Mode,
    target_system: u8,
    target_component: u8,
    safe: Vec<f64>,
    scale: Vec<f64>,
    axes: [Axis; 4],
    velocity: [usize; 4],
    throttle_positive: bool,
    frame: [u8; MAX_FRAME],
    u: [f64; MAX_DOFS],
    last_heartbeat: Option<f64>,
    target: SocketAddr,
    stats: SinkStats,
}

fn dof(profile: &RobotProfile, names: &[&str]) -> Option<usize> {
    names
        .iter()
        .find_map(|n| profile.dofs.iter().position(|d| d.name == *n))
}

/// `v / scale · 1000`, rounded and clamped to ±1000.
fn axis_value(v: f64, scale: f64) -> i16 {
    (v / scale * 1000.0).round().clamp(-1000.0, 1000.0) as i16
}

impl MavlinkSink {
    /// From a parsed `mavlink://` spec for `profile`.
    pub fn from_spec(spec: &Spec, profile: &RobotProfile) -> Result<MavlinkSink> {
        spec.allow_only(&[
            "mode",
            "sysid",
            "compid",
            "target",
            "target_comp",
            "throttle",
        ])?;
        let rest = spec.target.strip_prefix("udpout:").ok_or_else(|| {
            spec.error("expected `mavlink://udpout:HOST:PORT` (only udpout is implemented)")
        })?;
        let hp = Spec {
            target: rest.to_string(),
            ..spec.clone()
        };
        if !rest.contains(':') {
            return Err(spec.error("expected `mavlink://udpout:HOST:PORT` (the port is required)"));
        }
        let target = host_port(&hp, "127.0.0.1", 14550)?;
        profile.validate()?;
        if profile.dim() > MAX_DOFS {
            return Err(spec.error(format!(
                "at most {MAX_DOFS} DoFs, robot has {}",
                profile.dim()
            )));
        }
        let mode = match spec.get("mode").unwrap_or("manual") {
            "manual" => Mode::Manual,
            "velocity" => Mode::Velocity,
            m => return Err(spec.error(format!("mode must be `manual` or `velocity`, got `{m}`"))),
        };
        let throttle_positive = match spec.get("throttle").unwrap_or("positive") {
            "positive" => true,
            "symmetric" => false,
            t => {
                return Err(spec.error(format!(
                    "throttle must be `positive` or `symmetric`, got `{t}`"
                )))
            }
        };
        let axes: [Axis; 4] = [
            dof(profile, &["pitch", "forward"]).map(|i| (i, 1.0)),
            dof(profile, &["roll"])
                .map(|i| (i, 1.0))
                .or_else(|| dof(profile, &["lateral"]).map(|i| (i, -1.0))),
            dof(profile, &["vertical", "speed"]).map(|i| (i, 1.0)),
            dof(profile, &["yaw_rate"]).map(|i| (i, -1.0)),
        ];
        let mut velocity = [0usize; 4];
        if mode == Mode::Velocity {
            for (k, n) in ["forward", "lateral", "vertical", "yaw_rate"]
                .iter()
                .enumerate()
            {
                velocity[k] = dof(profile, &[n]).ok_or_else(|| {
                    spec.error(format!(
                        "mode=velocity needs DoFs forward, lateral, vertical, yaw_rate; robot `{}` has no `{n}`",
                        profile.name
                    ))
                })?;
            }
        } else if axes.iter().all(|a| a.is_none()) {
            return Err(spec.error(format!(
                "robot `{}` has no DoF MANUAL_CONTROL can carry (pitch/forward, roll/lateral, vertical/speed, yaw_rate)",
                profile.name
            )));
        }
        let sysid: u8 = spec.get_or("sysid", 255)?;
        let compid: u8 = spec.get_or("compid", 190)?;
        let socket = UdpSocket::bind(if target.is_ipv4() {
            "0.0.0.0:0"
        } else {
            "[::]:0"
        })
        .map_err(|e| LiveError::io("binding the MAVLink sink", e))?;
        socket
            .connect(target)
            .map_err(|e| LiveError::io(format!("connecting to {target}"), e))?;
        socket
            .set_nonblocking(true)
            .map_err(|e| LiveError::io("making the MAVLink sink non-blocking", e))?;
        Ok(MavlinkSink {
            socket,
            encoder: Encoder::new(sysid, compid),
            mode,
            target_system: spec.get_or("target", 1)?,
            target_component: spec.get_or("target_comp", 1)?,
            safe: profile.dofs.iter().map(|d| d.safe_value()).collect(),
            scale: profile
                .dofs
                .iter()
                .map(|d| d.min.abs().max(d.max.abs()).max(f64::MIN_POSITIVE))
                .collect(),
            axes,
            velocity,
            throttle_positive,
            frame: [0; MAX_FRAME],
            u: [0.0; MAX_DOFS],
            last_heartbeat: None,
            target,
            stats: SinkStats::default(),
        })
    }

    fn transmit(&mut self, n: usize) {
        match self.socket.send(&self.frame[..n]) {
            Ok(_) => self.stats.sent += 1,
            Err(_) => self.stats.errors += 1,
        }
    }
}

impl Sink for MavlinkSink {
    fn send(&mut self, t: f64, u: &[f64], state: ShaperState) -> Result<()> {
        let d = self.safe.len();
        // The guard: nothing but safe values unless armed (and a well-formed command).
        let use_u = state.is_armed() && u.len() == d && u.iter().all(|v| v.is_finite());
        if use_u {
            self.u[..d].copy_from_slice(u);
        } else {
            self.u[..d].copy_from_slice(&self.safe);
        }
        if self
            .last_heartbeat
            .is_none_or(|h| (t - h).is_nan() || t - h >= 1.0)
        {
            self.last_heartbeat = Some(t);
            let n = self.encoder.heartbeat(&mut self.frame);
            self.transmit(n);
        }
        let n = match self.mode {
            Mode::Manual => {
                let mut ax = [i16::MAX; 4];
                for (k, a) in self.axes.iter().enumerate() {
                    if let Some((j, sign)) = *a {
                        let v = axis_value(sign * self.u[j], self.scale[j]);
                        ax[k] = if k == 2 && self.throttle_positive {
                            500 + v / 2
                        } else {
                            v
                        };
                    }
                }
                self.encoder.manual_control(
                    self.target_system,
                    ax[0],
                    ax[1],
                    ax[2],
                    ax[3],
                    &mut self.frame,
                )
            }
            Mode::Velocity => {
                let [f, l, v, y] = self.velocity;
                let ms = (t.max(0.0) * 1000.0).min(u32::MAX as f64) as u32;
                self.encoder.velocity_setpoint(
                    ms,
                    self.target_system,
                    self.target_component,
                    [self.u[f] as f32, -self.u[l] as f32, -self.u[v] as f32],
                    -self.u[y] as f32,
                    &mut self.frame,
                )
            }
        };
        self.transmit(n);
        Ok(())
    }

    fn is_real_robot(&self) -> bool {
        true
    }

    fn stats(&self) -> SinkStats {
        self.stats
    }

    fn describe(&self) -> String {
        format!(
            "MAVLink v2 to {} ({})",
            self.target,
            match self.mode {
                Mode::Manual => "MANUAL_CONTROL",
                Mode::Velocity => "SET_POSITION_TARGET_LOCAL_NED velocities",
            }
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spec_errors() {
        let q = RobotProfile::builtin("quadrotor").unwrap();
        let fw = RobotProfile::builtin("fixed-wing-2").unwrap();
        for (spec, p, needle) in [
            ("mavlink://127.0.0.1:14550", &q, "udpout"),
            ("mavlink://udpout:127.0.0.1", &q, "port"),
            ("mavlink://udpout:127.0.0.1:14550?mode=fly", &q, "mode"),
            (
                "mavlink://udpout:127.0.0.1:14550?mode=velocity",
                &fw,
                "forward",
            ),
            ("mavlink://udpout:127.0.0.1:14550?sysid=300", &q, "sysid"),
        ] {
            let e = super::super::open(spec, p).err().expect(spec).to_string();
            assert!(e.contains(needle), "{spec}: {e}");
        }
        assert!(super::super::open("mavlink://udpout:127.0.0.1:14550", &fw)
            .unwrap()
            .is_real_robot());
    }
}
