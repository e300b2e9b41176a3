//! The session loop behind `bomi run`: source → pipeline → sink (and recorder), with
//! calibration at start, arming policy, a live status, and a clean end.
//!
//! 1. **Calibration**: for the first `calibration_s` seconds (default 1 s) the frames are
//!    collected — the participant must be at rest — while safe values are sent; then the
//!    neutral pose is their mean ([`Pipeline::calibrate`]), set on the first frame after
//!    the window, which is then processed. A window in which a needed segment is never
//!    seen is reported and restarted.
//! 2. **Arming**: a sink that is *not* a real robot (stdout, udp, sim) is armed whenever
//!    the shaper allows it, also again after a failsafe has recovered. A **real-robot**
//!    sink is armed only if `arm` is set (the operator's explicit confirmation, `--arm`),
//!    and only **once**: after a failsafe the shaper recovers to *Disarmed* and stays there
//!    until a new session (see [`crate::shaper`] for why).
//! 3. Every frame is processed and its command sent. When no frame arrives the shaper is
//!    ticked (hold, or failsafe) and that command sent, at least every `1 / min_rate_hz`
//!    and also just after the stale deadline, so that the failsafe engages on time
//!    (within a millisecond of the stale timeout, plus scheduling) even when the command
//!    rate is low.
//! 4. Every frame, command, state change, phase and event goes to the recorder, if any
//!    (it never blocks; see [`crate::recorder`]). The latency from a frame's receipt to
//!    its command having been sent is measured for every frame.
//! 5. **End** (duration reached, a stop requested by Ctrl-C ([`crate::signal`]), the
//!    source exhausted, or the sink's task done): disarm, and send the safe values three
//!    times (UDP may drop one).
//!
//! The loop allocates only at events (calibration, state changes, phases), never per
//! frame.

use std::time::{Duration, Instant};

use bomi_core::body::BodyFrame;
use bomi_sim::task::TaskMetrics;

use crate::error::{LiveError, Result};
use crate::latency::{LatencyHistogram, LatencyWindow};
use crate::pipeline::{Pipeline, PipelineStats};
use crate::recorder::Recorder;
use crate::shaper::{ArmRefused, ShaperState, ShaperStats};
use crate::sink::{Sink, SinkStats};
use crate::source::{Source, SourceStats};

/// How long after the stale deadline the loop wakes to tick the shaper.
const DEADLINE_SLACK: Duration = Duration::from_micros(500);

/// Parameters of a session.
#[derive(Debug, Clone, PartialEq)]
pub struct RunConfig {
    /// Length of the calibration window at start, s.
    pub calibration_s: f64,
    /// Stop after this many seconds (`None`: until a stop is requested).
    pub duration_s: Option<f64>,
    /// Least command rate, Hz: the shaper is ticked when no frame came for `1/rate`.
    pub min_rate_hz: f64,
    /// Arm a real-robot sink (the operator's confirmation).
    pub arm: bool,
    /// Emit a [`RunEvent::Status`] this often, s (`None`: never).
    pub status_interval_s: Option<f64>,
}

impl Default for RunConfig {
    fn default() -> Self {
        RunConfig {
            calibration_s: 1.0,
            duration_s: None,
            min_rate_hz: 50.0,
            arm: false,
            status_interval_s: None,
        }
    }
}

/// Why a session ended.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum StopReason {
    /// The configured duration was reached.
    #[default]
    Duration,
    /// A stop was requested (Ctrl-C, SIGTERM, [`crate::signal::request_stop`]).
    Signal,
    /// The source has nothing more (a replay reached its end).
    SourceEnded,
    /// The sink's task is done (the simulated task finished or ran out of time).
    TaskDone,
}

impl StopReason {
    /// `duration`, `signal`, `source-ended` or `task-done`.
    pub fn name(self) -> &'static str {
        match self {
            StopReason::Duration => "duration",
            StopReason::Signal => "signal",
            StopReason::SourceEnded => "source-ended",
            StopReason::TaskDone => "task-done",
        }
    }
}

/// The live status of a session (what the status line shows).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Status {
    /// Session time, s.
    pub t: f64,
    /// Frames per second over the last status interval.
    pub input_hz: f64,
    /// Mean receipt-to-sent latency over the interval.
    pub latency_mean: Duration,
    /// Largest receipt-to-sent latency over the interval.
    pub latency_max: Duration,
    /// The shaper's state.
    pub state: ShaperState,
    /// Commands sent so far.
    pub commands: u64,
    /// Items the recorder dropped so far.
    pub recorder_dropped: u64,
    /// Packets the source dropped as malformed so far.
    pub bad_packets: u64,
}

/// Something the operator should see.
#[derive(Debug, Clone, PartialEq)]
pub enum RunEvent {
    /// The neutral pose was set from `frames` frames.
    Calibrated {
        /// Session time, s.
        t: f64,
        /// Frames averaged.
        frames: usize,
    },
    /// Calibration failed (the message says why); a new window starts.
    CalibrationFailed {
        /// Session time, s.
        t: f64,
        /// Why.
        message: String,
    },
    /// The shaper's state changed.
    State {
        /// Session time, s.
        t: f64,
        /// The new state.
        state: ShaperState,
    },
    /// A real-robot session fell out of *Armed*; it stays disarmed.
    ArmLost {
        /// Session time, s.
        t: f64,
    },
    /// The periodic status ([`RunConfig::status_interval_s`]).
    Status(Status),
}

