//! The terminal table and `summary.json`.

use std::fmt::Write;

use bomi_core::analysis::{
    gimbal_counts, mean_segments_used, relevant_segments, synergy_deviation, DatasetRecord,
    MethodScore, TrialRecord,
};
use bomi_core::eval::MeanSd;
use serde_json::{json, Map, Value};

use super::statistics::{self, StatsTable};
use super::{fmt3, fmt_dec, ReportInput, View};

/// The comparison as plain text for a terminal: one row per method, one column per robot
/// (and one for all robots together when there are several), each cell the clean R²
/// mean ± sd over the robot's participants in the `torso-hands` representation (the first
/// representation when there is no `torso-hands`); then the same for noisy data when any
/// record has noisy scores; then one line of gimbal-lock counts per representation, e.g.
/// `near gimbal lock: full-angles 23 of 40 datasets, torso-hands 7 of 40`; then, when
/// there are `trials`, one line per robot with each condition's mean score (lower is
/// better) and share completed.
///
/// An empty `records` gives a one-line message that there is nothing to show.
pub fn summary_table(records: &[DatasetRecord], trials: &[TrialRecord]) -> String {
    let view = View::new(records, trials);
    if view.is_empty() {
        return "no dataset records: nothing to show\n".into();
    }
    let rep = view.primary;
    let mut columns: Vec<(String, String, Vec<MethodScore>)> = view
        .robots
        .iter()
        .map(|r| {
            let n = view.select(Some(r), rep).len();
            (r.to_string(), format!("n = {n}"), view.scores(Some(r), rep))
        })
        .collect();
    if view.robots.len() > 1 {
        let n = view.select(None, rep).len();
        columns.push((
            "all robots".into(),
            format!("n = {n}"),
            view.scores(None, rep),
        ));
    }
    let cell = |scores: &[MethodScore], method: &str, noisy: bool| -> String {
        let found = scores.iter().find(|s| s.method == method);
        let m = match (found, noisy) {
            (Some(s), false) => Some(s.clean),
            (Some(s), true) => s.noisy,
            (None, _) => None,
        };
        m.map_or_else(|| "–".into(), |m| mean_sd(&m))
    };
    let blocks: Vec<(&str, bool)> = if view.has_noisy() {
        vec![("clean", false), ("noisy", true)]
    } else {
        vec![("clean", false)]
    };
    let label_w = view
        .methods
        .iter()
        .map(|m| m.chars().count() + 2)
        .chain(blocks.iter().map(|b| b.0.len()))
        .max()
        .unwrap_or(6)
        .max(6);
    let widths: Vec<usize> = columns
        .iter()
        .map(|(name, n, scores)| {
            let cells = view.methods.iter().flat_map(|m| {
                blocks
                    .iter()
                    .map(move |b| cell(scores, m, b.1).chars().count())
            });
            cells
                .chain([name.chars().count(), n.chars().count()])
                .max()
                .unwrap_or(0)
        })
        .collect();

    let mut s = String::new();
    let _ = writeln!(
        s,
        "R² per method, {rep} representation: mean ± sd over participants of the \
         cross-validated R²"
    );
    let _ = write!(s, "{:<label_w$}", "method");
    for ((name, _, _), w) in columns.iter().zip(&widths) {
        let _ = write!(s, "  {name:>w$}");
    }
    s.push('\n');
    let _ = write!(s, "{:<label_w$}", "");
    for ((_, n, _), w) in columns.iter().zip(&widths) {
        let _ = write!(s, "  {n:>w$}");
    }
    s.push('\n');
    for (block, noisy) in &blocks {
        let _ = writeln!(s, "{block}");
        for m in &view.methods {
            let _ = write!(s, "{:<label_w$}", format!("  {m}"));
            for ((_, _, scores), w) in columns.iter().zip(&widths) {
                let _ = write!(s, "  {:>w$}", cell(scores, m, *noisy));
            }
            s.push('\n');
        }
    }
    let parts: Vec<String> = view
        .representations
        .iter()
        .enumerate()
        .map(|(i, rep)| {
            let recs = view.select(None, rep);
            let (_, near) = gimbal_counts(&recs);
            let tail = if i == 0 { " datasets" } else { "" };
            format!("{rep} {near} of {}{tail}", recs.len())
        })
        .collect();
    let _ = writeln!(s, "near gimbal lock: {}", parts.join(", "));
    let rows = view.trial_rows();
    if !rows.is_empty() {
        let _ = writeln!(
            s,
            "closed-loop trials: mean score per condition (lower is better), share completed"
        );
        let robot_w = rows
            .iter()
            .map(|r| r.robot.chars().count())
            .max()
            .unwrap_or(0);
        for row in rows {
            let cells: Vec<String> = row
                .scores
                .iter()
                .map(|t| {
                    let m = t
                        .score
                        .map_or_else(|| "–".into(), |m| fmt_dec(m.mean, 2, "-"));
                    format!("{} {m} ({:.0}%)", t.condition, t.completion * 100.0)
                })
                .collect();
            let _ = writeln!(
                s,
                "  {:<robot_w$}  {}: {}",
                row.robot,
                row.score_name,
                cells.join(", ")
            );
        }
    }
    s
}

