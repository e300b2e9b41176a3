//! Feature tables: the interchange form of a dataset (DESIGN.md §10), as TSV or CSV.
//!
//! # Format
//!
//! A header row, then one row per sample. The columns, in any order:
//!
//! * `time` — seconds, non-decreasing from row to row (equal times are allowed);
//! * `cmd.<dof>` — the command of one DoF; the DoFs take the order of their columns;
//! * `phase` — `<dof>+`, `<dof>-` or `rest`;
//! * `rep` — the repetition the sample belongs to, a non-negative integer (0-based);
//! * every other column is a feature, whatever its name, in file order (`torso.roll`,
//!   `right_hand.x`, …; SI units).
//!
//! The delimiter comes from the extension ([`delimiter_for`]): `.tsv` or `.tab` is
//! tab-separated, `.csv` comma-separated (case-insensitive); anything else is refused
//! rather than guessed.
//!
//! The reader accepts what spreadsheets and other tools write: a UTF-8 byte-order mark,
//! CRLF line endings, blank lines (anywhere, including trailing ones), comment lines
//! starting with `#` (anywhere, including before the header), ASCII whitespace around
//! cells, and cells in double quotes, RFC 4180 style (`"a,b"`, `"say ""hi"""`), as R's
//! `write.csv` produces; a quoted cell cannot span lines. Numbers are what
//! [`str::parse::<f64>`] accepts; `nan`, `inf` and values that overflow to infinity are
//! rejected, as are empty cells (a missing value is never zero-filled). A `rep` written
//! as an integral decimal (`2.0`, as some tools write integer columns) is accepted.
//!
//! Errors ([`TableError`]) name the file, the 1-based line of the file (comments and
//! blank lines count) and the column, e.g.
//! `data/p01.tsv, line 17, column "torso.roll": "abc" is not a number`.
//!
//! The writers ([`write_dataset`], [`format_dataset`], [`write_commands`]) write floats
//! with Rust's shortest round-trip formatting (`{}`, or `{:e}` for magnitudes below 1e-5
//! or from 1e16 on, so that no value needs hundreds of digits): reading a written table
//! back gives bit-identical values. Names that contain the delimiter or a quote, or have
//! surrounding whitespace, are written in quotes.
//!
//! Performance: a file is read whole into memory and parsed in one pass, std only, with
//! no allocation per cell and capacity reserved from the first row's length. A plain
//! decimal in a numeric column (`-830.793884`) is parsed where it stands and its end
//! checked against the delimiter, so that splitting and parsing are one scan; any other
//! cell goes through the general splitter and [`str::parse::<f64>`] (the values are the
//! same, bit for bit). Tables of more than a few MB are parsed and formatted by several
//! threads (up to 16, by [`std::thread::available_parallelism`]), each taking a run of
//! lines or rows; the result, and the error reported (the first in the file), are the same
//! whatever the number of threads. Writing goes through a buffer, a block of rows at a
//! time; it is not atomic (a failed write leaves a partial file).

use std::borrow::Cow;
use std::fmt::Write as _;
use std::fs::File;
use std::io::{self, BufWriter, Write as _};
use std::path::{Path, PathBuf};

use crate::decimal::{decimal_prefix, parse_f64};
use bomi_core::dataset::{Dataset, DatasetParts};
use bomi_core::protocol::{Phase, Sign};
use bomi_core::CoreError;
use thiserror::Error;

/// The name of the time column.
pub const TIME_COLUMN: &str = "time";
/// The name of the phase column.
pub const PHASE_COLUMN: &str = "phase";
/// The name of the repetition column.
pub const REP_COLUMN: &str = "rep";
/// The prefix of command columns: `cmd.<dof>`.
pub const COMMAND_PREFIX: &str = "cmd.";
/// The extensions a feature table may have (case-insensitive), and their delimiters.
pub const EXTENSIONS: &[(&str, u8)] = &[("tsv", b'\t'), ("tab", b'\t'), ("csv", b',')];
/// The delimiters [`parse_dataset`] and [`parse_feature_rows`] accept.
pub const DELIMITERS: &[u8] = b"\t,;|";

