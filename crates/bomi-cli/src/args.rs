//! Command-line arguments. The help text is the user's first manual, so it teaches the
//! workflow: protocol → record (or synthesise) → fit → evaluate → apply / teleoperate.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};

/// bomi builds a personalised Body-Machine Interface from a person's spontaneous body
/// motion and evaluates it.
///
/// Workflow:
///   1. `bomi protocol --robot quadrotor --out protocol.json`  — the manoeuvres to imitate
///   2. record the participant imitating them (motion capture), then
///      `bomi import take.csv --protocol protocol.json --out rec.mcap` (Motive CSV, C3D,
///      BVH or BIDS-Motion; `bomi inspect take.csv` first shows what the file holds)
///   3. `bomi fit rec.tsv --method synergy-reduced --out mapping.json` — the interface
///   4. `bomi evaluate rec.tsv` — how good it is, against the baselines
///   5. `bomi apply mapping.json new.tsv --out commands.tsv` — commands from new motion
///   6. `bomi simulate --robot quadrotor --task gates --mapping mapping.json` — fly with it
///
/// A feature table is TSV or CSV: `time`, one column per body feature (`torso.roll`,
/// `right_hand.x`, … in metres and radians), `cmd.<dof>` per robot DoF, `phase`
/// (`<dof>+`, `<dof>-` or `rest`) and `rep` (0-based repetition).
/// `fit` and `evaluate` read recordings (.mcap) as well as feature tables;
/// `bomi export rec.mcap --out rec.tsv` writes a recording's feature table.
#[derive(Debug, Parser)]
#[command(name = "bomi", version, about, long_about, verbatim_doc_comment)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run the whole pipeline on a synthetic cohort and write a report (start here).
    Demo(DemoArgs),
    /// Write the imitation protocol (timeline of manoeuvres) for a robot.
    Protocol(ProtocolArgs),
    /// Synthesise a participant's motion-capture recording of the imitation protocol.
    Synth(SynthArgs),
    /// Import a motion-capture file (Motive CSV, C3D, BVH, BIDS-Motion), aligned with an
    /// imitation protocol, as a recording (.mcap).
    Import(ImportArgs),
    /// Show what a file holds: bodies, markers, rate, duration, gaps, segment map.
    Inspect(InspectArgs),
    /// Export a recording as a feature table, raw poses, or BIDS-Motion.
    Export(ExportArgs),
    /// Rebuild a recording whose session crashed (no summary, a cut-off end).
    Recover(RecoverArgs),
    /// List the built-in robot profiles, or show one as TOML.
    Robots(RobotsArgs),
    /// Fit an interface (a mapping from body features to robot commands).
    Fit(FitArgs),
    /// Compare methods by cross-validated R², clean and with noise.
    Evaluate(EvaluateArgs),
    /// Apply a fitted mapping to a feature table, writing the commands.
    Apply(ApplyArgs),
    /// Teleoperate a simulated robot through a task: a virtual participant with a BoMI,
    /// or the remote controller, closed loop, headless.
    Simulate(SimulateArgs),
    /// Teleoperate live: a motion-capture source through a mapping and the safety
    /// shaper to a robot sink (commands reach a real robot only with --arm).
    Run(RunArgs),
    /// Serve the studio: an operator console and a participant display in the browser
    /// (imitation, fitting and teleoperation trials).
    Studio(crate::cmd::studio::StudioArgs),
    /// Manage a study folder: participants, sessions, questionnaires; check it.
    Study(crate::cmd::study::StudyArgs),
    /// Write a study folder's report: HTML with SVG figures and their statistics.
    Report(crate::cmd::report::ReportArgs),
}

/// Which robot: a built-in name or a TOML profile file.
#[derive(Debug, Args)]
pub struct RobotChoice {
    /// Built-in robot profile: fixed-wing-2, fixed-wing, quadrotor, manipulator.
    #[arg(long, default_value = "quadrotor", conflicts_with = "robot_file")]
    pub robot: String,
    /// A robot profile in TOML (see `bomi robots quadrotor` for the format).
    #[arg(long, value_name = "FILE.toml")]
    pub robot_file: Option<PathBuf>,
}

