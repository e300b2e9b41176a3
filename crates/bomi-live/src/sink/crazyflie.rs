//! `crazyflie://URI[?hover=38000&thrust_range=12000]` — a Bitcraze Crazyflie over a
//! Crazyradio (`crazyflie://radio://0/80/2M/E7E7E7E7E7`) or USB (`crazyflie://usb://0`),
//! through Bitcraze's `crazyflie-lib` (cargo feature `crazyflie`). A **real robot**.
//!
//! # Setpoints
//!
//! Each command becomes a legacy attitude setpoint (`setpoint_rpyt`: roll and pitch in
//! degrees, yaw rate in degrees per second, thrust 0…65535) from the DoFs named
//! `roll`, `pitch` (rad), `yaw_rate` (rad/s) and `vertical` (m/s) or `thrust` (in the
//! DoF's own range):
//!
//! * roll and pitch in degrees, same signs (bomi's positive roll banks right, positive
//!   pitch tilts the nose down, i.e. forward — the convention of crazyflie-lib and of
//!   crazyflie-lib-python's `send_setpoint`);
//! * yaw rate negated, in degrees per second (bomi's is positive counter-clockwise seen
//!   from above; the Crazyflie's legacy yaw rate is positive clockwise, yaw right);
//! * thrust `hover + v / v_max · thrust_range`, `v_max` the largest magnitude of the
//!   vertical DoF's range, clamped to 0…60000 (the firmware's documented maximum).
//!
//! A profile without `roll`, `pitch` and `yaw_rate` and a vertical DoF is refused:
//! velocity profiles (bomi's `quadrotor`) need a position estimate the legacy setpoint
//! does not use; write a profile with those four DoFs (`bomi robots quadrotor` shows
//! the format).
//!
//! # Arming
//!
//! Until the shaper first reports *Armed*, thrust 0 is sent, which is also what unlocks
//! the firmware's thrust lock. On the first armed command the sink sends the
//! supervisor's arming request. Any later non-armed state (failsafe, disarmed) sends the
//! profile's safe values as a setpoint — level, no yaw rate, hover thrust — and when the
//! sink is dropped (the session's end) it sends the stop setpoint and the disarming
//! request.
//!
//! The radio link runs on its own thread (a single-threaded tokio runtime); `send`
//! hands the setpoint over a bounded queue and never blocks: a full queue drops the
//! setpoint and counts it as an error.

use bomi_core::robot::RobotProfile;

use super::SinkStats;
use crate::error::Result;
use crate::shaper::ShaperState;
use crate::spec::Spec;

/// The firmware's largest documented thrust.
pub const MAX_THRUST: u16 = 60_000;

/// A parsed Crazyflie link URI.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CrazyflieUri {
    /// `radio://DONGLE/CHANNEL/RATE[/ADDRESS]`.
    Radio {
        /// Which Crazyradio (0 = the first).
        dongle: u32,
        /// Radio channel, 0…125.
        channel: u8,
        /// Data rate, kbit/s: 250, 1000 or 2000.
        rate_kbps: u32,
        /// The 40-bit address (default `E7E7E7E7E7`).
        address: u64,
    },
    /// `usb://INDEX`.
    Usb {
        /// Which Crazyflie on USB (0 = the first).
        index: u32,
    },
}

