//! What the pages are sent: the live state at every tick, and the scene of a session.

use bomi_core::geometry::Pose;
use bomi_sim::robot::{Robot, SimRobot, DH_TABLE};
use bomi_sim::task::Task;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use serde::Serialize;

/// A pose for the renderer: position (m) and quaternion `[x, y, z, w]`, world frame
/// (x forward, y left, z up).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct PoseView {
    /// Position, m.
    pub p: [f64; 3],
    /// Orientation quaternion, `[x, y, z, w]`.
    pub q: [f64; 4],
}

impl From<&Pose> for PoseView {
    fn from(pose: &Pose) -> Self {
        let c = pose.rotation.coords;
        PoseView {
            p: [pose.position.x, pose.position.y, pose.position.z],
            q: [c.x, c.y, c.z, c.w],
        }
    }
}

/// The imitation's progress.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct ImitationView {
    /// Protocol time, s.
    pub t: f64,
    /// The protocol's length, s.
    pub duration: f64,
    /// The phase label (`rest`, `roll+`, …).
    pub phase: String,
    /// The repetition (0-based).
    pub rep: u32,
    /// The DoF of the manoeuvre (for the arrow), `None` at rest.
    pub dof: Option<usize>,
    /// Its direction, +1 or −1 (0 at rest).
    pub sign: f64,
    /// Body frames recorded so far.
    pub frames: u64,
    /// The time-lapse factor.
    pub speed: f64,
}

/// A trial's progress and live metrics.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct TrialView {
    /// `synergy-reduced`, `remote`, …
    pub condition: String,
    /// Task time, s (0 while calibrating).
    pub t: f64,
    /// The time limit, s.
    pub limit: f64,
    /// The gate or hole to go to (0-based), `None` once done.
    pub target: Option<usize>,
    /// Gates passed or holes done.
    pub hits: usize,
    /// Gates or holes of the course.
    pub targets: usize,
    /// The metrics in one line.
    pub summary: String,
    /// Whether the participant is still being calibrated (at rest).
    pub calibrating: bool,
    /// The time-lapse factor.
    pub speed: f64,
}

/// The live state, sent at every tick.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Live {
    /// `idle`, `imitation`, `fitting` or `trial`.
    pub activity: &'static str,
    /// The robot's pose (the arm's tool tip).
    pub pose: PoseView,
    /// The arm's joint origins from the base to the flange, then the tip (empty for
    /// drones).
    pub links: Vec<[f64; 3]>,
    /// The command the robot receives, profile order.
    pub u: Vec<f64>,
    /// The body variables (the representation's features), empty until calibrated.
    pub body: Vec<f64>,
    /// The shaper's state (`disarmed`, `armed`, `failsafe`), during a trial.
    pub shaper: Option<&'static str>,
    /// The failsafe's reason, if any.
    pub reason: Option<&'static str>,
    /// Whether the sink drives a real robot (then arming is the operator's call).
    pub real_sink: bool,
    /// During an imitation.
    pub imitation: Option<ImitationView>,
    /// During a trial.
    pub trial: Option<TrialView>,
}

impl Live {
    /// The robot's pose and, for the arm, its links.
    pub fn set_robot(&mut self, robot: &SimRobot) {
        self.pose = PoseView::from(&robot.pose());
        self.links = match robot {
            SimRobot::Manipulator(arm) => arm_links(&arm.state().joints, &self.pose),
            _ => Vec::new(),
        };
    }
}

/// The arm's joint origins along its Denavit–Hartenberg chain at joint angles `q`,
/// then the tool tip.
pub fn arm_links(q: &[f64], tip: &PoseView) -> Vec<[f64; 3]> {
    let mut t = Isometry3::identity();
    let mut out = vec![[0.0; 3]];
    for (qi, [theta, d, a, alpha]) in q.iter().zip(DH_TABLE) {
        t = t
            * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), qi + theta)
            * Translation3::new(0.0, 0.0, d)
            * Translation3::new(a, 0.0, 0.0)
            * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), alpha);
        let p = t.translation.vector;
        out.push([p.x, p.y, p.z]);
    }
    out.push(tip.p);
    out
}

/// The scene of a session: what the participant display draws besides the robot.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Scene {
    /// `fixed-wing`, `quadrotor` or `manipulator`.
    pub robot: &'static str,
    /// `gates` or `peg`.
    pub task: &'static str,
    /// The course as its TOML file has it (gates with centre, normal, radius; or holes
    /// with position and axis, and the tolerances).
    pub course: serde_json::Value,
}

impl Scene {
    /// The scene of `task` for the robot model `kind`.
    pub fn new(kind: bomi_sim::robot::RobotKind, task: &Task) -> Scene {
        let course = match task {
            Task::Gates(c) => serde_json::to_value(c),
            Task::Peg(c) => serde_json::to_value(c),
        }
        .unwrap_or(serde_json::Value::Null);
        Scene {
            robot: kind.name(),
            task: task.kind().name(),
            course,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bomi_core::robot::RobotProfile;

    #[test]
    fn the_arm_chain_ends_at_the_flange() {
        let p = RobotProfile::builtin("manipulator").unwrap();
        let robot = SimRobot::for_profile(&p).unwrap();
        let SimRobot::Manipulator(arm) = &robot else {
            panic!("not an arm")
        };
        let q = arm.state().joints;
        let tcp = arm.forward_kinematics(&q);
        let mut live = Live::default();
        live.set_robot(&robot);
        assert_eq!(live.links.len(), 8);
        // The sixth link's origin is the flange (the default tool length is the
        // distance from there to the tip).
        let f = live.links[6];
        let tip = live.links[7];
        let d =
            ((f[0] - tip[0]).powi(2) + (f[1] - tip[1]).powi(2) + (f[2] - tip[2]).powi(2)).sqrt();
        assert!((d - arm.params().tool_length).abs() < 1e-9, "{d}");
        assert!((tip[2] - tcp.position.z).abs() < 1e-9);
    }
}
