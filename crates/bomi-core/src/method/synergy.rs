//! The synergy method of Macchini, Schiano & Floreano: one motor synergy per DoF, the first
//! principal component of the standardised features over that DoF's manoeuvres, then least
//! squares of all commands on all synergy activations (DESIGN.md §5).

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::stats::{regress_on_latents, Blocks, Fitting};
use super::Method;
use crate::dataset::Dataset;
use crate::linalg::{dot, top_eigen, Mat};
use crate::mapping::{Mapping, Synergy};
use crate::Result;

/// Parameters of the synergy method.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SynergyParams {
    /// Feature selection: keep coefficients with |w_i| ≥ k · max |w| (the *reduced*
    /// synergy); `None` keeps every coefficient (the *full* synergy).
    pub k: Option<f64>,
    /// A DoF whose PC1 explains less than this share of its interval's variance is
    /// flagged (default 0.3).
    pub min_explained_variance: f64,
    /// A DoF whose synergy activation correlates less than this with its command over
    /// its manoeuvres is flagged (default 0.5).
    pub min_correlation: f64,
}

impl SynergyParams {
    /// The full synergy with the default quality thresholds.
    pub fn full() -> Self {
        SynergyParams {
            k: None,
            min_explained_variance: 0.3,
            min_correlation: 0.5,
        }
    }

    /// The reduced synergy with threshold `k` and the default quality thresholds.
    pub fn reduced(k: f64) -> Self {
        SynergyParams {
            k: Some(k),
            ..SynergyParams::full()
        }
    }
}

/// Features from which the DoFs' eigenproblems run in parallel: below it a DoF's power
/// iterations (~10 µs at p = 27) cost less than handing it to another thread (measured:
/// sequential is 0–6 % faster at 20k samples with p = 15 and 27).
const PARALLEL_FROM_FEATURES: usize = 64;

impl Method for SynergyParams {
    fn name(&self) -> &'static str {
        if self.k.is_some() {
            "synergy-reduced"
        } else {
            "synergy"
        }
    }

    fn fit(&self, data: &Dataset) -> Result<Mapping> {
        let f = Fitting::new(data, None)?;
        let (p, d) = (f.summary.p, f.summary.d);
        // One leading eigenpair per DoF, in parallel where they are large enough to pay
        // for handing them to other threads.
        let extract = |j: usize| self.extract(j, &f.interval(j), data);
        let synergies: Vec<Synergy> = if p >= PARALLEL_FROM_FEATURES {
            (0..d).into_par_iter().map(extract).collect()
        } else {
            (0..d).map(extract).collect()
        };
        let mut w = Mat::zeros(d, p);
        for (j, syn) in synergies.iter().enumerate() {
            w.row_mut(j).copy_from_slice(&syn.coefficients);
        }
        // Least squares of u on the activations s = W x̃ over all samples.
        let coef_std = regress_on_latents(&w, &f.all);
        let params = serde_json::to_value(self).expect("parameters serialise");
        Ok(f.finish(self.name(), params, &coef_std, synergies))
    }
}