/// Everything that can go wrong reading or writing a feature table. Every message names
/// the file; those about one row or cell also name its 1-based line in the file and the
/// column. Messages are complete in themselves (an underlying I/O or core error is part
/// of the text, not a separate `source`). All variants are bad input: the CLI exits with
/// [`TableError::exit_code`] (2) for any of them.
#[derive(Debug, Error)]
pub enum TableError {
    /// The file could not be read, created or written.
    #[error("{}: cannot {action} the file: {error}", .path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What was being done: `read`, `create` or `write`.
        action: &'static str,
        /// The operating system's error.
        error: io::Error,
    },
    /// The file's extension does not say which delimiter it uses.
    #[error(
        "{}: unsupported extension {}; a feature table must end in .tsv or .tab \
         (tab-separated) or .csv (comma-separated)",
        .path.display(), describe_extension(.extension)
    )]
    UnsupportedExtension {
        /// The file.
        path: PathBuf,
        /// Its extension, if it has one.
        extension: Option<String>,
    },
    /// A delimiter other than those in [`DELIMITERS`] was asked for.
    #[error(
        "{}: unsupported delimiter {:?}; use a tab, a comma, a semicolon or a vertical bar",
        .path.display(), char::from(*.delimiter)
    )]
    UnsupportedDelimiter {
        /// The file.
        path: PathBuf,
        /// The delimiter asked for.
        delimiter: u8,
    },
    /// The file is not UTF-8 text.
    #[error("{}, line {line}: the file is not valid UTF-8 text", .path.display())]
    NotUtf8 {
        /// The file.
        path: PathBuf,
        /// The line of the first invalid byte.
        line: usize,
    },
    /// The file has no header row: it is empty, or holds only blank and comment lines.
    #[error(
        "{}: the file is empty: no header row (only blank or comment lines)",
        .path.display()
    )]
    Empty {
        /// The file.
        path: PathBuf,
    },
    /// The table has a header but no data rows.
    #[error(
        "{}: the table has a header (line {header_line}) but no data rows",
        .path.display()
    )]
    NoRows {
        /// The file.
        path: PathBuf,
        /// The line of the header.
        header_line: usize,
    },
    /// A required column is missing from the header.
    #[error("{}, line {line}: missing required column {what}", .path.display())]
    MissingColumn {
        /// The file.
        path: PathBuf,
        /// The line of the header.
        line: usize,
        /// The column that is needed: `time`, `phase`, `rep`, `cmd.<dof>` or `<feature>`.
        column: String,
        /// The same, described for people (with a hint where one helps).
        what: String,
    },
    /// Two header cells have the same name.
    #[error(
        "{}, line {line}, column \"{column}\": the column name appears twice in the header \
         (columns {first} and {second})",
        .path.display()
    )]
    DuplicateColumn {
        /// The file.
        path: PathBuf,
        /// The line of the header.
        line: usize,
        /// The repeated name.
        column: String,
        /// 1-based position of its first occurrence.
        first: usize,
        /// 1-based position of its second occurrence.
        second: usize,
    },
    /// A header cell is not a usable column name.
    #[error(
        "{}, line {line}, column {position} (\"{name}\"): bad column name: {problem}",
        .path.display()
    )]
    BadColumnName {
        /// The file.
        path: PathBuf,
        /// The line of the header.
        line: usize,
        /// 1-based position of the column.
        position: usize,
        /// The name as written.
        name: String,
        /// What is wrong with it.
        problem: &'static str,
    },
    /// A quoted cell is malformed.
    #[error("{}, line {line}: a quoted cell {problem}", .path.display())]
    BadQuote {
        /// The file.
        path: PathBuf,
        /// The line.
        line: usize,
        /// What is wrong with it.
        problem: &'static str,
    },
    /// A row has more or fewer cells than the header has columns.
    #[error(
        "{}, line {line}: the row has {found} cells but the header (line {header_line}) has \
         {expected} columns",
        .path.display()
    )]
    RaggedRow {
        /// The file.
        path: PathBuf,
        /// The line of the row.
        line: usize,
        /// The line of the header.
        header_line: usize,
        /// Number of columns in the header.
        expected: usize,
        /// Number of cells in the row.
        found: usize,
    },
    /// A cell that needs a value is empty.
    #[error(
        "{}, line {line}, column \"{column}\": missing value (empty cell)",
        .path.display()
    )]
    MissingValue {
        /// The file.
        path: PathBuf,
        /// The line.
        line: usize,
        /// The column.
        column: String,
    },
    /// A numeric cell does not hold a number.
    #[error(
        "{}, line {line}, column \"{column}\": \"{text}\" is not a number",
        .path.display()
    )]
    NotANumber {
        /// The file.
        path: PathBuf,
        /// The line.
        line: usize,
        /// The column.
        column: String,
        /// The cell's text.
        text: String,
    },
    /// A numeric cell holds NaN or an infinite value (or one that overflows to infinity).
    #[error(
        "{}, line {line}, column \"{column}\": \"{text}\" is not a finite number \
         (NaN and infinite values are not allowed)",
        .path.display()
    )]
    NotFinite {
        /// The file.
        path: PathBuf,
        /// The line.
        line: usize,
        /// The column.
        column: String,
        /// The cell's text.
        text: String,
    },
    /// A phase cell holds a label that is not `rest` or `<dof>±` of the table's DoFs.
    #[error(
        "{}, line {line}, column \"{column}\": unknown phase \"{label}\"; valid phases: {valid}",
        .path.display()
    )]
    UnknownPhase {
        /// The file.
        path: PathBuf,
        /// The line.
        line: usize,
        /// The column (`phase`).
        column: String,
        /// The label as written.
        label: String,
        /// The valid labels, comma-separated.
        valid: String,
    },
    /// A row's time is before the previous row's.
    #[error(
        "{}, line {line}, column \"{column}\": time {time} s is before the previous row's \
         time {previous} s (line {previous_line}); rows must be in time order",
        .path.display()
    )]
    TimeOrder {
        /// The file.
        path: PathBuf,
        /// The line of the row out of order.
        line: usize,
        /// The column (`time`).
        column: String,
        /// Its time, seconds.
        time: f64,
        /// The previous row's time, seconds.
        previous: f64,
        /// The line of the previous row.
        previous_line: usize,
    },
    /// A `rep` cell is not a non-negative integer.
    #[error(
        "{}, line {line}, column \"{column}\": \"{text}\" is not a repetition number \
         (a non-negative integer: 0, 1, 2, …)",
        .path.display()
    )]
    BadRep {
        /// The file.
        path: PathBuf,
        /// The line.
        line: usize,
        /// The column (`rep`).
        column: String,
        /// The cell's text.
        text: String,
    },
    /// A DoF has a command column but no row imitates it.
    #[error(
        "{}, column \"{PHASE_COLUMN}\": DoF \"{dof}\" (column \"{COMMAND_PREFIX}{dof}\") has \
         no manoeuvre sample: no row has phase \"{dof}+\" or \"{dof}-\"",
        .path.display()
    )]
    NoManeuver {
        /// The file.
        path: PathBuf,
        /// The DoF.
        dof: String,
    },
    /// What was asked to be written cannot be written as a table that reads back.
    #[error("{}: cannot write the table: {reason}", .path.display())]
    Unwritable {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// The dataset the table describes is invalid for another reason.
    #[error("{}{}: {error}", .path.display(), line_suffix(*.line))]
    Core {
        /// The file.
        path: PathBuf,
        /// The line of the sample concerned, where known.
        line: Option<usize>,
        /// The core error.
        error: CoreError,
    },
}

fn describe_extension(ext: &Option<String>) -> String {
    match ext {
        Some(e) => format!("\".{e}\""),
        None => "(none)".to_string(),
    }
}

fn line_suffix(line: Option<usize>) -> String {
    line.map_or_else(String::new, |l| format!(", line {l}"))
}

impl TableError {
    /// The process exit code for this error: 2 (bad input), whatever the variant.
    pub fn exit_code(&self) -> i32 {
        2
    }

    /// The file the error is about.
    pub fn path(&self) -> &Path {
        use TableError::*;
        match self {
            Io { path, .. }
            | UnsupportedExtension { path, .. }
            | UnsupportedDelimiter { path, .. }
            | NotUtf8 { path, .. }
            | Empty { path }
            | NoRows { path, .. }
            | MissingColumn { path, .. }
            | DuplicateColumn { path, .. }
            | BadColumnName { path, .. }
            | BadQuote { path, .. }
            | RaggedRow { path, .. }
            | MissingValue { path, .. }
            | NotANumber { path, .. }
            | NotFinite { path, .. }
            | UnknownPhase { path, .. }
            | TimeOrder { path, .. }
            | BadRep { path, .. }
            | NoManeuver { path, .. }
            | Unwritable { path, .. }
            | Core { path, .. } => path,
        }
    }

    /// The 1-based line of the file the error is about, if it is about one.
    pub fn line(&self) -> Option<usize> {
        use TableError::*;
        match self {
            NotUtf8 { line, .. }
            | MissingColumn { line, .. }
            | DuplicateColumn { line, .. }
            | BadColumnName { line, .. }
            | BadQuote { line, .. }
            | RaggedRow { line, .. }
            | MissingValue { line, .. }
            | NotANumber { line, .. }
            | NotFinite { line, .. }
            | UnknownPhase { line, .. }
            | TimeOrder { line, .. }
            | BadRep { line, .. } => Some(*line),
            NoRows { header_line, .. } => Some(*header_line),
            Core { line, .. } => *line,
            Io { .. }
            | UnsupportedExtension { .. }
            | UnsupportedDelimiter { .. }
            | Empty { .. }
            | NoManeuver { .. }
            | Unwritable { .. } => None,
        }
    }

    /// The column the error is about, if it is about one.
    pub fn column(&self) -> Option<&str> {
        use TableError::*;
        match self {
            MissingColumn { column, .. }
            | DuplicateColumn { column, .. }
            | MissingValue { column, .. }
            | NotANumber { column, .. }
            | NotFinite { column, .. }
            | UnknownPhase { column, .. }
            | TimeOrder { column, .. }
            | BadRep { column, .. } => Some(column),
            BadColumnName { name, .. } => Some(name),
            NoManeuver { .. } => Some(PHASE_COLUMN),
            _ => None,
        }
    }
}

/// The rows of a feature table with only time and features, for `bomi apply`: any
/// `cmd.<dof>`, `phase` and `rep` columns are skipped (not parsed).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FeatureRows {
    /// Sample times, seconds, non-decreasing.
    pub time: Vec<f64>,
    /// Feature names, in file order.
    pub feature_names: Vec<String>,
    /// Features, row-major n × p.
    pub x: Vec<f64>,
}

impl FeatureRows {
    /// Number of rows n.
    pub fn len(&self) -> usize {
        self.time.len()
    }

    /// Whether there are no rows (never, for rows read from a file).
    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }

    /// Number of features p.
    pub fn n_features(&self) -> usize {
        self.feature_names.len()
    }

    /// The features of row i (panics if i is out of range, as slice indexing does).
    pub fn row(&self, i: usize) -> &[f64] {
        let p = self.n_features();
        &self.x[i * p..(i + 1) * p]
    }
}

