//! The study report: a self-contained `report.html` with SVG figures, a `summary.json`
//! and a plain-text table for the terminal, laid out from a cohort's or a study's
//! [`DatasetRecord`]s (DESIGN.md §5, the paper's Figs. 2B, 2C, 3E and 4).
//!
//! Every number comes from [`bomi_core::analysis`] ([`method_scores`], [`gimbal_counts`],
//! [`relevant_segments`], [`mean_segments_used`], [`synergy_deviation`],
//! [`mean_abs_coefficients`]); this module only lays them out. The one statistic it forms
//! itself is the median line drawn through figure 6's dots (and the median column of the
//! table beside it).
//!
//! [`write_report`] writes, into a folder it creates:
//!
//! [`DatasetRecord`]: bomi_core::analysis::DatasetRecord
//! [`method_scores`]: bomi_core::analysis::method_scores
//! [`gimbal_counts`]: bomi_core::analysis::gimbal_counts
//! [`relevant_segments`]: bomi_core::analysis::relevant_segments
//! [`mean_segments_used`]: bomi_core::analysis::mean_segments_used
//! [`synergy_deviation`]: bomi_core::analysis::synergy_deviation
//! [`mean_abs_coefficients`]: bomi_core::analysis::mean_abs_coefficients
//! [`write_report`]: crate::report::write_report
//! [`TrialRecord`]: bomi_core::analysis::TrialRecord
//! [`trial_scores`]: bomi_core::analysis::trial_scores
//!
//! | file | what |
//! |---|---|
//! | `report.html` | one page, CSS and figures inline, readable offline and on its own |
//! | `fig1-r2-methods.svg` | R² per method, clean and noisy, per robot (Fig. 3E) |
//! | `fig2-gimbal-lock.svg` | datasets near gimbal lock per segment and representation (Fig. 2B) |
//! | `fig3-representations.svg` | R² of each representation per robot, synergy method (Fig. 2C) |
//! | `fig4-synergy-coefficients.svg` | mean \|synergy coefficient\| per DoF and body variable |
//! | `fig5-relevant-segments.svg` | body segments the reduced synergies use, per robot |
//! | `fig6-inter-subject-variability.svg` | each participant's distance to the median synergy |
//! | `fig7-teleoperation.svg` | closed-loop score per condition, per robot, and per training run when there are several (Fig. 4; only with trials) |
//! | `fig8-imitation.svg` | robot commands and body variables during one recording's imitation (Fig. 3A–B; only with a recording) |
//! | `fig9-questionnaires.svg` | NASA-TLX per condition and robot, and the preferred interfaces (Fig. 5; only with answers) |
//! | `summary.json` | settings, every score and count above, the statistics, the problems, and the records themselves |
//!
//! Under figures 1, 3, 6, 7 and 9 a statistics table compares the groups with the test
//! their design calls for ([`compare_groups`]: paired → Wilcoxon signed-rank with the
//! paired t-test, independent → Mann–Whitney U with Welch's t-test), effect sizes,
//! p-values and Holm's adjustment over the table; the reason is stated under the table.
//! A report of a study folder ([`write_study_report`]) also lists the study's problems.
//!
//! [`compare_groups`]: bomi_core::analysis::compare_groups
//!
//! Choices made where the brief is silent:
//! * the *primary* representation — figures 1, 4 and 6 and the terminal table — is
//!   `torso-hands` when the records have it, else the first representation met;
//! * figure 5 counts body segments in `full-angles` when present (its variables are the
//!   9 segments of the chain, so "segments used" means body segments), else in the primary
//!   representation;
//! * figure 3 compares representations with the `synergy` method when present, else the
//!   first method met;
//! * robots, representations and methods appear in the order the records first name them;
//! * R² axes run from 0 (or lower, when a bar or whisker goes negative) to 1 and are cut at
//!   −1: a bar whose mean is below −1 reaches the bottom edge and has its mean printed on
//!   it, and the caption says so. Whiskers are cut at the axis limits;
//! * figure 7 and its table show [`TrialRecord`]s when there are any: per robot, each
//!   condition's score (the task's main metric, lower is better) as mean ± sd over the
//!   trials with a score ([`trial_scores`]) and the share completed;
//! * figure numbers are fixed (a figure without data is left out, the others keep their
//!   numbers); the comparisons' reference is `synergy-reduced` when present (the
//!   interface the paper recommends), else the first method or condition;
//! * no records, trials, answers or trace writes a `report.html` that says there is
//!   nothing to show, a `summary.json` with empty lists, and no figure.

