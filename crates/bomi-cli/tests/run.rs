//! End-to-end test of `bomi run`: a synthetic participant through a mapping fitted by
//! `bomi synth` + `bomi fit` to a UDP sink read back here.

use std::net::UdpSocket;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

mod common;
use common::bomi;

#[test]
fn synthetic_participant_drives_a_udp_sink() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for args in [
        &["synth", "--robot", "fixed-wing-2", "--out", "p.tsv"][..],
        &["fit", "p.tsv", "--out", "m.json"][..],
    ] {
        let o = bomi(args, d);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let rx = UdpSocket::bind("127.0.0.1:0").unwrap();
    rx.set_read_timeout(Some(Duration::from_millis(200)))
        .unwrap();
    let port = rx.local_addr().unwrap().port();
    let sink = format!("udp://127.0.0.1:{port}?format=json");
    let child = Command::new(env!("CARGO_BIN_EXE_bomi"))
        .args([
            "run",
            "--source",
            "synthetic://1?robot=fixed-wing-2",
            "--mapping",
            "m.json",
            "--sink",
            &sink,
            "--robot",
            "fixed-wing-2",
            "--duration",
            "3",
            "--calibration-s",
            "0.5",
        ])
        .current_dir(d)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let deg = std::f64::consts::PI / 180.0;
    let mut buf = [0u8; 4096];
    let mut packets = Vec::new();
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_secs(6) {
        match rx.recv(&mut buf) {
            Ok(n) => packets.push(serde_json::from_slice::<serde_json::Value>(&buf[..n]).unwrap()),
            Err(_) if !packets.is_empty() => break,
            Err(_) => {}
        }
    }
    let out = child.wait_with_output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}\n{stdout}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(packets.len() > 100, "{} packets", packets.len());
    let armed: Vec<_> = packets.iter().filter(|p| p["state"] == "armed").collect();
    assert!(armed.len() > 50, "{} armed packets\n{stdout}", armed.len());
    for p in &packets {
        let u = p["u"].as_array().unwrap();
        assert_eq!(u.len(), 2);
        let (r, q) = (u[0].as_f64().unwrap(), u[1].as_f64().unwrap());
        assert!(
            r.abs() <= 45.0 * deg + 1e-12 && q.abs() <= 25.0 * deg + 1e-12,
            "{p}"
        );
        if p["state"] != "armed" {
            assert_eq!((r, q), (0.0, 0.0), "not armed: safe values only: {p}");
        }
    }
    // Sequence numbers increase; the session ends disarmed with safe values.
    assert!(packets
        .windows(2)
        .all(|w| w[1]["seq"].as_u64() > w[0]["seq"].as_u64()));
    let last = packets.last().unwrap();
    assert_eq!(last["state"], "disarmed", "{last}");
    assert!(stdout.contains("state: armed"), "{stdout}");
    assert!(
        stdout.contains("summary:") && stdout.contains("failsafe events"),
        "{stdout}"
    );
}

#[test]
fn run_reports_bad_specs_and_mismatched_robots() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    assert!(
        bomi(&["synth", "--robot", "fixed-wing-2", "--out", "p.tsv"], d)
            .status
            .success()
    );
    assert!(bomi(&["fit", "p.tsv", "--out", "m.json"], d)
        .status
        .success());
    for (args, needle) in [
        (
            vec!["--source", "nope://x", "--sink", "stdout://"],
            "unknown source scheme",
        ),
        (
            vec!["--source", "synthetic://1", "--sink", "udp://x"],
            "HOST:PORT",
        ),
        (
            vec![
                "--source",
                "synthetic://1",
                "--sink",
                "stdout://",
                "--robot",
                "quadrotor",
            ],
            "fitted for another robot",
        ),
    ] {
        let mut a = vec!["run", "--mapping", "m.json", "--duration", "0.2"];
        a.extend(args);
        let o = bomi(&a, d);
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{a:?}: {e}");
        assert!(e.contains(needle), "{a:?}: {e}");
        assert!(!e.contains("panicked"));
    }
}