/// The delimiter a table file uses, from its extension: tab for `.tsv` and `.tab`, comma
/// for `.csv` (case-insensitive); any other extension is an error that lists these.
pub fn delimiter_for(path: &Path) -> Result<u8, TableError> {
    let ext = path.extension().map(|e| e.to_string_lossy().into_owned());
    if let Some(e) = &ext {
        if let Some(&(_, d)) = EXTENSIONS.iter().find(|(x, _)| x.eq_ignore_ascii_case(e)) {
            return Ok(d);
        }
    }
    Err(TableError::UnsupportedExtension {
        path: path.to_path_buf(),
        extension: ext,
    })
}

/// Reads a feature table into a validated [`Dataset`]; the delimiter comes from the
/// extension ([`delimiter_for`]).
pub fn read_dataset(path: &Path) -> Result<Dataset, TableError> {
    let delimiter = delimiter_for(path)?;
    let text = read_text(path)?;
    parse_dataset(&text, path, delimiter)
}

/// Parses the text of a feature table into a validated [`Dataset`]; `path_for_messages`
/// is the file name errors give. `delimiter` is one of [`DELIMITERS`].
pub fn parse_dataset(
    text: &str,
    path_for_messages: &Path,
    delimiter: u8,
) -> Result<Dataset, TableError> {
    let path = path_for_messages;
    let t = parse_table(text, path, delimiter, Mode::Dataset)?;
    if let Some(j) = t.cols.seen.iter().position(|s| !s) {
        return Err(TableError::NoManeuver {
            path: path.to_path_buf(),
            dof: t.header.dofs[j].clone(),
        });
    }
    let parts = DatasetParts {
        feature_names: t.header.features,
        dof_names: t.header.dofs,
        time: t.cols.time,
        x: t.cols.x,
        u: t.cols.u,
        phases: t.cols.phases,
        reps: t.cols.reps,
    };
    Dataset::new(parts).map_err(|error| {
        // The checks above leave little for `Dataset::new` to refuse; whatever it does
        // refuse names a 0-based sample, which we turn back into a line of the file.
        let line = sample_index(&error).and_then(|i| data_row_line(text, i));
        TableError::Core {
            path: path.to_path_buf(),
            line,
            error,
        }
    })
}

/// Reads the time and feature columns of a table, for `bomi apply`; `cmd.<dof>`, `phase`
/// and `rep` columns may be present (they are skipped) or absent. The delimiter comes
/// from the extension ([`delimiter_for`]).
pub fn read_feature_rows(path: &Path) -> Result<FeatureRows, TableError> {
    let delimiter = delimiter_for(path)?;
    let text = read_text(path)?;
    parse_feature_rows(&text, path, delimiter)
}

/// Parses the time and feature columns of a table's text (see [`read_feature_rows`]);
/// `path_for_messages` is the file name errors give.
pub fn parse_feature_rows(
    text: &str,
    path_for_messages: &Path,
    delimiter: u8,
) -> Result<FeatureRows, TableError> {
    let t = parse_table(text, path_for_messages, delimiter, Mode::Features)?;
    Ok(FeatureRows {
        time: t.cols.time,
        feature_names: t.header.features,
        x: t.cols.x,
    })
}

/// Writes a dataset as a feature table, the delimiter by extension ([`delimiter_for`]).
/// Columns: `time`, the features, `cmd.<dof>` for each DoF, `phase`, `rep`. Fails, before
/// creating the file, if a name could not be read back (empty, holding a line break, or
/// a feature named like a reserved column: `time`, `phase`, `rep`, `cmd.…`).
pub fn write_dataset(path: &Path, ds: &Dataset) -> Result<(), TableError> {
    let delimiter = delimiter_for(path)?;
    let unwritable = |reason: String| TableError::Unwritable {
        path: path.to_path_buf(),
        reason,
    };
    for f in ds.feature_names() {
        check_name("feature", f).map_err(unwritable)?;
        if is_reserved(f) {
            return Err(unwritable(format!(
                "feature \"{f}\" would be read back as a {} column",
                if f.starts_with(COMMAND_PREFIX) {
                    "command"
                } else {
                    "reserved"
                }
            )));
        }
    }
    for d in ds.dof_names() {
        check_name("DoF", d).map_err(unwritable)?;
    }
    write_file(path, |sink| emit_dataset(ds, delimiter, sink))
}

/// The text of a dataset as a feature table with the given delimiter (see
/// [`write_dataset`], which also checks that every name reads back).
pub fn format_dataset(ds: &Dataset, delimiter: u8) -> String {
    let row_len = 16 * (2 + ds.n_features() + ds.n_dofs());
    let mut out = String::with_capacity(row_len * (ds.len() + 1));
    let result = emit_dataset(ds, delimiter, &mut |s: &str| {
        out.push_str(s);
        Ok(())
    });
    debug_assert!(result.is_ok(), "a String sink never fails");
    out
}

/// Writes commands as a table `time  cmd.<dof>…` (for `bomi apply`), the delimiter by
/// extension. `u` is row-major n × d for n = `time.len()` and d = `dof_names.len()`.
/// Fails, before creating the file, if the shapes disagree, a DoF name is empty, repeated
/// or holds a line break, or a value is not finite.
pub fn write_commands(
    path: &Path,
    time: &[f64],
    dof_names: &[String],
    u: &[f64],
) -> Result<(), TableError> {
    let delimiter = delimiter_for(path)?;
    let unwritable = |reason: String| TableError::Unwritable {
        path: path.to_path_buf(),
        reason,
    };
    let (n, d) = (time.len(), dof_names.len());
    if d == 0 {
        return Err(unwritable("there are no DoFs to write".into()));
    }
    if Some(u.len()) != n.checked_mul(d) {
        return Err(unwritable(format!(
            "{n} times and {d} DoFs need {n}×{d} commands, got {}",
            u.len()
        )));
    }
    for (j, name) in dof_names.iter().enumerate() {
        check_name("DoF", name).map_err(unwritable)?;
        if dof_names[..j].contains(name) {
            return Err(unwritable(format!("DoF \"{name}\" appears twice")));
        }
    }
    for i in 0..n {
        if !time[i].is_finite() {
            return Err(unwritable(format!(
                "sample {i} (line {}): time is {}",
                i + 2,
                time[i]
            )));
        }
        if let Some(j) = u[i * d..(i + 1) * d].iter().position(|v| !v.is_finite()) {
            return Err(unwritable(format!(
                "sample {i} (line {}), column \"{COMMAND_PREFIX}{}\": command is {}",
                i + 2,
                dof_names[j],
                u[i * d + j]
            )));
        }
    }
    write_file(path, |sink| {
        let mut row = String::with_capacity(16 * (d + 1));
        row.push_str(TIME_COLUMN);
        for name in dof_names {
            row.push(char::from(delimiter));
            push_text(&mut row, &format!("{COMMAND_PREFIX}{name}"), delimiter);
        }
        row.push('\n');
        sink(&row)?;
        let sep = char::from(delimiter);
        emit_rows(n, sink, |i, out| {
            push_f64(out, time[i]);
            for &v in &u[i * d..(i + 1) * d] {
                out.push(sep);
                push_f64(out, v);
            }
            out.push('\n');
        })
    })
}

// ---------------------------------------------------------------------------------------
// Reading
// ---------------------------------------------------------------------------------------

