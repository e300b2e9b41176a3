//! `bomi study`: create a study folder, register participants, list and check it, and
//! enter questionnaire answers.

use std::path::{Path, PathBuf};

use anyhow::{anyhow, Result};
use bomi_core::analysis::{Answer, QuestionnaireRecord, Tlx};
use bomi_io::study::{
    check, parse_weights, participant_id, session_id, SessionFileKind, Study, DEFAULT_SESSION,
    TRIALS,
};
use clap::{Args, Subcommand};

use crate::exit::BadInput;

/// Arguments of `bomi study`.
#[derive(Debug, Args)]
pub struct StudyArgs {
    /// What to do with the study.
    #[command(subcommand)]
    pub command: StudyCommand,
}

/// The `bomi study` subcommands.
#[derive(Debug, Subcommand)]
pub enum StudyCommand {
    /// Create a study folder (participants.tsv, dataset_description.json); an existing
    /// study is left as it is.
    Init {
        /// The study folder.
        dir: PathBuf,
    },
    /// Register a participant, with attributes (`--attr age=31 --attr sex=F`).
    Add {
        /// The study folder.
        dir: PathBuf,
        /// Participant id, `sub-01` (or `01`).
        #[arg(long)]
        participant: String,
        /// An attribute as `name=value` (a column of participants.tsv); repeatable.
        #[arg(long = "attr", value_name = "NAME=VALUE")]
        attrs: Vec<String>,
    },
    /// List the participants, their sessions and files, the trials and questionnaires.
    List {
        /// The study folder.
        dir: PathBuf,
    },
    /// Find missing or inconsistent files and say what to do (exit 0: clean, 1: problems).
    Check {
        /// The study folder.
        dir: PathBuf,
    },
    /// Enter a NASA-TLX answer (six ratings 0–100, optional pairwise weights).
    Tlx(TlxArgs),
    /// Enter which interface (condition) a participant preferred for a robot.
    Preference {
        /// The study folder.
        dir: PathBuf,
        /// The question's target.
        #[command(flatten)]
        who: Respondent,
        /// The preferred condition (`synergy-reduced`, `remote`, …).
        #[arg(long)]
        preferred: String,
    },
}

/// Who answered, about what.
#[derive(Debug, Args)]
pub struct Respondent {
    /// Participant id (must be registered).
    #[arg(long)]
    pub participant: String,
    /// Session id.
    #[arg(long, default_value = DEFAULT_SESSION)]
    pub session: String,
    /// The robot the answer is about.
    #[arg(long)]
    pub robot: String,
}

/// Arguments of `bomi study tlx`.
#[derive(Debug, Args)]
pub struct TlxArgs {
    /// The study folder.
    pub dir: PathBuf,
    /// Who answered.
    #[command(flatten)]
    pub who: Respondent,
    /// The condition the answer is about (`synergy-reduced`, `remote`, …).
    #[arg(long)]
    pub condition: String,
    /// Mental demand, 0–100.
    #[arg(long)]
    pub mental: f64,
    /// Physical demand, 0–100.
    #[arg(long)]
    pub physical: f64,
    /// Temporal demand, 0–100.
    #[arg(long)]
    pub temporal: f64,
    /// Performance, 0 (good) – 100 (poor).
    #[arg(long)]
    pub performance: f64,
    /// Effort, 0–100.
    #[arg(long)]
    pub effort: f64,
    /// Frustration, 0–100.
    #[arg(long)]
    pub frustration: f64,
    /// Weights from the 15 pairwise comparisons, in the order mental, physical, temporal,
    /// performance, effort, frustration (each 0–5, summing to 15), e.g. `5,0,3,2,4,1`.
    #[arg(long, value_name = "M,P,T,PE,E,F")]
    pub weights: Option<String>,
}

/// Where `bomi synth`, `bomi import` and `bomi simulate` write into a study.
#[derive(Debug, Args)]
pub struct StudyTarget {
    /// Write into this study folder (created if missing) under the participant's session.
    #[arg(long, value_name = "DIR")]
    pub study: Option<PathBuf>,
    /// The session in the study.
    #[arg(long, default_value = DEFAULT_SESSION, requires = "study")]
    pub session: String,
}

impl StudyTarget {
    /// The study, created when missing, and the session id; `None` without `--study`.
    pub fn open(&self) -> Result<Option<(Study, String)>> {
        let Some(dir) = &self.study else {
            return Ok(None);
        };
        let session = session_id(&self.session).map_err(|e| BadInput(format!("--session: {e}")))?;
        Ok(Some((Study::create(dir)?, session)))
    }
}

/// An open study, or bad input naming the folder.
fn open(dir: &Path) -> Result<Study> {
    Study::open(dir).map_err(|e| BadInput(e.to_string()).into())
}

/// A participant id from a flag, or bad input.
fn participant(value: &str) -> Result<String> {
    participant_id(value).map_err(|e| BadInput(format!("--participant: {e}")).into())
}

