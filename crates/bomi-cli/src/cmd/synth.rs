//! `bomi synth`: one synthetic participant's recording of the imitation protocol.

use std::path::{Path, PathBuf};

use anyhow::Result;
use bomi_core::body::Representation;
use bomi_sim::Participant;

use super::{load_robot, write_file};
use crate::args::SynthArgs;
use crate::exit::BadInput;

/// `<stem><suffix>` beside `path`.
fn beside(path: &Path, suffix: &str) -> PathBuf {
    let stem = path
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("recording");
    path.with_file_name(format!("{stem}{suffix}"))
}

/// Records the participant and writes the feature table, the raw poses and the truth.
pub fn run(args: SynthArgs) -> Result<()> {
    let robot = load_robot(&args.robot)?;
    let representation = Representation::parse(&args.representation)?;
    if args.participant == 0 {
        return Err(BadInput("--participant: ids start at 1".into()).into());
    }
    let params = args.timing.params();
    let study = args.target.open()?;
    let participant = Participant::new(args.participant, args.seed);
    let recording = participant.record(&robot, params, args.rate)?;
    if let Some((study, session)) = &study {
        let id = format!("sub-{:02}", args.participant);
        let path = study.recording_path(&id, session, &robot.name)?;
        write_mcap(&path, &id, &args, &participant, &recording)?;
    }
    let Some(out) = &args.out else {
        return Ok(());
    };
    if super::inspect::is_recording(out) {
        let label = args.participant.to_string();
        return write_mcap(out, &label, &args, &participant, &recording);
    }
    let ds = recording.to_dataset(representation)?;
    bomi_io::table::write_dataset(out, &ds)?;
    let ext = out.extension().and_then(|e| e.to_str()).unwrap_or("tsv");
    let poses = beside(out, &format!("_poses.{ext}"));
    bomi_io::poses::write_poses(&poses, &recording.frames)?;
    let truth = beside(out, "_truth.json");
    write_file(&truth, &participant.to_json())?;
    println!(
        "participant {} (seed {}) imitating {}: {} frames at {} Hz, {} samples × {} features ({}) → {}",
        args.participant,
        args.seed,
        robot.name,
        recording.len(),
        args.rate,
        ds.len(),
        ds.n_features(),
        representation.name(),
        out.display()
    );
    println!(
        "raw poses → {}\nground truth → {}",
        poses.display(),
        truth.display()
    );
    Ok(())
}

/// A synthetic session as a recording: frames, the protocol's commands and phases at
/// every frame, and metadata (the participant stored as `label`, `seed` the cohort's).
pub fn synthetic_recording(
    label: &str,
    seed: u64,
    recording: &bomi_sim::SyntheticRecording,
) -> bomi_io::recording::Recording {
    use bomi_io::recording::{Command, PhaseMark, RecordedFrame, Recording, RecordingMeta};
    let dofs = recording.robot.dof_names();
    let d = dofs.len();
    let meta = RecordingMeta {
        participant: Some(label.to_string()),
        robot: Some(recording.robot.clone()),
        source: Some(format!(
            "synthetic: bomi-sim participant {} of cohort seed {seed}, session {}",
            recording.participant, recording.session
        )),
        protocol: Some(recording.protocol.clone()),
        protocol_offset_s: 0.0,
        rate_hz: Some(recording.rate_hz),
        ..RecordingMeta::starting_now()
    };
    Recording {
        meta,
        frames: recording
            .frames
            .iter()
            .cloned()
            .map(RecordedFrame::new)
            .collect(),
        commands: recording
            .frames
            .iter()
            .zip(recording.commands.chunks_exact(d))
            .map(|(f, u)| Command {
                time: f.time,
                values: u.to_vec(),
            })
            .collect(),
        phases: recording
            .frames
            .iter()
            .zip(recording.phases.iter().zip(&recording.reps))
            .map(|(f, (p, &rep))| PhaseMark {
                time: f.time,
                label: p.label(&dofs),
                rep,
            })
            .collect(),
        dofs,
        events: Vec::new(),
    }
}

/// `bomi synth --out x.mcap` (or `--study`): the synthetic session as a recording at
/// `path` (the participant stored as `label`), and the ground truth beside it.
fn write_mcap(
    path: &Path,
    label: &str,
    args: &SynthArgs,
    participant: &Participant,
    recording: &bomi_sim::SyntheticRecording,
) -> Result<()> {
    use bomi_io::recording::{write_recording, WriterOptions};
    let rec = synthetic_recording(label, args.seed, recording);
    let written = write_recording(path, &rec, &WriterOptions::offline())?;
    let truth = beside(path, "_truth.json");
    write_file(&truth, &participant.to_json())?;
    println!(
        "participant {} (seed {}) imitating {}: {} frames at {} Hz → recording {} ({} chunks)\nground truth → {}",
        args.participant,
        args.seed,
        recording.robot.name,
        recording.len(),
        args.rate,
        path.display(),
        written.chunks,
        truth.display()
    );
    Ok(())
}
