//! Reading a whole study back for a report: the evaluations (recomputed from their
//! recordings where missing), the trials, the questionnaires and one imitation trace,
//! with every problem met on the way instead of a failure.

use std::path::{Path, PathBuf};

use bomi_core::analysis::{
    dataset_record, imitation_trace, Answer, DatasetRecord, ImitationTrace, QuestionnaireRecord,
    RecordSettings, Tlx, TrialRecord, TLX_SUBSCALES,
};
use bomi_core::body::Representation;

use super::check::Problem;
use super::files::{SessionFile, SessionFileKind};
use super::tsv::{Cells, Table};
use super::{
    participant_id, ParticipantRow, Study, StudyError, QUESTIONNAIRES, TRIALS, TRIAL_COLUMNS,
};
use crate::recording::read_recording;

/// The number of samples an imitation trace keeps at most.
const TRACE_POINTS: usize = 1500;

/// The contents of an `*_eval.json` file: one [`DatasetRecord`] and the recording it came
/// from.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    /// The file name of the recording, in the same session folder, if any.
    pub recording: Option<String>,
    /// The record.
    pub record: DatasetRecord,
}

/// The version of the evaluation file format (`"bomi_evaluation"`).
const EVALUATION_FORMAT: u64 = 1;

impl Evaluation {
    /// The file's JSON text.
    pub fn to_json(&self) -> String {
        let doc = serde_json::json!({
            "bomi_evaluation": EVALUATION_FORMAT,
            "recording": self.recording,
            "record": self.record,
        });
        let mut s = serde_json::to_string_pretty(&doc).expect("a record encodes as JSON");
        s.push('\n');
        s
    }

    /// Parses the file's JSON text. Errors: not JSON, no `"bomi_evaluation"` key, or a
    /// record that does not decode.
    pub fn from_json(text: &str) -> Result<Evaluation, String> {
        let doc: serde_json::Value = serde_json::from_str(text).map_err(|e| e.to_string())?;
        if doc
            .get("bomi_evaluation")
            .and_then(|v| v.as_u64())
            .is_none()
        {
            return Err("no \"bomi_evaluation\" key: not an evaluation file".into());
        }
        let record = serde_json::from_value(doc.get("record").cloned().unwrap_or_default())
            .map_err(|e| format!("the record: {e}"))?;
        let recording = doc
            .get("recording")
            .and_then(|v| v.as_str())
            .map(String::from);
        Ok(Evaluation { recording, record })
    }
}

/// What to do with a recording that has no evaluation: recompute it with these settings,
/// in these representations.
#[derive(Debug, Clone)]
pub struct Recompute {
    /// How the records are computed.
    pub settings: RecordSettings,
    /// The representations each recording is evaluated in.
    pub representations: Vec<Representation>,
    /// Write the recomputed evaluations into the study (so the next report reads them).
    pub write: bool,
}

/// One row of `trials.tsv`.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyTrial {
    /// The session.
    pub session: String,
    /// The run (1-based; training runs count up).
    pub run: u32,
    /// The trial.
    pub trial: TrialRecord,
}

/// A study read back ([`StudyData::load`]).
#[derive(Debug, Clone)]
pub struct StudyData {
    /// The participants.
    pub participants: Vec<ParticipantRow>,
    /// One record per participant × robot × representation (the latest session's when
    /// several sessions have one).
    pub records: Vec<DatasetRecord>,
    /// The trials of known participants with metrics.
    pub trials: Vec<StudyTrial>,
    /// The questionnaire answers of known participants.
    pub questionnaires: Vec<QuestionnaireRecord>,
    /// The commands and body variables of the first recording that reads (Fig. 3A–B).
    pub imitation: Option<ImitationTrace>,
    /// Everything missing or inconsistent, with what to do.
    pub problems: Vec<Problem>,
    /// The evaluations recomputed from recordings (their paths, written or not).
    pub recomputed: Vec<PathBuf>,
}

