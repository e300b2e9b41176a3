//! `ros2://TOPIC[,TOPIC…][?map=FILE&up=z&pose_timeout_ms=100&domain=N]` —
//! `geometry_msgs/PoseStamped`, one topic per body (feature `ros2`, see [`crate::ros2`]),
//! e.g. what `vrpn_client_ros` or `mocap4ros2` publish (`/vrpn_client_node/Chest/pose`).
//!
//! Each topic's body name is its last path component, or the one before it when that is
//! `pose` (`/mocap/LHand/pose` → `LHand`). A body name that is a bomi segment
//! (`torso`, `left_hand`, …) is that segment; the others go through the segment map
//! ([`super::rigid`]: `map=FILE`, else the map suggested for the names). ROS is z-up
//! (REP 103), so `up=z` is the default.
//!
//! Poses persist until `pose_timeout_ms` (default 100 ms) passes without a new one; a
//! frame is emitted whenever messages arrived, with each segment's latest fresh pose — a
//! body whose publisher went quiet is missing, never zero-filled. A pose with a
//! non-finite value or a zero quaternion is a bad message and leaves its segment
//! missing. The frame's source time is the latest message's header stamp, s.

use std::time::{Duration, Instant};

use bomi_core::body::{BodyFrame, Segment};
use bomi_core::geometry::Pose;
use bomi_io::mocap::SignedAxis;
use ros2_client::dds::rustdds::mio1::{Events, Interest, Poll, Token};
use ros2_client::{Node, Subscription};

use super::rigid::{RigidOptions, PARAMS as RIGID_PARAMS};
use super::{Source, SourceFrame, SourceStats};
use crate::error::{LiveError, Result};
use crate::ros2::{self as r2, PoseStamped};
use crate::spec::Spec;

/// The body name of a topic: its last component, or the one before a final `pose`.
pub fn body_name(topic: &str) -> &str {
    let mut parts = topic.split('/').filter(|p| !p.is_empty()).rev();
    let last = parts.next().unwrap_or("");
    if last.eq_ignore_ascii_case("pose") {
        parts.next().unwrap_or(last)
    } else {
        last
    }
}

struct Body {
    sub: Subscription<PoseStamped>,
    segment: Segment,
    topic: String,
    pose: Option<(Pose, Instant)>,
}

/// The ROS 2 pose source.
pub struct Ros2Source {
    _node: Node,
    bodies: Vec<Body>,
    poll: Poll,
    events: Events,
    options: RigidOptions,
    pose_timeout: Duration,
    source_time: Option<f64>,
    start: Instant,
    stats: SourceStats,
}

impl Ros2Source {
    /// Subscribes as a `ros2://` spec says (see the module docs).
    pub fn from_spec(spec: &Spec) -> Result<Ros2Source> {
        let mut allowed = vec!["pose_timeout_ms", "domain"];
        allowed.extend(RIGID_PARAMS);
        spec.allow_only(&allowed)?;
        let options = RigidOptions::from_spec(spec, SignedAxis::PosZ)?;
        let timeout_ms: f64 = spec.get_or("pose_timeout_ms", 100.0)?;
        if !(timeout_ms.is_finite() && timeout_ms > 0.0) {
            return Err(spec.error("pose_timeout_ms must be positive"));
        }
        let topics: Vec<&str> = spec.target.split(',').map(str::trim).collect();
        if topics.iter().any(|t| t.trim_matches('/').is_empty()) {
            return Err(spec.error("expected `ros2://TOPIC[,TOPIC…]`"));
        }
        let names: Vec<&str> = topics.iter().map(|t| body_name(t)).collect();
        let map = options.segment_map(&names);
        let mut node = r2::node(spec, "mocap")?;
        let poll = Poll::new().map_err(|e| LiveError::io("creating a poll for ROS 2", e))?;
        let mut bodies: Vec<Body> = Vec::new();
        for (topic, name) in topics.iter().zip(&names) {
            let Some(segment) = Segment::parse(name).ok().or_else(|| map.segment_for(name)) else {
                return Err(spec.error(format!(
                    "topic {topic}: body `{name}` maps to no segment; give map=FILE"
                )));
            };
            if bodies.iter().any(|b| b.segment == segment) {
                return Err(spec.error(format!("two topics map to {}", segment.name())));
            }
            let t = node
                .create_topic(
                    &r2::topic_name(spec, topic)?,
                    r2::geometry_type("PoseStamped"),
                    &r2::qos(),
                )
                .map_err(|e| spec.error(format!("creating topic {topic}: {e:?}")))?;
            let mut sub = node
                .create_subscription::<PoseStamped>(&t, None)
                .map_err(|e| spec.error(format!("subscribing to {topic}: {e:?}")))?;
            poll.registry()
                .register(&mut sub, Token(bodies.len()), Interest::READABLE)
                .map_err(|e| LiveError::io(format!("polling {topic}"), e))?;
            bodies.push(Body {
                sub,
                segment,
                topic: topic.to_string(),
                pose: None,
            });
        }
        Ok(Ros2Source {
            _node: node,
            bodies,
            poll,
            events: Events::with_capacity(64),
            options,
            pose_timeout: Duration::from_secs_f64(timeout_ms / 1000.0),
            source_time: None,
            start: Instant::now(),
            stats: SourceStats::default(),
        })
    }

    /// Takes every waiting message; returns whether any arrived.
    fn drain(&mut self, now: Instant) -> bool {
        let mut any = false;
        for b in &mut self.bodies {
            while let Ok(Some((m, _))) = b.sub.take() {
                self.stats.packets += 1;
                any = true;
                let p = m.pose.position;
                let q = m.pose.orientation;
                b.pose = self
                    .options
                    .pose([p.x, p.y, p.z], [q.x, q.y, q.z, q.w])
                    .map(|pose| (pose, now));
                if b.pose.is_none() {
                    self.stats.bad_messages += 1;
                }
                self.source_time = Some(m.header.stamp.secs());
            }
        }
        any
    }
}

impl Source for Ros2Source {
    fn next_frame(&mut self, timeout: Duration) -> Result<Option<SourceFrame>> {
        let deadline = Instant::now() + timeout;
        loop {
            let now = Instant::now();
            if self.drain(now) {
                let mut frame = BodyFrame::empty(now.duration_since(self.start).as_secs_f64());
                for b in &self.bodies {
                    let fresh = b
                        .pose
                        .filter(|(_, t)| now.saturating_duration_since(*t) <= self.pose_timeout)
                        .map(|(p, _)| p);
                    frame.set(b.segment, fresh);
                }
                self.stats.frames += 1;
                return Ok(Some(SourceFrame {
                    frame,
                    source_time: self.source_time,
                    receive_time: now,
                }));
            }
            if now >= deadline {
                return Ok(None);
            }
            // Readiness is edge-triggered: wait, then take whatever is there.
            match self.poll.poll(&mut self.events, Some(deadline - now)) {
                Ok(()) => {}
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => return Err(LiveError::io("waiting for ROS 2 messages", e)),
            }
        }
    }

    fn stats(&self) -> SourceStats {
        self.stats
    }

    fn describe(&self) -> String {
        let v: Vec<String> = self
            .bodies
            .iter()
            .map(|b| format!("{} ← {}", b.segment.name(), b.topic))
            .collect();
        format!("ROS 2 geometry_msgs/PoseStamped; {}", v.join(", "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn body_names_from_topics() {
        assert_eq!(body_name("/vrpn_client_node/Chest/pose"), "Chest");
        assert_eq!(body_name("torso"), "torso");
        assert_eq!(body_name("/mocap/LHand"), "LHand");
    }
}
