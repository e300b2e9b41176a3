//! OptiTrack Motive CSV exports (format versions 1.1 to 1.24) into a [`MocapTake`].
//!
//! # The format
//!
//! ```text
//! Format Version,1.23,Take Name,test,...,Export Frame Rate,120,...,Rotation Type,Quaternion,Length Units,Meters,Coordinate Space,Global
//!
//! ,Type,Rigid Body,Rigid Body,...,Marker,...
//! ,Name,Rigid Body 1,Rigid Body 1,...,Unlabeled 1036,...
//! ,ID,1,1,...
//! ,,Rotation,Rotation,Rotation,Rotation,Position,Position,Position,Mean Marker Error,Position,...
//! Frame,Time (Seconds),X,Y,Z,W,X,Y,Z,,X,...
//! 0,0.000000,0.000035,0.000016,-0.000030,-1.000000,0.060002,...
//! ```
//!
//! * Line 1 is key/value pairs; every pair goes to [`MocapTake::metadata`] in order.
//!   The reader uses `Format Version`, `Export Frame Rate` (else `Capture Frame Rate`,
//!   else the rate of the time column), `Rotation Type` (`Quaternion`, or an Euler order
//!   `XYZ` … `ZYX`; absent: quaternion), `Length Units` (`Meters`, `Centimeters`,
//!   `Millimeters`; absent, as in old exports: metres) and `Coordinate Space` (`Global`;
//!   `Local` is refused with a clear error — export in global coordinates).
//! * Then, after blank lines, the column-description rows `Type`, `Name`, `ID` and
//!   optionally `Parent`, identified by their label in the first or second cell. Old
//!   exports (1.21 and before) leave the labels out: unlabelled rows then take the
//!   roles Type, Name, ID, Parent in order. The last unlabelled row before the axis row
//!   is the property row (`Rotation`, `Position`, `Mean Marker Error`,
//!   `Marker Quality`, …).
//! * The axis row starts with `Frame` and `Time` or `Time (Seconds)`; each other cell
//!   names the component (`X`, `Y`, `Z`, `W`) of its column.
//! * Data rows: frame number, time in seconds, then the columns. An empty cell is a
//!   missing value, and so are cells a short row leaves out — except on the file's last
//!   line when it has no line end: that row was cut off, and the file is refused as
//!   truncated.
//!
//! Columns are grouped into assets by (Type, Name, ID). An asset with `Rotation` and
//! `Position` columns is a rigid body (Motive's `Rigid Body` and skeleton `Bone`
//! assets); one with only `Position` is a marker (`Marker`, `Rigid Body Marker`,
//! `Bone Marker`). Other properties (marker errors and qualities) and assets with
//! neither are skipped; the skipped columns are listed in the metadata under
//! `bomi: skipped columns`. A pose is missing in a frame when any of its seven (or six)
//! cells is empty, or when its quaternion is zero or not finite (invalid data, DESIGN.md
//! §2); a marker when any of its three cells is empty. A cell that is not empty must be
//! a finite number, else the file is refused with an error naming the line and column.
//! Lines may end in CRLF; text that is not UTF-8 is read as Latin-1 (Windows exports),
//! so non-ASCII take names survive.
//!
//! # Conventions and the conversion applied
//!
//! Motive (1.7 and later) uses a right-handed, y-up frame; the calibration square's
//! long arm is +z and its short arm +x (CS-100/200/400 squares), and skeletons are
//! conventionally calibrated facing +z. The default conversion,
//! [`AxisConversion::Y_UP`], is `(x, y, z) ↦ (z, x, y)`: bomi's forward (x) is
//! Motive's +z, left (y) Motive's +x, up (z) Motive's +y — a proper rotation
//! (det +1), applied to positions as `C p` and to orientations as `C R Cᵀ` (a quaternion
//! `(x, y, z, w)` becomes `(z, x, y, w)`). A participant facing Motive's +z therefore
//! faces bomi's +x. Exports made with another *Axis Convention* (e.g. Visual3D's z-up)
//! set [`MotiveOptions::axes`] to [`AxisConversion::IDENTITY`] or
//! [`AxisConversion::up`]. Lengths are scaled to metres from `Length Units`.
//!
//! Euler rotation types read the three angles (degrees) by their axis letters, whatever
//! the column order, and compose them *intrinsically* in the named order — `XYZ` is
//! `Rx(x) Ry(y) Rz(z)`, as [`rotation_from_euler`] defines. Motive's documentation does
//! not say whether its orders are intrinsic or extrinsic; where it matters, export
//! quaternions, which are unambiguous.
//!
//! Times are the file's own (`Time` column) minus the first row's, and must not
//! decrease. Memory is bounded by the file: nothing is allocated from a count the header
//! claims.
//!
//! # Speed
//!
//! Rows are split at commas in one pass, and plain decimals take an exact fast path
//! (`m / 10ᵏ` with both terms exact, so the result is bit-identical to
//! [`str::parse`]; see `decimal.rs`). Files of more than 16 384 rows are parsed in chunks on scoped
//! threads, one per core (at most 16); the take and the error reported (the first in
//! file order) are the same as a sequential parse gives.

