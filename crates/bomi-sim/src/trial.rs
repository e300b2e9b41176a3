//! The trial runner: one robot, one task, one operator, closed loop, headless.
//!
//! [`run_trial`] builds the robot for the profile ([`SimRobot::for_profile`]), puts it
//! at the course's start, and steps everything at one fixed rate (100 Hz by default, the
//! motion-capture rate): the controller decides the wanted command, the operator
//! delivers a command (through the participant's body and the BoMI, or the remote
//! controller), the robot moves, the task tracker scores — until the task is done or the
//! time runs out. The result holds the task's metrics and the trajectory (time, pose,
//! command and wanted command at every frame).
//!
//! A trial is deterministic: the participant, the profile and the seed fix every random
//! draw (the operator's noise comes from a stream forked from the participant's seed,
//! the profile and the trial seed), so the same inputs give the same trajectory bit for
//! bit. A virtual-operator trial runs thousands of times faster than real time on one
//! core (see `benches/trial.rs`); [`run_trials`] runs several in parallel.

use bomi_core::geometry::Pose;
use bomi_core::mapping::Mapping;
use bomi_core::rng::Rng;
use bomi_core::robot::RobotProfile;
use bomi_core::{CoreError, Result};
use rayon::prelude::*;
use serde::Serialize;

use crate::cohort::{robot_stream, Participant};
use crate::operator::{
    BomiOperator, Controller, Operator, OperatorKind, RemoteOperator, RemoteParams,
};
use crate::performer::MAX_RATE_HZ;
use crate::robot::{Robot, SimRobot};
use crate::task::{Task, TaskKind, TaskMetrics, TaskTracker};

/// Stream id of trials ("TRIA").
const STREAM_TRIAL: u64 = 0x5452_4941;

/// Most frames one trial may run (about 28 h at 100 Hz).
pub const MAX_TRIAL_FRAMES: usize = 10_000_000;

/// How a trial runs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TrialOptions {
    /// Frame rate of the whole loop (operator, robot, scoring), Hz (100).
    pub rate_hz: f64,
    /// The longest the trial may run, s; `None` uses the course's time limit.
    pub max_time_s: Option<f64>,
    /// How long the virtual operator rests before the trial to calibrate the neutral
    /// pose, s (2).
    pub calibration_s: f64,
    /// The remote controller's imperfections.
    pub remote: RemoteParams,
    /// Whether to keep the trajectory (the metrics are computed either way).
    pub record_trajectory: bool,
}

impl Default for TrialOptions {
    fn default() -> Self {
        TrialOptions {
            rate_hz: 100.0,
            max_time_s: None,
            calibration_s: 2.0,
            remote: RemoteParams::default(),
            record_trajectory: true,
        }
    }
}

/// The trajectory of a trial, one entry per frame.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Trajectory {
    /// The DoF names (the columns of `commands` and `wanted`).
    pub dofs: Vec<String>,
    /// Time of each frame since the start, s.
    pub time: Vec<f64>,
    /// The robot's pose after each frame ([`Robot::pose`]).
    pub poses: Vec<Pose>,
    /// The command the robot received in each frame, row-major n × d.
    pub commands: Vec<f64>,
    /// The command the controller wanted in each frame, row-major n × d.
    pub wanted: Vec<f64>,
    /// The gate or hole aimed at in each frame (0-based; `None` once done).
    pub target: Vec<Option<usize>>,
}

impl Trajectory {
    /// Number of frames.
    pub fn len(&self) -> usize {
        self.time.len()
    }