mod figures;
mod html;
mod statistics;
mod study_figures;
mod summary;

use std::path::{Path, PathBuf};

use bomi_core::analysis::{
    gimbal_counts, method_scores, select, trial_scores, DatasetRecord, ImitationTrace, MethodScore,
    QuestionnaireRecord, TrialRecord, TrialScore,
};
use thiserror::Error;

use crate::study::{Problem, StudyData};

pub use summary::summary_table;

/// What a report shows besides the records: its title, the run's settings and notes.
#[derive(Debug, Clone)]
pub struct ReportInput<'a> {
    /// The report's title (the HTML `<h1>`).
    pub title: String,
    /// One line under the title, e.g. "10 synthetic participants × 4 robots, seed 0".
    pub subtitle: String,
    /// One record per participant × robot × representation.
    pub records: &'a [DatasetRecord],
    /// Closed-loop trials, one per participant × robot × condition (may be empty).
    pub trials: &'a [TrialRecord],
    /// Settings shown as a two-column table (CV scheme, noise, bomi version, elapsed
    /// time, …), in the given order.
    pub settings: Vec<(String, String)>,
    /// Free-text notes, one paragraph each, shown at the end of the report.
    pub notes: Vec<String>,
    /// What a study folder adds (runs, questionnaires, the imitation trace, problems).
    pub study: StudyParts<'a>,
}

/// What a study folder adds to a report ([`ReportInput::study`]); all empty by default.
#[derive(Debug, Clone, Copy, Default)]
pub struct StudyParts<'a> {
    /// The run (1-based) of each of [`ReportInput::trials`], in the same order; empty
    /// when every trial is a first run.
    pub runs: &'a [u32],
    /// The questionnaire answers (NASA-TLX, preferences; figure 9).
    pub questionnaires: &'a [QuestionnaireRecord],
    /// The commands and body variables of one recording (figure 8).
    pub imitation: Option<&'a ImitationTrace>,
    /// The study's problems, listed in the report's "Problems" section.
    pub problems: &'a [Problem],
    /// Whether the report is of a study folder: its "Problems" section is shown even when
    /// there are none.
    pub from_study: bool,
}

/// The title, subtitle, settings and notes of a study's report ([`write_study_report`]).
#[derive(Debug, Clone, Default)]
pub struct ReportText {
    /// See [`ReportInput::title`].
    pub title: String,
    /// See [`ReportInput::subtitle`].
    pub subtitle: String,
    /// See [`ReportInput::settings`].
    pub settings: Vec<(String, String)>,
    /// See [`ReportInput::notes`].
    pub notes: Vec<String>,
}

/// Writes the report of a study read back with [`StudyData::load`] (see
/// [`write_report`]): its records, trials with their runs, questionnaires, imitation trace
/// and problems.
pub fn write_study_report(
    dir: &Path,
    data: &StudyData,
    text: ReportText,
) -> Result<ReportFiles, ReportError> {
    let trials: Vec<TrialRecord> = data.trials.iter().map(|t| t.trial.clone()).collect();
    let runs: Vec<u32> = data.trials.iter().map(|t| t.run).collect();
    let input = ReportInput {
        title: text.title,
        subtitle: text.subtitle,
        records: &data.records,
        trials: &trials,
        settings: text.settings,
        notes: text.notes,
        study: StudyParts {
            runs: &runs,
            questionnaires: &data.questionnaires,
            imitation: data.imitation.as_ref(),
            problems: &data.problems,
            from_study: true,
        },
    };
    write_report(dir, &input)
}

