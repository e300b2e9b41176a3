//! Fit and review: every method fitted to the imitation recording and compared by
//! cross-validated R² (clean and with noise, `bomi_core::eval::compare`), with the
//! synergies' diagnostics for the console (per-DoF flags, the variables each synergy
//! uses and their weights, full versus reduced).

use std::path::Path;

use bomi_core::eval::{compare, EvalConfig, MethodSummary};
use bomi_core::mapping::{Mapping, Synergy};
use bomi_core::method::{Method, MethodOptions, MethodSpec, METHOD_NAMES};
use serde::Serialize;

use super::imitation::REPRESENTATION;

/// What the console shows after fitting.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Review {
    /// Samples of the dataset.
    pub samples: usize,
    /// Frames dropped because a needed segment was missing.
    pub missing_frames: usize,
    /// The body variables (feature names), in the order of the synergies' weights.
    pub features: Vec<String>,
    /// The DoF names.
    pub dofs: Vec<String>,
    /// Every method's cross-validated R², in [`METHOD_NAMES`] order.
    pub scores: Vec<MethodSummary>,
    /// The full synergies, one per DoF (all variables).
    pub synergies: Vec<Synergy>,
    /// The reduced synergies (the variables kept).
    pub reduced: Vec<Synergy>,
}

/// The result of [`fit_and_compare`].
#[derive(Debug, Clone)]
pub struct Fitted {
    /// The review.
    pub review: Review,
    /// One mapping per method, in [`METHOD_NAMES`] order.
    pub mappings: Vec<Mapping>,
}

/// Reads the recording, fits every method and compares them.
pub fn fit_and_compare(recording: &Path) -> Result<Fitted, String> {
    let rec = bomi_io::recording::read_recording(recording).map_err(|e| e.to_string())?;
    let (ds, counts) = rec
        .to_dataset(REPRESENTATION, None)
        .map_err(|e| format!("dataset from {}: {e}", recording.display()))?;
    let methods = METHOD_NAMES
        .iter()
        .map(|n| MethodSpec::from_name(n, MethodOptions::default()))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| e.to_string())?;
    let name = recording
        .file_name()
        .map_or_else(|| "recording".into(), |n| n.to_string_lossy().into_owned());
    let comparison = compare(&[(name, ds.clone())], &methods, &EvalConfig::default())
        .map_err(|e| e.to_string())?;
    let mappings = methods
        .iter()
        .map(|m| {
            let mut mapping = m
                .fit(&ds)
                .map_err(|e| format!("fitting {}: {e}", m.name()))?;
            mapping.representation = Some(REPRESENTATION.name().to_string());
            mapping.provenance.source = Some(recording.display().to_string());
            Ok(mapping)
        })
        .collect::<Result<Vec<Mapping>, String>>()?;
    let synergies_of = |method: &str| {
        mappings
            .iter()
            .find(|m| m.method == method)
            .map(|m| m.synergies.clone())
            .unwrap_or_default()
    };
    Ok(Fitted {
        review: Review {
            samples: ds.len(),
            missing_frames: counts.missing_segment,
            features: ds.feature_names().to_vec(),
            dofs: ds.dof_names().to_vec(),
            scores: comparison.summary,
            synergies: synergies_of("synergy"),
            reduced: synergies_of("synergy-reduced"),
        },
        mappings,
    })
}
