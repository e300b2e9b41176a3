//! End-to-end tests of a study folder: `bomi study init/add/list/check/tlx/preference`,
//! `synth`/`simulate --study`, and `bomi report` on a small synthetic study — every
//! figure and table rendered, every seeded problem found, bad flags refused with exit 2.

use std::path::Path;

mod common;
use common::{bad, bomi, ok};

const ROBOTS: [&str; 2] = ["fixed-wing-2", "quadrotor"];
const SHORT: [&str; 6] = ["--maneuver-s", "2", "--rest-s", "1", "--reps", "2"];

fn args<'a>(fixed: &[&'a str], extra: &[&'a str]) -> Vec<&'a str> {
    fixed.iter().chain(extra).copied().collect()
}

/// Three participants imitating two robots, trials with one robot in two conditions
/// (two runs each), NASA-TLX answers and preferences.
fn small_study(d: &Path) {
    ok(&bomi(&["study", "init", "s"], d));
    ok(&bomi(
        &[
            "study",
            "add",
            "s",
            "--participant",
            "sub-01",
            "--attr",
            "age=30",
        ],
        d,
    ));
    for p in ["1", "2", "3"] {
        for robot in ROBOTS {
            ok(&bomi(
                &args(
                    &[
                        "synth",
                        "--robot",
                        robot,
                        "--participant",
                        p,
                        "--study",
                        "s",
                    ],
                    &SHORT,
                ),
                d,
            ));
        }
        let rec = format!("s/sub-0{p}/ses-01/sub-0{p}_ses-01_robot-fixed-wing-2_imitation.mcap");
        let mapping = format!("m{p}.json");
        ok(&bomi(
            &[
                "fit",
                &rec,
                "--method",
                "synergy-reduced",
                "--out",
                &mapping,
            ],
            d,
        ));
        let trial = [
            "simulate",
            "--robot",
            "fixed-wing-2",
            "--participant",
            p,
            "--trials",
            "2",
            "--max-time",
            "8",
            "--study",
            "s",
        ];
        ok(&bomi(&args(&trial, &["--mapping", &mapping]), d));
        ok(&bomi(&args(&trial, &["--operator", "remote"]), d));
        for (condition, base) in [("synergy-reduced", 20), ("remote", 40)] {
            let v = |k: i32| (base + k * 5 + p.parse::<i32>().unwrap()).to_string();
            let (m, ph, t, pe, e, f) = (v(1), v(0), v(2), v(1), v(3), v(0));
            ok(&bomi(
                &[
                    "study",
                    "tlx",
                    "s",
                    "--participant",
                    p,
                    "--robot",
                    "fixed-wing-2",
                    "--condition",
                    condition,
                    "--mental",
                    &m,
                    "--physical",
                    &ph,
                    "--temporal",
                    &t,
                    "--performance",
                    &pe,
                    "--effort",
                    &e,
                    "--frustration",
                    &f,
                    "--weights",
                    "4,1,3,2,4,1",
                ],
                d,
            ));
        }
        ok(&bomi(
            &[
                "study",
                "preference",
                "s",
                "--participant",
                p,
                "--robot",
                "fixed-wing-2",
                "--preferred",
                "synergy-reduced",
            ],
            d,
        ));
    }
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn a_small_study_reports_every_figure_and_table_then_its_problems() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    small_study(d);
    let list = ok(&bomi(&["study", "list", "s"], d));
    assert!(
        list.contains("3 participant(s)") && list.contains("sub-01 (age=30)"),
        "{list}"
    );
    assert!(
        list.contains("2 recording(s)") && list.contains("12 trial(s)"),
        "{list}"
    );
    assert!(ok(&bomi(&["study", "check", "s"], d)).contains("no problems"));
    // Runs count up per participant, session, robot and condition.
    let trials = read(&d.join("s/trials.tsv"));
    let runs: Vec<&str> = trials
        .lines()
        .skip(1)
        .map(|l| l.split('\t').nth(2).unwrap())
        .collect();
    assert_eq!(runs[..4], ["1", "2", "1", "2"]);

    let report = [
        "report",
        "s",
        "--out",
        "rep",
        "--methods",
        "synergy,synergy-reduced,least-squares",
        "--noise",
        "none",
    ];
    let out = ok(&bomi(&report, d));
    assert!(
        out.contains("12 evaluation(s) recomputed") && out.contains("0 problem(s)"),
        "{out}"
    );
    let html = read(&d.join("rep/report.html"));
    for n in 1..=9 {
        assert!(
            html.contains(&format!("id=\"fig{n}\"")),
            "figure {n} missing"
        );
        assert!(d.join("rep").read_dir().unwrap().any(|e| e
            .unwrap()
            .file_name()
            .to_string_lossy()
            .starts_with(&format!("fig{n}-"))));
    }
    for table in [
        "R² per method, torso-hands",
        "Datasets near gimbal lock",
        "Synergies per DoF and participant",
        "Body segments per robot",
        "Distance to the median synergy",
        "Task score per condition",
        "Body variables of the imitation",
        "NASA-TLX per condition",
        "Preferred interface",
    ] {
        assert!(html.contains(table), "table `{table}` missing");
    }
    for n in [1, 3, 6, 7, 9] {
        assert!(
            html.contains(&format!("id=\"stats{n}\"")),
            "statistics of figure {n} missing"
        );
    }
    assert!(html.contains("Wilcoxon signed-rank") && html.contains("paired t-test"));
    assert!(html.contains("Test chosen: paired: the same 3 participants"));
    assert!(html.contains("No problems"));
    // Training runs: figure 7 draws the per-run curve.
    assert!(read(&d.join("rep/fig7-teleoperation.svg")).contains("mean score per run"));
    let summary: serde_json::Value =
        serde_json::from_str(&read(&d.join("rep/summary.json"))).unwrap();
    assert_eq!(summary["runs"].as_array().unwrap().len(), 12);
    assert_eq!(summary["questionnaires"].as_array().unwrap().len(), 9);
    // The recomputed evaluations were stored: a second report recomputes nothing.
    let out = ok(&bomi(&report, d));
    assert!(!out.contains("recomputed"), "{out}");

    // Seed one problem of each kind (the missing recording has two evaluations: two
    // problems).
    let ses = d.join("s/sub-02/ses-01");
    std::fs::remove_file(ses.join("sub-02_ses-01_robot-quadrotor_imitation.mcap")).unwrap();
    let mut q = read(&d.join("s/questionnaires.tsv"));
    q.push_str(
        "sub-77\tses-01\tfixed-wing-2\tn/a\tpreference\tn/a\tn/a\tn/a\tn/a\tn/a\tn/a\tn/a\tn/a\tn/a\tremote\n",
    );
    std::fs::write(d.join("s/questionnaires.tsv"), q).unwrap();
    let mut t = trials.clone();
    t.push_str("sub-03\tses-01\t3\tfixed-wing-2\tremote\tgates\tn/a\tn/a\tn/a\tn/a\tn/a\tn/a\n");
    std::fs::write(d.join("s/trials.tsv"), t).unwrap();
    ok(&bomi(&["study", "add", "s", "--participant", "sub-09"], d));

    let check = bomi(&["study", "check", "s"], d);
    assert_eq!(check.status.code(), Some(1));
    let found = String::from_utf8_lossy(&check.stdout);
    for want in [
        "recording sub-02_ses-01_robot-quadrotor_imitation.mcap is referenced but missing",
        "questionnaire of unknown participant `sub-77`",
        "trial of sub-03: no metrics",
        "participant sub-09 has no session folder",
    ] {
        assert!(found.contains(want), "`{want}` not in:\n{found}");
    }
    let out = ok(&bomi(
        &["report", "s", "--out", "rep2", "--no-recompute"],
        d,
    ));
    assert!(out.contains("5 problem(s)"), "{out}");
    let html = read(&d.join("rep2/report.html"));
    assert!(html.contains("id=\"problems\"") && html.contains("5 problem(s)"));
    assert!(html.contains("sub-77") && html.contains("no metrics"));
    // The problems leave out what they affect, not the rest.
    assert!(html.contains("id=\"fig1\"") && html.contains("id=\"fig9\""));
}

#[test]
fn bad_flags_exit_2_with_a_message() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    assert!(bad(&bomi(&["study", "list", "nowhere"], d)).contains("not a bomi study"));
    assert!(bad(&bomi(&["study", "check", "nowhere"], d)).contains("bomi study init"));
    assert!(bad(&bomi(&["report", "nowhere", "--out", "r"], d)).contains("not a bomi study"));
    ok(&bomi(&["study", "init", "s"], d));
    // init twice is fine.
    assert!(ok(&bomi(&["study", "init", "s"], d)).contains("already a study"));
    assert!(
        bad(&bomi(&["study", "add", "s", "--participant", "sub_1"], d))
            .contains("letters and digits")
    );
    assert!(bad(&bomi(
        &["study", "add", "s", "--participant", "01", "--attr", "age"],
        d
    ))
    .contains("NAME=VALUE"));
    ok(&bomi(&["study", "add", "s", "--participant", "01"], d));
    let tlx = |extra: &[&str]| {
        let mut a = vec![
            "study",
            "tlx",
            "s",
            "--participant",
            "01",
            "--robot",
            "quadrotor",
            "--condition",
            "remote",
            "--physical",
            "10",
            "--temporal",
            "20",
            "--performance",
            "30",
            "--effort",
            "40",
            "--frustration",
            "50",
        ];
        a.extend(extra);
        bomi(&a, d)
    };
    assert!(bad(&tlx(&["--mental", "120"])).contains("ratings run from 0 to 100"));
    assert!(bad(&tlx(&["--mental", "60", "--weights", "1,2,3"])).contains("six weights"));
    assert!(bad(&tlx(&["--mental", "60", "--weights", "5,5,5,0,0,1"])).contains("sum to 16"));
    assert_eq!(
        tlx(&[]).status.code(),
        Some(2),
        "a missing rating is a usage error"
    );
    let e = bad(&bomi(
        &[
            "study",
            "tlx",
            "s",
            "--participant",
            "02",
            "--robot",
            "quadrotor",
            "--condition",
            "remote",
            "--mental",
            "1",
            "--physical",
            "1",
            "--temporal",
            "1",
            "--performance",
            "1",
            "--effort",
            "1",
            "--frustration",
            "1",
        ],
        d,
    ));
    assert!(e.contains("sub-02") && e.contains("bomi study add"), "{e}");
    // 60, 10, 20, 30, 40, 50 with weights 5,0,3,2,4,1: raw 35, weighted (300+60+60+160+50)/15 = 42.
    let out = ok(&tlx(&["--mental", "60", "--weights", "5,0,3,2,4,1"]));
    assert!(out.contains("raw TLX 35.0, weighted 42.0"), "{out}");
    assert!(bad(&bomi(
        &[
            "study",
            "preference",
            "s",
            "--participant",
            "01",
            "--robot",
            "quadrotor",
            "--preferred",
            "a\tb"
        ],
        d
    ))
    .contains("tab"));
    assert!(bad(&bomi(
        &[
            "synth",
            "--robot",
            "quadrotor",
            "--study",
            "s",
            "--session",
            "x_1"
        ],
        d
    ))
    .contains("--session"));
}
