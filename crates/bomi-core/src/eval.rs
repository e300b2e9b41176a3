//! Evaluation: R² as scikit-learn's `r2_score` defines it, cross-validation that never
//! shuffles samples, seeded noise injection, and the comparison of many methods on many
//! datasets in parallel.
//!
//! Neighbouring samples at 100 Hz are nearly identical, so a shuffled split scores a fit of
//! noise; folds here are whole repetitions (leave-one-repetition-out) or contiguous blocks
//! of time. Each fold's score is the held-out R², and a method's score on a dataset is the
//! mean over folds (as `cross_val_score(...).mean()` reports).

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::dataset::Dataset;
use crate::method::{Method, MethodSpec};
use crate::protocol::{Phase, Sign};
use crate::rng::Rng;
use crate::{CoreError, Result};

/// R² of one output from its residual and total sums of squares, with scikit-learn's
/// rules for a constant target: 1 if predicted perfectly, else 0.
pub fn r2_from_sums(sse: f64, sst: f64) -> f64 {
    if sst > 0.0 {
        1.0 - sse / sst
    } else if sse == 0.0 {
        1.0
    } else {
        0.0
    }
}

/// R² per output (`multioutput="raw_values"`) of row-major n × d predictions.
pub fn r2_score(y_true: &[f64], y_pred: &[f64], d: usize) -> Vec<f64> {
    assert_eq!(y_true.len(), y_pred.len(), "r2_score: lengths differ");
    let n = y_true.len() / d.max(1);
    (0..d)
        .map(|j| {
            let mean = (0..n).map(|i| y_true[i * d + j]).sum::<f64>() / n.max(1) as f64;
            let (mut sse, mut sst) = (0.0, 0.0);
            for i in 0..n {
                let t = y_true[i * d + j];
                sse += (t - y_pred[i * d + j]).powi(2);
                sst += (t - mean).powi(2);
            }
            r2_from_sums(sse, sst)
        })
        .collect()
}

/// The uniform average of per-output scores.
pub fn mean(values: &[f64]) -> f64 {
    values.iter().sum::<f64>() / values.len().max(1) as f64
}

/// How samples are split into folds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum CvScheme {
    /// Leave-one-repetition-out when there are two or more repetitions, else blocked
    /// 5-fold.
    Auto,
    /// Leave-one-repetition-out.
    Reps,
    /// k contiguous blocks of time.
    KFold(usize),
    /// Two folds, the positive manoeuvres and the negative ones (each rest goes with the
    /// manoeuvre after it, the final rest with the last): every fold holds every DoF, so
    /// it suits one-repetition data where blocks of time would each miss some DoF.
    Signs,
    /// Leave-one-repetition-out when there are two or more repetitions, else
    /// [`CvScheme::Signs`]: what the methods use internally to choose their penalties.
    Inner,
}

impl CvScheme {
    /// Parses `auto`, `reps`, `signs` or `kfold:K`.
    pub fn parse(s: &str) -> Result<CvScheme> {
        match s {
            "auto" => Ok(CvScheme::Auto),
            "reps" => Ok(CvScheme::Reps),
            "signs" => Ok(CvScheme::Signs),
            _ => match s.strip_prefix("kfold:").map(str::parse::<usize>) {
                Some(Ok(k)) if k >= 2 => Ok(CvScheme::KFold(k)),
                _ => Err(CoreError::InvalidParameter(format!(
                    "cross-validation `{s}`: use `reps`, `signs`, `auto` or `kfold:K` with K ≥ 2"
                ))),
            },
        }
    }
}

