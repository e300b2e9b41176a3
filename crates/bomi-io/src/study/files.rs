//! The names of a session's files: `sub-XX_ses-YY_robot-R[_rep-P][_method-M]_<suffix>`.

use std::path::{Path, PathBuf};

use super::StudyError;

/// What a session file is, by its name's suffix.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum SessionFileKind {
    /// `*_imitation.mcap`: the recording of the imitation protocol.
    Recording,
    /// `*_rep-P_method-M_mapping.json`: a mapping fitted on the recording.
    Mapping {
        /// The representation (the `rep` entity).
        representation: String,
        /// The method (the `method` entity).
        method: String,
    },
    /// `*_rep-P_eval.json`: an evaluation ([`Evaluation`](super::Evaluation)).
    Evaluation {
        /// The representation (the `rep` entity).
        representation: String,
    },
    /// Anything else (kept, listed, not read).
    Other,
}

/// A value as a file-name entity: characters other than letters, digits and `-` become `-`.
pub(crate) fn entity(value: &str) -> String {
    value
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' {
                c
            } else {
                '-'
            }
        })
        .collect()
}

/// `sub-XX_ses-YY_robot-R`: the part every file of one robot in one session shares.
pub fn file_stem(participant: &str, session: &str, robot: &str) -> String {
    format!("{participant}_{session}_robot-{}", entity(robot))
}

impl SessionFileKind {
    /// The file name of this kind for a participant, session and robot.
    pub fn file_name(&self, participant: &str, session: &str, robot: &str) -> String {
        let stem = file_stem(participant, session, robot);
        match self {
            SessionFileKind::Recording => format!("{stem}_imitation.mcap"),
            SessionFileKind::Mapping {
                representation,
                method,
            } => format!(
                "{stem}_rep-{}_method-{}_mapping.json",
                entity(representation),
                entity(method)
            ),
            SessionFileKind::Evaluation { representation } => {
                format!("{stem}_rep-{}_eval.json", entity(representation))
            }
            SessionFileKind::Other => stem,
        }
    }
}

/// One file of a session folder.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SessionFile {
    /// The file.
    pub path: PathBuf,
    /// The `robot` entity of its name (`None` for a name without one).
    pub robot: Option<String>,
    /// What it is.
    pub kind: SessionFileKind,
}

impl SessionFile {
    /// Classifies a file by its name.
    pub fn from_path(path: &Path) -> SessionFile {
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let parts: Vec<&str> = name.split('_').collect();
        let get = |key: &str| {
            parts
                .iter()
                .find_map(|p| p.strip_prefix(key).and_then(|v| v.strip_prefix('-')))
                .map(String::from)
        };
        let robot = get("robot");
        let kind = match (parts.last().copied(), get("rep"), get("method")) {
            (Some("imitation.mcap"), _, _) => SessionFileKind::Recording,
            (Some("mapping.json"), Some(representation), Some(method)) => {
                SessionFileKind::Mapping {
                    representation,
                    method,
                }
            }
            (Some("eval.json"), Some(representation), _) => {
                SessionFileKind::Evaluation { representation }
            }
            _ => SessionFileKind::Other,
        };
        SessionFile {
            path: path.to_path_buf(),
            robot,
            kind,
        }
    }
}

/// The names of the subfolders of `dir` that start with `prefix`, sorted; none when
/// `dir` does not exist.
pub(crate) fn subfolders(dir: &Path, prefix: &str) -> Result<Vec<String>, StudyError> {
    if !dir.is_dir() {
        return Ok(vec![]);
    }
    let mut out = vec![];
    for e in std::fs::read_dir(dir).map_err(|e| StudyError::io(dir, "list the folder", e))? {
        let e = e.map_err(|e| StudyError::io(dir, "list the folder", e))?;
        let name = e.file_name().to_string_lossy().into_owned();
        if name.starts_with(prefix) && e.path().is_dir() {
            out.push(name);
        }
    }
    out.sort();
    Ok(out)
}

/// The files of a session folder (not hidden ones), classified, sorted by name.
pub(crate) fn session_files(dir: &Path) -> Result<Vec<SessionFile>, StudyError> {
    if !dir.is_dir() {
        return Ok(vec![]);
    }
    let mut out = vec![];
    for e in std::fs::read_dir(dir).map_err(|e| StudyError::io(dir, "list the folder", e))? {
        let e = e.map_err(|e| StudyError::io(dir, "list the folder", e))?;
        let path = e.path();
        let hidden = e.file_name().to_string_lossy().starts_with('.');
        if path.is_file() && !hidden {
            out.push(SessionFile::from_path(&path));
        }
    }
    out.sort_by(|a, b| a.path.cmp(&b.path));
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        let kinds = [
            SessionFileKind::Recording,
            SessionFileKind::Mapping {
                representation: "torso-hands".into(),
                method: "synergy-reduced".into(),
            },
            SessionFileKind::Evaluation {
                representation: "full-angles".into(),
            },
        ];
        for k in kinds {
            let name = k.file_name("sub-01", "ses-01", "fixed-wing-2");
            let f = SessionFile::from_path(Path::new(&name));
            assert_eq!(f.kind, k, "{name}");
            assert_eq!(f.robot.as_deref(), Some("fixed-wing-2"));
        }
        assert_eq!(
            file_stem("sub-01", "ses-01", "my robot_1"),
            "sub-01_ses-01_robot-my-robot-1"
        );
        assert_eq!(
            SessionFile::from_path(Path::new("notes.txt")).kind,
            SessionFileKind::Other
        );
    }
}
