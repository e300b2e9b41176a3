//! The study's TSV files: a header row, then rows of tab-separated cells; `n/a` for a
//! missing value (BIDS). Rows are appended with one `write` each, so that concurrent
//! writers (the studio and a CLI command) never interleave inside a line.

use std::io::Write as _;
use std::path::Path;

use super::StudyError;

/// A missing value.
pub(crate) const NA: &str = "n/a";

/// One data row.
#[derive(Debug, Clone)]
pub(crate) struct Row {
    /// The 1-based line in the file.
    pub line: usize,
    /// The cells, padded with empty cells (or cut) to the header's width.
    pub cells: Vec<String>,
    /// The number of cells the line really had.
    pub width: usize,
}

/// A whole TSV file.
#[derive(Debug, Clone)]
pub(crate) struct Table {
    pub header: Vec<String>,
    pub rows: Vec<Row>,
}

impl Table {
    /// Reads a table. Errors: the file cannot be read, or it has no header. Rows of the
    /// wrong width are kept (see [`Row::width`]); blank lines are skipped.
    pub fn read(path: &Path) -> Result<Table, StudyError> {
        let text =
            std::fs::read_to_string(path).map_err(|e| StudyError::io(path, "read the file", e))?;
        Table::parse(path, &text)
    }

    /// Parses the text of a table read from `path`.
    pub fn parse(path: &Path, text: &str) -> Result<Table, StudyError> {
        let mut lines = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty());
        let Some((_, head)) = lines.next() else {
            return Err(StudyError::Parse {
                path: path.to_path_buf(),
                line: Some(1),
                message: "the file has no header row".into(),
            });
        };
        let header: Vec<String> = head.split('\t').map(|c| c.trim().to_string()).collect();
        let rows = lines
            .map(|(i, l)| {
                let mut cells: Vec<String> = l.split('\t').map(|c| c.trim().to_string()).collect();
                let width = cells.len();
                cells.resize(header.len(), String::new());
                Row {
                    line: i + 1,
                    cells,
                    width,
                }
            })
            .collect();
        Ok(Table { header, rows })
    }

    /// The table at `path`, or an empty one with `columns` when the file does not exist.
    /// Errors: an existing file that lacks one of `columns`.
    pub fn read_or_new(path: &Path, columns: &[&str]) -> Result<Table, StudyError> {
        if !path.exists() {
            return Ok(Table {
                header: columns.iter().map(|c| c.to_string()).collect(),
                rows: vec![],
            });
        }
        let table = Table::read(path)?;
        if let Some(c) = columns.iter().find(|c| table.column(c).is_none()) {
            return Err(StudyError::Parse {
                path: path.to_path_buf(),
                line: Some(1),
                message: format!("the header lacks the column `{c}`"),
            });
        }
        Ok(table)
    }

    /// The index of a column.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }

    /// The index of a column, added (empty in every row) when missing.
    pub fn column_or_add(&mut self, name: &str) -> usize {
        if let Some(i) = self.column(name) {
            return i;
        }
        self.header.push(name.to_string());
        for r in &mut self.rows {
            r.cells.push(NA.to_string());
        }
        self.header.len() - 1
    }

    /// One line in header order: the given values, `n/a` for every other column.
    pub fn padded(&self, values: &[(&str, &str)]) -> String {
        self.header
            .iter()
            .map(|h| {
                values
                    .iter()
                    .find(|(k, _)| k == h)
                    .map_or(NA, |(_, v)| if v.is_empty() { NA } else { v })
            })
            .collect::<Vec<_>>()
            .join("\t")
    }

    /// Appends a row in memory (see [`Table::padded`]).
    pub fn push(&mut self, values: &[(&str, &str)]) {
        let line = self.padded(values);
        let cells: Vec<String> = line.split('\t').map(String::from).collect();
        self.rows.push(Row {
            line: self.rows.last().map_or(2, |r| r.line + 1),
            width: cells.len(),
            cells,
        });
    }

    /// Writes the header alone when the file does not exist yet.
    pub fn ensure_file(&self, path: &Path) -> Result<(), StudyError> {
        if path.exists() {
            return Ok(());
        }
        write_atomic(path, &format!("{}\n", self.header.join("\t")))
    }

    /// Replaces the file with this table.
    pub fn write(&self, path: &Path) -> Result<(), StudyError> {
        let mut text = self.header.join("\t");
        text.push('\n');
        for r in &self.rows {
            text.push_str(&r.cells.join("\t"));
            text.push('\n');
        }
        write_atomic(path, &text)
    }
}

