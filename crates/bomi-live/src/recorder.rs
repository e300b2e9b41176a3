//! The session recorder: every body frame, command, shaper state, protocol phase and
//! event of a session to an MCAP recording ([`bomi_io::recording`], DESIGN.md §10),
//! written by its own thread behind a bounded queue.
//!
//! The frame path calls [`Recorder::frame`] and [`Recorder::command`], which never block
//! and never allocate: an item is a fixed-size value moved into a preallocated queue,
//! and when the queue is full the item is dropped and counted ([`Recorder::dropped`]).
//! The writer thread formats the messages. The recording's crash safety is the writer's
//! ([`bomi_io::recording::RecordingWriter`]: chunks closed at least once per second):
//! when the source goes quiet the thread closes the open chunk itself within a quarter
//! of a second of the last second, so a killed process loses at most about the last
//! second.
//!
//! What goes where:
//!
//! * frames on `/bomi/body` (and `/tf`): `receive_time` is the session time at which
//!   the frame arrived, `time` the session time at which it was processed (the time of
//!   its command, the shaper's clock), `source_time` the source's own timestamp (the
//!   frame's time on the source clock when it sends none);
//! * commands on `/bomi/command` (every command sent, frames and ticks alike);
//! * the shaper's state at every change as an event of kind `state` whose text is
//!   the state (`armed`, `disarmed`, `failsafe (stale)`, …);
//! * protocol phases (from a source that follows a protocol) on `/bomi/phase`;
//! * other events (`calibrate`, `arm`, `arm-lost`, `stop`, …) on `/bomi/event`.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{sync_channel, Receiver, RecvTimeoutError, SyncSender, TrySendError};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use bomi_core::body::BodyFrame;
use bomi_io::recording::{
    Command, Event, PhaseMark, RecordedFrame, RecordingError, RecordingMeta, RecordingWriter,
    WriteSummary, WriterOptions,
};

use crate::error::{LiveError, Result};
use crate::shaper::ShaperState;

/// Most DoFs a recorded command holds.
pub const MAX_DOFS: usize = 16;

/// The default queue length, items (about 17 s of 240 Hz frames and commands).
pub const DEFAULT_CAPACITY: usize = 8192;

/// How often the writer thread looks for an idle open chunk.
const IDLE_POLL: Duration = Duration::from_millis(250);

/// One recorded item. Frames and commands are fixed-size (no heap); phases and events
/// carry text, built only when they happen.
// Frames are most of the items and boxing them would allocate on the frame path; the
// queue's slots are allocated once, at their largest size.
#[allow(clippy::large_enum_variant)]
#[derive(Debug)]
enum Item {
    Frame {
        received: f64,
        source_time: f64,
        frame: BodyFrame,
    },
    Command {
        t: f64,
        d: usize,
        u: [f64; MAX_DOFS],
    },
    State {
        t: f64,
        state: ShaperState,
    },
    Phase {
        t: f64,
        label: String,
        rep: u32,
    },
    Event {
        t: f64,
        kind: &'static str,
        text: String,
    },
}

/// The recorder handle (owned by the session).
pub struct Recorder {
    tx: Option<SyncSender<Item>>,
    dropped: Arc<AtomicU64>,
    dofs: usize,
    path: PathBuf,
    thread: Option<JoinHandle<std::result::Result<WriteSummary, RecordingError>>>,
}

impl std::fmt::Debug for Recorder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Recorder")
            .field("path", &self.path)
            .field("dropped", &self.dropped())
            .finish_non_exhaustive()
    }
}

