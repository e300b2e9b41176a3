//! Study folders (DESIGN.md §10): a BIDS-like folder that holds a whole user study —
//! participants, their sessions' recordings, mappings and evaluations, the closed-loop
//! trials and the questionnaires — from which `bomi report` draws the figures.
//!
//! ```text
//! STUDY/
//!   dataset_description.json   BIDS's description, with a "bomi" key marking a bomi study
//!   participants.tsv           participant_id, then any attribute columns (age, sex, …)
//!   trials.tsv                 one row per closed-loop trial (all participants, sessions)
//!   questionnaires.tsv         one row per questionnaire answer (NASA-TLX, preference)
//!   sub-01/
//!     ses-01/
//!       sub-01_ses-01_robot-quadrotor_imitation.mcap                the recording
//!       sub-01_ses-01_robot-quadrotor_rep-torso-hands_method-synergy-reduced_mapping.json
//!       sub-01_ses-01_robot-quadrotor_rep-torso-hands_eval.json     the evaluation
//! ```
//!
//! Choices made where the design is silent:
//! * **One top-level `trials.tsv`** with `participant_id` and `session` columns (as BIDS
//!   keeps `participants.tsv` at the top), rather than one per session: the report reads
//!   one file, and a spreadsheet opens the whole study at once. Its columns are the
//!   [`TrialRecord`] fields plus `session` and `run`; [`Study::append_trial`] numbers the
//!   runs itself (1 + the rows already there for the same participant, session, robot,
//!   condition and task), so repeated training runs count up.
//! * **`questionnaires.tsv`** is top-level too, one row per answer, wide: the six
//!   NASA-TLX ratings, the weights (`m,p,t,pe,e,f`, `n/a` without the pairwise
//!   comparisons), the raw and weighted scores (written for readers; `bomi study check`
//!   flags rows whose scores disagree with their ratings), and `preferred` for a preference
//!   answer. Missing values are `n/a`, as in BIDS.
//! * **Evaluations** (`*_eval.json`, one per session × robot × representation) hold the
//!   [`DatasetRecord`] — every method's cross-validated R², gimbal lock and the synergies —
//!   because cross-validating every method is the one costly step of a report; the file
//!   names the recording it came from, and `bomi report` recomputes a missing evaluation
//!   from its recording.
//! * File names use BIDS's `key-value` entities joined by `_`; values are the names bomi
//!   uses (`fixed-wing-2`, `torso-hands`), with any character other than a letter, digit
//!   or `-` replaced by `-` so that `_` keeps separating entities. The folder is
//!   "BIDS-like": the `.mcap`, mapping and evaluation files are bomi's own.
//! * Participant ids are `sub-<label>` and session ids `ses-<label>`, the label made of
//!   letters and digits (BIDS); the bare label is accepted and prefixed, a one-digit
//!   number padded to two (`1` → `sub-01`, as `bomi synth --participant 1` names it).
//! * [`Study::session_dir`] and [`Study::append_trial`] register an unknown participant;
//!   [`Study::append_questionnaire`] refuses one, since answers are typed by a person and
//!   a typo should not create a participant.
//!
//! Reading the study back for a report, with every problem found on the way, is
//! [`StudyData::load`]; `bomi study check` is [`check`].

mod check;
mod files;
mod load;
mod tsv;

use std::path::{Path, PathBuf};

use bomi_core::analysis::{Answer, QuestionnaireRecord, TrialRecord, TLX_SUBSCALES};
use thiserror::Error;

pub use check::{check, Problem};
pub use files::{file_stem, SessionFile, SessionFileKind};
pub use load::{parse_weights, Evaluation, Recompute, StudyData, StudyTrial};

use tsv::Table;

/// `dataset_description.json`.
pub const DESCRIPTION: &str = "dataset_description.json";
/// `participants.tsv`.
pub const PARTICIPANTS: &str = "participants.tsv";
/// `trials.tsv`.
pub const TRIALS: &str = "trials.tsv";
/// `questionnaires.tsv`.
pub const QUESTIONNAIRES: &str = "questionnaires.tsv";
/// The version of the folder layout, under `"bomi"` in `dataset_description.json`.
pub const STUDY_FORMAT: u32 = 1;

