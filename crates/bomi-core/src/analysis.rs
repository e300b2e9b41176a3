//! Cohort analyses from the paper (DESIGN.md §5): per-dataset records of a cohort or a
//! study, and the summaries drawn from them — R² per method and representation, gimbal
//! lock per segment, the body segments each robot's synergies use, and inter-subject
//! variability of the synergy coefficients; the questionnaires of a user study
//! ([`questionnaire`]: NASA-TLX and interface preference); building a record from a
//! dataset and the imitation trace of a recording ([`records`]); and two groups compared
//! with the test their design calls for ([`compare`]).

pub mod compare;
pub mod questionnaire;
pub mod records;

pub use compare::{compare_groups, holm_family, Design, GroupComparison};

pub use questionnaire::{
    preference_counts, tlx_scores, Answer, QuestionnaireRecord, Tlx, NASA_TLX, PREFERENCE,
    TLX_COMPARISONS, TLX_SUBSCALES,
};
pub use records::{
    dataset_record, imitation_trace, FittedRecord, ImitationTrace, RecordSettings,
    DEFAULT_REDUCED_K,
};

use serde::{Deserialize, Serialize};

use crate::eval::{Cell, MeanSd};
use crate::gimbal::GimbalReport;
use crate::mapping::Synergy;

/// One participant's imitation of one robot, in one representation: its size, gimbal
/// lock, every method's cross-validated scores, and the synergies fitted on all of it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DatasetRecord {
    /// Participant id (`sub-01`, …).
    pub participant: String,
    /// Robot profile name.
    pub robot: String,
    /// Representation name (`torso-hands`, `full-angles`).
    pub representation: String,
    /// Feature names of the representation.
    pub features: Vec<String>,
    /// Number of samples.
    pub samples: usize,
    /// Gimbal-lock analysis of the dataset's Euler triples.
    pub gimbal: GimbalReport,
    /// Every method's scores (one [`Cell`] per method).
    pub cells: Vec<Cell>,
    /// The full synergies fitted on the whole dataset (coefficients per DoF).
    pub synergies: Vec<Synergy>,
    /// The reduced synergies fitted on the whole dataset (kept variables per DoF).
    pub reduced: Vec<Synergy>,
}

/// R² of one method over a set of records, clean and noisy.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MethodScore {
    /// The method.
    pub method: String,
    /// Clean R² over the records.
    pub clean: MeanSd,
    /// Noisy R² over the records, when evaluated.
    pub noisy: Option<MeanSd>,
    /// The clean R² of each record, in record order.
    pub values: Vec<f64>,
}

/// The records of one robot in one representation.
pub fn select<'a>(
    records: &'a [DatasetRecord],
    robot: Option<&str>,
    representation: &str,
) -> Vec<&'a DatasetRecord> {
    records
        .iter()
        .filter(|r| r.representation == representation && robot.is_none_or(|b| r.robot == b))
        .collect()
}

/// Each method's R² over `records` (methods in the order of the first record).
pub fn method_scores(records: &[&DatasetRecord]) -> Vec<MethodScore> {
    let Some(first) = records.first() else {
        return vec![];
    };
    first
        .cells
        .iter()
        .map(|c| {
            let mine: Vec<&Cell> = records
                .iter()
                .filter_map(|r| r.cells.iter().find(|x| x.method == c.method))
                .collect();
            let values: Vec<f64> = mine.iter().map(|x| x.clean.r2).collect();
            let noisy: Option<Vec<f64>> = mine
                .iter()
                .map(|x| x.noisy.as_ref().map(|s| s.r2))
                .collect();
            MethodScore {
                method: c.method.clone(),
                clean: MeanSd::of(&values),
                noisy: noisy.map(|v| MeanSd::of(&v)),
                values,
            }
        })
        .collect()
}

/// The segment a feature belongs to: the part of its name before the last `.`.
pub fn segment_of(feature: &str) -> &str {
    feature.rsplit_once('.').map_or(feature, |(s, _)| s)
}

