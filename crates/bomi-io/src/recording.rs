//! Recordings: one MCAP file per session (DESIGN.md §8, §10), written so that a killed
//! process loses at most the last second, and read back even when the session crashed.
//!
//! # Layout
//!
//! A recording is an [MCAP](https://mcap.dev) file. Its data section holds, in order:
//!
//! 1. a `Metadata` record named `bomi` ([`RecordingMeta`]: `bomi_version`,
//!    `participant`, `session`, `source`, `robot` (the profile as TOML), `segment_map`
//!    (TOML), `protocol_offset_s`, `start_unix_ns`, `rate_hz`, `format` = `bomi-recording 1`),
//!    and one named `bomi.extra` with the free key/values, if any;
//! 2. an `Attachment` `protocol.json` (media type `application/json`) with the imitation
//!    protocol as `bomi protocol` writes it, if the session has one;
//! 3. chunks of messages on five channels, every message JSON-encoded
//!    (message encoding `json`, schema encoding `jsonschema`, the JSON schemas registered
//!    in the file):
//!
//! | topic | schema | one message per | content |
//! |---|---|---|---|
//! | `/bomi/body` | `bomi.BodyFrame` | body frame | `time`, `source_time`, `receive_time` (s); `poses`: one key per segment (`torso`, `left_hand`, …), `{"position": {x, y, z}, "orientation": {x, y, z, w}}` or `null` when missing |
//! | `/tf` | `foxglove.FrameTransforms` | body frame | per valid segment a transform `world` → segment (`timestamp` {sec, nsec}, `parent_frame_id`, `child_frame_id`, `translation`, `rotation`), so Foxglove's 3D panel shows the person |
//! | `/bomi/command` | `bomi.Command` | command | `time`, `dofs` (names), `values` (`null` for a non-finite value) |
//! | `/bomi/phase` | `bomi.Phase` | phase change or sample | `time`, `phase` (`rest`, `<dof>+`, `<dof>-`), `rep`, and for plotting `dof_index` (−1 for rest) and `sign` (+1, −1, 0) |
//! | `/bomi/event` | `bomi.Event` | event | `time`, `kind`, `text` |
//!
//! A phase message holds from its time until the next one, so a writer may send one per
//! sample or one per interval. Message `log_time` is `start_unix_ns` plus the local
//! receive time, `publish_time` `start_unix_ns` plus the recording time; the exact `f64`
//! times are in the messages themselves (written with the shortest representation that
//! reads back bit-identically). Missing segments are `null`, never zeros.
//!
//! # Crash safety
//!
//! [`RecordingWriter`] hands each message to a writer thread of its own, which encodes,
//! compresses, writes and syncs the chunks: the calling thread (a live session's
//! recording thread) only copies the message into a bounded queue. The open chunk is
//! closed before a message whose time is at least half of
//! [`WriterOptions::chunk_duration_s`] (default 1 s) after the chunk's first message, when
//! it has been open that long on the wall clock, or when it reaches
//! [`WriterOptions::chunk_size`] bytes; each closed chunk is written through to the
//! operating system (and `fsync`ed when [`WriterOptions::sync`] is set), and the calling
//! thread makes sure that it has been before it closes the next one. A process killed
//! at any moment therefore leaves a file whose complete chunks hold everything but at
//! most the last `chunk_duration_s`: the last second. The metadata, the protocol and the
//! channel definitions are on disk when [`RecordingWriter::create`] returns. The
//! wall-clock check runs when a message is written, so a live recorder whose source goes
//! quiet calls [`RecordingWriter::flush`] itself (it returns once everything is on
//! disk). An error the writer thread meets is returned by the next call on the writer.
//! [`RecordingWriter::finish`] writes the summary (statistics, chunk, attachment and
//! metadata indexes) and the footer; a writer dropped without `finish` (a panic
//! unwinding) still writes them on drop, when it can.
//! Chunks are zstd-compressed by default (level 1, about tenfold on this JSON;
//! [`RecordingCompression::None`] is the fastest to write); each chunk is compressed on
//! its own, so compression does not widen what a crash loses.
//!
//! # Reading
//!
//! [`read_recording`] scans the data section from the start, chunk by chunk, for finished
//! and crashed files alike (the summary serves indexed readers such as Foxglove): a chunk
//! is used only when it is whole, decompresses to its declared size and its CRC matches. A file whose summary is missing (a
//! crashed session) reads up to its last complete record; the bytes after it are ignored
//! and counted ([`ReadReport`]). A file that *was* finished (it ends with the MCAP magic)
//! but is damaged inside is an error ([`RecordingError::Damaged`]), since that is not a
//! crash; [`recover`] (`bomi recover`) salvages every record before the damage of either
//! kind and writes a valid file with a summary, copying every channel, including ones
//! bomi does not know.
//!
//! Bad input never panics and never allocates more than the file holds: record lengths,
//! and the string and map lengths inside the records parsed, are checked against the
//! bytes left before anything is allocated; index and statistics records are skipped
//! unread; a chunk may claim at most 256 MiB uncompressed and is decompressed into a
//! buffer of exactly its declared size.

use std::collections::{BTreeMap, HashMap};
use std::fmt;
use std::fs::File;
use std::io::{self, BufReader, BufWriter, Read, Write};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Instant, SystemTime, UNIX_EPOCH};

use bomi_core::body::{BodyFrame, NeutralPose, Representation, Segment, SegmentMap, ALL_SEGMENTS};
use bomi_core::dataset::{from_frames, Dataset, DatasetParts, FrameCounts};
use bomi_core::geometry::{quat_from_xyzw, quat_to_xyzw, Pose, Rotation, Vec3};
use bomi_core::protocol::{Phase, Protocol};
use bomi_core::robot::RobotProfile;
use bomi_core::CoreError;
use mcap::records::{self, op, Record};
use nalgebra::{Quaternion, UnitQuaternion};
use thiserror::Error;

use crate::mocap::{GapStats, MocapTake, RigidBodyTrack};

mod worker;
use worker::{Encoding, Worker};

/// Topic of the body frames.
pub const TOPIC_BODY: &str = "/bomi/body";
/// Topic of the body as Foxglove frame transforms.
pub const TOPIC_TF: &str = "/tf";
/// Topic of the commands.
pub const TOPIC_COMMAND: &str = "/bomi/command";
/// Topic of the protocol phases.
pub const TOPIC_PHASE: &str = "/bomi/phase";
/// Topic of the events.
pub const TOPIC_EVENT: &str = "/bomi/event";
/// Schema name of body-frame messages.
pub const SCHEMA_BODY: &str = "bomi.BodyFrame";
/// Schema name of the Foxglove transforms.
pub const SCHEMA_TF: &str = "foxglove.FrameTransforms";
/// Schema name of command messages.
pub const SCHEMA_COMMAND: &str = "bomi.Command";
/// Schema name of phase messages.
pub const SCHEMA_PHASE: &str = "bomi.Phase";
/// Schema name of event messages.
pub const SCHEMA_EVENT: &str = "bomi.Event";
/// Name of the metadata record holding [`RecordingMeta`].
pub const METADATA_NAME: &str = "bomi";
/// Name of the metadata record holding [`RecordingMeta::extra`].
pub const EXTRA_METADATA_NAME: &str = "bomi.extra";
/// Name of the attachment holding the protocol.
pub const PROTOCOL_ATTACHMENT: &str = "protocol.json";
/// The value of the `format` metadata key.
pub const FORMAT: &str = "bomi-recording 1";
/// The parent frame of every transform on [`TOPIC_TF`].
pub const WORLD_FRAME: &str = "world";

/// The largest uncompressed chunk the reader accepts, bytes.
const MAX_CHUNK_BYTES: u64 = 256 << 20;
/// The MCAP magic bytes, at the start and the end of a file.
const MAGIC: &[u8] = mcap::MAGIC;

/// Everything that can go wrong writing or reading a recording. Every message names the
/// file, and where one place is at fault, the byte offset or the message. All variants
/// are bad input or a failed write: the CLI exits with [`RecordingError::exit_code`] (2).
#[derive(Debug, Error)]
pub enum RecordingError {
    /// The file could not be opened, read, created or written.
    #[error("{}: cannot {action} the file: {error}", .path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What was being done: `read`, `create`, `write`, …
        action: &'static str,
        /// The operating system's error.
        error: io::Error,
    },
    /// The file is not an MCAP file at all, or holds nothing a recording needs.
    #[error("{}: not a bomi recording: {message}", .path.display())]
    NotMcap {
        /// The file.
        path: PathBuf,
        /// Why.
        message: String,
    },
    /// A finished recording is damaged at a byte offset (a crash only ever cuts the end of
    /// a file, so this is corruption). `bomi recover` salvages what comes before.
    #[error(
        "{}, byte {offset}: the recording is damaged: {message} (`bomi recover` salvages \
         everything before this point)",
        .path.display()
    )]
    Damaged {
        /// The file.
        path: PathBuf,
        /// Offset of the damaged record from the start of the file.
        offset: u64,
        /// What was wrong.
        message: String,
    },
    /// A message on one of bomi's channels does not decode.
    #[error("{}: message {sequence} on {topic}: {message}", .path.display())]
    Message {
        /// The file.
        path: PathBuf,
        /// The message's topic.
        topic: String,
        /// The message's sequence number on its channel.
        sequence: u32,
        /// What was wrong.
        message: String,
    },
    /// The recording's content is wrong as a whole (metadata, protocol), or an argument
    /// given with it cannot apply.
    #[error("{}: {message}", .path.display())]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What was wrong.
        message: String,
    },
}

impl RecordingError {
    /// The process exit code for this error: 2 (bad input or failed write).
    pub fn exit_code(&self) -> i32 {
        2
    }

    /// The file the error is about.
    pub fn path(&self) -> &Path {
        match self {
            RecordingError::Io { path, .. }
            | RecordingError::NotMcap { path, .. }
            | RecordingError::Damaged { path, .. }
            | RecordingError::Message { path, .. }
            | RecordingError::Invalid { path, .. } => path,
        }
    }

    fn io(path: &Path, action: &'static str, error: io::Error) -> Self {
        RecordingError::Io {
            path: path.to_path_buf(),
            action,
            error,
        }
    }

    fn invalid(path: &Path, message: impl Into<String>) -> Self {
        RecordingError::Invalid {
            path: path.to_path_buf(),
            message: message.into(),
        }
    }

    fn mcap(path: &Path, action: &'static str, e: mcap::McapError) -> Self {
        match e {
            mcap::McapError::Io(error) => RecordingError::io(path, action, error),
            other => RecordingError::io(path, action, io::Error::other(other.to_string())),
        }
    }
}

/// What a recording says about itself (the `bomi` metadata record and the protocol
/// attachment).
#[derive(Clone, Debug, PartialEq)]
pub struct RecordingMeta {
    /// The participant's id or label, e.g. `"p01"`.
    pub participant: Option<String>,
    /// The session's label, e.g. `"1"`.
    pub session: Option<String>,
    /// The robot the session is about (its DoFs name the commands).
    pub robot: Option<RobotProfile>,
    /// The source of the body frames: a source spec (`natnet://…`), a file, `synthetic:…`.
    pub source: Option<String>,
    /// The segment map used to turn the source's bodies into segments.
    pub segment_map: Option<SegmentMap>,
    /// The imitation protocol, if the session follows one.
    pub protocol: Option<Protocol>,
    /// Recording time `t` is protocol time `t − protocol_offset_s`.
    pub protocol_offset_s: f64,
    /// Wall-clock time of the recording's start, nanoseconds since the Unix epoch
    /// (0 when unknown). Message timestamps are offsets from it.
    pub start_unix_ns: u64,
    /// The nominal frame rate of the source, Hz, if known.
    pub rate_hz: Option<f64>,
    /// The version of bomi that wrote the recording.
    pub bomi_version: String,
    /// Free key/values (the `bomi.extra` metadata record, plus any unknown keys).
    pub extra: BTreeMap<String, String>,
}

impl Default for RecordingMeta {
    /// Everything unknown, offset 0, start time 0, this bomi's version.
    fn default() -> Self {
        RecordingMeta {
            participant: None,
            session: None,
            robot: None,
            source: None,
            segment_map: None,
            protocol: None,
            protocol_offset_s: 0.0,
            start_unix_ns: 0,
            rate_hz: None,
            bomi_version: env!("CARGO_PKG_VERSION").to_string(),
            extra: BTreeMap::new(),
        }
    }
}

