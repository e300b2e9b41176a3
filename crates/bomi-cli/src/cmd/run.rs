//! `bomi run`: live teleoperation — a motion-capture source through a fitted mapping and
//! the safety shaper to a robot sink, optionally recorded. The loop itself is
//! `bomi_live::runner::run`; this file turns flags into its configuration, prints what
//! happens, and closes the recording.

use std::io::{IsTerminal, Write};

use anyhow::{bail, Context, Result};
use bomi_core::mapping::Mapping;
use bomi_core::robot::{RobotProfile, BUILTIN_ROBOTS};
use bomi_io::recording::RecordingMeta;
use bomi_live::recorder::{Recorder, DEFAULT_CAPACITY};
use bomi_live::runner::{self, RunConfig, RunEvent, RunSummary, Status};
use bomi_live::shaper::DofParam;
use bomi_live::{OneEuroConfig, Pipeline, ShaperConfig};

use crate::args::RunArgs;
use crate::exit::BadInput;

/// The status line's interval, s (about 4 Hz).
const STATUS_INTERVAL_S: f64 = 0.25;

/// The robot: `--robot-file`, `--robot`, or the built-in profile whose DoFs are the
/// mapping's (in order).
fn robot_for(args: &RunArgs, mapping: &Mapping) -> Result<RobotProfile> {
    if let Some(path) = &args.robot_file {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("reading robot profile {}", path.display()))?;
        return RobotProfile::from_toml_str(&text)
            .with_context(|| format!("robot profile {}", path.display()));
    }
    if let Some(name) = &args.robot {
        return Ok(RobotProfile::builtin(name)?);
    }
    for name in BUILTIN_ROBOTS {
        let p = RobotProfile::builtin(name)?;
        if p.dof_names() == mapping.dofs {
            return Ok(p);
        }
    }
    Err(BadInput(format!(
        "no built-in robot has the mapping's DoFs ({}); name it with --robot or --robot-file",
        mapping.dofs.join(", ")
    ))
    .into())
}

/// The shaper's configuration: the profile's defaults with the flags applied.
fn shaper_config(args: &RunArgs, robot: &RobotProfile) -> Result<ShaperConfig, BadInput> {
    let mut c = ShaperConfig::for_profile(robot);
    let names = robot.dof_names();
    for (flag, param, value) in [
        ("--deadzone", DofParam::Deadzone, &args.deadzone),
        ("--gain", DofParam::Gain, &args.gain),
        ("--rate-limit", DofParam::RateLimit, &args.rate_limit),
    ] {
        if let Some(v) = value {
            c.set_per_dof(param, v, &names)
                .map_err(|e| BadInput(format!("{flag} {v}: {e}")))?;
        }
    }
    if let Some(v) = &args.one_euro {
        c.one_euro =
            Some(OneEuroConfig::parse(v).map_err(|e| BadInput(format!("--one-euro {v}: {e}")))?);
    }
    if !(args.stale_ms.is_finite() && args.stale_ms > 0.0) {
        return Err(BadInput(format!(
            "--stale-ms {}: must be a positive number of milliseconds",
            args.stale_ms
        )));
    }
    c.stale_timeout = args.stale_ms / 1000.0;
    c.validate(robot.dim())
        .map_err(|e| BadInput(e.to_string()))?;
    Ok(c)
}

/// The recording's metadata: the robot, the source and sink, the mapping and shaper.
fn recording_meta(args: &RunArgs, robot: &RobotProfile, mapping: &Mapping) -> RecordingMeta {
    let mut meta = RecordingMeta {
        robot: Some(robot.clone()),
        source: Some(args.source.clone()),
        ..RecordingMeta::starting_now()
    };
    for (k, v) in [
        ("sink", args.sink.clone()),
        ("mapping", args.mapping.display().to_string()),
        ("mapping_method", mapping.method.clone()),
        ("armed_by_operator", args.arm.to_string()),
        ("stale_ms", args.stale_ms.to_string()),
    ] {
        meta.extra.insert(k.to_string(), v);
    }
    for (k, v) in [
        ("deadzone", &args.deadzone),
        ("gain", &args.gain),
        ("rate_limit", &args.rate_limit),
        ("one_euro", &args.one_euro),
    ] {
        if let Some(v) = v {
            meta.extra.insert(k.to_string(), v.clone());
        }
    }
    meta
}

/// One status line.
fn status_text(s: &Status) -> String {
    format!(
        "[{:8.2} s] {:7.1} Hz in · latency {:6.1} µs mean, {:7.1} µs max · {:<24} · {} commands · {} dropped · {} bad packets",
        s.t,
        s.input_hz,
        s.latency_mean.as_secs_f64() * 1e6,
        s.latency_max.as_secs_f64() * 1e6,
        s.state.to_string(),
        s.commands,
        s.recorder_dropped,
        s.bad_packets
    )
}

