//! The demo pipeline: a seeded synthetic cohort imitating several robots, through both
//! representations, gimbal-lock analysis and every method, clean and noisy — the records
//! that `bomi demo` reports — and, per participant and robot, the closed loop: one trial
//! of the robot's default task through the BoMI with the reduced synergy, the full
//! synergy and least squares fitted on the `torso-hands` dataset, and one with the remote
//! controller; and synthetic questionnaire answers about those trials
//! ([`crate::questionnaire`]).
//!
//! [`run_with`] hands each participant × robot's recording and fitted mappings to a
//! callback as soon as they are done, so that a caller can store them (`bomi demo` writes
//! them into a study folder) without the demo keeping every recording in memory.

use rayon::prelude::*;

use bomi_core::analysis::{
    dataset_record, DatasetRecord, QuestionnaireRecord, RecordSettings, TrialRecord,
    DEFAULT_REDUCED_K,
};
use bomi_core::body::Representation;
use bomi_core::eval::EvalConfig;
use bomi_core::gimbal::GimbalParams;
use bomi_core::mapping::Mapping;
use bomi_core::method::{LeastSquaresParams, Method, MethodOptions, MethodSpec, METHOD_NAMES};
use bomi_core::protocol::ProtocolParams;
use bomi_core::rng::Rng;
use bomi_core::robot::{RobotProfile, BUILTIN_ROBOTS};
use bomi_core::{CoreError, Result};

use crate::cohort::{robot_stream, Cohort, Participant, SyntheticRecording};
use crate::operator::OperatorKind;
use crate::robot::RobotKind;
use crate::task::{GateRule, Task, TaskKind, TaskMetrics};
use crate::trial::{run_trial_with, TrialOptions, TrialResult};

/// Stream id of the demo's trial seeds ("DTRI").
const STREAM_DEMO_TRIAL: u64 = 0x4454_5249;

/// The default cap on a demo trial, s: below the courses' limits (150 s for the gates,
/// 240 s for the peg) to keep the default demo's wall time down; slower trials count as
/// not completed, with the cap as their time score.
pub const DEMO_TRIAL_MAX_S: f64 = 120.0;

/// What the demo runs.
#[derive(Debug, Clone)]
pub struct DemoConfig {
    /// Number of participants (ids 1..=n).
    pub participants: u32,
    /// Seed of the cohort.
    pub seed: u64,
    /// The robots every participant imitates.
    pub robots: Vec<RobotProfile>,
    /// The representations every recording is turned into.
    pub representations: Vec<Representation>,
    /// The imitation protocol's timing.
    pub protocol: ProtocolParams,
    /// Motion-capture frame rate, Hz.
    pub rate_hz: f64,
    /// The methods compared.
    pub methods: Vec<MethodSpec>,
    /// Cross-validation and noise.
    pub eval: EvalConfig,
    /// Gimbal-lock thresholds.
    pub gimbal: GimbalParams,
    /// Whether to run the closed-loop trials (see the module docs).
    pub trials: bool,
    /// The longest a trial may run, s; `None` uses the course's time limit.
    pub trial_max_time_s: Option<f64>,
}

/// The session id of the demo's recordings, trials and answers.
pub const DEMO_SESSION: &str = "ses-01";

/// What [`run_with`] hands its callback for one participant and robot.
pub struct JobOutput<'a> {
    /// The participant id (`sub-01`).
    pub id: &'a str,
    /// The robot.
    pub robot: &'a RobotProfile,
    /// The recording of the imitation.
    pub recording: &'a SyntheticRecording,
    /// The records of the recording, one per representation.
    pub datasets: &'a [DatasetRecord],
    /// The mappings the trials used (`torso-hands`: synergy-reduced, synergy,
    /// least-squares), each with its representation; empty without trials.
    pub mappings: Vec<(&'static str, &'a Mapping)>,
}