impl RecordingMeta {
    /// The default metadata with the start time set to now.
    pub fn starting_now() -> Self {
        RecordingMeta {
            start_unix_ns: unix_now_ns(),
            ..RecordingMeta::default()
        }
    }

    /// The DoF names of the commands: the robot's, else the protocol's, else none.
    pub fn dof_names(&self) -> Vec<String> {
        match (&self.robot, &self.protocol) {
            (Some(r), _) => r.dof_names(),
            (None, Some(p)) => p.dofs.clone(),
            (None, None) => Vec::new(),
        }
    }

    /// The key/values of the `bomi` metadata record.
    fn to_records(&self) -> Result<BTreeMap<String, String>, CoreError> {
        let mut m = BTreeMap::new();
        m.insert("format".to_string(), FORMAT.to_string());
        m.insert("bomi_version".to_string(), self.bomi_version.clone());
        let mut opt = |k: &str, v: &Option<String>| {
            if let Some(v) = v {
                m.insert(k.to_string(), v.clone());
            }
        };
        opt("participant", &self.participant);
        opt("session", &self.session);
        opt("source", &self.source);
        if let Some(r) = &self.robot {
            m.insert("robot".into(), r.to_toml_string());
        }
        if let Some(s) = &self.segment_map {
            m.insert("segment_map".into(), s.to_toml_string()?);
        }
        m.insert("protocol_offset_s".into(), fmt_f64(self.protocol_offset_s));
        m.insert("start_unix_ns".into(), self.start_unix_ns.to_string());
        if let Some(r) = self.rate_hz {
            m.insert("rate_hz".into(), fmt_f64(r));
        }
        Ok(m)
    }

    /// Reads the `bomi` metadata record's key/values into `self`; unknown keys go to
    /// [`RecordingMeta::extra`].
    fn apply_record(
        &mut self,
        map: &BTreeMap<String, String>,
        path: &Path,
    ) -> Result<(), RecordingError> {
        let bad = |k: &str, e: &dyn fmt::Display| {
            RecordingError::invalid(path, format!("metadata `{k}`: {e}"))
        };
        for (k, v) in map {
            match k.as_str() {
                "format" => {}
                "bomi_version" => self.bomi_version = v.clone(),
                "participant" => self.participant = Some(v.clone()),
                "session" => self.session = Some(v.clone()),
                "source" => self.source = Some(v.clone()),
                "robot" => {
                    self.robot = Some(RobotProfile::from_toml_str(v).map_err(|e| bad(k, &e))?)
                }
                "segment_map" => {
                    self.segment_map = Some(SegmentMap::from_toml_str(v).map_err(|e| bad(k, &e))?)
                }
                "protocol_offset_s" => {
                    self.protocol_offset_s =
                        parse_finite(v).ok_or_else(|| bad(k, &"not a number"))?
                }
                "start_unix_ns" => {
                    self.start_unix_ns = v.trim().parse().map_err(|e| bad(k, &e))?;
                }
                "rate_hz" => {
                    self.rate_hz = Some(parse_finite(v).ok_or_else(|| bad(k, &"not a number"))?)
                }
                _ => {
                    self.extra.insert(k.clone(), v.clone());
                }
            }
        }
        Ok(())
    }
}

/// One body frame as recorded, with both clocks DESIGN.md §2 asks for.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordedFrame {
    /// The frame: `time` is seconds from the start of the recording; missing segments
    /// are `None`.
    pub frame: BodyFrame,
    /// The source's own timestamp, seconds, on the source's clock (e.g. NatNet's
    /// timestamp); equal to `frame.time` for synthetic and imported data.
    pub source_time: f64,
    /// When bomi received the frame, seconds from the start of the recording on the
    /// local monotonic clock; equal to `frame.time` for synthetic and imported data.
    pub receive_time: f64,
}

impl RecordedFrame {
    /// A frame whose source and receive times equal its time.
    pub fn new(frame: BodyFrame) -> Self {
        RecordedFrame {
            source_time: frame.time,
            receive_time: frame.time,
            frame,
        }
    }
}

/// One command vector (in the order of [`Recording::dofs`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Command {
    /// Seconds from the start of the recording.
    pub time: f64,
    /// One value per DoF (NaN where a non-finite value was recorded).
    pub values: Vec<f64>,
}

/// The protocol phase from `time` on (until the next mark).
#[derive(Clone, Debug, PartialEq)]
pub struct PhaseMark {
    /// Seconds from the start of the recording.
    pub time: f64,
    /// The phase label: `rest`, `<dof>+` or `<dof>-`.
    pub label: String,
    /// The repetition (0-based).
    pub rep: u32,
}

/// Something that happened during the session (calibration, arming, a failsafe, a note).
#[derive(Clone, Debug, PartialEq)]
pub struct Event {
    /// Seconds from the start of the recording.
    pub time: f64,
    /// A short machine-readable kind, e.g. `calibrate`, `arm`, `failsafe`, `note`.
    pub kind: String,
    /// Free text.
    pub text: String,
}

/// A whole recording in memory.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Recording {
    /// The metadata.
    pub meta: RecordingMeta,
    /// The DoF names of [`Recording::commands`] (from the messages when read; the
    /// metadata's [`RecordingMeta::dof_names`] when written).
    pub dofs: Vec<String>,
    /// The body frames, in file order.
    pub frames: Vec<RecordedFrame>,
    /// The commands, in file order.
    pub commands: Vec<Command>,
    /// The phase marks, in file order.
    pub phases: Vec<PhaseMark>,
    /// The events, in file order.
    pub events: Vec<Event>,
}

// ---------------------------------------------------------------------------------------
// JSON: a small exact writer and reader for the message payloads.
// ---------------------------------------------------------------------------------------

/// The shortest decimal form of a finite `f64` that reads back bit-identically; `NaN` and
/// infinities as `nan`, `inf`, `-inf` (for metadata strings, not JSON).
fn fmt_f64(v: f64) -> String {
    if v.is_finite() {
        ryu::Buffer::new().format_finite(v).to_string()
    } else {
        v.to_string()
    }
}

/// Parses a finite number.
fn parse_finite(s: &str) -> Option<f64> {
    s.trim().parse::<f64>().ok().filter(|v| v.is_finite())
}

/// Appends a JSON number (`null` when not finite).
fn push_f64(buf: &mut Vec<u8>, v: f64) {
    if v.is_finite() {
        buf.extend_from_slice(ryu::Buffer::new().format_finite(v).as_bytes());
    } else {
        buf.extend_from_slice(b"null");
    }
}

/// Appends a JSON string, escaped.
pub(crate) fn push_json_str(buf: &mut Vec<u8>, s: &str) {
    buf.push(b'"');
    for c in s.chars() {
        match c {
            '"' => buf.extend_from_slice(b"\\\""),
            '\\' => buf.extend_from_slice(b"\\\\"),
            '\n' => buf.extend_from_slice(b"\\n"),
            '\r' => buf.extend_from_slice(b"\\r"),
            '\t' => buf.extend_from_slice(b"\\t"),
            c if (c as u32) < 0x20 => {
                buf.extend_from_slice(format!("\\u{:04x}", c as u32).as_bytes());
            }
            c => {
                let mut b = [0u8; 4];
                buf.extend_from_slice(c.encode_utf8(&mut b).as_bytes());
            }
        }
    }
    buf.push(b'"');
}

/// A small JSON reader that parses numbers exactly (correctly rounded, as
/// [`str::parse::<f64>`] does), keeps object keys in order, and limits nesting depth.
pub(crate) mod json {
    /// A JSON value.
    #[derive(Clone, Debug, PartialEq)]
    pub(crate) enum Value {
        /// `null`.
        Null,
        /// `true` / `false`.
        Bool(bool),
        /// A number.
        Number(f64),
        /// A string.
        String(String),
        /// An array.
        Array(Vec<Value>),
        /// An object, keys in file order.
        Object(Vec<(String, Value)>),
    }

    impl Value {
        /// The member `key` of an object.
        pub(crate) fn get(&self, key: &str) -> Option<&Value> {
            match self {
                Value::Object(m) => m.iter().find(|(k, _)| k == key).map(|(_, v)| v),
                _ => None,
            }
        }

        /// The number, if this is one.
        pub(crate) fn as_f64(&self) -> Option<f64> {
            match self {
                Value::Number(v) => Some(*v),
                _ => None,
            }
        }

        /// The string, if this is one.
        pub(crate) fn as_str(&self) -> Option<&str> {
            match self {
                Value::String(s) => Some(s),
                _ => None,
            }
        }

        /// The elements, if this is an array.
        pub(crate) fn as_array(&self) -> Option<&[Value]> {
            match self {
                Value::Array(a) => Some(a),
                _ => None,
            }
        }

        /// The members, if this is an object.
        pub(crate) fn as_object(&self) -> Option<&[(String, Value)]> {
            match self {
                Value::Object(m) => Some(m),
                _ => None,
            }
        }
    }

    const MAX_DEPTH: usize = 64;

    /// Parses one JSON document (surrounding whitespace allowed). The error names the
    /// byte offset.
    pub(crate) fn parse(text: &[u8]) -> Result<Value, String> {
        let mut p = Parser { s: text, i: 0 };
        let v = p.value(0)?;
        p.ws();
        if p.i != p.s.len() {
            return Err(p.err("unexpected text after the JSON value"));
        }
        Ok(v)
    }