/// The fold of every sample and the number of folds.
pub fn fold_assignment(ds: &Dataset, scheme: CvScheme) -> Result<(Vec<usize>, usize)> {
    let reps = ds.repetitions();
    let scheme = match scheme {
        CvScheme::Auto | CvScheme::Inner if reps.len() >= 2 => CvScheme::Reps,
        CvScheme::Auto => CvScheme::KFold(5),
        CvScheme::Inner => CvScheme::Signs,
        s => s,
    };
    match scheme {
        CvScheme::Reps => {
            if reps.len() < 2 {
                return Err(CoreError::InvalidParameter(format!(
                    "leave-one-repetition-out needs two or more repetitions; this dataset has {}: use kfold:K",
                    reps.len()
                )));
            }
            let fold = ds
                .reps()
                .iter()
                .map(|r| reps.binary_search(r).expect("rep is listed"))
                .collect();
            Ok((fold, reps.len()))
        }
        CvScheme::KFold(k) => {
            let n = ds.len();
            if k < 2 || k > n {
                return Err(CoreError::InvalidParameter(format!(
                    "kfold:{k} needs 2 ≤ K ≤ the {n} samples"
                )));
            }
            Ok(((0..n).map(|i| i * k / n).collect(), k))
        }
        CvScheme::Signs => {
            let mut fold = vec![0; ds.len()];
            let mut next = None;
            for i in (0..ds.len()).rev() {
                if let Phase::Maneuver { sign, .. } = ds.phases()[i] {
                    next = Some(sign);
                }
                fold[i] = usize::from(next.unwrap_or(Sign::Negative) == Sign::Negative);
            }
            if fold.iter().all(|&f| f == fold[0]) {
                return Err(CoreError::InvalidParameter(
                    "leave-one-sign-out needs both positive and negative manoeuvres".into(),
                ));
            }
            Ok((fold, 2))
        }
        CvScheme::Auto | CvScheme::Inner => unreachable!("resolved above"),
    }
}

/// Gaussian noise added to features, by unit (DESIGN.md §5): features named `*.x`, `*.y`,
/// `*.z` are positions in metres, `*.roll`, `*.pitch`, `*.yaw` angles in radians; other
/// features get noise only when named in `named`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NoiseSpec {
    /// Standard deviation on positions, metres (default 0.01).
    pub linear_m: f64,
    /// Standard deviation on angles, radians (default 1°).
    pub angular_rad: f64,
    /// Also add noise to the training data (default: evaluation data only).
    pub on_training: bool,
    /// Standard deviations for other features, by name.
    #[serde(default)]
    pub named: Vec<(String, f64)>,
}

impl Default for NoiseSpec {
    fn default() -> Self {
        NoiseSpec {
            linear_m: 0.01,
            angular_rad: 1f64.to_radians(),
            on_training: false,
            named: vec![],
        }
    }
}

impl NoiseSpec {
    /// Parses `none`, or a comma-separated list of a linear and an angular standard
    /// deviation with units, in either order: `1cm,1deg`, `5mm,0.5deg`, `0.01m,0.02rad`.
    /// A missing kind is 0. Degrees and centimetres appear only here, at the edge.
    pub fn parse(text: &str) -> Result<Option<NoiseSpec>> {
        let text = text.trim();
        if text == "none" {
            return Ok(None);
        }
        let mut spec = NoiseSpec {
            linear_m: 0.0,
            angular_rad: 0.0,
            ..NoiseSpec::default()
        };
        for part in text.split(',').map(str::trim) {
            let split = part
                .find(|c: char| c.is_ascii_alphabetic())
                .unwrap_or(part.len());
            let (num, unit) = part.split_at(split);
            let bad = || {
                CoreError::InvalidParameter(format!(
                    "noise `{part}`: write a number and a unit (m, cm, mm, deg, rad), e.g. `1cm,1deg`, or `none`"
                ))
            };
            let v: f64 = num.trim().parse().map_err(|_| bad())?;
            if !(v.is_finite() && v >= 0.0) {
                return Err(bad());
            }
            match unit {
                "m" => spec.linear_m = v,
                "cm" => spec.linear_m = v / 100.0,
                "mm" => spec.linear_m = v / 1000.0,
                "deg" => spec.angular_rad = v.to_radians(),
                "rad" => spec.angular_rad = v,
                _ => return Err(bad()),
            }
        }
        Ok(Some(spec))
    }

    /// Per-feature standard deviations for `names`.
    pub fn stds(&self, names: &[String]) -> Vec<f64> {
        names
            .iter()
            .map(|n| {
                if let Some((_, s)) = self.named.iter().find(|(m, _)| m == n) {
                    *s
                } else if [".x", ".y", ".z"].iter().any(|s| n.ends_with(s)) {
                    self.linear_m
                } else if [".roll", ".pitch", ".yaw"].iter().any(|s| n.ends_with(s)) {
                    self.angular_rad
                } else {
                    0.0
                }
            })
            .collect()
    }

