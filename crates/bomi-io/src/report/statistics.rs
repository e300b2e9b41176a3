//! The statistics tables under the figures: each a family of two-group comparisons
//! ([`compare_groups`]: the design read from the participants, the test it calls for,
//! Holm's adjustment over the table's comparisons).

use bomi_core::analysis::{
    compare_groups, holm_family, synergy_deviation, tlx_scores, GroupComparison,
};

use super::View;

/// Named groups of `(participant, value)` pairs.
pub(crate) type Groups = Vec<(String, Vec<(String, f64)>)>;

/// The condition or method other conditions are compared with, when present: the
/// reduced synergy, the interface the paper recommends.
const REFERENCE: &str = "synergy-reduced";

/// One comparison of a table, or why it could not be made.
pub(crate) struct StatRow {
    /// The block the row belongs to (a robot, `clean`, `noisy`).
    pub block: String,
    /// What is compared, `a vs b`, for a failed comparison.
    pub label: String,
    /// The comparison, or why it failed.
    pub result: Result<GroupComparison, String>,
}

/// The statistics table of one figure.
pub(crate) struct StatsTable {
    /// The figure the table belongs to.
    pub figure: usize,
    /// The table's heading.
    pub title: String,
    /// What is compared, and what each value is.
    pub what: String,
    /// The comparisons.
    pub rows: Vec<StatRow>,
}

/// The reference among `names`: [`REFERENCE`] when present, else the first.
fn reference<'n>(names: &[&'n str]) -> Option<&'n str> {
    names
        .iter()
        .copied()
        .find(|n| *n == REFERENCE)
        .or_else(|| names.first().copied())
}

/// Compares `a` with every other group, in the order given; Holm over all rows.
fn against_reference(block: &str, groups: &Groups, reference_name: &str, rows: &mut Vec<StatRow>) {
    let Some((_, a)) = groups.iter().find(|(n, _)| n == reference_name) else {
        return;
    };
    for (name, b) in groups.iter().filter(|(n, _)| n != reference_name) {
        rows.push(row(block, reference_name, a, name, b));
    }
}

fn row(
    block: &str,
    a_name: &str,
    a: &[(String, f64)],
    b_name: &str,
    b: &[(String, f64)],
) -> StatRow {
    StatRow {
        block: block.to_string(),
        label: format!("{a_name} vs {b_name}"),
        result: compare_groups(a_name, a, b_name, b).map_err(|e| e.to_string()),
    }
}

/// Applies Holm's adjustment over the successful rows of a table.
fn finish(figure: usize, title: String, what: String, mut rows: Vec<StatRow>) -> StatsTable {
    let mut ok: Vec<GroupComparison> = rows
        .iter()
        .filter_map(|r| r.result.as_ref().ok().cloned())
        .collect();
    holm_family(&mut ok);
    let mut it = ok.into_iter();
    for r in rows.iter_mut() {
        if let Ok(c) = &mut r.result {
            *c = it
                .next()
                .expect("one adjusted comparison per successful row");
        }
    }
    StatsTable {
        figure,
        title,
        what,
        rows,
    }
}

/// Figure 1: each method against the reference, per participant (mean over robots).
pub(crate) fn methods(view: &View) -> StatsTable {
    let rep = view.primary;
    let recs = view.select(None, rep);
    let participants = participants_of(recs.iter().map(|r| r.participant.as_str()));
    let mut rows = vec![];
    let blocks: &[(&str, bool)] = if view.has_noisy() {
        &[("clean", false), ("noisy", true)]
    } else {
        &[("clean", false)]
    };
    for &(block, noisy) in blocks {
        let groups: Groups = view
            .methods
            .iter()
            .map(|m| {
                let values = participants
                    .iter()
                    .filter_map(|p| {
                        let v: Vec<f64> = recs
                            .iter()
                            .filter(|r| r.participant == *p)
                            .filter_map(|r| r.cells.iter().find(|c| c.method == *m))
                            .filter_map(|c| {
                                if noisy {
                                    c.noisy.as_ref().map(|s| s.r2)
                                } else {
                                    Some(c.clean.r2)
                                }
                            })
                            .collect();
                        (!v.is_empty())
                            .then(|| (p.to_string(), v.iter().sum::<f64>() / v.len() as f64))
                    })
                    .collect();
                (m.to_string(), values)
            })
            .collect();
        if let Some(r) = reference(&view.methods) {
            against_reference(block, &groups, r, &mut rows);
        }
    }
    finish(
        1,
        "R² of each method against the reference".into(),
        format!(
            "Each participant's R² in the {rep} representation, averaged over the robots they \
             imitated, compared between the reference method and each other method; clean \
             and noisy evaluation separately."
        ),
        rows,
    )
}

