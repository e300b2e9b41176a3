//! Faults between a VMC sender and `vmc://`: a UDP proxy thread in the test drops,
//! delays, duplicates and reorders packets, injects malformed ones, and finally the
//! sender stops. For every case the session must not fail or panic, the failsafe must
//! engage within the stale timeout plus one frame after the last frame that arrived
//! (read from the returned state timeline and the recording), the recording must hold
//! every frame that arrived, and every malformed packet must be counted and dropped.
//!
//! The sender is bomi's own VMC encoder ([`bomi_live::source::vmc::encode_frame`]),
//! used only to send; python-osc is the peer of `tests/python_peers.rs`.

use std::collections::VecDeque;
use std::net::{SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread;
use std::time::{Duration, Instant};

use bomi_core::mapping::Mapping;
use bomi_core::robot::RobotProfile;
use bomi_io::recording::{read_recording, RecordingMeta};
use bomi_live::recorder::Recorder;
use bomi_live::runner::{run, RunConfig};
use bomi_live::shaper::FailsafeReason;
use bomi_live::source::vmc::{encode_frame, standing_frame, VmcSource};
use bomi_live::spec::Spec;
use bomi_live::{Pipeline, ShaperConfig, ShaperState};

/// Sender rate, Hz (a typical VMC performer).
const RATE_HZ: f64 = 60.0;
/// How long the sender sends, s.
const SEND_S: f64 = 1.6;
/// The session's length, s (it goes on after the sender stops).
const SESSION_S: f64 = 2.1;
/// The stale timeout, s.
const STALE_S: f64 = 0.1;

/// What the proxy does to the stream.
#[derive(Debug, Clone, Copy, Default)]
struct Fault {
    /// Probability of dropping each packet.
    loss: f64,
    /// Delay of every packet.
    delay: Duration,
    /// Send every packet twice.
    duplicate: bool,
    /// Swap every pair of packets.
    reorder: bool,
    /// Inject malformed packets (truncated, garbage, NaN) every this many packets.
    malformed_every: Option<u32>,
}

/// What the proxy forwarded.
#[derive(Debug, Default, Clone, Copy)]
struct Forwarded {
    /// Valid packets forwarded (duplicates included).
    valid: u64,
    /// Packets that are not OSC (truncated, garbage).
    bad_packets: u64,
    /// Valid packets whose one message has a NaN value.
    nan_messages: u64,
}

/// A tiny deterministic generator for the loss decisions (xorshift64*).
struct Coin(u64);

impl Coin {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn mapping() -> Mapping {
    // torso roll → roll, torso pitch → pitch, for fixed-wing-2.
    let names = bomi_core::body::Representation::TorsoHands.feature_names();
    let p = names.len();
    let mut a0 = vec![0.0; p];
    let mut a1 = vec![0.0; p];
    a0[0] = 1.0;
    a1[1] = 1.0;
    let json = serde_json::json!({
        "method": "hand", "params": {}, "representation": "torso-hands",
        "features": names, "dofs": ["roll", "pitch"],
        "scaler": {"mean": vec![0.0; p], "scale": vec![1.0; p], "constant": vec![false; p]},
        "affine": {"A": [a0, a1], "b": [0.0, 0.0]},
        "provenance": {"bomi_version": "test", "samples": 0}
    });
    Mapping::from_json(&json.to_string()).unwrap()
}

/// Frame `k` of the sender: the standing body, the chest rolling slowly.
fn frame_packet(k: u64) -> Vec<u8> {
    let t = k as f64 / RATE_HZ;
    standing_frame(
        10f64.to_radians() * (std::f64::consts::TAU * 0.5 * t).sin(),
        t as f32,
    )
}

/// The malformed packets injected, in turn: cut in the middle, not OSC at all, and a
/// valid bundle whose one bone has a NaN position (the flag).
fn malformed(i: u32) -> (Vec<u8>, bool) {
    match i % 3 {
        0 => {
            let p = frame_packet(0);
            (p[..p.len() / 2 + 3].to_vec(), false)
        }
        1 => (b"\xff\x00garbage that is not OSC".to_vec(), false),
        _ => (
            encode_frame(
                &[("Chest", [f32::NAN, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0])],
                0.0,
            ),
            true,
        ),
    }
}

/// The sender thread: `SEND_S` seconds of frames to `to`, then silence.
fn sender(to: SocketAddr) -> thread::JoinHandle<u64> {
    thread::spawn(move || {
        let s = UdpSocket::bind("127.0.0.1:0").unwrap();
        let start = Instant::now();
        let n = (SEND_S * RATE_HZ) as u64;
        for k in 0..n {
            let due = start + Duration::from_secs_f64(k as f64 / RATE_HZ);
            if let Some(w) = due.checked_duration_since(Instant::now()) {
                thread::sleep(w);
            }
            s.send_to(&frame_packet(k), to).unwrap();
        }
        n
    })
}

/// The proxy thread: from `inbound` to `to` with `fault`, until `done` and drained.
fn proxy(
    inbound: UdpSocket,
    to: SocketAddr,
    fault: Fault,
    done: Arc<AtomicBool>,
) -> thread::JoinHandle<Forwarded> {
    thread::spawn(move || {
        inbound
            .set_read_timeout(Some(Duration::from_millis(1)))
            .unwrap();
        let out = UdpSocket::bind("127.0.0.1:0").unwrap();
        let mut coin = Coin(0x9E37_79B9_7F4A_7C15);
        let mut queue: VecDeque<(Instant, Vec<u8>)> = VecDeque::new();
        let mut held: Option<Vec<u8>> = None;
        let mut fw = Forwarded::default();
        let mut seen = 0u32;
        let mut injected = 0u32;
        let mut buf = [0u8; 65_536];
        loop {
            let now = Instant::now();
            while queue.front().is_some_and(|(due, _)| *due <= now) {
                let (_, p) = queue.pop_front().unwrap();
                out.send_to(&p, to).unwrap();
            }
            match inbound.recv(&mut buf) {
                Ok(n) => {
                    seen += 1;
                    let p = buf[..n].to_vec();
                    let mut send: Vec<Vec<u8>> = Vec::new();
                    if coin.next() >= fault.loss {
                        if fault.reorder {
                            match held.take() {
                                None => held = Some(p),
                                Some(first) => {
                                    send.push(p);
                                    send.push(first);
                                }
                            }
                        } else {
                            send.push(p.clone());
                            if fault.duplicate {
                                send.push(p);
                            }
                        }
                    }
                    fw.valid += send.len() as u64;
                    if fault
                        .malformed_every
                        .is_some_and(|m| seen.is_multiple_of(m))
                    {
                        let (bad, nan) = malformed(injected);
                        injected += 1;
                        if nan {
                            // The bundle's root message is valid: it still makes a frame.
                            fw.nan_messages += 1;
                            fw.valid += 1;
                        } else {
                            fw.bad_packets += 1;
                        }
                        send.push(bad);
                    }
                    for p in send {
                        queue.push_back((Instant::now() + fault.delay, p));
                    }
                }
                // A packet still held for reordering is lost with the stream's end.
                Err(_) if done.load(Ordering::SeqCst) && queue.is_empty() => return fw,
                Err(_) => {}
            }
        }
    })
}

/// One session at a time: the timing checks need the machine's attention.
static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// Runs one session through the proxy and checks everything the module docs promise.
fn session(name: &str, fault: Fault) {
    let _turn = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(format!("{name}.mcap"));
    let robot = RobotProfile::builtin("fixed-wing-2").unwrap();
    let mut config = ShaperConfig::for_profile(&robot);
    config.stale_timeout = STALE_S;
    let mut pipeline = Pipeline::new(mapping(), &robot, config).unwrap();
    let mut source = VmcSource::from_spec(&Spec::parse("vmc://127.0.0.1:0").unwrap()).unwrap();
    let rx = UdpSocket::bind("127.0.0.1:0").unwrap();
    let mut sink = bomi_live::sink::open(
        &format!("udp://{}?format=binary", rx.local_addr().unwrap()),
        &robot,
    )
    .unwrap();
    let meta = RecordingMeta {
        robot: Some(robot.clone()),
        source: Some(format!("vmc via a faulty proxy ({name})")),
        ..RecordingMeta::starting_now()
    };
    let recorder = Recorder::create(&path, &meta, 8192).unwrap();
    let inbound = UdpSocket::bind("127.0.0.1:0").unwrap();
    let inbound_addr = inbound.local_addr().unwrap();
    let done = Arc::new(AtomicBool::new(false));
    let p = proxy(inbound, source.local_addr(), fault, done.clone());
    let s = sender(inbound_addr);
    let run_config = RunConfig {
        calibration_s: 0.3,
        duration_s: Some(SESSION_S),
        min_rate_hz: 50.0,
        ..RunConfig::default()
    };
    let summary = run(
        &mut source,
        sink.as_mut(),
        &mut pipeline,
        &run_config,
        Some(&recorder),
        |_| {},
    )
    .unwrap_or_else(|e| panic!("{name}: the session failed: {e}"));
    let sent = s.join().unwrap();
    done.store(true, Ordering::SeqCst);
    let fw = p.join().unwrap();
    let written = recorder.finish().unwrap();
    let rec = read_recording(&path).unwrap();

    // Every frame that arrived is in the recording; nothing was dropped.
    assert_eq!(summary.recorder_dropped, 0, "{name}");
    assert_eq!(
        summary.source.frames, fw.valid,
        "{name}: {fw:?} {summary:?}"
    );
    assert_eq!(rec.frames.len() as u64, summary.source.frames, "{name}");
    assert_eq!(written.frames, summary.source.frames, "{name}");
    // Malformed input is counted and dropped.
    assert_eq!(summary.source.bad_packets, fw.bad_packets, "{name}");
    assert_eq!(summary.source.bad_messages, fw.nan_messages, "{name}");
    if fault.loss == 0.0 {
        assert!(fw.valid >= sent, "{name}: {fw:?}, {sent} sent");
    }

    // The failsafe engages within the stale timeout plus one frame after the last frame
    // processed before it (a frame's recorded time is the shaper's clock when it was
    // processed), and only after such a gap.
    let frame_s = 1.0 / RATE_HZ;
    let processed: Vec<f64> = rec.frames.iter().map(|f| f.frame.time).collect();
    let stale: Vec<f64> = summary
        .states
        .iter()
        .filter(|(_, s)| {
            *s == ShaperState::Failsafe {
                reason: FailsafeReason::Stale,
            }
        })
        .map(|(t, _)| *t)
        .collect();
    assert!(
        !stale.is_empty(),
        "{name}: no stale failsafe after the sender stopped: {:?}",
        summary.states
    );
    for &t in &stale {
        // The frame whose staleness it is: the last one at least the timeout before.
        let last = processed
            .iter()
            .copied()
            .filter(|&a| a <= t - STALE_S)
            .fold(f64::NEG_INFINITY, f64::max);
        let gap = t - last;
        assert!(
            gap <= STALE_S + frame_s,
            "{name}: failsafe at {t:.4} s, {gap:.4} s after the last frame (stale timeout \
             {STALE_S} s, frame {frame_s:.4} s); states {:?}",
            summary.states
        );
        assert!(
            !processed.iter().any(|&a| a > last && a < t),
            "{name}: failsafe at {t:.4} s although a frame came within the timeout"
        );
    }
    // Once the stale timeout plus one frame has passed after the last frame, the state
    // is the stale failsafe (entered then, or earlier in a gap the stream never
    // recovered from), in the returned timeline and in the recording.
    let last = processed.iter().copied().fold(0.0, f64::max);
    let after = last + STALE_S + frame_s;
    let in_effect = summary.states.iter().rev().find(|(t, _)| *t <= after);
    assert_eq!(
        in_effect.map(|(_, s)| *s),
        Some(ShaperState::Failsafe {
            reason: FailsafeReason::Stale
        }),
        "{name}: state {after:.4} s: {:?}",
        summary.states
    );
    let recorded = rec
        .events
        .iter()
        .rev()
        .find(|e| e.kind == "state" && e.time <= after);
    assert_eq!(
        recorded.map(|e| e.text.as_str()),
        Some("failsafe (stale)"),
        "{name}: {:?}",
        rec.events
    );
    if fault.loss <= 0.1 {
        assert!(
            summary.states.iter().any(|(_, s)| *s == ShaperState::Armed),
            "{name}: never armed: {:?}",
            summary.states
        );
    }
}

#[test]
fn loss_of_ten_percent() {
    session(
        "loss10",
        Fault {
            loss: 0.1,
            malformed_every: Some(7),
            ..Fault::default()
        },
    );
}

#[test]
fn loss_of_half_the_packets() {
    session(
        "loss50",
        Fault {
            loss: 0.5,
            ..Fault::default()
        },
    );
}

#[test]
fn delay() {
    session(
        "delay",
        Fault {
            delay: Duration::from_millis(40),
            ..Fault::default()
        },
    );
}

#[test]
fn duplication() {
    session(
        "duplicate",
        Fault {
            duplicate: true,
            malformed_every: Some(5),
            ..Fault::default()
        },
    );
}

#[test]
fn reordering() {
    session(
        "reorder",
        Fault {
            reorder: true,
            ..Fault::default()
        },
    );
}

#[test]
fn malformed_packets_and_a_clean_stream() {
    session(
        "malformed",
        Fault {
            malformed_every: Some(2),
            ..Fault::default()
        },
    );
}
