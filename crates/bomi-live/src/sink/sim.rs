//! `sim://ROBOT[?task=gates|peg&course=FILE.toml&rate=HZ]` — the bomi-sim simulator as
//! a sink: the session's commands fly the simulated robot through a task, which is
//! scored as `bomi simulate` scores it ([`bomi_sim::task`]).
//!
//! * `ROBOT` is the session's robot profile by name (`sim://quadrotor`); empty means
//!   the session's robot, and another name is an error, so that a mapping is never
//!   flown on a robot it was not fitted for.
//! * `task` defaults to the robot's task (gates for the drones, peg for the arm);
//!   `course` is a course TOML file (default: the built-in course of that task).
//! * The model is stepped at a fixed `rate` (default 100 Hz, the rate of
//!   `bomi simulate`) with the latest command held between commands, so that the
//!   simulation is the same whatever the command rate.
//!
//! The trial starts with the first *armed* command (the robot waits at the course's
//! start during calibration) and ends when the task is done or its time limit is
//! reached: the sink is then [finished](Sink::finished) and the session ends. The
//! task's metrics are in the session summary ([`Sink::task_metrics`]). Not a real robot.

use std::path::Path;

use bomi_core::robot::RobotProfile;
use bomi_sim::robot::{Robot, RobotKind, SimRobot};
use bomi_sim::task::{Task, TaskKind, TaskMetrics, TaskTracker};
use bomi_sim::trial::placed_robot;

use super::{Sink, SinkStats};
use crate::error::{LiveError, Result};
use crate::shaper::ShaperState;
use crate::spec::Spec;

/// The simulator sink.
pub struct SimSink {
    robot: SimRobot,
    task: Task,
    tracker: TaskTracker,
    step_s: f64,
    /// Session time of the last command, once the trial has started.
    last_t: Option<f64>,
    /// Session time not yet simulated, s.
    pending: f64,
    u: Vec<f64>,
    done: bool,
    stats: SinkStats,
    describe: String,
}

impl SimSink {
    /// From a parsed `sim://` spec for the session's `profile`.
    pub fn from_spec(spec: &Spec, profile: &RobotProfile) -> Result<SimSink> {
        spec.allow_only(&["task", "course", "rate"])?;
        let name = spec.target.trim_end_matches('/');
        if !name.is_empty() && name != profile.name {
            return Err(spec.error(format!(
                "the session's robot is `{}`, not `{name}` (write `sim://{}` or `sim://`)",
                profile.name, profile.name
            )));
        }
        let rate: f64 = spec.get_or("rate", 100.0)?;
        if !(rate.is_finite() && (1.0..=10_000.0).contains(&rate)) {
            return Err(spec.error(format!("rate must be in [1, 10000] Hz, got {rate}")));
        }
        let kind = RobotKind::of(profile).map_err(|e| spec.error(e.to_string()))?;
        let task_kind = match spec.get("task") {
            Some(t) => TaskKind::parse(t).map_err(|e| spec.error(e.to_string()))?,
            None => TaskKind::for_robot(kind),
        };
        let task = match spec.get("course") {
            Some(path) => {
                let text = std::fs::read_to_string(Path::new(path))
                    .map_err(|e| LiveError::io(format!("reading course {path}"), e))?;
                Task::from_toml_str(task_kind, &text)
                    .map_err(|e| spec.error(format!("course {path}: {e}")))?
            }
            None => Task::builtin(
                task_kind,
                kind,
                profile.dim() == 3 && kind == RobotKind::FixedWing,
            )
            .map_err(|e| spec.error(e.to_string()))?,
        };
        // At the course's start, as a `bomi simulate` trial.
        let robot = placed_robot(profile, &task).map_err(|e| spec.error(e.to_string()))?;
        let mut tracker = TaskTracker::new(&task, kind);
        tracker.update(0.0, &robot.pose());
        Ok(SimSink {
            describe: format!(
                "simulated {} ({}), task {} on course `{}`, stepped at {rate} Hz",
                profile.name,
                kind.name(),
                task.kind().name(),
                task.course_name()
            ),
            u: profile.dofs.iter().map(|d| d.safe_value()).collect(),
            robot,
            task,
            tracker,
            step_s: 1.0 / rate,
            last_t: None,
            pending: 0.0,
            done: false,
            stats: SinkStats::default(),
        })
    }

