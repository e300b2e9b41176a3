//! `bomi simulate`: closed-loop trials of a simulated robot through a task, driven by a
//! virtual participant through a BoMI or by the remote controller.

use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result};
use bomi_core::mapping::Mapping;
use bomi_sim::demo::trial_record;
use bomi_sim::operator::{dof_order, mapping_representation, OperatorKind};
use bomi_sim::robot::RobotKind;
use bomi_sim::task::{Task, TaskKind, TaskMetrics};
use bomi_sim::trial::{run_trials, TrialOptions, TrialResult};
use bomi_sim::Participant;

use super::{load_robot, write_file};
use crate::args::SimulateArgs;
use crate::exit::BadInput;

/// Reads the mapping and checks that it drives this robot's DoFs with body features.
fn load_mapping(path: &Path, robot: &bomi_core::robot::RobotProfile) -> Result<Mapping> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("reading mapping {}", path.display()))?;
    let mapping = Mapping::from_json(&text).with_context(|| path.display().to_string())?;
    dof_order(robot, &mapping).map_err(|e| BadInput(format!("mapping {}: {e}", path.display())))?;
    mapping_representation(&mapping)
        .map_err(|e| BadInput(format!("mapping {}: {e}", path.display())))?;
    Ok(mapping)
}

/// The trajectories of all trials as one table: a `trial` column (1-based), then the
/// columns of [`bomi_sim::trial::Trajectory::columns`].
fn trajectory_table(results: &[TrialResult], delimiter: char) -> String {
    let mut out = String::new();
    let Some(first) = results.first() else {
        return out;
    };
    let mut header = vec!["trial".to_string()];
    header.extend(first.trajectory.columns());
    out.push_str(&header.join(&delimiter.to_string()));
    out.push('\n');
    let mut row = Vec::new();
    for (k, r) in results.iter().enumerate() {
        for i in 0..r.trajectory.len() {
            r.trajectory.row(i, &mut row);
            let _ = write!(out, "{}", k + 1);
            for v in &row {
                let _ = write!(out, "{delimiter}{v}");
            }
            out.push('\n');
        }
    }
    out
}

/// The headline number of a trial, and what it is.
fn headline(m: &TaskMetrics) -> (Option<f64>, &'static str) {
    match m {
        TaskMetrics::Gates(g) if g.rule == bomi_sim::task::GateRule::FirstCrossing => {
            (g.mean_distance_m, "mean distance from gate centres (m)")
        }
        TaskMetrics::Gates(g) => (g.total_time_s, "time to pass all gates (s)"),
        TaskMetrics::Peg(p) => (p.total_time_s, "time to complete all holes (s)"),
    }
}