    struct Parser<'a> {
        s: &'a [u8],
        i: usize,
    }

    impl Parser<'_> {
        fn err(&self, what: &str) -> String {
            format!("invalid JSON at byte {}: {what}", self.i)
        }

        fn ws(&mut self) {
            while let Some(b' ' | b'\t' | b'\n' | b'\r') = self.s.get(self.i) {
                self.i += 1;
            }
        }

        fn eat(&mut self, lit: &[u8]) -> bool {
            if self.s[self.i..].starts_with(lit) {
                self.i += lit.len();
                true
            } else {
                false
            }
        }

        fn value(&mut self, depth: usize) -> Result<Value, String> {
            if depth > MAX_DEPTH {
                return Err(self.err("nested too deeply"));
            }
            self.ws();
            match self.s.get(self.i) {
                None => Err(self.err("unexpected end")),
                Some(b'{') => {
                    self.i += 1;
                    let mut m = Vec::new();
                    self.ws();
                    if self.eat(b"}") {
                        return Ok(Value::Object(m));
                    }
                    loop {
                        self.ws();
                        if self.s.get(self.i) != Some(&b'"') {
                            return Err(self.err("expected a key in quotes"));
                        }
                        let k = self.string()?;
                        self.ws();
                        if !self.eat(b":") {
                            return Err(self.err("expected `:`"));
                        }
                        let v = self.value(depth + 1)?;
                        m.push((k, v));
                        self.ws();
                        if self.eat(b",") {
                            continue;
                        }
                        if self.eat(b"}") {
                            return Ok(Value::Object(m));
                        }
                        return Err(self.err("expected `,` or `}`"));
                    }
                }
                Some(b'[') => {
                    self.i += 1;
                    let mut a = Vec::new();
                    self.ws();
                    if self.eat(b"]") {
                        return Ok(Value::Array(a));
                    }
                    loop {
                        a.push(self.value(depth + 1)?);
                        self.ws();
                        if self.eat(b",") {
                            continue;
                        }
                        if self.eat(b"]") {
                            return Ok(Value::Array(a));
                        }
                        return Err(self.err("expected `,` or `]`"));
                    }
                }
                Some(b'"') => Ok(Value::String(self.string()?)),
                Some(b't') if self.eat(b"true") => Ok(Value::Bool(true)),
                Some(b'f') if self.eat(b"false") => Ok(Value::Bool(false)),
                Some(b'n') if self.eat(b"null") => Ok(Value::Null),
                Some(b'-' | b'0'..=b'9') => self.number(),
                Some(_) => Err(self.err("expected a JSON value")),
            }
        }

        fn digits(&mut self) -> usize {
            let start = self.i;
            while let Some(b'0'..=b'9') = self.s.get(self.i) {
                self.i += 1;
            }
            self.i - start
        }

        fn number(&mut self) -> Result<Value, String> {
            let start = self.i;
            self.eat(b"-");
            match self.s.get(self.i) {
                Some(b'0') => self.i += 1,
                Some(b'1'..=b'9') => {
                    self.digits();
                }
                _ => return Err(self.err("invalid number")),
            }
            if self.eat(b".") && self.digits() == 0 {
                return Err(self.err("invalid number: no digits after `.`"));
            }
            if let Some(b'e' | b'E') = self.s.get(self.i) {
                self.i += 1;
                if let Some(b'+' | b'-') = self.s.get(self.i) {
                    self.i += 1;
                }
                if self.digits() == 0 {
                    return Err(self.err("invalid number: no digits in the exponent"));
                }
            }
            // The slice is ASCII by construction.
            let text = std::str::from_utf8(&self.s[start..self.i]).unwrap_or("");
            match text.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(Value::Number(v)),
                _ => Err(format!(
                    "invalid JSON at byte {start}: number `{text}` is out of range"
                )),
            }
        }

        fn hex4(&mut self) -> Result<u32, String> {
            let h = self
                .s
                .get(self.i..self.i + 4)
                .and_then(|h| std::str::from_utf8(h).ok())
                .and_then(|h| u32::from_str_radix(h, 16).ok())
                .ok_or_else(|| self.err("invalid \\u escape"))?;
            self.i += 4;
            Ok(h)
        }

        fn string(&mut self) -> Result<String, String> {
            self.i += 1; // the opening quote
            let mut out: Vec<u8> = Vec::new();
            loop {
                match self.s.get(self.i) {
                    None => return Err(self.err("unterminated string")),
                    Some(b'"') => {
                        self.i += 1;
                        return String::from_utf8(out).map_err(|_| self.err("string is not UTF-8"));
                    }
                    Some(b'\\') => {
                        self.i += 1;
                        let c = *self
                            .s
                            .get(self.i)
                            .ok_or_else(|| self.err("unterminated escape"))?;
                        self.i += 1;
                        let ch = match c {
                            b'"' => '"',
                            b'\\' => '\\',
                            b'/' => '/',
                            b'b' => '\u{8}',
                            b'f' => '\u{c}',
                            b'n' => '\n',
                            b'r' => '\r',
                            b't' => '\t',
                            b'u' => {
                                let hi = self.hex4()?;
                                let code = if (0xD800..0xDC00).contains(&hi) {
                                    if !self.eat(b"\\u") {
                                        return Err(self.err("lone surrogate in \\u escape"));
                                    }
                                    let lo = self.hex4()?;
                                    if !(0xDC00..0xE000).contains(&lo) {
                                        return Err(self.err("invalid surrogate pair"));
                                    }
                                    0x10000 + ((hi - 0xD800) << 10) + (lo - 0xDC00)
                                } else {
                                    hi
                                };
                                char::from_u32(code)
                                    .ok_or_else(|| self.err("invalid \\u escape"))?
                            }
                            _ => return Err(self.err("invalid escape")),
                        };
                        let mut b = [0u8; 4];
                        out.extend_from_slice(ch.encode_utf8(&mut b).as_bytes());
                    }
                    Some(&c) if c < 0x20 => return Err(self.err("control character in a string")),
                    Some(&c) => {
                        out.push(c);
                        self.i += 1;
                    }
                }
            }
        }
    }

    #[cfg(test)]
    mod tests {
        use super::*;

        #[test]
        fn parses_and_rejects() {
            let v = parse(br#" {"a": [1, -2.5e-3, "x\u00e9\n", null, true], "b": {}} "#).unwrap();
            assert_eq!(
                v.get("a").unwrap().as_array().unwrap()[1].as_f64(),
                Some(-2.5e-3)
            );
            assert_eq!(
                v.get("a").unwrap().as_array().unwrap()[2].as_str(),
                Some("xé\n")
            );
            assert_eq!(parse(br#""\ud83d\ude00""#).unwrap().as_str(), Some("😀"));
            for bad in [
                &b"{"[..],
                b"[1,]",
                b"01",
                b"1.",
                b"1e",
                b"\"a",
                b"nul",
                b"1e999",
                b"{} x",
                b"\"\\ud800\"",
                b"-",
            ] {
                assert!(parse(bad).is_err(), "{}", String::from_utf8_lossy(bad));
            }
            let deep = "[".repeat(100) + &"]".repeat(100);
            assert!(parse(deep.as_bytes()).is_err());
        }

        #[test]
        fn numbers_are_exact() {
            for v in [
                0.1,
                1.0 / 3.0,
                5e-324,
                1.7976931348623157e308,
                -0.0,
                0.5235987755982988,
            ] {
                let mut buf = Vec::new();
                super::super::push_f64(&mut buf, v);
                let back = parse(&buf).unwrap().as_f64().unwrap();
                assert_eq!(back.to_bits(), v.to_bits(), "{v}");
            }
        }
    }
}

use json::Value;

// ---------------------------------------------------------------------------------------
// Message encodings.
// ---------------------------------------------------------------------------------------

/// Nanoseconds for `seconds` after `start_ns` (saturating; 0 for non-finite or negative).
fn stamp_ns(start_ns: u64, seconds: f64) -> u64 {
    if !(seconds.is_finite() && seconds > 0.0) {
        return start_ns;
    }
    let ns = seconds * 1e9;
    let ns = if ns >= u64::MAX as f64 {
        u64::MAX
    } else {
        ns.round() as u64
    };
    start_ns.saturating_add(ns)
}

/// Appends `{"x":…,"y":…,"z":…}`.
fn push_vec3(buf: &mut Vec<u8>, v: &Vec3) {
    buf.extend_from_slice(b"{\"x\":");
    push_f64(buf, v.x);
    buf.extend_from_slice(b",\"y\":");
    push_f64(buf, v.y);
    buf.extend_from_slice(b",\"z\":");
    push_f64(buf, v.z);
    buf.push(b'}');
}

/// Appends `{"x":…,"y":…,"z":…,"w":…}`.
fn push_quat(buf: &mut Vec<u8>, r: &Rotation) {
    let [x, y, z, w] = quat_to_xyzw(r);
    buf.extend_from_slice(b"{\"x\":");
    push_f64(buf, x);
    buf.extend_from_slice(b",\"y\":");
    push_f64(buf, y);
    buf.extend_from_slice(b",\"z\":");
    push_f64(buf, z);
    buf.extend_from_slice(b",\"w\":");
    push_f64(buf, w);
    buf.push(b'}');
}

/// The JSON of each valid segment's position and orientation objects, rendered once per
/// frame and pasted into both the body message and the transforms (the float formatting
/// is most of the cost of a frame).
#[derive(Debug, Default)]
struct PoseText {
    buf: Vec<u8>,
    /// Per segment: start of the position object, start of the orientation object, end.
    spans: [Option<(usize, usize, usize)>; ALL_SEGMENTS.len()],
}

impl PoseText {
    /// Renders the valid, finite poses of `f`.
    fn render(&mut self, f: &BodyFrame) {
        self.buf.clear();
        for (i, seg) in ALL_SEGMENTS.iter().enumerate() {
            self.spans[i] = f.get(*seg).filter(|p| p.is_finite()).map(|p| {
                let a = self.buf.len();
                push_vec3(&mut self.buf, &p.position);
                let b = self.buf.len();
                push_quat(&mut self.buf, &p.rotation);
                (a, b, self.buf.len())
            });
        }
    }

    /// The position and orientation JSON of segment `i`, if valid.
    fn get(&self, i: usize) -> Option<(&[u8], &[u8])> {
        self.spans[i].map(|(a, b, c)| (&self.buf[a..b], &self.buf[b..c]))
    }
}

/// The `bomi.BodyFrame` message of a frame (a non-finite pose is written as missing).
fn encode_body(buf: &mut Vec<u8>, f: &RecordedFrame, poses: &PoseText) {
    buf.clear();
    buf.extend_from_slice(b"{\"time\":");
    push_f64(buf, f.frame.time);
    buf.extend_from_slice(b",\"source_time\":");
    push_f64(buf, f.source_time);
    buf.extend_from_slice(b",\"receive_time\":");
    push_f64(buf, f.receive_time);
    buf.extend_from_slice(b",\"poses\":{");
    for (i, seg) in ALL_SEGMENTS.iter().enumerate() {
        if i > 0 {
            buf.push(b',');
        }
        buf.push(b'"');
        buf.extend_from_slice(seg.name().as_bytes());
        buf.extend_from_slice(b"\":");
        match poses.get(i) {
            Some((position, orientation)) => {
                buf.extend_from_slice(b"{\"position\":");
                buf.extend_from_slice(position);
                buf.extend_from_slice(b",\"orientation\":");
                buf.extend_from_slice(orientation);
                buf.push(b'}');
            }
            None => buf.extend_from_slice(b"null"),
        }
    }
    buf.extend_from_slice(b"}}");
}

/// The `foxglove.FrameTransforms` message of a frame: one transform per valid segment.
fn encode_tf(buf: &mut Vec<u8>, f: &BodyFrame, start_ns: u64, poses: &PoseText) {
    buf.clear();
    let ns = stamp_ns(start_ns, f.time);
    let mut stamp = Vec::with_capacity(48);
    let _ = write!(
        stamp,
        "{{\"timestamp\":{{\"sec\":{},\"nsec\":{}}}",
        ns / 1_000_000_000,
        ns % 1_000_000_000
    );
    buf.extend_from_slice(b"{\"transforms\":[");
    let mut first = true;
    for (i, seg) in ALL_SEGMENTS.iter().enumerate() {
        let Some((position, orientation)) = poses.get(i) else {
            continue;
        };
        if !first {
            buf.push(b',');
        }
        first = false;
        buf.extend_from_slice(&stamp);
        buf.extend_from_slice(b",\"parent_frame_id\":\"world\",\"child_frame_id\":\"");
        buf.extend_from_slice(seg.name().as_bytes());
        buf.extend_from_slice(b"\",\"translation\":");
        buf.extend_from_slice(position);
        buf.extend_from_slice(b",\"rotation\":");
        buf.extend_from_slice(orientation);
        buf.push(b'}');
    }
    buf.extend_from_slice(b"]}");
}

/// The `bomi.Command` message.
fn encode_command(buf: &mut Vec<u8>, dofs: &[String], c: &Command) {
    buf.clear();
    buf.extend_from_slice(b"{\"time\":");
    push_f64(buf, c.time);
    buf.extend_from_slice(b",\"dofs\":[");
    for (i, d) in dofs.iter().enumerate() {
        if i > 0 {
            buf.push(b',');
        }
        push_json_str(buf, d);
    }
    buf.extend_from_slice(b"],\"values\":[");
    for (i, v) in c.values.iter().enumerate() {
        if i > 0 {
            buf.push(b',');
        }
        push_f64(buf, *v);
    }
    buf.extend_from_slice(b"]}");
}

/// The `bomi.Phase` message.
fn encode_phase(buf: &mut Vec<u8>, dofs: &[String], p: &PhaseMark) {
    buf.clear();
    let (dof_index, sign) = match Phase::parse(&p.label, dofs) {
        Ok(Phase::Maneuver { dof, sign }) => (dof as i64, sign.value() as i64),
        _ => (-1, 0),
    };
    buf.extend_from_slice(b"{\"time\":");
    push_f64(buf, p.time);
    buf.extend_from_slice(b",\"phase\":");
    push_json_str(buf, &p.label);
    buf.extend_from_slice(
        format!(
            ",\"rep\":{},\"dof_index\":{dof_index},\"sign\":{sign}}}",
            p.rep
        )
        .as_bytes(),
    );
}

/// The `bomi.Event` message.
fn encode_event(buf: &mut Vec<u8>, e: &Event) {
    buf.clear();
    buf.extend_from_slice(b"{\"time\":");
    push_f64(buf, e.time);
    buf.extend_from_slice(b",\"kind\":");
    push_json_str(buf, &e.kind);
    buf.extend_from_slice(b",\"text\":");
    push_json_str(buf, &e.text);
    buf.push(b'}');
}

/// The JSON schema of a 3-vector or quaternion object with these components.
fn components_schema(description: &str, names: &[&str]) -> String {
    let props: Vec<String> = names
        .iter()
        .map(|n| format!("\"{n}\":{{\"type\":\"number\"}}"))
        .collect();
    let req: Vec<String> = names.iter().map(|n| format!("\"{n}\"")).collect();
    format!(
        "{{\"type\":\"object\",\"description\":\"{description}\",\"properties\":{{{}}},\"required\":[{}]}}",
        props.join(","),
        req.join(",")
    )
}

/// The JSON schema of `bomi.BodyFrame`.
pub fn body_frame_schema() -> String {
    let pose = format!(
        "{{\"type\":[\"object\",\"null\"],\"description\":\"world pose of the segment; null when \
         missing (occluded or invalid)\",\"properties\":{{\"position\":{},\"orientation\":{}}},\
         \"required\":[\"position\",\"orientation\"]}}",
        components_schema(
            "position in metres, world frame (x forward, y left, z up)",
            &["x", "y", "z"]
        ),
        components_schema("unit quaternion, body to world", &["x", "y", "z", "w"])
    );
    let segs: Vec<String> = ALL_SEGMENTS
        .iter()
        .map(|s| format!("\"{}\":{pose}", s.name()))
        .collect();
    format!(
        "{{\"$schema\":\"https://json-schema.org/draft/2020-12/schema\",\"title\":\"{SCHEMA_BODY}\",\
         \"description\":\"The world poses of the body segments at one instant (bomi)\",\
         \"type\":\"object\",\"properties\":{{\
         \"time\":{{\"type\":\"number\",\"description\":\"seconds from the start of the recording\"}},\
         \"source_time\":{{\"type\":\"number\",\"description\":\"the source's own timestamp, seconds\"}},\
         \"receive_time\":{{\"type\":\"number\",\"description\":\"local receive time, seconds from the start of the recording\"}},\
         \"poses\":{{\"type\":\"object\",\"properties\":{{{}}}}}}},\
         \"required\":[\"time\",\"source_time\",\"receive_time\",\"poses\"]}}",
        segs.join(",")
    )
}

/// The JSON schema of `foxglove.FrameTransforms` (JSON encoding).
pub fn frame_transforms_schema() -> String {
    format!(
        "{{\"$schema\":\"https://json-schema.org/draft/2020-12/schema\",\"title\":\"{SCHEMA_TF}\",\
         \"description\":\"An array of FrameTransform messages\",\"type\":\"object\",\
         \"properties\":{{\"transforms\":{{\"type\":\"array\",\"items\":{{\"type\":\"object\",\
         \"title\":\"foxglove.FrameTransform\",\"description\":\"A transform between two reference frames in 3D space\",\
         \"properties\":{{\
         \"timestamp\":{{\"type\":\"object\",\"title\":\"time\",\"properties\":{{\"sec\":{{\"type\":\"integer\",\"minimum\":0}},\
         \"nsec\":{{\"type\":\"integer\",\"minimum\":0,\"maximum\":999999999}}}}}},\
         \"parent_frame_id\":{{\"type\":\"string\"}},\"child_frame_id\":{{\"type\":\"string\"}},\
         \"translation\":{},\"rotation\":{}}}}}}}}}}}",
        components_schema("translation from parent to child, metres", &["x", "y", "z"]),
        components_schema("rotation from parent to child", &["x", "y", "z", "w"])
    )
}

/// The JSON schema of `bomi.Command`.
pub fn command_schema() -> String {
    format!(
        "{{\"$schema\":\"https://json-schema.org/draft/2020-12/schema\",\"title\":\"{SCHEMA_COMMAND}\",\
         \"description\":\"A robot command vector (bomi)\",\"type\":\"object\",\"properties\":{{\
         \"time\":{{\"type\":\"number\",\"description\":\"seconds from the start of the recording\"}},\
         \"dofs\":{{\"type\":\"array\",\"items\":{{\"type\":\"string\"}},\"description\":\"DoF names, in command order\"}},\
         \"values\":{{\"type\":\"array\",\"items\":{{\"type\":[\"number\",\"null\"]}},\"description\":\"one command per DoF, SI units\"}}}},\
         \"required\":[\"time\",\"dofs\",\"values\"]}}"
    )
}

/// The JSON schema of `bomi.Phase`.
pub fn phase_schema() -> String {
    format!(
        "{{\"$schema\":\"https://json-schema.org/draft/2020-12/schema\",\"title\":\"{SCHEMA_PHASE}\",\
         \"description\":\"The imitation-protocol phase from this time until the next phase message (bomi)\",\
         \"type\":\"object\",\"properties\":{{\
         \"time\":{{\"type\":\"number\",\"description\":\"seconds from the start of the recording\"}},\
         \"phase\":{{\"type\":\"string\",\"description\":\"rest, <dof>+ or <dof>-\"}},\
         \"rep\":{{\"type\":\"integer\",\"minimum\":0,\"description\":\"repetition, 0-based\"}},\
         \"dof_index\":{{\"type\":\"integer\",\"description\":\"index of the DoF imitated, -1 for rest\"}},\
         \"sign\":{{\"type\":\"integer\",\"description\":\"+1, -1, or 0 for rest\"}}}},\
         \"required\":[\"time\",\"phase\",\"rep\"]}}"
    )
}

/// The JSON schema of `bomi.Event`.
pub fn event_schema() -> String {
    format!(
        "{{\"$schema\":\"https://json-schema.org/draft/2020-12/schema\",\"title\":\"{SCHEMA_EVENT}\",\
         \"description\":\"Something that happened during the session (bomi)\",\"type\":\"object\",\
         \"properties\":{{\"time\":{{\"type\":\"number\",\"description\":\"seconds from the start of the recording\"}},\
         \"kind\":{{\"type\":\"string\"}},\"text\":{{\"type\":\"string\"}}}},\
         \"required\":[\"time\",\"kind\",\"text\"]}}"
    )
}

// ---------------------------------------------------------------------------------------
// Writer.
// ---------------------------------------------------------------------------------------

/// Chunk compression of a written recording.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum RecordingCompression {
    /// No compression: the fastest to write.
    None,
    /// zstd (level 1 by default): JSON compresses about tenfold.
    #[default]
    Zstd,
}

/// How a [`RecordingWriter`] writes.
#[derive(Clone, Debug, PartialEq)]
pub struct WriterOptions {
    /// Chunk compression (default zstd).
    pub compression: RecordingCompression,
    /// What a crash may lose, seconds (default 1 s): a chunk is closed before a message
    /// half this long (recording time) after the chunk's first message, and when it has
    /// been open half this long on the wall clock, and written through before the next
    /// chunk closes.
    pub chunk_duration_s: f64,
    /// A chunk is closed once its messages reach this many bytes (default 1 MiB).
    pub chunk_size: usize,
    /// `fsync` the file after each chunk, so that data also survive a power cut, not only
    /// a killed process (default `true`; offline conversions turn it off).
    pub sync: bool,
    /// Also write the body as `foxglove.FrameTransforms` on `/tf` (default `true`).
    pub frame_transforms: bool,
    /// Replace an existing file (default `false`: refuse, so that no recording is lost).
    pub overwrite: bool,
}

impl Default for WriterOptions {
    fn default() -> Self {
        WriterOptions {
            compression: RecordingCompression::Zstd,
            chunk_duration_s: 1.0,
            chunk_size: 1 << 20,
            sync: true,
            frame_transforms: true,
            overwrite: false,
        }
    }
}

impl WriterOptions {
    /// Options for offline conversions (import, synth, recover): no `fsync`, overwrite.
    pub fn offline() -> Self {
        WriterOptions {
            sync: false,
            overwrite: true,
            ..WriterOptions::default()
        }
    }

    fn mcap_options(&self) -> mcap::WriteOptions {
        let compression = match self.compression {
            RecordingCompression::None => None,
            RecordingCompression::Zstd => Some(mcap::Compression::Zstd),
        };
        mcap::WriteOptions::new()
            .compression(compression)
            .compression_threads(0)
            .compression_level(1)
            .chunk_size(None)
            .library(format!("bomi {}", env!("CARGO_PKG_VERSION")))
    }
}

/// What [`RecordingWriter::finish`] wrote.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct WriteSummary {
    /// Body frames written.
    pub frames: u64,
    /// Commands written.
    pub commands: u64,
    /// Phase marks written.
    pub phases: u64,
    /// Events written.
    pub events: u64,
    /// Chunks closed.
    pub chunks: u64,
}

