//! The engine: one thread that owns the session and everything that moves in it — the
//! source, the recording, the simulator, the task, the live pipeline and the sink.
//!
//! It ticks at [`TICK_HZ`]: each tick it takes the actions that came in (each answered
//! through its own channel), advances the running activity and publishes the live
//! state; the session message is published whenever something in it changed. Pages
//! read both from `tokio::sync::watch` channels, which keep only the newest value, so a
//! slow page skips states and never holds the engine back. Fitting runs on a worker
//! thread, so the engine keeps ticking meanwhile.

pub mod imitation;
pub mod review;
pub mod session;
pub mod sources;
pub mod trial;
pub mod view;

use std::collections::VecDeque;
use std::path::PathBuf;
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, Sender};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use bomi_core::analysis::{Answer, QuestionnaireRecord, TLX_SUBSCALES};
use bomi_core::method::METHOD_NAMES;
use bomi_core::robot::{RobotProfile, BUILTIN_ROBOTS};
use bomi_io::study::{participant_id, Study};
use bomi_sim::robot::{RobotKind, SimRobot};
use serde::Serialize;
use tokio::sync::{oneshot, watch};

use crate::messages::Action;
use crate::questionnaire::{self, AnswerRow};
use crate::{gamepad, StudioError};
use bomi_sim::trial::placed_robot;
use imitation::{Imitation, REPRESENTATION};
use review::Fitted;
use session::{task_for, Session, TrialRow};
use trial::{Trial, TrialRequest};
use view::{Live, Scene};

/// Engine ticks per second (and live states published per second).
pub const TICK_HZ: f64 = 100.0;
/// The simulation's fixed step, s.
pub const SIM_DT: f64 = 0.01;
/// Most source frames or simulation steps one tick processes.
pub const MAX_FRAMES_PER_TICK: usize = 2000;
/// Lines of the session log kept.
const LOG_LINES: usize = 40;

/// What the engine needs to know.
#[derive(Debug, Clone)]
pub struct EngineSettings {
    /// The default source spec.
    pub source: String,
    /// The sink spec for trials, if any.
    pub sink: Option<String>,
    /// The study folder.
    pub study: PathBuf,
}

/// A request to the engine.
pub enum Request {
    /// An action, and where to send its answer.
    Act(Action, oneshot::Sender<Result<(), String>>),
    /// Stop: end what runs safely and exit.
    Shutdown,
}

/// The running engine.
pub struct EngineHandle {
    tx: Sender<Request>,
    thread: Option<JoinHandle<()>>,
}

impl EngineHandle {
    /// A sender for actions.
    pub fn sender(&self) -> Sender<Request> {
        self.tx.clone()
    }

    /// Stops the engine (disarm, safe values, recording closed) and waits for it.
    pub fn shutdown(mut self) {
        let _ = self.tx.send(Request::Shutdown);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// The watch channels the engine publishes to.
pub struct Channels {
    /// The live state, JSON.
    pub state: watch::Receiver<Arc<str>>,
    /// The session, JSON.
    pub session: watch::Receiver<Arc<str>>,
}

/// Starts the engine thread.
pub fn spawn(settings: EngineSettings) -> Result<(EngineHandle, Channels), StudioError> {
    let study = Study::create(&settings.study).map_err(|e| StudioError::Config(e.to_string()))?;
    let (state_tx, state_rx) = watch::channel(Arc::<str>::from("{}"));
    let (session_tx, session_rx) = watch::channel(Arc::<str>::from("{}"));
    let (tx, rx) = mpsc::channel();
    let mut engine = Engine {
        settings,
        study,
        session: None,
        activity: Activity::Idle,
        idle_robot: None,
        live: Live::default(),
        seq: 0,
        version: 0,
        dirty: true,
        log: VecDeque::new(),
        state_tx,
        session_tx,
    };
    // The first state and session are there before any page connects.
    engine.publish();
    let thread = std::thread::Builder::new()
        .name("bomi-studio-engine".into())
        .spawn(move || engine.run(rx))
        .map_err(|e| StudioError::io("starting the engine thread", e))?;
    Ok((
        EngineHandle {
            tx,
            thread: Some(thread),
        },
        Channels {
            state: state_rx,
            session: session_rx,
        },
    ))
}

/// What runs now.
enum Activity {
    Idle,
    Imitation(Box<Imitation>),
    Fitting(Receiver<Result<Fitted, String>>),
    Trial(Box<Trial>),
}

impl Activity {
    fn name(&self) -> &'static str {
        match self {
            Activity::Idle => "idle",
            Activity::Imitation(_) => "imitation",
            Activity::Fitting(_) => "fitting",
            Activity::Trial(_) => "trial",
        }
    }
}

struct Engine {
    settings: EngineSettings,
    study: Study,
    session: Option<Session>,
    activity: Activity,
    idle_robot: Option<SimRobot>,
    live: Live,
    seq: u64,
    version: u64,
    dirty: bool,
    log: VecDeque<String>,
    state_tx: watch::Sender<Arc<str>>,
    session_tx: watch::Sender<Arc<str>>,
}

/// Milliseconds since the Unix epoch, now.
fn unix_ms() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64() * 1000.0)
}