use std::collections::HashMap;
use std::path::Path;

use bomi_core::geometry::{quat_from_xyzw, rotation_from_euler, EulerOrder, Pose, Rotation, Vec3};

use crate::decimal::{fast_decimal, parse_f64};
use crate::mocap::{
    decode_text, describe_axes, describe_scale, read_bytes, AxisConversion, ImportError,
    MarkerTrack, MocapTake, RigidBodyTrack,
};

/// Options for reading a Motive CSV export.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MotiveOptions {
    /// The axis change from the export's axes to bomi's; default
    /// [`AxisConversion::Y_UP`] (Motive's own y-up frame, `(x, y, z) ↦ (z, x, y)`).
    pub axes: AxisConversion,
}

impl Default for MotiveOptions {
    fn default() -> Self {
        MotiveOptions {
            axes: AxisConversion::Y_UP,
        }
    }
}

/// Format versions the reader was written for (others are read the same way, and the
/// version is kept in [`MocapTake::format`]).
pub const KNOWN_VERSIONS: &[&str] = &["1.1", "1.2", "1.21", "1.22", "1.23", "1.24"];

/// Reads a Motive CSV export. See the module docs for the format and the conversion.
pub fn read_motive_csv(path: &Path, options: &MotiveOptions) -> Result<MocapTake, ImportError> {
    let bytes = read_bytes(path)?;
    parse_motive_csv(&bytes, path, options)
}

/// Parses the bytes of a Motive CSV export; `path` only names the file in errors and in
/// [`MocapTake::source`].
pub fn parse_motive_csv(
    bytes: &[u8],
    path: &Path,
    options: &MotiveOptions,
) -> Result<MocapTake, ImportError> {
    let text = decode_text(bytes);
    Parser { path, options }.parse(&text)
}

/// How rotations are written.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum RotationType {
    Quaternion,
    Euler(EulerOrder),
}

/// The role of a column-description row.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Role {
    Type,
    Name,
    Id,
    Parent,
}

/// A rigid body's columns (0-based cell indices).
struct BodyCols {
    name: String,
    kind: String,
    /// Quaternion x, y, z, w, or Euler angles about x, y, z (w unused).
    rot: [usize; 4],
    pos: [usize; 3],
}

/// A marker's columns.
struct MarkerCols {
    name: String,
    kind: String,
    pos: [usize; 3],
}

/// What parsing a data row needs to know.
struct RowCtx<'a> {
    ncols: usize,
    axis_no: usize,
    /// The number of the file's last line.
    last_no: usize,
    /// Whether the file ends without a line end (a cut-off last row).
    cut_at_end: bool,
    rotation_type: RotationType,
    scale: f64,
    axes: AxisConversion,
    col_desc: &'a [String],
    bodies: &'a [BodyCols],
    markers: &'a [MarkerCols],
}

/// The parsed rows of one chunk of the data: raw times (seconds, as in the file), one
/// pose or position per row for each body and marker.
struct Chunk {
    times: Vec<f64>,
    first_frame: Option<String>,
    poses: Vec<Vec<Option<Pose>>>,
    positions: Vec<Vec<Option<Vec3>>>,
    /// The error that stopped the chunk, if one did.
    error: Option<ImportError>,
}

/// Fewer rows than this are parsed on the calling thread.
const PARALLEL_MIN_ROWS: usize = 16_384;