impl StudyData {
    /// Reads the study. Only an unreadable `participants.tsv` fails; every other problem
    /// (a missing recording, a bad row, an unknown participant, a trial without metrics)
    /// is recorded in [`StudyData::problems`] and the affected item left out.
    pub fn load(study: &Study, recompute: Option<&Recompute>) -> Result<StudyData, StudyError> {
        let participants = study.participants()?;
        let mut data = StudyData {
            participants,
            records: vec![],
            trials: vec![],
            questionnaires: vec![],
            imitation: None,
            problems: vec![],
            recomputed: vec![],
        };
        data.check_participant_rows(study);
        data.load_sessions(study, recompute);
        data.load_trials(study);
        data.load_questionnaires(study);
        Ok(data)
    }

    fn known(&self, id: &str) -> bool {
        self.participants.iter().any(|p| p.id == id)
    }

    fn problem(
        &mut self,
        study: &Study,
        path: &Path,
        line: Option<usize>,
        what: String,
        fix: String,
    ) {
        let file = path
            .strip_prefix(study.root())
            .unwrap_or(path)
            .to_path_buf();
        self.problems.push(Problem {
            file,
            line,
            what,
            fix,
        });
    }

    fn check_participant_rows(&mut self, study: &Study) {
        let path = study.root().join(super::PARTICIPANTS);
        let mut seen: Vec<String> = vec![];
        let rows: Vec<(usize, String)> = Table::read(&path)
            .map(|t| {
                t.rows
                    .iter()
                    .map(|r| (r.line, r.cells[0].clone()))
                    .collect()
            })
            .unwrap_or_default();
        for (line, id) in rows {
            if participant_id(&id).ok().as_deref() != Some(id.as_str()) {
                self.problem(
                    study,
                    &path,
                    Some(line),
                    format!("`{id}` is not a participant id"),
                    "write ids as sub-<letters and digits>, e.g. sub-01".into(),
                );
            } else if seen.contains(&id) {
                self.problem(
                    study,
                    &path,
                    Some(line),
                    format!("participant {id} is listed twice"),
                    "delete the second row".into(),
                );
            }
            seen.push(id);
        }
    }

    fn load_sessions(&mut self, study: &Study, recompute: Option<&Recompute>) {
        let root = study.root().to_path_buf();
        let folders = super::files::subfolders(&root, "sub-").unwrap_or_default();
        let unknown: Vec<&String> = folders.iter().filter(|f| !self.known(f)).collect();
        for f in unknown {
            self.problem(
                study,
                &root.join(f),
                None,
                format!("folder {f} has no row in participants.tsv, so the report leaves it out"),
                format!(
                    "add it: bomi study add {} --participant {f}",
                    root.display()
                ),
            );
        }
        let ids: Vec<String> = self.participants.iter().map(|p| p.id.clone()).collect();
        for id in ids {
            let sessions = study.sessions(&id).unwrap_or_default();
            if sessions.is_empty() {
                self.problem(
                    study,
                    &root.join(&id),
                    None,
                    format!("participant {id} has no session folder"),
                    format!(
                        "record or import their sessions into the study (bomi synth/import \
                         --study {} --participant {id}), or delete their row",
                        root.display()
                    ),
                );
            }
            for ses in sessions {
                let files = study.session_files(&id, &ses).unwrap_or_default();
                self.load_session(study, &id, &ses, &files, recompute);
            }
        }
    }

    fn load_session(
        &mut self,
        study: &Study,
        id: &str,
        session: &str,
        files: &[SessionFile],
        recompute: Option<&Recompute>,
    ) {
        let names: Vec<String> = files
            .iter()
            .filter_map(|f| f.path.file_name().map(|n| n.to_string_lossy().into_owned()))
            .collect();
        let mut evaluated: Vec<(String, String)> = vec![];
        for f in files {
            let SessionFileKind::Evaluation { .. } = f.kind else {
                continue;
            };
            let ev = std::fs::read_to_string(&f.path)
                .map_err(|e| e.to_string())
                .and_then(|t| Evaluation::from_json(&t));
            let ev = match ev {
                Ok(ev) => ev,
                Err(e) => {
                    self.problem(
                        study,
                        &f.path,
                        None,
                        format!("unreadable evaluation ({e}); the report leaves it out"),
                        "delete it: the report recomputes it from the recording".into(),
                    );
                    continue;
                }
            };
            if let Some(rec) = &ev.recording {
                if !names.contains(rec) {
                    self.problem(
                        study,
                        &f.path,
                        None,
                        format!(
                            "recording {rec} is referenced but missing from the session folder"
                        ),
                        "restore the recording from a backup, or re-import the take with \
                         bomi import --study; the evaluation's scores are still used"
                            .into(),
                    );
                }
            }
            if ev.record.participant != id {
                self.problem(
                    study,
                    &f.path,
                    None,
                    format!(
                        "the evaluation is of participant {}, but it sits in {id}'s folder; the report leaves it out",
                        ev.record.participant
                    ),
                    "move it into its participant's folder".into(),
                );
                continue;
            }
            evaluated.push((ev.record.robot.clone(), ev.record.representation.clone()));
            self.push_record(ev.record);
        }
        for f in files
            .iter()
            .filter(|f| f.kind == SessionFileKind::Recording)
        {
            self.use_recording(study, id, session, f, &evaluated, recompute);
        }
    }

