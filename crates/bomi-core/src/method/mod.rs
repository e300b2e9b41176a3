//! The mapping methods: the paper's synergy method (full and reduced) and the baselines
//! the literature compares it with, all behind one [`Method`] trait.
//!
//! Parameters are a value; `fit(&Dataset)` returns an immutable [`Mapping`] whose
//! `apply(&x, &mut u)` is the interface (the pattern of scikit-learn and linfa). Every
//! method fits an affine map `u = A x + b` over standardised features and stores it
//! collapsed to original units (DESIGN.md §5).
//!
//! | name | method |
//! |---|---|
//! | `synergy` | one PCA per DoF interval (PC1), least squares of u on the synergies |
//! | `synergy-reduced` | the same with the synergies' small coefficients dropped (`k`) |
//! | `least-squares` | ordinary least squares on all features |
//! | `ridge` | ridge regression, alpha fixed or by cross-validation |
//! | `lasso` | lasso by coordinate descent, alpha fixed or by a cross-validated path |
//! | `pcr` | principal-component regression with d components |
//! | `ranked` | the feature-ranked latent regression of Macchini et al., RA-L 2020 |

mod accumulate;
mod lasso;
mod linear;
mod pcr;
mod ranked;
pub(crate) mod stats;
mod synergy;

pub use lasso::LassoParams;
pub use linear::{LeastSquaresParams, RidgeParams};
pub use pcr::PcrParams;
pub use ranked::{Compression, RankedParams};
pub use synergy::SynergyParams;

use serde::{Deserialize, Serialize};

use crate::dataset::Dataset;
use crate::mapping::Mapping;
use crate::{CoreError, Result};

/// A fitting method: parameters in, fitted [`Mapping`] out.
pub trait Method: Send + Sync {
    /// The method's name as the CLI and mapping files spell it.
    fn name(&self) -> &'static str;
    /// Fits the method to `data`.
    fn fit(&self, data: &Dataset) -> Result<Mapping>;
}

/// The names of every method, in the order reports list them.
pub const METHOD_NAMES: [&str; 7] = [
    "synergy",
    "synergy-reduced",
    "least-squares",
    "ridge",
    "lasso",
    "pcr",
    "ranked",
];

/// Options shared by the CLI's method flags; `None` keeps each method's default.
#[derive(Debug, Clone, Copy, Default)]
pub struct MethodOptions {
    /// Feature-selection threshold of `synergy-reduced` (default 0.8).
    pub k: Option<f64>,
    /// Fixed penalty of `ridge` and `lasso` (default: chosen by cross-validation).
    pub alpha: Option<f64>,
}

/// Any of the methods, as a value that can be parsed, serialised and fitted.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "method", rename_all = "kebab-case")]
pub enum MethodSpec {
    /// The synergy method, full or reduced.
    Synergy(SynergyParams),
    /// Ordinary least squares.
    LeastSquares(LeastSquaresParams),
    /// Ridge regression.
    Ridge(RidgeParams),
    /// Lasso.
    Lasso(LassoParams),
    /// Principal-component regression.
    Pcr(PcrParams),
    /// Feature-ranked latent regression (RA-L 2020).
    Ranked(RankedParams),
}

impl MethodSpec {
    /// The method called `name` with `options` applied, or an error listing the names.
    pub fn from_name(name: &str, options: MethodOptions) -> Result<MethodSpec> {
        let spec = match name {
            "synergy" => MethodSpec::Synergy(SynergyParams::full()),
            "synergy-reduced" => {
                MethodSpec::Synergy(SynergyParams::reduced(options.k.unwrap_or(0.8)))
            }
            "least-squares" => MethodSpec::LeastSquares(LeastSquaresParams),
            "ridge" => MethodSpec::Ridge(RidgeParams {
                alpha: options.alpha,
            }),
            "lasso" => MethodSpec::Lasso(LassoParams {
                alpha: options.alpha,
                ..LassoParams::default()
            }),
            "pcr" => MethodSpec::Pcr(PcrParams::default()),
            "ranked" => MethodSpec::Ranked(RankedParams::default()),
            other => return Err(CoreError::unknown("method", other, &METHOD_NAMES)),
        };
        spec.validate()?;
        Ok(spec)
    }

    /// Parses a comma-separated list of method names.
    pub fn parse_list(list: &str, options: MethodOptions) -> Result<Vec<MethodSpec>> {
        list.split(',')
            .map(str::trim)
            .filter(|s| !s.is_empty())
            .map(|n| MethodSpec::from_name(n, options))
            .collect()
    }

