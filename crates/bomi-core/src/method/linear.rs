//! Least squares and ridge regression on the standardised features.

use serde::{Deserialize, Serialize};

use super::stats::{affine_of, sums_of_squares, Blocks, CvFold, Fitting};
use super::Method;
use crate::dataset::Dataset;
use crate::eval::{r2_from_sums, CvScheme};
use crate::linalg::{solve_psd_min_norm, solve_ridge, Mat};
use crate::mapping::Mapping;
use crate::Result;

/// Ordinary least squares on all features (the paper's "linear regression"). Where the
/// features are collinear or p > n, the minimum-norm solution over the standardised
/// features is returned.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct LeastSquaresParams;

impl Method for LeastSquaresParams {
    fn name(&self) -> &'static str {
        "least-squares"
    }

    fn fit(&self, data: &Dataset) -> Result<Mapping> {
        let f = Fitting::new(data, None)?;
        let coef = solve_psd_min_norm(&f.all.xx, &f.all.xu).transpose();
        Ok(f.finish(self.name(), serde_json::json!({}), &coef, vec![]))
    }
}

/// Ridge regression: minimises RSS + alpha ‖w‖² over standardised features, with an
/// intercept. With `alpha: None`, alpha is chosen from [`RIDGE_ALPHAS`] by
/// cross-validation on the training data ([`CvScheme::Inner`]: leave-one-repetition-out,
/// or leave-one-sign-out for one repetition), scoring the uniform-average R² of held-out folds; ties go to the
/// larger alpha. Each fold is standardised on its own training samples, as a
/// `Pipeline(StandardScaler, Ridge)` fitted inside the cross-validation loop is.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct RidgeParams {
    /// The penalty, or `None` for cross-validation.
    pub alpha: Option<f64>,
}

/// The ridge alphas cross-validation chooses from: 10^-3 … 10^3 in half decades (the
/// values of `numpy.logspace(-3, 3, 13)`, to the last bit).
pub const RIDGE_ALPHAS: [f64; 13] = [
    0.001,
    0.0031622776601683794,
    0.01,
    0.03162277660168379,
    0.1,
    0.31622776601683794,
    1.0,
    3.1622776601683795,
    10.0,
    31.622776601683793,
    100.0,
    316.22776601683796,
    1000.0,
];

/// Ridge coefficients over standardised features (d × p).
fn ridge_coef(blocks: &Blocks, alpha: f64) -> Mat {
    solve_ridge(&blocks.xx, alpha, &blocks.xu).transpose()
}

impl Method for RidgeParams {
    fn name(&self) -> &'static str {
        "ridge"
    }

    fn fit(&self, data: &Dataset) -> Result<Mapping> {
        let f = Fitting::new(data, Some(CvScheme::Inner))?;
        let (alpha, cv_scores) = match self.alpha {
            Some(a) => (a, None),
            None => {
                let folds = f.summary.cv_folds();
                let scores: Vec<f64> = RIDGE_ALPHAS
                    .iter()
                    .map(|&a| cv_score(&folds, &f.summary.shift, |b| ridge_coef(b, a)))
                    .collect();
                // Ascending grid and `>=`: ties go to the larger alpha.
                let best =
                    (0..scores.len()).fold(0, |b, i| if scores[i] >= scores[b] { i } else { b });
                (RIDGE_ALPHAS[best], Some(scores))
            }
        };
        let coef = ridge_coef(&f.all, alpha);
        let mut params = serde_json::json!({ "alpha": alpha, "alpha_by_cv": self.alpha.is_none() });
        if let Some(s) = cv_scores {
            params["cv_alphas"] = serde_json::json!(RIDGE_ALPHAS);
            params["cv_r2"] = serde_json::json!(s);
        }
        Ok(f.finish(self.name(), params, &coef, vec![]))
    }
}

/// Mean over `folds` of the uniform-average held-out R² of the map that `fit` makes from
/// each fold's training blocks (all moments taken around `shift`).
pub(crate) fn cv_score(folds: &[CvFold], shift: &[f64], fit: impl Fn(&Blocks) -> Mat) -> f64 {
    let mut total = 0.0;
    for fold in folds {
        let affine = affine_of(&fit(&fold.blocks), &fold.blocks, &fold.scaler);
        let sums = sums_of_squares(&affine, &fold.test, shift);
        let r2: f64 = sums
            .iter()
            .map(|&(sse, sst)| r2_from_sums(sse, sst))
            .sum::<f64>();
        total += r2 / sums.len() as f64;
    }
    total / folds.len() as f64
}