    /// Adds a record, replacing one of an earlier session for the same participant,
    /// robot and representation.
    fn push_record(&mut self, record: DatasetRecord) {
        let same = |r: &DatasetRecord| {
            r.participant == record.participant
                && r.robot == record.robot
                && r.representation == record.representation
        };
        match self.records.iter_mut().find(|r| same(r)) {
            Some(r) => *r = record,
            None => self.records.push(record),
        }
    }

    /// Reads a recording when it is needed: for the imitation trace (the first one) and
    /// for the representations that have no evaluation.
    fn use_recording(
        &mut self,
        study: &Study,
        id: &str,
        session: &str,
        f: &SessionFile,
        evaluated: &[(String, String)],
        recompute: Option<&Recompute>,
    ) {
        let robot_entity = f.robot.clone().unwrap_or_default();
        let missing: Vec<Representation> = recompute
            .map(|r| {
                r.representations
                    .iter()
                    .copied()
                    .filter(|rep| {
                        !evaluated.iter().any(|(robot, name)| {
                            super::files::entity(robot) == robot_entity && name == rep.name()
                        })
                    })
                    .collect()
            })
            .unwrap_or_default();
        if missing.is_empty() && self.imitation.is_some() {
            return;
        }
        let rec = match read_recording(&f.path) {
            Ok(r) => r,
            Err(e) => {
                self.problem(
                    study,
                    &f.path,
                    None,
                    format!("unreadable recording ({e})"),
                    "try bomi recover on it, or re-import the take".into(),
                );
                return;
            }
        };
        let robot = rec
            .meta
            .robot
            .as_ref()
            .map(|r| r.name.clone())
            .unwrap_or(robot_entity);
        for rep in missing {
            let Some(r) = recompute else { break };
            let result = rec
                .to_dataset(rep, None)
                .map_err(|e| e.to_string())
                .and_then(|(ds, _)| {
                    dataset_record(id, &robot, rep, &ds, &r.settings).map_err(|e| e.to_string())
                });
            match result {
                Ok(fitted) => {
                    let name = f.path.file_name().map(|n| n.to_string_lossy().into_owned());
                    let ev = Evaluation {
                        recording: name,
                        record: fitted.record,
                    };
                    if r.write {
                        match study.write_evaluation(session, &ev) {
                            Ok(p) => self.recomputed.push(p),
                            Err(e) => self.problem(
                                study,
                                &f.path,
                                None,
                                format!("cannot store the recomputed evaluation: {e}"),
                                "check the folder's permissions".into(),
                            ),
                        }
                    } else {
                        self.recomputed.push(f.path.clone());
                    }
                    self.push_record(ev.record);
                }
                Err(e) => self.problem(
                    study,
                    &f.path,
                    None,
                    format!("cannot evaluate the recording in {}: {e}", rep.name()),
                    "check it with bomi inspect; it may lack a protocol or a segment".into(),
                ),
            }
        }
        if self.imitation.is_none() {
            if let Ok((ds, _)) = rec.to_dataset(Representation::TorsoHands, None) {
                let synergies = self
                    .records
                    .iter()
                    .find(|r| {
                        r.participant == id
                            && r.robot == robot
                            && r.representation == Representation::TorsoHands.name()
                    })
                    .map(|r| r.synergies.clone())
                    .unwrap_or_default();
                self.imitation = Some(imitation_trace(
                    id,
                    &robot,
                    Representation::TorsoHands.name(),
                    &ds,
                    &synergies,
                    TRACE_POINTS,
                ));
            }
        }
    }

