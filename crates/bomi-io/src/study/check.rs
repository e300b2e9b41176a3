//! `bomi study check`: what is missing or inconsistent in a study, and what to do.

use std::fmt;
use std::path::PathBuf;

use super::{Study, StudyData, StudyError};

/// One thing wrong with a study.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Problem {
    /// The file or folder, relative to the study folder.
    pub file: PathBuf,
    /// The 1-based line of a table, when the problem is on one.
    pub line: Option<usize>,
    /// What is wrong.
    pub what: String,
    /// What to do about it.
    pub fix: String,
}

impl fmt::Display for Problem {
    /// `file[:line]: what — fix`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some(l) = self.line {
            write!(f, ":{l}")?;
        }
        write!(f, ": {} — {}", self.what, self.fix)
    }
}

/// Every problem of a study: participants without sessions or without a row, unreadable
/// or misplaced evaluations, recordings referenced but missing, trials without metrics or
/// of unknown participants, malformed questionnaire rows and answers of unknown
/// participants, stored TLX scores that disagree with their ratings. Nothing is
/// recomputed or written. Errors: the study's `participants.tsv` cannot be read.
pub fn check(study: &Study) -> Result<Vec<Problem>, StudyError> {
    Ok(StudyData::load(study, None)?.problems)
}