/// The imitation protocol's timing flags, shared by the commands that build a protocol.
#[derive(Debug, Args)]
pub struct TimingArgs {
    /// Duration of each manoeuvre, seconds.
    #[arg(long, default_value_t = 6.0)]
    pub maneuver_s: f64,
    /// Duration of each rest, seconds.
    #[arg(long, default_value_t = 2.0)]
    pub rest_s: f64,
    /// Number of repetitions of the whole sequence.
    #[arg(long, default_value_t = 2)]
    pub reps: u32,
}

impl TimingArgs {
    /// The flags as protocol parameters.
    pub fn params(&self) -> bomi_core::protocol::ProtocolParams {
        bomi_core::protocol::ProtocolParams {
            maneuver_s: self.maneuver_s,
            rest_s: self.rest_s,
            reps: self.reps,
        }
    }
}

/// Arguments of `bomi protocol`.
#[derive(Debug, Args)]
pub struct ProtocolArgs {
    /// The robot.
    #[command(flatten)]
    pub robot: RobotChoice,
    /// The protocol's timing.
    #[command(flatten)]
    pub timing: TimingArgs,
    /// Output file: `.json` (the timeline) or `.tsv` (one interval a row); stdout if absent.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
}

/// Arguments of `bomi demo`.
#[derive(Debug, Args)]
pub struct DemoArgs {
    /// Report folder (report.html, SVG figures, summary.json).
    #[arg(long, default_value = "bomi-demo", value_name = "DIR")]
    pub out: PathBuf,
    /// Number of synthetic participants.
    #[arg(long, default_value_t = 10)]
    pub participants: u32,
    /// Comma-separated robots (built-in names).
    #[arg(long, default_value = "fixed-wing-2,fixed-wing,quadrotor,manipulator")]
    pub robots: String,
    /// Comma-separated methods to compare.
    #[arg(
        long,
        default_value = "synergy,synergy-reduced,least-squares,ridge,lasso,pcr,ranked"
    )]
    pub methods: String,
    /// Seed of the cohort and the noise.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Noise on the evaluation data (`1cm,1deg`, `none`).
    #[arg(long, default_value = "1cm,1deg")]
    pub noise: String,
    /// Skip the closed-loop trials (figure 7): datasets, scores and synergies only.
    #[arg(long)]
    pub no_trials: bool,
    /// The study folder the cohort is written to (default: `study` inside --out).
    #[arg(long, value_name = "DIR")]
    pub study: Option<PathBuf>,
    /// Store the recordings (MCAP, about 12 MB each) of this many participants in the
    /// study; the others keep only their evaluations and mappings.
    #[arg(long, default_value_t = 1, value_name = "N")]
    pub recordings: u32,
}

/// Arguments of `bomi synth`.
#[derive(Debug, Args)]
pub struct SynthArgs {
    /// The robot imitated.
    #[command(flatten)]
    pub robot: RobotChoice,
    /// Participant id (1, 2, …); the same id and seed always give the same person.
    #[arg(long, default_value_t = 1)]
    pub participant: u32,
    /// Seed of the cohort the participant belongs to.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Motion-capture frame rate, Hz.
    #[arg(long, default_value_t = 100.0)]
    pub rate: f64,
    /// The protocol's timing.
    #[command(flatten)]
    pub timing: TimingArgs,
    /// Representation of the feature table: torso-hands or full-angles.
    #[arg(long, default_value = "torso-hands")]
    pub representation: String,
    /// The feature table to write (.tsv or .csv). Beside it: `<stem>_poses.<ext>` (the
    /// raw rigid-body poses) and `<stem>_truth.json` (the participant's ground truth).
    /// With `.mcap`, a recording (frames, commands, phases, metadata) instead of the
    /// table and poses. Optional with --study.
    #[arg(long, value_name = "FILE", required_unless_present = "study")]
    pub out: Option<PathBuf>,
    /// Also (or only) write the recording into a study, as participant `sub-<ID>`.
    #[command(flatten)]
    pub target: crate::cmd::study::StudyTarget,
}