/// One row's cells by column name.
pub(crate) struct Cells<'a> {
    header: &'a [String],
    cells: &'a [String],
}

impl<'a> Cells<'a> {
    /// The value of a column, `None` for a missing column or an empty or `n/a` cell.
    pub fn get(&self, name: &str) -> Option<&'a str> {
        let i = self.header.iter().position(|h| h == name)?;
        value(&self.cells[i])
    }
}

impl Table {
    /// The cells of `row` by column name.
    pub fn cells<'a>(&'a self, row: &'a Row) -> Cells<'a> {
        Cells {
            header: &self.header,
            cells: &row.cells,
        }
    }
}

/// A cell's text, or `None` for an empty or `n/a` cell.
pub(crate) fn value(cell: &str) -> Option<&str> {
    (!cell.is_empty() && cell != NA).then_some(cell)
}

/// Checks that a value fits in one cell: no tab or line break.
pub(crate) fn check_cell(v: &str) -> Result<(), StudyError> {
    if v.contains(['\t', '\n', '\r']) {
        return Err(StudyError::InvalidValue(format!(
            "{v:?}: a value of a study table cannot hold a tab or a line break"
        )));
    }
    Ok(())
}

/// A number as the tables write it: the shortest text that reads back to the same value.
pub(crate) fn num(x: f64) -> String {
    format!("{x}")
}

/// Appends `line` and a newline to `path` in one write (a newline first when the file
/// does not end with one).
pub(crate) fn append_line(path: &Path, line: &str) -> Result<(), StudyError> {
    let ends_open = std::fs::read(path)
        .map(|b| b.last().is_some_and(|c| *c != b'\n'))
        .unwrap_or(false);
    let mut text = String::with_capacity(line.len() + 2);
    if ends_open {
        text.push('\n');
    }
    text.push_str(line);
    text.push('\n');
    let mut f = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(path)
        .map_err(|e| StudyError::io(path, "open the file for appending", e))?;
    f.write_all(text.as_bytes())
        .map_err(|e| StudyError::io(path, "append to the file", e))
}

/// Writes `text` to `path` through a temporary file beside it and a rename, so that a
/// reader never sees half a file.
pub(crate) fn write_atomic(path: &Path, text: &str) -> Result<(), StudyError> {
    let name = path
        .file_name()
        .map_or_else(|| "file".into(), |n| n.to_string_lossy().into_owned());
    let tmp = path.with_file_name(format!(".{name}.{}.tmp", std::process::id()));
    std::fs::write(&tmp, text).map_err(|e| StudyError::io(&tmp, "write the file", e))?;
    std::fs::rename(&tmp, path).map_err(|e| StudyError::io(path, "replace the file", e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_pad_and_values() {
        let t = Table::parse(Path::new("x.tsv"), "a\tb\n1\t2\n\n3\n").unwrap();
        assert_eq!(t.header, ["a", "b"]);
        assert_eq!(t.rows.len(), 2);
        assert_eq!((t.rows[1].line, t.rows[1].width), (4, 1));
        assert_eq!(t.rows[1].cells, ["3", ""]);
        assert_eq!(t.padded(&[("b", "x")]), "n/a\tx");
        assert_eq!(value("n/a"), None);
        assert_eq!(value("1"), Some("1"));
        assert!(check_cell("a\tb").is_err());
        assert!(Table::parse(Path::new("x.tsv"), "\n").is_err());
        assert_eq!(num(0.1), "0.1");
    }
}