/// Gimbal lock per segment: for each Euler triple label, how many of `records` come near
/// lock, and how many records are near lock anywhere.
pub fn gimbal_counts(records: &[&DatasetRecord]) -> (Vec<(String, usize)>, usize) {
    let mut per: Vec<(String, usize)> = Vec::new();
    for r in records {
        for t in &r.gimbal.triples {
            match per.iter_mut().find(|(l, _)| *l == t.label) {
                Some(e) => e.1 += t.near_lock as usize,
                None => per.push((t.label.clone(), t.near_lock as usize)),
            }
        }
    }
    let total = records.iter().filter(|r| r.gimbal.near_lock).count();
    (per, total)
}

/// The body segments the reduced synergies of `records` use: for each segment, the share
/// of records in which at least one DoF's reduced synergy keeps one of its variables.
/// Sorted by share, largest first.
pub fn relevant_segments(records: &[&DatasetRecord]) -> Vec<(String, f64)> {
    let mut counts: Vec<(String, usize)> = Vec::new();
    for r in records {
        let mut used: Vec<&str> = r
            .reduced
            .iter()
            .flat_map(|s| s.kept_names.iter().map(|n| segment_of(n)))
            .collect();
        used.sort_unstable();
        used.dedup();
        for seg in used {
            match counts.iter_mut().find(|(s, _)| s == seg) {
                Some(e) => e.1 += 1,
                None => counts.push((seg.to_string(), 1)),
            }
        }
    }
    let n = records.len().max(1) as f64;
    let mut out: Vec<(String, f64)> = counts.into_iter().map(|(s, c)| (s, c as f64 / n)).collect();
    out.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    out
}

/// The mean number of distinct segments the reduced synergies of a record use.
pub fn mean_segments_used(records: &[&DatasetRecord]) -> f64 {
    let counts: Vec<f64> = records
        .iter()
        .map(|r| {
            let mut used: Vec<&str> = r
                .reduced
                .iter()
                .flat_map(|s| s.kept_names.iter().map(|n| segment_of(n)))
                .collect();
            used.sort_unstable();
            used.dedup();
            used.len() as f64
        })
        .collect();
    crate::eval::mean(&counts)
}

/// Inter-subject variability: each record's Euclidean distance between its full-synergy
/// coefficient vector (all DoFs concatenated) and the element-wise median over `records`.
/// Synergies are oriented to rise with their command, so signs are comparable.
pub fn synergy_deviation(records: &[&DatasetRecord]) -> Vec<(String, f64)> {
    let vectors: Vec<Vec<f64>> = records
        .iter()
        .map(|r| {
            r.synergies
                .iter()
                .flat_map(|s| s.coefficients.iter().copied())
                .collect()
        })
        .collect();
    let len = vectors.iter().map(Vec::len).min().unwrap_or(0);
    let median: Vec<f64> = (0..len)
        .map(|i| {
            let mut col: Vec<f64> = vectors.iter().map(|v| v[i]).collect();
            col.sort_by(f64::total_cmp);
            let m = col.len();
            if m % 2 == 1 {
                col[m / 2]
            } else {
                0.5 * (col[m / 2 - 1] + col[m / 2])
            }
        })
        .collect();
    records
        .iter()
        .zip(&vectors)
        .map(|(r, v)| {
            let dist = v[..len]
                .iter()
                .zip(&median)
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f64>()
                .sqrt();
            (r.participant.clone(), dist)
        })
        .collect()
}

/// Mean absolute synergy coefficient per (DoF, feature) over `records`: the "which body
/// variables each robot's synergies use" figure. Rows are DoFs, columns features.
pub fn mean_abs_coefficients(records: &[&DatasetRecord]) -> Vec<(String, Vec<f64>)> {
    let Some(first) = records.first() else {
        return vec![];
    };
    first
        .synergies
        .iter()
        .enumerate()
        .map(|(j, s)| {
            let p = s.coefficients.len();
            let mut acc = vec![0.0; p];
            for r in records {
                if let Some(sj) = r.synergies.get(j) {
                    for (a, c) in acc.iter_mut().zip(&sj.coefficients) {
                        *a += c.abs();
                    }
                }
            }
            let n = records.len() as f64;
            (s.dof.clone(), acc.into_iter().map(|a| a / n).collect())
        })
        .collect()
}