/// The columns of `trials.tsv`, in order.
pub const TRIAL_COLUMNS: [&str; 12] = [
    "participant_id",
    "session",
    "run",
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

/// The columns of `questionnaires.tsv`, in order (the six subscales sit between
/// `questionnaire` and `weights`).
pub fn questionnaire_columns() -> Vec<&'static str> {
    let mut c = vec![
        "participant_id",
        "session",
        "robot",
        "condition",
        "questionnaire",
    ];
    c.extend(TLX_SUBSCALES);
    c.extend(["weights", "raw_tlx", "weighted_tlx", "preferred"]);
    c
}

/// Why a study operation failed.
#[derive(Debug, Error)]
pub enum StudyError {
    /// Reading, writing or creating a file or folder failed.
    #[error("{}: cannot {action}: {source}", .path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// What was being done.
        action: &'static str,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The folder is not a study.
    #[error("{}: not a bomi study folder ({why}); create one with `bomi study init {}`", .path.display(), .path.display())]
    NotAStudy {
        /// The folder.
        path: PathBuf,
        /// What is missing or wrong.
        why: String,
    },
    /// A participant or session id, or another name, is not valid.
    #[error("{what} `{value}`: {why}")]
    InvalidId {
        /// What the value names (`participant id`, `session id`).
        what: &'static str,
        /// The value given.
        value: String,
        /// What is wrong with it.
        why: String,
    },
    /// A study file has a malformed line.
    #[error("{}{}: {message}", .path.display(), .line.map(|l| format!(":{l}")).unwrap_or_default())]
    Parse {
        /// The file.
        path: PathBuf,
        /// The 1-based line, when the problem is on one.
        line: Option<usize>,
        /// What is wrong.
        message: String,
    },
    /// The participant is not in `participants.tsv`.
    #[error("participant `{participant}` is not in {}: add it with `bomi study add {} --participant {participant}`", .root.join(PARTICIPANTS).display(), .root.display())]
    UnknownParticipant {
        /// The study folder.
        root: PathBuf,
        /// The participant id.
        participant: String,
    },
    /// A value to store is not valid (a non-finite score, an empty name).
    #[error("{0}")]
    InvalidValue(String),
}

impl StudyError {
    pub(crate) fn io(path: &Path, action: &'static str, source: std::io::Error) -> StudyError {
        StudyError::Io {
            path: path.to_path_buf(),
            action,
            source,
        }
    }
}

/// A BIDS label (letters and digits) with its `prefix-` added when missing.
fn bids_id(what: &'static str, prefix: &str, value: &str) -> Result<String, StudyError> {
    let bare = value.strip_prefix(prefix).and_then(|v| v.strip_prefix('-'));
    let label = match bare {
        Some(l) => l.to_string(),
        // A bare number gets two digits, as `bomi synth --participant 1` names `sub-01`.
        None if value.len() == 1 && value.chars().all(|c| c.is_ascii_digit()) => {
            format!("0{value}")
        }
        None => value.to_string(),
    };
    if label.is_empty() || !label.chars().all(|c| c.is_ascii_alphanumeric()) {
        return Err(StudyError::InvalidId {
            what,
            value: value.to_string(),
            why: format!(
                "ids are `{prefix}-` and a label of letters and digits (BIDS), e.g. `{prefix}-01`"
            ),
        });
    }
    Ok(format!("{prefix}-{label}"))
}

/// A participant id in BIDS form: `sub-01` stays, `01` becomes `sub-01`, and a bare
/// one-digit number gets two digits (`1` → `sub-01`, the id `bomi synth --participant 1`
/// writes). Errors: an empty label or one with characters other than letters and digits.
pub fn participant_id(value: &str) -> Result<String, StudyError> {
    bids_id("participant id", "sub", value)
}

/// A session id in BIDS form: `ses-01` stays, `01` becomes `ses-01` (see
/// [`participant_id`]).
pub fn session_id(value: &str) -> Result<String, StudyError> {
    bids_id("session id", "ses", value)
}

/// The default session id, for commands given no `--session`.
pub const DEFAULT_SESSION: &str = "ses-01";

/// A study folder.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Study {
    root: PathBuf,
}

/// One row of `participants.tsv`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ParticipantRow {
    /// The participant id (`sub-01`).
    pub id: String,
    /// The other columns, in file order, `n/a` where unknown.
    pub attributes: Vec<(String, String)>,
}

