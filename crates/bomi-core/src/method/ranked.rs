//! Feature-ranked latent regression, the "previous method" of Macchini et al. (RA-L
//! 2020): per DoF, rank the standardised features by how much they move with the command
//! during that DoF's manoeuvres, keep the top share, compress them to one latent, and
//! regress the command on it.
//!
//! Choices where the description is open (DESIGN.md §5): the score of feature i for DoF j
//! is |mean(x̃ᵢ·u_j)| · var(x̃ᵢ) over DoF j's manoeuvre samples (x̃ standardised over all
//! training samples); the optional signal-to-noise factor is (rms(x̃ᵢ − mean) /
//! rms(x̃ᵢ − MA₅₀(x̃ᵢ)))², with a centred 50-sample moving average over the whole series,
//! evaluated on the manoeuvre samples; the kept features are those whose share of the
//! DoF's total score is ≥ `threshold` (the single best one if none is); the latent is
//! their PC1 over the manoeuvre samples, or their CCA direction against u_j (for one
//! target, the least-squares direction); u_j is regressed on its latent over all
//! training samples.

use serde::{Deserialize, Serialize};

use super::stats::{regress_on_latents, Fitting};
use super::Method;
use crate::dataset::Dataset;
use crate::linalg::{dot, solve_psd_min_norm, top_eigen, Mat};
use crate::mapping::Mapping;
use crate::Result;

/// How the kept features become one latent.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Compression {
    /// First principal component of the kept features.
    #[default]
    Pca,
    /// Canonical correlation with the DoF's command.
    Cca,
}

/// Parameters of the feature-ranked method.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RankedParams {
    /// Keep features whose share of the total score is at least this (default 0.05).
    pub threshold: f64,
    /// Multiply scores by the features' signal-to-noise ratio (default false).
    pub snr: bool,
    /// How kept features are compressed to one latent (default PCA).
    pub compression: Compression,
}

impl Default for RankedParams {
    fn default() -> Self {
        RankedParams {
            threshold: 0.05,
            snr: false,
            compression: Compression::Pca,
        }
    }
}

/// Width of the moving average of the signal-to-noise ratio, samples.
const SNR_WINDOW: usize = 50;

impl Method for RankedParams {
    fn name(&self) -> &'static str {
        "ranked"
    }

    fn fit(&self, data: &Dataset) -> Result<Mapping> {
        let f = Fitting::new(data, None)?;
        let (p, d) = (f.summary.p, f.summary.d);
        let snr = self.snr.then(|| snr_by_dof(data, &f.scaler));
        let mut t = Mat::zeros(d, p);
        let mut kept_all = Vec::with_capacity(d);
        for j in 0..d {
            let iv = f.interval(j);
            let n = iv.n.max(1) as f64;
            let score: Vec<f64> = (0..p)
                .map(|i| {
                    let xu = (iv.xu[(i, j)] + n * iv.mean_x[i] * iv.mean_u[j]) / n;
                    let s = xu.abs() * iv.xx[(i, i)] / n;
                    snr.as_ref().map_or(s, |r| s * r[j][i])
                })
                .collect();
            let sum: f64 = score.iter().sum();
            let mut kept: Vec<usize> = (0..p)
                .filter(|&i| sum > 0.0 && score[i] / sum >= self.threshold)
                .collect();
            if kept.is_empty() {
                let best = (0..p).fold(0, |b, i| if score[i] > score[b] { i } else { b });
                kept.push(best);
            }
            let sub = iv.xx.select(&kept, &kept);
            let dir: Vec<f64> = match self.compression {
                Compression::Pca => top_eigen(&sub).vector,
                Compression::Cca => {
                    let rhs = iv.xu.select(&kept, &[j]);
                    let w = solve_psd_min_norm(&sub, &rhs);
                    (0..kept.len()).map(|r| w[(r, 0)]).collect()
                }
            };
            let norm = dot(&dir, &dir).sqrt();
            for (r, &i) in kept.iter().enumerate() {
                t[(j, i)] = if norm > 0.0 { dir[r] / norm } else { 0.0 };
            }
            kept_all.push(
                kept.iter()
                    .map(|&i| data.feature_names()[i].clone())
                    .collect::<Vec<_>>(),
            );
        }
        // Each DoF is regressed on its own latent only.
        let all = &f.all;
        let mut coef = Mat::zeros(d, p);
        for j in 0..d {
            let tj = Mat::from_vec(1, p, t.row(j).to_vec());
            let mut one = all.clone();
            one.xu = all.xu.select(&(0..p).collect::<Vec<_>>(), &[j]);
            one.uu = Mat::from_vec(1, 1, vec![all.uu[(j, j)]]);
            one.mean_u = vec![all.mean_u[j]];
            coef.row_mut(j)
                .copy_from_slice(regress_on_latents(&tj, &one).row(0));
        }
        let mut params = serde_json::to_value(self).expect("parameters serialise");
        params["kept"] = serde_json::json!(kept_all);
        Ok(f.finish(self.name(), params, &coef, vec![]))
    }
}

