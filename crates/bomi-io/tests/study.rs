//! The study folder: creating, registering participants and sessions, appending trials
//! and questionnaires, reading them back, and the problems `check` finds.

use bomi_core::analysis::{Answer, QuestionnaireRecord, Tlx, TrialRecord};
use bomi_io::study::{check, Study, StudyData, StudyError, TRIALS};

fn trial(p: &str, condition: &str, score: Option<f64>) -> TrialRecord {
    TrialRecord {
        participant: p.into(),
        robot: "quadrotor".into(),
        condition: condition.into(),
        task: "gates".into(),
        completed: true,
        score,
        score_name: "total time (s)".into(),
        hits: 3,
        targets: 4,
        time_s: 31.5,
    }
}

fn tlx(p: &str, condition: &str, weights: Option<[u32; 6]>) -> QuestionnaireRecord {
    QuestionnaireRecord {
        participant: p.into(),
        session: "ses-01".into(),
        robot: "quadrotor".into(),
        condition: Some(condition.into()),
        answer: Answer::NasaTlx(Tlx::new([70.0, 20.0, 50.0, 30.0, 60.0, 40.0], weights).unwrap()),
    }
}

#[test]
fn create_is_idempotent_and_open_checks() {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path().join("study");
    assert!(matches!(
        Study::open(&root),
        Err(StudyError::NotAStudy { .. })
    ));
    let s = Study::create(&root).unwrap();
    s.add_participant("sub-01").unwrap();
    // A second create keeps what is there.
    let s = Study::create(&root).unwrap();
    assert_eq!(s.participants().unwrap().len(), 1);
    assert_eq!(Study::open(&root).unwrap().root(), root);
    let desc = std::fs::read_to_string(root.join("dataset_description.json")).unwrap();
    assert!(desc.contains("\"bomi\"") && desc.contains("BIDSVersion"));
    let plain = dir.path().join("plain");
    std::fs::create_dir(&plain).unwrap();
    let e = Study::open(&plain).unwrap_err().to_string();
    assert!(
        e.contains("not a bomi study") && e.contains("bomi study init"),
        "{e}"
    );
}

#[test]
fn participants_sessions_and_attributes() {
    let dir = tempfile::tempdir().unwrap();
    let s = Study::create(dir.path()).unwrap();
    s.add_participant("01").unwrap();
    s.add_participant("sub-01").unwrap();
    s.add_participant_with("sub-02", &[("age".into(), "31".into())])
        .unwrap();
    s.add_participant_with("sub-01", &[("handedness".into(), "right".into())])
        .unwrap();
    let p = s.participants().unwrap();
    assert_eq!(p.len(), 2);
    assert_eq!(p[0].id, "sub-01");
    assert_eq!(
        p[0].attributes,
        vec![
            ("age".to_string(), "n/a".to_string()),
            ("handedness".to_string(), "right".to_string())
        ]
    );
    assert_eq!(p[1].attributes[0].1, "31");
    assert!(s.add_participant("sub_3").is_err());
    let d = s.session_dir("sub-03", "02").unwrap();
    assert!(d.ends_with("sub-03/ses-02") && d.is_dir());
    assert!(s.has_participant("sub-03").unwrap());
    assert_eq!(s.sessions("sub-03").unwrap(), ["ses-02"]);
}

#[test]
fn trials_count_runs_and_read_back() {
    let dir = tempfile::tempdir().unwrap();
    let s = Study::create(dir.path()).unwrap();
    s.append_trial(&trial("sub-01", "synergy", Some(30.0)), "ses-01")
        .unwrap();
    s.append_trial(&trial("sub-01", "synergy", None), "ses-01")
        .unwrap();
    s.append_trial(&trial("sub-01", "remote", Some(20.0)), "ses-01")
        .unwrap();
    let text = std::fs::read_to_string(dir.path().join(TRIALS)).unwrap();
    let runs: Vec<&str> = text
        .lines()
        .skip(1)
        .map(|l| l.split('\t').nth(2).unwrap())
        .collect();
    assert_eq!(runs, ["1", "2", "1"]);
    assert!(s.has_participant("sub-01").unwrap());
    let data = StudyData::load(&s, None).unwrap();
    assert_eq!(data.trials.len(), 3);
    assert_eq!(data.trials[1].run, 2);
    assert_eq!(data.trials[1].trial, trial("sub-01", "synergy", None));
    assert_eq!(data.trials[0].trial.score, Some(30.0));
    let mut bad = trial("sub-01", "synergy", Some(f64::NAN));
    assert!(s.append_trial(&bad, "ses-01").is_err());
    bad.score = Some(1.0);
    bad.condition = "a\tb".into();
    assert!(s.append_trial(&bad, "ses-01").is_err());
}

#[test]
fn questionnaires_need_known_participants_and_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let s = Study::create(dir.path()).unwrap();
    let e = s
        .append_questionnaire(&tlx("sub-09", "synergy", None))
        .unwrap_err();
    assert!(matches!(e, StudyError::UnknownParticipant { .. }));
    s.add_participant("sub-01").unwrap();
    let weighted = tlx("sub-01", "synergy", Some([5, 0, 3, 2, 4, 1]));
    s.append_questionnaire(&weighted).unwrap();
    let pref = QuestionnaireRecord {
        participant: "sub-01".into(),
        session: "ses-01".into(),
        robot: "quadrotor".into(),
        condition: None,
        answer: Answer::Preference {
            preferred: "synergy-reduced".into(),
        },
    };
    s.append_questionnaire(&pref).unwrap();
    let text = std::fs::read_to_string(dir.path().join("questionnaires.tsv")).unwrap();
    // Raw 45, weighted 56 (hand computed in bomi-core's tests).
    assert!(
        text.lines().nth(1).unwrap().contains("5,0,3,2,4,1\t45\t56"),
        "{text}"
    );
    let data = StudyData::load(&s, None).unwrap();
    assert_eq!(data.questionnaires, vec![weighted, pref]);
    assert!(data
        .problems
        .iter()
        .all(|p| !p.file.ends_with("questionnaires.tsv")));
    let _ = check(&s).unwrap();
}