/// Runs `bomi run`.
pub fn run(args: RunArgs) -> Result<()> {
    let text = std::fs::read_to_string(&args.mapping)
        .with_context(|| format!("reading mapping {}", args.mapping.display()))?;
    let mapping =
        Mapping::from_json(&text).with_context(|| format!("mapping {}", args.mapping.display()))?;
    let robot = robot_for(&args, &mapping)?;
    let bad = |e: bomi_live::LiveError| anyhow::Error::new(BadInput(e.to_string()));
    let config = shaper_config(&args, &robot)?;
    let meta = recording_meta(&args, &robot, &mapping);
    let mut pipeline = Pipeline::new(mapping, &robot, config).map_err(bad)?;
    if args.duration.is_some_and(|d| !(d.is_finite() && d > 0.0)) {
        bail!(BadInput(
            "--duration must be a positive number of seconds".into()
        ));
    }
    let mut sink = bomi_live::sink::open(&args.sink, &robot).map_err(bad)?;
    let mut source = bomi_live::source::open(&args.source).map_err(bad)?;
    let recorder = match &args.record {
        Some(path) => Some(Recorder::create(path, &meta, DEFAULT_CAPACITY).map_err(bad)?),
        None => None,
    };
    let to_stderr = args.sink.trim_start().starts_with("stdout:");
    let terminal = std::io::stderr().is_terminal();
    let live_line = terminal && !to_stderr;
    // Everything but the status line goes to stdout (stderr when commands are on
    // stdout); on a terminal the status line is redrawn in place.
    let say = |line: String| {
        if live_line {
            eprint!("\r\x1b[2K");
        }
        if to_stderr {
            eprintln!("{line}");
        } else {
            println!("{line}");
        }
    };
    let real = sink.is_real_robot();
    say(format!("source: {}", source.describe()));
    say(format!(
        "sink:   {}{}",
        sink.describe(),
        if real { " — REAL ROBOT" } else { "" }
    ));
    say(format!(
        "robot:  {} ({}); representation {}",
        robot.name,
        robot.dof_names().join(", "),
        pipeline.representation()
    ));
    if let Some(r) = &recorder {
        say(format!("record: {}", r.path().display()));
    }
    if real && !args.arm {
        say("not armed: commands stay at the safe values (pass --arm to fly)".into());
    }
    say(format!(
        "calibrating for {} s: stay at rest",
        args.calibration_s
    ));
    bomi_live::signal::install();
    let status = args.status || (terminal && !to_stderr);
    let run_config = RunConfig {
        calibration_s: args.calibration_s,
        duration_s: args.duration,
        min_rate_hz: args.rate,
        arm: args.arm,
        status_interval_s: status.then_some(STATUS_INTERVAL_S),
    };
    let result = runner::run(
        source.as_mut(),
        sink.as_mut(),
        &mut pipeline,
        &run_config,
        recorder.as_ref(),
        |ev| {
            match ev {
            RunEvent::Calibrated { t, frames } => {
                say(format!("[{t:8.3} s] calibrated from {frames} frames"))
            }
            RunEvent::CalibrationFailed { t, message } => {
                say(format!("[{t:8.3} s] calibration failed ({message}); retrying"))
            }
            RunEvent::State { t, state } => say(format!("[{t:8.3} s] state: {state}")),
            RunEvent::ArmLost { t } => say(format!(
                "[{t:8.3} s] disarmed after a failsafe: stays disarmed (start a new session with --arm to fly again)"
            )),
            RunEvent::Status(s) => {
                let mut err = std::io::stderr().lock();
                let _ = if live_line {
                    write!(err, "\r\x1b[2K{}", status_text(&s))
                } else {
                    writeln!(err, "status {}", status_text(&s))
                };
                let _ = err.flush();
            }
        }
        },
    );
    if live_line {
        eprintln!();
    }
    // The recording is closed whatever happened to the session.
    let recorded = recorder.map(Recorder::finish);
    let summary = result.map_err(bad)?;
    say(summary_text(&summary));
    if let Some(m) = &summary.task {
        say(format!("task:   {}", m.summary()));
    }
    if let (Some(written), Some(path)) = (recorded, &args.record) {
        let w = written.map_err(bad)?;
        say(format!(
            "recorded {}: {} frames, {} commands, {} events, {} phases ({} chunks); {} items dropped",
            path.display(),
            w.frames,
            w.commands,
            w.events,
            w.phases,
            w.chunks,
            summary.recorder_dropped
        ));
    }
    Ok(())
}

fn summary_text(s: &RunSummary) -> String {
    let us = |d: std::time::Duration| d.as_secs_f64() * 1e6;
    format!(
        "summary: {:.2} s ({:.2} s armed), ended by {}; frames {} ({} invalid), ticks {}; \
         source packets {}, bad packets {}, bad messages {}, ignored {}; \
         commands sent {}, send errors {}; failsafe events {} ({} while armed); \
         arms {}, recorder dropped {}; latency p50 {:.1} µs, p99 {:.1} µs, max {:.1} µs",
        s.duration_s,
        s.armed_s,
        s.stop.name(),
        s.pipeline.frames,
        s.pipeline.invalid_frames,
        s.pipeline.ticks,
        s.source.packets,
        s.source.bad_packets,
        s.source.bad_messages,
        s.source.ignored_messages,
        s.sink.sent,
        s.sink.errors,
        s.shaper.failsafe_events,
        s.shaper.failsafe_while_armed,
        s.shaper.arms,
        s.recorder_dropped,
        us(s.latency.p50),
        us(s.latency.p99),
        us(s.latency.max)
    )
}
