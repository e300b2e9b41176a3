//! `ros2://TOPIC[?type=twist|twist_stamped&frame_id=ID&linear=D,D,D&angular=D,D,D&domain=N]`
//! — `geometry_msgs/Twist` (default) or `TwistStamped` on a ROS 2 topic (default
//! `cmd_vel`), e.g. for MoveIt Servo, Nav2 or a Crazyswarm2 stack (feature `ros2`, see
//! [`crate::ros2`]). A **real robot** sink.
//!
//! The robot's DoFs fill the twist by name, in REP 103's body frame (x forward, y left,
//! z up, angles counter-clockwise), which is bomi's: `linear.x` ← `forward` or `x`,
//! `linear.y` ← `lateral` or `y`, `linear.z` ← `vertical` or `z`, `angular.x` ←
//! `roll_rate`, `angular.y` ← `pitch_rate`, `angular.z` ← `yaw_rate`. `linear=` and
//! `angular=` name the three DoFs explicitly (`-` for none), e.g. for a profile whose
//! names differ. A field with no DoF is 0; a profile none of whose DoFs fits is refused.
//!
//! **Unless the state is [`ShaperState::Armed`] the profile's safe values are sent**
//! (for the built-in profiles: zero twist). `TwistStamped` carries the session time as
//! its stamp and `frame_id` (default `base_link`). Failed writes are counted.

use bomi_core::robot::RobotProfile;
use ros2_client::Publisher;

use super::{Sink, SinkStats};
use crate::error::Result;
use crate::ros2::{self as r2, Header, Time, Twist, TwistStamped, Vector3};
use crate::shaper::ShaperState;
use crate::spec::Spec;

/// The default DoF names per twist field (first match wins).
const DEFAULTS: [&[&str]; 6] = [
    &["forward", "x"],
    &["lateral", "y"],
    &["vertical", "z"],
    &["roll_rate"],
    &["pitch_rate"],
    &["yaw_rate"],
];

enum Writer {
    Twist(Publisher<Twist>),
    Stamped(Publisher<TwistStamped>, String),
}

/// The ROS 2 twist sink.
pub struct Ros2Sink {
    // Kept alive: the publisher's DDS entities belong to it.
    _node: ros2_client::Node,
    writer: Writer,
    fields: [Option<usize>; 6],
    safe: Vec<f64>,
    stats: SinkStats,
    description: String,
}

/// Which DoF fills each of the six fields.
fn fields(spec: &Spec, profile: &RobotProfile) -> Result<[Option<usize>; 6]> {
    let names = profile.dof_names();
    let index = |n: &str| names.iter().position(|d| d == n);
    let mut f = [None; 6];
    for (k, defaults) in DEFAULTS.iter().enumerate() {
        f[k] = defaults.iter().find_map(|n| index(n));
    }
    for (key, offset) in [("linear", 0), ("angular", 3)] {
        let Some(list) = spec.get(key) else { continue };
        let parts: Vec<&str> = list.split(',').map(str::trim).collect();
        if parts.len() != 3 {
            return Err(spec.error(format!("{key} needs three DoF names (or -), got `{list}`")));
        }
        for (i, p) in parts.iter().enumerate() {
            f[offset + i] = match *p {
                "-" => None,
                n => Some(index(n).ok_or_else(|| {
                    spec.error(format!(
                        "{key}: `{n}` is not a DoF of {} ({})",
                        profile.name,
                        names.join(", ")
                    ))
                })?),
            };
        }
    }
    if f.iter().all(Option::is_none) {
        return Err(spec.error(format!(
            "no DoF of {} ({}) fills a twist; give linear=… and angular=…",
            profile.name,
            names.join(", ")
        )));
    }
    Ok(f)
}

