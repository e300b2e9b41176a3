//! End to end in headless Chromium: `web/e2e/run.mjs` drives the console through a
//! whole session with the synthetic participant (accelerated imitation, fit, a BoMI and
//! a gamepad trial, a NASA-TLX and a preference) against a studio running here, and
//! screenshots every page to `target/studio-e2e/`. This test then checks the study
//! folder (trials and questionnaires), and prints what the
//! browser measured (state rate, delay, the participant page's frame rate) and what a
//! client in this process measures (state rate and the server's own delay).
//!
//! Needs Node.js, `web/node_modules` (npm ci in web/) and `/usr/bin/chromium`, and a
//! binary built with its front end. Without them the test is skipped with a note —
//! unless `BOMI_REQUIRE_BROWSER=1` (CI), where it fails saying what is missing.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use futures_util::StreamExt;
use tokio_tungstenite::tungstenite::client::IntoClientRequest;
use tokio_tungstenite::tungstenite::http::HeaderValue;

fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// What is missing to run the browser test, if anything.
fn missing() -> Option<String> {
    let root = repo_root();
    let chromium = std::env::var("BOMI_CHROMIUM").unwrap_or_else(|_| "/usr/bin/chromium".into());
    if Command::new("node").arg("--version").output().is_err() {
        return Some("node is not installed".into());
    }
    if !Path::new(&chromium).exists() {
        return Some(format!("{chromium} is missing (apt-get install chromium)"));
    }
    if !root.join("web/node_modules/playwright-core").exists() {
        return Some("web/node_modules/playwright-core is missing (cd web && npm ci)".into());
    }
    if !bomi_studio::assets::front_end_built() {
        return Some("this build has no front end (npm was missing when it was built)".into());
    }
    None
}

/// State messages per second and the server's delay (ms: receipt here minus the
/// message's own timestamp), over `seconds`, from a client in this process.
async fn server_rate(addr: std::net::SocketAddr, seconds: f64) -> (f64, f64, f64) {
    let mut req = format!("ws://{addr}/ws?role=participant")
        .into_client_request()
        .unwrap();
    req.headers_mut().insert(
        "Origin",
        HeaderValue::from_str(&format!("http://{addr}")).unwrap(),
    );
    let (mut ws, _) = tokio_tungstenite::connect_async(req).await.unwrap();
    let start = Instant::now();
    let mut delays = Vec::new();
    while start.elapsed().as_secs_f64() < seconds {
        let Ok(Some(Ok(msg))) = tokio::time::timeout(Duration::from_secs(1), ws.next()).await
        else {
            break;
        };
        let now = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .unwrap()
            .as_secs_f64()
            * 1e3;
        if let Ok(v) = serde_json::from_str::<serde_json::Value>(msg.to_text().unwrap_or("")) {
            if v["type"] == "state" {
                delays.push(now - v["t_ms"].as_f64().unwrap());
            }
        }
    }
    let rate = delays.len() as f64 / start.elapsed().as_secs_f64();
    delays.sort_by(f64::total_cmp);
    let p50 = delays.get(delays.len() / 2).copied().unwrap_or(f64::NAN);
    let p95 = delays
        .get(delays.len() * 95 / 100)
        .copied()
        .unwrap_or(f64::NAN);
    (rate, p50, p95)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_whole_session_in_headless_chromium() {
    if let Some(why) = missing() {
        if std::env::var("BOMI_REQUIRE_BROWSER").as_deref() == Ok("1") {
            panic!("the browser test cannot run: {why} (BOMI_REQUIRE_BROWSER=1)");
        }
        eprintln!(
            "note: skipping the browser test: {why} (set BOMI_REQUIRE_BROWSER=1 to require it)"
        );
        return;
    }
    let study = tempfile::tempdir().unwrap();
    let s = common::start(study.path(), None).await;
    let root = repo_root();
    let out = root.join("target/studio-e2e");
    let _ = std::fs::remove_dir_all(&out);
    let (rate, p50, p95) = server_rate(s.addr, 2.0).await;
    println!(
        "in-process client: {rate:.1} states/s, server delay p50 {p50:.2} ms, p95 {p95:.2} ms"
    );
    let script = root.join("web/e2e/run.mjs");
    let url = s.url.clone();
    let out_arg = out.clone();
    let run = tokio::task::spawn_blocking(move || {
        Command::new("node")
            .arg(script)
            .arg(url)
            .arg(out_arg)
            .output()
            .expect("running node")
    });
    let output = tokio::time::timeout(Duration::from_secs(600), run)
        .await
        .expect("the browser run ends within 10 minutes")
        .unwrap();
    let stdout = String::from_utf8_lossy(&output.stdout);
    println!("{stdout}");
    eprintln!("{}", String::from_utf8_lossy(&output.stderr));
    assert!(output.status.success(), "web/e2e/run.mjs failed");
    let result = stdout
        .lines()
        .find_map(|l| l.strip_prefix("E2E-RESULT "))
        .expect("the script prints its measurements");
    let m: serde_json::Value = serde_json::from_str(result).unwrap();
    println!(
        "browser: {:.1} states/s, delay mean {:.1} ms (p95 {:.1}); participant page {:.1} fps at pixel ratio {}",
        m["state_rate_hz"].as_f64().unwrap(),
        m["latency_ms_mean"].as_f64().unwrap(),
        m["latency_ms_p95"].as_f64().unwrap(),
        m["participant_fps"].as_f64().unwrap(),
        m["participant_pixel_ratio"]
    );
    s.stop().await;

    for page in [
        "console-start",
        "console-imitation",
        "participant-imitation",
        "console-review",
        "participant-trial",
        "console-trial",
        "console-trials",
        "console-questionnaires",
    ] {
        let png = out.join(format!("{page}.png"));
        let len = std::fs::metadata(&png).map(|m| m.len()).unwrap_or(0);
        assert!(len > 1000, "screenshot {} missing or empty", png.display());
    }
    let session = study.path().join("sub-01/ses-01");
    assert!(session
        .join("sub-01_ses-01_robot-quadrotor_imitation.mcap")
        .exists());
    let trials = std::fs::read_to_string(study.path().join("trials.tsv")).unwrap();
    let rows: Vec<&str> = trials.lines().skip(1).collect();
    assert_eq!(rows.len(), 2, "{trials}");
    assert!(
        rows[0].contains("synergy-reduced") && rows[0].contains("quadrotor"),
        "{trials}"
    );
    assert!(rows[1].contains("remote"), "{trials}");
    let files: Vec<String> = std::fs::read_dir(&session)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        files.iter().filter(|f| f.contains("_trial-")).count(),
        2,
        "{files:?}"
    );
    assert!(files
        .iter()
        .any(|f| f.ends_with("method-synergy-reduced_mapping.json")));
    check_questionnaires(study.path());
}

