//! The lasso: minimises RSS/(2n) + alpha ‖w‖₁ over standardised features, one DoF at a
//! time (as scikit-learn's `Lasso` fits a multi-output target), by cyclic coordinate
//! descent on the Gram matrix with a duality-gap stop. Alpha is fixed or chosen per DoF by
//! cross-validation over a log-spaced path with warm starts, as `LassoCV` does.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::stats::{affine_of, sums_of_squares, Blocks, Fitting, Summary};
use super::Method;
use crate::dataset::Dataset;
use crate::eval::CvScheme;
use crate::linalg::Mat;
use crate::mapping::Mapping;
use crate::Result;

/// Parameters of the lasso.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LassoParams {
    /// The penalty for every DoF, or `None` to choose it per DoF by cross-validation.
    pub alpha: Option<f64>,
    /// Stop when the duality gap is below `tol` times the target's mean square (as
    /// scikit-learn scales it).
    pub tol: f64,
    /// At most this many sweeps over the coordinates.
    pub max_iter: usize,
    /// Number of alphas on the cross-validation path (default 100).
    pub n_alphas: usize,
    /// The path runs from alpha_max down to `eps` · alpha_max (default 1e-3).
    pub eps: f64,
}

impl Default for LassoParams {
    fn default() -> Self {
        LassoParams {
            alpha: None,
            tol: 1e-4,
            max_iter: 10_000,
            n_alphas: 100,
            eps: 1e-3,
        }
    }
}

/// The outcome of one coordinate-descent solve.
#[derive(Debug, Clone, Copy)]
struct Solve {
    gap: f64,
    converged: bool,
}

impl LassoParams {
    /// Solves one DoF's lasso over the Gram `q_mat` = X̃ᵀX̃/n and `q` = X̃ᵀu/n (centred),
    /// `yy` = uᵀu/n, starting from and updating `w`.
    fn solve(&self, gram: &Mat, q: &[f64], yy: f64, alpha: f64, w: &mut [f64]) -> Solve {
        let p = q.len();
        let mut qw: Vec<f64> = (0..p)
            .map(|i| gram.row(i).iter().zip(w.iter()).map(|(a, b)| a * b).sum())
            .collect();
        let mut last = Solve {
            gap: f64::INFINITY,
            converged: false,
        };
        for _ in 0..self.max_iter {
            for i in 0..p {
                let qii = gram[(i, i)];
                if qii <= 0.0 {
                    continue;
                }
                let rho = q[i] - qw[i] + qii * w[i];
                let new = soft_threshold(rho, alpha) / qii;
                let delta = new - w[i];
                if delta != 0.0 {
                    w[i] = new;
                    // The Gram matrix is symmetric: its row i is column i, contiguous.
                    for (v, g) in qw.iter_mut().zip(gram.row(i)) {
                        *v += g * delta;
                    }
                }
            }
            let gap = duality_gap(q, &qw, yy, alpha, w);
            last = Solve {
                gap,
                converged: gap <= self.tol * yy.max(f64::MIN_POSITIVE),
            };
            if last.converged {
                break;
            }
        }
        last
    }

    /// Fits every DoF at `alphas[j]` from the per-sample moments `g`, warm-starting from
    /// `coef`; the DoFs in parallel.
    fn fit_all(&self, g: &PerSample, alphas: &[f64], coef: &mut Mat) -> Vec<Solve> {
        let p = coef.cols();
        coef.as_mut_slice()
            .par_chunks_mut(p.max(1))
            .zip(alphas)
            .enumerate()
            .map(|(j, (w, &alpha))| self.solve(&g.gram, g.q.row(j), g.yy[j], alpha, w))
            .collect()
    }

    /// DoF j's coefficients along its path `alphas`, each solve warm-started from the
    /// previous one.
    fn path(&self, g: &PerSample, j: usize, alphas: impl Iterator<Item = f64>) -> Vec<Vec<f64>> {
        let mut w = vec![0.0; g.gram.cols()];
        alphas
            .map(|alpha| {
                self.solve(&g.gram, g.q.row(j), g.yy[j], alpha, &mut w);
                w.clone()
            })
            .collect()
    }

    /// Per DoF, the smallest alpha that makes every coefficient zero: max |x̃ᵢ·u|/n.
    fn alpha_max(b: &Blocks) -> Vec<f64> {
        let n = b.n.max(1) as f64;
        let (p, d) = (b.xu.rows(), b.xu.cols());
        (0..d)
            .map(|j| (0..p).fold(0.0_f64, |m, i| m.max(b.xu[(i, j)].abs())) / n)
            .collect()
    }

