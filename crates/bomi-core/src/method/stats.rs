//! Sufficient statistics shared by the methods: second moments of `z = [x, u]` grouped by
//! phase group (each DoF's manoeuvres, and rest) and by fold, taken in one pass over the
//! samples. Scalers, standardised blocks, regressions and held-out scores all derive
//! from them, which is what makes fitting and cross-validation fast: a fold's training
//! moments are the total minus the fold's.

use super::accumulate::grouped_moments;
use crate::dataset::Dataset;
use crate::eval::{fold_assignment, CvScheme};
use crate::linalg::{solve_psd_min_norm, Mat, Moments};
use crate::mapping::{Affine, Mapping, Provenance, Scaler, Synergy};
use crate::Result;

/// What every fit starts from: one pass over the training data, its scaler, and the
/// standardised blocks of all its samples.
pub(crate) struct Fitting<'a> {
    /// The training data.
    pub data: &'a Dataset,
    /// Moments by phase group (and by fold, when asked for).
    pub summary: Summary,
    /// The scaler of all training samples.
    pub scaler: Scaler,
    /// The standardised blocks of all training samples.
    pub all: Blocks,
}

impl<'a> Fitting<'a> {
    /// Summarises `data`, with folds by `scheme` for methods that cross-validate their
    /// parameters.
    pub fn new(data: &'a Dataset, scheme: Option<CvScheme>) -> Result<Fitting<'a>> {
        let summary = match scheme {
            Some(s) => {
                let (fold, folds) = fold_assignment(data, s)?;
                Summary::of(data, Some(&fold), folds)
            }
            None => Summary::of(data, None, 1),
        };
        let total = summary.moments(|_, _| true);
        let scaler = scaler_of(&total, &summary.shift, summary.p);
        let all = Blocks::new(&total, &summary.shift, &scaler);
        Ok(Fitting {
            data,
            summary,
            scaler,
            all,
        })
    }

    /// The standardised blocks of DoF j's manoeuvre samples.
    pub fn interval(&self, j: usize) -> Blocks {
        let m = self.summary.moments(|g, _| g == Some(j));
        Blocks::new(&m, &self.summary.shift, &self.scaler)
    }

    /// The mapping of standardised coefficients `coef_std` (d × p), with the regression's
    /// intercept over all training samples, collapsed to original units.
    pub fn finish(
        self,
        method: &str,
        params: serde_json::Value,
        coef_std: &Mat,
        synergies: Vec<Synergy>,
    ) -> Mapping {
        let affine = affine_of(coef_std, &self.all, &self.scaler);
        Mapping {
            method: method.to_string(),
            params,
            representation: None,
            features: self.data.feature_names().to_vec(),
            dofs: self.data.dof_names().to_vec(),
            scaler: self.scaler,
            synergies,
            affine,
            provenance: Provenance {
                bomi_version: env!("CARGO_PKG_VERSION").to_string(),
                samples: self.data.len(),
                source: None,
            },
        }
    }
}

/// The affine map in original units of standardised coefficients fitted on blocks `b`
/// (standardised with `scaler`), with the least-squares intercept over `b`'s samples.
pub(crate) fn affine_of(coef_std: &Mat, b: &Blocks, scaler: &Scaler) -> Affine {
    collapse(coef_std, &intercept(coef_std, b), scaler)
}

/// Moments of a dataset grouped by (phase group, fold).
#[derive(Debug, Clone)]
pub(crate) struct Summary {
    /// Number of features p.
    pub p: usize,
    /// Number of DoFs d.
    pub d: usize,
    /// Number of folds.
    pub folds: usize,
    /// The shift all moments are taken around (the first sample's z).
    pub shift: Vec<f64>,
    /// groups[fold * (d + 1) + g]; g = DoF index, or d for rest.
    groups: Vec<Moments>,
}

impl Summary {
    /// One pass over `ds`, with `fold[i]` the fold of sample i (`None`: one fold).
    pub fn of(ds: &Dataset, fold: Option<&[usize]>, folds: usize) -> Summary {
        let p = ds.n_features();
        let d = ds.n_dofs();
        let mut shift = Vec::with_capacity(p + d);
        shift.extend_from_slice(ds.x_row(0));
        shift.extend_from_slice(ds.u_row(0));
        let phases = ds.phases();
        let groups = grouped_moments(ds, &shift, folds * (d + 1), |i| {
            fold.map_or(0, |f| f[i]) * (d + 1) + phases[i].dof().unwrap_or(d)
        });
        Summary {
            p,
            d,
            folds,
            shift,
            groups,
        }
    }

