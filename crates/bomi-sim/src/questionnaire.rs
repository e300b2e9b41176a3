//! Synthetic questionnaire answers for the demo: a NASA-TLX answer per participant,
//! robot and condition, and the preferred interface per participant and robot.
//!
//! **These answers are synthetic.** No model of how people rate workload stands behind
//! them: they exist so that the demo's study has questionnaires for its report (figure 9
//! and its statistics). They follow the trials only in the simplest way — a worse trial
//! gives higher ratings:
//! * each condition's *difficulty* d ∈ [0, 1] is where its score lies between the best
//!   (0) and the worst (1) score of the participant's conditions with the robot (0.5
//!   without a score or when all scores are equal), plus 0.3 when the task was not
//!   completed, capped at 1;
//! * each subscale's rating is a base (mental 40, physical 30, temporal 35, performance
//!   25, effort 40, frustration 25; physical 15 with the remote controller, which the
//!   hands hold still) + 45 d + Gaussian noise (sd 8), rounded to the TLX scale's marks
//!   (multiples of 5) and clamped to 0–100;
//! * the 15 pairwise comparisons are drawn with the higher-rated subscale of a pair
//!   winning with probability rating / (sum of the pair's ratings) (an even draw when
//!   both are 0), which gives the weights;
//! * the preferred interface is the condition with the lowest weighted TLX.
//!
//! Every draw comes from the cohort seed, the participant and the robot, so the answers
//! are as reproducible as the rest of the demo.

use bomi_core::analysis::{Answer, QuestionnaireRecord, Tlx, TrialRecord};
use bomi_core::rng::Rng;
use bomi_core::Result;

/// Stream id of the questionnaire draws ("DTLX").
const STREAM_TLX: u64 = 0x4454_4C58;

/// The base ratings, in [`bomi_core::analysis::TLX_SUBSCALES`] order.
const BASE: [f64; 6] = [40.0, 30.0, 35.0, 25.0, 40.0, 25.0];
/// The physical-demand base with the remote controller.
const REMOTE_PHYSICAL: f64 = 15.0;
/// How much a condition's difficulty raises every rating.
const DIFFICULTY_GAIN: f64 = 45.0;
/// The rating noise's standard deviation.
const NOISE_SD: f64 = 8.0;

/// A condition's difficulty among `trials` (one participant, one robot).
fn difficulty(t: &TrialRecord, trials: &[&TrialRecord]) -> f64 {
    let scores = trials.iter().filter_map(|x| x.score);
    let worst = scores.clone().fold(f64::NEG_INFINITY, f64::max);
    let best = scores.fold(f64::INFINITY, f64::min);
    let relative = match t.score {
        Some(s) if worst > best => (s - best) / (worst - best),
        _ => 0.5,
    };
    let missed = if t.completed { 0.0 } else { 0.3 };
    (relative + missed).min(1.0)
}

/// The weights of the 15 pairwise comparisons drawn for `ratings`.
fn weights(ratings: &[f64; 6], rng: &mut Rng) -> [u32; 6] {
    let mut w = [0u32; 6];
    for i in 0..6 {
        for j in i + 1..6 {
            let sum = ratings[i] + ratings[j];
            let p = if sum > 0.0 { ratings[i] / sum } else { 0.5 };
            if rng.uniform() < p {
                w[i] += 1;
            } else {
                w[j] += 1;
            }
        }
    }
    w
}

/// The answers of one participant (`id`, cohort participant `participant`) about their
/// trials with one robot (`trials`, one per condition), in session `session`: a NASA-TLX
/// answer per condition, then the preference.
pub fn answers(
    seed: u64,
    participant: u32,
    robot_stream: u64,
    session: &str,
    trials: &[&TrialRecord],
) -> Result<Vec<QuestionnaireRecord>> {
    let Some(first) = trials.first() else {
        return Ok(vec![]);
    };
    let mut rng = Rng::new(seed)
        .fork(STREAM_TLX)
        .fork(u64::from(participant))
        .fork(robot_stream);
    let mut out = Vec::with_capacity(trials.len() + 1);
    let mut best: Option<(f64, &str)> = None;
    for t in trials {
        let d = difficulty(t, trials);
        let mut ratings = [0.0; 6];
        for (k, r) in ratings.iter_mut().enumerate() {
            let base = if k == 1 && t.condition == "remote" {
                REMOTE_PHYSICAL
            } else {
                BASE[k]
            };
            let raw = base + DIFFICULTY_GAIN * d + rng.gaussian(0.0, NOISE_SD);
            *r = ((raw / 5.0).round() * 5.0).clamp(0.0, 100.0);
        }
        let w = weights(&ratings, &mut rng);
        let tlx = Tlx::new(ratings, Some(w))?;
        let score = tlx.score();
        if best.is_none_or(|(b, _)| score < b) {
            best = Some((score, &t.condition));
        }
        out.push(QuestionnaireRecord {
            participant: t.participant.clone(),
            session: session.to_string(),
            robot: t.robot.clone(),
            condition: Some(t.condition.clone()),
            answer: Answer::NasaTlx(tlx),
        });
    }
    if let Some((_, preferred)) = best {
        out.push(QuestionnaireRecord {
            participant: first.participant.clone(),
            session: session.to_string(),
            robot: first.robot.clone(),
            condition: None,
            answer: Answer::Preference {
                preferred: preferred.to_string(),
            },
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn trial(condition: &str, score: f64, completed: bool) -> TrialRecord {
        TrialRecord {
            participant: "sub-01".into(),
            robot: "quadrotor".into(),
            condition: condition.into(),
            task: "gates".into(),
            completed,
            score: Some(score),
            score_name: "total time (s)".into(),
            hits: 4,
            targets: 4,
            time_s: score,
        }
    }

    #[test]
    fn answers_follow_the_trials_and_repeat() {
        let good = trial("synergy-reduced", 20.0, true);
        let bad = trial("least-squares", 120.0, false);
        let trials = [&good, &bad];
        let a = answers(0, 1, 7, "ses-01", &trials).unwrap();
        assert_eq!(a.len(), 3);
        let tlx = |i: usize| match &a[i].answer {
            Answer::NasaTlx(t) => t.clone(),
            _ => panic!("not a TLX answer"),
        };
        let (g, b) = (tlx(0), tlx(1));
        assert!(g.weights.unwrap().iter().sum::<u32>() == 15);
        assert!(g.ratings.iter().all(|r| r % 5.0 == 0.0));
        // Difficulty 0 against 1: about 45 points apart, far above the noise.
        assert!(b.raw() > g.raw() + 15.0, "{} vs {}", b.raw(), g.raw());
        assert_eq!(
            a[2].answer,
            Answer::Preference {
                preferred: "synergy-reduced".into()
            }
        );
        assert_eq!(a, answers(0, 1, 7, "ses-01", &trials).unwrap());
        assert_ne!(a, answers(1, 1, 7, "ses-01", &trials).unwrap());
        assert!(answers(0, 1, 7, "ses-01", &[]).unwrap().is_empty());
    }
}
