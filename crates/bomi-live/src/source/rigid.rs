//! What the rigid-body streams (`natnet://`, `vrpn://`, `ros2://`) share: which of the
//! stream's bodies is which segment, and the change of axes into bomi's frame.
//!
//! Two spec parameters:
//!
//! * `map=FILE` — a TOML segment map (`"body name" = "segment"` lines,
//!   [`bomi_io::segments::read_segment_map`]). Without it the map is the one
//!   [`bomi_io::segments::suggest_segment_map`] picks for the stream's body names (Motive,
//!   CMU, Biovision or ART names);
//! * `up=AXIS` — the stream's up axis (`y`, `z`, `-x`, …): the conversion into bomi's
//!   z-up frame is [`AxisConversion::up`]. Each source documents its default (Motive
//!   streams are y-up, Vicon and most VRPN servers z-up).

use bomi_core::body::SegmentMap;
use bomi_core::geometry::{quat_from_xyzw, Pose, Vec3};
use bomi_io::mocap::{AxisConversion, SignedAxis};
use bomi_io::segments::{read_segment_map, suggest_segment_map};

use crate::error::Result;
use crate::spec::Spec;

/// The spec parameters this module reads.
pub const PARAMS: [&str; 2] = ["map", "up"];

/// Segment map and axes of a rigid-body stream.
#[derive(Debug, Clone, PartialEq)]
pub struct RigidOptions {
    /// The map from `map=FILE`, if given.
    pub map: Option<SegmentMap>,
    /// The conversion from the stream's axes to bomi's.
    pub axes: AxisConversion,
}

impl RigidOptions {
    /// Reads `map` and `up` from `spec`; `default_up` is the stream's usual up axis.
    pub fn from_spec(spec: &Spec, default_up: SignedAxis) -> Result<RigidOptions> {
        let map = match spec.get("map") {
            Some(path) => Some(
                read_segment_map(std::path::Path::new(path))
                    .map_err(|e| spec.error(format!("segment map: {e}")))?,
            ),
            None => None,
        };
        let up = match spec.get("up") {
            Some(a) => SignedAxis::parse(a).ok_or_else(|| {
                spec.error(format!("up must be an axis such as `y` or `z`, got `{a}`"))
            })?,
            None => default_up,
        };
        Ok(RigidOptions {
            map,
            axes: AxisConversion::up(up),
        })
    }

    /// The segment map for a stream whose bodies are named `names`: the `map=` file, or
    /// the suggestion for these names.
    pub fn segment_map<S: AsRef<str>>(&self, names: &[S]) -> SegmentMap {
        match &self.map {
            Some(m) => m.clone(),
            None => suggest_segment_map(names),
        }
    }

    /// The pose in bomi's frame from the stream's position and `[x, y, z, w]`
    /// quaternion; `None` when a value is not finite or the quaternion is zero.
    pub fn pose(&self, p: [f64; 3], q: [f64; 4]) -> Option<Pose> {
        if !p.iter().all(|v| v.is_finite()) {
            return None;
        }
        let r = quat_from_xyzw(q).ok()?;
        let source = Pose::new(Vec3::new(p[0], p[1], p[2]), r);
        Some(self.axes.pose(&source))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn y_up_default_and_invalid_values() {
        let s = Spec::parse("natnet://h").unwrap();
        let o = RigidOptions::from_spec(&s, SignedAxis::PosY).unwrap();
        // Motive (x, y, z) = (1, 2, 3) → bomi (z, x, y) = (3, 1, 2).
        let p = o.pose([1.0, 2.0, 3.0], [0.0, 0.0, 0.0, 1.0]).unwrap();
        assert_eq!(p.position, Vec3::new(3.0, 1.0, 2.0));
        assert!(o.pose([f64::NAN, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]).is_none());
        assert!(o.pose([0.0; 3], [0.0; 4]).is_none());
        assert!(o.pose([0.0; 3], [f64::INFINITY, 0.0, 0.0, 1.0]).is_none());
        let z = Spec::parse("vrpn://t@h?up=z").unwrap();
        let o = RigidOptions::from_spec(&z, SignedAxis::PosY).unwrap();
        assert!(o.axes.is_identity());
        let bad = Spec::parse("vrpn://t@h?up=w").unwrap();
        let e = RigidOptions::from_spec(&bad, SignedAxis::PosZ).unwrap_err();
        assert!(e.to_string().contains("up must be"), "{e}");
        let missing = Spec::parse("vrpn://t@h?map=/nonexistent/map.toml").unwrap();
        let e = RigidOptions::from_spec(&missing, SignedAxis::PosZ).unwrap_err();
        assert!(e.to_string().contains("segment map"), "{e}");
    }
}