/// Splits a CSV line into cells, RFC 4180 quotes allowed (a quoted cell may contain
/// commas and doubled quotes). Errors with a message on an unterminated quote.
fn split_quoted(line: &str) -> Result<Vec<String>, String> {
    let mut cells = Vec::new();
    let mut cur = String::new();
    let mut chars = line.chars().peekable();
    let mut in_quotes = false;
    let mut quoted_cell = false;
    while let Some(c) = chars.next() {
        if in_quotes {
            if c == '"' {
                if chars.peek() == Some(&'"') {
                    chars.next();
                    cur.push('"');
                } else {
                    in_quotes = false;
                }
            } else {
                cur.push(c);
            }
        } else if c == '"' && !quoted_cell && cur.trim().is_empty() {
            cur.clear();
            in_quotes = true;
            quoted_cell = true;
        } else if c == ',' {
            cells.push(std::mem::take(&mut cur));
            quoted_cell = false;
        } else {
            cur.push(c);
        }
    }
    if in_quotes {
        return Err("a quoted cell is not closed (a `\"` is missing)".into());
    }
    cells.push(cur);
    Ok(cells)
}

/// Splits one line into cells: the fast path without quotes.
fn cells_of(line: &str) -> Result<Vec<String>, String> {
    if line.contains('"') {
        split_quoted(line)
    } else {
        Ok(line.split(',').map(str::to_string).collect())
    }
}

/// Splits a line without quotes at its commas into `out` (cleared first): one pass
/// over the bytes, cheaper than [`str::split`] for many short cells.
fn split_commas<'a>(line: &'a str, out: &mut Vec<&'a str>) {
    out.clear();
    let b = line.as_bytes();
    let mut start = 0;
    for (i, &c) in b.iter().enumerate() {
        if c == b',' {
            // Commas are ASCII, so both ends are character boundaries.
            out.push(&line[start..i]);
            start = i + 1;
        }
    }
    out.push(&line[start..]);
}

/// The lines of the text with their 1-based numbers, CR stripped.
fn numbered_lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    text.split('\n')
        .enumerate()
        .map(|(i, l)| (i + 1, l.strip_suffix('\r').unwrap_or(l)))
}

fn is_blank(line: &str) -> bool {
    line.trim().is_empty()
}

struct Parser<'a> {
    path: &'a Path,
    options: &'a MotiveOptions,
}