/// What the demo gives.
#[derive(Debug, Clone, PartialEq)]
pub struct DemoResults {
    /// One record per participant × robot × representation.
    pub datasets: Vec<DatasetRecord>,
    /// One record per participant × robot × condition (empty without trials), in
    /// participant, robot, [`TRIAL_CONDITIONS`](bomi_core::analysis::TRIAL_CONDITIONS)
    /// order.
    pub trials: Vec<TrialRecord>,
    /// The synthetic questionnaire answers about the trials (session [`DEMO_SESSION`]):
    /// per participant and robot, a NASA-TLX answer per condition, then the preference.
    pub questionnaires: Vec<QuestionnaireRecord>,
}

impl Default for DemoConfig {
    /// 10 participants × the four built-in robots × both representations × every method,
    /// leave-one-repetition-out, clean and with 1 cm / 1° noise, at 100 Hz; with the
    /// closed-loop trials, each capped at [`DEMO_TRIAL_MAX_S`] simulated seconds.
    fn default() -> Self {
        DemoConfig {
            participants: 10,
            seed: 0,
            robots: BUILTIN_ROBOTS
                .iter()
                .map(|n| RobotProfile::builtin(n).expect("built-in robots exist"))
                .collect(),
            representations: Representation::ALL.to_vec(),
            protocol: ProtocolParams::default(),
            rate_hz: 100.0,
            methods: METHOD_NAMES
                .iter()
                .map(|n| MethodSpec::from_name(n, MethodOptions::default()).expect("known"))
                .collect(),
            eval: EvalConfig::default(),
            gimbal: GimbalParams::default(),
            trials: true,
            trial_max_time_s: Some(DEMO_TRIAL_MAX_S),
        }
    }
}

/// Runs the cohort through the pipeline, in parallel over participants and robots.
/// `on_recording` is called once per (participant, robot) when its records are done,
/// from whichever thread finished it (for a progress bar). The records come back in
/// participant, robot, representation (or condition) order whatever the scheduling.
///
/// The trials reuse the synergies fitted for the dataset records (and fit least squares)
/// on the `torso-hands` dataset, built from the recording when `representations` lacks
/// it. All of one participant's trials with one robot share one seed, drawn from the
/// cohort seed, the participant and the robot, so the conditions meet the same noise.
pub fn run(config: &DemoConfig, on_recording: &(dyn Fn() + Sync)) -> Result<DemoResults> {
    run_with(config, &|_| {
        on_recording();
        Ok(())
    })
}

/// [`run`], handing each participant × robot's recording, records and mappings to
/// `on_job` when they are done (from whichever thread finished them); an error of
/// `on_job` stops the demo.
pub fn run_with(
    config: &DemoConfig,
    on_job: &(dyn Fn(&JobOutput) -> Result<()> + Sync),
) -> Result<DemoResults> {
    if config.participants == 0 || config.robots.is_empty() || config.representations.is_empty() {
        return Err(CoreError::InvalidParameter(
            "the demo needs at least one participant, robot and representation".into(),
        ));
    }
    let cohort = Cohort::new(config.participants, config.seed);
    let jobs: Vec<(usize, usize)> = (0..cohort.len())
        .flat_map(|p| (0..config.robots.len()).map(move |r| (p, r)))
        .collect();
    let per_job: Vec<(
        Vec<DatasetRecord>,
        Vec<TrialRecord>,
        Vec<QuestionnaireRecord>,
    )> = jobs
        .par_iter()
        .map(|&(p, r)| {
            let participant = &cohort.participants[p];
            let robot = &config.robots[r];
            let id = format!("sub-{:02}", participant.id);
            job(config, participant, robot, &id, on_job)
                .map_err(|e| CoreError::InvalidData(format!("{id}, robot {}: {e}", robot.name)))
        })
        .collect::<Result<_>>()?;
    let mut results = DemoResults {
        datasets: vec![],
        trials: vec![],
        questionnaires: vec![],
    };
    for (d, t, q) in per_job {
        results.datasets.extend(d);
        results.trials.extend(t);
        results.questionnaires.extend(q);
    }
    Ok(results)
}

