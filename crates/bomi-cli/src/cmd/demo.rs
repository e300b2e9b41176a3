//! `bomi demo`: the embedded default — a synthetic cohort through the whole pipeline,
//! written as a study folder (recordings, evaluations, mappings, trials, synthetic
//! questionnaires) and reported through the same code as `bomi report`.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};
use bomi_core::eval::{CvScheme, EvalConfig, NoiseSpec};
use bomi_core::method::{MethodOptions, MethodSpec};
use bomi_core::robot::RobotProfile;
use bomi_io::recording::{write_recording, WriterOptions};
use bomi_io::report::ReportText;
use bomi_io::study::{Evaluation, Study};
use bomi_sim::demo::{run_with, DemoConfig, JobOutput, DEMO_SESSION};
use indicatif::{ProgressBar, ProgressStyle};

use crate::args::DemoArgs;
use crate::exit::BadInput;

/// A fresh study folder for the demo: the default one inside the report folder is
/// replaced; a folder given with --study must be new or empty.
fn fresh_study(args: &DemoArgs) -> Result<Study> {
    let (dir, owned): (PathBuf, bool) = match &args.study {
        Some(d) => (d.clone(), false),
        None => (args.out.join("study"), true),
    };
    let non_empty = std::fs::read_dir(&dir).is_ok_and(|mut d| d.next().is_some());
    if non_empty {
        if !owned {
            return Err(BadInput(format!(
                "--study {}: the folder is not empty; the demo writes a new study, so give a new or empty folder",
                dir.display()
            ))
            .into());
        }
        std::fs::remove_dir_all(&dir)
            .with_context(|| format!("replacing the demo's study folder {}", dir.display()))?;
    }
    Ok(Study::create(&dir)?)
}

/// Stores one participant × robot: the recording (when `with_recording`), its
/// evaluations and the mappings.
fn store(study: &Study, seed: u64, job: &JobOutput, with_recording: bool) -> Result<()> {
    let name = if with_recording {
        let path = study.recording_path(job.id, DEMO_SESSION, &job.robot.name)?;
        let rec = super::synth::synthetic_recording(job.id, seed, job.recording);
        write_recording(&path, &rec, &WriterOptions::offline())?;
        path.file_name().map(|n| n.to_string_lossy().into_owned())
    } else {
        None
    };
    for record in job.datasets {
        study.write_evaluation(
            DEMO_SESSION,
            &Evaluation {
                recording: name.clone(),
                record: record.clone(),
            },
        )?;
    }
    for (rep, mapping) in &job.mappings {
        let path =
            study.mapping_path(job.id, DEMO_SESSION, &job.robot.name, rep, &mapping.method)?;
        super::write_file(&path, &mapping.to_json())?;
    }
    Ok(())
}

/// Writes the trials and questionnaire answers, in the demo's order.
fn append_results(study: &Study, results: &bomi_sim::demo::DemoResults) -> Result<()> {
    for t in &results.trials {
        study.append_trial(t, DEMO_SESSION)?;
    }
    for q in &results.questionnaires {
        study.append_questionnaire(q)?;
    }
    Ok(())
}

/// Runs the cohort into a study folder, prints the table and writes the report folder.
pub fn run(args: DemoArgs) -> Result<()> {
    let robots = args
        .robots
        .split(',')
        .map(|r| RobotProfile::builtin(r.trim()))
        .collect::<Result<Vec<_>, _>>()?;
    let config = DemoConfig {
        participants: args.participants,
        seed: args.seed,
        robots,
        methods: MethodSpec::parse_list(&args.methods, MethodOptions::default())?,
        eval: EvalConfig {
            scheme: CvScheme::Auto,
            noise: NoiseSpec::parse(&args.noise).context("--noise")?,
            seed: args.seed,
        },
        trials: !args.no_trials,
        ..DemoConfig::default()
    };
    let jobs = u64::from(config.participants) * config.robots.len() as u64;
    let bar = ProgressBar::new(jobs).with_style(
        ProgressStyle::with_template(
            "{spinner} {msg} [{bar:30}] {pos}/{len} recordings ({elapsed})",
        )
        .expect("the template is valid")
        .progress_chars("=> "),
    );
    bar.set_message(if config.trials {
        "synthesising, fitting, cross-validating, flying"
    } else {
        "synthesising, fitting, cross-validating"
    });
    let start = Instant::now();
    let study = fresh_study(&args)?;
    for p in 1..=config.participants {
        study.add_participant(&format!("sub-{p:02}"))?;
    }
    let results = run_with(&config, &|job| {
        let with_recording = job.recording.participant <= args.recordings;
        let stored = store(&study, config.seed, job, with_recording)
            .map_err(|e| bomi_core::CoreError::InvalidData(format!("writing the study: {e:#}")));
        bar.inc(1);
        stored
    })?;
    append_results(&study, &results)?;
    bar.finish_and_clear();
    let elapsed = start.elapsed().as_secs_f64();
    let noise = match &config.eval.noise {
        Some(n) => format!(
            "{:.1} cm on positions, {:.1}° on angles, evaluation data only",
            n.linear_m * 100.0,
            n.angular_rad.to_degrees()
        ),
        None => "none".into(),
    };
    let text = ReportText {
        title: "bomi demo: personalised body-machine interfaces on a synthetic cohort".into(),
        subtitle: format!(
            "{} synthetic participants × {} robots, seed {}",
            config.participants,
            config.robots.len(),
            config.seed
        ),
        settings: vec![
            ("study folder".into(), study.root().display().to_string()),
            (
                "recordings stored".into(),
                format!("those of the first {} participant(s)", args.recordings.min(config.participants)),
            ),
            ("participants".into(), config.participants.to_string()),
            (
                "robots".into(),
                config.robots.iter().map(|r| r.name.clone()).collect::<Vec<_>>().join(", "),
            ),
            (
                "protocol".into(),
                format!(
                    "{} s manoeuvres, {} s rests, {} repetitions, {} Hz",
                    config.protocol.maneuver_s,
                    config.protocol.rest_s,
                    config.protocol.reps,
                    config.rate_hz
                ),
            ),
            ("cross-validation".into(), "leave-one-repetition-out".into()),
            ("noise".into(), noise),
            (
                "closed-loop trials".into(),
                if config.trials {
                    format!(
                    "one per participant, robot and condition (synergy-reduced, synergy, \
                     least-squares through the BoMI, remote), the robot's default course, \
                     at most {} s each",
                    config.trial_max_time_s.map_or("the course's limit".into(), |t| format!("{t}"))
                )
                } else {
                    "none (--no-trials)".into()
                },
            ),
            ("seed".into(), config.seed.to_string()),
            ("bomi version".into(), env!("CARGO_PKG_VERSION").into()),
            ("elapsed".into(), format!("{elapsed:.1} s")),
        ],
        notes: vec![
            "The participants are synthetic (bomi-sim): their strategies, noise and lags are drawn from published human-motor and motion-capture figures, never tuned for a method.".into(),
            "Teleoperation in silico: in the trials, the virtual participant drives the simulated robot through the BoMI or the remote controller.".into(),
            "The questionnaire answers are synthetic too: they follow each trial's outcome (a worse trial, higher NASA-TLX ratings) with noise, so that the report has answers to show; they say nothing about how people rate the interfaces.".into(),
        ],
    };
    super::report::write(&study, &args.out, None, text)?;
    println!(
        "cohort in {elapsed:.1} s; study folder: {}",
        study.root().display()
    );
    Ok(())
}