    /// The simulated robot.
    pub fn robot(&self) -> &SimRobot {
        &self.robot
    }

    /// Simulated time since the trial started, s.
    pub fn sim_time(&self) -> f64 {
        self.robot.time()
    }
}

impl Sink for SimSink {
    fn send(&mut self, t: f64, u: &[f64], state: ShaperState) -> Result<()> {
        if u.len() != self.u.len() {
            self.stats.errors += 1;
            return Ok(());
        }
        self.stats.sent += 1;
        if self.done {
            return Ok(());
        }
        let Some(last) = self.last_t else {
            if state.is_armed() {
                self.last_t = Some(t);
                self.u.copy_from_slice(u);
            }
            return Ok(());
        };
        // Simulate the time since the previous command with the previous command held.
        if t > last {
            self.pending += t - last;
        }
        self.last_t = Some(t);
        let limit = self.task.time_limit_s();
        while self.pending >= self.step_s && !self.done {
            self.robot.step(&self.u, self.step_s)?;
            self.pending -= self.step_s;
            let now = self.robot.time();
            if self.tracker.update(now, &self.robot.pose()) || now >= limit {
                self.done = true;
            }
        }
        self.u.copy_from_slice(u);
        Ok(())
    }

    fn is_real_robot(&self) -> bool {
        false
    }

    fn stats(&self) -> SinkStats {
        self.stats
    }

    fn describe(&self) -> String {
        self.describe.clone()
    }

    fn finished(&self) -> bool {
        self.done
    }

    fn task_metrics(&self) -> Option<TaskMetrics> {
        Some(self.tracker.metrics())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spec_errors() {
        let q = RobotProfile::builtin("quadrotor").unwrap();
        for (spec, needle) in [
            ("sim://fixed-wing", "not `fixed-wing`"),
            ("sim://quadrotor?task=peg", "peg"),
            ("sim://?rate=0", "rate"),
            ("sim://?course=/nonexistent.toml", "reading course"),
            ("sim://?speed=1", "unknown parameter"),
        ] {
            let e = super::super::open(spec, &q).err().expect(spec).to_string();
            assert!(e.contains(needle), "{spec}: {e}");
        }
    }

    #[test]
    fn waits_for_arming_then_flies_and_scores() {
        let q = RobotProfile::builtin("quadrotor").unwrap();
        let mut s = SimSink::from_spec(&Spec::parse("sim://quadrotor").unwrap(), &q).unwrap();
        let start = s.robot().pose().position;
        let safe = [0.0; 4];
        s.send(0.0, &safe, ShaperState::Disarmed).unwrap();
        s.send(1.0, &safe, ShaperState::Disarmed).unwrap();
        assert_eq!(s.sim_time(), 0.0, "the trial waits for arming");
        // Armed from t = 1: fly forward for 2 s.
        for k in 0..200 {
            let t = 1.0 + k as f64 * 0.01;
            s.send(t, &[1.0, 0.0, 0.0, 0.0], ShaperState::Armed)
                .unwrap();
        }
        assert!((s.sim_time() - 1.99).abs() < 0.011, "{}", s.sim_time());
        let moved = s.robot().pose().position - start;
        assert!(moved.norm() > 0.5, "{moved:?}");
        assert!(matches!(s.task_metrics(), Some(TaskMetrics::Gates(_))));
        assert!(!s.finished());
        assert_eq!(s.stats().sent, 2 + 200);
    }
}