/// Reads a file as UTF-8 text; a non-UTF-8 file gets the line of its first bad byte.
fn read_text(path: &Path) -> Result<String, TableError> {
    let bytes = std::fs::read(path).map_err(|error| TableError::Io {
        path: path.to_path_buf(),
        action: "read",
        error,
    })?;
    String::from_utf8(bytes).map_err(|e| {
        let upto = e.utf8_error().valid_up_to();
        let line = 1 + e.as_bytes()[..upto].iter().filter(|&&b| b == b'\n').count();
        TableError::NotUtf8 {
            path: path.to_path_buf(),
            line,
        }
    })
}

/// The lines of a table that carry content, with their 1-based line numbers: the BOM,
/// line terminators (LF or CRLF), blank lines and `#` comment lines are removed.
struct Lines<'a> {
    rest: &'a str,
    line: usize,
}

impl<'a> Lines<'a> {
    fn new(text: &'a str) -> Self {
        Lines {
            rest: text.strip_prefix('\u{feff}').unwrap_or(text),
            line: 0,
        }
    }
}

impl<'a> Iterator for Lines<'a> {
    type Item = (usize, &'a str);

    fn next(&mut self) -> Option<(usize, &'a str)> {
        while !self.rest.is_empty() {
            let (line, rest) = match self.rest.find('\n') {
                Some(k) => (&self.rest[..k], &self.rest[k + 1..]),
                None => (self.rest, ""),
            };
            self.rest = rest;
            self.line += 1;
            let line = line.strip_suffix('\r').unwrap_or(line);
            if line.starts_with('#') || line.trim_ascii().is_empty() {
                continue;
            }
            return Some((self.line, line));
        }
        None
    }
}

/// The 1-based line of the `index`-th data row (0-based) of a table's text.
fn data_row_line(text: &str, index: usize) -> Option<usize> {
    Lines::new(text).nth(index.checked_add(1)?).map(|(l, _)| l)
}

/// The 0-based sample a core error's message names (`sample 12: …`), if any.
fn sample_index(error: &CoreError) -> Option<usize> {
    let CoreError::InvalidData(msg) = error else {
        return None;
    };
    let rest = &msg[msg.find("sample ")? + "sample ".len()..];
    let digits = rest.bytes().take_while(u8::is_ascii_digit).count();
    rest[..digits].parse().ok()
}

/// Splits one line into its cells (trimmed, unquoted) into `cells`, which is cleared
/// first. Only a cell with an escaped quote (`""`) allocates. The error says what is
/// wrong with a quoted cell.
fn split_cells<'a>(
    line: &'a str,
    delimiter: u8,
    cells: &mut Vec<Cow<'a, str>>,
) -> Result<(), &'static str> {
    cells.clear();
    if !line.as_bytes().contains(&b'"') {
        cells.extend(
            line.split(char::from(delimiter))
                .map(|c| Cow::Borrowed(c.trim_ascii())),
        );
        return Ok(());
    }
    let b = line.as_bytes();
    let is_space = |c: u8| c != delimiter && c.is_ascii_whitespace();
    let mut i = 0;
    loop {
        while i < b.len() && is_space(b[i]) {
            i += 1;
        }
        if b.get(i) == Some(&b'"') {
            let start = i + 1;
            let mut seg = start;
            let mut owned: Option<String> = None;
            i = start;
            loop {
                let Some(k) = b[i..].iter().position(|&c| c == b'"') else {
                    return Err("has no closing quote (a cell cannot span lines)");
                };
                let q = i + k;
                if b.get(q + 1) == Some(&b'"') {
                    // An escaped quote: keep one.
                    owned
                        .get_or_insert_with(String::new)
                        .push_str(&line[seg..=q]);
                    i = q + 2;
                    seg = i;
                } else {
                    cells.push(match owned.take() {
                        Some(mut s) => {
                            s.push_str(&line[seg..q]);
                            Cow::Owned(s)
                        }
                        None => Cow::Borrowed(&line[start..q]),
                    });
                    i = q + 1;
                    break;
                }
            }
            while i < b.len() && is_space(b[i]) {
                i += 1;
            }
            if i == b.len() {
                return Ok(());
            }
            if b[i] != delimiter {
                return Err("has text after its closing quote");
            }
            i += 1;
        } else {
            let end = b[i..]
                .iter()
                .position(|&c| c == delimiter)
                .map_or(b.len(), |k| i + k);
            cells.push(Cow::Borrowed(line[i..end].trim_ascii()));
            if end == b.len() {
                return Ok(());
            }
            i = end + 1;
        }
    }
}

/// What is wrong with one cell; located (file, line, column) by [`CellProblem::at`].
enum CellProblem {
    Missing,
    NotANumber,
    NotFinite,
    BadRep,
    UnknownPhase(String),
}

impl CellProblem {
    fn at(self, path: &Path, line: usize, column: &str, text: &str) -> TableError {
        let (path, column, text) = (path.to_path_buf(), column.to_string(), text.to_string());
        match self {
            CellProblem::Missing => TableError::MissingValue { path, line, column },
            CellProblem::NotANumber => TableError::NotANumber {
                path,
                line,
                column,
                text,
            },
            CellProblem::NotFinite => TableError::NotFinite {
                path,
                line,
                column,
                text,
            },
            CellProblem::BadRep => TableError::BadRep {
                path,
                line,
                column,
                text,
            },
            CellProblem::UnknownPhase(valid) => TableError::UnknownPhase {
                path,
                line,
                column,
                label: text,
                valid,
            },
        }
    }
}

/// A finite number.
fn parse_number(cell: &str) -> Result<f64, CellProblem> {
    if cell.is_empty() {
        return Err(CellProblem::Missing);
    }
    match parse_f64(cell) {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(CellProblem::NotFinite),
        Err(_) => Err(CellProblem::NotANumber),
    }
}

/// A repetition: a non-negative integer, also when written as an integral decimal.
fn parse_rep(cell: &str) -> Result<u32, CellProblem> {
    if cell.is_empty() {
        return Err(CellProblem::Missing);
    }
    if let Ok(r) = cell.parse::<u32>() {
        return Ok(r);
    }
    match cell.parse::<f64>() {
        Ok(v) if v.fract() == 0.0 && (0.0..=f64::from(u32::MAX)).contains(&v) => Ok(v as u32),
        _ => Err(CellProblem::BadRep),
    }
}

/// A phase label of the table's DoFs.
fn parse_phase(cell: &str, dofs: &[String]) -> Result<Phase, CellProblem> {
    if cell.is_empty() {
        return Err(CellProblem::Missing);
    }
    Phase::parse(cell, dofs).map_err(|e| {
        CellProblem::UnknownPhase(match e {
            CoreError::UnknownName { valid, .. } => valid,
            other => other.to_string(),
        })
    })
}

/// Which reader is parsing: the full dataset, or only time and features.
#[derive(Clone, Copy, PartialEq)]
enum Mode {
    Dataset,
    Features,
}

/// What a column holds.
#[derive(Clone, Copy, PartialEq)]
enum Role {
    Time,
    Feature,
    Command,
    Phase,
    Rep,
    /// Present but not needed by this reader.
    Skip,
}

/// The parsed header.
struct Header {
    line: usize,
    names: Vec<String>,
    roles: Vec<Role>,
    features: Vec<String>,
    dofs: Vec<String>,
}

fn is_reserved(name: &str) -> bool {
    name == TIME_COLUMN
        || name == PHASE_COLUMN
        || name == REP_COLUMN
        || name.starts_with(COMMAND_PREFIX)
}