/// The conditions of the closed-loop comparison, in the order reports list them: the BoMI
/// with the reduced synergy, the full synergy and least squares (all fitted on the
/// `torso-hands` dataset), and the remote controller.
pub const TRIAL_CONDITIONS: [&str; 4] = ["synergy-reduced", "synergy", "least-squares", "remote"];

/// One closed-loop trial of one participant with one robot in one condition.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialRecord {
    /// Participant id (`sub-01`, …).
    pub participant: String,
    /// Robot profile name.
    pub robot: String,
    /// The condition: a mapping method driven through the BoMI (`synergy-reduced`,
    /// `synergy`, `least-squares`) or `remote`.
    pub condition: String,
    /// The task (`gates`, `peg`).
    pub task: String,
    /// Whether the task was completed before the time ran out.
    pub completed: bool,
    /// The task's main metric, lower is better: for a fixed-wing the mean distance from
    /// the gate centre over the gates crossed (m; `None` when no gate was crossed); for
    /// a quadrotor the total time through the gates, and for the arm the total time to
    /// do every hole (s) — for an uncompleted trial the time run, a lower bound
    /// (`completed` says which).
    pub score: Option<f64>,
    /// What `score` is (`mean distance to gate centre (m)`, `total time (s)`).
    pub score_name: String,
    /// Gates hit (passed inside their circle) or holes done.
    pub hits: usize,
    /// Gates or holes of the course.
    pub targets: usize,
    /// Simulated time run, s.
    pub time_s: f64,
}

/// One condition's trials of one robot ([`trial_scores`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialScore {
    /// The condition.
    pub condition: String,
    /// The score over the trials that have one (`None` when none has).
    pub score: Option<MeanSd>,
    /// Share of the trials that completed the task, in [0, 1].
    pub completion: f64,
    /// Trials.
    pub trials: usize,
    /// Trials with a score.
    pub scored: usize,
    /// Mean hits (gates hit or holes done) per trial.
    pub mean_hits: f64,
}