    /// Whether there are no frames.
    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }

    /// Column names of a table of the trajectory: `time`, `x`, `y`, `z` (m), `qx`,
    /// `qy`, `qz`, `qw` (the pose's quaternion), `cmd.<dof>`, `want.<dof>`, `target`
    /// (1-based; 0 once done).
    pub fn columns(&self) -> Vec<String> {
        let mut c: Vec<String> = ["time", "x", "y", "z", "qx", "qy", "qz", "qw"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        c.extend(self.dofs.iter().map(|d| format!("cmd.{d}")));
        c.extend(self.dofs.iter().map(|d| format!("want.{d}")));
        c.push("target".into());
        c
    }

    /// Row `i` of that table, written into `row` (cleared first); `false`, with `row`
    /// left empty, when there is no frame `i`.
    pub fn row(&self, i: usize, row: &mut Vec<f64>) -> bool {
        row.clear();
        let d = self.dofs.len();
        if i >= self.len()
            || self.poses.len() <= i
            || self.commands.len() < (i + 1) * d
            || self.wanted.len() < (i + 1) * d
        {
            return false;
        }
        let p = &self.poses[i];
        let q = p.rotation.coords;
        row.extend_from_slice(&[
            self.time[i],
            p.position.x,
            p.position.y,
            p.position.z,
            q.x,
            q.y,
            q.z,
            q.w,
        ]);
        row.extend_from_slice(&self.commands[i * d..(i + 1) * d]);
        row.extend_from_slice(&self.wanted[i * d..(i + 1) * d]);
        row.push(
            self.target
                .get(i)
                .copied()
                .flatten()
                .map_or(0.0, |k| (k + 1) as f64),
        );
        true
    }
}

/// What a trial gives.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialResult {
    /// Everything but the trajectory.
    pub summary: TrialSummary,
    /// The trajectory (empty unless [`TrialOptions::record_trajectory`]).
    pub trajectory: Trajectory,
}

/// A trial's description and metrics (serialisable).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrialSummary {
    /// The robot profile's name.
    pub robot: String,
    /// The task.
    pub task: TaskKind,
    /// The course's name.
    pub course: String,
    /// The operator.
    pub operator: OperatorKind,
    /// The mapping's method, for the BoMI operator.
    pub mapping: Option<String>,
    /// The participant's id.
    pub participant: u32,
    /// The trial seed.
    pub seed: u64,
    /// Frame rate, Hz.
    pub rate_hz: f64,
    /// Simulated time run, s.
    pub duration_s: f64,
    /// Whether the task was completed before the time ran out.
    pub completed: bool,
    /// Frames in which the BoMI operator held the last command because a needed segment
    /// was occluded.
    pub held_frames: usize,
    /// The task's metrics.
    pub metrics: TaskMetrics,
}

/// Runs one trial with the default options ([`TrialOptions`]) and a time limit of
/// `max_time_s` seconds (`None`: the course's).
///
/// `mapping` is required for [`OperatorKind::Bomi`] (and ignored otherwise).
///
/// Errors: see [`run_trial_with`].
pub fn run_trial(
    profile: &RobotProfile,
    task: &Task,
    operator: OperatorKind,
    mapping: Option<&Mapping>,
    participant: &Participant,
    seed: u64,
    max_time_s: Option<f64>,
) -> Result<TrialResult> {
    let options = TrialOptions {
        max_time_s,
        ..TrialOptions::default()
    };
    run_trial_with(
        profile,
        task,
        operator,
        mapping,
        participant,
        seed,
        &options,
    )
}