fn parse_header(
    path: &Path,
    line: usize,
    cells: &[Cow<'_, str>],
    mode: Mode,
) -> Result<Header, TableError> {
    let mut h = Header {
        line,
        names: Vec::with_capacity(cells.len()),
        roles: Vec::with_capacity(cells.len()),
        features: Vec::new(),
        dofs: Vec::new(),
    };
    let (mut has_time, mut has_phase, mut has_rep) = (false, false, false);
    for (k, cell) in cells.iter().enumerate() {
        let name: &str = cell;
        let bad = |problem| TableError::BadColumnName {
            path: path.to_path_buf(),
            line,
            position: k + 1,
            name: name.to_string(),
            problem,
        };
        if name.is_empty() {
            return Err(bad("the name is empty (a stray delimiter?)"));
        }
        if let Some(first) = h.names.iter().position(|n| n == name) {
            return Err(TableError::DuplicateColumn {
                path: path.to_path_buf(),
                line,
                column: name.to_string(),
                first: first + 1,
                second: k + 1,
            });
        }
        let role = if name == TIME_COLUMN {
            has_time = true;
            Role::Time
        } else if name == PHASE_COLUMN {
            has_phase = true;
            Role::Phase
        } else if name == REP_COLUMN {
            has_rep = true;
            Role::Rep
        } else if let Some(dof) = name.strip_prefix(COMMAND_PREFIX) {
            if dof.is_empty() {
                return Err(bad("a command column needs a DoF name after \"cmd.\""));
            }
            h.dofs.push(dof.to_string());
            Role::Command
        } else {
            h.features.push(name.to_string());
            Role::Feature
        };
        let role = match (mode, role) {
            (Mode::Features, Role::Command | Role::Phase | Role::Rep) => Role::Skip,
            (_, r) => r,
        };
        h.roles.push(role);
        h.names.push(name.to_string());
    }
    let missing = |column: &str, what: String| TableError::MissingColumn {
        path: path.to_path_buf(),
        line,
        column: column.to_string(),
        what,
    };
    let named = |column: &str| {
        let mut what = format!("\"{column}\"");
        if let Some(n) = h.names.iter().find(|n| n.eq_ignore_ascii_case(column)) {
            let _ = write!(what, " (found \"{n}\": column names are case-sensitive)");
        }
        what
    };
    if !has_time {
        return Err(missing(TIME_COLUMN, named(TIME_COLUMN)));
    }
    if mode == Mode::Dataset {
        if !has_phase {
            return Err(missing(PHASE_COLUMN, named(PHASE_COLUMN)));
        }
        if !has_rep {
            return Err(missing(REP_COLUMN, named(REP_COLUMN)));
        }
        if h.dofs.is_empty() {
            return Err(missing(
                "cmd.<dof>",
                "\"cmd.<dof>\": at least one command column (such as \"cmd.roll\") is needed"
                    .into(),
            ));
        }
    }
    if h.features.is_empty() {
        return Err(missing(
            "<feature>",
            "<feature>: at least one feature column is needed (every column other than \
             time, phase, rep and cmd.<dof> is a feature)"
                .into(),
        ));
    }
    Ok(h)
}

/// The columns parsed from a run of data rows (all of them, or one thread's share).
#[derive(Default)]
struct Columns {
    time: Vec<f64>,
    x: Vec<f64>,
    u: Vec<f64>,
    phases: Vec<Phase>,
    reps: Vec<u32>,
    /// For each DoF, whether some row imitates it.
    seen: Vec<bool>,
    /// Time and line of the first row.
    first: Option<(f64, usize)>,
    /// Time and line of the last row.
    last: Option<(f64, usize)>,
}

/// A parsed table: the header and the columns the mode asked for.
struct Table {
    header: Header,
    cols: Columns,
}

/// The most threads a table is parsed or formatted with.
const MAX_THREADS: usize = 16;
/// The least text (bytes) worth a thread of its own.
const MIN_CHUNK: usize = 1 << 20;

/// The number of threads to use.
fn threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get().min(MAX_THREADS))
}

/// Splits text into at most `n` pieces of similar size, each but the last ending with a
/// line feed.
fn chunks(text: &str, n: usize) -> Vec<&str> {
    let mut out = Vec::with_capacity(n);
    let mut rest = text;
    for left in (1..n).rev() {
        let target = rest.len() / (left + 1);
        let Some(k) = rest.as_bytes()[target..].iter().position(|&b| b == b'\n') else {
            break;
        };
        let (piece, tail) = rest.split_at(target + k + 1);
        out.push(piece);
        rest = tail;
    }
    out.push(rest);
    out
}

/// `f` over the pieces, the first on the calling thread and each other in a thread of
/// its own; results in the pieces' order.
fn par_map<T: Send>(pieces: &[&str], f: impl Fn(usize, &str) -> T + Sync) -> Vec<T> {
    let Some((&first, rest)) = pieces.split_first() else {
        return Vec::new();
    };
    std::thread::scope(|s| {
        let f = &f;
        let handles: Vec<_> = rest
            .iter()
            .enumerate()
            .map(|(i, &piece)| s.spawn(move || f(i + 1, piece)))
            .collect();
        let mut out = Vec::with_capacity(pieces.len());
        out.push(f(0, first));
        out.extend(handles.into_iter().map(|h| {
            h.join()
                .unwrap_or_else(|panic| std::panic::resume_unwind(panic))
        }));
        out
    })
}

/// The columns of consecutive pieces, in order, as one: the first piece's columns are
/// extended with the others'. `None` if the times go back from one piece to the next.
fn merge(parts: Vec<Columns>) -> Option<Columns> {
    let mut parts = parts.into_iter();
    let mut all = parts.next()?;
    let rest: Vec<Columns> = parts.collect();
    let more = |f: fn(&Columns) -> usize| rest.iter().map(f).sum::<usize>();
    all.time.reserve_exact(more(|c| c.time.len()));
    all.x.reserve_exact(more(|c| c.x.len()));
    all.u.reserve_exact(more(|c| c.u.len()));
    all.phases.reserve_exact(more(|c| c.phases.len()));
    all.reps.reserve_exact(more(|c| c.reps.len()));
    for c in rest {
        if let (Some(previous), Some(first)) = (all.last, c.first) {
            if first.0 < previous.0 {
                return None;
            }
        }
        all.time.extend_from_slice(&c.time);
        all.x.extend_from_slice(&c.x);
        all.u.extend_from_slice(&c.u);
        all.phases.extend_from_slice(&c.phases);
        all.reps.extend_from_slice(&c.reps);
        for (a, b) in all.seen.iter_mut().zip(&c.seen) {
            *a |= b;
        }
        all.first = all.first.or(c.first);
        all.last = c.last.or(all.last);
    }
    Some(all)
}

/// About how many data rows `text` holds, from the length of its first one, with room
/// to spare (an estimate for capacity only: rows longer than the first need none of it,
/// and shorter ones only make the columns grow).
fn rows_estimate(text: &str) -> usize {
    let mut lines = Lines {
        rest: text,
        line: 0,
    };
    let row_bytes = lines.next().map_or(1, |(_, row)| row.len() + 1);
    let rows = text.len() / row_bytes;
    rows + rows / 8 + 1
}

/// The cells of a line without quotes, trimmed.
struct PlainCells<'a> {
    line: &'a str,
    start: usize,
    delimiter: u8,
    done: bool,
}

impl<'a> PlainCells<'a> {
    fn new(line: &'a str, delimiter: u8) -> Self {
        PlainCells {
            line,
            start: 0,
            delimiter,
            done: false,
        }
    }
}

impl<'a> Iterator for PlainCells<'a> {
    type Item = &'a str;