/// The record settings of the demo's configuration.
fn record_settings(config: &DemoConfig) -> RecordSettings {
    RecordSettings {
        methods: config.methods.clone(),
        eval: config.eval.clone(),
        gimbal: config.gimbal,
        reduced_k: DEFAULT_REDUCED_K,
    }
}

/// One participant with one robot's results.
type JobResult = (
    Vec<DatasetRecord>,
    Vec<TrialRecord>,
    Vec<QuestionnaireRecord>,
);

/// One participant with one robot: the dataset records, the trials and the answers.
fn job(
    config: &DemoConfig,
    participant: &Participant,
    robot: &RobotProfile,
    id: &str,
    on_job: &(dyn Fn(&JobOutput) -> Result<()> + Sync),
) -> Result<JobResult> {
    let recording = participant.record(robot, config.protocol, config.rate_hz)?;
    let settings = record_settings(config);
    let mut datasets = Vec::with_capacity(config.representations.len());
    // The torso-hands synergy mappings, kept for the trials.
    let mut torso_hands: Option<(bomi_core::dataset::Dataset, Mapping, Mapping)> = None;
    for &rep in &config.representations {
        let ds = recording.to_dataset(rep)?;
        let fitted = dataset_record(id, &robot.name, rep, &ds, &settings)?;
        datasets.push(fitted.record);
        if config.trials && rep == Representation::TorsoHands {
            torso_hands = Some((ds, fitted.reduced, fitted.full));
        }
    }
    if !config.trials {
        on_job(&JobOutput {
            id,
            robot,
            recording: &recording,
            datasets: &datasets,
            mappings: vec![],
        })?;
        return Ok((datasets, vec![], vec![]));
    }
    let (ds, reduced, full) = match torso_hands {
        Some(t) => t,
        None => {
            let ds = recording.to_dataset(Representation::TorsoHands)?;
            let fitted =
                dataset_record(id, &robot.name, Representation::TorsoHands, &ds, &settings)?;
            (ds, fitted.reduced, fitted.full)
        }
    };
    let least_squares = LeastSquaresParams.fit(&ds)?;
    on_job(&JobOutput {
        id,
        robot,
        recording: &recording,
        datasets: &datasets,
        mappings: vec![
            ("torso-hands", &reduced),
            ("torso-hands", &full),
            ("torso-hands", &least_squares),
        ],
    })?;
    let kind = RobotKind::of(robot)?;
    let task = Task::builtin(TaskKind::for_robot(kind), kind, robot.dim() == 3)?;
    let stream = robot_stream(robot);
    let seed = Rng::new(config.seed)
        .fork(STREAM_DEMO_TRIAL)
        .fork(participant.id as u64)
        .fork(stream)
        .next_u64();
    let options = TrialOptions {
        max_time_s: config.trial_max_time_s,
        record_trajectory: false,
        ..TrialOptions::default()
    };
    let conditions: [(&str, OperatorKind, Option<&Mapping>); 4] = [
        ("synergy-reduced", OperatorKind::Bomi, Some(&reduced)),
        ("synergy", OperatorKind::Bomi, Some(&full)),
        ("least-squares", OperatorKind::Bomi, Some(&least_squares)),
        ("remote", OperatorKind::Remote, None),
    ];
    let trials = conditions
        .iter()
        .map(|&(condition, op, mapping)| {
            let r = run_trial_with(robot, &task, op, mapping, participant, seed, &options)?;
            Ok(trial_record(id, condition, &r))
        })
        .collect::<Result<Vec<_>>>()?;
    let refs: Vec<&TrialRecord> = trials.iter().collect();
    let answers =
        crate::questionnaire::answers(config.seed, participant.id, stream, DEMO_SESSION, &refs)?;
    Ok((datasets, trials, answers))
}