impl Engine {
    fn run(&mut self, rx: Receiver<Request>) {
        let tick = Duration::from_secs_f64(1.0 / TICK_HZ);
        let mut next = Instant::now();
        let mut last = Instant::now();
        loop {
            next += tick;
            loop {
                let now = Instant::now();
                if now >= next {
                    break;
                }
                match rx.recv_timeout(next - now) {
                    Ok(Request::Act(action, reply)) => {
                        let result = self.act(action);
                        let _ = reply.send(result);
                    }
                    Ok(Request::Shutdown) | Err(RecvTimeoutError::Disconnected) => {
                        self.shutdown();
                        return;
                    }
                    Err(RecvTimeoutError::Timeout) => break,
                }
            }
            let now = Instant::now();
            let wall_dt = (now - last).as_secs_f64().min(0.1);
            last = now;
            self.tick(wall_dt);
            self.publish();
            if now > next + 10 * tick {
                next = now; // fell behind (a suspended machine): do not race to catch up
            }
        }
    }

    fn say(&mut self, line: String) {
        if self.log.len() == LOG_LINES {
            self.log.pop_front();
        }
        self.log.push_back(line);
        self.dirty = true;
    }

    fn session(&self) -> Result<&Session, String> {
        self.session
            .as_ref()
            .ok_or_else(|| "set up a session first (participant, robot, source)".into())
    }

    fn session_mut(&mut self) -> Result<&mut Session, String> {
        self.session
            .as_mut()
            .ok_or_else(|| "set up a session first (participant, robot, source)".into())
    }

