//! The study report: files, figures, captions, summary numbers and the terminal table, on
//! hand-made records (2 robots × 2 representations × 3 participants, 2 methods).

use std::path::Path;

use bomi_core::analysis::{DatasetRecord, TrialRecord};
use bomi_core::eval::{Cell, CvScore};
use bomi_core::gimbal::{GimbalReport, TripleLock};
use bomi_core::mapping::Synergy;
use bomi_io::report::{summary_table, write_report, ReportError, ReportInput};
use serde_json::Value;

const ROBOTS: [(&str, &[&str]); 2] = [
    ("fixed-wing-2", &["roll", "pitch"]),
    ("quadrotor", &["forward", "lateral", "vertical"]),
];
const REPS: [&str; 2] = ["full-angles", "torso-hands"];
const METHODS: [&str; 2] = ["synergy", "least-squares"];

/// Clean R² of participant `i`: a base per robot, representation and method, plus 0.1 i,
/// so that over the 3 participants the mean is base + 0.1 and the sd 0.1.
fn base(robot: usize, rep: usize, method: usize) -> f64 {
    0.5 + 0.2 * robot as f64 - 0.1 * rep as f64 - 0.3 * method as f64
}

/// Noisy R²: least squares collapses far below −1 (−2.5 − i); the synergy loses 0.05.
fn noisy(clean: f64, method: usize, i: usize) -> f64 {
    if method == 1 {
        -2.5 - i as f64
    } else {
        clean - 0.05
    }
}

fn score(r2: f64, dofs: usize) -> CvScore {
    CvScore {
        r2_per_dof: vec![r2; dofs],
        r2,
        folds: vec![vec![r2; dofs]; 2],
    }
}

fn features(rep: &str) -> Vec<String> {
    let segments: &[&str] = if rep == "full-angles" {
        &["torso", "left_upper_arm", "right_upper_arm", "right_hand"]
    } else {
        &["torso", "left_hand", "right_hand"]
    };
    segments
        .iter()
        .flat_map(|s| ["roll", "pitch", "yaw"].map(|a| format!("{s}.{a}")))
        .collect()
}

fn synergy(dof: &str, coefficients: Vec<f64>, names: &[String]) -> Synergy {
    let kept: Vec<usize> = (0..coefficients.len())
        .filter(|&k| coefficients[k] != 0.0)
        .collect();
    Synergy {
        dof: dof.into(),
        kept_names: kept.iter().map(|&k| names[k].clone()).collect(),
        kept,
        coefficients,
        explained_variance: 0.8,
        correlation: 0.9,
        samples: 1200,
        flag: None,
    }
}

/// Participant `i`'s record for robot `b` in representation `rep`: DoF j uses feature
/// (j + i) mod p with weight 0.8 and the torso roll with 0.6; the reduced synergy keeps
/// only the first. Full angles come near lock on the right upper arm for participants 0
/// and 1; torso + hands never do.
fn record(b: usize, rep: usize, i: usize) -> DatasetRecord {
    let (robot, dofs) = ROBOTS[b];
    let names = features(REPS[rep]);
    let p = names.len();
    let cells = METHODS
        .iter()
        .enumerate()
        .map(|(m, method)| {
            let clean = base(b, rep, m) + 0.1 * i as f64;
            Cell {
                dataset: format!("sub-0{i}_{robot}"),
                method: method.to_string(),
                dofs: dofs.iter().map(|d| d.to_string()).collect(),
                clean: score(clean, dofs.len()),
                noisy: Some(score(noisy(clean, m, i), dofs.len())),
            }
        })
        .collect();
    let full: Vec<Synergy> = dofs
        .iter()
        .enumerate()
        .map(|(j, d)| {
            let mut w = vec![0.0; p];
            w[(j + i + 1) % p] = 0.8;
            w[0] = 0.6;
            synergy(d, w, &names)
        })
        .collect();
    let reduced: Vec<Synergy> = dofs
        .iter()
        .enumerate()
        .map(|(j, d)| {
            let mut w = vec![0.0; p];
            w[(j + i + 1) % p] = 1.0;
            synergy(d, w, &names)
        })
        .collect();
    let triples: Vec<TripleLock> = names
        .iter()
        .step_by(3)
        .map(|f| {
            let label = f.rsplit_once('.').unwrap().0.to_string();
            let near_lock = rep == 0 && label == "right_upper_arm" && i < 2;
            TripleLock {
                label,
                near_lock,
                longest_s: if near_lock { 0.3 } else { 0.0 },
                fraction: 0.0,
                max_abs_pitch: 1.5,
            }
        })
        .collect();
    DatasetRecord {
        participant: format!("sub-0{}", i + 1),
        robot: robot.into(),
        representation: REPS[rep].into(),
        features: names,
        samples: 3000,
        gimbal: GimbalReport {
            near_lock: triples.iter().any(|t| t.near_lock),
            triples,
        },
        cells,
        synergies: full,
        reduced,
    }
}

