//! Latency of the frame path, in process: a sender thread sends VMC bundles over UDP
//! loopback at 240 Hz and at 1 kHz to `vmc://`, and the session loop of `bomi run`
//! ([`bomi_live::runner::run`]) decodes each, computes the features, applies the
//! mapping, shapes the command, encodes it and sends it on a UDP socket. The latency of
//! a frame is the time from its packet's receipt (when `recv` returned) to its command
//! having been sent; the loop measures it for every frame (100 ns bins). Printed: p50,
//! p99 and the largest latency, frames dropped (sent minus received, which must be 0),
//! and the CPU share of one core the loop's thread used (getrusage over the run), each
//! without and with the MCAP recorder in the loop.
//!
//! `cargo bench -p bomi-live --bench latency` (add `-- --seconds 10` for longer runs).

use std::net::UdpSocket;
use std::time::{Duration, Instant};

use bomi_core::mapping::Mapping;
use bomi_core::robot::RobotProfile;
use bomi_io::recording::RecordingMeta;
use bomi_live::recorder::{Recorder, DEFAULT_CAPACITY};
use bomi_live::runner::{run, RunConfig, RunSummary};
use bomi_live::source::vmc::{standing_frame, VmcSource};
use bomi_live::spec::Spec;
use bomi_live::{Pipeline, ShaperConfig};

/// A torso-hands mapping for fixed-wing-2 using every feature (the cost of a fitted
/// affine map): roll and pitch from all 12 features with small weights.
fn mapping() -> Mapping {
    let names = bomi_core::body::Representation::TorsoHands.feature_names();
    let p = names.len();
    let row = |s: f64| {
        (0..p)
            .map(|j| s * (j as f64 + 1.0) * 1e-3)
            .collect::<Vec<_>>()
    };
    let json = serde_json::json!({
        "method": "bench", "params": {}, "representation": "torso-hands",
        "features": names, "dofs": ["roll", "pitch"],
        "scaler": {"mean": vec![0.0; p], "scale": vec![1.0; p], "constant": vec![false; p]},
        "affine": {"A": [row(1.0), row(-1.0)], "b": [0.0, 0.0]},
        "provenance": {"bomi_version": "bench", "samples": 0}
    });
    Mapping::from_json(&json.to_string()).expect("the bench mapping parses")
}

/// The packets of `n` frames: the standing body with the chest rolling.
fn packets(n: usize, rate: f64) -> Vec<Vec<u8>> {
    (0..n)
        .map(|k| {
            let t = k as f64 / rate;
            standing_frame(0.2 * (std::f64::consts::TAU * 0.5 * t).sin(), t as f32)
        })
        .collect()
}

/// CPU time (user + system) of the calling thread.
#[cfg(target_os = "linux")]
fn thread_cpu() -> Option<Duration> {
    // SAFETY: getrusage writes into the zeroed struct we own.
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    let r = unsafe { libc::getrusage(libc::RUSAGE_THREAD, &mut u) };
    let tv = |t: libc::timeval| Duration::new(t.tv_sec as u64, t.tv_usec as u32 * 1000);
    (r == 0).then(|| tv(u.ru_utime) + tv(u.ru_stime))
}

#[cfg(not(target_os = "linux"))]
fn thread_cpu() -> Option<Duration> {
    None
}

/// One run: `seconds` of frames at `rate` Hz, with or without the recorder.
fn one(rate: f64, seconds: f64, record: bool) -> (RunSummary, u64, Option<f64>) {
    let robot = RobotProfile::builtin("fixed-wing-2").expect("built-in robot");
    let mut pipeline =
        Pipeline::new(mapping(), &robot, ShaperConfig::for_profile(&robot)).expect("pipeline");
    let mut source =
        VmcSource::from_spec(&Spec::parse("vmc://127.0.0.1:0").expect("spec")).expect("socket");
    let rx = UdpSocket::bind("127.0.0.1:0").expect("socket");
    let mut sink = bomi_live::sink::open(
        &format!("udp://{}?format=binary", rx.local_addr().expect("address")),
        &robot,
    )
    .expect("sink");
    let dir = std::env::temp_dir().join(format!("bomi-latency-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join(format!("{rate}-{record}.mcap"));
    let _ = std::fs::remove_file(&path);
    let recorder = record.then(|| {
        let meta = RecordingMeta {
            robot: Some(robot.clone()),
            ..RecordingMeta::starting_now()
        };
        Recorder::create(&path, &meta, DEFAULT_CAPACITY).expect("recorder")
    });
    let n = (rate * seconds) as usize;
    let to = source.local_addr();
    let data = packets(n, rate);
    let sender = std::thread::spawn(move || {
        let s = UdpSocket::bind("127.0.0.1:0").expect("socket");
        let start = Instant::now();
        for (k, p) in data.iter().enumerate() {
            let due = start + Duration::from_secs_f64(k as f64 / rate);
            while Instant::now() < due {
                if let Some(w) = due.checked_duration_since(Instant::now()) {
                    if w > Duration::from_micros(200) {
                        std::thread::sleep(w - Duration::from_micros(100));
                    }
                }
            }
            s.send_to(p, to).expect("send");
        }
        n as u64
    });
    let config = RunConfig {
        calibration_s: 0.3,
        duration_s: Some(seconds + 0.3),
        min_rate_hz: 50.0,
        ..RunConfig::default()
    };
    let cpu0 = thread_cpu();
    let wall = Instant::now();
    let summary = run(
        &mut source,
        sink.as_mut(),
        &mut pipeline,
        &config,
        recorder.as_ref(),
        |_| {},
    )
    .expect("the session runs");
    let wall = wall.elapsed();
    let cpu = thread_cpu()
        .zip(cpu0)
        .map(|(b, a)| (b - a).as_secs_f64() / wall.as_secs_f64());
    let sent = sender.join().expect("sender");
    if let Some(r) = recorder {
        r.finish().expect("recording written");
    }
    let _ = std::fs::remove_dir_all(&dir);
    (summary, sent, cpu)
}

fn main() {
    let mut seconds = 5.0;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        if a == "--seconds" {
            seconds = args
                .next()
                .and_then(|v| v.parse().ok())
                .expect("--seconds takes a number");
        }
    }
    println!(
        "frame path latency, packet receipt → command sent (VMC over UDP loopback → UDP), {seconds} s per run"
    );
    println!(
        "{:>7} {:>9} {:>8} {:>9} {:>9} {:>9} {:>8} {:>9} {:>10}",
        "rate",
        "recorder",
        "frames",
        "p50 µs",
        "p99 µs",
        "max µs",
        "dropped",
        "rec.drop",
        "CPU share"
    );
    let us = |d: Duration| d.as_secs_f64() * 1e6;
    for rate in [240.0, 1000.0] {
        for record in [false, true] {
            let (s, sent, cpu) = one(rate, seconds, record);
            let dropped = sent.saturating_sub(s.source.frames);
            println!(
                "{:>5} Hz {:>9} {:>8} {:>9.1} {:>9.1} {:>9.1} {:>8} {:>9} {:>10}",
                rate,
                if record { "mcap" } else { "off" },
                s.latency.frames,
                us(s.latency.p50),
                us(s.latency.p99),
                us(s.latency.max),
                dropped,
                s.recorder_dropped,
                cpu.map_or("n/a".to_string(), |c| format!("{:.2} %", 100.0 * c)),
            );
        }
    }
}