/// Runs the subcommand.
pub fn run(args: StudyArgs) -> Result<()> {
    match args.command {
        StudyCommand::Init { dir } => {
            let existed = Study::open(&dir).is_ok();
            Study::create(&dir)?;
            if existed {
                println!("{} is already a study: left as it is", dir.display());
            } else {
                println!(
                    "study created in {}: add participants with `bomi study add {} --participant sub-01`",
                    dir.display(),
                    dir.display()
                );
            }
            Ok(())
        }
        StudyCommand::Add {
            dir,
            participant: p,
            attrs,
        } => {
            let study = open(&dir)?;
            let id = participant(&p)?;
            let attrs = attrs
                .iter()
                .map(|a| match a.split_once('=') {
                    Some((k, v)) if !k.trim().is_empty() => {
                        Ok((k.trim().to_string(), v.trim().to_string()))
                    }
                    _ => Err(BadInput(format!("--attr `{a}`: write it as NAME=VALUE"))),
                })
                .collect::<Result<Vec<_>, _>>()?;
            study
                .add_participant_with(&id, &attrs)
                .map_err(|e| BadInput(e.to_string()))?;
            println!("{id} registered in {}", dir.display());
            Ok(())
        }
        StudyCommand::List { dir } => list(&open(&dir)?),
        StudyCommand::Check { dir } => {
            let study = open(&dir)?;
            let problems = check(&study)?;
            if problems.is_empty() {
                println!("{}: no problems found", dir.display());
                return Ok(());
            }
            for p in &problems {
                println!("{p}");
            }
            Err(anyhow!(
                "{}: {} problem(s) found",
                dir.display(),
                problems.len()
            ))
        }
        StudyCommand::Tlx(a) => tlx(a),
        StudyCommand::Preference {
            dir,
            who,
            preferred,
        } => {
            let answer = Answer::Preference { preferred };
            append(&dir, &who, None, answer)
        }
    }
}

/// Checks and stores a NASA-TLX answer.
fn tlx(a: TlxArgs) -> Result<()> {
    let weights = a
        .weights
        .as_deref()
        .map(|w| parse_weights(w).map_err(|e| BadInput(format!("--weights {e}"))))
        .transpose()?;
    let ratings = [
        a.mental,
        a.physical,
        a.temporal,
        a.performance,
        a.effort,
        a.frustration,
    ];
    let t = Tlx::new(ratings, weights).map_err(|e| BadInput(e.to_string()))?;
    let summary = match t.weighted() {
        Some(w) => format!("raw TLX {:.1}, weighted {w:.1}", t.raw()),
        None => format!("raw TLX {:.1}", t.raw()),
    };
    append(&a.dir, &a.who, Some(a.condition), Answer::NasaTlx(t))?;
    println!("{summary}");
    Ok(())
}

/// Appends one answer to the study's questionnaires.tsv.
fn append(dir: &Path, who: &Respondent, condition: Option<String>, answer: Answer) -> Result<()> {
    let study = open(dir)?;
    let q = QuestionnaireRecord {
        participant: participant(&who.participant)?,
        session: session_id(&who.session).map_err(|e| BadInput(format!("--session: {e}")))?,
        robot: who.robot.clone(),
        condition,
        answer,
    };
    study
        .append_questionnaire(&q)
        .map_err(|e| BadInput(e.to_string()))?;
    println!(
        "{} answer of {} ({}, {}) stored in {}",
        q.answer.name(),
        q.participant,
        q.robot,
        q.condition.as_deref().unwrap_or("all conditions"),
        dir.join(bomi_io::study::QUESTIONNAIRES).display()
    );
    Ok(())
}

/// Prints the study's contents.
fn list(study: &Study) -> Result<()> {
    let participants = study.participants()?;
    println!(
        "{}: {} participant(s)",
        study.root().display(),
        participants.len()
    );
    for p in &participants {
        let attrs: Vec<String> = p
            .attributes
            .iter()
            .filter(|(_, v)| v != "n/a")
            .map(|(k, v)| format!("{k}={v}"))
            .collect();
        println!(
            "{}{}",
            p.id,
            if attrs.is_empty() {
                String::new()
            } else {
                format!(" ({})", attrs.join(", "))
            }
        );
        for ses in study.sessions(&p.id)? {
            let files = study.session_files(&p.id, &ses)?;
            let count = |pred: &dyn Fn(&SessionFileKind) -> bool| {
                files.iter().filter(|f| pred(&f.kind)).count()
            };
            let mut robots: Vec<&str> = files.iter().filter_map(|f| f.robot.as_deref()).collect();
            robots.dedup();
            println!(
                "  {ses}: {} recording(s), {} mapping(s), {} evaluation(s), {} other file(s){}",
                count(&|k| *k == SessionFileKind::Recording),
                count(&|k| matches!(k, SessionFileKind::Mapping { .. })),
                count(&|k| matches!(k, SessionFileKind::Evaluation { .. })),
                count(&|k| *k == SessionFileKind::Other),
                if robots.is_empty() {
                    String::new()
                } else {
                    format!("; robots: {}", robots.join(", "))
                }
            );
        }
    }
    let rows = |name: &str| {
        std::fs::read_to_string(study.root().join(name))
            .map(|t| t.lines().skip(1).filter(|l| !l.trim().is_empty()).count())
            .unwrap_or(0)
    };
    println!(
        "{} trial(s) in {TRIALS}, {} answer(s) in {}",
        rows(TRIALS),
        rows(bomi_io::study::QUESTIONNAIRES),
        bomi_io::study::QUESTIONNAIRES
    );
    Ok(())
}