impl Recorder {
    /// Creates the recording `path` (refusing to replace a file) with `meta`, and starts
    /// the writer behind a queue of `capacity` items. The metadata's robot names the
    /// command DoFs (at most [`MAX_DOFS`]).
    pub fn create(path: &Path, meta: &RecordingMeta, capacity: usize) -> Result<Recorder> {
        let dofs = meta.dof_names().len();
        if dofs > MAX_DOFS {
            return Err(LiveError::Config(format!(
                "the recorder holds at most {MAX_DOFS} DoFs, the robot has {dofs}"
            )));
        }
        let writer = RecordingWriter::create(path, meta, &WriterOptions::default())
            .map_err(|e| LiveError::Config(e.to_string()))?;
        let capacity = capacity.max(1);
        // A bounded channel allocates its slots here, once: sending moves an item into
        // a slot and allocates nothing.
        let (tx, rx) = sync_channel(capacity);
        let thread = std::thread::Builder::new()
            .name("bomi-recorder".into())
            .spawn(move || write_loop(rx, writer))
            .map_err(|e| LiveError::io("starting the recorder thread", e))?;
        Ok(Recorder {
            tx: Some(tx),
            dropped: Arc::new(AtomicU64::new(0)),
            dofs,
            path: path.to_path_buf(),
            thread: Some(thread),
        })
    }

    /// The file being written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    fn push(&self, item: Item) {
        let Some(tx) = &self.tx else { return };
        if let Err(TrySendError::Full(_) | TrySendError::Disconnected(_)) = tx.try_send(item) {
            self.dropped.fetch_add(1, Ordering::Relaxed);
        }
    }

    /// Records a body frame that arrived at session time `received` and was processed
    /// at `t` (the time of its command), with the source's own timestamp `source_time`
    /// (never blocks or allocates; dropped and counted when the queue is full).
    pub fn frame(&self, received: f64, t: f64, frame: &BodyFrame, source_time: Option<f64>) {
        let mut f = frame.clone();
        f.time = t;
        self.push(Item::Frame {
            received,
            source_time: source_time.unwrap_or(frame.time),
            frame: f,
        });
    }

    /// Records the command `u` sent at session time `t` (never blocks or allocates).
    /// A command of the wrong length is counted as dropped.
    pub fn command(&self, t: f64, u: &[f64]) {
        if u.len() != self.dofs {
            self.dropped.fetch_add(1, Ordering::Relaxed);
            return;
        }
        let mut a = [0.0; MAX_DOFS];
        a[..u.len()].copy_from_slice(u);
        self.push(Item::Command {
            t,
            d: u.len(),
            u: a,
        });
    }

    /// Records a change of the shaper's state.
    pub fn state(&self, t: f64, state: ShaperState) {
        self.push(Item::State { t, state });
    }

    /// Records that the protocol phase `label` of repetition `rep` starts at `t`.
    pub fn phase(&self, t: f64, label: &str, rep: u32) {
        self.push(Item::Phase {
            t,
            label: label.to_string(),
            rep,
        });
    }

    /// Records an event of `kind` (`calibrate`, `arm`, `stop`, …) with free text.
    pub fn event(&self, t: f64, kind: &'static str, text: impl Into<String>) {
        self.push(Item::Event {
            t,
            kind,
            text: text.into(),
        });
    }

    /// Items dropped so far (queue full).
    pub fn dropped(&self) -> u64 {
        self.dropped.load(Ordering::Relaxed)
    }

    /// Closes the queue, waits for the writer to write everything queued and the
    /// recording's summary, and returns what was written.
    pub fn finish(mut self) -> Result<WriteSummary> {
        self.tx = None;
        match self.thread.take().map(|t| t.join()) {
            Some(Ok(r)) => r.map_err(|e| LiveError::Config(e.to_string())),
            Some(Err(_)) => Err(LiveError::Config("the recorder thread panicked".into())),
            None => Ok(WriteSummary::default()),
        }
    }
}