impl CrazyflieUri {
    /// Parses `radio://0/80/2M/E7E7E7E7E7` (rates `250K`, `1M`, `2M`; the address is
    /// optional, ten hex digits) or `usb://0`. Errors say what is expected.
    pub fn parse(uri: &str) -> std::result::Result<CrazyflieUri, String> {
        let expected = "expected `radio://DONGLE/CHANNEL/RATE[/ADDRESS]` (e.g. \
                        `radio://0/80/2M/E7E7E7E7E7`) or `usb://INDEX`";
        if let Some(rest) = uri.strip_prefix("usb://") {
            let index = rest
                .trim_end_matches('/')
                .parse()
                .map_err(|_| format!("USB index `{rest}` is not a number; {expected}"))?;
            return Ok(CrazyflieUri::Usb { index });
        }
        let rest = uri
            .strip_prefix("radio://")
            .ok_or_else(|| format!("`{uri}`: {expected}"))?;
        let parts: Vec<&str> = rest.trim_end_matches('/').split('/').collect();
        if !(parts.len() == 3 || parts.len() == 4) {
            return Err(format!("`{uri}`: {expected}"));
        }
        let dongle = parts[0]
            .parse()
            .map_err(|_| format!("radio index `{}` is not a number", parts[0]))?;
        let channel: u8 = parts[1]
            .parse()
            .ok()
            .filter(|c| *c <= 125)
            .ok_or_else(|| format!("channel `{}` must be 0…125", parts[1]))?;
        let rate_kbps = match parts[2].to_ascii_uppercase().as_str() {
            "250K" => 250,
            "1M" => 1000,
            "2M" => 2000,
            r => return Err(format!("data rate `{r}` must be 250K, 1M or 2M")),
        };
        let address = match parts.get(3) {
            None => 0x00E7_E7E7_E7E7,
            Some(a) if a.len() == 10 => u64::from_str_radix(a, 16)
                .map_err(|_| format!("address `{a}` is not ten hex digits"))?,
            Some(a) => return Err(format!("address `{a}` is not ten hex digits")),
        };
        Ok(CrazyflieUri::Radio {
            dongle,
            channel,
            rate_kbps,
            address,
        })
    }

    /// The URI as crazyflie-lib writes it.
    pub fn to_link_uri(self) -> String {
        match self {
            CrazyflieUri::Usb { index } => format!("usb://{index}"),
            CrazyflieUri::Radio {
                dongle,
                channel,
                rate_kbps,
                address,
            } => {
                let rate = match rate_kbps {
                    250 => "250K",
                    1000 => "1M",
                    _ => "2M",
                };
                format!("radio://{dongle}/{channel}/{rate}/{address:010X}")
            }
        }
    }
}

/// A legacy attitude setpoint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Setpoint {
    /// Roll, degrees (positive: bank right).
    pub roll_deg: f32,
    /// Pitch, degrees (positive: nose down, forward).
    pub pitch_deg: f32,
    /// Yaw rate, degrees per second (positive: clockwise, yaw right).
    pub yawrate_deg: f32,
    /// Thrust, 0…[`MAX_THRUST`].
    pub thrust: u16,
}

/// How a command vector becomes a [`Setpoint`] for one robot profile.
#[derive(Debug, Clone, PartialEq)]
pub struct Conversion {
    roll: usize,
    pitch: usize,
    yaw_rate: usize,
    vertical: usize,
    vertical_scale: f64,
    hover: f64,
    thrust_range: f64,
    safe: Vec<f64>,
}

impl Conversion {
    /// For `profile` (which must have `roll`, `pitch`, `yaw_rate` and `vertical` or
    /// `thrust`), with the hover thrust and the thrust range of the vertical DoF.
    pub fn for_profile(
        profile: &RobotProfile,
        hover: u16,
        thrust_range: u16,
    ) -> std::result::Result<Conversion, String> {
        let find = |names: &[&str]| {
            names
                .iter()
                .find_map(|n| profile.dofs.iter().position(|d| d.name == *n))
        };
        let need = |names: &[&str]| {
            find(names).ok_or_else(|| {
                format!(
                    "robot `{}` has no `{}` DoF: the Crazyflie sink needs roll, pitch, yaw_rate \
                     and vertical (or thrust); its DoFs are {}",
                    profile.name,
                    names.join("` or `"),
                    profile.dof_names().join(", ")
                )
            })
        };
        let vertical = need(&["vertical", "thrust"])?;
        let d = &profile.dofs[vertical];
        Ok(Conversion {
            roll: need(&["roll"])?,
            pitch: need(&["pitch"])?,
            yaw_rate: need(&["yaw_rate"])?,
            vertical,
            vertical_scale: d.min.abs().max(d.max.abs()).max(f64::MIN_POSITIVE),
            hover: f64::from(hover),
            thrust_range: f64::from(thrust_range),
            safe: profile.dofs.iter().map(|x| x.safe_value()).collect(),
        })
    }

