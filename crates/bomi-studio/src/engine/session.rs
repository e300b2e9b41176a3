//! One participant's session: who, which robot and task, which source, where its files
//! go, and what has been done so far.

use std::path::PathBuf;

use bomi_core::analysis::TrialRecord;
use bomi_core::mapping::Mapping;
use bomi_core::robot::RobotProfile;
use bomi_sim::robot::RobotKind;
use bomi_sim::task::{Task, TaskKind};
use serde::Serialize;

use super::review::Review;
use crate::gamepad::Input;
use crate::questionnaire::AnswerRow;

/// A trial as listed on the console: its record and its file.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrialRow {
    /// The trial's record (as in `trials.tsv`).
    #[serde(flatten)]
    pub record: TrialRecord,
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
    /// The questionnaire answers stored so far.
    pub answers: Vec<AnswerRow>,
    /// The gamepad's input for each DoF.
    pub gamepad: Vec<Input>,
}

impl Session {
    /// The chosen mapping.
    pub fn chosen_mapping(&self) -> Option<&Mapping> {
        let name = self.chosen.as_deref()?;
        self.mappings.iter().find(|m| m.method == name)
    }

    /// Checks that a trial of `condition` was run in this session (what a questionnaire
    /// answer may be about).
    pub fn check_condition_run(&self, condition: &str) -> Result<(), String> {
        if self.trials.iter().any(|t| t.record.condition == condition) {
            return Ok(());
        }
        let mut run: Vec<&str> = Vec::new();
        for t in &self.trials {
            if !run.contains(&t.record.condition.as_str()) {
                run.push(&t.record.condition);
            }
        }
        Err(if run.is_empty() {
            "run a trial block first: a questionnaire is about the conditions run".into()
        } else {
            format!(
                "no `{condition}` trial in this session (conditions run: {})",
                run.join(", ")
            )
        })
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
