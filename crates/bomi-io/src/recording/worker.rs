//! The writer thread behind a [`super::RecordingWriter`]: it owns the MCAP writer and the
//! file and does all the per-message work — the JSON encoding, chunk compression, the
//! CRCs, the write to the operating system and the `fsync` — so that the recording
//! thread only copies each frame, command, phase or event into a bounded queue.
//!
//! Items go over in batches of [`BATCH`], so that the writer thread is woken once per
//! batch rather than once per message. The recording thread decides when a chunk closes
//! (it knows the message times) and sends what it holds with the close; it does not
//! wait for the close then, but at the next one, for this one to have been written
//! through to the operating system (not for the `fsync` after it). With chunks of half
//! the time a crash may lose, everything older than that time is then always written
//! through, whatever the writer thread's delay. An `fsync` or write error is returned
//! by the next call on the writer.
//! The queue is bounded ([`QUEUE`] batches, about a second of a live session): a writer
//! thread that falls behind slows the recording thread down rather than holding more in
//! memory. Batches travel back empty for reuse, so a steady session allocates nothing
//! per message beyond the copy of a command's values.

use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{channel, sync_channel, Receiver, Sender, SyncSender};
use std::sync::Arc;
use std::thread::JoinHandle;

use mcap::records::MessageHeader;

use super::{
    encode_body, encode_command, encode_event, encode_phase, encode_tf, stamp_ns, ChannelIds,
    Command, Event, PhaseMark, PoseText, RecordedFrame, RecordingError,
};

/// The MCAP writer the thread owns.
pub(super) type McapWriter = mcap::Writer<BufWriter<File>>;

/// Items sent to the writer thread at once.
const BATCH: usize = 16;

/// Batches the queue holds before the recording thread waits (about a second at 240
/// frames per second with a command each; a writer that keeps up holds none or one).
const QUEUE: usize = 32;

/// What the recording thread asks of the writer thread.
// Frames are most of the queue, and boxing them would allocate once per frame.
#[allow(clippy::large_enum_variant)]
enum Job {
    /// A body frame (and its transforms).
    Frame(RecordedFrame),
    /// A command.
    Command(Command),
    /// A phase mark.
    Phase(PhaseMark),
    /// An event.
    Event(Event),
    /// From now on, commands carry these DoF names.
    Dofs(Vec<String>),
    /// Close the open chunk, write it through, and `fsync` when the writer syncs; answer
    /// on `ack` once written through, or with `synced` once synced too.
    Flush {
        ack: SyncSender<Result<(), RecordingError>>,
        synced: bool,
    },
}

/// How the writer thread encodes: the channels, the sequence numbers, the clock.
pub(super) struct Encoding {
    /// The channel ids.
    pub ids: ChannelIds,
    /// The DoF names commands carry.
    pub dofs: Vec<String>,
    /// `start_unix_ns` of the metadata.
    pub start_ns: u64,
    /// Whether to write the Foxglove transforms.
    pub frame_transforms: bool,
    /// Whether to `fsync` after each chunk.
    pub sync: bool,
    /// Close a chunk once its messages reach this many bytes.
    pub chunk_size: usize,
}

/// The recording thread's end of the writer thread.
pub(super) struct Worker {
    path: PathBuf,
    /// Items not sent yet.
    batch: Vec<Job>,
    /// Emptied batches, back from the writer thread.
    spare: Receiver<Vec<Job>>,
    tx: Option<SyncSender<Vec<Job>>>,
    /// The answer to the last chunk close, not waited for yet.
    pending: Option<Receiver<Result<(), RecordingError>>>,
    handle: Option<JoinHandle<Result<(McapWriter, File), RecordingError>>>,
    /// Chunks closed (with `finish`'s, once the thread has stopped).
    chunks: Arc<AtomicU64>,
}

impl Worker {
    /// Starts the thread with the writer (metadata and channels already written) and a
    /// handle on the file for `fsync`.
    pub(super) fn start(
        path: &Path,
        inner: McapWriter,
        file: File,
        encoding: Encoding,
    ) -> Result<Worker, RecordingError> {
        let (tx, rx) = sync_channel(QUEUE);
        let (spare_tx, spare) = channel();
        let chunks = Arc::new(AtomicU64::new(0));
        let thread = Thread {
            path: path.to_path_buf(),
            inner,
            file,
            e: encoding,
            seq: [0; 5],
            buf: Vec::with_capacity(4096),
            poses: PoseText::default(),
            chunk_bytes: 0,
            chunks: chunks.clone(),
        };
        let handle = std::thread::Builder::new()
            .name("bomi-mcap-writer".into())
            .spawn(move || thread.run(rx, spare_tx))
            .map_err(|e| RecordingError::io(path, "start the writer thread for", e))?;
        Ok(Worker {
            path: path.to_path_buf(),
            batch: Vec::with_capacity(BATCH),
            spare,
            tx: Some(tx),
            pending: None,
            handle: Some(handle),
            chunks,
        })
    }