fn records() -> Vec<DatasetRecord> {
    let mut out = vec![];
    for b in 0..ROBOTS.len() {
        for rep in 0..REPS.len() {
            for i in 0..3 {
                out.push(record(b, rep, i));
            }
        }
    }
    out
}

fn input(records: &[DatasetRecord]) -> ReportInput<'_> {
    ReportInput {
        title: "bomi demo".into(),
        subtitle: "3 synthetic participants × 2 robots, seed 0".into(),
        records,
        trials: &[],
        settings: vec![
            ("CV scheme".into(), "leave-one-repetition-out".into()),
            ("noise".into(), "1 cm, 1° <evaluation only>".into()),
        ],
        notes: vec!["Hand-made records for the test.".into()],
        study: Default::default(),
    }
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-9
}

/// The `scores` entry of `robot` (None: all robots) and `rep`, then its `method`.
fn method_entry<'a>(summary: &'a Value, robot: Option<&str>, rep: &str, method: &str) -> &'a Value {
    let entry = summary["scores"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["robot"].as_str() == robot && e["representation"] == rep)
        .unwrap_or_else(|| panic!("no scores for {robot:?} {rep}"));
    entry["methods"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["method"] == method)
        .unwrap_or_else(|| panic!("no {method} for {robot:?} {rep}"))
}

#[test]
fn every_figure_is_an_svg_file() {
    let recs = records();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("nested/report");
    let files = write_report(&out, &input(&recs)).unwrap();
    assert_eq!(files.dir, out);
    assert_eq!(files.figures.len(), 6);
    let names: Vec<String> = files
        .figures
        .iter()
        .map(|f| f.path.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        names,
        [
            "fig1-r2-methods.svg",
            "fig2-gimbal-lock.svg",
            "fig3-representations.svg",
            "fig4-synergy-coefficients.svg",
            "fig5-relevant-segments.svg",
            "fig6-inter-subject-variability.svg",
        ]
    );
    for (k, f) in files.figures.iter().enumerate() {
        assert_eq!(f.number, k + 1);
        assert!(f.path.starts_with(&out));
        let svg = read(&f.path);
        let head = svg.trim_start();
        assert!(
            head.starts_with("<svg") || head.starts_with("<?xml"),
            "{}",
            f.path.display()
        );
        assert!(svg.trim_end().ends_with("</svg>"), "{}", f.path.display());
        assert!(svg.contains("<text"), "{} has no text", f.path.display());
        assert!(!f.caption.is_empty() && !f.title.is_empty());
    }
    for p in files.paths() {
        assert!(p.is_file(), "{}", p.display());
    }
    assert_eq!(files.paths().len(), 8);
}

