//! `replay://`: a recording (and a motion-capture file through bomi-io's import path)
//! replayed at its pace divided by `speed`, keeping the recorded timestamps, the missing
//! segments and the protocol phases, and finishing at its end.

use std::path::Path;
use std::time::{Duration, Instant};

use bomi_core::body::{BodyFrame, Segment};
use bomi_core::robot::RobotProfile;
use bomi_io::bids::{write_bids_recording, BidsOptions};
use bomi_io::recording::{
    write_recording, PhaseMark, RecordedFrame, Recording, RecordingMeta, WriterOptions,
};
use bomi_live::source::synthetic::SyntheticSource;
use bomi_live::source::{self, Source, SourceFrame};
use bomi_live::spec::Spec;

/// 2 s of a synthetic participant at 100 Hz, the left hand missing in every tenth
/// frame, starting at t = 5 s; phases `rest` then `roll+` from t = 6 s.
fn recording() -> Recording {
    let spec = Spec::parse("synthetic://1?robot=fixed-wing-2&realtime=false").unwrap();
    let mut synth = SyntheticSource::from_spec(&spec).unwrap();
    let frames = (0..200)
        .map(|k| {
            let mut f = synth.next_frame(Duration::ZERO).unwrap().unwrap().frame;
            f.time = 5.0 + k as f64 / 100.0;
            if k % 10 == 3 {
                f.set(Segment::LeftHand, None);
            }
            RecordedFrame::new(f)
        })
        .collect();
    Recording {
        meta: RecordingMeta {
            robot: Some(RobotProfile::builtin("fixed-wing-2").unwrap()),
            rate_hz: Some(100.0),
            ..RecordingMeta::starting_now()
        },
        frames,
        phases: vec![
            PhaseMark {
                time: 5.0,
                label: "rest".into(),
                rep: 0,
            },
            PhaseMark {
                time: 6.0,
                label: "roll+".into(),
                rep: 0,
            },
        ],
        ..Recording::default()
    }
}

/// A replayed frame with the phase (label, repetition) the source reported with it.
type Replayed = (SourceFrame, Option<(String, u32)>);

/// Every frame of `src`, and the wall time it took.
fn drain(src: &mut dyn Source) -> (Vec<Replayed>, Duration) {
    let start = Instant::now();
    let mut out = Vec::new();
    while !src.finished() {
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "the replay never finished"
        );
        if let Some(f) = src.next_frame(Duration::from_millis(50)).unwrap() {
            let phase = src.phase().map(|(l, r)| (l.to_string(), r));
            out.push((f, phase));
        }
    }
    (out, start.elapsed())
}

fn write(dir: &Path, rec: &Recording) -> std::path::PathBuf {
    let path = dir.join("session.mcap");
    write_recording(&path, rec, &WriterOptions::offline()).unwrap();
    path
}

#[test]
fn replays_a_recording_faster_keeping_timestamps_gaps_and_phases() {
    let dir = tempfile::tempdir().unwrap();
    let rec = recording();
    let path = write(dir.path(), &rec);
    let mut src = source::open(&format!("replay://{}?speed=4", path.display())).unwrap();
    assert!(src.describe().contains("200 frames"), "{}", src.describe());
    let (frames, took) = drain(src.as_mut());
    // 1.99 s of recording at 4× takes about half a second.
    assert!(
        took >= Duration::from_millis(480) && took < Duration::from_millis(1500),
        "{took:?}"
    );
    assert_eq!(frames.len(), 200);
    for (k, ((f, phase), want)) in frames.iter().zip(&rec.frames).enumerate() {
        assert_eq!(f.source_time, Some(want.frame.time), "frame {k}");
        assert_eq!(f.frame.poses, want.frame.poses, "frame {k}");
        assert_eq!(f.frame.get(Segment::LeftHand).is_none(), k % 10 == 3);
        let label = if want.frame.time >= 6.0 {
            "roll+"
        } else {
            "rest"
        };
        assert_eq!(
            phase.as_ref().map(|(l, _)| l.as_str()),
            Some(label),
            "frame {k}"
        );
    }
    // Paced: the local times follow the recorded ones divided by the speed.
    let local = |k: usize| frames[k].0.frame.time - frames[0].0.frame.time;
    assert!((local(199) - 1.99 / 4.0).abs() < 0.1, "{}", local(199));
    assert_eq!(src.stats().frames, 200);
    // Finished: nothing more, and quickly.
    assert!(src.next_frame(Duration::from_millis(5)).unwrap().is_none());
}

#[test]
fn speed_zero_is_as_fast_as_asked_and_loop_starts_again() {
    let dir = tempfile::tempdir().unwrap();
    let path = write(dir.path(), &recording());
    let mut src = source::open(&format!("replay://{}?speed=0", path.display())).unwrap();
    let (frames, took) = drain(src.as_mut());
    assert_eq!(frames.len(), 200);
    assert!(took < Duration::from_millis(400), "{took:?}");
    let mut src = source::open(&format!("replay://{}?speed=0&loop=true", path.display())).unwrap();
    for _ in 0..450 {
        assert!(src.next_frame(Duration::ZERO).unwrap().is_some());
    }
    assert!(!src.finished());
    assert_eq!(src.stats().frames, 450);
}

#[test]
fn replays_a_motion_capture_file_through_the_import_path() {
    let dir = tempfile::tempdir().unwrap();
    let rec = recording();
    let files = write_bids_recording(dir.path(), &rec, &BidsOptions::default()).unwrap();
    let mut src = source::open(&format!("replay://{}?speed=0", files.motion.display())).unwrap();
    let (frames, _) = drain(src.as_mut());
    assert_eq!(frames.len(), 200);
    let hand = |f: &BodyFrame| f.get(Segment::RightHand).map(|p| p.position);
    for ((f, _), want) in frames.iter().zip(&rec.frames) {
        let (a, b) = (hand(&f.frame).unwrap(), hand(&want.frame).unwrap());
        assert!((a - b).norm() < 1e-9);
    }
    // The take's clock starts at 0; the source keeps it as the source timestamp.
    assert_eq!(frames[0].0.source_time, Some(0.0));
    assert!((frames[199].0.source_time.unwrap() - 1.99).abs() < 1e-9);
}

#[test]
fn bad_specs_and_files_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let path = write(dir.path(), &recording());
    let missing = dir.path().join("nope.mcap");
    let not_mcap = dir.path().join("junk.mcap");
    std::fs::write(&not_mcap, b"not an mcap file").unwrap();
    for (spec, needle) in [
        ("replay://".to_string(), "expected `replay://FILE`"),
        (format!("replay://{}", missing.display()), "nope.mcap"),
        (format!("replay://{}", not_mcap.display()), "junk.mcap"),
        (format!("replay://{}?speed=-1", path.display()), "speed"),
        (
            format!("replay://{}?speeed=2", path.display()),
            "unknown parameter `speeed`",
        ),
        (
            format!("replay://{}?segments=m.toml", path.display()),
            "not recordings",
        ),
        (format!("replay://{}?loop=maybe", path.display()), "loop"),
    ] {
        let e = source::open(&spec).err().expect(&spec).to_string();
        assert!(e.contains(needle), "{spec}: {e}");
    }
}