    /// Flags rows with more or fewer cells than the header.
    fn check_widths(&mut self, study: &Study, path: &Path, table: &Table) {
        for row in table.rows.iter().filter(|r| r.width != table.header.len()) {
            self.problem(
                study,
                path,
                Some(row.line),
                format!(
                    "the row has {} cells but the header {}",
                    row.width,
                    table.header.len()
                ),
                "separate the cells with single tabs and write n/a for a missing value".into(),
            );
        }
    }

    /// Reads the table at `path` with `columns`, flagging rows of the wrong width; a table
    /// that cannot be read is a problem (the report then has no `what`) and gives `None`.
    fn read_table(
        &mut self,
        study: &Study,
        path: &Path,
        columns: &[&str],
        what: &str,
    ) -> Option<Table> {
        match Table::read_or_new(path, columns) {
            Ok(table) => {
                self.check_widths(study, path, &table);
                Some(table)
            }
            Err(e) => {
                self.problem(
                    study,
                    path,
                    None,
                    format!("{e}; the report has no {what}"),
                    format!("restore the header: {}", columns.join(" ")),
                );
                None
            }
        }
    }

    fn load_trials(&mut self, study: &Study) {
        let path = study.root().join(TRIALS);
        if !path.exists() {
            return;
        }
        let Some(table) = self.read_table(study, &path, &TRIAL_COLUMNS, "trials") else {
            return;
        };
        for row in &table.rows {
            let cells = table.cells(row);
            let participant = cells.get("participant_id").unwrap_or_default().to_string();
            match trial_from_row(&cells) {
                _ if !self.known(&participant) => self.problem(
                    study,
                    &path,
                    Some(row.line),
                    format!("trial of unknown participant `{participant}`; left out"),
                    format!(
                        "add the participant (bomi study add {} --participant {participant}) or fix the id",
                        study.root().display()
                    ),
                ),
                Ok(t) => self.trials.push(t),
                Err(why) => self.problem(
                    study,
                    &path,
                    Some(row.line),
                    format!("trial of {participant}: {why}; left out"),
                    "fill in the trial's metrics (completed, hits, targets, time_s) or delete the row".into(),
                ),
            }
        }
    }

    fn load_questionnaires(&mut self, study: &Study) {
        let path = study.root().join(QUESTIONNAIRES);
        if !path.exists() {
            return;
        }
        let columns = super::questionnaire_columns();
        let Some(table) = self.read_table(study, &path, &columns, "questionnaires") else {
            return;
        };
        for row in &table.rows {
            let cells = table.cells(row);
            let participant = cells.get("participant_id").unwrap_or_default().to_string();
            if !self.known(&participant) {
                self.problem(
                    study,
                    &path,
                    Some(row.line),
                    format!("questionnaire of unknown participant `{participant}`; left out"),
                    format!(
                        "add the participant (bomi study add {} --participant {participant}) or fix the id",
                        study.root().display()
                    ),
                );
                continue;
            }
            match questionnaire_from_row(&cells) {
                Ok((q, stale)) => {
                    if let Some(stale) = stale {
                        self.problem(
                            study,
                            &path,
                            Some(row.line),
                            stale,
                            "the report uses the ratings; correct or clear the score columns"
                                .into(),
                        );
                    }
                    self.questionnaires.push(q);
                }
                Err(why) => self.problem(
                    study,
                    &path,
                    Some(row.line),
                    format!("questionnaire of {participant}: {why}; left out"),
                    "correct the row (bomi study tlx checks an answer before it stores it)".into(),
                ),
            }
        }
    }
}

/// A number cell.
fn number(c: &Cells, name: &str) -> Result<Option<f64>, String> {
    c.get(name)
        .map(|v| {
            v.parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| format!("{name} `{v}` is not a number"))
        })
        .transpose()
}

/// A required cell.
fn required<'a>(c: &Cells<'a>, name: &str) -> Result<&'a str, String> {
    c.get(name).ok_or_else(|| format!("no {name}"))
}