#[test]
fn html_has_captions_names_and_inline_figures() {
    let recs = records();
    let dir = tempfile::tempdir().unwrap();
    let files = write_report(dir.path(), &input(&recs)).unwrap();
    let html = read(&files.html);
    assert!(html.starts_with("<!DOCTYPE html>"));
    assert!(html.trim_end().ends_with("</html>"));
    for f in &files.figures {
        assert!(html.contains(&f.caption), "caption of figure {}", f.number);
        assert!(html.contains(&f.title), "title of figure {}", f.number);
        // Inline: the file's SVG is part of the page.
        let svg = read(&f.path);
        assert!(
            html.contains(svg.trim_end()),
            "figure {} is not inline",
            f.number
        );
    }
    assert_eq!(html.matches("<svg").count(), 6);
    for m in METHODS {
        assert!(html.contains(m), "method {m}");
    }
    for (robot, dofs) in ROBOTS {
        assert!(html.contains(robot), "robot {robot}");
        for d in dofs {
            assert!(html.contains(d), "DoF {d}");
        }
    }
    assert!(html.contains("bomi demo") && html.contains("seed 0"));
    // Settings are shown, escaped.
    assert!(html.contains("leave-one-repetition-out"));
    assert!(html.contains("&lt;evaluation only&gt;"));
    assert!(html.contains("Hand-made records for the test."));
    // Numbers: synergy, fixed-wing-2, torso-hands: 0.4 + 0.1 = 0.5 ± 0.1; negative R²
    // with a real minus sign: least squares noisy, −3.5 ± 1.
    assert!(html.contains("0.500 ± 0.100"));
    assert!(html.contains("−3.500 ± 1.000"));
    assert!(html.contains("class=\"num\""));
    // Least squares' noisy R² goes below −1: figure 1's caption says the axis is cut.
    assert!(files.figures[0].caption.contains("cut at −1"));
}

#[test]
fn summary_json_has_the_scores_and_analyses() {
    let recs = records();
    let dir = tempfile::tempdir().unwrap();
    let files = write_report(dir.path(), &input(&recs)).unwrap();
    let summary: Value = serde_json::from_str(&read(&files.summary)).unwrap();
    assert_eq!(summary["datasets"], 12);
    assert_eq!(summary["settings"]["CV scheme"], "leave-one-repetition-out");
    assert_eq!(summary["records"].as_array().unwrap().len(), 12);
    assert_eq!(summary["methods"], serde_json::json!(METHODS));
    for (b, (robot, _)) in ROBOTS.iter().enumerate() {
        for (rep_i, rep) in REPS.iter().enumerate() {
            for (m, method) in METHODS.iter().enumerate() {
                let e = method_entry(&summary, Some(robot), rep, method);
                // Hand computed: values base, base + 0.1, base + 0.2.
                let want = base(b, rep_i, m) + 0.1;
                let got = e["clean"]["mean"].as_f64().unwrap();
                assert!(close(got, want), "{robot} {rep} {method}: {got} vs {want}");
                assert!(close(e["clean"]["sd"].as_f64().unwrap(), 0.1));
                let values = e["values"].as_array().unwrap();
                assert_eq!(values.len(), 3);
                assert!(close(values[2].as_f64().unwrap(), want + 0.1));
                let noisy_mean = e["noisy"]["mean"].as_f64().unwrap();
                let want_noisy = if m == 1 { -3.5 } else { want - 0.05 };
                assert!(
                    close(noisy_mean, want_noisy),
                    "{noisy_mean} vs {want_noisy}"
                );
            }
        }
    }
    // All robots together, torso-hands, synergy: values 0.4, 0.5, 0.6, 0.6, 0.7, 0.8.
    let all = method_entry(&summary, None, "torso-hands", "synergy");
    assert!(close(all["clean"]["mean"].as_f64().unwrap(), 3.6 / 6.0));

    let gimbal = summary["gimbal"].as_array().unwrap();
    let full = gimbal
        .iter()
        .find(|g| g["representation"] == "full-angles")
        .unwrap();
    assert_eq!(full["datasets"], 6);
    assert_eq!(full["near_lock"], 4);
    let arm = full["segments"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["label"] == "right_upper_arm")
        .unwrap();
    assert_eq!(arm["near_lock"], 4);
    let th = gimbal
        .iter()
        .find(|g| g["representation"] == "torso-hands")
        .unwrap();
    assert_eq!(th["near_lock"], 0);

    // Relevant segments: fixed-wing-2 in torso-hands, reduced synergies keep feature
    // (j + i + 1) mod 9 for j = 0, 1: participants 0..2 keep features {1,2}, {2,3},
    // {3,4} → torso in 2 of 3 (features 1, 2 are torso.pitch/yaw), left_hand in 2 of 3.
    let seg = summary["segments"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["robot"] == "fixed-wing-2" && s["representation"] == "torso-hands")
        .unwrap();
    let torso = seg["relevant"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["segment"] == "torso")
        .unwrap();
    assert!(close(torso["share"].as_f64().unwrap(), 2.0 / 3.0));
    // Segments used per participant: 1, 2, 1 → 4 / 3.
    assert!(close(
        seg["mean_segments_used"].as_f64().unwrap(),
        4.0 / 3.0
    ));

    let var = summary["variability"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["robot"] == "quadrotor" && s["representation"] == "torso-hands")
        .unwrap();
    assert_eq!(var["deviation"].as_array().unwrap().len(), 3);
    assert_eq!(var["deviation"][0]["participant"], "sub-01");
}