    fn next(&mut self) -> Option<&'a str> {
        if self.done {
            return None;
        }
        let b = &self.line.as_bytes()[self.start..];
        let end = match b.iter().position(|&c| c == self.delimiter) {
            Some(k) => self.start + k,
            None => {
                self.done = true;
                self.line.len()
            }
        };
        let cell = self.line[self.start..end].trim_ascii();
        self.start = end + 1;
        Some(cell)
    }
}

/// The values of one row that are not pushed straight into the columns.
struct Row {
    time: f64,
    phase: Phase,
    rep: u32,
}

/// Puts the value of a numeric cell (time, feature or command) in its place.
#[inline]
fn store(role: Role, v: f64, row: &mut Row, c: &mut Columns) {
    match role {
        Role::Time => row.time = v,
        Role::Feature => c.x.push(v),
        Role::Command => c.u.push(v),
        Role::Phase | Role::Rep | Role::Skip => {}
    }
}

/// What every thread parsing rows needs to know.
struct RowParser<'h> {
    path: &'h Path,
    delimiter: u8,
    header: &'h Header,
    dataset: bool,
}

impl RowParser<'_> {
    /// Parses cell `k` of a row into the row or the columns.
    #[inline]
    fn cell(
        &self,
        k: usize,
        cell: &str,
        row: &mut Row,
        c: &mut Columns,
    ) -> Result<(), CellProblem> {
        match self.header.roles[k] {
            role @ (Role::Time | Role::Feature | Role::Command) => {
                store(role, parse_number(cell)?, row, c);
            }
            Role::Phase => row.phase = parse_phase(cell, &self.header.dofs)?,
            Role::Rep => row.rep = parse_rep(cell)?,
            Role::Skip => {}
        }
        Ok(())
    }

    /// The fast path for a numeric cell at the start of `rest` (the line from the cell
    /// on): a plain decimal that runs exactly up to the next delimiter, or to the end of
    /// the line for the `last` column. Its value and length; `None` sends the cell to
    /// the general path ([`RowParser::cell`]), which gives the same value.
    #[inline]
    fn plain_number(&self, rest: &[u8], last: bool) -> Option<(f64, usize)> {
        let (v, n) = decimal_prefix(rest)?;
        let ends = if last {
            n == rest.len()
        } else {
            rest.get(n) == Some(&self.delimiter)
        };
        ends.then_some((v, n))
    }

    fn ragged(&self, line: usize, found: usize) -> TableError {
        TableError::RaggedRow {
            path: self.path.to_path_buf(),
            line,
            header_line: self.header.line,
            expected: self.header.names.len(),
            found,
        }
    }

    /// Parses one line's cells: a ragged row is reported as such rather than as the
    /// first cell that fails because its neighbours moved.
    fn row<'a>(
        &self,
        line: usize,
        content: &'a str,
        cells: &mut Vec<Cow<'a, str>>,
        c: &mut Columns,
    ) -> Result<Row, TableError> {
        let ncols = self.header.names.len();
        let mut row = Row {
            time: 0.0,
            phase: Phase::Rest,
            rep: 0,
        };
        let located = |e: CellProblem, k: usize, cell: &str| {
            e.at(self.path, line, &self.header.names[k], cell)
        };
        // Fast path: the cells in order, each up to the next delimiter; a plain decimal
        // in a numeric column is parsed where it stands, without finding its end first.
        // A cell that opens with a quote sends the whole line, from scratch, to the
        // quote-aware splitter.
        let (x0, u0) = (c.x.len(), c.u.len());
        let b = content.as_bytes();
        // The start of the next cell; past the end once the line's last cell is taken.
        let mut pos = 0;
        for (k, &role) in self.header.roles.iter().enumerate() {
            if pos > b.len() {
                return Err(self.ragged(line, k));
            }
            if matches!(role, Role::Time | Role::Feature | Role::Command) {
                if let Some((v, n)) = self.plain_number(&b[pos..], k + 1 == ncols) {
                    store(role, v, &mut row, c);
                    pos += n + 1;
                    continue;
                }
            }
            let end = b[pos..]
                .iter()
                .position(|&c| c == self.delimiter)
                .map_or(b.len(), |n| pos + n);
            let cell = content[pos..end].trim_ascii();
            if cell.starts_with('"') {
                c.x.truncate(x0);
                c.u.truncate(u0);
                return self.quoted_row(line, content, cells, c);
            }
            if let Err(e) = self.cell(k, cell, &mut row, c) {
                let count = self.cell_count(content);
                return Err(if count == ncols {
                    located(e, k, cell)
                } else {
                    self.ragged(line, count)
                });
            }
            pos = end + 1;
        }
        if pos <= b.len() {
            // More cells than columns: a ragged row, unless one of them is quoted.
            let mut extra = 0;
            for cell in PlainCells::new(&content[pos..], self.delimiter) {
                if cell.starts_with('"') {
                    c.x.truncate(x0);
                    c.u.truncate(u0);
                    return self.quoted_row(line, content, cells, c);
                }
                extra += 1;
            }
            return Err(self.ragged(line, ncols + extra));
        }
        Ok(row)
    }

    /// [`RowParser::row`] for a line with quoted cells.
    fn quoted_row<'a>(
        &self,
        line: usize,
        content: &'a str,
        cells: &mut Vec<Cow<'a, str>>,
        c: &mut Columns,
    ) -> Result<Row, TableError> {
        let mut row = Row {
            time: 0.0,
            phase: Phase::Rest,
            rep: 0,
        };
        split_cells(content, self.delimiter, cells).map_err(|problem| TableError::BadQuote {
            path: self.path.to_path_buf(),
            line,
            problem,
        })?;
        if cells.len() != self.header.names.len() {
            return Err(self.ragged(line, cells.len()));
        }
        for (k, cell) in cells.iter().enumerate() {
            self.cell(k, cell, &mut row, c)
                .map_err(|e| e.at(self.path, line, &self.header.names[k], cell))?;
        }
        Ok(row)
    }

    /// The number of cells in a line (for error messages only).
    fn cell_count(&self, content: &str) -> usize {
        let mut cells = Vec::new();
        match split_cells(content, self.delimiter, &mut cells) {
            Ok(()) => cells.len(),
            Err(_) => PlainCells::new(content, self.delimiter).count(),
        }
    }

    /// Parses the data rows in `text`, whose first line is line `line_before + 1` of the
    /// file. Returns what was parsed up to the first error, and that error.
    fn rows(&self, text: &str, line_before: usize) -> (Columns, Option<TableError>) {
        let (p, d) = (self.header.features.len(), self.header.dofs.len());
        let rows_hint = rows_estimate(text);
        let dataset = self.dataset;
        let mut c = Columns {
            time: Vec::with_capacity(rows_hint),
            x: Vec::with_capacity(rows_hint.saturating_mul(p)),
            u: Vec::with_capacity(if dataset {
                rows_hint.saturating_mul(d)
            } else {
                0
            }),
            phases: Vec::with_capacity(if dataset { rows_hint } else { 0 }),
            reps: Vec::with_capacity(if dataset { rows_hint } else { 0 }),
            seen: vec![false; d],
            first: None,
            last: None,
        };
        let lines = Lines {
            rest: text,
            line: line_before,
        };
        let mut cells = Vec::new();
        for (line, content) in lines {
            let row = match self.row(line, content, &mut cells, &mut c) {
                Ok(row) => row,
                Err(e) => return (c, Some(e)),
            };
            if let Some((previous, previous_line)) = c.last {
                if row.time < previous {
                    let e = time_order(self.path, (row.time, line), (previous, previous_line));
                    return (c, Some(e));
                }
            }
            c.last = Some((row.time, line));
            c.first = c.first.or(c.last);
            c.time.push(row.time);
            if dataset {
                if let Phase::Maneuver { dof, .. } = row.phase {
                    c.seen[dof] = true;
                }
                c.phases.push(row.phase);
                c.reps.push(row.rep);
            }
        }
        (c, None)
    }
}

