//! Criterion benchmarks of writing a recording, per body frame.
//!
//! `cargo bench -p bomi-io --bench recording` — what a live session's recorder does per
//! body frame: one [`RecordingWriter::write_frame`] (every segment valid, so the
//! Foxglove transforms are written too) and one [`RecordingWriter::write_command`]
//! (four DoFs), with the [`WriterOptions`] a live recording uses (zstd chunks of one
//! second, `fsync` after each), frame times 1/240 s apart.
//!
//! * `recording/live-paced` — the cost on the recording thread: the time spent in the
//!   two calls, with a pause between frames as a live source leaves one (shortened from
//!   4.2 ms to 150 µs, still more than the writer thread needs per frame), so that
//!   the writer thread keeps up as it does in a session. Each iteration is one second
//!   of frames (240), chunk closes included; the time is reported per frame.
//! * `recording/flood/…` — frames written back to back, as fast as the writer takes
//!   them: the whole cost per frame (encoding, compression, writing) whichever thread
//!   pays it, with zstd and `fsync`, without `fsync`, and uncompressed.

use std::hint::black_box;
use std::time::{Duration, Instant};

use bomi_core::body::{BodyFrame, ALL_SEGMENTS};
use bomi_core::geometry::{Pose, Rotation, Vec3};
use bomi_core::robot::RobotProfile;
use bomi_io::recording::{
    Command, RecordedFrame, RecordingCompression, RecordingMeta, RecordingWriter, WriterOptions,
};
use criterion::{criterion_group, criterion_main, Criterion, Throughput};

/// The body-frame rate of the session, Hz.
const RATE_HZ: f64 = 240.0;

/// The `i`-th frame of a moving body: every segment valid, poses that change per frame.
fn frame(i: usize) -> RecordedFrame {
    let t = i as f64 / RATE_HZ;
    let mut f = BodyFrame::empty(t);
    for (k, seg) in ALL_SEGMENTS.iter().enumerate() {
        let a = 0.3 * (t + k as f64).sin();
        let pose = Pose::new(
            Vec3::new(0.1 * k as f64 + 0.01 * a, 0.2 * a.cos(), 1.0 + 0.05 * a),
            Rotation::from_euler_angles(a, 0.5 * a, -0.25 * a),
        );
        f.set(*seg, Some(pose));
    }
    RecordedFrame {
        frame: f,
        source_time: t - 0.002,
        receive_time: t + 0.001,
    }
}

/// Frames and commands precomputed for `n` frames (one second is 240 frames).
fn inputs(n: usize) -> (Vec<RecordedFrame>, Vec<Command>) {
    let frames: Vec<RecordedFrame> = (0..n).map(frame).collect();
    let commands = frames
        .iter()
        .map(|f| {
            let t = f.frame.time;
            Command {
                time: t,
                values: vec![t.sin(), (2.0 * t).cos(), 0.5 * t.sin(), -0.25],
            }
        })
        .collect();
    (frames, commands)
}

/// Writes `frames` and `commands` from `offset` on into `w`, each pair followed by
/// `pause`; returns the time spent in the calls.
fn write_paced(
    w: &mut RecordingWriter,
    frames: &[RecordedFrame],
    commands: &[Command],
    offset: usize,
    count: usize,
    pause: Duration,
) -> Duration {
    let mut spent = Duration::ZERO;
    let n = frames.len();
    for i in offset..offset + count {
        let (f, c) = (&frames[i % n], &commands[i % n]);
        let start = Instant::now();
        w.write_frame(black_box(f)).expect("write a frame");
        w.write_command(black_box(c)).expect("write a command");
        spent += start.elapsed();
        std::thread::sleep(pause);
    }
    spent
}

fn bench_recording(c: &mut Criterion) {
    let dir = tempfile::tempdir().expect("a temporary folder");
    let meta = RecordingMeta {
        robot: Some(RobotProfile::builtin("quadrotor").expect("built-in robot")),
        ..RecordingMeta::starting_now()
    };
    // 200 s of input, more than one sample writes (reused cyclically beyond that).
    let (frames, commands) = inputs(48_000);
    let variants = [
        ("live (zstd, fsync)", WriterOptions::default()),
        (
            "zstd, no fsync",
            WriterOptions {
                sync: false,
                ..WriterOptions::default()
            },
        ),
        (
            "uncompressed, no fsync",
            WriterOptions {
                sync: false,
                compression: RecordingCompression::None,
                ..WriterOptions::default()
            },
        ),
    ];
    let mut group = c.benchmark_group("recording");
    let second = RATE_HZ as usize;
    group.throughput(Throughput::Elements(second as u64));
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(1));
    group.bench_function("live-paced", |b| {
        let path = dir.path().join("paced.mcap");
        let options = WriterOptions {
            overwrite: true,
            ..WriterOptions::default()
        };
        b.iter_custom(|iters| {
            let mut w = RecordingWriter::create(&path, &meta, &options).expect("create");
            let mut spent = Duration::ZERO;
            for k in 0..iters as usize {
                let pause = Duration::from_micros(150);
                spent += write_paced(&mut w, &frames, &commands, k * second, second, pause);
            }
            w.finish().expect("finish");
            spent
        })
    });
    group.throughput(Throughput::Elements(1));
    group.sample_size(100);
    group.measurement_time(Duration::from_secs(8));
    for (name, options) in variants {
        let options = WriterOptions {
            overwrite: true,
            ..options
        };
        group.bench_function(format!("flood/{name}"), |b| {
            b.iter_custom(|iters| {
                let path = dir.path().join("bench.mcap");
                let mut w = RecordingWriter::create(&path, &meta, &options).expect("create");
                let n = frames.len();
                let start = Instant::now();
                for i in 0..iters as usize {
                    let (f, c) = (&frames[i % n], &commands[i % n]);
                    w.write_frame(black_box(f)).expect("write a frame");
                    w.write_command(black_box(c)).expect("write a command");
                }
                let elapsed = start.elapsed();
                w.finish().expect("finish");
                elapsed
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench_recording);
criterion_main!(benches);