/// Channel ids of the five channels.
#[derive(Clone, Copy, Debug)]
struct ChannelIds {
    body: u16,
    tf: u16,
    command: u16,
    phase: u16,
    event: u16,
}

/// Writes a recording message by message, crash-safely (see the module docs).
///
/// ```no_run
/// use bomi_io::recording::{RecordingMeta, RecordingWriter, RecordedFrame, WriterOptions};
/// # fn main() -> Result<(), bomi_io::recording::RecordingError> {
/// let mut w = RecordingWriter::create("session.mcap".as_ref(), &RecordingMeta::starting_now(),
///     &WriterOptions::default())?;
/// w.write_frame(&RecordedFrame::new(bomi_core::body::BodyFrame::empty(0.0)))?;
/// w.finish()?;
/// # Ok(()) }
/// ```
pub struct RecordingWriter {
    path: PathBuf,
    worker: Worker,
    options: WriterOptions,
    dofs: Vec<String>,
    chunk_start: Option<f64>,
    chunk_opened: Instant,
    /// Messages written (the writer thread counts the chunks).
    summary: WriteSummary,
}

impl fmt::Debug for RecordingWriter {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("RecordingWriter")
            .field("path", &self.path)
            .field("summary", &self.summary)
            .finish_non_exhaustive()
    }
}

impl RecordingWriter {
    /// Creates the file and writes the metadata, the protocol and the channel
    /// definitions, flushed to disk before it returns, and starts the writer thread.
    ///
    /// Errors: the file exists and [`WriterOptions::overwrite`] is off; it cannot be
    /// created or written; the metadata cannot be serialised.
    pub fn create(
        path: &Path,
        meta: &RecordingMeta,
        options: &WriterOptions,
    ) -> Result<Self, RecordingError> {
        if !(options.chunk_duration_s.is_finite() && options.chunk_duration_s > 0.0) {
            return Err(RecordingError::invalid(
                path,
                format!(
                    "chunk duration must be positive seconds, got {}",
                    options.chunk_duration_s
                ),
            ));
        }
        let file = if options.overwrite {
            File::create(path)
        } else {
            File::options().write(true).create_new(true).open(path)
        }
        .map_err(|e| RecordingError::io(path, "create", e))?;
        let sync_handle = file
            .try_clone()
            .map_err(|e| RecordingError::io(path, "create", e))?;
        let mcap_err = |e| RecordingError::mcap(path, "write", e);
        let mut inner = options
            .mcap_options()
            .create(BufWriter::with_capacity(1 << 16, file))
            .map_err(mcap_err)?;
        let records = meta
            .to_records()
            .map_err(|e| RecordingError::invalid(path, format!("metadata: {e}")))?;
        inner
            .write_metadata(&records::Metadata {
                name: METADATA_NAME.into(),
                metadata: records,
            })
            .map_err(mcap_err)?;
        if !meta.extra.is_empty() {
            inner
                .write_metadata(&records::Metadata {
                    name: EXTRA_METADATA_NAME.into(),
                    metadata: meta.extra.clone(),
                })
                .map_err(mcap_err)?;
        }
        if let Some(p) = &meta.protocol {
            attach_protocol(&mut inner, p, meta.start_unix_ns).map_err(mcap_err)?;
        }
        let dofs = meta.dof_names();
        let mut channel =
            |topic: &str, schema: &str, text: String, md: BTreeMap<String, String>| {
                let sid = inner.add_schema(schema, "jsonschema", text.as_bytes())?;
                inner.add_channel(sid, topic, "json", &md)
            };
        let segs: Vec<&str> = ALL_SEGMENTS.iter().map(|s| s.name()).collect();
        let ids = (|| {
            Ok::<_, mcap::McapError>(ChannelIds {
                body: channel(
                    TOPIC_BODY,
                    SCHEMA_BODY,
                    body_frame_schema(),
                    BTreeMap::from([("segments".to_string(), segs.join(","))]),
                )?,
                tf: channel(
                    TOPIC_TF,
                    SCHEMA_TF,
                    frame_transforms_schema(),
                    BTreeMap::new(),
                )?,
                command: channel(
                    TOPIC_COMMAND,
                    SCHEMA_COMMAND,
                    command_schema(),
                    BTreeMap::from([("dofs".to_string(), dofs.join(","))]),
                )?,
                phase: channel(TOPIC_PHASE, SCHEMA_PHASE, phase_schema(), BTreeMap::new())?,
                event: channel(TOPIC_EVENT, SCHEMA_EVENT, event_schema(), BTreeMap::new())?,
            })
        })()
        .map_err(mcap_err)?;
        let encoding = Encoding {
            ids,
            dofs: dofs.clone(),
            start_ns: meta.start_unix_ns,
            frame_transforms: options.frame_transforms,
            sync: options.sync,
            chunk_size: options.chunk_size,
        };
        let mut w = RecordingWriter {
            path: path.to_path_buf(),
            worker: Worker::start(path, inner, sync_handle, encoding)?,
            options: options.clone(),
            dofs,
            chunk_start: None,
            chunk_opened: Instant::now(),
            summary: WriteSummary::default(),
        };
        w.flush()?;
        Ok(w)
    }

