//! What the ROS 2 source and sink share (feature `ros2`): the `geometry_msgs` and
//! `std_msgs` messages bomi speaks, in their CDR field order, and opening a node.
//!
//! ROS 2 is reached through `ros2-client` over RustDDS, pure Rust: no ROS install, no
//! sourced environment. A topic `/cmd_vel` is the DDS topic `rt/cmd_vel` with type
//! `geometry_msgs::msg::dds_::Twist_`, so any DDS implementation (Cyclone, Fast DDS)
//! and any ROS 2 node on the same domain interoperates. The domain is `domain=N`, else
//! `ROS_DOMAIN_ID`, else 0.
//!
//! Serialising a message (and, in the source, deserialising `frame_id`) allocates inside
//! the DDS stack: the ROS 2 sink and source are the exception to the allocation-free
//! frame path, bounded to one small buffer per message.

use ros2_client::{
    Context, ContextOptions, MessageTypeName, Name, Node, NodeName, NodeOptions, QosProfile,
};
use serde::{Deserialize, Serialize};

use crate::error::Result;
use crate::spec::Spec;

/// `geometry_msgs/Vector3` (also the layout of `geometry_msgs/Point`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Vector3 {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}

/// `geometry_msgs/Quaternion`, `x y z w`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Quaternion {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
    /// w.
    pub w: f64,
}

/// `geometry_msgs/Twist`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Twist {
    /// Linear velocity, m/s.
    pub linear: Vector3,
    /// Angular velocity, rad/s.
    pub angular: Vector3,
}

/// `builtin_interfaces/Time`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Time {
    /// Seconds.
    pub sec: i32,
    /// Nanoseconds, `< 1e9`.
    pub nanosec: u32,
}

impl Time {
    /// From seconds (negative or non-finite: zero).
    pub fn from_secs(t: f64) -> Time {
        if !(t.is_finite() && t >= 0.0) {
            return Time::default();
        }
        let sec = t.floor();
        Time {
            sec: sec.min(f64::from(i32::MAX)) as i32,
            nanosec: (((t - sec) * 1e9) as u32).min(999_999_999),
        }
    }

    /// In seconds.
    pub fn secs(&self) -> f64 {
        f64::from(self.sec) + f64::from(self.nanosec) * 1e-9
    }
}

/// `std_msgs/Header`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// When.
    pub stamp: Time,
    /// In which frame.
    pub frame_id: String,
}

/// `geometry_msgs/TwistStamped`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TwistStamped {
    /// Stamp and frame.
    pub header: Header,
    /// The twist.
    pub twist: Twist,
}

/// `geometry_msgs/Pose`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// Position (`geometry_msgs/Point`), m.
    pub position: Vector3,
    /// Orientation.
    pub orientation: Quaternion,
}

/// `geometry_msgs/PoseStamped`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PoseStamped {
    /// Stamp and frame.
    pub header: Header,
    /// The pose.
    pub pose: Pose,
}

impl ros2_client::Message for Twist {}
impl ros2_client::Message for TwistStamped {}
impl ros2_client::Message for PoseStamped {}

/// The `geometry_msgs` type name of `type_name`.
pub fn geometry_type(type_name: &str) -> MessageTypeName {
    MessageTypeName::new("geometry_msgs", type_name)
}

/// The QoS bomi uses: reliable (so that ROS 2's default subscribers match), volatile,
/// keep the last 10.
pub fn qos() -> QosProfile {
    use ros2_client::qos::{Durability, History, WhenFull};
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 10 })
}

/// The domain of `domain=N`, else `ROS_DOMAIN_ID`, else 0.
pub fn domain(spec: &Spec) -> Result<u16> {
    let env = std::env::var("ROS_DOMAIN_ID")
        .ok()
        .and_then(|v| v.trim().parse().ok())
        .unwrap_or(0);
    let d: u16 = spec.get_or("domain", env)?;
    if d > 232 {
        return Err(spec.error(format!("domain must be 0–232, got {d}")));
    }
    Ok(d)
}

/// A topic name from a spec's target (`cmd_vel`, `/robot/cmd_vel`); relative names are
/// taken in the root namespace.
pub fn topic_name(spec: &Spec, raw: &str) -> Result<Name> {
    let full = if raw.starts_with('/') {
        raw.to_string()
    } else {
        format!("/{raw}")
    };
    Name::parse(&full).map_err(|e| spec.error(format!("topic `{raw}`: {e:?}")))
}

/// A node `/bomi/NAME` on the spec's domain.
pub fn node(spec: &Spec, name: &str) -> Result<Node> {
    let context = Context::with_options(ContextOptions::new().domain_id(domain(spec)?))
        .map_err(|e| spec.error(format!("starting DDS: {e:?}")))?;
    let node_name =
        NodeName::new("/bomi", name).map_err(|e| spec.error(format!("node name: {e:?}")))?;
    context
        .new_node(node_name, NodeOptions::new())
        .map_err(|e| spec.error(format!("creating the ROS 2 node: {e:?}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn times_and_names() {
        let t = Time::from_secs(12.25);
        assert_eq!((t.sec, t.nanosec), (12, 250_000_000));
        assert!((t.secs() - 12.25).abs() < 1e-9);
        assert_eq!(Time::from_secs(f64::NAN), Time::default());
        let s = Spec::parse("ros2://cmd_vel?domain=300").unwrap();
        assert!(domain(&s).is_err());
        assert!(topic_name(&s, "cmd_vel").is_ok());
        assert!(topic_name(&s, "/robot/cmd_vel").is_ok());
        assert!(topic_name(&s, "bad name!").is_err());
    }
}