/// Fits a mapping for `robot` in `dir` (`m.json`).
fn fitted(dir: &std::path::Path, robot: &str) {
    for args in [
        &["synth", "--robot", robot, "--out", "p.tsv"][..],
        &["fit", "p.tsv", "--out", "m.json"][..],
    ] {
        let o = bomi(args, dir);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
}

/// Starts `bomi run` from the synthetic participant with `extra` arguments.
fn spawn_run(dir: &std::path::Path, sink: &str, extra: &[&str]) -> std::process::Child {
    let mut args = vec![
        "run",
        "--source",
        "synthetic://1?robot=fixed-wing-2",
        "--mapping",
        "m.json",
        "--sink",
        sink,
        "--calibration-s",
        "0.3",
    ];
    args.extend(extra);
    Command::new(env!("CARGO_BIN_EXE_bomi"))
        .args(&args)
        .current_dir(dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

#[cfg(unix)]
#[test]
fn ctrl_c_disarms_sends_safe_values_and_closes_the_recording() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    fitted(d, "fixed-wing-2");
    let rx = UdpSocket::bind("127.0.0.1:0").unwrap();
    rx.set_read_timeout(Some(Duration::from_millis(300)))
        .unwrap();
    let sink = format!("udp://{}?format=json", rx.local_addr().unwrap());
    let child = spawn_run(d, &sink, &["--record", "s.mcap", "--gain", "roll=1.5"]);
    let mut buf = [0u8; 4096];
    let mut packets: Vec<serde_json::Value> = Vec::new();
    let t0 = Instant::now();
    // Wait until it flies, then Ctrl-C.
    while t0.elapsed() < Duration::from_secs(20) {
        if let Ok(n) = rx.recv(&mut buf) {
            packets.push(serde_json::from_slice(&buf[..n]).unwrap());
            if packets.iter().filter(|p| p["state"] == "armed").count() > 30 {
                break;
            }
        }
    }
    // SAFETY: sending a signal to our own child process, by its id.
    assert_eq!(unsafe { libc::kill(child.id() as i32, libc::SIGINT) }, 0);
    while let Ok(n) = rx.recv(&mut buf) {
        packets.push(serde_json::from_slice(&buf[..n]).unwrap());
    }
    let out = child.wait_with_output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}\n{stdout}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("ended by signal"), "{stdout}");
    // The last commands are the safe values, disarmed.
    let tail = &packets[packets.len() - 3..];
    for p in tail {
        assert_eq!(p["state"], "disarmed", "{p}");
        assert_eq!(p["u"], serde_json::json!([0.0, 0.0]), "{p}");
    }
    // The recording was closed: complete, with the stop event and the last commands.
    let (rec, report) = bomi_io::recording::read_recording_with_report(&d.join("s.mcap")).unwrap();
    assert!(report.complete, "{report}");
    let stop = rec
        .events
        .iter()
        .find(|e| e.kind == "stop")
        .expect("stop event");
    assert_eq!(stop.text, "signal");
    assert!(rec
        .events
        .iter()
        .any(|e| e.kind == "state" && e.text == "armed"));
    assert!(rec.frames.len() > 50, "{}", rec.frames.len());
    assert_eq!(rec.commands.last().unwrap().values, [0.0, 0.0]);
    assert_eq!(
        rec.meta.extra.get("gain").map(String::as_str),
        Some("roll=1.5")
    );
    assert!(stdout.contains("recorded s.mcap"), "{stdout}");
}

#[test]
fn killed_mid_run_recover_keeps_all_but_the_last_second() {
    use std::io::{BufRead, BufReader};
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    fitted(d, "fixed-wing-2");
    let mut child = spawn_run(d, "udp://127.0.0.1:9", &["--record", "s.mcap", "--status"]);
    // Follow the status line's session time; kill the process once it passes 3 s.
    let stderr = BufReader::new(child.stderr.take().unwrap());
    let mut last_status = 0.0;
    for line in stderr.lines() {
        let line = line.unwrap();
        let Some(rest) = line.strip_prefix("status [") else {
            continue;
        };
        let t: f64 = rest.split_whitespace().next().unwrap().parse().unwrap();
        last_status = t;
        if t >= 3.0 {
            child.kill().unwrap();
            break;
        }
    }
    child.wait().unwrap();
    assert!(last_status >= 3.0, "{last_status}");
    let o = bomi(&["recover", "s.mcap", "--out", "fixed.mcap"], d);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rec = bomi_io::recording::read_recording(&d.join("fixed.mcap")).unwrap();
    let last = rec.frames.last().expect("frames survive").receive_time;
    // All but (at most about) the last second before the kill is there.
    assert!(
        last >= last_status - 1.3,
        "last frame at {last} s, killed after {last_status} s"
    );
    // 100 Hz from the start: nothing missing in what survived.
    let n = rec.frames.len() as f64;
    assert!(n >= 100.0 * last * 0.95, "{n} frames up to {last} s");
    assert!(!rec.commands.is_empty());
}

#[test]
fn the_simulator_sink_reports_task_metrics() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    fitted(d, "quadrotor");
    let o = bomi(
        &[
            "run",
            "--source",
            "synthetic://1?robot=quadrotor",
            "--mapping",
            "m.json",
            "--sink",
            "sim://quadrotor?task=gates",
            "--duration",
            "2",
            "--calibration-s",
            "0.3",
            "--rate-limit",
            "off",
            "--one-euro",
            "1.0,0.01",
        ],
        d,
    );
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{}\n{stdout}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(stdout.contains("sink:   simulated quadrotor"), "{stdout}");
    assert!(stdout.contains("task:   gates passed"), "{stdout}");
    for (flag, value, needle) in [
        ("--deadzone", "tail=1", "no DoF `tail`"),
        ("--one-euro", "1", "MIN_CUTOFF,BETA"),
        ("--stale-ms", "0", "--stale-ms"),
    ] {
        let o = bomi(
            &[
                "run",
                "--source",
                "synthetic://1?robot=quadrotor",
                "--mapping",
                "m.json",
                "--sink",
                "sim://",
                "--duration",
                "1",
                flag,
                value,
            ],
            d,
        );
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{flag} {value}: {e}");
        assert!(e.contains(needle), "{flag} {value}: {e}");
    }
}