    /// The file being written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The DoF names commands are written with.
    pub fn dofs(&self) -> &[String] {
        &self.dofs
    }

    /// What has been written so far.
    pub fn summary(&self) -> WriteSummary {
        WriteSummary {
            chunks: self.worker.chunks(),
            ..self.summary
        }
    }

    /// Closes the open chunk (if any) and writes it through to the operating system
    /// (and to the disk with [`WriterOptions::sync`]); returns once that is done. A live
    /// recorder calls this when no message has come for a while, so that idle periods
    /// are on disk too.
    pub fn flush(&mut self) -> Result<(), RecordingError> {
        self.worker.flush()?;
        self.chunk_start = None;
        Ok(())
    }

    /// Closes the open chunk when the message at `t` would make it span half the chunk
    /// duration, or it has been open that long; opens the chunk clock otherwise. (The
    /// writer thread closes chunks that grow too big.) Each close waits for the one
    /// before it to be written through, so everything older than the chunk duration is.
    fn before_message(&mut self, t: f64) -> Result<(), RecordingError> {
        if let Some(t0) = self.chunk_start {
            let half = 0.5 * self.options.chunk_duration_s;
            let span = t.is_finite() && t - t0 >= half;
            let old = self.chunk_opened.elapsed().as_secs_f64() >= half;
            if span || old {
                self.worker.close()?;
                self.chunk_start = None;
            }
        }
        if self.chunk_start.is_none() {
            self.chunk_start = Some(if t.is_finite() { t } else { 0.0 });
            self.chunk_opened = Instant::now();
        }
        Ok(())
    }

    /// Writes a body frame (and its Foxglove transforms).
    pub fn write_frame(&mut self, f: &RecordedFrame) -> Result<(), RecordingError> {
        self.before_message(f.frame.time)?;
        self.worker.frame(f)?;
        self.summary.frames += 1;
        Ok(())
    }

    /// Writes a command vector, one value per [`RecordingWriter::dofs`].
    ///
    /// Errors: the number of values differs from the number of DoFs (the metadata names
    /// no robot or protocol when there are none).
    pub fn write_command(&mut self, c: &Command) -> Result<(), RecordingError> {
        if c.values.len() != self.dofs.len() {
            return Err(RecordingError::invalid(
                &self.path,
                format!(
                    "a command at t = {} s has {} values but the recording's DoFs are [{}] \
                     (from the metadata's robot or protocol)",
                    c.time,
                    c.values.len(),
                    self.dofs.join(", ")
                ),
            ));
        }
        self.before_message(c.time)?;
        self.worker.command(c)?;
        self.summary.commands += 1;
        Ok(())
    }

    /// Writes a phase mark.
    pub fn write_phase(&mut self, p: &PhaseMark) -> Result<(), RecordingError> {
        self.before_message(p.time)?;
        self.worker.phase(p)?;
        self.summary.phases += 1;
        Ok(())
    }

    /// Writes an event.
    pub fn write_event(&mut self, e: &Event) -> Result<(), RecordingError> {
        self.before_message(e.time)?;
        self.worker.event(e)?;
        self.summary.events += 1;
        Ok(())
    }

    /// Sets the DoF names commands are written with (the recording's own, when they
    /// differ from the metadata's).
    fn set_dofs(&mut self, dofs: Vec<String>) -> Result<(), RecordingError> {
        self.worker.dofs(dofs.clone())?;
        self.dofs = dofs;
        Ok(())
    }

    /// Closes the last chunk, writes the summary section and the footer, and flushes the
    /// file to disk.
    pub fn finish(mut self) -> Result<WriteSummary, RecordingError> {
        let (mut inner, sync) = self.worker.stop()?;
        let summary = self.summary();
        inner
            .finish()
            .map_err(|e| RecordingError::mcap(&self.path, "write", e))?;
        let path = self.path.clone();
        let mut out = inner.into_inner();
        out.flush()
            .map_err(|e| RecordingError::io(&path, "write", e))?;
        drop(out);
        sync.sync_all()
            .map_err(|e| RecordingError::io(&path, "write", e))?;
        Ok(summary)
    }
}

/// Attaches the protocol JSON.
fn attach_protocol(
    w: &mut mcap::Writer<BufWriter<File>>,
    p: &Protocol,
    start_ns: u64,
) -> Result<(), mcap::McapError> {
    let text = p.to_json();
    w.attach(&mcap::Attachment {
        log_time: start_ns,
        create_time: start_ns,
        name: PROTOCOL_ATTACHMENT.into(),
        media_type: "application/json".into(),
        data: std::borrow::Cow::Borrowed(text.as_bytes()),
    })
}

/// Writes a whole recording: the metadata, then frames, commands, phases and events
/// merged in time order (each list in its own order), then the summary.
pub fn write_recording(
    path: &Path,
    rec: &Recording,
    options: &WriterOptions,
) -> Result<WriteSummary, RecordingError> {
    let mut w = RecordingWriter::create(path, &rec.meta, options)?;
    if !rec.dofs.is_empty() && rec.dofs != w.dofs {
        w.set_dofs(rec.dofs.clone())?;
    }
    let (mut f, mut c, mut p, mut e) = (0, 0, 0, 0);
    let key = |t: f64| if t.is_nan() { f64::INFINITY } else { t };
    loop {
        let next = [
            rec.frames.get(f).map(|x| key(x.frame.time)),
            rec.commands.get(c).map(|x| key(x.time)),
            rec.phases.get(p).map(|x| key(x.time)),
            rec.events.get(e).map(|x| key(x.time)),
        ];
        let Some((which, _)) = next
            .iter()
            .enumerate()
            .filter_map(|(i, t)| t.map(|t| (i, t)))
            .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)))
        else {
            break;
        };
        match which {
            0 => {
                w.write_frame(&rec.frames[f])?;
                f += 1;
            }
            1 => {
                w.write_command(&rec.commands[c])?;
                c += 1;
            }
            2 => {
                w.write_phase(&rec.phases[p])?;
                p += 1;
            }
            _ => {
                w.write_event(&rec.events[e])?;
                e += 1;
            }
        }
    }
    w.finish()
}

/// Nanoseconds since the Unix epoch, now (0 if the clock is before 1970).
fn unix_now_ns() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| u64::try_from(d.as_nanos()).unwrap_or(u64::MAX))
        .unwrap_or(0)
}

// ---------------------------------------------------------------------------------------
// Scanner: a linear pass over the records, robust to a cut or damaged tail.
// ---------------------------------------------------------------------------------------

/// How a read went: whether the file was finished, and what was left out.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ReadReport {
    /// The file's size, bytes.
    pub file_bytes: u64,
    /// Whether the file was finished: the data end, the summary, the footer and the
    /// closing magic are all there.
    pub complete: bool,
    /// Bytes at the end that were not read: a record cut by a crash, or damage.
    pub ignored_bytes: u64,
    /// Offset of the first ignored byte.
    pub ignored_from: Option<u64>,
    /// Why reading stopped early, if it did.
    pub reason: Option<String>,
    /// Chunks read.
    pub chunks: u64,
    /// Messages read (all channels).
    pub messages: u64,
    /// Messages on channels the reader does not decode (`/tf`, other tools' channels).
    pub other_messages: u64,
    /// Messages whose channel record was lost (they cannot be decoded or copied).
    pub orphan_messages: u64,
}

impl fmt::Display for ReadReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.complete {
            write!(
                f,
                "complete ({} chunks, {} messages)",
                self.chunks, self.messages
            )
        } else {
            write!(
                f,
                "not finished (no summary): read {} complete chunks, {} messages; ignored the last {} bytes",
                self.chunks, self.messages, self.ignored_bytes
            )?;
            if let (Some(at), Some(why)) = (self.ignored_from, &self.reason) {
                write!(f, " from byte {at} ({why})")?;
            }
            Ok(())
        }
    }
}

/// A record handed to a scan visitor, with the offset of the top-level record holding it.
type Visit<'v> = dyn FnMut(&Record<'_>, u64) -> Result<(), RecordingError> + 'v;

/// Scans `path`, calling `visit` for every schema, channel, message, metadata and
/// attachment record of the data section, chunk by chunk (a chunk's records only once
/// the whole chunk has decoded and its CRC matched).
///
/// With `salvage`, any damage ends the scan (everything after it is ignored and
/// reported); without, damage in a finished file is [`RecordingError::Damaged`].
fn scan(path: &Path, salvage: bool, visit: &mut Visit<'_>) -> Result<ReadReport, RecordingError> {
    let file = File::open(path).map_err(|e| RecordingError::io(path, "read", e))?;
    let len = file
        .metadata()
        .map_err(|e| RecordingError::io(path, "read", e))?
        .len();
    let mut report = ReadReport {
        file_bytes: len,
        ..ReadReport::default()
    };
    let mut r = BufReader::with_capacity(1 << 16, file);
    let mut magic = [0u8; 8];
    let n = read_up_to(&mut r, &mut magic).map_err(|e| RecordingError::io(path, "read", e))?;
    if n < MAGIC.len() || magic != MAGIC {
        let message = if magic[..n] == MAGIC[..n] {
            format!("the file ends after {n} bytes, inside the MCAP magic: nothing was recorded")
        } else {
            "the file does not start with the MCAP magic bytes (\\x89MCAP0\\r\\n)".to_string()
        };
        return Err(RecordingError::NotMcap {
            path: path.to_path_buf(),
            message,
        });
    }
    // Whether the file claims to be finished: it ends with the magic too.
    let finished = len >= 16 && {
        let mut tail = [0u8; 8];
        let mut f2 = File::open(path).map_err(|e| RecordingError::io(path, "read", e))?;
        use std::io::Seek;
        f2.seek(io::SeekFrom::End(-8))
            .and_then(|_| f2.read_exact(&mut tail))
            .map_err(|e| RecordingError::io(path, "read", e))?;
        tail == MAGIC
    };
    let mut pos: u64 = 8;
    let mut body: Vec<u8> = Vec::new();
    let mut saw_header = false;
    let mut data_end = false;
    let mut pending: Vec<Record<'static>> = Vec::new();

    // Ends the scan at `at`, ignoring the rest of the file.
    let stop = |report: &mut ReadReport,
                at: u64,
                why: String,
                damage: bool|
     -> Result<(), RecordingError> {
        if damage && finished && !salvage {
            return Err(RecordingError::Damaged {
                path: path.to_path_buf(),
                offset: at,
                message: why,
            });
        }
        report.ignored_bytes = len - at;
        report.ignored_from = (len > at).then_some(at);
        report.reason = Some(why);
        Ok(())
    };

    loop {
        if pos == len {
            if !data_end || !report.complete {
                stop(
                    &mut report,
                    pos,
                    "the file ends before its summary: the recording was not finished".into(),
                    false,
                )?;
            }
            break;
        }
        if report.complete {
            // Bytes after the closing magic.
            stop(
                &mut report,
                pos,
                "bytes after the closing MCAP magic".into(),
                true,
            )?;
            break;
        }
        let left = len - pos;
        if left < 9 {
            // The closing magic (8 bytes) after the footer.
            stop(
                &mut report,
                pos,
                format!("the last record is cut off ({left} bytes)"),
                false,
            )?;
            break;
        }
        let mut head = [0u8; 9];
        r.read_exact(&mut head)
            .map_err(|e| RecordingError::io(path, "read", e))?;
        let opcode = head[0];
        let rec_len = u64::from_le_bytes(head[1..9].try_into().unwrap_or([0; 8]));
        if rec_len > left - 9 {
            stop(
                &mut report,
                pos,
                format!(
                    "the last record (opcode {opcode:#04x}) claims {rec_len} bytes but only {} remain: \
                     it was cut off",
                    left - 9
                ),
                false,
            )?;
            break;
        }
        if opcode == 0 {
            stop(&mut report, pos, "invalid record opcode 0x00".into(), true)?;
            break;
        }
        if !saw_header && opcode != op::HEADER {
            return Err(RecordingError::NotMcap {
                path: path.to_path_buf(),
                message: format!("the first record (opcode {opcode:#04x}) is not an MCAP header"),
            });
        }
        let n = rec_len as usize;
        // Summary-section records, and index and statistics records anywhere, are
        // not needed: skip them unread.
        let skip = (data_end && opcode != op::FOOTER) || !PARSED.contains(&opcode);
        if skip {
            // Summary-section records: skip them unread.
            io::copy(&mut (&mut r).take(rec_len), &mut io::sink())
                .map_err(|e| RecordingError::io(path, "read", e))?;
            pos += 9 + rec_len;
            continue;
        }
        body.resize(n, 0);
        r.read_exact(&mut body)
            .map_err(|e| RecordingError::io(path, "read", e))?;
        let parsed = if lengths_fit(opcode, &body) {
            mcap::parse_record(opcode, &body).map_err(|e| e.to_string())
        } else {
            Err("a length inside it overruns the record".to_string())
        };
        let record = match parsed {
            Ok(rec) => rec,
            Err(e) => {
                stop(
                    &mut report,
                    pos,
                    format!("record (opcode {opcode:#04x}) does not parse: {e}"),
                    true,
                )?;
                break;
            }
        };
        match &record {
            Record::Header(_) => saw_header = true,
            Record::Chunk { header, data } => {
                if header.uncompressed_size > MAX_CHUNK_BYTES {
                    stop(
                        &mut report,
                        pos,
                        format!(
                            "a chunk claims {} bytes uncompressed, more than the 256 MiB allowed",
                            header.uncompressed_size
                        ),
                        true,
                    )?;
                    break;
                }
                pending.clear();
                if let Err(e) = decode_chunk(header, data, &mut pending) {
                    stop(
                        &mut report,
                        pos,
                        format!("a chunk does not decode: {e}"),
                        true,
                    )?;
                    break;
                }
                report.chunks += 1;
                for rec in &pending {
                    if let Record::Message { .. } = rec {
                        report.messages += 1;
                    }
                    visit(rec, pos)?;
                }
            }
            Record::Message { .. } => {
                report.messages += 1;
                visit(&record, pos)?;
            }
            Record::Schema { .. }
            | Record::Channel(_)
            | Record::Metadata(_)
            | Record::Attachment { .. } => {
                visit(&record, pos)?;
            }
            Record::DataEnd(_) => data_end = true,
            Record::Footer(_) if data_end => {
                // The closing magic must follow, and end the file.
                let mut m = [0u8; 8];
                let got =
                    read_up_to(&mut r, &mut m).map_err(|e| RecordingError::io(path, "read", e))?;
                pos += 9 + rec_len;
                if got == 8 && m == MAGIC {
                    pos += 8;
                    report.complete = true;
                    continue;
                }
                stop(
                    &mut report,
                    pos,
                    "the footer is not followed by the MCAP magic".into(),
                    got == 8,
                )?;
                break;
            }
            _ => {}
        }
        pos += 9 + rec_len;
    }
    if !saw_header {
        return Err(RecordingError::NotMcap {
            path: path.to_path_buf(),
            message: "the file holds no complete MCAP header record".into(),
        });
    }
    Ok(report)
}