impl Ros2Sink {
    /// From a parsed `ros2://` spec for `profile`.
    pub fn from_spec(spec: &Spec, profile: &RobotProfile) -> Result<Ros2Sink> {
        spec.allow_only(&["type", "frame_id", "linear", "angular", "domain"])?;
        let fields = fields(spec, profile)?;
        let raw = match spec.target.trim_matches('/') {
            "" => "cmd_vel",
            _ => spec.target.as_str(),
        };
        let name = r2::topic_name(spec, raw)?;
        let stamped = match spec.get("type").unwrap_or("twist") {
            "twist" => false,
            "twist_stamped" => true,
            t => {
                return Err(spec.error(format!(
                    "type must be `twist` or `twist_stamped`, got `{t}`"
                )))
            }
        };
        let mut node = r2::node(spec, "teleop")?;
        let type_name = if stamped { "TwistStamped" } else { "Twist" };
        let topic = node
            .create_topic(&name, r2::geometry_type(type_name), &r2::qos())
            .map_err(|e| spec.error(format!("creating topic {raw}: {e:?}")))?;
        let err = |e| spec.error(format!("creating the publisher on {raw}: {e:?}"));
        let writer = if stamped {
            let frame = spec.get("frame_id").unwrap_or("base_link").to_string();
            Writer::Stamped(node.create_publisher(&topic, None).map_err(err)?, frame)
        } else {
            if spec.get("frame_id").is_some() {
                return Err(spec.error("`frame_id` only applies to type=twist_stamped"));
            }
            Writer::Twist(node.create_publisher(&topic, None).map_err(err)?)
        };
        let names = profile.dof_names();
        let labels = [
            "linear.x",
            "linear.y",
            "linear.z",
            "angular.x",
            "angular.y",
            "angular.z",
        ];
        let filled: Vec<String> = labels
            .iter()
            .zip(&fields)
            .filter_map(|(l, f)| f.map(|i| format!("{l} ← {}", names[i])))
            .collect();
        Ok(Ros2Sink {
            _node: node,
            writer,
            fields,
            safe: profile.dofs.iter().map(|d| d.safe_value()).collect(),
            stats: SinkStats::default(),
            description: format!(
                "ROS 2 geometry_msgs/{type_name} on {raw}; {}",
                filled.join(", ")
            ),
        })
    }

    fn twist(&self, u: &[f64]) -> Twist {
        let v = |k: usize| {
            self.fields[k]
                .and_then(|i| u.get(i).copied())
                .unwrap_or(0.0)
        };
        Twist {
            linear: Vector3 {
                x: v(0),
                y: v(1),
                z: v(2),
            },
            angular: Vector3 {
                x: v(3),
                y: v(4),
                z: v(5),
            },
        }
    }
}

impl Sink for Ros2Sink {
    fn send(&mut self, t: f64, u: &[f64], state: ShaperState) -> Result<()> {
        let twist = if state == ShaperState::Armed {
            self.twist(u)
        } else {
            self.twist(&self.safe)
        };
        let ok = match &self.writer {
            Writer::Twist(p) => p.publish(twist).is_ok(),
            Writer::Stamped(p, frame) => p
                .publish(TwistStamped {
                    header: Header {
                        stamp: Time::from_secs(t),
                        frame_id: frame.clone(),
                    },
                    twist,
                })
                .is_ok(),
        };
        if ok {
            self.stats.sent += 1;
        } else {
            self.stats.errors += 1;
        }
        Ok(())
    }

    fn is_real_robot(&self) -> bool {
        true
    }

    fn stats(&self) -> SinkStats {
        self.stats
    }

    fn describe(&self) -> String {
        self.description.clone()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dofs_fill_the_twist_by_name() {
        let q = RobotProfile::builtin("quadrotor").unwrap();
        let s = Spec::parse("ros2://cmd_vel").unwrap();
        assert_eq!(
            fields(&s, &q).unwrap(),
            [Some(0), Some(1), Some(2), None, None, Some(3)]
        );
        let m = RobotProfile::builtin("manipulator").unwrap();
        assert_eq!(
            fields(&s, &m).unwrap().map(|f| f.unwrap()),
            [0, 1, 2, 3, 4, 5]
        );
        let fw = RobotProfile::builtin("fixed-wing-2").unwrap();
        let e = fields(&s, &fw).unwrap_err().to_string();
        assert!(e.contains("no DoF"), "{e}");
        let explicit = Spec::parse("ros2://cmd_vel?linear=-,-,-&angular=roll,pitch,-").unwrap();
        assert_eq!(
            fields(&explicit, &fw).unwrap(),
            [None, None, None, Some(0), Some(1), None]
        );
        let bad = Spec::parse("ros2://cmd_vel?linear=forward,up,-").unwrap();
        assert!(fields(&bad, &q).unwrap_err().to_string().contains("`up`"));
    }
}
