//! A teleoperation trial: the robot through its task, driven by the participant through
//! the chosen interface (the live pipeline: features, mapping, shaper) or by the gamepad
//! (the remote condition), with the commands also sent to the session's sink.
//!
//! Who moves the body: a motion-capture source (real time; the first second, at rest,
//! calibrates the neutral pose), or — with the synthetic participant — `bomi_sim`'s
//! virtual participant, who sees the task and steers through the same pipeline (and can
//! run faster than real time). The gamepad's axes come from the console page and pass
//! through a shaper of their own, so stale input fails safe there too.
//!
//! Arming: with a sink that is not a real robot (or only the simulator) the trial arms
//! whenever the shaper allows, as `bomi run` does, until the operator disarms; a real
//! robot is armed only by the operator (console).

use std::time::Duration;

use bomi_core::analysis::TrialRecord;
use bomi_core::body::BodyFrame;
use bomi_core::mapping::Mapping;
use bomi_core::rng::Rng;
use bomi_core::robot::RobotProfile;
use bomi_live::shaper::ArmRefused;
use bomi_live::sink::Sink;
use bomi_live::source::Source;
use bomi_live::{Pipeline, Shaper, ShaperConfig, ShaperState};
use bomi_sim::operator::{BomiOperator, Controller};
use bomi_sim::robot::{Robot, SimRobot};
use bomi_sim::task::{TaskMetrics, TaskTracker};
use bomi_sim::trial::placed_robot;
use bomi_sim::Participant;

use super::session::Session;
use super::view::{Live, TrialView};
use super::{sources, MAX_FRAMES_PER_TICK, SIM_DT};

/// How long a source-driven trial calibrates before it starts, s.
pub const CALIBRATION_S: f64 = 1.0;
/// How long the virtual participant rests to calibrate, s.
const VIRTUAL_CALIBRATION_S: f64 = 2.0;
/// Stream id of the studio's virtual-participant trials ("STUD").
const STREAM_STUDIO: u64 = 0x5354_5544;

/// Who produces the body frames or commands.
enum Driver {
    /// A motion-capture source, and the calibration frames while calibrating.
    Source(Box<dyn Source>, Option<Vec<BodyFrame>>),
    /// The virtual participant steering for the task's controller.
    Virtual(Box<BomiOperator>, Box<Controller>),
    /// The gamepad: the newest axes not yet used.
    Gamepad(Option<Vec<f64>>),
}

/// From body or axes to the command: the live pipeline, or a shaper alone.
enum Path {
    Pipeline(Box<Pipeline>),
    Direct(Box<Shaper>),
}

impl Path {
    fn shaper(&self) -> &Shaper {
        match self {
            Path::Pipeline(p) => p.shaper(),
            Path::Direct(s) => s,
        }
    }

    fn shaper_mut(&mut self) -> &mut Shaper {
        match self {
            Path::Pipeline(p) => p.shaper_mut(),
            Path::Direct(s) => s,
        }
    }
}

/// A running trial.
pub struct Trial {
    condition: String,
    profile: RobotProfile,
    robot: SimRobot,
    tracker: TaskTracker,
    driver: Driver,
    path: Path,
    sink: Option<Box<dyn Sink>>,
    real: bool,
    auto_arm: bool,
    speed: f64,
    t: f64,
    pending: f64,
    calibration_left: f64,
    limit: f64,
    u: Vec<f64>,
    raw: Vec<f64>,
    wanted: Vec<f64>,
    state: ShaperState,
    features: Vec<f64>,
}

/// How a trial is asked for.
pub struct TrialRequest<'a> {
    /// `bomi` or `gamepad`.
    pub condition: &'a str,
    /// Time-lapse factor.
    pub speed: f64,
    /// The sink spec, if any.
    pub sink: Option<&'a str>,
    /// The trial's number in the session (seeds the virtual participant).
    pub number: u64,
}