impl SynergyParams {
    /// DoF j's synergy from the standardised blocks of its manoeuvre samples.
    fn extract(&self, j: usize, interval: &Blocks, data: &Dataset) -> Synergy {
        let p = interval.xx.rows();
        let top = top_eigen(&interval.xx);
        // The total variance is the trace (the sum of the eigenvalues).
        let total_var: f64 = (0..p).map(|i| interval.xx[(i, i)]).sum();
        let explained = if total_var > 0.0 {
            top.value.max(0.0) / total_var
        } else {
            0.0
        };
        let mut coef = top.vector;
        if let Some(k) = self.k {
            let max = coef.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
            coef.iter_mut()
                .filter(|v| v.abs() < k * max)
                .for_each(|v| *v = 0.0);
            let norm = dot(&coef, &coef).sqrt();
            if norm > 0.0 {
                coef.iter_mut().for_each(|v| *v /= norm);
            }
        }
        // Orient so that the activation rises with the command.
        let xu_j: Vec<f64> = (0..p).map(|i| interval.xu[(i, j)]).collect();
        let cov = dot(&coef, &xu_j);
        if cov < 0.0 {
            coef.iter_mut().for_each(|v| *v = -*v);
        }
        let var_s: f64 = (0..p)
            .map(|a| coef[a] * dot(interval.xx.row(a), &coef))
            .sum();
        let var_u = interval.uu[(j, j)];
        let correlation = if var_s > 0.0 && var_u > 0.0 {
            cov.abs() / (var_s * var_u).sqrt()
        } else {
            0.0
        };
        let kept: Vec<usize> = (0..p).filter(|&i| coef[i] != 0.0).collect();
        let dof = data.dof_names()[j].clone();
        let mut reasons = Vec::new();
        if explained < self.min_explained_variance {
            reasons.push(format!(
                "PC1 explains only {:.0}% of the movement (threshold {:.0}%)",
                100.0 * explained,
                100.0 * self.min_explained_variance
            ));
        }
        if correlation < self.min_correlation {
            reasons.push(format!(
                "the synergy correlates only {correlation:.2} with the command (threshold {:.2})",
                self.min_correlation
            ));
        }
        let flag = (!reasons.is_empty()).then(|| {
            format!(
                "{}: ask the participant to repeat the `{dof}` manoeuvre with one consistent movement",
                reasons.join("; ")
            )
        });
        Synergy {
            kept_names: kept
                .iter()
                .map(|&i| data.feature_names()[i].clone())
                .collect(),
            dof,
            coefficients: coef,
            kept,
            explained_variance: explained,
            correlation,
            samples: interval.n,
            flag,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::method::testdata::mixed;

    #[test]
    fn reduced_synergy_keeps_the_dominant_variables() {
        // Roll moves f0, and f1 a little; pitch moves f1, f2 and f3 equally. In standard
        // units f1 is mostly pitch, so roll's reduced synergy drops it.
        let ds = mixed(
            &[[1.0, 0.0], [0.3, 1.0], [0.0, 1.0], [0.0, 1.0], [0.0, 0.0]],
            0.01,
        );
        let full = SynergyParams::full().fit(&ds).unwrap();
        let reduced = SynergyParams::reduced(0.8).fit(&ds).unwrap();
        assert_eq!(full.synergies[0].kept.len(), 5);
        assert_eq!(reduced.synergies[0].kept, vec![0]);
        assert_eq!(reduced.synergies[1].kept, vec![1, 2, 3]);
        for s in &reduced.synergies {
            let norm: f64 = s.coefficients.iter().map(|c| c * c).sum();
            assert!((norm - 1.0).abs() < 1e-12);
            assert!(s.correlation > 0.99 && s.flag.is_none(), "{s:?}");
        }
        // Oriented so that the activation rises with the command.
        assert!(reduced.synergies[0].coefficients[0] > 0.0);
    }

    /// With enough features to extract the synergies in parallel, each DoF still gets
    /// its own: half the features follow roll and half pitch.
    #[test]
    fn synergies_of_many_features_stay_with_their_dofs() {
        let half = PARALLEL_FROM_FEATURES / 2 + 1;
        let mix: Vec<[f64; 2]> = (0..2 * half)
            .map(|i| if i < half { [1.0, 0.0] } else { [0.0, 1.0] })
            .collect();
        let m = SynergyParams::full().fit(&mixed(&mix, 0.01)).unwrap();
        for (j, s) in m.synergies.iter().enumerate() {
            let own: f64 = s.coefficients[j * half..(j + 1) * half]
                .iter()
                .map(|c| c * c)
                .sum();
            assert!(
                own > 0.999,
                "DoF {j}: {own} of its synergy on its own features"
            );
            assert!(s.correlation > 0.99, "DoF {j}: {s:?}");
        }
    }
}