/// Arguments of `bomi import`.
#[derive(Debug, Args)]
pub struct ImportArgs {
    /// The motion-capture file: Motive CSV (.csv), C3D (.c3d), BVH (.bvh) or BIDS-Motion
    /// (`*_motion.tsv`, with its `*_channels.tsv` and `*_motion.json` beside it).
    pub file: PathBuf,
    /// Segment map (TOML, one `"body name" = "segment"` line per body); default: the map
    /// `bomi inspect` suggests for the file's body names.
    #[arg(long, value_name = "map.toml")]
    pub segments: Option<PathBuf>,
    /// The imitation protocol the participant followed (`bomi protocol --out …json`).
    #[arg(long, value_name = "protocol.json")]
    pub protocol: PathBuf,
    /// Where the protocol starts in the file, seconds: file time t is protocol time
    /// t − offset.
    #[arg(
        long,
        default_value_t = 0.0,
        value_name = "SECONDS",
        allow_negative_numbers = true
    )]
    pub offset: f64,
    /// Built-in robot profile (default: the protocol's robot, when built in).
    #[arg(long, conflicts_with = "robot_file")]
    pub robot: Option<String>,
    /// A robot profile in TOML.
    #[arg(long, value_name = "FILE.toml")]
    pub robot_file: Option<PathBuf>,
    /// Participant id or label stored in the recording (required with --study:
    /// `sub-01` or `01`).
    #[arg(long)]
    pub participant: Option<String>,
    /// The recording to write (.mcap). Optional with --study.
    #[arg(long, value_name = "rec.mcap", required_unless_present = "study")]
    pub out: Option<PathBuf>,
    /// Also (or only) write the recording into a study, in the participant's session.
    #[command(flatten)]
    pub target: crate::cmd::study::StudyTarget,
}

/// Arguments of `bomi inspect`.
#[derive(Debug, Args)]
pub struct InspectArgs {
    /// A Motive CSV, C3D, BVH, BIDS-Motion `*_motion.tsv` or recording (.mcap).
    pub file: PathBuf,
    /// Also write the suggested segment map to this TOML file (to edit and pass to
    /// `bomi import --segments`).
    #[arg(long, value_name = "map.toml")]
    pub segments_out: Option<PathBuf>,
}

/// Arguments of `bomi export`.
#[derive(Debug, Args)]
pub struct ExportArgs {
    /// The recording (.mcap).
    pub input: PathBuf,
    /// Representation of the feature table: torso-hands or full-angles.
    #[arg(long, default_value = "torso-hands")]
    pub representation: String,
    /// Align with this protocol instead of the recording's own.
    #[arg(long, value_name = "protocol.json")]
    pub protocol: Option<PathBuf>,
    /// With --protocol: recording time t is protocol time t − offset.
    #[arg(
        long,
        default_value_t = 0.0,
        value_name = "SECONDS",
        allow_negative_numbers = true
    )]
    pub offset: f64,
    /// Write the raw segment poses (positions, quaternions) instead of features.
    #[arg(long, conflicts_with = "bids")]
    pub poses: bool,
    /// Write BIDS-Motion files into the folder --out.
    #[arg(long)]
    pub bids: bool,
    /// BIDS subject label (default: the recording's participant, else 01).
    #[arg(long, requires = "bids")]
    pub subject: Option<String>,
    /// BIDS task label.
    #[arg(long, default_value = "imitation", requires = "bids")]
    pub task: String,
    /// BIDS tracking-system label.
    #[arg(long, default_value = "mocap", requires = "bids")]
    pub tracksys: String,
    /// Output: a table (.tsv or .csv), or a folder with --bids.
    #[arg(long, value_name = "FILE|DIR")]
    pub out: PathBuf,
}

/// Arguments of `bomi recover`.
#[derive(Debug, Args)]
pub struct RecoverArgs {
    /// The damaged recording (.mcap).
    pub file: PathBuf,
    /// Write the rebuilt recording here (must not exist). Without it the file is rebuilt
    /// in place and the original kept beside it as `<file>.bak`.
    #[arg(long, value_name = "FIXED.mcap")]
    pub out: Option<PathBuf>,
}

/// Arguments of `bomi robots`.
#[derive(Debug, Args)]
pub struct RobotsArgs {
    /// Show this profile as TOML (a template for your own robot).
    pub name: Option<String>,
}

