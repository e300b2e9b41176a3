//! End-to-end tests of the `bomi` binary on temporary folders.

use std::process::Command;

mod common;
use common::{bad, bomi, ok};

#[test]
fn synth_fit_evaluate_apply_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(&bomi(
        &[
            "synth",
            "--robot",
            "fixed-wing-2",
            "--participant",
            "2",
            "--out",
            "p02.tsv",
        ],
        d,
    ));
    assert!(d.join("p02_poses.tsv").exists() && d.join("p02_truth.json").exists());
    ok(&bomi(
        &[
            "synth",
            "--robot",
            "fixed-wing-2",
            "--participant",
            "3",
            "--out",
            "p03.tsv",
        ],
        d,
    ));

    let fit = ok(&bomi(
        &[
            "fit",
            "p02.tsv",
            "--method",
            "synergy-reduced",
            "--out",
            "m.json",
        ],
        d,
    ));
    assert!(fit.contains("roll") && fit.contains("PC1 var"), "{fit}");
    let mapping: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("m.json")).unwrap()).unwrap();
    assert_eq!(mapping["method"], "synergy-reduced");
    assert_eq!(mapping["affine"]["A"].as_array().unwrap().len(), 2);
    assert_eq!(mapping["affine"]["A"][0].as_array().unwrap().len(), 15);

    let eval = ok(&bomi(
        &[
            "evaluate",
            "p02.tsv",
            "p03.tsv",
            "--methods",
            "synergy,least-squares",
            "--per-dof",
            "--json",
            "s.json",
        ],
        d,
    ));
    assert!(
        eval.contains("synergy") && eval.contains("least-squares") && eval.contains("±"),
        "{eval}"
    );
    let scores: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("s.json")).unwrap()).unwrap();
    assert_eq!(scores["cells"].as_array().unwrap().len(), 4);
    let r2 = scores["summary"][0]["clean"]["mean"].as_f64().unwrap();
    assert!(r2 > 0.3 && r2 <= 1.0, "synergy R² {r2}");

    ok(&bomi(&["apply", "m.json", "p02.tsv", "--out", "u.tsv"], d));
    let u = std::fs::read_to_string(d.join("u.tsv")).unwrap();
    assert_eq!(u.lines().next().unwrap(), "time\tcmd.roll\tcmd.pitch");
    let table = std::fs::read_to_string(d.join("p02.tsv")).unwrap();
    assert_eq!(u.lines().count(), table.lines().count());
}

#[test]
fn the_same_participant_is_the_same_file() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for out in ["a.tsv", "b.tsv"] {
        ok(&bomi(
            &[
                "synth",
                "--robot",
                "quadrotor",
                "--participant",
                "4",
                "--seed",
                "9",
                "--out",
                out,
            ],
            d,
        ));
    }
    assert_eq!(
        std::fs::read(d.join("a.tsv")).unwrap(),
        std::fs::read(d.join("b.tsv")).unwrap()
    );
}

#[test]
fn protocol_writes_json_and_tsv() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(&bomi(
        &[
            "protocol",
            "--robot",
            "manipulator",
            "--reps",
            "1",
            "--out",
            "p.json",
        ],
        d,
    ));
    let p: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("p.json")).unwrap()).unwrap();
    // 6 DoFs × 2 signs × (rest + manoeuvre) + the final rest.
    assert_eq!(p["intervals"].as_array().unwrap().len(), 6 * 2 * 2 + 1);
    ok(&bomi(
        &["protocol", "--robot", "fixed-wing-2", "--out", "p.tsv"],
        d,
    ));
    assert!(std::fs::read_to_string(d.join("p.tsv"))
        .unwrap()
        .starts_with("start\tend\tphase"));
}

#[test]
fn user_robot_profiles_work_end_to_end() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(
        d.join("rover.toml"),
        "name = \"rover\"\n[[dof]]\nname = \"forward\"\nunit = \"m/s\"\nmin = -1\nmax = 1\namplitude = 0.5\n[[dof]]\nname = \"turn\"\nunit = \"rad/s\"\nmin = -1\nmax = 1\namplitude = 0.5\n",
    )
    .unwrap();
    ok(&bomi(
        &["synth", "--robot-file", "rover.toml", "--out", "r.tsv"],
        d,
    ));
    let fit = ok(&bomi(
        &["fit", "r.tsv", "--method", "synergy", "--out", "m.json"],
        d,
    ));
    assert!(fit.contains("forward") && fit.contains("turn"), "{fit}");
}