/// Runs the trials and prints the metrics of each.
pub fn run(args: SimulateArgs) -> Result<()> {
    let robot = load_robot(&args.robot)?;
    let kind = RobotKind::of(&robot).map_err(|e| BadInput(e.to_string()))?;
    let task_kind = TaskKind::parse(&args.task).map_err(|e| BadInput(format!("--task: {e}")))?;
    let operator =
        OperatorKind::parse(&args.operator).map_err(|e| BadInput(format!("--operator: {e}")))?;
    if args.participant == 0 {
        return Err(BadInput("--participant: ids start at 1".into()).into());
    }
    if args.trials == 0 {
        return Err(BadInput("--trials must be at least 1".into()).into());
    }
    if let Some(t) = args.max_time {
        if !(t.is_finite() && t > 0.0) {
            return Err(BadInput(format!("--max-time must be positive, got {t}")).into());
        }
    }
    let task = match &args.course {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("reading course {}", path.display()))?;
            Task::from_toml_str(task_kind, &text)
                .map_err(|e| BadInput(format!("course {}: {e}", path.display())))?
        }
        None => Task::builtin(
            task_kind,
            kind,
            robot.dim() == 3 && kind == RobotKind::FixedWing,
        )
        .map_err(|e| BadInput(format!("--task {}: {e}", task_kind.name())))?,
    };
    task.check_robot(kind)
        .map_err(|e| BadInput(format!("--task {}: {e}", task_kind.name())))?;
    let mapping = match (&args.mapping, operator) {
        (Some(path), _) => Some(load_mapping(path, &robot)?),
        (None, OperatorKind::Bomi) => {
            return Err(BadInput(
                "--mapping is required for --operator bomi (fit one with `bomi fit`), \
                 or use --operator remote"
                    .into(),
            )
            .into())
        }
        (None, _) => None,
    };

    let study = args.target.open()?;
    let participant = Participant::new(args.participant, args.seed);
    let options = TrialOptions {
        rate_hz: args.rate,
        max_time_s: args.max_time,
        record_trajectory: args.trajectory.is_some(),
        ..TrialOptions::default()
    };
    let started = Instant::now();
    let results = run_trials(
        &robot,
        &task,
        operator,
        mapping.as_ref(),
        &participant,
        args.trial_seed,
        args.trials,
        &options,
    )
    .map_err(|e| BadInput(e.to_string()))?;
    let wall = started.elapsed().as_secs_f64();

    println!(
        "{} · task {} (course `{}`) · operator {}{} · participant {} (cohort seed {})",
        robot.name,
        task_kind.name(),
        task.course_name(),
        operator.name(),
        mapping
            .as_ref()
            .filter(|_| operator == OperatorKind::Bomi)
            .map(|m| format!(" ({})", m.method))
            .unwrap_or_default(),
        args.participant,
        args.seed
    );
    let mut simulated = 0.0;
    let mut values = Vec::new();
    let mut what = "";
    for (k, r) in results.iter().enumerate() {
        let s = &r.summary;
        simulated += s.duration_s;
        let (v, w) = headline(&s.metrics);
        what = w;
        values.extend(v);
        println!(
            "trial {} (seed {}): {} [{:.1} s{}]",
            k + 1,
            s.seed,
            s.metrics.summary(),
            s.duration_s,
            if s.completed { "" } else { ", not completed" }
        );
    }
    let completed = results.iter().filter(|r| r.summary.completed).count();
    if values.is_empty() {
        println!(
            "{completed}/{} trials completed; {what}: no trial gives one",
            results.len()
        );
    } else {
        let mean = values.iter().sum::<f64>() / values.len() as f64;
        let sd = (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>()
            / (values.len().max(2) - 1) as f64)
            .sqrt();
        println!(
            "{completed}/{} trials completed; {what}: {mean:.2} ± {sd:.2} over {} trial(s)",
            results.len(),
            values.len()
        );
    }
    println!(
        "{simulated:.1} s simulated in {wall:.2} s ({:.0}× real time)",
        simulated / wall.max(1e-9)
    );

    if let Some((study, session)) = &study {
        let condition = match (operator, &mapping) {
            (OperatorKind::Bomi, Some(m)) => m.method.clone(),
            _ => operator.name().to_string(),
        };
        let id = format!("sub-{:02}", args.participant);
        for r in &results {
            study.append_trial(&trial_record(&id, &condition, r), session)?;
        }
        println!(
            "{} trial(s) of {id} ({condition}) appended to {}",
            results.len(),
            study.root().join(bomi_io::study::TRIALS).display()
        );
    }
    if let Some(path) = &args.json {
        let summaries: Vec<_> = results.iter().map(|r| &r.summary).collect();
        let text = serde_json::to_string_pretty(&summaries).context("serialising metrics")?;
        write_file(path, &text)?;
        println!("metrics → {}", path.display());
    }
    if let Some(path) = &args.trajectory {
        let delimiter = bomi_io::table::delimiter_for(path)? as char;
        write_file(path, &trajectory_table(&results, delimiter))?;
        println!("trajectories → {}", path.display());
    }
    Ok(())
}