impl Trial {
    /// Starts a trial of `session`.
    pub fn start(session: &Session, req: &TrialRequest<'_>) -> Result<Trial, String> {
        if !(req.speed.is_finite() && (1.0..=1000.0).contains(&req.speed)) {
            return Err(format!("speed must be in [1, 1000], got {}", req.speed));
        }
        let profile = session.profile.clone();
        let robot = placed_robot(&profile, &session.task).map_err(|e| e.to_string())?;
        let shaper_config = ShaperConfig::for_profile(&profile);
        let synthetic = sources::synthetic_participant(&session.source)?;
        let (condition, driver, path) = match req.condition {
            "bomi" => {
                let mapping = session
                    .chosen_mapping()
                    .ok_or("choose an interface first (fit, then pick a method in the review)")?;
                let mut pipeline = Pipeline::new(mapping.clone(), &profile, shaper_config)
                    .map_err(|e| e.to_string())?;
                let driver = match synthetic {
                    Some((id, seed)) => {
                        let op = virtual_participant(&profile, mapping, id, seed, req.number)?;
                        pipeline.set_neutral(op.neutral().clone());
                        let controller =
                            Controller::new(&session.task, &robot).map_err(|e| e.to_string())?;
                        Driver::Virtual(Box::new(op), Box::new(controller))
                    }
                    None if req.speed != 1.0 => {
                        return Err(format!(
                            "a trial with source `{}` runs in real time only (speed 1)",
                            session.source
                        ))
                    }
                    None => Driver::Source(
                        bomi_live::source::open(&session.source).map_err(|e| e.to_string())?,
                        Some(Vec::new()),
                    ),
                };
                (
                    mapping.method.clone(),
                    driver,
                    Path::Pipeline(Box::new(pipeline)),
                )
            }
            "gamepad" => {
                if req.speed != 1.0 {
                    return Err("a gamepad trial runs in real time only (speed 1)".into());
                }
                let mut shaper = Shaper::new(&profile, shaper_config).map_err(|e| e.to_string())?;
                shaper.set_calibrated(true);
                (
                    "remote".to_string(),
                    Driver::Gamepad(None),
                    Path::Direct(Box::new(shaper)),
                )
            }
            other => {
                return Err(format!(
                    "unknown trial condition `{other}` (bomi or gamepad)"
                ))
            }
        };
        let sink = req
            .sink
            .map(|spec| bomi_live::sink::open(spec, &profile))
            .transpose()
            .map_err(|e| e.to_string())?;
        let real = sink.as_ref().is_some_and(|s| s.is_real_robot());
        let d = profile.dim();
        let calibration_left = match driver {
            Driver::Source(..) => CALIBRATION_S,
            _ => 0.0,
        };
        Ok(Trial {
            condition,
            tracker: TaskTracker::new(&session.task, robot.kind()),
            limit: session.task.time_limit_s(),
            robot,
            driver,
            path,
            sink,
            real,
            auto_arm: !real,
            speed: req.speed,
            t: 0.0,
            pending: 0.0,
            calibration_left,
            u: profile.dofs.iter().map(|d| d.safe_value()).collect(),
            raw: vec![0.0; d],
            wanted: vec![0.0; d],
            state: ShaperState::Disarmed,
            features: Vec::new(),
            profile,
        })
    }

    /// The condition (`remote` or the method's name).
    pub fn condition(&self) -> &str {
        &self.condition
    }

    /// Takes the gamepad's axes (one per DoF, each in [−1, 1]).
    pub fn gamepad(&mut self, axes: &[f64]) -> Result<(), String> {
        let Driver::Gamepad(slot) = &mut self.driver else {
            return Err("this trial is not driven by the gamepad".into());
        };
        if axes.len() != self.profile.dim() {
            return Err(format!(
                "the gamepad sent {} axes for {} DoFs",
                axes.len(),
                self.profile.dim()
            ));
        }
        if let Some(a) = axes.iter().find(|a| !(a.is_finite() && a.abs() <= 1.0)) {
            return Err(format!("gamepad axes must be in [-1, 1], got {a}"));
        }
        *slot = Some(axes.to_vec());
        Ok(())
    }