/// The record kinds the scanner parses; all others (indexes, statistics, summary offsets,
/// unknown records) are skipped unread.
const PARSED: [u8; 9] = [
    op::HEADER,
    op::FOOTER,
    op::SCHEMA,
    op::CHANNEL,
    op::MESSAGE,
    op::CHUNK,
    op::ATTACHMENT,
    op::METADATA,
    op::DATA_END,
];

/// A cursor over a record body that checks length prefixes.
struct Lengths<'a> {
    b: &'a [u8],
    i: usize,
}

impl Lengths<'_> {
    fn skip(&mut self, n: usize) -> bool {
        match self.i.checked_add(n) {
            Some(e) if e <= self.b.len() => {
                self.i = e;
                true
            }
            _ => false,
        }
    }

    fn u32(&mut self) -> Option<usize> {
        let v = self.b.get(self.i..self.i + 4)?;
        self.i += 4;
        Some(u32::from_le_bytes(v.try_into().ok()?) as usize)
    }

    /// `u64`-length-prefixed bytes.
    fn bytes_u64(&mut self) -> bool {
        let Some(v) = self.b.get(self.i..self.i + 8) else {
            return false;
        };
        self.i += 8;
        let n = u64::from_le_bytes(v.try_into().unwrap_or([0xff; 8]));
        usize::try_from(n).is_ok_and(|n| self.skip(n))
    }

    /// A `u32`-prefixed string.
    fn string(&mut self) -> bool {
        self.u32().is_some_and(|n| self.skip(n))
    }

    /// A `u32`-byte-length-prefixed map of string pairs.
    fn map(&mut self) -> bool {
        let Some(n) = self.u32() else { return false };
        let Some(end) = self.i.checked_add(n).filter(|&e| e <= self.b.len()) else {
            return false;
        };
        let mut inner = Lengths {
            b: &self.b[..end],
            i: self.i,
        };
        while inner.i < end {
            if !(inner.string() && inner.string()) {
                return false;
            }
        }
        self.i = end;
        true
    }
}

/// Whether every length-prefixed string and map of a record lies inside its body, so
/// that parsing it allocates no more than the body holds.
fn lengths_fit(opcode: u8, body: &[u8]) -> bool {
    let mut c = Lengths { b: body, i: 0 };
    match opcode {
        op::HEADER => c.string() && c.string(),
        op::SCHEMA => c.skip(2) && c.string() && c.string(),
        op::CHANNEL => c.skip(4) && c.string() && c.string() && c.map(),
        op::CHUNK => c.skip(28) && c.string(),
        op::ATTACHMENT => c.skip(16) && c.string() && c.string() && c.bytes_u64() && c.skip(4),
        op::METADATA => c.string() && c.map(),
        _ => true,
    }
}

/// Decompresses a chunk (none or zstd), checks its size and CRC, and parses its records
/// into `out`. Allocation is bounded by the chunk's declared size, itself bounded by the
/// caller; any inconsistency is an error, and then `out` must be discarded.
fn decode_chunk(
    header: &records::ChunkHeader,
    data: &[u8],
    out: &mut Vec<Record<'static>>,
) -> Result<(), String> {
    let size = usize::try_from(header.uncompressed_size).map_err(|_| "absurd size".to_string())?;
    let owned;
    let content: &[u8] = match header.compression.as_str() {
        "" => data,
        "zstd" => {
            owned = zstd::bulk::decompress(data, size).map_err(|e| format!("zstd: {e}"))?;
            &owned
        }
        other => {
            return Err(format!(
                "chunk compression `{other}` is not supported (bomi reads none and zstd)"
            ))
        }
    };
    if content.len() != size {
        return Err(format!(
            "it holds {} bytes uncompressed, its header says {size}",
            content.len()
        ));
    }
    if header.uncompressed_crc != 0 {
        let crc = crc32fast::hash(content);
        if crc != header.uncompressed_crc {
            return Err(format!(
                "CRC mismatch (stored {:08x}, computed {crc:08x})",
                header.uncompressed_crc
            ));
        }
    }
    let mut pos = 0usize;
    while pos < content.len() {
        let head = content
            .get(pos..pos + 9)
            .ok_or_else(|| format!("a record is cut off at byte {pos} of the chunk"))?;
        let opcode = head[0];
        let len = u64::from_le_bytes(head[1..9].try_into().unwrap_or([0; 8]));
        let end = usize::try_from(len)
            .ok()
            .and_then(|l| (pos + 9).checked_add(l))
            .filter(|&e| e <= content.len())
            .ok_or_else(|| format!("a record at byte {pos} of the chunk overruns it"))?;
        let body = &content[pos + 9..end];
        if !PARSED.contains(&opcode) {
            pos = end;
            continue;
        }
        if !lengths_fit(opcode, body) {
            return Err(format!(
                "record at byte {pos} of the chunk: a length inside it overruns the record"
            ));
        }
        let record = mcap::parse_record(opcode, body)
            .map_err(|e| format!("record at byte {pos} of the chunk: {e}"))?;
        out.push(record.into_owned());
        pos = end;
    }
    Ok(())
}