    /// The moments of the samples whose (group, fold) pass `keep`.
    pub fn moments(&self, keep: impl Fn(Option<usize>, usize) -> bool) -> Moments {
        let mut m = Moments::new(self.p + self.d);
        for (k, g) in self.groups.iter().enumerate() {
            let fold = k / (self.d + 1);
            let group = k % (self.d + 1);
            let dof = (group < self.d).then_some(group);
            if keep(dof, fold) {
                m.merge(g);
            }
        }
        m
    }

    /// Every fold's held-out moments and standardised training blocks, each fold
    /// standardised with its own training scaler (as a pipeline refitted per fold is).
    pub fn cv_folds(&self) -> Vec<CvFold> {
        (0..self.folds)
            .map(|f| {
                let train = self.moments(|_, k| k != f);
                let scaler = scaler_of(&train, &self.shift, self.p);
                CvFold {
                    test: self.moments(|_, k| k == f),
                    blocks: Blocks::new(&train, &self.shift, &scaler),
                    scaler,
                }
            })
            .collect()
    }
}

/// One cross-validation fold, summarised: what its parameters are chosen from.
pub(crate) struct CvFold {
    /// The moments of the held-out samples.
    pub test: Moments,
    /// The scaler of the training samples.
    pub scaler: Scaler,
    /// The training samples' blocks, standardised with `scaler`.
    pub blocks: Blocks,
}

/// Second moments of a group of samples in standardised feature units: x̃ = (x − μ)/σ.
#[derive(Debug, Clone)]
pub(crate) struct Blocks {
    /// Number of samples.
    pub n: usize,
    /// Mean of x̃.
    pub mean_x: Vec<f64>,
    /// Mean of u.
    pub mean_u: Vec<f64>,
    /// Centred scatter of x̃ (p × p).
    pub xx: Mat,
    /// Centred cross scatter of x̃ and u (p × d).
    pub xu: Mat,
    /// Centred scatter of u (d × d).
    pub uu: Mat,
}

impl Blocks {
    /// The standardised blocks of moments `m` (taken around `shift`) under `scaler`;
    /// constant features have all-zero rows and columns.
    pub fn new(m: &Moments, shift: &[f64], scaler: &Scaler) -> Blocks {
        let p = scaler.mean.len();
        let q = m.dim();
        let d = q - p;
        let mean = m.mean(shift);
        let c = m.centered_scatter();
        let inv: Vec<f64> = scaler
            .scale
            .iter()
            .zip(&scaler.constant)
            .map(|(s, &k)| if k { 0.0 } else { 1.0 / s })
            .collect();
        let mut xx = Mat::zeros(p, p);
        let mut xu = Mat::zeros(p, d);
        let mut uu = Mat::zeros(d, d);
        for i in 0..p {
            for j in 0..p {
                xx[(i, j)] = c[(i, j)] * inv[i] * inv[j];
            }
            for j in 0..d {
                xu[(i, j)] = c[(i, p + j)] * inv[i];
            }
        }
        for i in 0..d {
            for j in 0..d {
                uu[(i, j)] = c[(p + i, p + j)];
            }
        }
        Blocks {
            n: m.n,
            mean_x: (0..p)
                .map(|i| (mean[i] - scaler.mean[i]) * inv[i])
                .collect(),
            mean_u: mean[p..].to_vec(),
            xx,
            xu,
            uu,
        }
    }
}

/// The scaler of the x part of moments `m`: population mean and standard deviation; a
/// feature counts as constant when its variance is within rounding of zero (the rule of
/// scikit-learn's `StandardScaler`), and then gets scale 1.
pub(crate) fn scaler_of(m: &Moments, shift: &[f64], p: usize) -> Scaler {
    let n = m.n.max(1) as f64;
    let mean = m.mean(shift);
    let c = m.centered_scatter();
    let mut scale = Vec::with_capacity(p);
    let mut constant = Vec::with_capacity(p);
    for i in 0..p {
        let var = (c[(i, i)] / n).max(0.0);
        let bound = n * f64::EPSILON * var + (n * mean[i].abs() * f64::EPSILON).powi(2);
        let is_const = var <= bound;
        constant.push(is_const);
        scale.push(if is_const { 1.0 } else { var.sqrt() });
    }
    Scaler {
        mean: mean[..p].to_vec(),
        scale,
        constant,
    }
}

/// Collapses coefficients over standardised features (d × p, one row per DoF) and the
/// regression's intercept into the affine map in original units:
/// A = coef · diag(1/σ), b = intercept − A μ. Constant features get coefficient 0.
fn collapse(coef_std: &Mat, intercept: &[f64], scaler: &Scaler) -> Affine {
    let d = coef_std.rows();
    let p = coef_std.cols();
    let mut a = vec![0.0; d * p];
    let mut b = intercept.to_vec();
    for j in 0..d {
        for i in 0..p {
            if scaler.constant[i] {
                continue;
            }
            let v = coef_std[(j, i)] / scaler.scale[i];
            a[j * p + i] = v;
            b[j] -= v * scaler.mean[i];
        }
    }
    Affine::new(p, a, b)
}

/// The intercept of a regression with standardised coefficients `coef_std` over blocks
/// `b`: ū − coef · x̃̄.
fn intercept(coef_std: &Mat, b: &Blocks) -> Vec<f64> {
    (0..coef_std.rows())
        .map(|j| {
            b.mean_u[j]
                - coef_std
                    .row(j)
                    .iter()
                    .zip(&b.mean_x)
                    .map(|(w, m)| w * m)
                    .sum::<f64>()
        })
        .collect()
}

/// Per-DoF residual and total sums of squares of the affine map `f` on the samples
/// summarised by `m` (taken around `shift`), without visiting the samples:
/// SSE = Σ(u − a·x − b)² from the centred scatters and means.
pub(crate) fn sums_of_squares(f: &Affine, m: &Moments, shift: &[f64]) -> Vec<(f64, f64)> {
    let p = f.n_inputs();
    let d = f.n_outputs();
    let mean = m.mean(shift);
    let c = m.centered_scatter();
    let n = m.n as f64;
    (0..d)
        .map(|j| {
            let a = f.row(j);
            let uj = p + j;
            let mut sse = c[(uj, uj)];
            for i in 0..p {
                if a[i] == 0.0 {
                    continue;
                }
                sse -= 2.0 * a[i] * c[(i, uj)];
                let ci = c.row(i);
                let quad: f64 = a.iter().zip(&ci[..p]).map(|(ak, cik)| ak * cik).sum();
                sse += a[i] * quad;
            }
            let bias = mean[uj]
                - f.offsets()[j]
                - a.iter()
                    .zip(&mean[..p])
                    .map(|(ak, mk)| ak * mk)
                    .sum::<f64>();
            sse += n * bias * bias;
            (sse.max(0.0), c[(uj, uj)].max(0.0))
        })
        .collect()
}

/// Least squares of u on the latent variables z = T x̃ (T is k × p, one direction per
/// row) over the samples of `b`, returned as coefficients over x̃ (d × p): Bᵀ T with
/// B = (T Sxx Tᵀ)⁺ T Sxu. The minimum-norm B handles collinear latents.
pub(crate) fn regress_on_latents(t: &Mat, b: &Blocks) -> Mat {
    let szz = t.matmul(&b.xx).matmul(&t.transpose());
    let szu = t.matmul(&b.xu);
    solve_psd_min_norm(&szz, &szu).transpose().matmul(t)
}