    fn inner(&self) -> &dyn Method {
        match self {
            MethodSpec::Synergy(m) => m,
            MethodSpec::LeastSquares(m) => m,
            MethodSpec::Ridge(m) => m,
            MethodSpec::Lasso(m) => m,
            MethodSpec::Pcr(m) => m,
            MethodSpec::Ranked(m) => m,
        }
    }

    /// Checks the parameters' ranges.
    pub fn validate(&self) -> Result<()> {
        let positive = |what: &str, v: Option<f64>| match v {
            Some(a) if !(a.is_finite() && a > 0.0) => Err(CoreError::InvalidParameter(format!(
                "{what} must be a positive number, got {a}"
            ))),
            _ => Ok(()),
        };
        match self {
            MethodSpec::Synergy(p) => match p.k {
                Some(k) if !(k.is_finite() && k > 0.0 && k <= 1.0) => Err(
                    CoreError::InvalidParameter(format!("k must be in (0, 1], got {k}")),
                ),
                _ => Ok(()),
            },
            MethodSpec::Ridge(p) => positive("ridge alpha", p.alpha),
            MethodSpec::Lasso(p) => positive("lasso alpha", p.alpha),
            MethodSpec::Ranked(p) => match p.threshold {
                t if !(t.is_finite() && (0.0..1.0).contains(&t)) => {
                    Err(CoreError::InvalidParameter(format!(
                        "ranked threshold must be in [0, 1), got {t}"
                    )))
                }
                _ => Ok(()),
            },
            _ => Ok(()),
        }
    }
}

impl Method for MethodSpec {
    fn name(&self) -> &'static str {
        self.inner().name()
    }

    fn fit(&self, data: &Dataset) -> Result<Mapping> {
        self.inner().fit(data)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_name_parses_and_unknown_lists_them() {
        for n in METHOD_NAMES {
            assert_eq!(
                MethodSpec::from_name(n, MethodOptions::default())
                    .unwrap()
                    .name(),
                n
            );
        }
        let e = MethodSpec::from_name("svm", MethodOptions::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("svm") && e.contains("synergy-reduced") && e.contains("ranked"));
    }

    #[test]
    fn bad_options_rejected() {
        let bad_k = MethodOptions {
            k: Some(1.5),
            alpha: None,
        };
        assert!(MethodSpec::from_name("synergy-reduced", bad_k).is_err());
        let bad_alpha = MethodOptions {
            k: None,
            alpha: Some(-1.0),
        };
        assert!(MethodSpec::from_name("lasso", bad_alpha).is_err());
        assert!(MethodSpec::from_name("ridge", bad_alpha).is_err());
    }

    #[test]
    fn list_parses() {
        let l = MethodSpec::parse_list("synergy, lasso,pcr", MethodOptions::default()).unwrap();
        assert_eq!(l.len(), 3);
    }
}

/// Test data shared by the methods' unit tests.
#[cfg(test)]
pub(crate) mod testdata {
    use crate::dataset::{Dataset, DatasetParts};
    use crate::protocol::{Protocol, ProtocolParams};
    use crate::rng::Rng;
    use crate::robot::RobotProfile;

    /// The fixed-wing-2 protocol at 50 Hz; feature f is Σ_j mix[f][j] u_j plus noise of
    /// standard deviation `noise`.
    pub(crate) fn mixed(mix: &[[f64; 2]], noise: f64) -> Dataset {
        let robot = RobotProfile::builtin("fixed-wing-2").unwrap();
        let s = Protocol::new(&robot, ProtocolParams::default())
            .unwrap()
            .sampled(50.0)
            .unwrap();
        let mut rng = Rng::new(5);
        let x = (0..s.time.len())
            .flat_map(|i| {
                let u = [s.commands[2 * i], s.commands[2 * i + 1]];
                mix.iter()
                    .map(|m| m[0] * u[0] + m[1] * u[1])
                    .collect::<Vec<_>>()
            })
            .map(|v| v + noise * rng.normal())
            .collect();
        Dataset::new(DatasetParts {
            feature_names: (0..mix.len()).map(|i| format!("f{i}.roll")).collect(),
            dof_names: robot.dof_names(),
            time: s.time,
            x,
            u: s.commands,
            phases: s.phases,
            reps: s.reps,
        })
        .unwrap()
    }
}