fn time_order(path: &Path, (time, line): (f64, usize), previous: (f64, usize)) -> TableError {
    TableError::TimeOrder {
        path: path.to_path_buf(),
        line,
        column: TIME_COLUMN.to_string(),
        time,
        previous: previous.0,
        previous_line: previous.1,
    }
}

/// The one parser behind both readers: checks every cell as it goes, so that errors
/// carry the line and column. A large table is parsed by several threads, each taking a
/// run of lines; the error reported is the first in the file, whatever the threads.
fn parse_table(text: &str, path: &Path, delimiter: u8, mode: Mode) -> Result<Table, TableError> {
    parse_table_in(text, path, delimiter, mode, None)
}

/// [`parse_table`], with the number of pieces the rows are split into given (tests) or
/// chosen from the text's size and the threads available (`None`).
fn parse_table_in(
    text: &str,
    path: &Path,
    delimiter: u8,
    mode: Mode,
    pieces: Option<usize>,
) -> Result<Table, TableError> {
    if !DELIMITERS.contains(&delimiter) {
        return Err(TableError::UnsupportedDelimiter {
            path: path.to_path_buf(),
            delimiter,
        });
    }
    let mut lines = Lines::new(text);
    let Some((header_line, first)) = lines.next() else {
        return Err(TableError::Empty {
            path: path.to_path_buf(),
        });
    };
    let mut cells = Vec::new();
    split_cells(first, delimiter, &mut cells).map_err(|problem| TableError::BadQuote {
        path: path.to_path_buf(),
        line: header_line,
        problem,
    })?;
    let header = parse_header(path, header_line, &cells, mode)?;
    let parser = RowParser {
        path,
        delimiter,
        header: &header,
        dataset: mode == Mode::Dataset,
    };

    let body = lines.rest;
    let n = pieces.unwrap_or_else(|| threads().min(body.len() / MIN_CHUNK));
    let pieces = chunks(body, n.max(1));
    let cols = if pieces.len() == 1 {
        match parser.rows(body, lines.line) {
            (_, Some(e)) => return Err(e),
            (c, None) => c,
        }
    } else {
        // The pieces do not know where in the file they start (counting lines first
        // would take a pass of its own), so they count from 0; if any fails, the whole
        // body is parsed again in one piece, which finds the first error and its line.
        let parsed = par_map(&pieces, |_, piece| parser.rows(piece, 0));
        let parts = parsed
            .into_iter()
            .map(|(c, e)| e.is_none().then_some(c))
            .collect::<Option<Vec<_>>>();
        match parts.and_then(merge) {
            Some(c) => c,
            None => match parser.rows(body, lines.line) {
                (_, Some(e)) => return Err(e),
                (c, None) => c,
            },
        }
    };
    if cols.time.is_empty() {
        return Err(TableError::NoRows {
            path: path.to_path_buf(),
            header_line,
        });
    }
    Ok(Table { header, cols })
}

// ---------------------------------------------------------------------------------------
// Writing
// ---------------------------------------------------------------------------------------

/// Where the writers put their text, a row at a time.
type Sink<'s> = dyn FnMut(&str) -> io::Result<()> + 's;

/// A name the reader can read back: not empty, no line break.
fn check_name(kind: &str, name: &str) -> Result<(), String> {
    if name.is_empty() {
        return Err(format!("a {kind} name is empty"));
    }
    if name.contains(['\n', '\r']) {
        return Err(format!("{kind} name {name:?} holds a line break"));
    }
    Ok(())
}

