//! Questionnaires of a user study: the NASA Task Load Index (NASA-TLX) and the interface
//! preference question.
//!
//! NASA-TLX (Hart & Staveland, 1988, "Development of NASA-TLX (Task Load Index): results
//! of empirical and theoretical research", *Advances in Psychology* 52; Hart, 2006,
//! "NASA-Task Load Index (NASA-TLX); 20 years later", *Proc. HFES* 50): six subscales
//! rated from 0 to 100 — mental, physical and temporal demand, performance, effort and
//! frustration (performance runs from "good" at 0 to "poor" at 100, so that for every
//! subscale higher means more load).
//! * the *raw* TLX is the mean of the six ratings (Hart 2006, "Raw TLX");
//! * the *weighted* TLX uses the 15 pairwise comparisons of the subscales: each subscale's
//!   weight is the number of comparisons it won (0 to 5, the six weights sum to 15), and
//!   the score is Σ weight × rating / 15.
//!
//! The preference question asks, per robot, which interface (condition) the participant
//! preferred.

use serde::{Deserialize, Serialize};

use crate::{CoreError, Result};

/// The six NASA-TLX subscales, in the order of the questionnaire (and of every array of
/// ratings or weights in bomi).
pub const TLX_SUBSCALES: [&str; 6] = [
    "mental",
    "physical",
    "temporal",
    "performance",
    "effort",
    "frustration",
];

/// The number of pairwise comparisons of the six subscales (6 choose 2): the sum of the
/// weights.
pub const TLX_COMPARISONS: u32 = 15;

/// The questionnaire name of a NASA-TLX answer (the `questionnaire` column of a study's
/// `questionnaires.tsv`).
pub const NASA_TLX: &str = "nasa-tlx";
/// The questionnaire name of an interface-preference answer.
pub const PREFERENCE: &str = "preference";

/// One participant's NASA-TLX answer: six ratings and, when the pairwise comparisons
/// were done, six weights.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Tlx {
    /// Ratings 0–100, in [`TLX_SUBSCALES`] order.
    pub ratings: [f64; 6],
    /// Weights 0–5 summing to 15, in [`TLX_SUBSCALES`] order; `None` without the
    /// pairwise comparisons.
    pub weights: Option<[u32; 6]>,
}

impl Tlx {
    /// A checked answer. Errors: a rating that is not a number in [0, 100], a weight
    /// above 5, or weights that do not sum to 15 (each names the subscale).
    pub fn new(ratings: [f64; 6], weights: Option<[u32; 6]>) -> Result<Tlx> {
        for (r, name) in ratings.iter().zip(TLX_SUBSCALES) {
            if !(r.is_finite() && (0.0..=100.0).contains(r)) {
                return Err(CoreError::InvalidData(format!(
                    "NASA-TLX: the {name} rating is {r}; ratings run from 0 to 100"
                )));
            }
        }
        if let Some(w) = &weights {
            if let Some((v, name)) = w.iter().zip(TLX_SUBSCALES).find(|(v, _)| **v > 5) {
                return Err(CoreError::InvalidData(format!(
                    "NASA-TLX: the {name} weight is {v}; a subscale wins at most 5 of the \
                     15 pairwise comparisons"
                )));
            }
            let sum: u32 = w.iter().sum();
            if sum != TLX_COMPARISONS {
                return Err(CoreError::InvalidData(format!(
                    "NASA-TLX: the weights sum to {sum}; they count the wins of the 15 \
                     pairwise comparisons, so they must sum to 15"
                )));
            }
        }
        Ok(Tlx { ratings, weights })
    }

    /// The raw TLX: the mean of the six ratings.
    pub fn raw(&self) -> f64 {
        self.ratings.iter().sum::<f64>() / 6.0
    }

    /// The weighted TLX, Σ weightᵢ × ratingᵢ / 15, when there are weights.
    pub fn weighted(&self) -> Option<f64> {
        self.weights.map(|w| {
            w.iter()
                .zip(&self.ratings)
                .map(|(w, r)| f64::from(*w) * r)
                .sum::<f64>()
                / f64::from(TLX_COMPARISONS)
        })
    }

    /// The weighted score when there are weights, else the raw one.
    pub fn score(&self) -> f64 {
        self.weighted().unwrap_or_else(|| self.raw())
    }
}

/// What a questionnaire row answers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "questionnaire", rename_all = "kebab-case")]
pub enum Answer {
    /// A NASA-TLX answer about one condition.
    NasaTlx(Tlx),
    /// The interface the participant preferred for the robot (a condition name).
    Preference {
        /// The preferred condition.
        preferred: String,
    },
}

impl Answer {
    /// The questionnaire's name ([`NASA_TLX`], [`PREFERENCE`]).
    pub fn name(&self) -> &'static str {
        match self {
            Answer::NasaTlx(_) => NASA_TLX,
            Answer::Preference { .. } => PREFERENCE,
        }
    }
}

/// One questionnaire answer of one participant.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct QuestionnaireRecord {
    /// Participant id (`sub-01`, …).
    pub participant: String,
    /// Session id (`ses-01`, …).
    pub session: String,
    /// Robot profile name.
    pub robot: String,
    /// The condition the answer is about (a NASA-TLX answer); `None` for a preference,
    /// which compares the conditions.
    pub condition: Option<String>,
    /// The answer.
    pub answer: Answer,
}