    /// `ds`'s features with noise drawn from `rng`.
    pub fn apply(&self, ds: &Dataset, rng: &mut Rng) -> Vec<f64> {
        let mut x = ds.x().to_vec();
        self.add_to(&mut x, ds.feature_names(), rng);
        x
    }

    /// Adds noise in place to row-major features `x` whose columns are `names`.
    pub fn add_to(&self, x: &mut [f64], names: &[String], rng: &mut Rng) {
        let stds = self.stds(names);
        for row in x.chunks_exact_mut(stds.len().max(1)) {
            for (v, &s) in row.iter_mut().zip(&stds) {
                if s > 0.0 {
                    *v += s * rng.normal();
                }
            }
        }
    }
}

/// A method's cross-validated scores on one dataset.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CvScore {
    /// Mean over folds of each DoF's held-out R².
    pub r2_per_dof: Vec<f64>,
    /// Mean over folds of the uniform-average R².
    pub r2: f64,
    /// Each fold's per-DoF R².
    pub folds: Vec<Vec<f64>>,
}

/// Cross-validates `method` on `ds`. With `noise`, each fold's evaluation data (and, if the
/// spec says so, its training data) get noise from a stream seeded by `seed` and the
/// fold, so every method sees the same noisy data.
pub fn cross_validate(
    method: &dyn Method,
    ds: &Dataset,
    scheme: CvScheme,
    noise: Option<&NoiseSpec>,
    seed: u64,
) -> Result<CvScore> {
    let (clean, noisy) = fold_scores(method, ds, scheme, noise, seed, noise.is_none())?;
    Ok(summarise(
        clean.or(noisy).expect("one of the two is asked for"),
    ))
}

/// [`cross_validate`] clean and with `noise` at once: when the noise is on the evaluation
/// data only, each fold is fitted once and scored on both, giving the same scores as two
/// separate calls at half the fits.
pub fn cross_validate_clean_and_noisy(
    method: &dyn Method,
    ds: &Dataset,
    scheme: CvScheme,
    noise: &NoiseSpec,
    seed: u64,
) -> Result<(CvScore, CvScore)> {
    let (clean, noisy) = fold_scores(method, ds, scheme, Some(noise), seed, true)?;
    Ok((
        summarise(clean.expect("asked for")),
        summarise(noisy.expect("asked for")),
    ))
}

/// Per-fold R² per DoF: clean when `clean` is set, noisy when `noise` is given.
type FoldScores = Option<Vec<Vec<f64>>>;

fn fold_scores(
    method: &dyn Method,
    ds: &Dataset,
    scheme: CvScheme,
    noise: Option<&NoiseSpec>,
    seed: u64,
    clean: bool,
) -> Result<(FoldScores, FoldScores)> {
    let folds = prepare_folds(ds, scheme, noise, seed)?;
    score_folds(method, &folds, ds.n_dofs(), clean)
}

/// One fold's data, prepared once and shared by every method scored on it: the clean
/// training rows, the held-out rows, and their noisy copies when noise is asked for.
struct FoldData {
    train: Dataset,
    test_x: Vec<f64>,
    test_u: Vec<f64>,
    /// The held-out features with noise.
    noisy_test_x: Option<Vec<f64>>,
    /// The training rows with noise, when the noise goes on the training data too.
    noisy_train: Option<Dataset>,
}