    fn act(&mut self, action: Action) -> Result<(), String> {
        let busy = |a: &Activity, what: &str| match a {
            Activity::Idle => Ok(()),
            other => Err(format!(
                "cannot {what} while the {} runs (stop it first)",
                other.name()
            )),
        };
        match action {
            Action::Setup {
                participant,
                robot,
                source,
            } => {
                busy(&self.activity, "set up a session")?;
                self.setup(&participant, &robot, source)
            }
            Action::Imitate { speed } => {
                busy(&self.activity, "start the imitation")?;
                let s = self.session()?;
                let path = self
                    .study
                    .recording_path(&s.participant, &s.session, &s.profile.name)
                    .map_err(|e| e.to_string())?;
                if path.exists() {
                    std::fs::remove_file(&path)
                        .map_err(|e| format!("replacing {}: {e}", path.display()))?;
                }
                let im = Imitation::start(s, path, speed)?;
                self.say(format!("imitation started (speed {speed})"));
                self.activity = Activity::Imitation(Box::new(im));
                Ok(())
            }
            Action::Fit => {
                busy(&self.activity, "fit")?;
                let path = self
                    .session()?
                    .recording
                    .clone()
                    .ok_or("record the imitation first")?;
                let (tx, rx) = mpsc::channel();
                std::thread::Builder::new()
                    .name("bomi-studio-fit".into())
                    .spawn(move || {
                        let _ = tx.send(review::fit_and_compare(&path));
                    })
                    .map_err(|e| format!("starting the fit: {e}"))?;
                self.activity = Activity::Fitting(rx);
                self.say("fitting every method and cross-validating…".into());
                Ok(())
            }
            Action::Choose { method } => {
                let s = self.session_mut()?;
                if !s.mappings.iter().any(|m| m.method == method) {
                    return Err(format!(
                        "no fitted `{method}` mapping (fit first; methods: {})",
                        METHOD_NAMES.join(", ")
                    ));
                }
                s.chosen = Some(method.clone());
                self.say(format!("interface chosen: {method}"));
                Ok(())
            }
            Action::Trial { condition, speed } => {
                busy(&self.activity, "start a trial")?;
                let s = self.session()?;
                let req = TrialRequest {
                    condition: &condition,
                    speed,
                    sink: self.settings.sink.as_deref(),
                    number: s.trials.len() as u64 + 1,
                };
                let trial = Trial::start(s, &req)?;
                self.say(format!(
                    "trial {} started: {}",
                    req.number,
                    trial.condition()
                ));
                self.activity = Activity::Trial(Box::new(trial));
                Ok(())
            }
            Action::Gamepad { axes } => match &mut self.activity {
                Activity::Trial(t) => t.gamepad(&axes),
                _ => Err("no trial is running".into()),
            },
            Action::Stop => match std::mem::replace(&mut self.activity, Activity::Idle) {
                Activity::Imitation(im) => {
                    let _ = im.finish();
                    self.say("imitation stopped: the recording is incomplete, run it again".into());
                    Ok(())
                }
                Activity::Trial(t) => self.end_trial(t, true),
                Activity::Idle => Err("nothing is running".into()),
                fitting @ Activity::Fitting(_) => {
                    self.activity = fitting;
                    Err("the fit cannot be stopped; it ends by itself".into())
                }
            },
            Action::Arm => match &mut self.activity {
                Activity::Trial(t) => {
                    t.arm()?;
                    self.say("armed".into());
                    Ok(())
                }
                _ => Err("nothing to arm: start a trial first".into()),
            },
            Action::Disarm => {
                if let Activity::Trial(t) = &mut self.activity {
                    t.disarm();
                }
                self.say("disarmed".into());
                Ok(())
            }
            Action::Tlx {
                condition,
                ratings,
                comparisons,
            } => {
                self.session()?.check_condition_run(&condition)?;
                let tlx = questionnaire::tlx_answer(&ratings, comparisons.as_deref())?;
                self.answer(Some(condition), Answer::NasaTlx(tlx))
            }
            Action::Preference { preferred } => {
                self.session()?.check_condition_run(&preferred)?;
                self.answer(None, Answer::Preference { preferred })
            }
        }
    }

    /// Stores a questionnaire answer of the session's participant (`questionnaires.tsv`).
    fn answer(&mut self, condition: Option<String>, answer: Answer) -> Result<(), String> {
        let s = self.session()?;
        let record = QuestionnaireRecord {
            participant: s.participant.clone(),
            session: s.session.clone(),
            robot: s.profile.name.clone(),
            condition,
            answer,
        };
        self.study
            .append_questionnaire(&record)
            .map_err(|e| e.to_string())?;
        let row = AnswerRow::from(&record);
        let line = match (&row.raw_tlx, &row.weighted_tlx, &row.preferred) {
            (Some(raw), Some(w), _) => format!("raw TLX {raw:.1}, weighted {w:.1}"),
            (Some(raw), None, _) => format!("raw TLX {raw:.1}"),
            (_, _, p) => format!("preferred {}", p.as_deref().unwrap_or("–")),
        };
        self.say(format!(
            "{} answer of {} ({}) stored: {line}",
            row.questionnaire,
            record.participant,
            record.condition.as_deref().unwrap_or(&record.robot)
        ));
        self.session_mut()?.answers.push(row);
        Ok(())
    }