/// Reads until `buf` is full or the input ends; returns the bytes read.
fn read_up_to(r: &mut impl Read, buf: &mut [u8]) -> io::Result<usize> {
    let mut n = 0;
    while n < buf.len() {
        match r.read(&mut buf[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(n)
}

// ---------------------------------------------------------------------------------------
// Reader.
// ---------------------------------------------------------------------------------------

/// Which of bomi's message kinds a channel carries.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Body,
    Command,
    Phase,
    Event,
    Other,
}

/// Reads a recording: a finished file, or one whose session crashed (see the module
/// docs). Use [`read_recording_with_report`] to learn what was left out.
pub fn read_recording(path: &Path) -> Result<Recording, RecordingError> {
    read_recording_with_report(path).map(|(r, _)| r)
}

/// Reads a recording and says how the read went.
pub fn read_recording_with_report(path: &Path) -> Result<(Recording, ReadReport), RecordingError> {
    let mut rec = Recording::default();
    let mut schemas: HashMap<u16, (String, String)> = HashMap::new();
    let mut channels: HashMap<u16, (Kind, String)> = HashMap::new();
    let mut other = 0u64;
    let mut orphans = 0u64;
    let mut dofs: Option<Vec<String>> = None;
    let mut visit = |record: &Record<'_>, _offset: u64| -> Result<(), RecordingError> {
        match record {
            Record::Schema { header, .. } => {
                schemas.insert(header.id, (header.name.clone(), header.encoding.clone()));
            }
            Record::Channel(c) => {
                let kind = match schemas.get(&c.schema_id) {
                    Some((name, _)) if c.message_encoding == "json" => match name.as_str() {
                        SCHEMA_BODY => Kind::Body,
                        SCHEMA_COMMAND => Kind::Command,
                        SCHEMA_PHASE => Kind::Phase,
                        SCHEMA_EVENT => Kind::Event,
                        _ => Kind::Other,
                    },
                    _ => Kind::Other,
                };
                channels.insert(c.id, (kind, c.topic.clone()));
            }
            Record::Metadata(m) => match m.name.as_str() {
                METADATA_NAME => {
                    rec.meta.apply_record(&m.metadata, path)?;
                }
                EXTRA_METADATA_NAME => rec.meta.extra.extend(m.metadata.clone()),
                other_name => {
                    for (k, v) in &m.metadata {
                        rec.meta
                            .extra
                            .insert(format!("{other_name}.{k}"), v.clone());
                    }
                }
            },
            Record::Attachment { header, data, .. } if header.name == PROTOCOL_ATTACHMENT => {
                let text = std::str::from_utf8(data).map_err(|_| {
                    RecordingError::invalid(path, "the protocol attachment is not UTF-8")
                })?;
                rec.meta.protocol = Some(Protocol::from_json(text).map_err(|e| {
                    RecordingError::invalid(path, format!("the protocol attachment: {e}"))
                })?);
            }
            Record::Message { header, data } => {
                let Some((kind, topic)) = channels.get(&header.channel_id) else {
                    orphans += 1;
                    return Ok(());
                };
                let err = |message: String| RecordingError::Message {
                    path: path.to_path_buf(),
                    topic: topic.clone(),
                    sequence: header.sequence,
                    message,
                };
                match kind {
                    Kind::Other => other += 1,
                    Kind::Body => rec.frames.push(decode_body(data).map_err(err)?),
                    Kind::Command => {
                        let (names, c) = decode_command(data).map_err(err)?;
                        match &dofs {
                            None => dofs = Some(names),
                            Some(d) if *d != names => {
                                return Err(err(format!(
                                    "the command DoFs changed from [{}] to [{}]",
                                    d.join(", "),
                                    names.join(", ")
                                )))
                            }
                            Some(_) => {}
                        }
                        rec.commands.push(c);
                    }
                    Kind::Phase => rec.phases.push(decode_phase(data).map_err(err)?),
                    Kind::Event => rec.events.push(decode_event(data).map_err(err)?),
                }
            }
            _ => {}
        }
        Ok(())
    };
    let mut report = scan(path, false, &mut visit)?;
    report.other_messages = other;
    report.orphan_messages = orphans;
    rec.dofs = dofs.unwrap_or_else(|| rec.meta.dof_names());
    Ok((rec, report))
}

/// Parses a payload.
fn parse_json(data: &[u8]) -> Result<Value, String> {
    json::parse(data)
}

/// A required number member (`null` reads as NaN when `nullable`).
fn num(v: &Value, key: &str, nullable: bool) -> Result<f64, String> {
    match v.get(key) {
        Some(Value::Number(x)) => Ok(*x),
        Some(Value::Null) if nullable => Ok(f64::NAN),
        Some(_) => Err(format!("`{key}` is not a number")),
        None => Err(format!("`{key}` is missing")),
    }
}

/// A required string member.
fn string(v: &Value, key: &str) -> Result<String, String> {
    v.get(key)
        .and_then(Value::as_str)
        .map(str::to_string)
        .ok_or_else(|| format!("`{key}` is missing or not a string"))
}

/// A pose object.
fn decode_pose(v: &Value, seg: &str) -> Result<Pose, String> {
    let p = v
        .get("position")
        .ok_or_else(|| format!("`poses.{seg}.position` is missing"))?;
    let o = v
        .get("orientation")
        .ok_or_else(|| format!("`poses.{seg}.orientation` is missing"))?;
    let c = |obj: &Value, k: &str, what: &str| {
        obj.get(k)
            .and_then(Value::as_f64)
            .ok_or_else(|| format!("`poses.{seg}.{what}.{k}` is missing or not a number"))
    };
    let position = Vec3::new(
        c(p, "x", "position")?,
        c(p, "y", "position")?,
        c(p, "z", "position")?,
    );
    let q = [
        c(o, "x", "orientation")?,
        c(o, "y", "orientation")?,
        c(o, "z", "orientation")?,
        c(o, "w", "orientation")?,
    ];
    let norm2: f64 = q.iter().map(|x| x * x).sum();
    // A quaternion written by bomi is unit to rounding: keep its bits exactly.
    let rotation = if (norm2 - 1.0).abs() < 1e-9 {
        UnitQuaternion::new_unchecked(Quaternion::new(q[3], q[0], q[1], q[2]))
    } else {
        quat_from_xyzw(q).map_err(|e| format!("`poses.{seg}.orientation`: {e}"))?
    };
    Ok(Pose::new(position, rotation))
}

fn decode_body(data: &[u8]) -> Result<RecordedFrame, String> {
    let v = parse_json(data)?;
    let mut frame = BodyFrame::empty(num(&v, "time", false)?);
    let source_time = num(&v, "source_time", true)?;
    let receive_time = num(&v, "receive_time", true)?;
    let poses = v
        .get("poses")
        .and_then(Value::as_object)
        .ok_or("`poses` is missing or not an object")?;
    for (name, pv) in poses {
        if matches!(pv, Value::Null) {
            continue;
        }
        let seg = Segment::parse(name).map_err(|e| format!("`poses`: {e}"))?;
        frame.set(seg, Some(decode_pose(pv, name)?));
    }
    Ok(RecordedFrame {
        frame,
        source_time,
        receive_time,
    })
}

fn decode_command(data: &[u8]) -> Result<(Vec<String>, Command), String> {
    let v = parse_json(data)?;
    let time = num(&v, "time", false)?;
    let names = v
        .get("dofs")
        .and_then(Value::as_array)
        .ok_or("`dofs` is missing or not an array")?
        .iter()
        .map(|d| {
            d.as_str()
                .map(str::to_string)
                .ok_or("`dofs` holds a non-string")
        })
        .collect::<Result<Vec<_>, _>>()?;
    let values = v
        .get("values")
        .and_then(Value::as_array)
        .ok_or("`values` is missing or not an array")?
        .iter()
        .map(|x| match x {
            Value::Number(n) => Ok(*n),
            Value::Null => Ok(f64::NAN),
            _ => Err("`values` holds a non-number"),
        })
        .collect::<Result<Vec<_>, _>>()?;
    if values.len() != names.len() {
        return Err(format!("{} values for {} DoFs", values.len(), names.len()));
    }
    Ok((names, Command { time, values }))
}

fn decode_phase(data: &[u8]) -> Result<PhaseMark, String> {
    let v = parse_json(data)?;
    let rep = num(&v, "rep", false)?;
    if !(rep >= 0.0 && rep <= u32::MAX as f64 && rep.fract() == 0.0) {
        return Err(format!("`rep` = {rep} is not a repetition number"));
    }
    Ok(PhaseMark {
        time: num(&v, "time", false)?,
        label: string(&v, "phase")?,
        rep: rep as u32,
    })
}

fn decode_event(data: &[u8]) -> Result<Event, String> {
    let v = parse_json(data)?;
    Ok(Event {
        time: num(&v, "time", false)?,
        kind: string(&v, "kind")?,
        text: string(&v, "text")?,
    })
}

// ---------------------------------------------------------------------------------------
// Recover.
// ---------------------------------------------------------------------------------------

/// What [`recover`] did.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct RecoverReport {
    /// How the damaged file read.
    pub read: ReadReport,
    /// Messages copied to the new file.
    pub messages_written: u64,
    /// Metadata records copied.
    pub metadata_written: u64,
    /// Attachments copied.
    pub attachments_written: u64,
}

impl fmt::Display for RecoverReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "input {}; wrote {} messages, {} metadata records, {} attachments",
            self.read, self.messages_written, self.metadata_written, self.attachments_written
        )
    }
}

/// Rewrites `input` (a crashed or damaged recording) as `output`, a valid MCAP file with
/// a summary: every schema, channel, message, metadata record and attachment before the
/// first damage is copied as it was, on every channel (bomi's or not), in file order.
/// Messages whose channel record was lost cannot be copied and are counted.
///
/// `output` must differ from `input`; with [`WriterOptions::overwrite`] off it must not
/// exist.
pub fn recover(
    input: &Path,
    output: &Path,
    options: &WriterOptions,
) -> Result<RecoverReport, RecordingError> {
    let same = match (input.canonicalize(), output.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => input == output,
    };
    if same {
        return Err(RecordingError::invalid(
            output,
            "recover needs an output file other than its input",
        ));
    }
    // Check the input before creating the output.
    scan(input, true, &mut |_, _| Ok(()))?;
    let file = if options.overwrite {
        File::create(output)
    } else {
        File::options().write(true).create_new(true).open(output)
    }
    .map_err(|e| RecordingError::io(output, "create", e))?;
    let mut mcap_options = options.mcap_options();
    mcap_options = mcap_options.chunk_size(Some(options.chunk_size as u64));
    let mut w = mcap_options
        .create(BufWriter::with_capacity(1 << 16, file))
        .map_err(|e| RecordingError::mcap(output, "write", e))?;
    let mut schemas: HashMap<u16, Arc<mcap::Schema<'static>>> = HashMap::new();
    let mut channels: HashMap<u16, Arc<mcap::Channel<'static>>> = HashMap::new();
    let mut report = RecoverReport::default();
    let mut orphans = 0u64;
    let out_err = |e| RecordingError::mcap(output, "write", e);
    let mut visit = |record: &Record<'_>, _offset: u64| -> Result<(), RecordingError> {
        match record {
            Record::Schema { header, data } => {
                schemas.insert(
                    header.id,
                    Arc::new(mcap::Schema {
                        id: header.id,
                        name: header.name.clone(),
                        encoding: header.encoding.clone(),
                        data: std::borrow::Cow::Owned(data.to_vec()),
                    }),
                );
            }
            Record::Channel(c) => {
                channels.insert(
                    c.id,
                    Arc::new(mcap::Channel {
                        id: c.id,
                        topic: c.topic.clone(),
                        schema: schemas.get(&c.schema_id).cloned(),
                        message_encoding: c.message_encoding.clone(),
                        metadata: c.metadata.clone(),
                    }),
                );
            }
            Record::Message { header, data } => match channels.get(&header.channel_id) {
                Some(ch) => {
                    w.write(&mcap::Message {
                        channel: ch.clone(),
                        sequence: header.sequence,
                        log_time: header.log_time,
                        publish_time: header.publish_time,
                        data: std::borrow::Cow::Borrowed(data),
                    })
                    .map_err(out_err)?;
                    report.messages_written += 1;
                }
                None => orphans += 1,
            },
            Record::Metadata(m) => {
                w.write_metadata(m).map_err(out_err)?;
                report.metadata_written += 1;
            }
            Record::Attachment { header, data, .. } => {
                w.attach(&mcap::Attachment {
                    log_time: header.log_time,
                    create_time: header.create_time,
                    name: header.name.clone(),
                    media_type: header.media_type.clone(),
                    data: std::borrow::Cow::Borrowed(data),
                })
                .map_err(out_err)?;
                report.attachments_written += 1;
            }
            _ => {}
        }
        Ok(())
    };
    let mut read = scan(input, true, &mut visit)?;
    read.orphan_messages = orphans;
    report.read = read;
    w.finish().map_err(out_err)?;
    let mut out = w.into_inner();
    out.flush()
        .map_err(|e| RecordingError::io(output, "write", e))?;
    out.get_ref()
        .sync_all()
        .map_err(|e| RecordingError::io(output, "write", e))?;
    Ok(report)
}

// ---------------------------------------------------------------------------------------
// Conversions.
// ---------------------------------------------------------------------------------------

impl Recording {
    /// The body frames alone.
    pub fn body_frames(&self) -> Vec<BodyFrame> {
        self.frames.iter().map(|f| f.frame.clone()).collect()
    }

    /// A dataset from the recording (DESIGN.md §10): features of `representation`,
    /// commands and phases from the imitation protocol.
    ///
    /// The protocol is `protocol_override` (with its offset), else the recording's own
    /// ([`RecordingMeta::protocol`], [`RecordingMeta::protocol_offset_s`]), through
    /// [`bomi_core::dataset::from_frames`]. A recording without a protocol is aligned
    /// with its own command and phase messages instead: each frame takes the latest
    /// command and phase at or before its time (frames before the first of either are
    /// dropped as outside the protocol), and the neutral pose is the mean over the frames
    /// of the first `rest` phase.
    ///
    /// Errors ([`CoreError`]): no protocol and no commands or phases; no frames in the
    /// first rest; a DoF without a manoeuvre; what [`Dataset::new`] rejects.
    pub fn to_dataset(
        &self,
        representation: Representation,
        protocol_override: Option<(&Protocol, f64)>,
    ) -> Result<(Dataset, FrameCounts), CoreError> {
        let frames = self.body_frames();
        let protocol = protocol_override.or(self
            .meta
            .protocol
            .as_ref()
            .map(|p| (p, self.meta.protocol_offset_s)));
        if let Some((p, offset)) = protocol {
            let (ds, _, counts) = from_frames(&frames, representation, p, offset, None)?;
            return Ok((ds, counts));
        }
        self.dataset_from_messages(&frames, representation)
    }

    /// [`Recording::to_dataset`] without a protocol.
    fn dataset_from_messages(
        &self,
        frames: &[BodyFrame],
        representation: Representation,
    ) -> Result<(Dataset, FrameCounts), CoreError> {
        if self.commands.is_empty() || self.phases.is_empty() || self.dofs.is_empty() {
            return Err(CoreError::InvalidData(
                "the recording has no imitation protocol, and no command and phase messages to \
                 align the frames with: give the protocol (--protocol)"
                    .into(),
            ));
        }
        let mut commands: Vec<&Command> =
            self.commands.iter().filter(|c| !c.time.is_nan()).collect();
        commands.sort_by(|a, b| a.time.total_cmp(&b.time));
        let mut phases: Vec<(f64, Phase, u32)> = self
            .phases
            .iter()
            .filter(|p| !p.time.is_nan())
            .map(|p| Ok((p.time, Phase::parse(&p.label, &self.dofs)?, p.rep)))
            .collect::<Result<_, CoreError>>()?;
        phases.sort_by(|a, b| a.0.total_cmp(&b.0));
        let command_times: Vec<f64> = commands.iter().map(|c| c.time).collect();
        let phase_times: Vec<f64> = phases.iter().map(|p| p.0).collect();
        let latest = |times: &[f64], t: f64| times.partition_point(|&x| x <= t).checked_sub(1);
        let command_at = |t: f64| latest(&command_times, t);
        let phase_at = |t: f64| latest(&phase_times, t);
        // The first rest run.
        let first_rest = phases
            .iter()
            .position(|p| p.1 == Phase::Rest)
            .ok_or_else(|| {
                CoreError::InvalidData(
                    "the recording's phase messages hold no rest: no neutral pose".into(),
                )
            })?;
        let rest_start = phases[first_rest].0;
        let rest_end = phases[first_rest + 1..]
            .iter()
            .find(|p| p.1 != Phase::Rest)
            .map_or(f64::INFINITY, |p| p.0);
        let neutral = NeutralPose::from_frames(
            frames
                .iter()
                .filter(|f| f.time >= rest_start && f.time < rest_end),
        )
        .map_err(|e| CoreError::InvalidData(format!("neutral pose from the first rest: {e}")))?;
        let p = representation.dim();
        let d = self.dofs.len();
        let mut parts = DatasetParts {
            feature_names: representation.feature_names(),
            dof_names: self.dofs.clone(),
            ..DatasetParts::default()
        };
        let mut counts = FrameCounts::default();
        let mut x = vec![0.0; p];
        for f in frames {
            let (Some(ci), Some(pi)) = (command_at(f.time), phase_at(f.time)) else {
                counts.outside_protocol += 1;
                continue;
            };
            if representation.features(f, &neutral, &mut x).is_err() {
                counts.missing_segment += 1;
                continue;
            }
            let c = commands[ci];
            if c.values.len() != d {
                return Err(CoreError::InvalidData(format!(
                    "a command at t = {} s has {} values for {} DoFs",
                    c.time,
                    c.values.len(),
                    d
                )));
            }
            parts.time.push(f.time);
            parts.x.extend_from_slice(&x);
            parts.u.extend_from_slice(&c.values);
            parts.phases.push(phases[pi].1);
            parts.reps.push(phases[pi].2);
            counts.used += 1;
        }
        Ok((Dataset::new(parts)?, counts))
    }