/// Receipt-to-sent latency percentiles of a session.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct LatencySummary {
    /// Frames measured.
    pub frames: u64,
    /// Median.
    pub p50: Duration,
    /// 99th percentile.
    pub p99: Duration,
    /// Largest.
    pub max: Duration,
}

impl LatencySummary {
    /// From a histogram.
    pub fn of(h: &LatencyHistogram) -> LatencySummary {
        LatencySummary {
            frames: h.count(),
            p50: h.quantile(0.5).unwrap_or_default(),
            p99: h.quantile(0.99).unwrap_or_default(),
            max: h.max(),
        }
    }
}

/// What happened in a session.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RunSummary {
    /// Wall time of the session, s.
    pub duration_s: f64,
    /// Time spent armed, s.
    pub armed_s: f64,
    /// Why it ended.
    pub stop: StopReason,
    /// The source's counters.
    pub source: SourceStats,
    /// The pipeline's counters.
    pub pipeline: PipelineStats,
    /// The shaper's counters.
    pub shaper: ShaperStats,
    /// The sink's counters.
    pub sink: SinkStats,
    /// Items the recorder dropped (queue full).
    pub recorder_dropped: u64,
    /// Whether the session was calibrated.
    pub calibrated: bool,
    /// Receipt-to-sent latency of the frames.
    pub latency: LatencySummary,
    /// Every state the shaper entered, with the session time it did.
    pub states: Vec<(f64, ShaperState)>,
    /// The sink's task metrics (the simulator), at the end.
    pub task: Option<TaskMetrics>,
}

/// The time to wait for the next frame at session time `t`: the command interval, cut
/// short to wake just after the stale deadline or at the end of the session.
fn next_wait(pipeline: &Pipeline, config: &RunConfig, tick: Duration, t: f64) -> Duration {
    let mut wait = tick;
    if let Some(deadline) = pipeline.shaper().stale_deadline() {
        let until = deadline - t;
        if until > 0.0 {
            wait = wait.min(Duration::from_secs_f64(until) + DEADLINE_SLACK);
        }
    }
    if let Some(d) = config.duration_s {
        let left = d - t;
        if left > 0.0 {
            wait = wait.min(Duration::from_secs_f64(left));
        }
    }
    wait
}

/// The state change bookkeeping and the recorder's view of the session.
struct Journal<'a> {
    recorder: Option<&'a Recorder>,
    states: Vec<(f64, ShaperState)>,
    phase: Option<(String, u32)>,
}

impl Journal<'_> {
    fn event(&self, t: f64, kind: &'static str, text: impl Into<String>) {
        if let Some(r) = self.recorder {
            r.event(t, kind, text);
        }
    }

    fn state(&mut self, t: f64, state: ShaperState) {
        self.states.push((t, state));
        if let Some(r) = self.recorder {
            r.state(t, state);
        }
    }

    fn phase(&mut self, t: f64, phase: Option<(&str, u32)>) {
        let (Some(r), Some((label, rep))) = (self.recorder, phase) else {
            return;
        };
        if self
            .phase
            .as_ref()
            .is_some_and(|(l, k)| l == label && *k == rep)
        {
            return;
        }
        r.phase(t, label, rep);
        self.phase = Some((label.to_string(), rep));
    }
}