/// Creates the file and writes it through a buffer; errors name the file.
fn write_file(
    path: &Path,
    body: impl FnOnce(&mut Sink<'_>) -> io::Result<()>,
) -> Result<(), TableError> {
    let io_error = |action| {
        move |error| TableError::Io {
            path: path.to_path_buf(),
            action,
            error,
        }
    };
    let file = File::create(path).map_err(io_error("create"))?;
    let mut w = BufWriter::with_capacity(1 << 16, file);
    body(&mut |s: &str| w.write_all(s.as_bytes())).map_err(io_error("write"))?;
    w.flush().map_err(io_error("write"))
}

/// The rows of a dataset's table, one call of `sink` per line.
fn emit_dataset(ds: &Dataset, delimiter: u8, sink: &mut Sink<'_>) -> io::Result<()> {
    let sep = char::from(delimiter);
    let (p, d) = (ds.n_features(), ds.n_dofs());
    let mut row = String::with_capacity(24 * (p + d + 3));
    row.push_str(TIME_COLUMN);
    for f in ds.feature_names() {
        row.push(sep);
        push_text(&mut row, f, delimiter);
    }
    for dof in ds.dof_names() {
        row.push(sep);
        push_text(&mut row, &format!("{COMMAND_PREFIX}{dof}"), delimiter);
    }
    let _ = writeln!(row, "{sep}{PHASE_COLUMN}{sep}{REP_COLUMN}");
    sink(&row)?;
    // Every label, quoted where needed, once: rest, then `<dof>+`, `<dof>-` for each DoF.
    let label = |phase: Phase| {
        let mut s = String::new();
        push_text(&mut s, &phase.label(ds.dof_names()), delimiter);
        s
    };
    let labels: Vec<[String; 2]> = (0..d)
        .map(|dof| {
            [Sign::Positive, Sign::Negative].map(|sign| label(Phase::Maneuver { dof, sign }))
        })
        .collect();
    let rest = label(Phase::Rest);
    emit_rows(ds.len(), sink, |i, out| {
        push_f64(out, ds.time()[i]);
        for &v in ds.x_row(i).iter().chain(ds.u_row(i)) {
            out.push(sep);
            push_f64(out, v);
        }
        out.push(sep);
        out.push_str(match ds.phases()[i] {
            Phase::Rest => &rest,
            Phase::Maneuver { dof, sign } => &labels[dof][usize::from(sign == Sign::Negative)],
        });
        let _ = writeln!(out, "{sep}{}", ds.reps()[i]);
    })
}

/// Rows each thread formats per round.
const ROWS_PER_BLOCK: usize = 8192;

/// Formats rows `0..n` with `row(i, out)`, which appends row i and its line feed, and
/// hands the text to `sink` in order, a block of rows at a time. Large tables are
/// formatted by several threads; memory stays bounded by a block per thread.
fn emit_rows(
    n: usize,
    sink: &mut Sink<'_>,
    row: impl Fn(usize, &mut String) + Sync,
) -> io::Result<()> {
    let threads = threads().min(n.div_ceil(ROWS_PER_BLOCK)).max(1);
    let mut buffers = vec![String::new(); threads];
    let fill = |buffer: &mut String, rows: std::ops::Range<usize>| {
        buffer.clear();
        for i in rows {
            row(i, buffer);
        }
    };
    let mut start = 0;
    while start < n {
        let block = |t: usize| {
            let a = start.saturating_add(t * ROWS_PER_BLOCK).min(n);
            a..a.saturating_add(ROWS_PER_BLOCK).min(n)
        };
        if threads == 1 {
            fill(&mut buffers[0], block(0));
        } else {
            let fill = &fill;
            std::thread::scope(|s| {
                for (t, buffer) in buffers.iter_mut().enumerate() {
                    let rows = block(t);
                    s.spawn(move || fill(buffer, rows));
                }
            });
        }
        for buffer in &buffers {
            if !buffer.is_empty() {
                sink(buffer)?;
            }
        }
        start = block(threads - 1).end;
    }
    Ok(())
}

/// Appends a float in its shortest round-trip form: plain for magnitudes in [1e-5, 1e16)
/// (and zero), exponent form otherwise.
fn push_f64(out: &mut String, v: f64) {
    let a = v.abs();
    let _ = if a == 0.0 || (1e-5..1e16).contains(&a) || !a.is_finite() {
        write!(out, "{v}")
    } else {
        write!(out, "{v:e}")
    };
}

/// Appends a name or label, in quotes (RFC 4180) when it would not read back as is.
fn push_text(out: &mut String, s: &str, delimiter: u8) {
    let needs_quotes = s.is_empty()
        || s.trim_ascii().len() != s.len()
        || s.bytes().any(|b| b == delimiter || b == b'"');
    if !needs_quotes {
        out.push_str(s);
        return;
    }
    out.push('"');
    for c in s.chars() {
        if c == '"' {
            out.push('"');
        }
        out.push(c);
    }
    out.push('"');
}

#[cfg(test)]
mod tests {
    use super::*;

    fn split(line: &str, delimiter: u8) -> Result<Vec<String>, &'static str> {
        let mut cells = Vec::new();
        split_cells(line, delimiter, &mut cells)?;
        Ok(cells.into_iter().map(Cow::into_owned).collect())
    }

    #[test]
    fn splitter_trims_and_unquotes() {
        assert_eq!(split(" a ,b,, c", b',').unwrap(), ["a", "b", "", "c"]);
        assert_eq!(split("a\t b \t", b'\t').unwrap(), ["a", "b", ""]);
        assert_eq!(
            split(r#" "x,y" , "say ""hi""" ,"",z"#, b',').unwrap(),
            ["x,y", r#"say "hi""#, "", "z"]
        );
        assert_eq!(split("\"a\"\t\" b \"", b'\t').unwrap(), ["a", " b "]);
        assert_eq!(split("\"a\",", b',').unwrap(), ["a", ""]);
        assert!(split("\"abc", b',').unwrap_err().contains("closing quote"));
        assert!(split("\"a\"b,c", b',').unwrap_err().contains("after"));
    }

    #[test]
    fn floats_are_shortest_and_round_trip() {
        for (v, s) in [
            (0.1, "0.1"),
            (-0.0, "-0"),
            (1.0, "1"),
            (1e-300, "1e-300"),
            (1.5e20, "1.5e20"),
            (12345.678, "12345.678"),
        ] {
            let mut out = String::new();
            push_f64(&mut out, v);
            assert_eq!(out, s);
            assert_eq!(out.parse::<f64>().unwrap().to_bits(), v.to_bits());
        }
    }

    #[test]
    fn text_is_quoted_only_when_needed() {
        let mut s = String::new();
        push_text(&mut s, "torso.roll", b',');
        push_text(&mut s, "a,b", b',');
        push_text(&mut s, " q\"", b'\t');
        assert_eq!(s, r#"torso.roll"a,b"" q""""#);
    }

    #[test]
    fn lines_skip_bom_comments_blanks_and_count_physical_lines() {
        let text = "\u{feff}# c\r\nh\r\n\r\n  \n1\n#x\n2";
        let got: Vec<_> = Lines::new(text).collect();
        assert_eq!(got, [(2, "h"), (5, "1"), (7, "2")]);
        assert_eq!(data_row_line(text, 1), Some(7));
        assert_eq!(data_row_line(text, 2), None);
    }

    #[test]
    fn sample_index_reads_core_messages() {
        let e = CoreError::InvalidData("sample 12: time is NaN".into());
        assert_eq!(sample_index(&e), Some(12));
        assert_eq!(sample_index(&CoreError::InvalidData("x".into())), None);
    }

    /// A roll table of `n` rows at 100 Hz, data from line 2.
    fn table(n: usize) -> String {
        let mut s = String::from("time\ta\tcmd.roll\tphase\trep\n");
        for i in 0..n {
            let phase = if i % 3 == 0 { "roll+" } else { "rest" };
            s.push_str(&format!("{}\t{}\t0.5\t{phase}\t0\n", i as f64 / 100.0, i));
        }
        s
    }

    fn parse_in(text: &str, pieces: usize) -> Result<Table, TableError> {
        parse_table_in(text, Path::new("t.tsv"), b'\t', Mode::Dataset, Some(pieces))
    }

    #[test]
    fn chunks_end_at_line_ends_and_cover_the_text() {
        let text = table(50);
        for n in 1..12 {
            let pieces = chunks(&text, n);
            assert!(pieces.len() <= n);
            assert_eq!(pieces.concat(), text);
            assert!(pieces[..pieces.len() - 1].iter().all(|p| p.ends_with('\n')));
        }
        assert_eq!(chunks("", 4), [""]);
    }

    #[test]
    fn pieces_parse_as_one() {
        let text = table(200);
        let one = parse_in(&text, 1).unwrap().cols;
        for n in [2, 3, 7, 16, 500] {
            let many = parse_in(&text, n).unwrap().cols;
            assert_eq!(many.time, one.time);
            assert_eq!(many.x, one.x);
            assert_eq!(many.u, one.u);
            assert_eq!(many.phases, one.phases);
            assert_eq!(many.reps, one.reps);
            assert_eq!(many.seen, one.seen);
        }
    }

    #[test]
    fn pieces_report_the_first_error_with_its_line() {
        let mut lines: Vec<String> = table(200).lines().map(String::from).collect();
        lines[150] = lines[150].replace("\t0.5\t", "\tx\t");
        lines[40] = lines[40].replace("\t0.5\t", "\tinf\t");
        lines[120] = "1.0\t0\t0\trest\t0".into();
        let text = lines.join("\n");
        for n in 1..=40 {
            let e = parse_in(&text, n).err().unwrap();
            assert!(
                matches!(e, TableError::NotFinite { line: 41, .. }),
                "{n}: {e}"
            );
        }
        lines[40] = lines[40].replace("\tinf\t", "\t0\t");
        let text = lines.join("\n");
        for n in 1..=40 {
            let e = parse_in(&text, n).err().unwrap();
            // Line 121 goes back to 1.0 s after line 120's 1.19 s; with many pieces, some
            // split falls between the two.
            assert!(
                matches!(
                    e,
                    TableError::TimeOrder {
                        line: 121,
                        previous_line: 120,
                        ..
                    }
                ),
                "{n}: {e}"
            );
        }
    }

    #[test]
    fn rows_are_emitted_in_order() {
        for n in [0, 1, ROWS_PER_BLOCK, 3 * ROWS_PER_BLOCK + 5] {
            let mut out = String::new();
            emit_rows(
                n,
                &mut |s: &str| {
                    out.push_str(s);
                    Ok(())
                },
                |i, buf| {
                    let _ = writeln!(buf, "{i}");
                },
            )
            .unwrap();
            let expected: String = (0..n).map(|i| format!("{i}\n")).collect();
            assert_eq!(out, expected);
        }
    }

    #[test]
    fn reps_accept_integral_decimals_only() {
        assert!(matches!(parse_rep("3"), Ok(3)));
        assert!(matches!(parse_rep("2.0"), Ok(2)));
        for bad in ["-1", "1.5", "abc", "1e20", "nan", "-0.5"] {
            assert!(matches!(parse_rep(bad), Err(CellProblem::BadRep)), "{bad}");
        }
        assert!(matches!(parse_rep(""), Err(CellProblem::Missing)));
    }
}