    /// The setpoint for command `u` (profile order) in `state`: the safe values unless
    /// armed (or `u` is not a finite vector of the right length).
    pub fn setpoint(&self, u: &[f64], state: ShaperState) -> Setpoint {
        let ok = state.is_armed() && u.len() == self.safe.len() && u.iter().all(|v| v.is_finite());
        let u = if ok { u } else { &self.safe };
        let thrust = self.hover + u[self.vertical] / self.vertical_scale * self.thrust_range;
        Setpoint {
            roll_deg: u[self.roll].to_degrees() as f32,
            pitch_deg: u[self.pitch].to_degrees() as f32,
            yawrate_deg: -u[self.yaw_rate].to_degrees() as f32,
            thrust: thrust.round().clamp(0.0, f64::from(MAX_THRUST)) as u16,
        }
    }
}

/// What the sink asks of the link thread.
#[derive(Debug, Clone, Copy)]
#[cfg_attr(not(feature = "crazyflie"), allow(dead_code))]
enum Order {
    Setpoint(Setpoint),
    Arm,
}

/// The Crazyflie sink.
pub struct CrazyflieSink {
    conversion: Conversion,
    uri: CrazyflieUri,
    armed_once: bool,
    #[cfg(feature = "crazyflie")]
    link: link::Link,
    stats: SinkStats,
}

impl CrazyflieSink {
    /// From a parsed `crazyflie://` spec for `profile`: checks the URI and the profile,
    /// then connects (errors say when there is no radio or no Crazyflie).
    pub fn from_spec(spec: &Spec, profile: &RobotProfile) -> Result<CrazyflieSink> {
        spec.allow_only(&["hover", "thrust_range"])?;
        let uri = CrazyflieUri::parse(&spec.target).map_err(|e| spec.error(e))?;
        let hover: u16 = spec.get_or("hover", 38_000)?;
        let range: u16 = spec.get_or("thrust_range", 12_000)?;
        if hover > MAX_THRUST {
            return Err(spec.error(format!("hover thrust must be at most {MAX_THRUST}")));
        }
        let conversion =
            Conversion::for_profile(profile, hover, range).map_err(|e| spec.error(e))?;
        #[cfg(feature = "crazyflie")]
        {
            let link = link::Link::connect(&uri.to_link_uri()).map_err(|e| spec.error(e))?;
            Ok(CrazyflieSink {
                conversion,
                uri,
                armed_once: false,
                link,
                stats: SinkStats::default(),
            })
        }
        #[cfg(not(feature = "crazyflie"))]
        {
            let _ = (conversion, uri);
            Err(spec.error("bomi was built without the Crazyflie link (cargo feature `crazyflie`)"))
        }
    }

    fn order(&mut self, o: Order) {
        #[cfg(feature = "crazyflie")]
        let ok = self.link.order(o);
        #[cfg(not(feature = "crazyflie"))]
        let ok = {
            let _ = o;
            false
        };
        if ok {
            self.stats.sent += 1;
        } else {
            self.stats.errors += 1;
        }
    }
}

impl super::Sink for CrazyflieSink {
    fn send(&mut self, _t: f64, u: &[f64], state: ShaperState) -> Result<()> {
        if state.is_armed() && !self.armed_once {
            self.armed_once = true;
            self.order(Order::Arm);
        }
        let mut sp = self.conversion.setpoint(u, state);
        if !self.armed_once {
            sp.thrust = 0;
        }
        self.order(Order::Setpoint(sp));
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
            "Crazyflie at {} (attitude setpoints)",
            self.uri.to_link_uri()
        )
    }
}