/// Splits `ds` into its folds and draws each fold's noise (from `seed` and the fold, so
/// every method sees the same noisy data).
fn prepare_folds(
    ds: &Dataset,
    scheme: CvScheme,
    noise: Option<&NoiseSpec>,
    seed: u64,
) -> Result<Vec<FoldData>> {
    let (fold, folds) = fold_assignment(ds, scheme)?;
    let (p, d) = (ds.n_features(), ds.n_dofs());
    let root = Rng::new(seed);
    (0..folds)
        .map(|f| {
            let train_rows: Vec<usize> = (0..ds.len()).filter(|&i| fold[i] != f).collect();
            let test_rows: Vec<usize> = (0..ds.len()).filter(|&i| fold[i] == f).collect();
            let train = ds
                .select_rows(&train_rows)
                .map_err(fold_context(f, folds))?;
            let rng = root.fork(f as u64);
            // The held-out block need not contain every DoF, so it stays plain rows.
            let mut test_x = Vec::with_capacity(test_rows.len() * p);
            let mut test_u = Vec::with_capacity(test_rows.len() * d);
            for &i in &test_rows {
                test_x.extend_from_slice(ds.x_row(i));
                test_u.extend_from_slice(ds.u_row(i));
            }
            let noisy_train = match noise {
                Some(spec) if spec.on_training => {
                    let noisy = spec.apply(&train, &mut rng.fork(1));
                    Some(train.with_features(noisy)?)
                }
                _ => None,
            };
            let noisy_test_x = noise.map(|spec| {
                let mut x = test_x.clone();
                spec.add_to(&mut x, ds.feature_names(), &mut rng.fork(2));
                x
            });
            Ok(FoldData {
                train,
                test_x,
                test_u,
                noisy_test_x,
                noisy_train,
            })
        })
        .collect()
}

/// The error context of fold `f` of `folds`.
fn fold_context(f: usize, folds: usize) -> impl Fn(CoreError) -> CoreError {
    move |e| CoreError::InvalidData(format!("fold {} of {folds}: {e}", f + 1))
}

/// `method`'s per-fold R² per DoF on prepared folds: clean when `clean` is set, noisy
/// when the folds carry noise. A fit on clean training data serves both.
fn score_folds(
    method: &dyn Method,
    folds: &[FoldData],
    d: usize,
    clean: bool,
) -> Result<(FoldScores, FoldScores)> {
    let noisy = folds.first().is_some_and(|f| f.noisy_test_x.is_some());
    let mut clean_scores = clean.then(|| Vec::with_capacity(folds.len()));
    let mut noisy_scores = noisy.then(|| Vec::with_capacity(folds.len()));
    for (f, fd) in folds.iter().enumerate() {
        let context = fold_context(f, folds.len());
        let clean_fit = if clean || fd.noisy_train.is_none() {
            Some(method.fit(&fd.train).map_err(&context)?)
        } else {
            None
        };
        if let (Some(scores), Some(m)) = (clean_scores.as_mut(), &clean_fit) {
            scores.push(r2_score(&fd.test_u, &m.apply_rows(&fd.test_x), d));
        }
        if let (Some(scores), Some(x)) = (noisy_scores.as_mut(), &fd.noisy_test_x) {
            let noisy_fit = match &fd.noisy_train {
                Some(train) => method.fit(train).map_err(&context)?,
                None => clean_fit.expect("fitted above"),
            };
            scores.push(r2_score(&fd.test_u, &noisy_fit.apply_rows(x), d));
        }
    }
    Ok((clean_scores, noisy_scores))
}

/// Means over folds of per-fold, per-DoF scores.
fn summarise(per_fold: Vec<Vec<f64>>) -> CvScore {
    let folds = per_fold.len().max(1) as f64;
    let d = per_fold.first().map_or(0, Vec::len);
    let r2_per_dof: Vec<f64> = (0..d)
        .map(|j| per_fold.iter().map(|f| f[j]).sum::<f64>() / folds)
        .collect();
    let r2 = per_fold.iter().map(|f| mean(f)).sum::<f64>() / folds;
    CvScore {
        r2_per_dof,
        r2,
        folds: per_fold,
    }
}

/// How [`compare`] evaluates.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EvalConfig {
    /// The folds.
    pub scheme: CvScheme,
    /// Noise for the noisy evaluation, or `None` for clean only.
    pub noise: Option<NoiseSpec>,
    /// Seed of the noise.
    pub seed: u64,
}

impl Default for EvalConfig {
    fn default() -> Self {
        EvalConfig {
            scheme: CvScheme::Auto,
            noise: Some(NoiseSpec::default()),
            seed: 0,
        }
    }
}

/// One method on one dataset.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Cell {
    /// The dataset's name.
    pub dataset: String,
    /// The method's name.
    pub method: String,
    /// The DoF names of the dataset.
    pub dofs: Vec<String>,
    /// Scores on clean data.
    pub clean: CvScore,
    /// Scores with noise on the evaluation data.
    pub noisy: Option<CvScore>,
}