fn mean_sd(m: &MeanSd) -> String {
    format!("{} ± {}", fmt3(m.mean, "-"), fmt3(m.sd, "-"))
}

/// The `summary.json` document. Its keys:
/// * `title`, `subtitle`, `generator`, `settings` (an object), `notes`;
/// * `datasets`, `robots`, `representations`, `methods` (in order of first appearance);
/// * `choices`: the representation of figures 1, 4 and 6 (`primary_representation`), of
///   figure 5 (`segment_representation`) and the method of figure 3
///   (`comparison_method`);
/// * `scores`: per robot (`null` for all robots together) × representation, the
///   participants in record order and every method's [`MethodScore`] (clean and noisy
///   mean and sd, and the clean R² of each record);
/// * `gimbal`: per representation, the datasets, how many are near lock anywhere, and per
///   Euler-triple label how many are near lock there;
/// * `segments`: per robot × representation, the relevant segments (share of
///   participants) and the mean number of segments used;
/// * `variability`: per robot × representation, each participant's distance to the
///   median synergy coefficients;
/// * `records`: the records themselves;
/// * `trial_scores`: per robot, what the score is, the participants, and per condition
///   the score's mean and sd, the share completed, the trials and mean hits
///   ([`TrialScore`](bomi_core::analysis::TrialScore));
/// * `trials`: the trial records themselves (empty without trials), and `runs`: the run
///   of each;
/// * `statistics`: per figure with comparisons (1, 3, 6, 7, 9), the table's title, what
///   it compares, and each comparison ([`GroupComparison`]: design, why, both tests,
///   Holm-adjusted p) or the reason there is none;
/// * `questionnaires`: the answers; `imitation`: the trace of figure 8 (or `null`);
///   `problems`: the study's problems (`file`, `line`, `what`, `fix`).
///
/// [`GroupComparison`]: bomi_core::analysis::GroupComparison
pub(crate) fn json(input: &ReportInput, view: &View) -> Result<Value, serde_json::Error> {
    let mut settings = Map::new();
    for (k, v) in &input.settings {
        settings.insert(k.clone(), Value::String(v.clone()));
    }
    let mut scores = vec![];
    let mut segments = vec![];
    let mut variability = vec![];
    for rep in &view.representations {
        let robots: Vec<Option<&str>> = view
            .robots
            .iter()
            .map(|r| Some(*r))
            .chain(std::iter::once(None))
            .collect();
        for robot in robots {
            let recs = view.select(robot, rep);
            if recs.is_empty() {
                continue;
            }
            let participants: Vec<&str> = recs.iter().map(|r| r.participant.as_str()).collect();
            scores.push(json!({
                "robot": robot,
                "representation": rep,
                "participants": participants,
                "methods": serde_json::to_value(view.scores(robot, rep))?,
            }));
            let Some(robot) = robot else { continue };
            let relevant: Vec<Value> = relevant_segments(&recs)
                .into_iter()
                .map(|(segment, share)| json!({"segment": segment, "share": share}))
                .collect();
            segments.push(json!({
                "robot": robot,
                "representation": rep,
                "participants": recs.len(),
                "relevant": relevant,
                "mean_segments_used": mean_segments_used(&recs),
            }));
            let deviation: Vec<Value> = synergy_deviation(&recs)
                .into_iter()
                .map(|(participant, distance)| {
                    json!({"participant": participant, "distance": distance})
                })
                .collect();
            variability.push(json!({
                "robot": robot,
                "representation": rep,
                "deviation": deviation,
            }));
        }
    }
    let gimbal: Vec<Value> = view
        .representations
        .iter()
        .map(|rep| {
            let recs = view.select(None, rep);
            let (per, near) = gimbal_counts(&recs);
            let per: Vec<Value> = per
                .into_iter()
                .map(|(label, count)| json!({"label": label, "near_lock": count}))
                .collect();
            json!({
                "representation": rep,
                "datasets": recs.len(),
                "near_lock": near,
                "segments": per,
            })
        })
        .collect();
    let trial_scores: Vec<Value> = view
        .trial_rows()
        .into_iter()
        .map(|r| {
            Ok(json!({
                "robot": r.robot,
                "score": r.score_name,
                "lower_is_better": true,
                "participants": r.participants,
                "conditions": serde_json::to_value(&r.scores)?,
            }))
        })
        .collect::<Result<_, serde_json::Error>>()?;
    let mut tables: Vec<StatsTable> = vec![];
    if !view.is_empty() {
        tables.push(statistics::methods(view));
        tables.push(statistics::representations(view));
        tables.push(statistics::variability(view));
    }
    if !view.trials.is_empty() {
        tables.push(statistics::trials(view));
    }
    if !view.questionnaires.is_empty() {
        tables.push(statistics::questionnaires(view));
    }
    let stats: Vec<Value> = tables
        .iter()
        .map(|t| {
            let rows: Vec<Value> = t
                .rows
                .iter()
                .map(|r| {
                    Ok(match &r.result {
                        Ok(c) => json!({"group": r.block, "comparison": serde_json::to_value(c)?}),
                        Err(e) => json!({"group": r.block, "label": r.label, "error": e}),
                    })
                })
                .collect::<Result<_, serde_json::Error>>()?;
            Ok(json!({"figure": t.figure, "title": t.title, "what": t.what, "comparisons": rows}))
        })
        .collect::<Result<_, serde_json::Error>>()?;
    let problems: Vec<Value> = input
        .study
        .problems
        .iter()
        .map(|p| json!({"file": p.file.display().to_string(), "line": p.line, "what": p.what, "fix": p.fix}))
        .collect();
    Ok(json!({
        "title": input.title,
        "subtitle": input.subtitle,
        "generator": format!("bomi-io {}", env!("CARGO_PKG_VERSION")),
        "settings": settings,
        "notes": input.notes,
        "datasets": view.records.len(),
        "robots": view.robots,
        "representations": view.representations,
        "methods": view.methods,
        "choices": {
            "primary_representation": view.primary,
            "segment_representation": view.segment_rep,
            "comparison_method": view.synergy,
        },
        "scores": scores,
        "gimbal": gimbal,
        "segments": segments,
        "variability": variability,
        "records": serde_json::to_value(view.records)?,
        "trial_scores": trial_scores,
        "trials": serde_json::to_value(view.trials)?,
        "runs": view.runs,
        "statistics": stats,
        "questionnaires": serde_json::to_value(view.questionnaires)?,
        "imitation": serde_json::to_value(view.imitation)?,
        "problems": problems,
    }))
}