/// The radio link on its own thread.
#[cfg(feature = "crazyflie")]
mod link {
    use std::sync::mpsc::{sync_channel, Receiver, SyncSender};
    use std::thread::JoinHandle;
    use std::time::Duration;

    use crazyflie_lib::crazyflie_link::LinkContext;
    use crazyflie_lib::{Crazyflie, NoTocCache};

    use super::Order;

    /// How long connecting may take.
    const CONNECT_TIMEOUT: Duration = Duration::from_secs(10);

    /// The handle of the link thread.
    pub struct Link {
        tx: Option<SyncSender<Order>>,
        thread: Option<JoinHandle<()>>,
    }

    impl Link {
        /// Starts the thread and connects to `uri`; the error says why not.
        pub fn connect(uri: &str) -> Result<Link, String> {
            let (tx, rx) = sync_channel::<Order>(8);
            let (ready_tx, ready_rx) = sync_channel::<Result<(), String>>(1);
            let uri = uri.to_string();
            let thread = std::thread::Builder::new()
                .name("bomi-crazyflie".into())
                .spawn(move || run(&uri, rx, ready_tx))
                .map_err(|e| format!("starting the Crazyflie link thread: {e}"))?;
            match ready_rx.recv_timeout(CONNECT_TIMEOUT) {
                Ok(Ok(())) => Ok(Link {
                    tx: Some(tx),
                    thread: Some(thread),
                }),
                Ok(Err(e)) => Err(e),
                Err(_) => Err(format!(
                    "no answer from the Crazyflie within {} s (is it on, and the channel and address right?)",
                    CONNECT_TIMEOUT.as_secs()
                )),
            }
        }

        /// Queues an order; false when the queue is full or the link is gone.
        pub fn order(&self, o: Order) -> bool {
            self.tx.as_ref().is_some_and(|tx| tx.try_send(o).is_ok())
        }
    }

    impl Drop for Link {
        fn drop(&mut self) {
            self.tx = None; // the thread stops the motors and disarms, then ends
            if let Some(t) = self.thread.take() {
                let _ = t.join();
            }
        }
    }