    /// Arms (the operator's confirmation); without a real robot, arming again after a
    /// failsafe is automatic again.
    pub fn arm(&mut self) -> Result<(), String> {
        self.auto_arm = !self.real;
        self.path.shaper_mut().arm().map_err(|e| match e {
            ArmRefused::NotCalibrated => "cannot arm: not calibrated yet".to_string(),
            ArmRefused::Failsafe(r) => format!("cannot arm: in failsafe ({})", r.name()),
        })
    }

    /// Disarms, until the operator arms again.
    pub fn disarm(&mut self) {
        self.auto_arm = false;
        self.path.shaper_mut().disarm();
    }

    /// Advances by `wall_dt` seconds of wall time; returns whether the trial is over
    /// (task done or time up).
    pub fn step(&mut self, wall_dt: f64) -> Result<bool, String> {
        if self.calibration_left > 0.0 {
            return self.calibrate(wall_dt).map(|()| false);
        }
        self.pending += self.speed * wall_dt;
        let mut steps = 0;
        while self.pending >= SIM_DT * 0.5 && steps < MAX_FRAMES_PER_TICK {
            self.pending -= SIM_DT;
            steps += 1;
            if self.sim_step()? {
                return Ok(true);
            }
        }
        Ok(false)
    }

    /// Collects the source's frames at rest, then sets the neutral pose.
    fn calibrate(&mut self, wall_dt: f64) -> Result<(), String> {
        let (Driver::Source(source, Some(frames)), Path::Pipeline(pipeline)) =
            (&mut self.driver, &mut self.path)
        else {
            self.calibration_left = 0.0;
            return Ok(());
        };
        while let Some(f) = source
            .next_frame(Duration::ZERO)
            .map_err(|e| e.to_string())?
        {
            frames.push(f.frame);
        }
        self.calibration_left -= wall_dt;
        self.state = pipeline.tick(0.0, &mut self.u);
        if self.calibration_left <= 0.0 {
            if let Err(e) = pipeline.calibrate(frames.iter()) {
                frames.clear();
                self.calibration_left = CALIBRATION_S;
                return Err(format!(
                    "calibration failed ({e}); stay at rest, it starts again"
                ));
            }
            if let Driver::Source(_, slot) = &mut self.driver {
                *slot = None;
            }
        }
        self.send()
    }

    /// One simulation step of [`SIM_DT`].
    fn sim_step(&mut self) -> Result<bool, String> {
        let now = self.t;
        let target = self.tracker.target();
        self.state = match (&mut self.driver, &mut self.path) {
            (Driver::Virtual(op, controller), Path::Pipeline(pipeline)) => {
                controller.wanted(&self.robot, target, SIM_DT, &mut self.wanted);
                op.command(&self.wanted, &mut self.raw)
                    .map_err(|e| e.to_string())?;
                let frame = op
                    .last_frame()
                    .ok_or("the virtual participant made no frame")?;
                let state = pipeline.process(frame, now, &mut self.u);
                body_features(pipeline, frame, &mut self.features);
                state
            }
            (Driver::Source(source, _), Path::Pipeline(pipeline)) => {
                let mut last = None;
                for _ in 0..MAX_FRAMES_PER_TICK {
                    match source
                        .next_frame(Duration::ZERO)
                        .map_err(|e| e.to_string())?
                    {
                        Some(f) => last = Some(f.frame),
                        None => break,
                    }
                }
                match &last {
                    Some(frame) => {
                        let state = pipeline.process(frame, now, &mut self.u);
                        body_features(pipeline, frame, &mut self.features);
                        state
                    }
                    None => pipeline.tick(now, &mut self.u),
                }
            }
            (Driver::Gamepad(axes), Path::Direct(shaper)) => match axes.take() {
                Some(a) => {
                    for ((r, a), d) in self.raw.iter_mut().zip(&a).zip(&self.profile.dofs) {
                        let safe = d.safe_value();
                        *r = if *a >= 0.0 {
                            safe + a * (d.max - safe)
                        } else {
                            safe + a * (safe - d.min)
                        };
                    }
                    shaper.step(now, Some(&self.raw), &mut self.u)
                }
                None => shaper.step(now, None, &mut self.u),
            },
            _ => return Err("inconsistent trial driver".into()),
        };
        if self.auto_arm && self.state == ShaperState::Disarmed {
            // Simulator and non-robot sinks arm as soon as the shaper allows.
            let _ = self.path.shaper_mut().arm();
        }
        self.robot
            .step(&self.u, SIM_DT)
            .map_err(|e| e.to_string())?;
        self.t += SIM_DT;
        let done = self.tracker.update(self.t, &self.robot.pose());
        self.send()?;
        Ok(done || self.t >= self.limit)
    }