/// The NASA-TLX scores of `robot`'s answers, per condition: for each condition (in order
/// of first appearance) the `(participant, score)` pairs, the score being
/// [`Tlx::score`] (weighted when the answer has weights, else raw).
pub fn tlx_scores(
    records: &[QuestionnaireRecord],
    robot: &str,
) -> Vec<(String, Vec<(String, f64)>)> {
    let mut out: Vec<(String, Vec<(String, f64)>)> = Vec::new();
    for r in records.iter().filter(|r| r.robot == robot) {
        let (Answer::NasaTlx(t), Some(c)) = (&r.answer, &r.condition) else {
            continue;
        };
        let entry = (r.participant.clone(), t.score());
        match out.iter_mut().find(|(x, _)| x == c) {
            Some((_, v)) => v.push(entry),
            None => out.push((c.clone(), vec![entry])),
        }
    }
    out
}

/// How many of `robot`'s participants preferred each condition, most preferred first
/// (ties in order of first appearance). A participant who answered more than once
/// counts with the last answer.
pub fn preference_counts(records: &[QuestionnaireRecord], robot: &str) -> Vec<(String, usize)> {
    let mut last: Vec<(&str, &str)> = Vec::new();
    for r in records.iter().filter(|r| r.robot == robot) {
        if let Answer::Preference { preferred } = &r.answer {
            match last.iter_mut().find(|(p, _)| *p == r.participant) {
                Some(e) => e.1 = preferred,
                None => last.push((&r.participant, preferred)),
            }
        }
    }
    let mut counts: Vec<(String, usize)> = Vec::new();
    for (_, c) in last {
        match counts.iter_mut().find(|(x, _)| x == c) {
            Some(e) => e.1 += 1,
            None => counts.push((c.to_string(), 1)),
        }
    }
    counts.sort_by_key(|c| std::cmp::Reverse(c.1));
    counts
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn raw_and_weighted_by_hand() {
        // Ratings 70, 20, 50, 30, 60, 40; weights 5, 0, 3, 2, 4, 1 (sum 15).
        // Raw: 270 / 6 = 45. Weighted: (350 + 0 + 150 + 60 + 240 + 40) / 15 = 840 / 15 = 56.
        let t = Tlx::new(
            [70.0, 20.0, 50.0, 30.0, 60.0, 40.0],
            Some([5, 0, 3, 2, 4, 1]),
        )
        .unwrap();
        assert_eq!(t.raw(), 45.0);
        assert_eq!(t.weighted(), Some(56.0));
        assert_eq!(t.score(), 56.0);
        let raw = Tlx::new([0.0, 100.0, 0.0, 100.0, 0.0, 100.0], None).unwrap();
        assert_eq!((raw.raw(), raw.weighted(), raw.score()), (50.0, None, 50.0));
    }

    #[test]
    fn bad_answers_name_the_subscale() {
        let e = Tlx::new([0.0, 0.0, 101.0, 0.0, 0.0, 0.0], None).unwrap_err();
        assert!(e.to_string().contains("temporal"));
        let e = Tlx::new([0.0, 0.0, 0.0, 0.0, f64::NAN, 0.0], None).unwrap_err();
        assert!(e.to_string().contains("effort"));
        let e = Tlx::new([0.0; 6], Some([6, 0, 3, 2, 3, 1])).unwrap_err();
        assert!(e.to_string().contains("mental"));
        let e = Tlx::new([0.0; 6], Some([5, 5, 5, 0, 0, 1])).unwrap_err();
        assert!(e.to_string().contains("sum to 16"));
    }

    fn q(p: &str, condition: Option<&str>, answer: Answer) -> QuestionnaireRecord {
        QuestionnaireRecord {
            participant: p.into(),
            session: "ses-01".into(),
            robot: "quadrotor".into(),
            condition: condition.map(String::from),
            answer,
        }
    }

    #[test]
    fn scores_and_counts() {
        let tlx = |v: f64| Answer::NasaTlx(Tlx::new([v; 6], None).unwrap());
        let pref = |c: &str| Answer::Preference {
            preferred: c.into(),
        };
        let records = vec![
            q("sub-01", Some("synergy"), tlx(30.0)),
            q("sub-01", Some("remote"), tlx(50.0)),
            q("sub-02", Some("synergy"), tlx(40.0)),
            q("sub-01", None, pref("remote")),
            q("sub-01", None, pref("synergy")),
            q("sub-02", None, pref("synergy")),
            q("sub-03", None, pref("remote")),
        ];
        let s = tlx_scores(&records, "quadrotor");
        assert_eq!(s[0].0, "synergy");
        assert_eq!(
            s[0].1,
            vec![("sub-01".into(), 30.0), ("sub-02".into(), 40.0)]
        );
        assert_eq!(s[1].1, vec![("sub-01".to_string(), 50.0)]);
        // sub-01's last answer counts: synergy 2, remote 1.
        let c = preference_counts(&records, "quadrotor");
        assert_eq!(c, vec![("synergy".into(), 2), ("remote".into(), 1)]);
        assert!(tlx_scores(&records, "manipulator").is_empty());
        let back: QuestionnaireRecord =
            serde_json::from_str(&serde_json::to_string(&records[3]).unwrap()).unwrap();
        assert_eq!(back, records[3]);
    }
}
