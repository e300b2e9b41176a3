//! The console's questionnaires: a NASA-TLX form (six ratings and, optionally, the 15
//! pairwise comparisons) turned into a checked [`Tlx`] answer, and what the console
//! lists of the answers stored. The scores are `bomi_core`'s ([`Tlx::raw`],
//! [`Tlx::weighted`]); the page only collects the answers.

use bomi_core::analysis::{Answer, QuestionnaireRecord, Tlx, TLX_SUBSCALES};
use serde::Serialize;

/// The 15 pairwise comparisons of the NASA-TLX subscales, in the form's order: every
/// pair `(i, j)` with `i < j` in [`TLX_SUBSCALES`] order.
pub fn tlx_pairs() -> Vec<[&'static str; 2]> {
    let mut pairs = Vec::with_capacity(15);
    for (i, a) in TLX_SUBSCALES.iter().enumerate() {
        for b in &TLX_SUBSCALES[i + 1..] {
            pairs.push([*a, *b]);
        }
    }
    pairs
}

/// The weights of the subscales from the winners of the comparisons of [`tlx_pairs`]
/// (in that order): how many comparisons each subscale won.
///
/// Errors: not 15 answers, an unanswered comparison, or a winner that is not one of its
/// pair (each names the comparison).
pub fn tlx_weights(winners: &[Option<String>]) -> Result<[u32; 6], String> {
    let pairs = tlx_pairs();
    if winners.len() != pairs.len() {
        return Err(format!(
            "NASA-TLX: {} pairwise comparisons answered; the form has {}",
            winners.len(),
            pairs.len()
        ));
    }
    let mut weights = [0u32; 6];
    for (k, (pair, winner)) in pairs.iter().zip(winners).enumerate() {
        let which = format!("comparison {} ({} or {})", k + 1, pair[0], pair[1]);
        let winner = winner
            .as_deref()
            .ok_or_else(|| format!("NASA-TLX: {which} is not answered"))?;
        if !pair.contains(&winner) {
            return Err(format!(
                "NASA-TLX: {which} answered `{winner}`, which is neither"
            ));
        }
        let i = TLX_SUBSCALES
            .iter()
            .position(|s| *s == winner)
            .ok_or_else(|| format!("NASA-TLX: unknown subscale `{winner}`"))?;
        weights[i] += 1;
    }
    Ok(weights)
}

/// A checked NASA-TLX answer from the form: six ratings in [`TLX_SUBSCALES`] order and,
/// when given, the winners of the 15 comparisons.
///
/// Errors: not six ratings, a rating outside 0–100 ([`Tlx::new`]), or bad comparisons
/// ([`tlx_weights`]).
pub fn tlx_answer(ratings: &[f64], comparisons: Option<&[Option<String>]>) -> Result<Tlx, String> {
    let ratings: [f64; 6] = ratings.try_into().map_err(|_| {
        format!(
            "NASA-TLX: {} ratings given; it has six ({})",
            ratings.len(),
            TLX_SUBSCALES.join(", ")
        )
    })?;
    let weights = comparisons.map(tlx_weights).transpose()?;
    Tlx::new(ratings, weights).map_err(|e| e.to_string())
}

/// A stored answer as the console lists it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AnswerRow {
    /// `nasa-tlx` or `preference`.
    pub questionnaire: &'static str,
    /// The condition a NASA-TLX answer is about.
    pub condition: Option<String>,
    /// The raw TLX.
    pub raw_tlx: Option<f64>,
    /// The weighted TLX, with the comparisons.
    pub weighted_tlx: Option<f64>,
    /// The preferred condition, for a preference.
    pub preferred: Option<String>,
}

impl From<&QuestionnaireRecord> for AnswerRow {
    fn from(q: &QuestionnaireRecord) -> Self {
        let (raw_tlx, weighted_tlx, preferred) = match &q.answer {
            Answer::NasaTlx(t) => (Some(t.raw()), t.weighted(), None),
            Answer::Preference { preferred } => (None, None, Some(preferred.clone())),
        };
        AnswerRow {
            questionnaire: q.answer.name(),
            condition: q.condition.clone(),
            raw_tlx,
            weighted_tlx,
            preferred,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn first_of_each(pairs: &[[&str; 2]]) -> Vec<Option<String>> {
        pairs.iter().map(|p| Some(p[0].to_string())).collect()
    }

    #[test]
    fn comparisons_count_wins_and_bomi_core_scores_them() {
        let pairs = tlx_pairs();
        assert_eq!(pairs.len(), 15);
        assert_eq!(pairs[0], ["mental", "physical"]);
        assert_eq!(pairs[14], ["effort", "frustration"]);
        let winners = first_of_each(&pairs);
        assert_eq!(tlx_weights(&winners).unwrap(), [5, 4, 3, 2, 1, 0]);
        let t = tlx_answer(&[60.0, 20.0, 45.0, 30.0, 55.0, 25.0], Some(&winners)).unwrap();
        assert!((t.raw() - 235.0 / 6.0).abs() < 1e-12);
        assert!((t.weighted().unwrap() - 42.0).abs() < 1e-12);
        let row = AnswerRow::from(&QuestionnaireRecord {
            participant: "sub-01".into(),
            session: "ses-01".into(),
            robot: "quadrotor".into(),
            condition: Some("remote".into()),
            answer: Answer::NasaTlx(t),
        });
        assert_eq!(row.questionnaire, "nasa-tlx");
        assert_eq!(row.weighted_tlx, Some(42.0));
        let raw_only = tlx_answer(&[10.0; 6], None).unwrap();
        assert_eq!((raw_only.raw(), raw_only.weighted()), (10.0, None));
    }

    #[test]
    fn bad_forms_are_errors_naming_what() {
        let pairs = tlx_pairs();
        let mut winners = first_of_each(&pairs);
        winners[3] = None;
        assert!(tlx_weights(&winners).unwrap_err().contains("comparison 4"));
        winners[3] = Some("effort".into()); // pair 4 is mental vs effort
        assert_eq!(tlx_weights(&winners).unwrap(), [4, 4, 3, 2, 2, 0]);
        winners[3] = Some("temporal".into());
        let e = tlx_weights(&winners).unwrap_err();
        assert!(
            e.contains("(mental or effort)") && e.contains("neither"),
            "{e}"
        );
        assert!(tlx_weights(&winners[..14]).unwrap_err().contains("14"));
        assert!(tlx_answer(&[50.0; 5], None).unwrap_err().contains("six"));
        let e = tlx_answer(&[50.0, 50.0, 50.0, 120.0, 50.0, 50.0], None).unwrap_err();
        assert!(e.contains("performance"), "{e}");
        assert!(tlx_answer(&[f64::NAN; 6], None).is_err());
    }
}