#[test]
fn terminal_table() {
    let recs = records();
    let t = summary_table(&recs, &[]);
    assert!(t.contains('±'));
    for (robot, _) in ROBOTS {
        assert!(t.contains(robot), "{t}");
    }
    for m in METHODS {
        assert!(t.contains(m), "{t}");
    }
    assert!(t.contains("torso-hands"));
    assert!(t.contains("all robots"));
    assert!(t.contains("clean") && t.contains("noisy"));
    // synergy, fixed-wing-2, torso-hands: 0.5 ± 0.1; least squares noisy: −3.5 ± 1.
    assert!(t.contains("0.500 ± 0.100"), "{t}");
    assert!(t.contains("-3.500 ± 1.000"), "{t}");
    assert!(
        t.contains("near gimbal lock: full-angles 4 of 6 datasets, torso-hands 0 of 6"),
        "{t}"
    );
    // Columns line up: every row of the clean block has the same length in characters.
    let rows: Vec<usize> = t
        .lines()
        .filter(|l| l.starts_with("  "))
        .map(|l| l.chars().count())
        .collect();
    assert!(rows.len() >= 4);
    assert!(rows.iter().all(|&n| n == rows[0]), "{t}");
}

#[test]
fn empty_records_say_there_is_nothing_to_show() {
    let dir = tempfile::tempdir().unwrap();
    let files = write_report(dir.path(), &input(&[])).unwrap();
    assert!(files.figures.is_empty());
    let html = read(&files.html);
    assert!(html.contains("Nothing to show"));
    assert!(html.contains("leave-one-repetition-out"));
    let summary: Value = serde_json::from_str(&read(&files.summary)).unwrap();
    assert_eq!(summary["datasets"], 0);
    assert_eq!(summary["scores"], serde_json::json!([]));
    assert!(summary_table(&[], &[]).contains("nothing to show"));
}

#[test]
fn records_without_scores_or_synergies_still_report() {
    // One representation, no cells, no synergies, no triples: figures say "no …".
    let mut recs = records();
    recs.retain(|r| r.representation == "full-angles");
    for r in &mut recs {
        r.cells.clear();
        r.synergies.clear();
        r.reduced.clear();
        r.gimbal.triples.clear();
        r.gimbal.near_lock = false;
    }
    let dir = tempfile::tempdir().unwrap();
    let files = write_report(dir.path(), &input(&recs)).unwrap();
    assert_eq!(files.figures.len(), 6);
    let fig1 = read(&files.figures[0].path);
    assert!(fig1.contains("no method scores"));
    assert!(summary_table(&recs, &[]).contains("near gimbal lock: full-angles 0 of 6 datasets"));
}

