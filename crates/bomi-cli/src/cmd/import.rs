//! `bomi import`: a motion-capture file aligned with an imitation protocol, as a recording.

use anyhow::{Context, Result};
use bomi_core::body::{Representation, Segment, ALL_SEGMENTS};
use bomi_core::protocol::Protocol;
use bomi_core::robot::RobotProfile;
use bomi_io::bids::read_motion_file;
use bomi_io::recording::{
    from_take, missing_segments, suggested_map, write_recording, WriterOptions,
};
use bomi_io::segments::read_segment_map;

use crate::args::ImportArgs;
use crate::exit::BadInput;

/// Reads a protocol JSON file, naming it on failure.
pub fn read_protocol(path: &std::path::Path) -> Result<Protocol> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("reading the protocol {}", path.display()))?;
    Protocol::from_json(&text).with_context(|| format!("protocol {}", path.display()))
}

/// The segment names, for messages.
fn segment_list() -> String {
    ALL_SEGMENTS.map(|s| s.name()).join(", ")
}

/// Imports, checks the segments, and writes the recording.
pub fn run(args: ImportArgs) -> Result<()> {
    let study = args.target.open()?;
    let study_participant = match (&study, &args.participant) {
        (None, _) => None,
        (Some(_), Some(p)) => Some(
            bomi_io::study::participant_id(p)
                .map_err(|e| BadInput(format!("--participant: {e}")))?,
        ),
        (Some(_), None) => {
            return Err(BadInput(
                "--study needs --participant (the id the recording belongs to, e.g. sub-01)".into(),
            )
            .into())
        }
    };
    let take = read_motion_file(&args.file)?;
    let protocol = read_protocol(&args.protocol)?;
    if !args.offset.is_finite() {
        return Err(BadInput(format!("--offset {}: not a number of seconds", args.offset)).into());
    }
    let map = match &args.segments {
        Some(p) => read_segment_map(p)?,
        None => {
            let (map, how) = suggested_map(&take);
            eprintln!("no --segments given: using the suggested segment map ({how}):");
            for (name, seg) in map.iter() {
                eprintln!("  \"{name}\" = \"{seg}\"");
            }
            map
        }
    };
    let required = Representation::TorsoHands.required_segments();
    let missing = missing_segments(&take, &map, required);
    if !missing.is_empty() {
        let which: Vec<String> = missing
            .iter()
            .map(|(s, why)| format!("{s} ({why})"))
            .collect();
        let bodies: Vec<String> = take
            .bodies
            .iter()
            .map(|b| format!("\"{}\"", b.name))
            .collect();
        return Err(BadInput(format!(
            "{}: required segment(s) missing: {}. The file's rigid bodies are: {}. Write a \
             segment map, a TOML file with one line per body, e.g. `{} = \"torso\"` (segments: {}), \
             and pass it with --segments map.toml (`bomi inspect {} --segments-out map.toml` \
             writes the suggestion to start from)",
            args.file.display(),
            which.join(", "),
            if bodies.is_empty() { "none".to_string() } else { bodies.join(", ") },
            bodies.first().map_or("\"Rigid Body 1\"", |s| s.as_str()),
            segment_list(),
            args.file.display()
        ))
        .into());
    }
    let full: Vec<String> =
        missing_segments(&take, &map, Representation::FullAngles.required_segments())
            .iter()
            .map(|(s, _)| s.name().to_string())
            .collect();
    if !full.is_empty() {
        eprintln!(
            "note: segment(s) {} are missing, so only the torso-hands representation can be used",
            full.join(", ")
        );
    }
    let robot = match (&args.robot, &args.robot_file) {
        (_, Some(path)) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("reading robot profile {}", path.display()))?;
            Some(
                RobotProfile::from_toml_str(&text)
                    .with_context(|| format!("robot profile {}", path.display()))?,
            )
        }
        (Some(name), None) => Some(RobotProfile::builtin(name)?),
        (None, None) => RobotProfile::builtin(&protocol.robot).ok(),
    };
    if let Some(r) = &robot {
        if r.dof_names() != protocol.dofs {
            return Err(BadInput(format!(
                "robot `{}` has DoFs [{}] but the protocol {} has [{}]",
                r.name,
                r.dof_names().join(", "),
                args.protocol.display(),
                protocol.dofs.join(", ")
            ))
            .into());
        }
    }
    let mut rec = from_take(&take, &map, Some(&protocol), args.offset);
    let robot_name = robot
        .as_ref()
        .map_or_else(|| protocol.robot.clone(), |r| r.name.clone());
    rec.meta.robot = robot;
    rec.meta.participant = study_participant
        .clone()
        .or_else(|| args.participant.clone());
    let inside = rec.commands.len();
    let mut outputs = vec![];
    if let (Some((study, session)), Some(id)) = (&study, &study_participant) {
        rec.meta.session = Some(session.clone());
        outputs.push(study.recording_path(id, session, &robot_name)?);
    }
    outputs.extend(args.out.clone());
    let mut written = None;
    for out in &outputs {
        written = Some(write_recording(out, &rec, &WriterOptions::offline())?);
    }
    let written = written.expect("--out or --study gives an output");
    let shown: Vec<String> = outputs.iter().map(|p| p.display().to_string()).collect();
    let valid = |seg: Segment| {
        rec.frames
            .iter()
            .filter(|f| f.frame.get(seg).is_some())
            .count()
    };
    println!(
        "{}: {} frames at {} Hz ({:.2} s), {} inside the protocol ({:.1} s, offset {} s); torso valid in {}, hands in {}/{} → {} ({} chunks)",
        args.file.display(),
        rec.frames.len(),
        take.rate_hz,
        take.duration(),
        inside,
        protocol.duration(),
        args.offset,
        valid(Segment::Torso),
        valid(Segment::LeftHand),
        valid(Segment::RightHand),
        shown.join(" and "),
        written.chunks
    );
    if inside < rec.frames.len() / 2 {
        eprintln!(
            "note: only {inside} of {} frames fall inside the protocol's {:.1} s: check --offset",
            rec.frames.len(),
            protocol.duration()
        );
    }
    Ok(())
}