/// Mean and sample standard deviation (ddof = 1; 0 for a single value).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MeanSd {
    /// The mean.
    pub mean: f64,
    /// The sample standard deviation.
    pub sd: f64,
}

impl MeanSd {
    /// Of `values`.
    pub fn of(values: &[f64]) -> MeanSd {
        let m = mean(values);
        let sd = if values.len() > 1 {
            (values.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (values.len() - 1) as f64).sqrt()
        } else {
            0.0
        };
        MeanSd { mean: m, sd }
    }
}

/// One method over all datasets.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MethodSummary {
    /// The method's name.
    pub method: String,
    /// R² over datasets, clean.
    pub clean: MeanSd,
    /// R² over datasets, noisy.
    pub noisy: Option<MeanSd>,
    /// Per DoF name: R² over the datasets that have that DoF (clean, noisy).
    pub per_dof: Vec<(String, MeanSd, Option<MeanSd>)>,
}

/// The result of [`compare`]: every cell, and each method's summary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Comparison {
    /// The evaluation settings.
    pub config: EvalConfig,
    /// One cell per (dataset, method), datasets outer.
    pub cells: Vec<Cell>,
    /// One summary per method, in the order given.
    pub summary: Vec<MethodSummary>,
}

/// Cross-validates every method on every dataset, clean and (if configured) noisy, in
/// parallel. Results do not depend on scheduling: the noise of dataset k is seeded by
/// (`seed`, k, fold) whatever the method.
pub fn compare(
    datasets: &[(String, Dataset)],
    methods: &[MethodSpec],
    config: &EvalConfig,
) -> Result<Comparison> {
    // Each dataset's folds and noise are prepared once and shared by its methods (the
    // noise depends on the dataset and the fold only); a dataset's fold data lives only
    // while its methods are scored.
    let cells: Vec<Vec<Cell>> = datasets
        .par_iter()
        .enumerate()
        .map(|(k, (name, ds))| {
            let seed = Rng::new(config.seed).fork(k as u64).next_u64();
            let in_dataset =
                |e: CoreError| CoreError::InvalidData(format!("dataset `{name}`: {e}"));
            let folds = prepare_folds(ds, config.scheme, config.noise.as_ref(), seed)
                .map_err(in_dataset)?;
            methods
                .par_iter()
                .map(|method| {
                    let context = |e: CoreError| {
                        CoreError::InvalidData(format!(
                            "dataset `{name}`, method `{}`: {e}",
                            method.name()
                        ))
                    };
                    let (clean, noisy) =
                        score_folds(method, &folds, ds.n_dofs(), true).map_err(context)?;
                    Ok(Cell {
                        dataset: name.clone(),
                        method: method.name().to_string(),
                        dofs: ds.dof_names().to_vec(),
                        clean: summarise(clean.expect("asked for")),
                        noisy: noisy.map(summarise),
                    })
                })
                .collect::<Result<Vec<Cell>>>()
        })
        .collect::<Result<_>>()?;
    let cells: Vec<Cell> = cells.into_iter().flatten().collect();
    let summary = methods
        .iter()
        .enumerate()
        .map(|(m, method)| {
            let mine: Vec<&Cell> = cells.iter().skip(m).step_by(methods.len()).collect();
            let clean: Vec<f64> = mine.iter().map(|c| c.clean.r2).collect();
            let noisy: Option<Vec<f64>> = mine
                .iter()
                .map(|c| c.noisy.as_ref().map(|s| s.r2))
                .collect();
            let mut dof_names: Vec<String> = Vec::new();
            for c in &mine {
                for n in &c.dofs {
                    if !dof_names.contains(n) {
                        dof_names.push(n.clone());
                    }
                }
            }
            let per_dof = dof_names
                .into_iter()
                .map(|dof| {
                    let pick = |score: &dyn Fn(&Cell) -> Option<f64>| -> Vec<f64> {
                        mine.iter().filter_map(|c| score(c)).collect()
                    };
                    let at = |c: &Cell, s: &CvScore| {
                        c.dofs
                            .iter()
                            .position(|n| *n == dof)
                            .map(|j| s.r2_per_dof[j])
                    };
                    let clean = MeanSd::of(&pick(&|c| at(c, &c.clean)));
                    let noisy = config
                        .noise
                        .as_ref()
                        .map(|_| MeanSd::of(&pick(&|c| c.noisy.as_ref().and_then(|s| at(c, s)))));
                    (dof, clean, noisy)
                })
                .collect();
            MethodSummary {
                method: method.name().to_string(),
                clean: MeanSd::of(&clean),
                noisy: noisy.map(|v| MeanSd::of(&v)),
                per_dof,
            }
        })
        .collect();
    Ok(Comparison {
        config: config.clone(),
        cells,
        summary,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn r2_edge_rules_match_sklearn() {
        // Constant target predicted perfectly → 1; constant target missed → 0.
        let t = [1.0, 2.0, 1.0, 2.0, 1.0, 2.0];
        let p = [1.0, 2.0, 1.0, 2.5, 1.0, 1.5];
        let r = r2_score(&t, &p, 2);
        assert_eq!(r[0], 1.0);
        assert_eq!(r[1], 0.0);
        let r = r2_score(&[1.0, 2.0, 3.0], &[1.0, 2.0, 4.0], 1);
        assert!((r[0] - 0.5).abs() < 1e-15);
    }

    #[test]
    fn cv_scheme_parses() {
        assert_eq!(CvScheme::parse("kfold:5").unwrap(), CvScheme::KFold(5));
        assert_eq!(CvScheme::parse("reps").unwrap(), CvScheme::Reps);
        assert_eq!(CvScheme::parse("signs").unwrap(), CvScheme::Signs);
        for bad in ["kfold:1", "kfold:x", "shuffle"] {
            assert!(CvScheme::parse(bad).is_err());
        }
    }

    #[test]
    fn noise_units_follow_names() {
        let names: Vec<String> = ["a.x", "a.roll", "speed"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let s = NoiseSpec::default().stds(&names);
        assert_eq!(s[0], 0.01);
        assert!((s[1] - 1f64.to_radians()).abs() < 1e-15);
        assert_eq!(s[2], 0.0);
    }

    #[test]
    fn noise_parses_units() {
        let s = NoiseSpec::parse("5mm, 0.5deg").unwrap().unwrap();
        assert!((s.linear_m - 0.005).abs() < 1e-15);
        assert!((s.angular_rad - 0.5f64.to_radians()).abs() < 1e-15);
        assert_eq!(NoiseSpec::parse("none").unwrap(), None);
        let d = NoiseSpec::parse("1cm,1deg").unwrap().unwrap();
        assert_eq!((d.linear_m, d.angular_rad), (0.01, 1f64.to_radians()));
        for bad in ["1", "cm", "1furlong", "-1cm", "1cm,,"] {
            assert!(NoiseSpec::parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn clean_and_noisy_at_once_equals_two_calls() {
        use crate::method::{MethodOptions, MethodSpec};
        let ds = crate::method::testdata::mixed(&[[1.0, 0.2], [0.0, 1.0], [0.5, 0.5]], 0.05);
        let m = MethodSpec::from_name("synergy", MethodOptions::default()).unwrap();
        for on_training in [false, true] {
            let noise = NoiseSpec {
                angular_rad: 0.05,
                on_training,
                ..NoiseSpec::default()
            };
            let (c, n) =
                cross_validate_clean_and_noisy(&m, &ds, CvScheme::Reps, &noise, 7).unwrap();
            assert_eq!(c, cross_validate(&m, &ds, CvScheme::Reps, None, 7).unwrap());
            assert_eq!(
                n,
                cross_validate(&m, &ds, CvScheme::Reps, Some(&noise), 7).unwrap()
            );
            assert!(n.r2 < c.r2);
        }
    }

    #[test]
    fn mean_sd_closed_form() {
        let m = MeanSd::of(&[1.0, 2.0, 3.0]);
        assert_eq!(m.mean, 2.0);
        assert!((m.sd - 1.0).abs() < 1e-15);
        assert_eq!(MeanSd::of(&[4.0]).sd, 0.0);
    }
}