impl Parser<'_> {
    fn err(&self, line: usize, message: impl Into<String>) -> ImportError {
        ImportError::text(self.path, line, message)
    }

    fn cell_err(&self, line: usize, col: usize, what: &str, message: String) -> ImportError {
        ImportError::Text {
            path: self.path.to_path_buf(),
            line,
            column: Some(if what.is_empty() {
                format!("{}", col + 1)
            } else {
                format!("{} ({what})", col + 1)
            }),
            message,
        }
    }

    fn parse(&self, text: &str) -> Result<MocapTake, ImportError> {
        let mut lines = numbered_lines(text);

        // Line 1: key/value header.
        let (first_no, first) = lines.next().filter(|(_, l)| !is_blank(l)).ok_or_else(|| {
            self.err(
                1,
                "the file is empty; a Motive CSV export starts with `Format Version,...`",
            )
        })?;
        let header = cells_of(first).map_err(|m| self.err(first_no, m))?;
        if header.first().map(|c| c.trim()) != Some("Format Version") {
            return Err(self.err(
                first_no,
                format!(
                    "not an OptiTrack Motive CSV export: the first line must start with \
                     `Format Version`, found `{}`",
                    header
                        .first()
                        .map_or("", |c| c.trim())
                        .chars()
                        .take(40)
                        .collect::<String>()
                ),
            ));
        }
        let mut metadata: Vec<(String, String)> = header
            .chunks(2)
            .filter(|kv| !kv[0].trim().is_empty())
            .map(|kv| {
                (
                    kv[0].trim().to_string(),
                    kv.get(1).map_or("", |v| v.trim()).to_string(),
                )
            })
            .collect();
        let meta = |key: &str| -> Option<String> {
            metadata
                .iter()
                .find(|(k, _)| k.eq_ignore_ascii_case(key))
                .map(|(_, v)| v.clone())
                .filter(|v| !v.is_empty())
        };
        let version = meta("Format Version").unwrap_or_default();
        let rotation_type = match meta("Rotation Type") {
            None => RotationType::Quaternion,
            Some(t) if t.eq_ignore_ascii_case("quaternion") => RotationType::Quaternion,
            Some(t) => match EulerOrder::parse(&t) {
                Ok(o) => RotationType::Euler(o),
                Err(_) => {
                    return Err(self.err(
                        first_no,
                        format!(
                            "unknown Rotation Type `{t}`; expected Quaternion or an Euler order \
                             (XYZ, XZY, YXZ, YZX, ZXY, ZYX)"
                        ),
                    ))
                }
            },
        };
        let (unit_name, scale) = match meta("Length Units") {
            None => ("m (no Length Units given: metres assumed)".to_string(), 1.0),
            Some(u) => {
                let scale = match u.to_ascii_lowercase().as_str() {
                    "meters" | "metres" | "meter" | "metre" | "m" => 1.0,
                    "centimeters" | "centimetres" | "centimeter" | "centimetre" | "cm" => 0.01,
                    "millimeters" | "millimetres" | "millimeter" | "millimetre" | "mm" => 0.001,
                    "inches" | "inch" | "in" => 0.0254,
                    _ => {
                        return Err(self.err(
                            first_no,
                            format!(
                                "unknown Length Units `{u}`; expected Meters, Centimeters or \
                                 Millimeters"
                            ),
                        ))
                    }
                };
                (u, scale)
            }
        };
        if let Some(space) = meta("Coordinate Space") {
            if !space.eq_ignore_ascii_case("global") {
                return Err(self.err(
                    first_no,
                    format!(
                        "Coordinate Space `{space}` is not supported: bomi needs world poses; \
                         export the take again with Coordinate Space Global"
                    ),
                ));
            }
        }
        let header_rate = ["Export Frame Rate", "Capture Frame Rate"]
            .iter()
            .find_map(|k| meta(k).map(|v| (k, v)));
        let header_rate = match header_rate {
            None => None,
            Some((k, v)) => match v.parse::<f64>() {
                Ok(r) if r.is_finite() && r > 0.0 => Some(r),
                _ => return Err(self.err(first_no, format!("{k} `{v}` is not a positive number"))),
            },
        };

        // Column-description rows, up to the axis row.
        let mut desc_rows: Vec<(usize, Vec<String>)> = Vec::new();
        let (axis_no, axis) = loop {
            let Some((no, line)) = lines.next() else {
                return Err(self.err(
                    first_no,
                    "no axis row (`Frame,Time,...`) found: the file ends in its header",
                ));
            };
            if is_blank(line) {
                continue;
            }
            let cells = cells_of(line).map_err(|m| self.err(no, m))?;
            if cells.first().map(|c| c.trim()) == Some("Frame") {
                break (no, cells);
            }
            if desc_rows.len() >= 16 {
                return Err(self.err(
                    no,
                    "no axis row (`Frame,Time,...`) within the first 16 header rows",
                ));
            }
            desc_rows.push((no, cells));
        };
        if !axis.get(1).is_some_and(|c| c.trim().starts_with("Time")) {
            return Err(self.cell_err(
                axis_no,
                1,
                "",
                format!(
                    "the second cell of the axis row must be `Time` or `Time (Seconds)`, found `{}`",
                    axis.get(1).map_or("", |c| c.trim())
                ),
            ));
        }

        // Assign roles to the description rows.
        let label_of = |cells: &[String]| -> Option<Role> {
            let l = cells
                .iter()
                .take(2)
                .map(|c| c.trim())
                .find(|c| !c.is_empty())?;
            match l.to_ascii_lowercase().as_str() {
                "type" => Some(Role::Type),
                "name" => Some(Role::Name),
                "id" => Some(Role::Id),
                "parent" => Some(Role::Parent),
                _ => None,
            }
        };
        let mut roles: HashMap<usize, Role> = HashMap::new();
        let mut unlabelled: Vec<usize> = Vec::new();
        for (i, (no, cells)) in desc_rows.iter().enumerate() {
            match label_of(cells) {
                Some(role) => {
                    if roles.values().any(|r| *r == role) {
                        return Err(self.err(*no, format!("a second `{role:?}` row")));
                    }
                    roles.insert(i, role);
                }
                None => unlabelled.push(i),
            }
        }
        let property_row = unlabelled.pop();
        let free_roles: Vec<Role> = [Role::Type, Role::Name, Role::Id, Role::Parent]
            .into_iter()
            .filter(|r| !roles.values().any(|x| x == r))
            .collect();
        let mut free = free_roles.into_iter();
        for i in unlabelled {
            match free.next() {
                Some(r) => {
                    roles.insert(i, r);
                }
                None => {
                    return Err(self.err(
                        desc_rows[i].0,
                        "too many column-description rows: expected Type, Name, ID, an optional \
                         Parent and the property row before the `Frame,Time` row",
                    ))
                }
            }
        }
        let row_for = |role: Role| -> Option<&Vec<String>> {
            roles
                .iter()
                .find(|(_, r)| **r == role)
                .map(|(i, _)| &desc_rows[*i].1)
        };
        let cell = |row: Option<&Vec<String>>, c: usize| -> String {
            row.and_then(|r| r.get(c))
                .map_or("", |s| s.trim())
                .to_string()
        };
        let types = row_for(Role::Type);
        let names = row_for(Role::Name);
        let ids = row_for(Role::Id);
        let props = property_row.map(|i| &desc_rows[i].1);
        let prop_line = property_row.map_or(axis_no, |i| desc_rows[i].0);

        // Group the columns into assets.
        struct Asset {
            kind: String,
            name: String,
            first_col: usize,
            /// (property lower-case, axis letter) → column.
            cols: HashMap<(String, char), usize>,
        }
        let ncols = axis.len();
        let mut assets: Vec<Asset> = Vec::new();
        let mut index: HashMap<(String, String, String), usize> = HashMap::new();
        let mut skipped: Vec<String> = Vec::new();
        // What each column holds, for error messages: `Rigid Body 1 Position X`.
        let mut col_desc: Vec<String> = vec!["Frame".into(), "Time".into()];
        for (c, axis_cell) in axis.iter().enumerate().skip(2) {
            let axis_name = axis_cell.trim();
            let kind = cell(types, c);
            let name = cell(names, c);
            let id = cell(ids, c);
            let prop = cell(props, c);
            col_desc.push(format!("{name} {prop} {axis_name}").trim().to_string());
            if axis_name.is_empty() && prop.is_empty() && kind.is_empty() && name.is_empty() {
                continue;
            }
            let letter = match axis_name {
                "X" | "x" => 'X',
                "Y" | "y" => 'Y',
                "Z" | "z" => 'Z',
                "W" | "w" => 'W',
                _ => '?',
            };
            let p = prop.to_ascii_lowercase();
            if (p != "rotation" && p != "position") || letter == '?' {
                skipped.push(
                    format!("{} {} {}", name, prop, axis_name)
                        .trim()
                        .to_string(),
                );
                continue;
            }
            let key = (kind.clone(), name.clone(), id);
            let ai = *index.entry(key).or_insert_with(|| {
                assets.push(Asset {
                    kind: kind.clone(),
                    name: name.clone(),
                    first_col: c,
                    cols: HashMap::new(),
                });
                assets.len() - 1
            });
            if assets[ai].cols.insert((p.clone(), letter), c).is_some() {
                return Err(self.cell_err(
                    axis_no,
                    c,
                    &format!("{name} {prop} {axis_name}"),
                    format!("asset `{name}` ({kind}) has two {prop} {axis_name} columns"),
                ));
            }
        }

        let mut bodies: Vec<BodyCols> = Vec::new();
        let mut markers: Vec<MarkerCols> = Vec::new();
        for a in &assets {
            let get = |p: &str, l: char| a.cols.get(&(p.to_string(), l)).copied();
            let has = |p: &str| a.cols.keys().any(|(q, _)| q == p);
            let label = if a.name.is_empty() {
                format!("column {}", a.first_col + 1)
            } else {
                a.name.clone()
            };
            let need = |p: &str, letters: &[char]| -> Result<Vec<usize>, ImportError> {
                letters
                    .iter()
                    .map(|&l| {
                        get(p, l).ok_or_else(|| {
                            self.err(
                                prop_line,
                                format!(
                                    "asset `{label}` ({}) has {} columns but none for {l}",
                                    a.kind, p
                                ),
                            )
                        })
                    })
                    .collect()
            };
            if has("rotation") {
                if !has("position") {
                    return Err(self.err(
                        prop_line,
                        format!(
                            "asset `{label}` ({}) has Rotation columns but no Position columns",
                            a.kind
                        ),
                    ));
                }
                let rot = match rotation_type {
                    RotationType::Quaternion => need("rotation", &['X', 'Y', 'Z', 'W'])?,
                    RotationType::Euler(_) => {
                        let mut v = need("rotation", &['X', 'Y', 'Z'])?;
                        v.push(usize::MAX);
                        v
                    }
                };
                let pos = need("position", &['X', 'Y', 'Z'])?;
                bodies.push(BodyCols {
                    name: label,
                    kind: a.kind.clone(),
                    rot: [rot[0], rot[1], rot[2], rot[3]],
                    pos: [pos[0], pos[1], pos[2]],
                });
            } else {
                let pos = need("position", &['X', 'Y', 'Z'])?;
                markers.push(MarkerCols {
                    name: label,
                    kind: a.kind.clone(),
                    pos: [pos[0], pos[1], pos[2]],
                });
            }
        }

        // Data rows, in parallel chunks when there are many.
        let rows: Vec<(usize, &str)> = lines.filter(|(_, l)| !is_blank(l)).collect();
        let ctx = RowCtx {
            ncols,
            axis_no,
            last_no: text.matches('\n').count() + 1,
            cut_at_end: !text.ends_with('\n'),
            rotation_type,
            scale,
            axes: self.options.axes,
            col_desc: &col_desc,
            bodies: &bodies,
            markers: &markers,
        };
        let chunks = self.parse_rows(&rows, &ctx);
        let n = rows.len();
        let mut time: Vec<f64> = Vec::new();
        let mut poses: Vec<Vec<Option<Pose>>> = bodies.iter().map(|_| Vec::new()).collect();
        let mut positions: Vec<Vec<Option<Vec3>>> = markers.iter().map(|_| Vec::new()).collect();
        let mut first_frame: Option<String> = None;
        for (start, chunk) in chunks {
            if let (Some(&prev), Some(&first)) = (time.last(), chunk.times.first()) {
                if first < prev {
                    return Err(self.cell_err(
                        rows[start].0,
                        1,
                        "Time",
                        format!("time {first} s is before the previous row's {prev} s"),
                    ));
                }
            }
            // The rows of a chunk are before its error: the first error in file order
            // is reported.
            if let Some(e) = chunk.error {
                return Err(e);
            }
            if first_frame.is_none() {
                first_frame = chunk.first_frame;
            }
            if start == 0 {
                // The first chunk's columns become the take's, grown in place for the
                // others (no copy of the first, the largest part with one thread).
                time = chunk.times;
                time.reserve_exact(n - time.len());
                poses = chunk.poses;
                positions = chunk.positions;
                for v in &mut poses {
                    v.reserve_exact(n - v.len());
                }
                for v in &mut positions {
                    v.reserve_exact(n - v.len());
                }
                continue;
            }
            time.extend_from_slice(&chunk.times);
            for (all, part) in poses.iter_mut().zip(chunk.poses) {
                all.extend(part);
            }
            for (all, part) in positions.iter_mut().zip(chunk.positions) {
                all.extend(part);
            }
        }
        let t0 = time.first().copied().unwrap_or(0.0);
        for t in &mut time {
            *t -= t0;
        }
        let axes = self.options.axes;

        let rate_hz = match header_rate {
            Some(r) => r,
            None if time.len() >= 2 && time[time.len() - 1] > 0.0 => {
                (time.len() - 1) as f64 / time[time.len() - 1]
            }
            None => {
                return Err(self.err(
                    first_no,
                    "no Export Frame Rate or Capture Frame Rate in the header, and too few \
                     rows to measure the rate",
                ))
            }
        };
        if let Some(f) = first_frame {
            metadata.push(("bomi: first frame".into(), f));
        }
        if !skipped.is_empty() {
            metadata.push(("bomi: skipped columns".into(), skipped.join("; ")));
        }
        let rotation_words = match rotation_type {
            RotationType::Quaternion => "quaternions".to_string(),
            RotationType::Euler(o) => format!("Euler {o} (intrinsic, degrees)"),
        };
        metadata.push(("bomi: rotations".into(), rotation_words));
        Ok(MocapTake {
            source: self.path.display().to_string(),
            format: format!("motive-csv {version}"),
            rate_hz,
            time,
            bodies: bodies
                .into_iter()
                .zip(poses)
                .map(|(b, poses)| RigidBodyTrack {
                    name: b.name,
                    kind: b.kind,
                    parent: None,
                    poses,
                })
                .collect(),
            markers: markers
                .into_iter()
                .zip(positions)
                .map(|(m, positions)| MarkerTrack {
                    name: m.name,
                    kind: m.kind,
                    positions,
                })
                .collect(),
            conversion: format!(
                "{}; lengths {}",
                describe_axes(&axes, "Motive"),
                describe_scale(&unit_name, scale)
            ),
            metadata,
        })
    }

    /// Parses the data rows, split into chunks over the available cores when there are
    /// many; returns each chunk with the index of its first row, in file order.
    fn parse_rows(&self, rows: &[(usize, &str)], ctx: &RowCtx<'_>) -> Vec<(usize, Chunk)> {
        let threads = std::thread::available_parallelism()
            .map_or(1, |n| n.get())
            .min(16);
        if threads < 2 || rows.len() < PARALLEL_MIN_ROWS {
            return vec![(0, self.parse_chunk(rows, ctx))];
        }
        let size = rows.len().div_ceil(threads).max(PARALLEL_MIN_ROWS / 4);
        std::thread::scope(|s| {
            let handles: Vec<_> = rows
                .chunks(size)
                .map(|part| s.spawn(move || self.parse_chunk(part, ctx)))
                .collect();
            handles
                .into_iter()
                .enumerate()
                .map(|(k, h)| {
                    (
                        k * size,
                        h.join().unwrap_or_else(|e| std::panic::resume_unwind(e)),
                    )
                })
                .collect()
        })
    }

    /// Parses consecutive data rows; a bad row stops the chunk, with the rows before it
    /// kept and the error in [`Chunk::error`].
    fn parse_chunk(&self, rows: &[(usize, &str)], ctx: &RowCtx<'_>) -> Chunk {
        let mut chunk = Chunk {
            times: Vec::with_capacity(rows.len()),
            first_frame: None,
            poses: ctx
                .bodies
                .iter()
                .map(|_| Vec::with_capacity(rows.len()))
                .collect(),
            positions: ctx
                .markers
                .iter()
                .map(|_| Vec::with_capacity(rows.len()))
                .collect(),
            error: None,
        };
        if let Err(e) = self.parse_chunk_into(rows, ctx, &mut chunk) {
            chunk.error = Some(e);
        }
        chunk
    }

    fn parse_chunk_into(
        &self,
        rows: &[(usize, &str)],
        ctx: &RowCtx<'_>,
        chunk: &mut Chunk,
    ) -> Result<(), ImportError> {
        let ncols = ctx.ncols;
        let col_desc = ctx.col_desc;
        let mut prev_t = f64::NEG_INFINITY;
        let mut fast: Vec<&str> = Vec::new();
        for &(no, line) in rows {
            let owned: Vec<String>;
            let quoted: Vec<&str>;
            let cells: &[&str] = if line.contains('"') {
                owned = split_quoted(line).map_err(|m| self.err(no, m))?;
                quoted = owned.iter().map(String::as_str).collect();
                &quoted
            } else {
                split_commas(line, &mut fast);
                &fast
            };
            if no == ctx.last_no && ctx.cut_at_end && cells.len() < ncols {
                return Err(self.err(
                    no,
                    format!(
                        "the last row is incomplete ({} of {ncols} cells, and no line end): \
                         the file is truncated",
                        cells.len()
                    ),
                ));
            }
            if cells.len() > ncols {
                if let Some(extra) = cells[ncols..].iter().position(|c| !c.trim().is_empty()) {
                    return Err(self.cell_err(
                        no,
                        ncols + extra,
                        "",
                        format!(
                            "the row has a value beyond the {ncols} columns the axis row (line {}) declares",
                            ctx.axis_no
                        ),
                    ));
                }
            }
            let frame_cell = cells[0].trim();
            if frame_cell.parse::<u64>().is_err() {
                return Err(self.cell_err(
                    no,
                    0,
                    "Frame",
                    format!("`{frame_cell}` is not a frame number"),
                ));
            }
            let t = self
                .number(cells, no, 1, col_desc)?
                .ok_or_else(|| self.cell_err(no, 1, "Time", "the time is missing".to_string()))?;
            if chunk.first_frame.is_none() {
                chunk.first_frame = Some(frame_cell.to_string());
            }
            if t < prev_t {
                return Err(self.cell_err(
                    no,
                    1,
                    "Time",
                    format!("time {t} s is before the previous row's {prev_t} s"),
                ));
            }
            prev_t = t;
            chunk.times.push(t);

            for (b, out) in ctx.bodies.iter().zip(&mut chunk.poses) {
                let pos = self.triple(cells, no, &b.pos, col_desc)?;
                let rot = match ctx.rotation_type {
                    RotationType::Quaternion => {
                        let mut q = [0.0; 4];
                        let mut complete = true;
                        for (k, &c) in b.rot.iter().enumerate() {
                            match self.number(cells, no, c, col_desc)? {
                                Some(v) => q[k] = v,
                                None => complete = false,
                            }
                        }
                        if complete {
                            quat_from_xyzw(q).ok()
                        } else {
                            None
                        }
                    }
                    RotationType::Euler(order) => {
                        let cols = [b.rot[0], b.rot[1], b.rot[2]];
                        self.triple(cells, no, &cols, col_desc)?
                            .map(|deg| euler_rotation(order, &deg))
                    }
                };
                out.push(match (pos, rot) {
                    (Some(p), Some(r)) => Some(ctx.axes.pose(&Pose::new(p * ctx.scale, r))),
                    _ => None,
                });
            }
            for (m, out) in ctx.markers.iter().zip(&mut chunk.positions) {
                let pos = self.triple(cells, no, &m.pos, col_desc)?;
                out.push(pos.map(|p| ctx.axes.vector(&(p * ctx.scale))));
            }
        }
        Ok(())
    }

    /// The number in cell `c`: `None` when empty or absent; an error when not a finite
    /// number, naming the column by `desc[c]`.
    fn number(
        &self,
        cells: &[&str],
        line: usize,
        c: usize,
        desc: &[String],
    ) -> Result<Option<f64>, ImportError> {
        let Some(s) = cells.get(c) else {
            return Ok(None);
        };
        if s.is_empty() {
            return Ok(None);
        }
        if let Some(v) = fast_decimal(s.as_bytes()) {
            return Ok(Some(v));
        }
        let s = s.trim();
        if s.is_empty() {
            return Ok(None);
        }
        match parse_f64(s) {
            Ok(v) if v.is_finite() => Ok(Some(v)),
            r => Err(self.cell_err(
                line,
                c,
                desc.get(c).map_or("", String::as_str),
                if r.is_ok() {
                    format!("`{s}` is not a finite number")
                } else {
                    format!("`{s}` is not a number")
                },
            )),
        }
    }

    /// Three numbers; `None` unless all three are present.
    fn triple(
        &self,
        cells: &[&str],
        line: usize,
        cols: &[usize; 3],
        desc: &[String],
    ) -> Result<Option<Vec3>, ImportError> {
        let mut v = Vec3::zeros();
        let mut complete = true;
        for (k, &c) in cols.iter().enumerate() {
            match self.number(cells, line, c, desc)? {
                Some(x) => v[k] = x,
                None => complete = false,
            }
        }
        Ok(complete.then_some(v))
    }
}

/// The rotation of Euler angles given per axis (`deg[0]` about x, `deg[1]` about y,
/// `deg[2]` about z, degrees), composed intrinsically in `order`.
fn euler_rotation(order: EulerOrder, deg: &Vec3) -> Rotation {
    let axes = order.axes();
    let a = |k: usize| deg[axes[k].index()].to_radians();
    rotation_from_euler(order, [a(0), a(1), a(2)])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quoted_cells() {
        assert_eq!(
            split_quoted(r#"a,"b,c","d""e",,"#).unwrap(),
            vec!["a", "b,c", "d\"e", "", ""]
        );
        assert!(split_quoted(r#"a,"b"#).is_err());
    }
}