impl Drop for Recorder {
    fn drop(&mut self) {
        self.tx = None;
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// The writer thread: drains the queue into the recording, closes idle chunks, and
/// writes the summary when the queue closes.
fn write_loop(
    rx: Receiver<Item>,
    mut w: RecordingWriter,
) -> std::result::Result<WriteSummary, RecordingError> {
    let mut command = Command {
        time: 0.0,
        values: Vec::with_capacity(MAX_DOFS),
    };
    let mut last_write: Option<Instant> = None;
    loop {
        let item = match rx.recv_timeout(IDLE_POLL) {
            Ok(item) => item,
            Err(RecvTimeoutError::Timeout) => {
                // Quiet: put the open chunk on disk once it is nearly a second old.
                if last_write.is_some_and(|t| t.elapsed() >= Duration::from_millis(500)) {
                    w.flush()?;
                    last_write = None;
                }
                continue;
            }
            Err(RecvTimeoutError::Disconnected) => break,
        };
        match item {
            Item::Frame {
                received,
                source_time,
                frame,
            } => {
                w.write_frame(&RecordedFrame {
                    frame,
                    source_time,
                    receive_time: received,
                })?;
            }
            Item::Command { t, d, u } => {
                command.time = t;
                command.values.clear();
                command.values.extend_from_slice(&u[..d]);
                w.write_command(&command)?;
            }
            Item::State { t, state } => w.write_event(&Event {
                time: t,
                kind: "state".into(),
                text: state.to_string(),
            })?,
            Item::Phase { t, label, rep } => w.write_phase(&PhaseMark {
                time: t,
                label,
                rep,
            })?,
            Item::Event { t, kind, text } => w.write_event(&Event {
                time: t,
                kind: kind.into(),
                text,
            })?,
        }
        last_write.get_or_insert_with(Instant::now);
    }
    w.finish()
}

#[cfg(test)]
mod tests {
    use super::*;
    use bomi_core::robot::RobotProfile;
    use bomi_io::recording::read_recording;

    fn meta() -> RecordingMeta {
        RecordingMeta {
            robot: Some(RobotProfile::builtin("fixed-wing-2").unwrap()),
            ..RecordingMeta::starting_now()
        }
    }

    #[test]
    fn records_everything_and_counts_drops() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("r.mcap");
        let r = Recorder::create(&path, &meta(), 4).unwrap();
        r.state(0.0, ShaperState::Disarmed);
        let frame = BodyFrame::empty(0.0);
        let n = 5_000;
        for k in 0..n {
            let t = k as f64 * 0.01;
            r.frame(t - 0.001, t, &frame, Some(100.0 + t));
            r.command(t, &[0.5, -0.5]);
        }
        r.command(1.0, &[1.0]); // wrong length: dropped
        r.phase(0.5, "roll+", 1);
        r.event(0.6, "note", "hello");
        let dropped = r.dropped();
        let s = r.finish().unwrap();
        let written = s.frames + s.commands + s.events + s.phases;
        assert_eq!(written + dropped, 2 * n + 4);
        assert!(dropped >= 1);
        let rec = read_recording(&path).unwrap();
        assert_eq!(rec.frames.len() as u64, s.frames);
        assert_eq!(rec.commands.len() as u64, s.commands);
        if let Some(f) = rec.frames.first() {
            assert!((f.source_time - f.frame.time - 100.0).abs() < 1e-9);
            assert!((f.frame.time - f.receive_time - 0.001).abs() < 1e-9);
        }
        assert!(rec.commands.iter().all(|c| c.values == [0.5, -0.5]));
    }

    #[test]
    fn a_roomy_queue_drops_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("r.mcap");
        let r = Recorder::create(&path, &meta(), 4096).unwrap();
        r.state(0.0, ShaperState::Armed);
        for k in 0..1000 {
            let t = k as f64 * 0.004;
            r.frame(t, t, &BodyFrame::empty(0.0), None);
        }
        assert_eq!(r.dropped(), 0);
        let s = r.finish().unwrap();
        assert_eq!((s.frames, s.events), (1000, 1));
        let rec = read_recording(&path).unwrap();
        assert_eq!(rec.events[0].text, "armed");
        assert_eq!(rec.events[0].kind, "state");
    }

    #[test]
    fn refuses_to_replace_a_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("r.mcap");
        std::fs::write(&path, b"x").unwrap();
        let e = Recorder::create(&path, &meta(), 4).unwrap_err().to_string();
        assert!(e.contains("r.mcap"), "{e}");
    }
}
