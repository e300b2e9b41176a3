//! The study folder (DESIGN.md §10, BIDS-like): `participants.tsv`, one folder
//! `sub-XX/ses-YY/` per session (the imitation recording, the mappings, a JSON file per
//! trial), and `trials.tsv` with every trial's metrics.
//!
//! A thin writer of the studio's own with the calls of the study module `bomi_io` is
//! getting (`create`, `session_dir`, `recording_path`, `append_trial`), so that the
//! studio can move onto it unchanged.

use std::fs::{self, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

use bomi_core::analysis::TrialRecord;

use crate::StudioError;

/// `participants.tsv`.
pub const PARTICIPANTS: &str = "participants.tsv";
/// `trials.tsv`.
pub const TRIALS: &str = "trials.tsv";

/// The columns of `trials.tsv`.
pub const TRIAL_COLUMNS: [&str; 11] = [
    "participant_id",
    "session",
    "robot",
    "condition",
    "task",
    "completed",
    "score",
    "score_name",
    "hits",
    "targets",
    "time_s",
];

/// A study folder.
#[derive(Debug, Clone)]
pub struct Study {
    root: PathBuf,
}

fn bids_id(prefix: &str, what: &str, value: &str) -> Result<String, StudioError> {
    let v = value.trim();
    let label = v.strip_prefix(&format!("{prefix}-")).unwrap_or(v);
    if label.is_empty() || !label.chars().all(|c| c.is_ascii_alphanumeric()) {
        return Err(StudioError::Config(format!(
            "{what} `{value}`: use letters and digits only (e.g. `01`, `{prefix}-01`)"
        )));
    }
    Ok(format!("{prefix}-{label}"))
}

/// A participant id in BIDS form: `01` → `sub-01`; `sub-01` stays.
pub fn participant_id(value: &str) -> Result<String, StudioError> {
    bids_id("sub", "participant id", value)
}

/// A session id in BIDS form: `01` → `ses-01`; `ses-01` stays.
pub fn session_id(value: &str) -> Result<String, StudioError> {
    bids_id("ses", "session id", value)
}

impl Study {
    /// Makes `root` a study folder (creating it and `participants.tsv` when missing).
    pub fn create(root: &Path) -> Result<Study, StudioError> {
        fs::create_dir_all(root)
            .map_err(|e| StudioError::io(format!("creating study folder {}", root.display()), e))?;
        let p = root.join(PARTICIPANTS);
        if !p.exists() {
            write_new(&p, "participant_id\n")?;
        }
        Ok(Study {
            root: root.to_path_buf(),
        })
    }

    /// The folder.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// Adds a participant to `participants.tsv` unless it is there.
    pub fn add_participant(&self, id: &str) -> Result<(), StudioError> {
        let id = participant_id(id)?;
        let p = self.root.join(PARTICIPANTS);
        let text = fs::read_to_string(&p)
            .map_err(|e| StudioError::io(format!("reading {}", p.display()), e))?;
        if text
            .lines()
            .skip(1)
            .any(|l| l.split('\t').next() == Some(id.as_str()))
        {
            return Ok(());
        }
        append(&p, &format!("{id}\n"))
    }

    /// The folder `sub-XX/ses-YY/`, created (and the participant registered) when
    /// missing.
    pub fn session_dir(&self, participant: &str, session: &str) -> Result<PathBuf, StudioError> {
        let (p, s) = (participant_id(participant)?, session_id(session)?);
        self.add_participant(&p)?;
        let dir = self.root.join(p).join(s);
        fs::create_dir_all(&dir)
            .map_err(|e| StudioError::io(format!("creating {}", dir.display()), e))?;
        Ok(dir)
    }

    /// Where the imitation recording of `robot` goes in a session.
    pub fn recording_path(
        &self,
        participant: &str,
        session: &str,
        robot: &str,
    ) -> Result<PathBuf, StudioError> {
        let dir = self.session_dir(participant, session)?;
        let (p, s) = (participant_id(participant)?, session_id(session)?);
        Ok(dir.join(format!("{p}_{s}_robot-{robot}_imitation.mcap")))
    }

    /// Appends a trial's row to `trials.tsv` (with the header first when new).
    pub fn append_trial(&self, trial: &TrialRecord, session: &str) -> Result<(), StudioError> {
        let (p, s) = (participant_id(&trial.participant)?, session_id(session)?);
        self.add_participant(&p)?;
        let path = self.root.join(TRIALS);
        if !path.exists() {
            write_new(&path, &format!("{}\n", TRIAL_COLUMNS.join("\t")))?;
        }
        let clean = |v: &str| v.replace(['\t', '\n', '\r'], " ");
        let row = [
            p,
            s,
            clean(&trial.robot),
            clean(&trial.condition),
            clean(&trial.task),
            trial.completed.to_string(),
            trial.score.map_or("n/a".into(), |v| v.to_string()),
            clean(&trial.score_name),
            trial.hits.to_string(),
            trial.targets.to_string(),
            trial.time_s.to_string(),
        ];
        append(&path, &format!("{}\n", row.join("\t")))
    }
}

fn write_new(path: &Path, text: &str) -> Result<(), StudioError> {
    fs::write(path, text).map_err(|e| StudioError::io(format!("writing {}", path.display()), e))
}

fn append(path: &Path, text: &str) -> Result<(), StudioError> {
    OpenOptions::new()
        .append(true)
        .open(path)
        .and_then(|mut f| f.write_all(text.as_bytes()))
        .map_err(|e| StudioError::io(format!("appending to {}", path.display()), e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids() {
        assert_eq!(participant_id("03").unwrap(), "sub-03");
        assert_eq!(participant_id("sub-07").unwrap(), "sub-07");
        assert!(participant_id("Ada L.").is_err());
        assert_eq!(session_id("2").unwrap(), "ses-2");
    }

    #[test]
    fn sessions_and_trials() {
        let dir = tempfile::tempdir().unwrap();
        let s = Study::create(dir.path()).unwrap();
        let d = s.session_dir("01", "01").unwrap();
        assert!(d.ends_with("sub-01/ses-01") && d.is_dir());
        s.add_participant("sub-01").unwrap();
        let text = fs::read_to_string(dir.path().join(PARTICIPANTS)).unwrap();
        assert_eq!(text, "participant_id\nsub-01\n");
        let r = TrialRecord {
            participant: "sub-01".into(),
            robot: "quadrotor".into(),
            condition: "remote".into(),
            task: "gates".into(),
            completed: false,
            score: None,
            score_name: "total time (s)".into(),
            hits: 1,
            targets: 5,
            time_s: 3.5,
        };
        s.append_trial(&r, "ses-01").unwrap();
        let t = fs::read_to_string(dir.path().join(TRIALS)).unwrap();
        let lines: Vec<&str> = t.lines().collect();
        assert_eq!(lines.len(), 2);
        assert!(lines[1].starts_with("sub-01\tses-01\tquadrotor\tremote\tgates\tfalse\tn/a"));
    }
}
