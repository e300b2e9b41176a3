//! One participant's session: who, which robot and task, which source, where its files
//! go, and what has been done so far.

use std::path::PathBuf;

use bomi_core::mapping::Mapping;
use bomi_core::robot::RobotProfile;
use bomi_sim::robot::{RobotKind, SimRobot};
use bomi_sim::task::{Task, TaskKind};
use serde::Serialize;

use super::review::Review;

/// A trial as listed on the console.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrialRow {
    /// The condition (`synergy-reduced`, `remote`, …).
    pub condition: String,
    /// Whether the task was completed.
    pub completed: bool,
    /// The task's main metric (lower is better), if any.
    pub score: Option<f64>,
    /// What the score is.
    pub score_name: String,
    /// Gates passed or holes done.
    pub hits: usize,
    /// Gates or holes of the course.
    pub targets: usize,
    /// Task time, s.
    pub time_s: f64,
    /// The trial's file in the session folder.
    pub file: String,
}

/// The session.
#[derive(Debug)]
pub struct Session {
    /// Participant id (`sub-01`).
    pub participant: String,
    /// Session id (`ses-01`).
    pub session: String,
    /// The session's folder.
    pub dir: PathBuf,
    /// The robot profile.
    pub profile: RobotProfile,
    /// Its simulation model.
    pub kind: RobotKind,
    /// The task and course.
    pub task: Task,
    /// The source spec.
    pub source: String,
    /// The imitation recording, once made.
    pub recording: Option<PathBuf>,
    /// The fit and comparison, once done.
    pub review: Option<Review>,
    /// The fitted mappings, one per method (same order as the review's scores).
    pub mappings: Vec<Mapping>,
    /// The interface chosen for the trials.
    pub chosen: Option<String>,
    /// The trials so far.
    pub trials: Vec<TrialRow>,
}

impl Session {
    /// The chosen mapping.
    pub fn chosen_mapping(&self) -> Option<&Mapping> {
        let name = self.chosen.as_deref()?;
        self.mappings.iter().find(|m| m.method == name)
    }
}

/// The built-in task and course of a robot model.
pub fn task_for(profile: &RobotProfile, kind: RobotKind) -> Result<Task, String> {
    Task::builtin(
        TaskKind::for_robot(kind),
        kind,
        kind == RobotKind::FixedWing && profile.dim() == 3,
    )
    .map_err(|e| e.to_string())
}

/// The robot placed at the course's start (the arm with its peg, at its start joints).
pub fn placed_robot(profile: &RobotProfile, task: &Task) -> Result<SimRobot, String> {
    let mut robot = SimRobot::for_profile(profile).map_err(|e| e.to_string())?;
    let placed = match (task, &mut robot) {
        (Task::Gates(c), SimRobot::FixedWing(fw)) => {
            fw.set_start(c.start_position(), c.start_yaw())
        }
        (Task::Gates(c), SimRobot::Quadrotor(q)) => q.set_start(c.start_position(), c.start_yaw()),
        (Task::Peg(c), SimRobot::Manipulator(arm)) => arm
            .set_tool_length(c.peg_length_m)
            .and_then(|()| arm.set_start(c.start_joints())),
        _ => Ok(()),
    };
    placed.map_err(|e| e.to_string())?;
    Ok(robot)
}