/// One figure that [`write_report`] wrote.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FigureFile {
    /// The figure's number in the report (1-based).
    pub number: usize,
    /// The SVG file.
    pub path: PathBuf,
    /// The figure's title.
    pub title: String,
    /// The caption under the figure in `report.html`: what it shows and how its numbers
    /// were computed (plain text; the HTML escapes `&`, `<` and `>`).
    pub caption: String,
}

/// The paths [`write_report`] wrote.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ReportFiles {
    /// The report folder.
    pub dir: PathBuf,
    /// `report.html`.
    pub html: PathBuf,
    /// `summary.json`.
    pub summary: PathBuf,
    /// One SVG file per figure, in figure order (none for an empty record list).
    pub figures: Vec<FigureFile>,
}

impl ReportFiles {
    /// Every file written: the HTML, the summary, then the figures.
    pub fn paths(&self) -> Vec<&Path> {
        let mut out = vec![self.html.as_path(), self.summary.as_path()];
        out.extend(self.figures.iter().map(|f| f.path.as_path()));
        out
    }
}

/// Why a report could not be written.
#[derive(Debug, Error)]
pub enum ReportError {
    /// Creating the folder or writing a file failed.
    #[error("{}: cannot {action}: {source}", .path.display())]
    Io {
        /// The folder or file.
        path: PathBuf,
        /// What was being done (`create the folder`, `write the file`).
        action: &'static str,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// Plotting a figure failed.
    #[error("cannot draw figure {figure}: {message}")]
    Figure {
        /// The figure's file name.
        figure: String,
        /// What the plotting library reported.
        message: String,
    },
    /// Encoding `summary.json` failed.
    #[error("{}: cannot encode the summary: {source}", .path.display())]
    Json {
        /// `summary.json`.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: serde_json::Error,
    },
}

/// Writes the report for `input` into `dir` (created with its parents if missing):
/// `report.html`, one SVG file per figure and `summary.json`. Existing files of the same
/// names are replaced.
pub fn write_report(dir: &Path, input: &ReportInput) -> Result<ReportFiles, ReportError> {
    std::fs::create_dir_all(dir).map_err(|source| ReportError::Io {
        path: dir.to_path_buf(),
        action: "create the folder",
        source,
    })?;
    let view = View::new(input.records, input.trials).with_study(&input.study);
    let figures = figures::all(&view)?;
    let mut written = Vec::with_capacity(figures.len());
    for f in &figures {
        let path = dir.join(f.file);
        write(&path, f.svg.as_bytes())?;
        written.push(FigureFile {
            number: f.number,
            path,
            title: f.title.clone(),
            caption: f.caption.clone(),
        });
    }
    let summary_path = dir.join("summary.json");
    let text = summary::json(input, &view)
        .and_then(|doc| serde_json::to_string_pretty(&doc))
        .map_err(|source| ReportError::Json {
            path: summary_path.clone(),
            source,
        })?;
    write(&summary_path, text.as_bytes())?;
    let html_path = dir.join("report.html");
    write(&html_path, html::page(input, &view, &figures).as_bytes())?;
    Ok(ReportFiles {
        dir: dir.to_path_buf(),
        html: html_path,
        summary: summary_path,
        figures: written,
    })
}

fn write(path: &Path, bytes: &[u8]) -> Result<(), ReportError> {
    std::fs::write(path, bytes).map_err(|source| ReportError::Io {
        path: path.to_path_buf(),
        action: "write the file",
        source,
    })
}

/// The name of the representation preferred for single-representation views.
const PRIMARY: &str = "torso-hands";
/// The representation whose variables are the body segments of the chain.
const SEGMENTS: &str = "full-angles";
/// The method figure 3 compares representations with.
const SYNERGY: &str = "synergy";

/// The records with the names they use, in order of first appearance, and the choices of
/// representation and method the figures and tables share.
pub(crate) struct View<'a> {
    pub records: &'a [DatasetRecord],
    pub robots: Vec<&'a str>,
    pub representations: Vec<&'a str>,
    pub methods: Vec<&'a str>,
    /// The representation of figures 1, 4 and 6 and the terminal table.
    pub primary: &'a str,
    /// The representation of figure 5.
    pub segment_rep: &'a str,
    /// The method of figure 3.
    pub synergy: &'a str,
    /// The closed-loop trials.
    pub trials: &'a [TrialRecord],
    /// The robots of the trials, in order of first appearance.
    pub trial_robots: Vec<&'a str>,
    /// The run of each trial (empty: all first runs).
    pub runs: &'a [u32],
    /// The questionnaire answers.
    pub questionnaires: &'a [QuestionnaireRecord],
    /// The imitation trace.
    pub imitation: Option<&'a ImitationTrace>,
}

