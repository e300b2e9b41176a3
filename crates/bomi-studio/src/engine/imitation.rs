//! The imitation: the protocol drives the simulated robot while the source's body
//! frames are recorded, with the protocol's commands and phases, to the session's MCAP
//! file.
//!
//! The protocol clock starts when the source is opened, so that the recording's time is
//! protocol time (offset 0). At `speed` N the clock runs N times faster than the wall
//! clock (only a synthetic source can follow). The body variables shown on the console
//! are the torso-hands features against the neutral pose of the protocol's first rest.

use std::path::PathBuf;
use std::time::Duration;

use bomi_core::body::{BodyFrame, NeutralPose, Representation};
use bomi_core::protocol::{Phase, Protocol, ProtocolParams};
use bomi_io::recording::{
    Command, PhaseMark, RecordedFrame, RecordingMeta, RecordingWriter, WriterOptions,
};
use bomi_live::source::{Source, SourceFrame};
use bomi_sim::robot::{Robot, SimRobot};

use super::session::Session;
use super::view::{ImitationView, Live};
use super::{sources, MAX_FRAMES_PER_TICK, SIM_DT};

/// The representation of the body variables (and of the fit).
pub const REPRESENTATION: Representation = Representation::TorsoHands;

/// A running imitation.
pub struct Imitation {
    source: Box<dyn Source>,
    protocol: Protocol,
    robot: SimRobot,
    writer: Option<RecordingWriter>,
    path: PathBuf,
    speed: f64,
    t: f64,
    frames: u64,
    rest_end: f64,
    rest_frames: Vec<BodyFrame>,
    neutral: Option<NeutralPose>,
    body: Vec<f64>,
    u: Vec<f64>,
    u_frame: Vec<f64>,
    phase: Option<(Phase, u32)>,
}

impl Imitation {
    /// Opens the source and the recording and starts the protocol.
    pub fn start(session: &Session, path: PathBuf, speed: f64) -> Result<Imitation, String> {
        let spec = sources::for_imitation(&session.source, &session.profile.name, speed)?;
        let protocol = Protocol::new(&session.profile, ProtocolParams::default())
            .map_err(|e| e.to_string())?;
        let robot = bomi_sim::trial::placed_robot(&session.profile, &session.task)
            .map_err(|e| e.to_string())?;
        let meta = RecordingMeta {
            participant: Some(session.participant.clone()),
            session: Some(session.session.clone()),
            robot: Some(session.profile.clone()),
            source: Some(spec.clone()),
            protocol: Some(protocol.clone()),
            protocol_offset_s: 0.0,
            ..RecordingMeta::starting_now()
        };
        // Chunks go to the operating system once a second; no fsync on the tick
        // thread, so a slow disk cannot stall the session.
        let options = WriterOptions {
            sync: false,
            ..WriterOptions::default()
        };
        let writer = RecordingWriter::create(&path, &meta, &options).map_err(|e| e.to_string())?;
        let source = bomi_live::source::open(&spec).map_err(|e| e.to_string())?;
        let d = session.profile.dim();
        let rest_end = protocol.intervals.first().map_or(0.0, |iv| iv.end);
        Ok(Imitation {
            source,
            protocol,
            robot,
            writer: Some(writer),
            path,
            speed,
            t: 0.0,
            frames: 0,
            rest_end,
            rest_frames: Vec::new(),
            neutral: None,
            body: Vec::new(),
            u: vec![0.0; d],
            u_frame: vec![0.0; d],
            phase: None,
        })
    }

    /// Advances by `wall_dt` seconds of wall time: records the frames that came, moves
    /// the robot. Returns whether the protocol is over.
    pub fn step(&mut self, wall_dt: f64) -> Result<bool, String> {
        let target = (self.t + self.speed * wall_dt).min(self.protocol.duration());
        for _ in 0..MAX_FRAMES_PER_TICK {
            let Some(f) = self
                .source
                .next_frame(Duration::ZERO)
                .map_err(|e| e.to_string())?
            else {
                break;
            };
            let time = f.frame.time;
            self.record(f)?;
            if time >= target {
                break;
            }
        }
        while self.t < target - 1e-12 {
            let dt = SIM_DT.min(target - self.t);
            self.protocol.sample(self.t, &mut self.u);
            self.robot.step(&self.u, dt).map_err(|e| e.to_string())?;
            self.t += dt;
        }
        Ok(self.t >= self.protocol.duration())
    }

    /// Writes one frame with the protocol's command and phase at its time.
    fn record(&mut self, f: SourceFrame) -> Result<(), String> {
        let time = f.frame.time;
        let writer = self.writer.as_mut().ok_or("the recording is closed")?;
        let phase = self.protocol.sample(time, &mut self.u_frame);
        if self.phase != Some(phase) {
            writer
                .write_phase(&PhaseMark {
                    time,
                    label: phase.0.label(&self.protocol.dofs),
                    rep: phase.1,
                })
                .map_err(|e| e.to_string())?;
            self.phase = Some(phase);
        }
        writer
            .write_command(&Command {
                time,
                values: self.u_frame.clone(),
            })
            .map_err(|e| e.to_string())?;
        let recorded = RecordedFrame {
            source_time: f.source_time.unwrap_or(time),
            receive_time: time,
            frame: f.frame,
        };
        writer.write_frame(&recorded).map_err(|e| e.to_string())?;
        self.frames += 1;
        let frame = recorded.frame;
        match &self.neutral {
            None if time < self.rest_end => self.rest_frames.push(frame),
            None => {
                // A first rest with no usable frame: the traces stay empty, the
                // recording goes on (the fit says what is missing).
                self.neutral = NeutralPose::from_frames(&self.rest_frames).ok();
                self.rest_frames = Vec::new();
            }
            Some(neutral) => {
                self.body.resize(REPRESENTATION.dim(), f64::NAN);
                if REPRESENTATION
                    .features(&frame, neutral, &mut self.body)
                    .is_err()
                {
                    self.body.fill(f64::NAN);
                }
            }
        }
        Ok(())
    }

    /// Closes the recording; returns its path.
    pub fn finish(mut self) -> Result<PathBuf, String> {
        if let Some(w) = self.writer.take() {
            w.finish().map_err(|e| e.to_string())?;
        }
        Ok(self.path.clone())
    }

    /// Fills the live view.
    pub fn view(&self, live: &mut Live) {
        live.activity = "imitation";
        live.set_robot(&self.robot);
        live.u.clone_from(&self.u);
        live.body.clone_from(&self.body);
        let mut scratch = vec![0.0; self.u.len()];
        let (phase, rep) = self.protocol.sample(self.t, &mut scratch);
        let (dof, sign) = match phase {
            Phase::Rest => (None, 0.0),
            Phase::Maneuver { dof, sign } => (Some(dof), sign.value()),
        };
        live.imitation = Some(ImitationView {
            t: self.t,
            duration: self.protocol.duration(),
            phase: phase.label(&self.protocol.dofs),
            rep,
            dof,
            sign,
            frames: self.frames,
            speed: self.speed,
        });
    }
}