/// Runs one trial (see the module docs).
///
/// Errors: a profile no model simulates; a task the robot does not do; the BoMI
/// operator without a mapping, or with a mapping for another robot or of features no
/// representation gives; an invalid rate, time limit or option.
pub fn run_trial_with(
    profile: &RobotProfile,
    task: &Task,
    operator: OperatorKind,
    mapping: Option<&Mapping>,
    participant: &Participant,
    seed: u64,
    options: &TrialOptions,
) -> Result<TrialResult> {
    let rate = options.rate_hz;
    if !(rate.is_finite() && rate > 0.0 && rate <= MAX_RATE_HZ) {
        return Err(CoreError::InvalidParameter(format!(
            "trial rate must be in (0, {MAX_RATE_HZ}] Hz, got {rate}"
        )));
    }
    let max_time = options.max_time_s.unwrap_or_else(|| task.time_limit_s());
    let n_f = (max_time * rate).ceil();
    if !(max_time.is_finite() && max_time > 0.0 && n_f <= MAX_TRIAL_FRAMES as f64) {
        return Err(CoreError::InvalidParameter(format!(
            "trial time limit must be positive and at most {MAX_TRIAL_FRAMES} frames, got {max_time} s at {rate} Hz"
        )));
    }
    let n_max = n_f as usize;
    let dt = 1.0 / rate;

    let mut robot = placed_robot(profile, task)?;
    let mut controller = Controller::new(task, &robot)?;
    let rng = Rng::new(participant.seed)
        .fork(STREAM_TRIAL)
        .fork(robot_stream(profile))
        .fork(seed);
    let mut op = match operator {
        OperatorKind::Bomi => {
            let mapping = mapping.ok_or_else(|| {
                CoreError::InvalidParameter("the BoMI operator needs a mapping".into())
            })?;
            Operator::Bomi(Box::new(BomiOperator::new(
                participant,
                profile,
                mapping,
                rate,
                options.calibration_s,
                &rng,
            )?))
        }
        OperatorKind::Remote => Operator::Remote(Box::new(RemoteOperator::new(
            profile,
            options.remote,
            participant.motor.lag_s,
            rate,
            &rng,
        )?)),
        OperatorKind::Ideal => Operator::Ideal,
    };

    let d = profile.dim();
    let mut tracker = TaskTracker::new(task, robot.kind());
    tracker.update(0.0, &robot.pose());
    let cap = if options.record_trajectory { n_max } else { 0 };
    let mut traj = Trajectory {
        dofs: profile.dof_names(),
        time: Vec::with_capacity(cap),
        poses: Vec::with_capacity(cap),
        commands: Vec::with_capacity(cap * d),
        wanted: Vec::with_capacity(cap * d),
        target: Vec::with_capacity(cap),
    };
    let mut wanted = vec![0.0; d];
    let mut u = vec![0.0; d];
    let mut time = 0.0;
    for step in 0..n_max {
        let target = tracker.target();
        controller.wanted(&robot, target, dt, &mut wanted);
        op.command(&wanted, &mut u)?;
        robot.step(&u, dt)?;
        time = (step + 1) as f64 * dt;
        let pose = robot.pose();
        let done = tracker.update(time, &pose);
        if options.record_trajectory {
            traj.time.push(time);
            traj.poses.push(pose);
            traj.commands.extend_from_slice(&u);
            traj.wanted.extend_from_slice(&wanted);
            traj.target.push(tracker.target());
        }
        if done {
            break;
        }
    }
    let metrics = tracker.metrics();
    let held_frames = match &op {
        Operator::Bomi(b) => b.held_frames(),
        _ => 0,
    };
    Ok(TrialResult {
        summary: TrialSummary {
            robot: profile.name.clone(),
            task: task.kind(),
            course: task.course_name().to_string(),
            operator,
            mapping: match operator {
                OperatorKind::Bomi => mapping.map(|m| m.method.clone()),
                _ => None,
            },
            participant: participant.id,
            seed,
            rate_hz: rate,
            duration_s: time,
            completed: metrics.completed(),
            held_frames,
            metrics,
        },
        trajectory: traj,
    })
}

/// The robot for `profile` ([`SimRobot::for_profile`]) placed at `task`'s start: a
/// drone at the course's start position and heading, the arm holding the course's peg
/// at its start joints.
///
/// Errors: a profile no model simulates; a task the robot does not do; a start the
/// model refuses (non-finite, or joints out of range).
pub fn placed_robot(profile: &RobotProfile, task: &Task) -> Result<SimRobot> {
    let mut robot = SimRobot::for_profile(profile)?;
    task.check_robot(robot.kind())?;
    match (task, &mut robot) {
        (Task::Gates(c), SimRobot::FixedWing(fw)) => {
            fw.set_start(c.start_position(), c.start_yaw())?
        }
        (Task::Gates(c), SimRobot::Quadrotor(q)) => {
            q.set_start(c.start_position(), c.start_yaw())?
        }
        (Task::Peg(c), SimRobot::Manipulator(arm)) => {
            arm.set_tool_length(c.peg_length_m)?;
            arm.set_start(c.start_joints())?;
        }
        _ => {}
    }
    Ok(robot)
}

/// Runs `n` trials with seeds `first_seed, first_seed + 1, …` in parallel; the results
/// come in seed order and are the same as running them one by one.
///
/// Errors: the first trial's error, as [`run_trial_with`].
#[allow(clippy::too_many_arguments)]
pub fn run_trials(
    profile: &RobotProfile,
    task: &Task,
    operator: OperatorKind,
    mapping: Option<&Mapping>,
    participant: &Participant,
    first_seed: u64,
    n: u32,
    options: &TrialOptions,
) -> Result<Vec<TrialResult>> {
    (0..n as u64)
        .into_par_iter()
        .map(|i| {
            run_trial_with(
                profile,
                task,
                operator,
                mapping,
                participant,
                first_seed.wrapping_add(i),
                options,
            )
        })
        .collect()
}