    /// Queues a body frame.
    pub(super) fn frame(&mut self, f: &RecordedFrame) -> Result<(), RecordingError> {
        self.push(Job::Frame(f.clone()))
    }

    /// Queues a command.
    pub(super) fn command(&mut self, c: &Command) -> Result<(), RecordingError> {
        self.push(Job::Command(c.clone()))
    }

    /// Queues a phase mark.
    pub(super) fn phase(&mut self, p: &PhaseMark) -> Result<(), RecordingError> {
        self.push(Job::Phase(p.clone()))
    }

    /// Queues an event.
    pub(super) fn event(&mut self, e: &Event) -> Result<(), RecordingError> {
        self.push(Job::Event(e.clone()))
    }

    /// Sets the DoF names of the commands queued after this.
    pub(super) fn dofs(&mut self, dofs: Vec<String>) -> Result<(), RecordingError> {
        self.push(Job::Dofs(dofs))
    }

    /// Chunks closed so far; once the thread has stopped, with the one `finish` closes.
    pub(super) fn chunks(&self) -> u64 {
        self.chunks.load(Ordering::Relaxed)
    }

    /// Closes the open chunk; returns once the previous close is written through to
    /// the operating system, without waiting for this one.
    pub(super) fn close(&mut self) -> Result<(), RecordingError> {
        self.wait_pending()?;
        let (ack, done) = sync_channel(1);
        self.batch.push(Job::Flush { ack, synced: false });
        self.send()?;
        self.pending = Some(done);
        Ok(())
    }

    /// Closes the open chunk: returns once it is written through to the operating
    /// system and to the disk (when the writer syncs at all).
    pub(super) fn flush(&mut self) -> Result<(), RecordingError> {
        self.wait_pending()?;
        let (ack, done) = sync_channel(1);
        self.batch.push(Job::Flush { ack, synced: true });
        self.send()?;
        self.wait(&done)
    }

    /// Waits for the answer to the last [`Worker::close`], if not done yet.
    fn wait_pending(&mut self) -> Result<(), RecordingError> {
        match self.pending.take() {
            Some(done) => self.wait(&done),
            None => Ok(()),
        }
    }

    fn wait(&mut self, done: &Receiver<Result<(), RecordingError>>) -> Result<(), RecordingError> {
        match done.recv() {
            Ok(r) => r,
            Err(_) => Err(self.stop().err().unwrap_or_else(|| self.stopped())),
        }
    }

    /// Stops the thread once it has done everything queued, and returns the writer and
    /// the file (or the error that stopped it).
    pub(super) fn stop(&mut self) -> Result<(McapWriter, File), RecordingError> {
        if !self.batch.is_empty() && self.tx.is_some() {
            // A failed send has stopped the thread already; its error follows.
            let _ = self.send();
        }
        self.tx = None;
        match self.handle.take() {
            Some(h) => h
                .join()
                .unwrap_or_else(|panic| std::panic::resume_unwind(panic)),
            None => Err(self.stopped()),
        }
    }

    /// Adds an item to the batch, and sends the batch when it is full.
    fn push(&mut self, job: Job) -> Result<(), RecordingError> {
        if self.tx.is_none() {
            return Err(self.stopped());
        }
        self.batch.push(job);
        if self.batch.len() >= BATCH {
            self.send()?;
        }
        Ok(())
    }

    /// Sends the batch (waits only while the queue is full).
    fn send(&mut self) -> Result<(), RecordingError> {
        let Some(tx) = &self.tx else {
            return Err(self.stopped());
        };
        let next = self
            .spare
            .try_recv()
            .unwrap_or_else(|_| Vec::with_capacity(BATCH));
        if tx.send(std::mem::replace(&mut self.batch, next)).is_ok() {
            return Ok(());
        }
        // The thread ended early: its error says why.
        Err(self.stop().err().unwrap_or_else(|| self.stopped()))
    }

    fn stopped(&self) -> RecordingError {
        RecordingError::invalid(
            &self.path,
            "the recording's writer thread stopped after an earlier error",
        )
    }
}

