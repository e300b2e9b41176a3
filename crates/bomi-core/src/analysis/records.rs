//! Building a [`DatasetRecord`] from a dataset (the one costly step of a study report:
//! every method cross-validated, clean and noisy), and the imitation trace drawn from a
//! recording (the paper's Fig. 3A–B).

use serde::{Deserialize, Serialize};

use super::DatasetRecord;
use crate::body::Representation;
use crate::dataset::Dataset;
use crate::eval::{compare, EvalConfig};
use crate::gimbal::{analyse, GimbalParams};
use crate::mapping::{Mapping, Synergy};
use crate::method::{Method, MethodSpec, SynergyParams};
use crate::Result;

/// How a [`DatasetRecord`] is computed.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordSettings {
    /// The methods cross-validated.
    pub methods: Vec<MethodSpec>,
    /// Cross-validation and noise.
    pub eval: EvalConfig,
    /// Gimbal-lock thresholds.
    pub gimbal: GimbalParams,
    /// The reduced synergy's threshold k (DESIGN.md §5; 0.8 by default).
    pub reduced_k: f64,
}

/// The default reduced-synergy threshold.
pub const DEFAULT_REDUCED_K: f64 = 0.8;

/// A record and the two synergy mappings fitted on the whole dataset for it.
#[derive(Debug, Clone)]
pub struct FittedRecord {
    /// The record.
    pub record: DatasetRecord,
    /// The full synergy mapping.
    pub full: Mapping,
    /// The reduced synergy mapping.
    pub reduced: Mapping,
}

/// The record of one participant's imitation of one robot in one representation: its
/// gimbal lock, every method's cross-validated scores (the dataset is named
/// `"<participant> <robot> <representation>"` in the cells), and the full and reduced
/// synergies fitted on all of it.
pub fn dataset_record(
    participant: &str,
    robot: &str,
    representation: Representation,
    ds: &Dataset,
    settings: &RecordSettings,
) -> Result<FittedRecord> {
    let gimbal = analyse(
        ds.time(),
        ds.x(),
        ds.n_features(),
        &representation.euler_triples(),
        &settings.gimbal,
    )?;
    let name = format!("{participant} {robot} {}", representation.name());
    let comparison = compare(&[(name, ds.clone())], &settings.methods, &settings.eval)?;
    let full = SynergyParams::full().fit(ds)?;
    let reduced = SynergyParams::reduced(settings.reduced_k).fit(ds)?;
    Ok(FittedRecord {
        record: DatasetRecord {
            participant: participant.to_string(),
            robot: robot.to_string(),
            representation: representation.name().to_string(),
            features: ds.feature_names().to_vec(),
            samples: ds.len(),
            gimbal,
            cells: comparison.cells,
            synergies: full.synergies.clone(),
            reduced: reduced.synergies.clone(),
        },
        full,
        reduced,
    })
}

/// A recording of the imitation, thinned for a figure: the robot's commands and the
/// body variables that drive them, over time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ImitationTrace {
    /// Participant id.
    pub participant: String,
    /// Robot profile name.
    pub robot: String,
    /// Representation of the variables.
    pub representation: String,
    /// Sample times, s.
    pub time: Vec<f64>,
    /// Per DoF: its name and its command at each time.
    pub commands: Vec<(String, Vec<f64>)>,
    /// Per body variable: its name, the DoF whose synergy weighs it most, and its
    /// z-score (mean 0, sd 1 over the whole dataset) at each time.
    pub variables: Vec<(String, String, Vec<f64>)>,
    /// Per variable: the Pearson correlation between it and its DoF's command over the
    /// whole dataset (NaN without a DoF, or when either is constant).
    pub correlations: Vec<f64>,
    /// The trace keeps every `stride`-th sample of the dataset.
    pub stride: usize,
    /// The manoeuvres: start and end time (s) and label (`roll+`).
    pub maneuvers: Vec<(f64, f64, String)>,
}

/// The Pearson correlation of two equally long series (NaN when either is constant).
fn pearson(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len()).max(1) as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma).powi(2);
        sbb += (y - mb).powi(2);
    }
    if saa > 0.0 && sbb > 0.0 {
        sab / (saa * sbb).sqrt()
    } else {
        f64::NAN
    }
}