    fn setup(
        &mut self,
        participant: &str,
        robot: &str,
        source: Option<String>,
    ) -> Result<(), String> {
        // A bare number (a synthetic participant's id) gets two digits: `1` → `sub-01`.
        let participant = match participant.trim().parse::<u32>() {
            Ok(n) => format!("{n:02}"),
            Err(_) => participant.to_string(),
        };
        let participant = participant_id(&participant).map_err(|e| e.to_string())?;
        let profile = RobotProfile::builtin(robot).map_err(|e| e.to_string())?;
        let kind = RobotKind::of(&profile).map_err(|e| e.to_string())?;
        let task = task_for(&profile, kind)?;
        let gamepad = gamepad::layout(&profile)?;
        let source = source
            .filter(|s| !s.trim().is_empty())
            .unwrap_or_else(|| self.settings.source.clone());
        bomi_live::spec::Spec::parse(&source).map_err(|e| e.to_string())?;
        let session = (1..10_000u32)
            .map(|n| format!("ses-{n:02}"))
            .find(|s| !self.study.root().join(&participant).join(s).exists())
            .ok_or("no free session number")?;
        let dir = self
            .study
            .session_dir(&participant, &session)
            .map_err(|e| e.to_string())?;
        self.idle_robot = Some(placed_robot(&profile, &task).map_err(|e| e.to_string())?);
        self.say(format!(
            "session {participant} {session}: robot {}, source {source}",
            profile.name
        ));
        self.session = Some(Session {
            participant,
            session,
            dir,
            kind,
            task,
            source,
            recording: None,
            review: None,
            mappings: Vec::new(),
            chosen: None,
            trials: Vec::new(),
            answers: Vec::new(),
            gamepad,
            profile,
        });
        Ok(())
    }

    fn tick(&mut self, wall_dt: f64) {
        let outcome = match &mut self.activity {
            Activity::Idle => Ok(false),
            Activity::Imitation(im) => im.step(wall_dt),
            Activity::Trial(t) => t.step(wall_dt),
            Activity::Fitting(rx) => match rx.try_recv() {
                Ok(result) => {
                    self.fitted(result);
                    Ok(false)
                }
                Err(mpsc::TryRecvError::Empty) => Ok(false),
                Err(mpsc::TryRecvError::Disconnected) => Err("the fit stopped unexpectedly".into()),
            },
        };
        match outcome {
            Ok(false) => {}
            Ok(true) => self.finish_activity(),
            Err(e) => {
                self.say(format!("error: {e}"));
                match std::mem::replace(&mut self.activity, Activity::Idle) {
                    Activity::Trial(t) => {
                        if let Err(e) = self.end_trial(t, true) {
                            self.say(format!("error: {e}"));
                        }
                    }
                    Activity::Imitation(im) => {
                        let _ = im.finish();
                    }
                    _ => {}
                }
            }
        }
    }

    fn fitted(&mut self, result: Result<Fitted, String>) {
        self.activity = Activity::Idle;
        let fitted = match result {
            Ok(f) => f,
            Err(e) => return self.say(format!("fit failed: {e}")),
        };
        let Some(s) = self.session.as_mut() else {
            return;
        };
        let mut written = 0;
        for m in &fitted.mappings {
            let name = format!(
                "{}_{}_robot-{}_rep-{}_method-{}_mapping.json",
                s.participant,
                s.session,
                s.profile.name,
                REPRESENTATION.name(),
                m.method
            );
            if std::fs::write(s.dir.join(name), m.to_json()).is_ok() {
                written += 1;
            }
        }
        s.chosen = Some("synergy-reduced".into());
        s.mappings = fitted.mappings;
        let samples = fitted.review.samples;
        s.review = Some(fitted.review);
        self.say(format!(
            "fitted {} methods on {samples} samples ({written} mappings saved); interface: synergy-reduced",
            METHOD_NAMES.len()
        ));
    }

    fn finish_activity(&mut self) {
        match std::mem::replace(&mut self.activity, Activity::Idle) {
            Activity::Imitation(im) => match im.finish() {
                Ok(path) => {
                    self.say(format!("imitation recorded: {}", path.display()));
                    if let Some(s) = self.session.as_mut() {
                        s.recording = Some(path);
                    }
                }
                Err(e) => self.say(format!("error closing the recording: {e}")),
            },
            Activity::Trial(t) => {
                if let Err(e) = self.end_trial(t, false) {
                    self.say(format!("error: {e}"));
                }
            }
            other => self.activity = other,
        }
    }