/// `questionnaires.tsv` holds the form the script filled (ratings 60, 20, 45, 30, 55,
/// 25; the first subscale of each pair preferred: weights 5,4,3,2,1,0) with bomi-core's
/// scores, and the preference; the participant page's attempt left nothing.
fn check_questionnaires(study: &Path) {
    let text = std::fs::read_to_string(study.join("questionnaires.tsv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split('\t').collect();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split('\t').collect()).collect();
    assert_eq!(rows.len(), 2, "{text}");
    let cell = |row: &[&str], name: &str| -> String {
        let i = header.iter().position(|h| *h == name).unwrap();
        row[i].to_string()
    };
    let num = |row: &[&str], name: &str| -> f64 { cell(row, name).parse().unwrap() };
    let tlx = &rows[0];
    assert_eq!(cell(tlx, "participant_id"), "sub-01");
    assert_eq!(cell(tlx, "session"), "ses-01");
    assert_eq!(cell(tlx, "robot"), "quadrotor");
    assert_eq!(cell(tlx, "questionnaire"), "nasa-tlx");
    assert_eq!(cell(tlx, "condition"), "synergy-reduced");
    let ratings = [60.0, 20.0, 45.0, 30.0, 55.0, 25.0];
    for (name, r) in bomi_core::analysis::TLX_SUBSCALES.iter().zip(ratings) {
        assert_eq!(num(tlx, name), r, "{name}: {text}");
    }
    assert_eq!(cell(tlx, "weights"), "5,4,3,2,1,0");
    assert!((num(tlx, "raw_tlx") - 235.0 / 6.0).abs() < 1e-6, "{text}");
    assert!((num(tlx, "weighted_tlx") - 42.0).abs() < 1e-9, "{text}");
    let pref = &rows[1];
    assert_eq!(cell(pref, "questionnaire"), "preference");
    assert_eq!(cell(pref, "preferred"), "synergy-reduced");
    assert_eq!(cell(pref, "participant_id"), "sub-01");
}