fn trial_from_row(c: &Cells) -> Result<StudyTrial, String> {
    let count = |name: &str| -> Result<Option<usize>, String> {
        c.get(name)
            .map(|v| {
                v.parse()
                    .map_err(|_| format!("{name} `{v}` is not a count"))
            })
            .transpose()
    };
    let completed = c
        .get("completed")
        .map(|v| match v {
            "true" | "1" | "yes" => Ok(true),
            "false" | "0" | "no" => Ok(false),
            _ => Err(format!("completed `{v}` is neither true nor false")),
        })
        .transpose()?;
    let (hits, targets, time_s) = (count("hits")?, count("targets")?, number(c, "time_s")?);
    let (Some(completed), Some(hits), Some(targets), Some(time_s)) =
        (completed, hits, targets, time_s)
    else {
        return Err("no metrics (completed, hits, targets and time_s are needed)".into());
    };
    let run = match c.get("run") {
        Some(v) => v
            .parse()
            .map_err(|_| format!("run `{v}` is not a run number"))?,
        None => 1,
    };
    Ok(StudyTrial {
        session: required(c, "session")?.to_string(),
        run,
        trial: TrialRecord {
            participant: required(c, "participant_id")?.to_string(),
            robot: required(c, "robot")?.to_string(),
            condition: required(c, "condition")?.to_string(),
            task: c.get("task").unwrap_or_default().to_string(),
            completed,
            score: number(c, "score")?,
            score_name: c.get("score_name").unwrap_or_default().to_string(),
            hits,
            targets,
            time_s,
        },
    })
}

/// A questionnaire row, and a note when its stored scores disagree with its ratings.
fn questionnaire_from_row(c: &Cells) -> Result<(QuestionnaireRecord, Option<String>), String> {
    let kind = required(c, "questionnaire")?;
    let condition = c.get("condition").map(String::from);
    let mut stale = None;
    let answer = match kind {
        bomi_core::analysis::NASA_TLX => {
            let mut ratings = [0.0; 6];
            for (r, name) in ratings.iter_mut().zip(TLX_SUBSCALES) {
                *r = number(c, name)?.ok_or_else(|| format!("no {name} rating"))?;
            }
            let weights = c
                .get("weights")
                .map(|w| parse_weights(w).map_err(|e| format!("weights: {e}")))
                .transpose()?;
            let t = Tlx::new(ratings, weights).map_err(|e| e.to_string())?;
            if condition.is_none() {
                return Err("a NASA-TLX answer without a condition".into());
            }
            let close = |stored: Option<f64>, computed: Option<f64>| match (stored, computed) {
                (Some(s), Some(c)) => (s - c).abs() <= 1e-6 * c.abs().max(1.0),
                (None, _) => true,
                (Some(_), None) => false,
            };
            let (raw, weighted) = (number(c, "raw_tlx")?, number(c, "weighted_tlx")?);
            if !close(raw, Some(t.raw())) || !close(weighted, t.weighted()) {
                stale = Some(format!(
                    "the stored TLX scores ({}, {}) disagree with the ratings (raw {}, weighted {})",
                    raw.map_or("n/a".into(), |v| v.to_string()),
                    weighted.map_or("n/a".into(), |v| v.to_string()),
                    t.raw(),
                    t.weighted().map_or("n/a".into(), |v| v.to_string()),
                ));
            }
            Answer::NasaTlx(t)
        }
        bomi_core::analysis::PREFERENCE => Answer::Preference {
            preferred: required(c, "preferred")?.to_string(),
        },
        other => return Err(format!("unknown questionnaire `{other}`")),
    };
    Ok((
        QuestionnaireRecord {
            participant: required(c, "participant_id")?.to_string(),
            session: required(c, "session")?.to_string(),
            robot: required(c, "robot")?.to_string(),
            condition,
            answer,
        },
        stale,
    ))
}

/// NASA-TLX weights written `m,p,t,pe,e,f` (six whole numbers).
pub fn parse_weights(text: &str) -> Result<[u32; 6], String> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != 6 {
        return Err(format!(
            "`{text}`: six weights are needed, in the order {}",
            TLX_SUBSCALES.join(",")
        ));
    }
    let mut w = [0u32; 6];
    for (slot, p) in w.iter_mut().zip(parts) {
        *slot = p
            .parse()
            .map_err(|_| format!("`{p}` is not a whole number of comparisons won"))?;
    }
    Ok(w)
}