/// The trace of `ds` with at most about `max_points` samples (every k-th sample): its
/// commands, and for each DoF the variable with the largest |coefficient| in that DoF's
/// synergy among `synergies` (each variable once; the first variables when there are no
/// synergies), with its correlation to the DoF's command.
pub fn imitation_trace(
    participant: &str,
    robot: &str,
    representation: &str,
    ds: &Dataset,
    synergies: &[Synergy],
    max_points: usize,
) -> ImitationTrace {
    let n = ds.len();
    let (p, d) = (ds.n_features(), ds.n_dofs());
    let stride = n.div_ceil(max_points.max(1)).max(1);
    let rows: Vec<usize> = (0..n).step_by(stride).collect();
    let mut picked: Vec<(usize, String)> = Vec::new();
    for s in synergies {
        let best = s
            .coefficients
            .iter()
            .enumerate()
            .filter(|(_, c)| c.is_finite())
            .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
            .map(|(i, _)| i);
        if let Some(i) = best.filter(|i| *i < p && !picked.iter().any(|(j, _)| j == i)) {
            picked.push((i, s.dof.clone()));
        }
    }
    if picked.is_empty() {
        picked = (0..p.min(d.max(1))).map(|i| (i, String::new())).collect();
    }
    let (x, u) = (ds.x(), ds.u());
    let command = |j: usize| -> Vec<f64> { (0..n).map(|r| u[r * d + j]).collect() };
    let correlations = picked
        .iter()
        .map(|(i, dof)| {
            let col: Vec<f64> = (0..n).map(|r| x[r * p + i]).collect();
            ds.dof_names()
                .iter()
                .position(|name| name == dof)
                .map_or(f64::NAN, |j| pearson(&col, &command(j)))
        })
        .collect();
    let variables = picked
        .into_iter()
        .map(|(i, dof)| {
            let col: Vec<f64> = (0..n).map(|r| x[r * p + i]).collect();
            let mean = col.iter().sum::<f64>() / n.max(1) as f64;
            let sd = (col.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n.max(1) as f64).sqrt();
            let scale = if sd > 0.0 { sd } else { 1.0 };
            let z = rows.iter().map(|&r| (col[r] - mean) / scale).collect();
            (ds.feature_names()[i].clone(), dof, z)
        })
        .collect();
    let commands = ds
        .dof_names()
        .iter()
        .enumerate()
        .map(|(j, name)| (name.clone(), rows.iter().map(|&r| u[r * d + j]).collect()))
        .collect();
    let (time, phases) = (ds.time(), ds.phases());
    let mut maneuvers: Vec<(f64, f64, String)> = Vec::new();
    let mut start = 0;
    for i in 1..=n {
        if i == n || phases[i] != phases[start] {
            if phases[start].dof().is_some() {
                let label = phases[start].label(ds.dof_names());
                maneuvers.push((time[start], time[i - 1], label));
            }
            start = i;
        }
    }
    ImitationTrace {
        participant: participant.to_string(),
        robot: robot.to_string(),
        representation: representation.to_string(),
        time: rows.iter().map(|&r| time[r]).collect(),
        commands,
        variables,
        correlations,
        stride,
        maneuvers,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dataset::DatasetParts;
    use crate::protocol::{Phase, Sign};

    #[test]
    fn trace_picks_the_heaviest_variable_and_thins() {
        // 10 samples, 2 features, 1 DoF: feature 1 follows the command exactly.
        let n = 10;
        let u: Vec<f64> = (0..n)
            .map(|i| if (3..7).contains(&i) { 1.0 } else { 0.0 })
            .collect();
        let mut x = vec![];
        for (i, ui) in u.iter().enumerate() {
            x.push((i % 3) as f64);
            x.push(2.0 * ui + 1.0);
        }
        let phases: Vec<Phase> = u
            .iter()
            .map(|v| {
                if *v > 0.0 {
                    Phase::Maneuver {
                        dof: 0,
                        sign: Sign::Positive,
                    }
                } else {
                    Phase::Rest
                }
            })
            .collect();
        let ds = Dataset::new(DatasetParts {
            time: (0..n).map(|i| i as f64 * 0.1).collect(),
            x,
            u: u.clone(),
            feature_names: vec!["torso.roll".into(), "left_hand.x".into()],
            dof_names: vec!["roll".into()],
            phases,
            reps: vec![0; n],
        })
        .unwrap();
        let syn = Synergy {
            dof: "roll".into(),
            coefficients: vec![0.3, -0.9],
            kept: vec![],
            kept_names: vec![],
            explained_variance: 1.0,
            correlation: 1.0,
            samples: 4,
            flag: None,
        };
        let t = imitation_trace("sub-01", "r", "torso-hands", &ds, &[syn], 5);
        assert_eq!(t.stride, 2);
        assert_eq!(t.time.len(), 5);
        assert_eq!(t.variables.len(), 1);
        assert_eq!(t.variables[0].0, "left_hand.x");
        assert!((t.correlations[0] - 1.0).abs() < 1e-12);
        assert_eq!(t.maneuvers.len(), 1);
        assert_eq!(t.maneuvers[0].2, "roll+");
        assert!((t.maneuvers[0].0 - 0.3).abs() < 1e-12 && (t.maneuvers[0].1 - 0.6).abs() < 1e-12);
        // The z-scores have mean 0 over the dataset: the thinned ones are near it.
        assert_eq!(t.commands[0].1, vec![0.0, 0.0, 1.0, 1.0, 0.0]);
    }
}