/// Per DoF and feature, the squared signal-to-noise ratio over that DoF's manoeuvres.
fn snr_by_dof(data: &Dataset, scaler: &crate::mapping::Scaler) -> Vec<Vec<f64>> {
    let (n, p, d) = (data.len(), data.n_features(), data.n_dofs());
    let half = SNR_WINDOW / 2;
    let mut out = vec![vec![1.0; p]; d];
    let mut col = vec![0.0; n];
    let mut prefix = vec![0.0; n + 1];
    for i in 0..p {
        for (r, c) in col.iter_mut().enumerate() {
            *c = (data.x_row(r)[i] - scaler.mean[i]) / scaler.scale[i];
        }
        for r in 0..n {
            prefix[r + 1] = prefix[r] + col[r];
        }
        for (j, row) in out.iter_mut().enumerate() {
            let (mut s, mut s2, mut e2, mut m) = (0.0, 0.0, 0.0, 0usize);
            for r in (0..n).filter(|&r| data.phases()[r].dof() == Some(j)) {
                let lo = r.saturating_sub(half);
                let hi = (r + half).min(n - 1);
                let ma = (prefix[hi + 1] - prefix[lo]) / (hi + 1 - lo) as f64;
                s += col[r];
                s2 += col[r] * col[r];
                e2 += (col[r] - ma).powi(2);
                m += 1;
            }
            let mf = m.max(1) as f64;
            let signal = (s2 / mf - (s / mf).powi(2)).max(0.0);
            let noise = e2 / mf;
            row[i] = if noise > 0.0 { signal / noise } else { 1.0 };
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::r2_score;
    use crate::method::testdata::mixed;

    /// Roll moves features 0 and 1, pitch moves feature 2; features 3–5 are noise.
    fn data() -> Dataset {
        let mix = [
            [1.0, 0.0],
            [0.8, 0.0],
            [0.0, 1.0],
            [0.0, 0.0],
            [0.0, 0.0],
            [0.0, 0.0],
        ];
        mixed(&mix, 0.01)
    }

    #[test]
    fn keeps_the_features_that_move_with_each_dof() {
        for compression in [Compression::Pca, Compression::Cca] {
            for snr in [false, true] {
                let params = RankedParams {
                    compression,
                    snr,
                    ..RankedParams::default()
                };
                let m = params.fit(&data()).unwrap();
                let kept = &m.params["kept"];
                assert_eq!(
                    kept[0],
                    serde_json::json!(["f0.roll", "f1.roll"]),
                    "{params:?}"
                );
                assert_eq!(kept[1], serde_json::json!(["f2.roll"]), "{params:?}");
                let ds = data();
                let r2 = r2_score(ds.u(), &m.apply_rows(ds.x()), 2);
                assert!(r2.iter().all(|&r| r > 0.95), "{params:?}: {r2:?}");
            }
        }
    }

    #[test]
    fn a_dof_uses_only_its_own_latent() {
        let m = RankedParams::default().fit(&data()).unwrap();
        // Roll's row of A touches only features 0 and 1, pitch's only feature 2.
        assert!(m.affine.row(0)[2..].iter().all(|&a| a == 0.0));
        assert!(m
            .affine
            .row(1)
            .iter()
            .enumerate()
            .all(|(i, &a)| (i == 2) == (a != 0.0)));
    }
}