impl Study {
    /// Makes `root` a study folder: creates it, `participants.tsv` (header only) and
    /// `dataset_description.json` when missing; an existing study is left as it is.
    pub fn create(root: &Path) -> Result<Study, StudyError> {
        std::fs::create_dir_all(root).map_err(|e| StudyError::io(root, "create the folder", e))?;
        let description = root.join(DESCRIPTION);
        if !description.exists() {
            let name = root
                .canonicalize()
                .ok()
                .and_then(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
                .unwrap_or_else(|| "bomi study".into());
            let doc = serde_json::json!({
                "Name": name,
                "BIDSVersion": "1.9.0",
                "DatasetType": "raw",
                "GeneratedBy": [{"Name": "bomi", "Version": env!("CARGO_PKG_VERSION")}],
                "bomi": {"study_format": STUDY_FORMAT},
            });
            let text = serde_json::to_string_pretty(&doc).expect("a JSON literal encodes");
            tsv::write_atomic(&description, &format!("{text}\n"))?;
        }
        let participants = root.join(PARTICIPANTS);
        if !participants.exists() {
            tsv::write_atomic(&participants, "participant_id\n")?;
        }
        Ok(Study {
            root: root.to_path_buf(),
        })
    }

    /// Opens an existing study. Errors: the folder, `dataset_description.json` (with its
    /// `"bomi"` key) or `participants.tsv` is missing.
    pub fn open(root: &Path) -> Result<Study, StudyError> {
        let not = |why: String| StudyError::NotAStudy {
            path: root.to_path_buf(),
            why,
        };
        if !root.is_dir() {
            return Err(not("no such folder".into()));
        }
        let description = root.join(DESCRIPTION);
        let text = std::fs::read_to_string(&description)
            .map_err(|_| not(format!("no readable {DESCRIPTION}")))?;
        let doc: serde_json::Value = serde_json::from_str(&text)
            .map_err(|e| not(format!("{DESCRIPTION} is not valid JSON: {e}")))?;
        if doc.get("bomi").is_none() {
            return Err(not(format!("{DESCRIPTION} has no \"bomi\" key")));
        }
        if !root.join(PARTICIPANTS).is_file() {
            return Err(not(format!("no {PARTICIPANTS}")));
        }
        Ok(Study {
            root: root.to_path_buf(),
        })
    }

    /// The study folder.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// The participants, in file order.
    pub fn participants(&self) -> Result<Vec<ParticipantRow>, StudyError> {
        let table = Table::read(&self.root.join(PARTICIPANTS))?;
        Ok(table
            .rows
            .iter()
            .map(|row| ParticipantRow {
                id: row.cells[0].clone(),
                attributes: table.header[1..]
                    .iter()
                    .cloned()
                    .zip(row.cells[1..].iter().cloned())
                    .collect(),
            })
            .collect())
    }

    /// Adds a participant (see [`participant_id`] for the id); nothing happens when it is
    /// already there.
    pub fn add_participant(&self, id: &str) -> Result<(), StudyError> {
        self.add_participant_with(id, &[])
    }

    /// Adds a participant with attributes (`age`, `sex`, `handedness`, …: new columns of
    /// `participants.tsv`, `n/a` for the other participants), or sets the attributes of
    /// one already there. Errors: an invalid id, an attribute named `participant_id` or
    /// empty, or a name or value with a tab or line break.
    pub fn add_participant_with(
        &self,
        id: &str,
        attributes: &[(String, String)],
    ) -> Result<(), StudyError> {
        let id = participant_id(id)?;
        for (k, v) in attributes {
            if k.is_empty() || k == "participant_id" {
                return Err(StudyError::InvalidValue(format!(
                    "attribute `{k}`: a participant attribute needs a name other than participant_id"
                )));
            }
            tsv::check_cell(k)?;
            tsv::check_cell(v)?;
        }
        let path = self.root.join(PARTICIPANTS);
        let mut table = Table::read(&path)?;
        let row = match table.rows.iter().position(|r| r.cells[0] == id) {
            Some(_) if attributes.is_empty() => return Ok(()),
            Some(i) => i,
            None => {
                if attributes.is_empty() {
                    return tsv::append_line(&path, &table.padded(&[("participant_id", &id)]));
                }
                table.push(&[("participant_id", &id)]);
                table.rows.len() - 1
            }
        };
        for (k, v) in attributes {
            let col = table.column_or_add(k);
            table.rows[row].cells[col] = v.clone();
        }
        table.write(&path)
    }

    /// Whether `id` (normalised by [`participant_id`]) is in `participants.tsv`.
    pub fn has_participant(&self, id: &str) -> Result<bool, StudyError> {
        let id = participant_id(id)?;
        Ok(self.participants()?.iter().any(|p| p.id == id))
    }

    /// The folder of one session, `sub-XX/ses-YY/`, created (and the participant
    /// registered) when missing.
    pub fn session_dir(&self, participant: &str, session: &str) -> Result<PathBuf, StudyError> {
        let (p, s) = (participant_id(participant)?, session_id(session)?);
        self.add_participant(&p)?;
        let dir = self.root.join(&p).join(&s);
        std::fs::create_dir_all(&dir).map_err(|e| StudyError::io(&dir, "create the folder", e))?;
        Ok(dir)
    }

    /// The sessions of a participant (folders `ses-*` under `sub-XX/`), sorted.
    pub fn sessions(&self, participant: &str) -> Result<Vec<String>, StudyError> {
        let dir = self.root.join(participant_id(participant)?);
        files::subfolders(&dir, "ses-")
    }

    /// The files of one session, classified by their names, sorted.
    pub fn session_files(
        &self,
        participant: &str,
        session: &str,
    ) -> Result<Vec<SessionFile>, StudyError> {
        let dir = self
            .root
            .join(participant_id(participant)?)
            .join(session_id(session)?);
        files::session_files(&dir)
    }

    /// Where the recording of `participant`'s imitation of `robot` in `session` goes
    /// (the session folder is created).
    pub fn recording_path(
        &self,
        participant: &str,
        session: &str,
        robot: &str,
    ) -> Result<PathBuf, StudyError> {
        let dir = self.session_dir(participant, session)?;
        Ok(dir.join(SessionFileKind::Recording.file_name(
            &participant_id(participant)?,
            &session_id(session)?,
            robot,
        )))
    }

    /// Where a mapping fitted on `participant`'s `robot` recording in `representation`
    /// with `method` goes (the session folder is created).
    pub fn mapping_path(
        &self,
        participant: &str,
        session: &str,
        robot: &str,
        representation: &str,
        method: &str,
    ) -> Result<PathBuf, StudyError> {
        let dir = self.session_dir(participant, session)?;
        let kind = SessionFileKind::Mapping {
            representation: representation.to_string(),
            method: method.to_string(),
        };
        Ok(dir.join(kind.file_name(&participant_id(participant)?, &session_id(session)?, robot)))
    }

    /// Writes the evaluation of one dataset (`*_eval.json` in the record's participant's
    /// session folder) and returns its path. `recording` is the file name of the
    /// recording it came from, in the same folder, if any.
    pub fn write_evaluation(
        &self,
        session: &str,
        evaluation: &Evaluation,
    ) -> Result<PathBuf, StudyError> {
        let r = &evaluation.record;
        let dir = self.session_dir(&r.participant, session)?;
        let kind = SessionFileKind::Evaluation {
            representation: r.representation.clone(),
        };
        let path = dir.join(kind.file_name(
            &participant_id(&r.participant)?,
            &session_id(session)?,
            &r.robot,
        ));
        tsv::write_atomic(&path, &evaluation.to_json())?;
        Ok(path)
    }

    /// Appends one trial to `trials.tsv` (created with its header when missing), as run
    /// 1 + the rows already there for the same participant, session, robot, condition
    /// and task; registers the participant. Errors: invalid ids, a name with a tab or
    /// line break, a non-finite score or time.
    pub fn append_trial(&self, trial: &TrialRecord, session: &str) -> Result<(), StudyError> {
        let p = participant_id(&trial.participant)?;
        let s = session_id(session)?;
        for v in [
            &trial.robot,
            &trial.condition,
            &trial.task,
            &trial.score_name,
        ] {
            tsv::check_cell(v)?;
        }
        if trial.robot.is_empty() || trial.condition.is_empty() {
            return Err(StudyError::InvalidValue(
                "a trial needs a robot and a condition".into(),
            ));
        }
        let finite = |x: f64, what: &str| {
            if x.is_finite() {
                Ok(())
            } else {
                Err(StudyError::InvalidValue(format!(
                    "trial of {p}: {what} is {x}, not a number"
                )))
            }
        };
        finite(trial.time_s, "the time")?;
        if let Some(v) = trial.score {
            finite(v, "the score")?;
        }
        self.add_participant(&p)?;
        let path = self.root.join(TRIALS);
        let table = Table::read_or_new(&path, &TRIAL_COLUMNS)?;
        let key = [
            ("participant_id", p.as_str()),
            ("session", s.as_str()),
            ("robot", trial.robot.as_str()),
            ("condition", trial.condition.as_str()),
            ("task", trial.task.as_str()),
        ];
        let run = 1 + table
            .rows
            .iter()
            .filter(|r| {
                let cells = table.cells(r);
                key.iter()
                    .all(|(k, v)| cells.get(k).unwrap_or_default() == *v)
            })
            .count();
        let run = run.to_string();
        let score = trial.score.map_or_else(|| tsv::NA.to_string(), tsv::num);
        let (hits, targets) = (trial.hits.to_string(), trial.targets.to_string());
        let time = tsv::num(trial.time_s);
        let line = table.padded(&[
            ("participant_id", &p),
            ("session", &s),
            ("run", &run),
            ("robot", &trial.robot),
            ("condition", &trial.condition),
            ("task", &trial.task),
            ("completed", if trial.completed { "true" } else { "false" }),
            ("score", &score),
            ("score_name", &trial.score_name),
            ("hits", &hits),
            ("targets", &targets),
            ("time_s", &time),
        ]);
        table.ensure_file(&path)?;
        tsv::append_line(&path, &line)
    }

    /// Appends one questionnaire answer to `questionnaires.tsv` (created with its header
    /// when missing). Errors: invalid ids, a participant not in `participants.tsv`, a
    /// NASA-TLX answer without a condition, a name with a tab or line break.
    pub fn append_questionnaire(&self, q: &QuestionnaireRecord) -> Result<(), StudyError> {
        let p = participant_id(&q.participant)?;
        let s = session_id(&q.session)?;
        if !self.has_participant(&p)? {
            return Err(StudyError::UnknownParticipant {
                root: self.root.clone(),
                participant: p,
            });
        }
        tsv::check_cell(&q.robot)?;
        if q.robot.is_empty() {
            return Err(StudyError::InvalidValue(
                "a questionnaire answer needs a robot".into(),
            ));
        }
        let condition = q.condition.clone().unwrap_or_else(|| tsv::NA.into());
        tsv::check_cell(&condition)?;
        let na = tsv::NA.to_string();
        let mut values: Vec<(&str, String)> = vec![
            ("participant_id", p),
            ("session", s),
            ("robot", q.robot.clone()),
            ("questionnaire", q.answer.name().to_string()),
        ];
        match &q.answer {
            Answer::NasaTlx(t) => {
                if q.condition.is_none() {
                    return Err(StudyError::InvalidValue(
                        "a NASA-TLX answer is about one condition: give it".into(),
                    ));
                }
                for (name, r) in TLX_SUBSCALES.iter().zip(t.ratings) {
                    values.push((name, tsv::num(r)));
                }
                let weights = t.weights.map_or(na.clone(), |w| {
                    w.iter().map(u32::to_string).collect::<Vec<_>>().join(",")
                });
                values.push(("weights", weights));
                values.push(("raw_tlx", tsv::num(t.raw())));
                values.push(("weighted_tlx", t.weighted().map_or(na, tsv::num)));
            }
            Answer::Preference { preferred } => {
                tsv::check_cell(preferred)?;
                values.push(("preferred", preferred.clone()));
            }
        }
        values.push(("condition", condition));
        let columns = questionnaire_columns();
        let path = self.root.join(QUESTIONNAIRES);
        let table = Table::read_or_new(&path, &columns)?;
        let pairs: Vec<(&str, &str)> = values.iter().map(|(k, v)| (*k, v.as_str())).collect();
        let line = table.padded(&pairs);
        table.ensure_file(&path)?;
        tsv::append_line(&path, &line)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids() {
        assert_eq!(participant_id("sub-01").unwrap(), "sub-01");
        assert_eq!(participant_id("7").unwrap(), "sub-07");
        assert_eq!(participant_id("sub-7").unwrap(), "sub-7");
        assert_eq!(participant_id("123").unwrap(), "sub-123");
        assert_eq!(session_id("ses-A2").unwrap(), "ses-A2");
        assert!(participant_id("sub-0_1").is_err());
        assert!(participant_id("").is_err());
        assert!(session_id("ses-").is_err());
    }
}