#[test]
fn report_is_deterministic_and_overwrites() {
    let recs = records();
    let dir = tempfile::tempdir().unwrap();
    let a = write_report(dir.path(), &input(&recs)).unwrap();
    let first: Vec<String> = a.paths().iter().map(|p| read(p)).collect();
    let b = write_report(dir.path(), &input(&recs)).unwrap();
    let second: Vec<String> = b.paths().iter().map(|p| read(p)).collect();
    assert_eq!(first, second);
}

#[test]
fn io_errors_name_the_path() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("not-a-folder");
    std::fs::write(&file, "x").unwrap();
    let recs = records();
    let err = write_report(&file, &input(&recs)).unwrap_err();
    assert!(matches!(err, ReportError::Io { .. }), "{err:?}");
    assert!(err.to_string().contains("not-a-folder"), "{err}");
}

fn trial(participant: usize, robot: &str, condition: &str, score: f64, done: bool) -> TrialRecord {
    TrialRecord {
        participant: format!("sub-{participant:02}"),
        robot: robot.into(),
        condition: condition.into(),
        task: "gates".into(),
        completed: done,
        score: Some(score),
        score_name: if robot == "quadrotor" {
            "total time (s)".into()
        } else {
            "mean distance to gate centre (m)".into()
        },
        hits: 5,
        targets: 6,
        time_s: 60.0,
    }
}

#[test]
fn trials_give_figure_7_a_table_and_summary_entries() {
    let recs = records();
    let mut trials = vec![];
    for (robot, _) in ROBOTS {
        for i in 1..=3 {
            let k = i as f64;
            trials.push(trial(i, robot, "synergy-reduced", 10.0 * k, true));
            trials.push(trial(i, robot, "remote", 2.0 * k, i != 3));
        }
    }
    let dir = tempfile::tempdir().unwrap();
    let files = write_report(
        dir.path(),
        &ReportInput {
            trials: &trials,
            ..input(&recs)
        },
    )
    .unwrap();
    assert_eq!(files.figures.len(), 7);
    let fig = &files.figures[6];
    assert_eq!(fig.number, 7);
    assert!(fig.path.ends_with("fig7-teleoperation.svg"));
    assert!(fig.title.starts_with("Teleoperation"));
    assert!(fig.caption.contains("Lower is better"));
    assert!(fig.caption.contains("quadrotor: total time (s)"));
    let svg = read(&fig.path);
    assert!(svg.contains("67% done") && svg.contains("100% done"));
    let html = read(&files.html);
    assert!(html.contains("id=\"teleoperation\"") && html.contains("id=\"fig7\""));
    // Scores 10, 20, 30: 20 ± 10; remote 2, 4, 6: 4 ± 2, 2 of 3 completed.
    assert!(html.contains("20.000 ± 10.000") && html.contains("4.000 ± 2.000"));
    assert!(html.contains("<td class=\"num\">67%</td>"));
    let summary: Value = serde_json::from_str(&read(&files.summary)).unwrap();
    assert_eq!(summary["trials"].as_array().unwrap().len(), 12);
    let q = &summary["trial_scores"][1];
    assert_eq!(q["robot"], "quadrotor");
    assert_eq!(q["score"], "total time (s)");
    assert!(close(
        q["conditions"][0]["score"]["mean"].as_f64().unwrap(),
        20.0
    ));
    assert!(close(
        q["conditions"][1]["completion"].as_f64().unwrap(),
        2.0 / 3.0
    ));
    let t = summary_table(&recs, &trials);
    assert!(t.contains("closed-loop trials"), "{t}");
    assert!(
        t.contains("synergy-reduced 20.00 (100%), remote 4.00 (67%)"),
        "{t}"
    );
    // Without trials there is no figure 7 and no trial block.
    assert!(!summary_table(&recs, &[]).contains("closed-loop"));
}