/// Each condition's score (mean ± sd over the trials with a score) and completion share
/// over the trials of `robot`; conditions in [`TRIAL_CONDITIONS`] order, then any other
/// in order of first appearance. Conditions without trials are left out.
pub fn trial_scores(trials: &[TrialRecord], robot: &str) -> Vec<TrialScore> {
    let mine: Vec<&TrialRecord> = trials.iter().filter(|t| t.robot == robot).collect();
    let mut conditions: Vec<&str> = TRIAL_CONDITIONS
        .iter()
        .copied()
        .filter(|c| mine.iter().any(|t| t.condition == *c))
        .collect();
    for t in &mine {
        if !conditions.contains(&t.condition.as_str()) {
            conditions.push(&t.condition);
        }
    }
    conditions
        .into_iter()
        .map(|c| {
            let of: Vec<&&TrialRecord> = mine.iter().filter(|t| t.condition == c).collect();
            let scores: Vec<f64> = of.iter().filter_map(|t| t.score).collect();
            let n = of.len() as f64;
            TrialScore {
                condition: c.to_string(),
                score: (!scores.is_empty()).then(|| MeanSd::of(&scores)),
                completion: of.iter().filter(|t| t.completed).count() as f64 / n,
                trials: of.len(),
                scored: scores.len(),
                mean_hits: of.iter().map(|t| t.hits as f64).sum::<f64>() / n,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gimbal::{GimbalReport, TripleLock};

    fn syn(dof: &str, coef: Vec<f64>, kept: &[&str]) -> Synergy {
        Synergy {
            dof: dof.into(),
            kept: vec![],
            kept_names: kept.iter().map(|s| s.to_string()).collect(),
            coefficients: coef,
            explained_variance: 0.9,
            correlation: 0.9,
            samples: 10,
            flag: None,
        }
    }

    fn record(id: &str, coef: Vec<f64>, kept: &[&str], lock: bool) -> DatasetRecord {
        DatasetRecord {
            participant: id.into(),
            robot: "fixed-wing-2".into(),
            representation: "torso-hands".into(),
            features: vec!["torso.roll".into(), "left_hand.x".into()],
            samples: 10,
            gimbal: GimbalReport {
                triples: vec![TripleLock {
                    label: "torso".into(),
                    near_lock: lock,
                    longest_s: 0.0,
                    fraction: 0.0,
                    max_abs_pitch: 0.0,
                }],
                near_lock: lock,
            },
            cells: vec![],
            synergies: vec![syn("roll", coef, kept)],
            reduced: vec![syn("roll", vec![], kept)],
        }
    }

    #[test]
    fn segments_gimbal_and_deviation() {
        let recs = [
            record("a", vec![1.0, 0.0], &["torso.roll"], true),
            record("b", vec![0.0, 1.0], &["torso.roll", "left_hand.x"], false),
            record("c", vec![1.0, 0.0], &["torso.roll"], false),
        ];
        let refs: Vec<&DatasetRecord> = recs.iter().collect();
        let seg = relevant_segments(&refs);
        assert_eq!(seg[0], ("torso".to_string(), 1.0));
        assert!((seg[1].1 - 1.0 / 3.0).abs() < 1e-15);
        assert!((mean_segments_used(&refs) - 4.0 / 3.0).abs() < 1e-15);
        let (per, total) = gimbal_counts(&refs);
        assert_eq!((per[0].1, total), (1, 1));
        // The median is (1, 0): a and c sit on it, b is √2 away.
        let dev = synergy_deviation(&refs);
        assert_eq!(dev[0].1, 0.0);
        assert!((dev[1].1 - 2f64.sqrt()).abs() < 1e-15);
        let mean = mean_abs_coefficients(&refs);
        assert!((mean[0].1[0] - 2.0 / 3.0).abs() < 1e-15);
        assert_eq!(segment_of("right_hand.x"), "right_hand");
    }

    fn trial(robot: &str, condition: &str, score: Option<f64>, completed: bool) -> TrialRecord {
        TrialRecord {
            participant: "sub-01".into(),
            robot: robot.into(),
            condition: condition.into(),
            task: "gates".into(),
            completed,
            score,
            score_name: "total time (s)".into(),
            hits: completed as usize * 2,
            targets: 2,
            time_s: score.unwrap_or(60.0),
        }
    }

    #[test]
    fn trial_scores_per_condition() {
        let trials = [
            trial("quadrotor", "remote", Some(10.0), true),
            trial("quadrotor", "synergy", Some(20.0), true),
            trial("quadrotor", "synergy", Some(30.0), false),
            trial("quadrotor", "synergy", None, false),
            trial("quadrotor", "synergy", Some(40.0), true),
            trial("fixed-wing", "synergy", Some(1.0), true),
        ];
        let s = trial_scores(&trials, "quadrotor");
        // Conditions in the reports' order, not the records'.
        let names: Vec<&str> = s.iter().map(|t| t.condition.as_str()).collect();
        assert_eq!(names, ["synergy", "remote"]);
        // Scores 20, 30, 40: mean 30, sample sd 10; 2 of 4 completed.
        let m = s[0].score.unwrap();
        assert!((m.mean - 30.0).abs() < 1e-12 && (m.sd - 10.0).abs() < 1e-12);
        assert_eq!((s[0].trials, s[0].scored), (4, 3));
        assert_eq!(s[0].completion, 0.5);
        assert_eq!(s[0].mean_hits, 1.0);
        assert_eq!(
            s[1].score,
            Some(MeanSd {
                mean: 10.0,
                sd: 0.0
            })
        );
        assert_eq!(s[1].completion, 1.0);
        assert!(trial_scores(&trials, "manipulator").is_empty());
        let back: TrialRecord =
            serde_json::from_str(&serde_json::to_string(&trials[3]).unwrap()).unwrap();
        assert_eq!(back, trials[3]);
    }
}