    fn send(&mut self) -> Result<(), String> {
        if let Some(sink) = &mut self.sink {
            sink.send(self.t, &self.u, self.state)
                .map_err(|e| e.to_string())?;
        }
        Ok(())
    }

    /// Ends the trial: disarms and sends the safe values (three times: UDP may drop
    /// one).
    pub fn stop(&mut self) {
        let shaper = self.path.shaper_mut();
        shaper.disarm();
        self.u.copy_from_slice(shaper.safe_values());
        self.state = shaper.state();
        for _ in 0..3 {
            if self.send().is_err() {
                break;
            }
        }
    }

    /// The task's metrics now.
    pub fn metrics(&self) -> TaskMetrics {
        self.tracker.metrics()
    }

    /// Task time, s.
    pub fn time(&self) -> f64 {
        self.t
    }

    /// The trial's record for the study, for `participant`.
    pub fn record(&self, participant: &str) -> TrialRecord {
        bomi_sim::demo::record_of(
            participant,
            &self.profile.name,
            &self.condition,
            &self.metrics(),
            self.t,
        )
    }

    /// Fills the live view.
    pub fn view(&self, live: &mut Live) {
        live.activity = "trial";
        live.set_robot(&self.robot);
        live.u.clone_from(&self.u);
        live.body.clone_from(&self.features);
        let state = self.path.shaper().state();
        live.shaper = Some(state.name());
        live.reason = state.reason().map(|r| r.name());
        live.real_sink = self.real;
        let m = self.metrics();
        let record = self.record("");
        live.trial = Some(TrialView {
            condition: self.condition.clone(),
            t: self.t,
            limit: self.limit,
            target: self.tracker.target(),
            hits: record.hits,
            targets: record.targets,
            summary: m.summary(),
            calibrating: self.calibration_left > 0.0,
            speed: self.speed,
        });
    }
}

/// The body variables of `frame` against the pipeline's neutral pose (NaN when a
/// segment is missing).
fn body_features(pipeline: &Pipeline, frame: &BodyFrame, out: &mut Vec<f64>) {
    let rep = pipeline.representation();
    out.resize(rep.dim(), f64::NAN);
    let ok = pipeline
        .neutral()
        .is_some_and(|n| rep.features(frame, n, out).is_ok());
    if !ok {
        out.fill(f64::NAN);
    }
}

/// The virtual participant `id` of cohort `seed` for trial `number`.
fn virtual_participant(
    profile: &RobotProfile,
    mapping: &Mapping,
    id: u32,
    seed: u64,
    number: u64,
) -> Result<BomiOperator, String> {
    let participant = Participant::new(id, seed);
    let rng = Rng::new(seed).fork(STREAM_STUDIO).fork(number);
    BomiOperator::new(
        &participant,
        profile,
        mapping,
        1.0 / SIM_DT,
        VIRTUAL_CALIBRATION_S,
        &rng,
    )
    .map_err(|e| e.to_string())
}