    fn run(uri: &str, rx: Receiver<Order>, ready: SyncSender<Result<(), String>>) {
        let rt = match tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
        {
            Ok(rt) => rt,
            Err(e) => {
                let _ = ready.send(Err(format!("starting the Crazyflie runtime: {e}")));
                return;
            }
        };
        rt.block_on(async move {
            let context = LinkContext::new();
            let cf = match Crazyflie::connect_from_uri(&context, uri, NoTocCache).await {
                Ok(cf) => cf,
                Err(e) => {
                    let _ = ready.send(Err(format!(
                        "cannot connect to the Crazyflie at {uri}: {e:?} (is a Crazyradio \
                         plugged in, with permission to use it, and the Crazyflie on?)"
                    )));
                    return;
                }
            };
            let _ = ready.send(Ok(()));
            while let Ok(o) = rx.recv() {
                let r = match o {
                    Order::Arm => cf.supervisor.send_arming_request(true).await,
                    Order::Setpoint(s) => {
                        cf.commander
                            .setpoint_rpyt(s.roll_deg, s.pitch_deg, s.yawrate_deg, s.thrust)
                            .await
                    }
                };
                if r.is_err() {
                    break;
                }
            }
            let _ = cf.commander.setpoint_stop().await;
            let _ = cf.supervisor.send_arming_request(false).await;
            cf.disconnect().await;
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bomi_core::robot::Dof;

    fn attitude_profile() -> RobotProfile {
        let deg = std::f64::consts::PI / 180.0;
        let dof = |name: &str, unit: &str, max: f64| Dof {
            name: name.into(),
            unit: unit.into(),
            min: -max,
            max,
            amplitude: max / 2.0,
            safe: None,
        };
        RobotProfile {
            name: "crazyflie-attitude".into(),
            description: String::new(),
            dofs: vec![
                dof("roll", "rad", 20.0 * deg),
                dof("pitch", "rad", 20.0 * deg),
                dof("yaw_rate", "rad/s", 90.0 * deg),
                dof("vertical", "m/s", 1.0),
            ],
        }
    }

    #[test]
    fn uris_parse_and_print_back() {
        let u = CrazyflieUri::parse("radio://0/80/2M/E7E7E7E7E7").unwrap();
        assert_eq!(
            u,
            CrazyflieUri::Radio {
                dongle: 0,
                channel: 80,
                rate_kbps: 2000,
                address: 0xE7E7E7E7E7
            }
        );
        assert_eq!(u.to_link_uri(), "radio://0/80/2M/E7E7E7E7E7");
        let u = CrazyflieUri::parse("radio://1/10/250K").unwrap();
        assert_eq!(u.to_link_uri(), "radio://1/10/250K/E7E7E7E7E7");
        assert_eq!(
            CrazyflieUri::parse("usb://0").unwrap(),
            CrazyflieUri::Usb { index: 0 }
        );
        for (bad, needle) in [
            ("radio://0/126/2M", "channel"),
            ("radio://0/80/3M", "data rate"),
            ("radio://0/80/2M/XYZ", "hex"),
            ("radio://0/80", "expected"),
            ("tcp://1.2.3.4", "expected"),
            ("usb://one", "USB index"),
        ] {
            let e = CrazyflieUri::parse(bad).unwrap_err();
            assert!(e.contains(needle), "{bad}: {e}");
        }
    }

    #[test]
    fn commands_become_attitude_setpoints() {
        let p = attitude_profile();
        let c = Conversion::for_profile(&p, 38_000, 12_000).unwrap();
        let deg = std::f64::consts::PI / 180.0;
        let u = [10.0 * deg, -5.0 * deg, 30.0 * deg, 0.5];
        let s = c.setpoint(&u, ShaperState::Armed);
        assert!((s.roll_deg - 10.0).abs() < 1e-4 && (s.pitch_deg + 5.0).abs() < 1e-4);
        assert!(
            (s.yawrate_deg + 30.0).abs() < 1e-4,
            "yaw left is a negative rate"
        );
        assert_eq!(s.thrust, 44_000);
        // Not armed: level, no yaw rate, hover thrust.
        let safe = c.setpoint(&u, ShaperState::Disarmed);
        assert_eq!(
            (safe.roll_deg, safe.pitch_deg, safe.yawrate_deg, safe.thrust),
            (0.0, 0.0, 0.0, 38_000)
        );
        assert_eq!(
            c.setpoint(&[f64::NAN; 4], ShaperState::Armed).thrust,
            38_000
        );
        // Full climb is clamped to the firmware's maximum.
        let c = Conversion::for_profile(&p, 55_000, 12_000).unwrap();
        assert_eq!(
            c.setpoint(&[0.0, 0.0, 0.0, 1.0], ShaperState::Armed).thrust,
            MAX_THRUST
        );
        let q = RobotProfile::builtin("quadrotor").unwrap();
        let e = Conversion::for_profile(&q, 38_000, 12_000).unwrap_err();
        assert!(e.contains("no `roll` DoF"), "{e}");
    }

    #[test]
    fn opening_says_what_is_missing() {
        let p = attitude_profile();
        let e = super::super::open("crazyflie://tcp://x", &p)
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("expected `radio://"), "{e}");
        let e = super::super::open("crazyflie://radio://0/80/2M?hover=70000", &p)
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("hover"), "{e}");
        // With the feature there is no radio here; without it, no link at all: either
        // way a clear error, never a panic.
        let e = super::super::open("crazyflie://radio://0/80/2M/E7E7E7E7E7", &p)
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("Crazyflie") || e.contains("Crazyradio"), "{e}");
    }
}