#[test]
fn bad_input_exits_2_with_a_message() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(&bomi(
        &["synth", "--robot", "fixed-wing-2", "--out", "p.tsv"],
        d,
    ));

    let e = bad(&bomi(
        &["fit", "p.tsv", "--method", "svm", "--out", "m.json"],
        d,
    ));
    assert!(e.contains("svm") && e.contains("synergy-reduced"), "{e}");
    let e = bad(&bomi(&["protocol", "--robot", "blimp"], d));
    assert!(e.contains("blimp") && e.contains("quadrotor"), "{e}");
    let e = bad(&bomi(&["evaluate", "p.tsv", "--noise", "1furlong"], d));
    assert!(e.contains("1furlong"), "{e}");
    let e = bad(&bomi(&["evaluate", "p.tsv", "--cv", "shuffle"], d));
    assert!(e.contains("shuffle"), "{e}");
    let e = bad(&bomi(&["fit", "missing.tsv", "--out", "m.json"], d));
    assert!(e.contains("missing.tsv"), "{e}");

    // A corrupted cell names the file, line and column.
    let text = std::fs::read_to_string(d.join("p.tsv")).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let cells: Vec<&str> = lines[5].split('\t').collect();
    let mut cells: Vec<String> = cells.iter().map(|s| s.to_string()).collect();
    cells[1] = "abc".into();
    lines[5] = cells.join("\t");
    std::fs::write(d.join("broken.tsv"), lines.join("\n")).unwrap();
    let e = bad(&bomi(&["fit", "broken.tsv", "--out", "m.json"], d));
    assert!(
        e.contains("broken.tsv") && e.contains("line 6") && e.contains("abc"),
        "{e}"
    );
    // `evaluate` reads its inputs in parallel but names the first bad one given.
    let e = bad(&bomi(
        &["evaluate", "p.tsv", "broken.tsv", "p.tsv", "missing.tsv"],
        d,
    ));
    assert!(
        e.contains("broken.tsv") && !e.contains("missing.tsv"),
        "{e}"
    );

    // A mapping applied to a table without its features.
    ok(&bomi(&["fit", "p.tsv", "--out", "m.json"], d));
    std::fs::write(d.join("other.tsv"), "time\tfoo.x\n0\t1\n").unwrap();
    let e = bad(&bomi(
        &["apply", "m.json", "other.tsv", "--out", "u.tsv"],
        d,
    ));
    assert!(e.contains("torso.roll"), "{e}");
    let e = bad(&bomi(&["synth", "--participant", "0", "--out", "z.tsv"], d));
    assert!(e.contains("participant"), "{e}");
}

#[test]
fn a_small_demo_writes_a_report() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let out = ok(&bomi(
        &[
            "demo",
            "--participants",
            "2",
            "--robots",
            "fixed-wing-2,quadrotor",
            "--methods",
            "synergy,synergy-reduced,least-squares",
            "--out",
            "rep",
        ],
        d,
    ));
    assert!(
        out.contains("synergy-reduced") && out.contains("report"),
        "{out}"
    );
    let html = std::fs::read_to_string(d.join("rep/report.html")).unwrap();
    assert!(html.contains("<svg") && html.contains("quadrotor"));
    assert!(html.contains("Teleoperation in silico"));
    assert!(d.join("rep/fig7-teleoperation.svg").is_file());
    assert!(out.contains("closed-loop trials"), "{out}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("rep/summary.json")).unwrap())
            .unwrap();
    assert!(summary.is_object());
    assert_eq!(summary["trials"].as_array().unwrap().len(), 2 * 2 * 4);
}

#[test]
fn a_closed_pipe_ends_quietly() {
    use std::io::Read;
    use std::process::Stdio;
    let mut child = Command::new(env!("CARGO_BIN_EXE_bomi"))
        .args(["protocol", "--robot", "manipulator", "--reps", "50"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = [0u8; 16];
    child.stdout.take().unwrap().read_exact(&mut first).unwrap();
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert_ne!(out.status.code(), Some(101));
}