/// One robot's closed-loop scores ([`trial_scores`]).
pub(crate) struct TrialRow<'a> {
    pub robot: &'a str,
    /// What the score is (the first trial's `score_name`).
    pub score_name: &'a str,
    /// Participants with trials.
    pub participants: usize,
    pub scores: Vec<TrialScore>,
}

/// One representation's gimbal-lock counts ([`gimbal_counts`]).
pub(crate) struct GimbalRow<'a> {
    pub representation: &'a str,
    /// Datasets near lock per Euler-triple label.
    pub per_label: Vec<(String, usize)>,
    /// Datasets near lock in any triple.
    pub near: usize,
    /// Datasets of the representation.
    pub datasets: usize,
}

fn push_new<'a>(list: &mut Vec<&'a str>, name: &'a str) {
    if !list.contains(&name) {
        list.push(name);
    }
}

impl<'a> View<'a> {
    pub fn new(records: &'a [DatasetRecord], trials: &'a [TrialRecord]) -> View<'a> {
        let mut trial_robots = vec![];
        for t in trials {
            push_new(&mut trial_robots, t.robot.as_str());
        }
        let (mut robots, mut representations, mut methods) = (vec![], vec![], vec![]);
        for r in records {
            push_new(&mut robots, r.robot.as_str());
            push_new(&mut representations, r.representation.as_str());
            for c in &r.cells {
                push_new(&mut methods, c.method.as_str());
            }
        }
        let pick = |list: &[&'a str], want: &str, fallback: &'a str| -> &'a str {
            list.iter()
                .copied()
                .find(|n| *n == want)
                .or_else(|| list.first().copied())
                .unwrap_or(fallback)
        };
        let primary = pick(&representations, PRIMARY, "");
        let segment_rep = representations
            .iter()
            .copied()
            .find(|n| *n == SEGMENTS)
            .unwrap_or(primary);
        let synergy = pick(&methods, SYNERGY, "");
        View {
            records,
            robots,
            representations,
            methods,
            primary,
            segment_rep,
            synergy,
            trials,
            trial_robots,
            runs: &[],
            questionnaires: &[],
            imitation: None,
        }
    }

    /// The view with a study's runs, questionnaires and imitation trace.
    pub fn with_study(self, study: &StudyParts<'a>) -> View<'a> {
        View {
            runs: study.runs,
            questionnaires: study.questionnaires,
            imitation: study.imitation,
            ..self
        }
    }

    /// The run of trial `i` (1 when unknown).
    pub fn run(&self, i: usize) -> u32 {
        self.runs.get(i).copied().unwrap_or(1)
    }

    /// The largest run number of the trials.
    pub fn max_run(&self) -> u32 {
        (0..self.trials.len())
            .map(|i| self.run(i))
            .max()
            .unwrap_or(0)
    }

    /// The robots of the questionnaires, in order of first appearance.
    pub fn questionnaire_robots(&self) -> Vec<&'a str> {
        let mut out = vec![];
        for q in self.questionnaires {
            push_new(&mut out, q.robot.as_str());
        }
        out
    }

    /// Whether there is nothing at all to show.
    pub fn is_blank(&self) -> bool {
        self.is_empty()
            && self.trials.is_empty()
            && self.questionnaires.is_empty()
            && self.imitation.is_none()
    }

    /// The closed-loop scores per robot, in robot order.
    pub fn trial_rows(&self) -> Vec<TrialRow<'a>> {
        self.trial_robots
            .iter()
            .map(|&robot| {
                let mine = self.trials.iter().filter(|t| t.robot == robot);
                let mut participants: Vec<&str> =
                    mine.clone().map(|t| t.participant.as_str()).collect();
                participants.sort_unstable();
                participants.dedup();
                TrialRow {
                    robot,
                    score_name: mine.clone().next().map_or("", |t| t.score_name.as_str()),
                    participants: participants.len(),
                    scores: trial_scores(self.trials, robot),
                }
            })
            .collect()
    }

    pub fn is_empty(&self) -> bool {
        self.records.is_empty()
    }

    /// The records of `robot` (all robots for `None`) in `representation`.
    pub fn select(&self, robot: Option<&str>, representation: &str) -> Vec<&'a DatasetRecord> {
        select(self.records, robot, representation)
    }

    /// Every method's scores over the records of `robot` in `representation`.
    pub fn scores(&self, robot: Option<&str>, representation: &str) -> Vec<MethodScore> {
        method_scores(&self.select(robot, representation))
    }

    /// The DoF names of `robot` (from its first record's cells, else its synergies).
    pub fn dofs(&self, robot: &str) -> Vec<&'a str> {
        let Some(r) = self.records.iter().find(|r| r.robot == robot) else {
            return vec![];
        };
        match r.cells.first() {
            Some(c) => c.dofs.iter().map(String::as_str).collect(),
            None => r.synergies.iter().map(|s| s.dof.as_str()).collect(),
        }
    }

    /// Gimbal lock per representation, in representation order.
    pub fn gimbal(&self) -> Vec<GimbalRow<'a>> {
        self.representations
            .iter()
            .map(|rep| {
                let recs = self.select(None, rep);
                let (per_label, near) = gimbal_counts(&recs);
                GimbalRow {
                    representation: rep,
                    per_label,
                    near,
                    datasets: recs.len(),
                }
            })
            .collect()
    }

    /// The Euler-triple labels of `rows`, in order of first appearance.
    pub fn gimbal_labels<'r>(rows: &'r [GimbalRow]) -> Vec<&'r str> {
        let mut labels: Vec<&str> = vec![];
        for row in rows {
            for (l, _) in &row.per_label {
                push_new(&mut labels, l.as_str());
            }
        }
        labels
    }

    /// Whether any record has a noisy score.
    pub fn has_noisy(&self) -> bool {
        self.records
            .iter()
            .any(|r| r.cells.iter().any(|c| c.noisy.is_some()))
    }
}

/// `x` with 3 decimals (`minus` as the minus sign; "n/a" when not finite; never "-0.000").
pub(crate) fn fmt3(x: f64, minus: &str) -> String {
    fmt_dec(x, 3, minus)
}

/// `x` with `decimals` decimals (see [`fmt3`]).
pub(crate) fn fmt_dec(x: f64, decimals: usize, minus: &str) -> String {
    if !x.is_finite() {
        return "n/a".into();
    }
    let s = format!("{:.*}", decimals, x);
    match s.strip_prefix('-') {
        Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.to_string(),
        Some(rest) => format!("{minus}{rest}"),
        None => s,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn number_format() {
        assert_eq!(fmt3(0.61234, "-"), "0.612");
        assert_eq!(fmt3(-0.0001, "−"), "0.000");
        assert_eq!(fmt3(-1.5, "−"), "−1.500");
        assert_eq!(fmt3(f64::NAN, "-"), "n/a");
        assert_eq!(fmt_dec(2.0, 1, "-"), "2.0");
    }

    #[test]
    fn empty_view() {
        let v = View::new(&[], &[]);
        assert!(v.is_empty());
        assert_eq!(v.primary, "");
        assert!(v.robots.is_empty());
    }
}