/// Arguments of `bomi fit`.
#[derive(Debug, Args)]
pub struct FitArgs {
    /// The training data: a feature table (.tsv or .csv) or a recording (.mcap).
    pub input: PathBuf,
    /// Method: synergy, synergy-reduced, least-squares, ridge, lasso, pcr, ranked.
    #[arg(long, default_value = "synergy-reduced")]
    pub method: String,
    /// synergy-reduced: keep coefficients with |w| ≥ k · max |w|.
    #[arg(long)]
    pub k: Option<f64>,
    /// ridge, lasso: fixed penalty (default: chosen by cross-validation).
    #[arg(long)]
    pub alpha: Option<f64>,
    /// Use only this representation's features: torso-hands or full-angles (for a
    /// recording, the features computed; default torso-hands).
    #[arg(long)]
    pub representation: Option<String>,
    /// Where to write the mapping JSON.
    #[arg(long, value_name = "mapping.json")]
    pub out: PathBuf,
}

/// Arguments of `bomi evaluate`.
#[derive(Debug, Args)]
pub struct EvaluateArgs {
    /// Feature tables or recordings (.mcap), one dataset each (e.g. one per participant).
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Use only this representation's features: torso-hands or full-angles (for a
    /// recording, the features computed; default torso-hands).
    #[arg(long)]
    pub representation: Option<String>,
    /// Comma-separated methods to compare.
    #[arg(
        long,
        default_value = "synergy,synergy-reduced,least-squares,ridge,lasso,pcr,ranked"
    )]
    pub methods: String,
    /// synergy-reduced: feature-selection threshold k.
    #[arg(long)]
    pub k: Option<f64>,
    /// ridge, lasso: fixed penalty (default: chosen by cross-validation).
    #[arg(long)]
    pub alpha: Option<f64>,
    /// Noise on the evaluation data: `1cm,1deg` (positions, angles; units m, cm, mm,
    /// deg, rad) or `none`.
    #[arg(long, default_value = "1cm,1deg")]
    pub noise: String,
    /// Add the noise to the training data too.
    #[arg(long)]
    pub noise_training: bool,
    /// Cross-validation: `reps` (leave-one-repetition-out), `kfold:K` (contiguous
    /// blocks) or `auto` (reps when there are two or more).
    #[arg(long, default_value = "auto")]
    pub cv: String,
    /// Seed of the noise.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Also print R² per DoF.
    #[arg(long)]
    pub per_dof: bool,
    /// Write every score as JSON to this file.
    #[arg(long, value_name = "FILE.json")]
    pub json: Option<PathBuf>,
}

/// Arguments of `bomi apply`.
#[derive(Debug, Args)]
pub struct ApplyArgs {
    /// A mapping written by `bomi fit`.
    pub mapping: PathBuf,
    /// A feature table with (at least) `time` and the mapping's features.
    pub input: PathBuf,
    /// Where to write the commands (`time`, `cmd.<dof>` …; .tsv or .csv).
    #[arg(long, value_name = "commands.tsv")]
    pub out: PathBuf,
}

/// Arguments of `bomi simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// The robot flown or moved.
    #[command(flatten)]
    pub robot: RobotChoice,
    /// The task: `gates` (fixed-wing, quadrotor) or `peg` (manipulator).
    #[arg(long, default_value = "gates")]
    pub task: String,
    /// A course file (TOML) instead of the built-in course of the task and robot.
    #[arg(long, value_name = "FILE.toml")]
    pub course: Option<PathBuf>,
    /// Who drives: `bomi` (the virtual participant through --mapping), `remote` (the
    /// remote controller: stick noise, 8-bit axes, reaction lag) or `ideal` (the task
    /// controller's commands themselves).
    #[arg(long, default_value = "bomi")]
    pub operator: String,
    /// The interface under test, written by `bomi fit` for this robot (required for
    /// --operator bomi).
    #[arg(long, value_name = "mapping.json")]
    pub mapping: Option<PathBuf>,
    /// Participant id (1, 2, …): the same person as `bomi synth --participant`.
    #[arg(long, default_value_t = 1)]
    pub participant: u32,
    /// Seed of the cohort the participant belongs to (as in `bomi synth`).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Seed of the first trial's noise; trial k uses this + k.
    #[arg(long, default_value_t = 0)]
    pub trial_seed: u64,
    /// Number of trials.
    #[arg(long, default_value_t = 5)]
    pub trials: u32,
    /// Time limit of each trial, seconds (default: the course's).
    #[arg(long, value_name = "SECONDS")]
    pub max_time: Option<f64>,
    /// Simulation and motion-capture rate, Hz.
    #[arg(long, default_value_t = 100.0)]
    pub rate: f64,
    /// Write every trial's metrics as JSON to this file.
    #[arg(long, value_name = "FILE.json")]
    pub json: Option<PathBuf>,
    /// Write the trajectories (one row per frame: trial, time, pose, commands, wanted
    /// commands, target) to this table (.tsv or .csv).
    #[arg(long, value_name = "FILE.tsv")]
    pub trajectory: Option<PathBuf>,
    /// Append every trial to this study's trials.tsv, as participant `sub-<ID>` (runs
    /// numbered on), condition the mapping's method (or `remote`, `ideal`).
    #[command(flatten)]
    pub target: crate::cmd::study::StudyTarget,
}