/// Figure 3: the compact representation against each other, per robot, with the
/// comparison method.
pub(crate) fn representations(view: &View) -> StatsTable {
    let method = view.synergy;
    let mut rows = vec![];
    for robot in &view.robots {
        let groups: Groups = view
            .representations
            .iter()
            .map(|rep| {
                let values = view
                    .select(Some(robot), rep)
                    .iter()
                    .filter_map(|r| {
                        r.cells
                            .iter()
                            .find(|c| c.method == method)
                            .map(|c| (r.participant.clone(), c.clean.r2))
                    })
                    .collect();
                (rep.to_string(), values)
            })
            .collect();
        against_reference(robot, &groups, view.primary, &mut rows);
    }
    finish(
        3,
        "R² of the representations compared".into(),
        format!(
            "Per robot, each participant's clean R² of the {method} method in the {} \
             representation against the other representations of the same recordings.",
            view.primary
        ),
        rows,
    )
}

/// Figure 6: the distances to the median synergy, between every pair of robots.
pub(crate) fn variability(view: &View) -> StatsTable {
    let rep = view.primary;
    let per: Vec<(&str, Vec<(String, f64)>)> = view
        .robots
        .iter()
        .map(|r| (*r, synergy_deviation(&view.select(Some(r), rep))))
        .filter(|(_, d)| !d.is_empty())
        .collect();
    let mut rows = vec![];
    for i in 0..per.len() {
        for j in i + 1..per.len() {
            rows.push(row("robots", per[i].0, &per[i].1, per[j].0, &per[j].1));
        }
    }
    finish(
        6,
        "Inter-subject variability compared between robots".into(),
        format!(
            "Each participant's distance to the robot's median synergy ({rep}), between \
             every pair of robots. The robots' coefficient vectors differ in length (their \
             DoFs), so a difference means more or less agreement, not a difference of units."
        ),
        rows,
    )
}

/// Figure 7: each condition's score against the reference condition, per robot (a
/// participant's training runs enter with their mean).
pub(crate) fn trials(view: &View) -> StatsTable {
    let mut rows = vec![];
    for r in view.trial_rows() {
        let conditions: Vec<&str> = r.scores.iter().map(|s| s.condition.as_str()).collect();
        let groups: Groups = conditions
            .iter()
            .map(|c| {
                let values = view
                    .trials
                    .iter()
                    .filter(|t| t.robot == r.robot && t.condition == *c)
                    .filter_map(|t| t.score.map(|s| (t.participant.clone(), s)))
                    .collect();
                (c.to_string(), values)
            })
            .collect();
        if let Some(reference) = reference(&conditions) {
            against_reference(r.robot, &groups, reference, &mut rows);
        }
    }
    finish(
        7,
        "Task scores compared between conditions".into(),
        "Per robot, each participant's task score (mean over their training runs and \
         sessions; trials without a score left out) in the reference condition against each \
         other condition. Lower scores are better."
            .into(),
        rows,
    )
}

/// Figure 9: each condition's NASA-TLX score against the reference condition, per robot.
pub(crate) fn questionnaires(view: &View) -> StatsTable {
    let mut rows = vec![];
    for robot in view.questionnaire_robots() {
        let groups = tlx_scores(view.questionnaires, robot);
        let names: Vec<&str> = groups.iter().map(|(c, _)| c.as_str()).collect();
        if let Some(reference) = reference(&names) {
            against_reference(robot, &groups, reference, &mut rows);
        }
    }
    finish(
        9,
        "NASA-TLX compared between conditions".into(),
        "Per robot, each participant's NASA-TLX score (weighted when the answer has the \
         pairwise weights, else raw) in the reference condition against each other \
         condition. Lower means less workload."
            .into(),
        rows,
    )
}

/// Participants in order of first appearance.
fn participants_of<'p>(ids: impl Iterator<Item = &'p str>) -> Vec<&'p str> {
    let mut out: Vec<&str> = vec![];
    for id in ids {
        if !out.contains(&id) {
            out.push(id);
        }
    }
    out
}