/// The record of one trial: its main metric as [`TrialRecord::score`] defines it.
pub fn trial_record(participant: &str, condition: &str, r: &TrialResult) -> TrialRecord {
    let s = &r.summary;
    record_of(participant, &s.robot, condition, &s.metrics, s.duration_s)
}

/// The record of a trial of `robot` from its task metrics and the time it ran
/// (`time_s`), with its main metric as [`TrialRecord::score`] defines it: for the
/// first-crossing gates (fixed-wing) the mean distance from the gate centres; else the
/// total time, or the time run when the task was not completed.
pub fn record_of(
    participant: &str,
    robot: &str,
    condition: &str,
    metrics: &TaskMetrics,
    time_s: f64,
) -> TrialRecord {
    let (score, score_name, hits, targets, task) = match metrics {
        TaskMetrics::Gates(m) => match m.rule {
            GateRule::FirstCrossing => (
                m.mean_distance_m,
                "mean distance to gate centre (m)",
                m.hits,
                m.gates.len(),
                TaskKind::Gates,
            ),
            GateRule::PassInside => (
                Some(m.total_time_s.unwrap_or(time_s)),
                "total time (s)",
                m.hits,
                m.gates.len(),
                TaskKind::Gates,
            ),
        },
        TaskMetrics::Peg(m) => (
            Some(m.total_time_s.unwrap_or(time_s)),
            "total time (s)",
            m.completed,
            m.holes.len(),
            TaskKind::Peg,
        ),
    };
    TrialRecord {
        participant: participant.to_string(),
        robot: robot.to_string(),
        condition: condition.to_string(),
        task: task.name().to_string(),
        completed: metrics.completed(),
        score,
        score_name: score_name.to_string(),
        hits,
        targets,
        time_s,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_small_demo_is_complete_and_deterministic() {
        let config = DemoConfig {
            participants: 2,
            robots: vec![RobotProfile::builtin("fixed-wing-2").unwrap()],
            methods: ["synergy", "least-squares"]
                .iter()
                .map(|n| MethodSpec::from_name(n, MethodOptions::default()).unwrap())
                .collect(),
            trial_max_time_s: Some(20.0),
            ..DemoConfig::default()
        };
        let calls = std::sync::atomic::AtomicUsize::new(0);
        let out = run(&config, &|| {
            calls.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        })
        .unwrap();
        assert_eq!(calls.into_inner(), 2);
        let a = &out.datasets;
        assert_eq!(a.len(), 2 * 2);
        assert_eq!(a[0].participant, "sub-01");
        assert_eq!(a[0].cells.len(), 2);
        assert!(a.iter().all(|r| r.cells.iter().all(|c| c.noisy.is_some())));
        // One trial per participant and condition, in condition order, within the cap.
        let t = &out.trials;
        assert_eq!(t.len(), 2 * 4);
        let conditions: Vec<&str> = t[..4].iter().map(|r| r.condition.as_str()).collect();
        assert_eq!(conditions, bomi_core::analysis::TRIAL_CONDITIONS);
        assert!(t
            .iter()
            .all(|r| r.task == "gates" && r.time_s <= 20.0 + 1e-9));
        assert!(t.iter().all(|r| r.score_name.starts_with("mean distance")));
        assert_eq!(t[4].participant, "sub-02");
        let b = run(&config, &|| {}).unwrap();
        assert_eq!(out, b);
        let none = run(
            &DemoConfig {
                trials: false,
                participants: 1,
                ..config
            },
            &|| {},
        )
        .unwrap();
        assert!(none.trials.is_empty() && none.questionnaires.is_empty());
        // Per participant: a TLX answer per condition and one preference.
        assert_eq!(out.questionnaires.len(), 2 * 5);
        assert_eq!(out.questionnaires[4].answer.name(), "preference");
        assert_eq!(none.datasets[..], b.datasets[..2]);
    }
}