impl Drop for Worker {
    /// Lets the thread finish what is queued (a writer dropped without `finish`, as in a
    /// panic unwinding, then still closes its file as well as it can).
    fn drop(&mut self) {
        let _ = self.stop();
    }
}

/// The writer thread's state.
struct Thread {
    path: PathBuf,
    inner: McapWriter,
    file: File,
    e: Encoding,
    seq: [u32; 5],
    buf: Vec<u8>,
    poses: PoseText,
    /// Message bytes in the open chunk.
    chunk_bytes: usize,
    chunks: Arc<AtomicU64>,
}

impl Thread {
    /// Jobs in order until the recording thread hangs up or a write fails.
    fn run(
        mut self,
        rx: Receiver<Vec<Job>>,
        spare: Sender<Vec<Job>>,
    ) -> Result<(McapWriter, File), RecordingError> {
        for mut batch in rx {
            for job in batch.drain(..) {
                self.job(job)?;
            }
            // The recording thread may be gone already; then the batch just drops.
            let _ = spare.send(batch);
        }
        // `finish` closes the open chunk.
        if self.chunk_bytes > 0 {
            self.chunks.fetch_add(1, Ordering::Relaxed);
        }
        Ok((self.inner, self.file))
    }

    /// Does one item.
    fn job(&mut self, job: Job) -> Result<(), RecordingError> {
        match job {
            Job::Frame(f) => {
                self.poses.render(&f.frame);
                encode_body(&mut self.buf, &f, &self.poses);
                self.put(0, self.e.ids.body, f.receive_time, f.frame.time)?;
                if self.e.frame_transforms {
                    encode_tf(&mut self.buf, &f.frame, self.e.start_ns, &self.poses);
                    self.put(1, self.e.ids.tf, f.receive_time, f.frame.time)?;
                }
            }
            Job::Command(c) => {
                encode_command(&mut self.buf, &self.e.dofs, &c);
                self.put(2, self.e.ids.command, c.time, c.time)?;
            }
            Job::Phase(p) => {
                encode_phase(&mut self.buf, &self.e.dofs, &p);
                self.put(3, self.e.ids.phase, p.time, p.time)?;
            }
            Job::Event(ev) => {
                encode_event(&mut self.buf, &ev);
                self.put(4, self.e.ids.event, ev.time, ev.time)?;
            }
            Job::Dofs(d) => self.e.dofs = d,
            Job::Flush { ack, synced } => {
                let r = self.write_through();
                let r = match r {
                    Ok(()) if !synced => {
                        let _ = ack.send(Ok(()));
                        return self.sync_data();
                    }
                    Ok(()) => self.sync_data(),
                    Err(e) => Err(e),
                };
                let failed = r.is_err();
                let _ = ack.send(r);
                if failed {
                    return Err(RecordingError::invalid(
                        &self.path,
                        "a write failed (the error went to the recording thread)",
                    ));
                }
            }
        }
        Ok(())
    }

    /// Writes the message in `self.buf` on channel `slot`; closes the chunk when it has
    /// grown to the chunk size.
    fn put(
        &mut self,
        slot: usize,
        channel_id: u16,
        log_s: f64,
        publish_s: f64,
    ) -> Result<(), RecordingError> {
        let header = MessageHeader {
            channel_id,
            sequence: self.seq[slot],
            log_time: stamp_ns(self.e.start_ns, log_s),
            publish_time: stamp_ns(self.e.start_ns, publish_s),
        };
        self.seq[slot] = self.seq[slot].wrapping_add(1);
        self.inner
            .write_to_known_channel(&header, &self.buf)
            .map_err(|e| RecordingError::mcap(&self.path, "write", e))?;
        // A message record: opcode, length, header (22 bytes), data.
        self.chunk_bytes += self.buf.len() + 31;
        if self.chunk_bytes >= self.e.chunk_size {
            self.write_through()?;
            self.sync_data()?;
        }
        Ok(())
    }

    /// Closes the open chunk and writes it through to the operating system.
    fn write_through(&mut self) -> Result<(), RecordingError> {
        if self.chunk_bytes > 0 {
            self.chunks.fetch_add(1, Ordering::Relaxed);
        }
        self.chunk_bytes = 0;
        self.inner
            .flush()
            .map_err(|e| RecordingError::mcap(&self.path, "write", e))
    }

    /// `fsync`s the file's data when the writer syncs.
    fn sync_data(&self) -> Result<(), RecordingError> {
        if self.e.sync {
            self.file
                .sync_data()
                .map_err(|e| RecordingError::io(&self.path, "write", e))?;
        }
        Ok(())
    }
}