    /// Chooses each DoF's alpha on its path by the smallest mean held-out squared error.
    fn cv_alphas(&self, summary: &Summary, full: &Blocks) -> Vec<f64> {
        let d = summary.d;
        let amax = Self::alpha_max(full);
        let grid = |j: usize, k: usize| {
            let frac = if self.n_alphas > 1 {
                k as f64 / (self.n_alphas - 1) as f64
            } else {
                0.0
            };
            amax[j] * self.eps.powf(frac)
        };
        let folds = summary.cv_folds();
        let per_sample: Vec<PerSample> = folds.iter().map(|f| PerSample::of(&f.blocks)).collect();
        // Every (fold, DoF) path in parallel: paths[f · d + j][k] is DoF j's coefficients
        // at the path's k-th alpha, trained without fold f.
        let paths: Vec<Vec<Vec<f64>>> = (0..folds.len() * d)
            .into_par_iter()
            .map(|t| {
                let (f, j) = (t / d, t % d);
                self.path(&per_sample[f], j, (0..self.n_alphas).map(|k| grid(j, k)))
            })
            .collect();
        let mut mse = vec![vec![0.0; self.n_alphas]; d];
        for (f, fold) in folds.iter().enumerate() {
            let test = &fold.test;
            for k in 0..self.n_alphas {
                let rows = (0..d).flat_map(|j| paths[f * d + j][k].iter().copied());
                let coef = Mat::from_vec(d, summary.p, rows.collect());
                let affine = affine_of(&coef, &fold.blocks, &fold.scaler);
                let sums = sums_of_squares(&affine, test, &summary.shift);
                for (row, (sse, _)) in mse.iter_mut().zip(sums) {
                    row[k] += sse / test.n.max(1) as f64 / summary.folds as f64;
                }
            }
        }
        (0..d)
            .map(|j| {
                // Strict `<`: ties go to the larger alpha, which comes first on the path.
                let best =
                    (0..self.n_alphas).fold(0, |b, k| if mse[j][k] < mse[j][b] { k } else { b });
                grid(j, best)
            })
            .collect()
    }
}

/// The lasso's inputs in per-sample units, formed once per set of training blocks and
/// shared by every alpha of a path: X̃ᵀX̃/n, X̃ᵀu/n (one row per DoF) and uᵀu/n (centred).
struct PerSample {
    gram: Mat,
    q: Mat,
    yy: Vec<f64>,
}

impl PerSample {
    fn of(b: &Blocks) -> PerSample {
        let n = b.n.max(1) as f64;
        let (p, d) = (b.xu.rows(), b.xu.cols());
        let mut gram = b.xx.clone();
        gram.as_mut_slice().iter_mut().for_each(|v| *v /= n);
        let mut q = Mat::zeros(d, p);
        for j in 0..d {
            for i in 0..p {
                q[(j, i)] = b.xu[(i, j)] / n;
            }
        }
        PerSample {
            gram,
            q,
            yy: (0..d).map(|j| b.uu[(j, j)] / n).collect(),
        }
    }
}

#[inline]
fn soft_threshold(x: f64, t: f64) -> f64 {
    if x > t {
        x - t
    } else if x < -t {
        x + t
    } else {
        0.0
    }
}

/// The duality gap of the lasso in per-sample units (scikit-learn's, divided by n):
/// with residual r = u − X̃w, dual point θ = c·r, c = min(1, alpha / ‖X̃ᵀr/n‖∞).
fn duality_gap(q: &[f64], qw: &[f64], yy: f64, alpha: f64, w: &[f64]) -> f64 {
    let wq: f64 = w.iter().zip(q).map(|(a, b)| a * b).sum();
    let wqw: f64 = w.iter().zip(qw).map(|(a, b)| a * b).sum();
    let r2 = (yy - 2.0 * wq + wqw).max(0.0);
    let dual_norm = q
        .iter()
        .zip(qw)
        .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
    let c = if dual_norm > alpha {
        alpha / dual_norm
    } else {
        1.0
    };
    let l1: f64 = w.iter().map(|v| v.abs()).sum();
    0.5 * r2 * (1.0 + c * c) + alpha * l1 - c * (yy - wq)
}

impl Method for LassoParams {
    fn name(&self) -> &'static str {
        "lasso"
    }

    fn fit(&self, data: &Dataset) -> Result<Mapping> {
        let f = Fitting::new(data, Some(CvScheme::Inner))?;
        let (p, d) = (f.summary.p, f.summary.d);
        let alphas = match self.alpha {
            Some(a) => vec![a; d],
            None => self.cv_alphas(&f.summary, &f.all),
        };
        let mut coef = Mat::zeros(d, p);
        let solves = self.fit_all(&PerSample::of(&f.all), &alphas, &mut coef);
        let nonzero: Vec<usize> = (0..d)
            .map(|j| coef.row(j).iter().filter(|v| **v != 0.0).count())
            .collect();
        let params = serde_json::json!({
            "alpha": alphas,
            "alpha_by_cv": self.alpha.is_none(),
            "tol": self.tol,
            "max_iter": self.max_iter,
            "nonzero": nonzero,
            "duality_gap": solves.iter().map(|s| s.gap).collect::<Vec<_>>(),
            "converged": solves.iter().all(|s| s.converged),
        });
        Ok(f.finish(self.name(), params, &coef, vec![]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_feature_closed_form() {
        // With one standardised feature, w = soft(q, alpha) / Q.
        let gram = Mat::from_vec(1, 1, vec![1.0]);
        let mut w = [0.0];
        let s = LassoParams::default().solve(&gram, &[0.8], 1.0, 0.3, &mut w);
        assert!(s.converged);
        assert!((w[0] - 0.5).abs() < 1e-12);
        let mut w = [0.0];
        LassoParams::default().solve(&gram, &[0.2], 1.0, 0.3, &mut w);
        assert_eq!(w[0], 0.0);
    }

    #[test]
    fn gap_is_zero_at_the_optimum_of_one_feature() {
        let gap = duality_gap(&[0.8], &[0.5], 1.0, 0.3, &[0.5]);
        assert!(gap.abs() < 1e-12, "{gap}");
    }
}