    /// The recording's body as a motion-capture take (one rigid body per segment that is
    /// valid in at least one frame, named by the segment), for BIDS export and
    /// `bomi inspect`. Take time starts at 0: the first frame's time is kept in the
    /// metadata as `time_offset_s`.
    pub fn to_take(&self, source: &str) -> MocapTake {
        let t0 = self.frames.first().map_or(0.0, |f| f.frame.time);
        let time: Vec<f64> = self.frames.iter().map(|f| f.frame.time - t0).collect();
        let bodies = ALL_SEGMENTS
            .iter()
            .filter(|s| self.frames.iter().any(|f| f.frame.get(**s).is_some()))
            .map(|&s| RigidBodyTrack {
                name: s.name().to_string(),
                kind: "bomi segment".into(),
                parent: s.parent().map(|p| p.name().to_string()),
                poses: self
                    .frames
                    .iter()
                    .map(|f| f.frame.get(s).copied())
                    .collect(),
            })
            .collect();
        let mut metadata = vec![("time_offset_s".to_string(), fmt_f64(t0))];
        if let Some(p) = &self.meta.participant {
            metadata.push(("participant".into(), p.clone()));
        }
        if let Some(s) = &self.meta.source {
            metadata.push(("source".into(), s.clone()));
        }
        MocapTake {
            source: source.to_string(),
            format: FORMAT.to_string(),
            rate_hz: self.meta.rate_hz.unwrap_or_else(|| estimate_rate(&time)),
            time,
            bodies,
            markers: Vec::new(),
            conversion: "bomi recording: already in bomi's frame (x forward, y left, z up; metres)"
                .into(),
            metadata,
        }
    }

    /// What `bomi inspect` prints about the recording.
    pub fn summary(&self, source: &str, report: Option<&ReadReport>) -> RecordingSummary {
        let n = self.frames.len();
        let segments = ALL_SEGMENTS
            .iter()
            .map(|&s| {
                let track: Vec<Option<()>> = self
                    .frames
                    .iter()
                    .map(|f| f.frame.get(s).map(|_| ()))
                    .collect();
                (s, GapStats::of(&track))
            })
            .collect();
        let time: Vec<f64> = self.frames.iter().map(|f| f.frame.time).collect();
        RecordingSummary {
            source: source.to_string(),
            meta: self.meta.clone(),
            dofs: self.dofs.clone(),
            frames: n,
            first_time: time.first().copied(),
            last_time: time.last().copied(),
            rate_hz: self.meta.rate_hz.unwrap_or_else(|| estimate_rate(&time)),
            segments,
            commands: self.commands.len(),
            phases: self.phases.len(),
            events: self.events.len(),
            report: report.cloned(),
        }
    }
}

/// The median frame rate of a time column (0 for fewer than two frames).
fn estimate_rate(time: &[f64]) -> f64 {
    let mut dt: Vec<f64> = time
        .windows(2)
        .map(|w| w[1] - w[0])
        .filter(|d| *d > 0.0 && d.is_finite())
        .collect();
    if dt.is_empty() {
        return 0.0;
    }
    dt.sort_by(f64::total_cmp);
    1.0 / dt[dt.len() / 2]
}

/// The summary of a recording; its [`fmt::Display`] is what `bomi inspect` prints.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordingSummary {
    /// The file.
    pub source: String,
    /// The metadata.
    pub meta: RecordingMeta,
    /// The command DoFs.
    pub dofs: Vec<String>,
    /// Number of body frames.
    pub frames: usize,
    /// Time of the first frame, s.
    pub first_time: Option<f64>,
    /// Time of the last frame, s.
    pub last_time: Option<f64>,
    /// Nominal (or, if unknown, median) frame rate, Hz.
    pub rate_hz: f64,
    /// Missing-data statistics per segment.
    pub segments: Vec<(Segment, GapStats)>,
    /// Number of commands.
    pub commands: usize,
    /// Number of phase marks.
    pub phases: usize,
    /// Number of events.
    pub events: usize,
    /// How the file read, if it was read from disk.
    pub report: Option<ReadReport>,
}

impl fmt::Display for RecordingSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let m = &self.meta;
        let or_unknown = |v: &Option<String>| v.clone().unwrap_or_else(|| "(unknown)".into());
        writeln!(f, "file:        {}", self.source)?;
        writeln!(
            f,
            "format:      {FORMAT} (MCAP), written by bomi {}",
            m.bomi_version
        )?;
        if let Some(r) = &self.report {
            writeln!(f, "integrity:   {r}")?;
        }
        writeln!(f, "participant: {}", or_unknown(&m.participant))?;
        if let Some(s) = &m.session {
            writeln!(f, "session:     {s}")?;
        }
        writeln!(f, "source:      {}", or_unknown(&m.source))?;
        match &m.robot {
            Some(r) => writeln!(
                f,
                "robot:       {} (DoFs: {})",
                r.name,
                r.dof_names().join(", ")
            )?,
            None => writeln!(f, "robot:       (unknown)")?,
        }
        match &m.protocol {
            Some(p) => writeln!(
                f,
                "protocol:    {} intervals, {:.1} s, DoFs {}; offset {} s (recording time t is protocol time t − offset)",
                p.intervals.len(),
                p.duration(),
                p.dofs.join(", "),
                m.protocol_offset_s
            )?,
            None => writeln!(f, "protocol:    none")?,
        }
        let span = match (self.first_time, self.last_time) {
            (Some(a), Some(b)) => format!("{a:.3}–{b:.3} s"),
            _ => "no frames".into(),
        };
        writeln!(f, "rate:        {:.3} Hz", self.rate_hz)?;
        writeln!(f, "frames:      {} ({span})", self.frames)?;
        writeln!(f, "segments:")?;
        for (seg, s) in &self.segments {
            if s.valid == 0 {
                writeln!(f, "  {seg}: never valid")?;
                continue;
            }
            write!(f, "  {seg}: {}/{} frames valid", s.valid, self.frames)?;
            if s.gaps > 0 {
                write!(
                    f,
                    ", {} gap{}, longest {} frames",
                    s.gaps,
                    if s.gaps == 1 { "" } else { "s" },
                    s.longest_gap
                )?;
            }
            writeln!(f)?;
        }
        writeln!(
            f,
            "commands:    {} ({})",
            self.commands,
            self.dofs.join(", ")
        )?;
        writeln!(f, "phases:      {}", self.phases)?;
        writeln!(f, "events:      {}", self.events)?;
        if let Some(map) = &m.segment_map {
            writeln!(f, "segment map:")?;
            for (name, seg) in map.iter() {
                writeln!(f, "  \"{name}\" = \"{seg}\"")?;
            }
        }
        for (k, v) in &m.extra {
            let v = if v.chars().count() > 80 {
                format!("{}…", v.chars().take(80).collect::<String>())
            } else {
                v.clone()
            };
            writeln!(f, "{k}: {v}")?;
        }
        Ok(())
    }
}

/// The segments of `needed` that no body of `take` maps to under `map`, or that are
/// mapped but valid in no frame: with the reason, for a message that says how to fix it.
pub fn missing_segments(
    take: &MocapTake,
    map: &SegmentMap,
    needed: &[Segment],
) -> Vec<(Segment, &'static str)> {
    needed
        .iter()
        .filter_map(|&seg| {
            let bodies: Vec<&RigidBodyTrack> = take
                .bodies
                .iter()
                .filter(|b| map.segment_for(&b.name) == Some(seg))
                .collect();
            if bodies.is_empty() {
                Some((seg, "no body is mapped to it"))
            } else if bodies[0].poses.iter().all(Option::is_none) {
                Some((seg, "its body is missing in every frame"))
            } else {
                None
            }
        })
        .collect()
}

/// A recording of an imported take aligned with an imitation protocol: frame time `t`
/// is protocol time `t − offset_s`. The frames are the take's under `map`
/// ([`MocapTake::frames`]); with a protocol, every frame inside the protocol's span also
/// gets the protocol's command and phase at that time. The metadata names the source
/// file and format, the segment map, the protocol and offset, the rate and the axis
/// conversion (`extra["conversion"]`); the caller sets the robot and participant.
pub fn from_take(
    take: &MocapTake,
    map: &SegmentMap,
    protocol: Option<&Protocol>,
    offset_s: f64,
) -> Recording {
    let frames: Vec<RecordedFrame> = take
        .frames(map)
        .into_iter()
        .map(RecordedFrame::new)
        .collect();
    let mut meta = RecordingMeta {
        source: Some(format!("{} ({})", take.source, take.format)),
        segment_map: Some(map.clone()),
        protocol: protocol.cloned(),
        protocol_offset_s: offset_s,
        rate_hz: (take.rate_hz.is_finite() && take.rate_hz > 0.0).then_some(take.rate_hz),
        ..RecordingMeta::starting_now()
    };
    meta.extra
        .insert("conversion".into(), take.conversion.clone());
    let mut rec = Recording {
        dofs: protocol.map(|p| p.dofs.clone()).unwrap_or_default(),
        meta,
        frames,
        ..Recording::default()
    };
    if let Some(p) = protocol {
        let mut u = vec![0.0; p.dofs.len()];
        for f in &rec.frames {
            let t = f.frame.time - offset_s;
            if !(t >= 0.0 && t < p.duration()) {
                continue;
            }
            let (_, rep) = p.sample(t, &mut u);
            let iv = p.interval_at(t);
            rec.commands.push(Command {
                time: f.frame.time,
                values: u.clone(),
            });
            rec.phases.push(PhaseMark {
                time: f.frame.time,
                label: iv.phase.clone(),
                rep,
            });
        }
    }
    rec
}

/// The map of the bodies named exactly as bomi names its segments (`torso`,
/// `left_hand`, …, as a recording exported to BIDS-Motion has them) to those segments.
pub fn segment_named_map<S: AsRef<str>>(names: &[S]) -> SegmentMap {
    let mut map = SegmentMap::new();
    for n in names {
        if let Some(seg) = ALL_SEGMENTS.iter().find(|s| s.name() == n.as_ref()) {
            map.insert(n.as_ref(), *seg);
        }
    }
    map
}

/// The segment map to use for a take when the user gives none, and how it was chosen:
/// bodies named after bomi's own segments map to them; otherwise the suggestion of
/// [`crate::segments::suggest`] (the naming convention that covers the most segments).
pub fn suggested_map(take: &MocapTake) -> (SegmentMap, String) {
    let names = take.body_names();
    let own = segment_named_map(&names);
    let s = crate::segments::suggest(&names);
    if !own.is_empty() && own.len() >= s.map.len() {
        let n = own.len();
        return (
            own,
            format!("bomi's segment names, {n} of {} bodies", names.len()),
        );
    }
    match s.convention {
        Some(conv) => (
            s.map,
            format!("{conv} names, {} of {} bodies", s.matched, names.len()),
        ),
        None => (
            SegmentMap::new(),
            "no body name matches a known convention".to_string(),
        ),
    }
}