/// Arguments of `bomi run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// The body source: `synthetic://ID?robot=R&seed=S&rate=HZ` (a synthetic
    /// participant), `vmc://[ADDR]:39539` (VMC over OSC, e.g. SlimeVR),
    /// `natnet://HOST` (OptiTrack Motive), `vrpn://TRACKER@HOST[:3883]`,
    /// `ros2://TOPIC` (PoseStamped, feature `ros2`), or `replay://FILE?speed=1` (a
    /// recording or motion-capture file). Options of each: docs/live.md.
    #[arg(long, value_name = "SPEC")]
    pub source: String,
    /// The interface, written by `bomi fit`.
    #[arg(long, value_name = "mapping.json")]
    pub mapping: PathBuf,
    /// Where commands go: `stdout://`, `udp://HOST:PORT?format=json|binary`,
    /// `sim://ROBOT?task=gates|peg` (the simulator), or a real robot, which needs --arm:
    /// `mavlink://udpout:HOST:PORT?mode=manual|velocity`, `ros2://TOPIC?type=twist`
    /// (feature `ros2`), `crazyflie://URI` (feature `crazyflie`).
    #[arg(long, value_name = "SPEC")]
    pub sink: String,
    /// Built-in robot profile (default: the one whose DoFs are the mapping's).
    #[arg(long, conflicts_with = "robot_file")]
    pub robot: Option<String>,
    /// A robot profile in TOML.
    #[arg(long, value_name = "FILE.toml")]
    pub robot_file: Option<PathBuf>,
    /// Arm a real-robot sink: the operator's confirmation that commands may fly it.
    #[arg(long)]
    pub arm: bool,
    /// Stop after this many seconds (default: until Ctrl-C).
    #[arg(long, value_name = "SECONDS")]
    pub duration: Option<f64>,
    /// Least command rate, Hz: without frames for 1/rate s, a hold or failsafe command
    /// is sent anyway.
    #[arg(long, default_value_t = 50.0, value_name = "HZ")]
    pub rate: f64,
    /// Length of the calibration at start, seconds (the participant at rest).
    #[arg(long, default_value_t = 1.0, value_name = "SECONDS")]
    pub calibration_s: f64,
    /// Record the session (body frames, commands, states, phases, events) to this MCAP
    /// file; it must not exist.
    #[arg(long, value_name = "FILE.mcap")]
    pub record: Option<PathBuf>,
    /// Deadzone around the neutral command: one value for every DoF, or per DoF as
    /// `roll=0.1,pitch=0.05` (DoF units).
    #[arg(long, value_name = "VALUE|DOF=VALUE,…")]
    pub deadzone: Option<String>,
    /// Gain after the deadzone: one value, or per DoF as `roll=1.5,pitch=1`.
    #[arg(long, value_name = "VALUE|DOF=VALUE,…")]
    pub gain: Option<String>,
    /// Rate limit, DoF units per second: one value, or per DoF; `off` removes it
    /// (default: twice each DoF's range per second).
    #[arg(long, value_name = "VALUE|DOF=VALUE,…")]
    pub rate_limit: Option<String>,
    /// Smooth the commands with a One-Euro filter of this minimum cutoff (Hz) and speed
    /// coefficient β, e.g. `1.0,0.007`.
    #[arg(long, value_name = "MINCUTOFF,BETA")]
    pub one_euro: Option<String>,
    /// Fail safe when no valid frame came for this long, milliseconds.
    #[arg(long, default_value_t = 100.0, value_name = "MS")]
    pub stale_ms: f64,
    /// Print the live status line (input rate, latency, state, commands, dropped) on
    /// stderr even when it is not a terminal.
    #[arg(long)]
    pub status: bool,
}