/// Runs one session until its duration, a stop request ([`crate::signal`]), the end of
/// the source or the sink's task. `on_event` is called after the command of the step has
/// been sent (it may print).
pub fn run(
    source: &mut dyn Source,
    sink: &mut dyn Sink,
    pipeline: &mut Pipeline,
    config: &RunConfig,
    recorder: Option<&Recorder>,
    mut on_event: impl FnMut(RunEvent),
) -> Result<RunSummary> {
    if !(config.min_rate_hz.is_finite() && config.min_rate_hz > 0.0) {
        return Err(LiveError::Config(format!(
            "command rate must be > 0 Hz, got {}",
            config.min_rate_hz
        )));
    }
    if !(config.calibration_s.is_finite() && config.calibration_s > 0.0) {
        return Err(LiveError::Config(format!(
            "calibration must last > 0 s, got {}",
            config.calibration_s
        )));
    }
    if let Some(s) = config.status_interval_s {
        if !(s.is_finite() && s > 0.0) {
            return Err(LiveError::Config(format!(
                "status interval must be > 0 s, got {s}"
            )));
        }
    }
    let real = sink.is_real_robot();
    let mut want_arm = !real || config.arm;
    let tick = Duration::from_secs_f64(1.0 / config.min_rate_hz);
    let d = pipeline.shaper().dim();
    let mut out = vec![0.0; d];
    let mut calib: Vec<BodyFrame> = Vec::new();
    let mut calib_start = 0.0;
    let mut last_state: Option<ShaperState> = None;
    let mut armed_s = 0.0;
    let mut last_t = 0.0;
    let mut histogram = LatencyHistogram::new();
    let mut window = LatencyWindow::default();
    let mut window_start = 0.0;
    let mut journal = Journal {
        recorder,
        states: Vec::with_capacity(64),
        phase: None,
    };
    let start = Instant::now();
    let stop = loop {
        let t0 = start.elapsed().as_secs_f64();
        if crate::signal::stop_requested() {
            break StopReason::Signal;
        }
        if config.duration_s.is_some_and(|dur| t0 >= dur) {
            break StopReason::Duration;
        }
        if source.finished() {
            break StopReason::SourceEnded;
        }
        if sink.finished() {
            break StopReason::TaskDone;
        }
        let frame = source.next_frame(next_wait(pipeline, config, tick, t0))?;
        let t = start.elapsed().as_secs_f64();
        let mut calibrated_now = false;
        let state = if pipeline.neutral().is_none() {
            if let Some(f) = &frame {
                calib.push(f.frame.clone());
            }
            // The window closes on a frame, which is then the first one processed, so
            // that the shaper's recovery hold starts from it.
            if t - calib_start >= config.calibration_s && !calib.is_empty() && frame.is_some() {
                match pipeline.calibrate(&calib) {
                    Ok(()) => {
                        calibrated_now = true;
                        journal.event(
                            t,
                            "calibrate",
                            format!("neutral pose from {} frames", calib.len()),
                        );
                        on_event(RunEvent::Calibrated {
                            t,
                            frames: calib.len(),
                        });
                    }
                    Err(e) => {
                        journal.event(t, "calibration-failed", e.to_string());
                        on_event(RunEvent::CalibrationFailed {
                            t,
                            message: e.to_string(),
                        });
                    }
                }
                calib = Vec::new();
                calib_start = t;
            }
            match (&frame, calibrated_now) {
                (Some(f), true) => pipeline.process(&f.frame, t, &mut out),
                _ => pipeline.tick(t, &mut out),
            }
        } else {
            match &frame {
                Some(f) => pipeline.process(&f.frame, t, &mut out),
                None => pipeline.tick(t, &mut out),
            }
        };
        if last_state == Some(ShaperState::Armed) {
            armed_s += t - last_t;
        }
        last_t = t;
        sink.send(t, &out, state)?;
        if let Some(f) = &frame {
            let latency = f.receive_time.elapsed();
            histogram.record(latency);
            window.record(latency);
            if let Some(r) = recorder {
                let t_recv = f
                    .receive_time
                    .saturating_duration_since(start)
                    .as_secs_f64();
                r.frame(t_recv, t, &f.frame, f.source_time);
            }
            journal.phase(t, source.phase());
        }
        if let Some(r) = recorder {
            r.command(t, &out);
        }
        if last_state != Some(state) {
            if real && last_state == Some(ShaperState::Armed) && !want_arm {
                journal.event(t, "arm-lost", "disarmed after a failsafe: stays disarmed");
                on_event(RunEvent::ArmLost { t });
            }
            journal.state(t, state);
            on_event(RunEvent::State { t, state });
            last_state = Some(state);
        }
        if want_arm && state == ShaperState::Disarmed {
            match pipeline.shaper_mut().arm() {
                Ok(()) => {
                    journal.event(t, "arm", if real { "armed (--arm)" } else { "armed" });
                    if real {
                        want_arm = false;
                    }
                }
                Err(ArmRefused::NotCalibrated) | Err(ArmRefused::Failsafe(_)) => {}
            }
        }
        if let Some(every) = config.status_interval_s {
            let span = t - window_start;
            if span >= every {
                let w = window.take();
                on_event(RunEvent::Status(Status {
                    t,
                    input_hz: w.count as f64 / span,
                    latency_mean: w.mean(),
                    latency_max: w.max(),
                    state,
                    commands: sink.stats().sent,
                    recorder_dropped: recorder.map_or(0, |r| r.dropped()),
                    bad_packets: source.stats().bad_packets,
                }));
                window_start = t;
            }
        }
    };
    // Clean end: disarm and send the safe values.
    pipeline.shaper_mut().disarm();
    let t = start.elapsed().as_secs_f64();
    if last_state == Some(ShaperState::Armed) {
        armed_s += t - last_t;
    }
    let state = pipeline.tick(t, &mut out);
    for _ in 0..3 {
        sink.send(t, &out, state)?;
        if let Some(r) = recorder {
            r.command(t, &out);
        }
    }
    if last_state != Some(state) {
        journal.state(t, state);
        on_event(RunEvent::State { t, state });
    }
    journal.event(t, "stop", stop.name());
    Ok(RunSummary {
        duration_s: t,
        armed_s,
        stop,
        source: source.stats(),
        pipeline: pipeline.stats(),
        shaper: pipeline.shaper().stats(),
        sink: sink.stats(),
        recorder_dropped: recorder.map_or(0, |r| r.dropped()),
        calibrated: pipeline.neutral().is_some(),
        latency: LatencySummary::of(&histogram),
        states: journal.states,
        task: sink.task_metrics(),
    })
}