    /// Stops a trial safely and saves it (its JSON file and its row of `trials.tsv`).
    fn end_trial(&mut self, mut trial: Box<Trial>, stopped: bool) -> Result<(), String> {
        trial.stop();
        let s = self.session.as_mut().ok_or("no session")?;
        let record = trial.record(&s.participant);
        let n = s.trials.len() + 1;
        let file = format!(
            "{}_{}_robot-{}_cond-{}_trial-{n:02}.json",
            s.participant, s.session, s.profile.name, record.condition
        );
        let doc = serde_json::json!({
            "record": record,
            "metrics": trial.metrics(),
            "stopped_by_operator": stopped,
            "source": s.source,
        });
        let text = serde_json::to_string_pretty(&doc).map_err(|e| e.to_string())?;
        let path = s.dir.join(&file);
        std::fs::write(&path, text).map_err(|e| format!("writing {}: {e}", path.display()))?;
        self.study
            .append_trial(&record, &s.session)
            .map_err(|e| e.to_string())?;
        let line = format!(
            "trial {n} ({}) {}: {}",
            record.condition,
            if stopped { "stopped" } else { "ended" },
            trial.metrics().summary()
        );
        s.trials.push(TrialRow { record, file });
        self.say(line);
        Ok(())
    }

    fn shutdown(&mut self) {
        match std::mem::replace(&mut self.activity, Activity::Idle) {
            Activity::Trial(t) => {
                let _ = self.end_trial(t, true);
            }
            Activity::Imitation(im) => {
                let _ = im.finish();
            }
            _ => {}
        }
        self.publish();
    }

    fn publish(&mut self) {
        let mut live = std::mem::take(&mut self.live);
        live.imitation = None;
        live.trial = None;
        live.shaper = None;
        live.reason = None;
        live.real_sink = false;
        match &self.activity {
            Activity::Imitation(im) => im.view(&mut live),
            Activity::Trial(t) => t.view(&mut live),
            other => {
                live.activity = other.name();
                live.body.clear();
                if let (Some(r), Some(s)) = (&self.idle_robot, &self.session) {
                    live.set_robot(r);
                    live.u = s.profile.dofs.iter().map(|d| d.safe_value()).collect();
                }
            }
        }
        self.seq += 1;
        #[derive(Serialize)]
        struct StateMessage<'a> {
            #[serde(rename = "type")]
            kind: &'static str,
            seq: u64,
            t_ms: f64,
            #[serde(flatten)]
            live: &'a Live,
        }
        let msg = StateMessage {
            kind: "state",
            seq: self.seq,
            t_ms: unix_ms(),
            live: &live,
        };
        if let Ok(text) = serde_json::to_string(&msg) {
            self.state_tx.send_replace(Arc::from(text));
        }
        let activity_changed = self.live.activity != live.activity;
        self.live = live;
        if self.dirty || activity_changed {
            self.dirty = false;
            self.version += 1;
            let text = self.session_json();
            self.session_tx.send_replace(Arc::from(text));
        }
    }

    fn session_json(&self) -> String {
        let session = self.session.as_ref().map(|s| {
            serde_json::json!({
                "participant": s.participant,
                "session": s.session,
                "folder": s.dir.display().to_string(),
                "robot": s.profile.name,
                "dofs": s.profile.dof_names(),
                "units": s.profile.dofs.iter().map(|d| d.unit.clone()).collect::<Vec<_>>(),
                "ranges": s.profile.dofs.iter().map(|d| [d.min, d.max]).collect::<Vec<_>>(),
                "source": s.source,
                "features": REPRESENTATION.feature_names(),
                "scene": Scene::new(s.kind, &s.task),
                "recording": s.recording.as_ref().map(|p| p.display().to_string()),
                "review": s.review,
                "chosen": s.chosen,
                "trials": s.trials,
                "answers": s.answers,
                "gamepad": s.gamepad.iter().map(|i| serde_json::json!({
                    "input": i,
                    "label": i.describe(),
                })).collect::<Vec<_>>(),
            })
        });
        serde_json::json!({
            "type": "session",
            "version": self.version,
            "activity": self.activity.name(),
            "defaults": {
                "source": self.settings.source,
                "sink": self.settings.sink,
                "robots": BUILTIN_ROBOTS,
                "methods": METHOD_NAMES,
                "study": self.study.root().display().to_string(),
                "tlx_subscales": TLX_SUBSCALES,
                "tlx_pairs": questionnaire::tlx_pairs(),
            },
            "session": session,
            "log": self.log,
        })
        .to_string()
    }
}
