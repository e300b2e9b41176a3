//! Statistics of a user study (DESIGN.md §5, "Study analyses"): the rank tests and
//! t-tests with which the paper compares interfaces on task metrics and NASA-TLX scores,
//! their effect sizes, and the descriptive numbers reported beside them.
//!
//! Every test reproduces what `scipy.stats` 1.17 reports with its default options (the
//! fixtures in `tests/stats_oracle/` are made by scipy and checked by
//! `tests/stats_oracle.rs`):
//!
//! | function | scipy | statistic | effect size |
//! |---|---|---|---|
//! | [`mann_whitney_u`] | `mannwhitneyu(x, y)` | U₁ of `x` | rank-biserial r |
//! | [`wilcoxon_signed_rank`] | `wilcoxon(x, y)` | min(W⁺, W⁻) two-sided, W⁺ one-sided | matched-pairs rank-biserial r |
//! | [`welch_t_test`] | `ttest_ind(x, y, equal_var=False)` | t | Cohen's d (average variance) |
//! | [`student_t_test`] | `ttest_ind(x, y)` | t | Cohen's d (pooled SD) |
//! | [`paired_t_test`] | `ttest_rel(x, y)` | t | Cohen's d_z |
//!
//! **Which p-value scipy's `method="auto"` computes**, verified in the scipy 1.17.1 source
//! (`scipy/stats/_mannwhitneyu.py::_mwu_choose_method`, `scipy/stats/_wilcoxon.py`) and
//! by the fixtures, and reproduced here:
//!
//! * Mann–Whitney U: the *exact* null distribution when there are no ties and at least
//!   one sample has 8 or fewer values; otherwise the normal approximation with tie
//!   correction and continuity correction (`use_continuity=True`).
//! * Wilcoxon signed-rank (`zero_method="wilcox"`: zero differences are dropped, but they
//!   count in the sample size n of the rule): n > 50 → normal approximation with tie
//!   correction and *no* continuity correction (`correction=False`); n ≤ 50 without ties
//!   or zeros → the exact distribution; n ≤ 13 with ties or zeros → the exact
//!   permutation distribution of W⁺ over all 2ⁿ sign flips (scipy runs
//!   `permutation_test`, which enumerates all of them when 2ⁿ ≤ 9999); 13 < n ≤ 50 with
//!   ties or zeros → the normal approximation.
//!
//! Alternatives follow scipy: [`Alternative::Greater`] means that `x` tends to be larger
//! than `y` (for paired tests, that the differences `x − y` tend to be positive).
//!
//! **Which test to report.** [`compare_conditions`] returns both the parametric and the
//! rank test of a comparison; a report states which one it shows (the field
//! [`TestResult::test`] names it, and [`TestResult::summary`] writes a one-line
//! statement). With the small samples of a user study and bounded scores such as
//! NASA-TLX the rank tests are the safer default; the t-tests are there for metrics that
//! are plausibly normal.
//!
//! **Special functions** ([`ln_gamma`], [`ln_beta`], [`reg_inc_beta`], [`erfc`],
//! [`normal_cdf`], [`student_t_cdf`] …) are implemented here from their textbook
//! definitions, to about 1e-13 relative accuracy: the Stirling series with Bernoulli
//! numbers for ln Γ (Abramowitz & Stegun 6.1.40, with the recurrence 6.1.15 to shift
//! small arguments up), the continued fraction of the regularised incomplete beta
//! function (A&S 26.5.8, DLMF 8.17.22) evaluated by the modified Lentz algorithm
//! (Numerical Recipes 3rd ed. §5.2 and §6.4), and for erfc the power series of A&S
//! 7.1.6 below 2 and the continued fraction of A&S 7.1.14 above.
//!
//! **Descriptives** ([`percentile`], [`median`], [`iqr`], [`describe`]) follow numpy:
//! `np.percentile`'s default linear interpolation, `np.median`, the sample SD with
//! `ddof = 1`.

use std::fmt;
use std::ops::{AddAssign, SubAssign};
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::{CoreError, Result};

// ---------------------------------------------------------------------------------------
// Special functions
// ---------------------------------------------------------------------------------------

/// ½ ln(2π).
const HALF_LN_2PI: f64 = 0.918_938_533_204_672_8;
/// 1/√π.
const FRAC_1_SQRT_PI: f64 = 0.564_189_583_547_756_3;
/// Where the Stirling series is used directly: at x ≥ 10 its eight terms are accurate to
/// a few units in the last place.
const STIRLING_MIN: f64 = 10.0;

/// The Stirling-series remainder ω(x) = ln Γ(x) − [(x − ½) ln x − x + ½ ln 2π]
/// = Σₖ B₂ₖ / (2k (2k − 1) x²ᵏ⁻¹), k = 1..8 (A&S 6.1.40), for x ≥ [`STIRLING_MIN`].
fn stirling_remainder(x: f64) -> f64 {
    // B₂ₖ / (2k (2k − 1)) for k = 1..8, with B₂ = 1/6, B₄ = −1/30, B₆ = 1/42,
    // B₈ = −1/30, B₁₀ = 5/66, B₁₂ = −691/2730, B₁₄ = 7/6, B₁₆ = −3617/510.
    const C: [f64; 8] = [
        1.0 / 12.0,
        -1.0 / 360.0,
        1.0 / 1260.0,
        -1.0 / 1680.0,
        1.0 / 1188.0,
        -691.0 / 360_360.0,
        1.0 / 156.0,
        -3617.0 / 122_400.0,
    ];
    let r = 1.0 / (x * x);
    let mut s = 0.0;
    for c in C.iter().rev() {
        s = s * r + c;
    }
    s / x
}

/// The natural logarithm of the gamma function, ln Γ(x), for x > 0 (NaN otherwise).
///
/// Stirling's series (A&S 6.1.40) for x ≥ 10; below, the recurrence
/// Γ(x) = Γ(x + k) / (x (x + 1) ⋯ (x + k − 1)) (A&S 6.1.15) shifts the argument up.
/// Relative accuracy about 1e-14 (within 5e-14 against `scipy.special.gammaln` on the
/// fixtures), absolute accuracy about 2e-15 near the zeros at 1 and 2.
pub fn ln_gamma(x: f64) -> f64 {
    if x.is_nan() || x <= 0.0 {
        return f64::NAN;
    }
    if x.is_infinite() {
        return f64::INFINITY;
    }
    if x >= STIRLING_MIN {
        return (x - 0.5) * x.ln() - x + HALF_LN_2PI + stirling_remainder(x);
    }
    let mut prod = 1.0;
    let mut z = x;
    while z < STIRLING_MIN {
        prod *= z;
        z += 1.0;
    }
    (z - 0.5) * z.ln() - z + HALF_LN_2PI + stirling_remainder(z) - prod.ln()
}

/// The natural logarithm of the beta function, ln B(a, b) = ln Γ(a) + ln Γ(b) − ln Γ(a + b),
/// for a, b > 0 (NaN otherwise).
///
/// For large arguments the Stirling forms of the three terms are combined before
/// evaluating them (with `ln_1p`), so that the large, nearly cancelling parts of
/// ln Γ(a) and ln Γ(a + b) never meet in floating point: the result keeps its relative
/// accuracy even for a = 10⁶, b = ½ (the case of a t-test with many degrees of freedom).
pub fn ln_beta(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() || a <= 0.0 || b <= 0.0 {
        return f64::NAN;
    }
    let (s, l) = if a < b { (a, b) } else { (b, a) };
    if l < STIRLING_MIN {
        return ln_gamma(s) + ln_gamma(l) - ln_gamma(s + l);
    }
    let sum = s + l;
    if s < STIRLING_MIN {
        // ln Γ(l) − ln Γ(l + s) = −(l + s − ½) ln(1 + s/l) − s ln l + s + ω(l) − ω(l + s)
        let diff = -(sum - 0.5) * (s / l).ln_1p() - s * l.ln() + s + stirling_remainder(l)
            - stirling_remainder(sum);
        return ln_gamma(s) + diff;
    }
    // Both large: ½ ln 2π − ½ ln(a + b) + (a − ½) ln(a/(a + b)) + (b − ½) ln(b/(a + b)) + ω's
    HALF_LN_2PI - 0.5 * sum.ln() - (l - 0.5) * (s / l).ln_1p()
        + (s - 0.5) * (s / sum).ln()
        + stirling_remainder(s)
        + stirling_remainder(l)
        - stirling_remainder(sum)
}

/// Evaluates the continued fraction b₀ + a₁/(b₁ + a₂/(b₂ + …)) by the modified Lentz
/// algorithm (Numerical Recipes 3rd ed. §5.2); `term(j)` gives (aⱼ, bⱼ) for j ≥ 1.
fn lentz(b0: f64, mut term: impl FnMut(usize) -> (f64, f64)) -> f64 {
    const TINY: f64 = 1e-300;
    const MAX_TERMS: usize = 100_000;
    let mut f = if b0 == 0.0 { TINY } else { b0 };
    let mut c = f;
    let mut d = 0.0;
    for j in 1..=MAX_TERMS {
        let (a, b) = term(j);
        d = b + a * d;
        if d.abs() < TINY {
            d = TINY;
        }
        c = b + a / c;
        if c.abs() < TINY {
            c = TINY;
        }
        d = 1.0 / d;
        let delta = c * d;
        f *= delta;
        if (delta - 1.0).abs() <= f64::EPSILON {
            break;
        }
    }
    f
}

/// I_x(a, b) and its complement 1 − I_x(a, b), given x and y = 1 − x separately so that
/// a caller who knows y more precisely than 1 − x (the t distribution) keeps that
/// precision. Each of the two is computed without cancellation where it is the small one.
fn inc_beta_pair(a: f64, b: f64, x: f64, y: f64) -> (f64, f64) {
    if x <= 0.0 {
        return (0.0, 1.0);
    }
    if y <= 0.0 {
        return (1.0, 0.0);
    }
    // The continued fraction converges fast for x < (a + 1)/(a + b + 2); otherwise use
    // I_x(a, b) = 1 − I_{1−x}(b, a).
    if x * (a + b + 2.0) < a + 1.0 {
        let w = inc_beta_front(a, b, x, y) / inc_beta_cf(a, b, x);
        (w, 1.0 - w)
    } else {
        let w = inc_beta_front(b, a, y, x) / inc_beta_cf(b, a, y);
        (1.0 - w, w)
    }
}

/// x^a y^b / (a B(a, b)), with y = 1 − x.
fn inc_beta_front(a: f64, b: f64, x: f64, y: f64) -> f64 {
    let ln_x = if y < 0.5 { (-y).ln_1p() } else { x.ln() };
    let ln_y = if x < 0.5 { (-x).ln_1p() } else { y.ln() };
    (a * ln_x + b * ln_y - ln_beta(a, b)).exp() / a
}

/// The continued fraction 1 + d₁/(1 + d₂/(1 + …)) of the incomplete beta function
/// (A&S 26.5.8), with d₂ₘ₊₁ = −(a + m)(a + b + m) x / ((a + 2m)(a + 2m + 1)) and
/// d₂ₘ = m (b − m) x / ((a + 2m − 1)(a + 2m)).
fn inc_beta_cf(a: f64, b: f64, x: f64) -> f64 {
    lentz(1.0, |j| {
        let m = (j / 2) as f64;
        let d = if j % 2 == 1 {
            -(a + m) * (a + b + m) * x / ((a + 2.0 * m) * (a + 2.0 * m + 1.0))
        } else {
            m * (b - m) * x / ((a + 2.0 * m - 1.0) * (a + 2.0 * m))
        };
        (d, 1.0)
    })
}

/// The regularised incomplete beta function I_x(a, b) = B(x; a, b) / B(a, b) for
/// a, b > 0 and 0 ≤ x ≤ 1 (NaN otherwise), as `scipy.special.betainc`.
pub fn reg_inc_beta(a: f64, b: f64, x: f64) -> f64 {
    if a.is_nan() || b.is_nan() || x.is_nan() || a <= 0.0 || b <= 0.0 || !(0.0..=1.0).contains(&x) {
        return f64::NAN;
    }
    inc_beta_pair(a, b, x, 1.0 - x).0
}

/// e^{−x²}, with x² split as xₕ² + (x − xₕ)(x + xₕ) (xₕ: x with its low mantissa bits
/// cleared) so that the rounding of x² does not cost relative accuracy for large x.
fn exp_neg_sq(x: f64) -> f64 {
    let xh = f64::from_bits(x.to_bits() & 0xffff_ffff_f800_0000);
    (-xh * xh).exp() * (-(x - xh) * (x + xh)).exp()
}

/// The complementary error function erfc(x) = 1 − erf(x), with relative accuracy about
/// 1e-14 also deep in the upper tail (until it underflows near x = 27).
///
/// |x| < 2: erf from the series erf x = (2/√π) e^{−x²} Σₙ 2ⁿ x²ⁿ⁺¹ / (1·3⋯(2n + 1))
/// (A&S 7.1.6; all terms positive). x ≥ 2: the continued fraction
/// erfc x = (e^{−x²}/√π) / (x + ½/(x + 1/(x + (3/2)/(x + …)))) (A&S 7.1.14).
pub fn erfc(x: f64) -> f64 {
    if x.is_nan() {
        return f64::NAN;
    }
    if x < 0.0 {
        return 2.0 - erfc(-x);
    }
    if x < 2.0 {
        return 1.0 - erf_series(x);
    }
    if x > 27.3 {
        return 0.0;
    }
    let g = lentz(x, |j| (j as f64 * 0.5, x));
    exp_neg_sq(x) * FRAC_1_SQRT_PI / g
}

/// erf(x) for 0 ≤ x < 2 by the positive series of A&S 7.1.6.
fn erf_series(x: f64) -> f64 {
    let x2 = x * x;
    let mut term = x;
    let mut sum = x;
    let mut n = 0.0;
    loop {
        n += 1.0;
        term *= 2.0 * x2 / (2.0 * n + 1.0);
        sum += term;
        if term <= sum * f64::EPSILON * 0.25 {
            break;
        }
    }
    2.0 * FRAC_1_SQRT_PI * exp_neg_sq(x) * sum
}

/// The standard normal CDF Φ(z) = ½ erfc(−z/√2), as `scipy.special.ndtr`.
pub fn normal_cdf(z: f64) -> f64 {
    0.5 * erfc(-z * std::f64::consts::FRAC_1_SQRT_2)
}

/// The standard normal survival function 1 − Φ(z) = Φ(−z), without cancellation.
pub fn normal_sf(z: f64) -> f64 {
    normal_cdf(-z)
}

/// P(|T| ≥ |t|) for Student's t with `df` degrees of freedom: I_{df/(df+t²)}(df/2, ½).
fn student_t_two_tail(t: f64, df: f64) -> f64 {
    if !df.is_finite() {
        return 2.0 * normal_sf(t.abs());
    }
    if t.is_infinite() {
        return 0.0;
    }
    let t2 = t * t;
    let x = df / (df + t2);
    let y = 1.0 / (1.0 + df / t2);
    inc_beta_pair(0.5 * df, 0.5, x, y).0
}

/// The CDF of Student's t distribution with `df` > 0 degrees of freedom (non-integer
/// allowed), as `scipy.stats.t.cdf`; NaN for a NaN argument or df ≤ 0.
pub fn student_t_cdf(t: f64, df: f64) -> f64 {
    if t.is_nan() || df.is_nan() || df <= 0.0 {
        return f64::NAN;
    }
    let tail = 0.5 * student_t_two_tail(t, df);
    if t < 0.0 {
        tail
    } else {
        // 1 − tail; for t ≥ 0 the tail is ≤ ½, so there is no cancellation to fear.
        1.0 - tail
    }
}

/// The survival function 1 − F(t) of Student's t distribution (see [`student_t_cdf`]).
pub fn student_t_sf(t: f64, df: f64) -> f64 {
    student_t_cdf(-t, df)
}

// ---------------------------------------------------------------------------------------
// Results
// ---------------------------------------------------------------------------------------

/// The alternative hypothesis of a test, as scipy's `alternative` argument.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Alternative {
    /// The two conditions differ (in either direction).
    #[default]
    TwoSided,
    /// `x` tends to be smaller than `y` (paired: the differences x − y tend to be negative).
    Less,
    /// `x` tends to be larger than `y` (paired: the differences x − y tend to be positive).
    Greater,
}

impl Alternative {
    /// The name scipy uses: `two-sided`, `less`, `greater`.
    pub fn as_str(self) -> &'static str {
        match self {
            Alternative::TwoSided => "two-sided",
            Alternative::Less => "less",
            Alternative::Greater => "greater",
        }
    }
}

impl fmt::Display for Alternative {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for Alternative {
    type Err = CoreError;

    /// Parses `two-sided` (also `two_sided`, `two`), `less` or `greater`.
    fn from_str(s: &str) -> Result<Self> {
        match s.trim().to_ascii_lowercase().as_str() {
            "two-sided" | "two_sided" | "two" => Ok(Alternative::TwoSided),
            "less" => Ok(Alternative::Less),
            "greater" => Ok(Alternative::Greater),
            _ => Err(CoreError::unknown(
                "alternative",
                s,
                &["two-sided", "less", "greater"],
            )),
        }
    }
}

/// [`TestResult::method`] of a p-value from the exact null distribution.
pub const METHOD_EXACT: &str = "exact";
/// [`TestResult::method`] of a Wilcoxon p-value from the exact permutation (sign-flip)
/// distribution, used for n ≤ 13 when there are ties or zero differences.
pub const METHOD_PERMUTATION: &str = "exact permutation distribution (ties or zero differences)";
/// [`TestResult::method`] of the Mann–Whitney normal approximation.
pub const METHOD_NORMAL_TIE_CONTINUITY: &str =
    "normal approximation with tie and continuity correction";
/// [`TestResult::method`] of the Wilcoxon normal approximation.
pub const METHOD_NORMAL_TIE: &str = "normal approximation with tie correction";
/// [`TestResult::method`] of Welch's t-test.
pub const METHOD_WELCH: &str = "Student t distribution, Welch–Satterthwaite df";
/// [`TestResult::method`] of Student's and the paired t-test.
pub const METHOD_T: &str = "Student t distribution";

/// The outcome of one test, in the form a report states it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TestResult {
    /// The test: `Mann–Whitney U`, `Wilcoxon signed-rank`, `Welch's t-test`,
    /// `Student's t-test`, `paired t-test`.
    pub test: String,
    /// The statistic as scipy reports it (U₁; min(W⁺, W⁻) or W⁺; t).
    pub statistic: f64,
    /// The p-value of the chosen alternative.
    pub p_value: f64,
    /// The effect size (sign: positive when `x` tends to be larger than `y`).
    pub effect_size: f64,
    /// The effect size's name: `rank-biserial r`, `matched-pairs rank-biserial r`,
    /// `Cohen's d`, `Cohen's d_z`.
    pub effect_size_name: String,
    /// Sample sizes: `[n_x, n_y]` for unpaired tests, `[pairs]` for the paired t-test, and
    /// `[pairs, non-zero differences]` for the Wilcoxon test (zero differences are dropped).
    pub n: Vec<usize>,
    /// How the p-value was computed (one of the `METHOD_*` constants).
    pub method: String,
    /// Degrees of freedom of a t-test; `None` for the rank tests.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub df: Option<f64>,
    /// The alternative hypothesis tested.
    #[serde(default)]
    pub alternative: Alternative,
}

impl TestResult {
    /// One line for a report, e.g.
    /// `Mann–Whitney U = 3, p = 0.018 (two-sided, exact), rank-biserial r = -0.83, n = 5, 7`.
    pub fn summary(&self) -> String {
        let stat = if self.statistic.fract() == 0.0 && self.statistic.abs() < 1e15 {
            format!("{}", self.statistic)
        } else {
            format!("{:.3}", self.statistic)
        };
        let name = match self.df {
            Some(df) if df.fract() == 0.0 => format!("{} t({df})", self.test),
            Some(df) => format!("{} t({df:.2})", self.test),
            None => self.test.clone(),
        };
        let n: Vec<String> = self.n.iter().map(|v| v.to_string()).collect();
        format!(
            "{name} = {stat}, {} ({}, {}), {} = {:.2}, n = {}",
            format_p(self.p_value),
            self.alternative,
            self.method,
            self.effect_size_name,
            self.effect_size,
            n.join(", ")
        )
    }
}

/// A p-value as reports write it: `p < 0.001`, `p = 0.0042` (four decimals below 0.01),
/// else `p = 0.029` (three decimals).
pub fn format_p(p: f64) -> String {
    if p.is_nan() {
        "p = NaN".to_string()
    } else if p < 0.001 {
        "p < 0.001".to_string()
    } else if p < 0.01 {
        format!("p = {p:.4}")
    } else {
        format!("p = {p:.3}")
    }
}

// ---------------------------------------------------------------------------------------
// Input checks and ranks
// ---------------------------------------------------------------------------------------

/// Checks that a sample has at least `min_n` values, all finite.
fn check_sample(test: &str, name: &str, x: &[f64], min_n: usize) -> Result<()> {
    if x.is_empty() {
        return Err(CoreError::InvalidData(format!(
            "{test}: sample `{name}` is empty"
        )));
    }
    if x.len() < min_n {
        return Err(CoreError::InvalidData(format!(
            "{test}: sample `{name}` has {} value(s), at least {min_n} are needed",
            x.len()
        )));
    }
    if let Some(i) = x.iter().position(|v| !v.is_finite()) {
        return Err(CoreError::InvalidData(format!(
            "{test}: sample `{name}` has a non-finite value ({}) at index {i}",
            x[i]
        )));
    }
    Ok(())
}

/// Checks the two samples of a paired test: same length, at least `min_n` pairs, finite.
fn check_paired(test: &str, x: &[f64], y: &[f64], min_n: usize) -> Result<()> {
    if x.is_empty() || y.is_empty() {
        check_sample(test, "x", x, min_n)?;
        check_sample(test, "y", y, min_n)?;
    }
    if x.len() != y.len() {
        return Err(CoreError::InvalidData(format!(
            "{test}: paired samples must have the same length, x has {} and y has {}",
            x.len(),
            y.len()
        )));
    }
    check_sample(test, "x", x, min_n)?;
    check_sample(test, "y", y, min_n)
}

/// Average ranks (1-based, ties get the mean of their ranks, as `scipy.stats.rankdata`)
/// and the size of every group of equal values.
fn average_ranks(values: &[f64]) -> (Vec<f64>, Vec<usize>) {
    let mut order: Vec<usize> = (0..values.len()).collect();
    order.sort_by(|&i, &j| values[i].total_cmp(&values[j]));
    let mut ranks = vec![0.0; values.len()];
    let mut groups = Vec::new();
    let mut start = 0;
    while start < order.len() {
        let mut end = start + 1;
        while end < order.len() && values[order[end]] == values[order[start]] {
            end += 1;
        }
        // Positions start..end hold ranks start+1 ..= end; their mean:
        let rank = (start + 1 + end) as f64 / 2.0;
        for &i in &order[start..end] {
            ranks[i] = rank;
        }
        groups.push(end - start);
        start = end;
    }
    (ranks, groups)
}

/// Σ (t³ − t) over tie groups.
fn tie_term(groups: &[usize]) -> f64 {
    groups
        .iter()
        .map(|&t| {
            let t = t as f64;
            t * t * t - t
        })
        .sum()
}

// ---------------------------------------------------------------------------------------
// Mann–Whitney U
// ---------------------------------------------------------------------------------------

/// The Mann–Whitney U test (Wilcoxon rank-sum test) of two independent samples, as
/// `scipy.stats.mannwhitneyu(x, y, alternative=alt)` with its defaults.
///
/// * statistic: U₁ = R₁ − n₁(n₁ + 1)/2, R₁ the rank sum of `x` in the pooled sample
///   (average ranks for ties) — whatever the alternative;
/// * p-value: exact when there are no ties and min(n₁, n₂) ≤ 8, else the normal
///   approximation with tie correction σ² = n₁n₂/12 · ((n + 1) − Σ(t³ − t)/(n(n − 1)))
///   and continuity correction ½; for the two-sided test the one-sided p-value of the
///   larger of U₁, U₂ = n₁n₂ − U₁, doubled and clipped to 1;
/// * effect size: the rank-biserial correlation r = 2U₁/(n₁n₂) − 1 ∈ [−1, 1], the
///   probability that x > y minus the probability that x < y.
///
/// Errors: an empty sample, a non-finite value, or all values of both samples equal
/// (the normal approximation is then undefined).
pub fn mann_whitney_u(x: &[f64], y: &[f64], alt: Alternative) -> Result<TestResult> {
    const TEST: &str = "Mann–Whitney U";
    check_sample(TEST, "x", x, 1)?;
    check_sample(TEST, "y", y, 1)?;
    let (n1, n2) = (x.len(), y.len());
    let pooled: Vec<f64> = x.iter().chain(y).copied().collect();
    let (ranks, groups) = average_ranks(&pooled);
    let r1: f64 = ranks[..n1].iter().sum();
    let (f1, f2) = (n1 as f64, n2 as f64);
    let u1 = r1 - f1 * (f1 + 1.0) / 2.0;
    let u2 = f1 * f2 - u1;
    let (u, factor) = match alt {
        Alternative::Greater => (u1, 1.0),
        Alternative::Less => (u2, 1.0),
        Alternative::TwoSided => (u1.max(u2), 2.0),
    };
    let ties = groups.iter().any(|&t| t > 1);
    let (p, method) = if (n1 <= 8 || n2 <= 8) && !ties {
        // Without ties U is an integer.
        (mwu_exact_sf(n1, n2, u.round() as u64), METHOD_EXACT)
    } else {
        let n = f1 + f2;
        let var = f1 * f2 / 12.0 * ((n + 1.0) - tie_term(&groups) / (n * (n - 1.0)));
        if var.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            return Err(CoreError::InvalidData(format!(
                "{TEST}: all {} values of both samples are equal; the test is undefined",
                n1 + n2
            )));
        }
        let z = (u - f1 * f2 / 2.0 - 0.5) / var.sqrt();
        (normal_sf(z), METHOD_NORMAL_TIE_CONTINUITY)
    };
    Ok(TestResult {
        test: TEST.to_string(),
        statistic: u1,
        p_value: (p * factor).clamp(0.0, 1.0),
        effect_size: 2.0 * u1 / (f1 * f2) - 1.0,
        effect_size_name: "rank-biserial r".to_string(),
        n: vec![n1, n2],
        method: method.to_string(),
        df: None,
        alternative: alt,
    })
}

/// P(U ≥ k) under the null hypothesis for samples of sizes n1, n2 without ties.
///
/// The number of arrangements with U = u is the coefficient of qᵘ of the Gaussian
/// binomial coefficient [n₁ + n₂ choose m]_q = Πᵢ₌₁..ₘ (1 − q^{l+i}) / (1 − q^i) with
/// m = min(n₁, n₂), l = max(n₁, n₂) (the generating function of partitions that fit in an
/// m × l box). Only coefficients up to ⌊ml/2⌋ are needed thanks to the symmetry
/// u ↔ ml − u; multiplying by (1 − q^s) and dividing by (1 − q^i) act on a truncated
/// polynomial exactly. The counts are exact 128-bit integers while C(n₁ + n₂, m) < 2¹²⁰,
/// and floating point beyond.
fn mwu_exact_sf(n1: usize, n2: usize, k: u64) -> f64 {
    let (m, l) = (n1.min(n2), n1.max(n2));
    let half = m * l / 2;
    let k = k as usize;
    match binomial_i128(m + l, m) {
        Some(total) if total < (1_i128 << 120) => {
            let c = q_binomial_prefix::<i128>(m, l, half, 1);
            let p = if k <= half {
                let below: i128 = c[..k].iter().sum();
                total - below
            } else {
                c[..=(m * l - k)].iter().sum()
            };
            p as f64 / total as f64
        }
        _ => {
            let c = q_binomial_prefix::<f64>(m, l, half, 1.0);
            let total = (ln_gamma((m + l + 1) as f64)
                - ln_gamma((m + 1) as f64)
                - ln_gamma((l + 1) as f64))
            .exp();
            let p = if k <= half {
                total - c[..k].iter().sum::<f64>()
            } else {
                c[..=(m * l - k)].iter().sum()
            };
            (p / total).clamp(0.0, 1.0)
        }
    }
}

/// C(n, k) in 128-bit integers, `None` on overflow.
fn binomial_i128(n: usize, k: usize) -> Option<i128> {
    let mut c: i128 = 1;
    for i in 1..=k {
        // c · (n − k + i) / i is C(n − k + i, i), an integer.
        c = c.checked_mul((n - k + i) as i128)? / i as i128;
    }
    Some(c)
}

/// The coefficients of q⁰ … q^deg of Πᵢ₌₁..ₘ (1 − q^{l+i}) / (1 − q^i).
fn q_binomial_prefix<T: Copy + Default + AddAssign + SubAssign>(
    m: usize,
    l: usize,
    deg: usize,
    one: T,
) -> Vec<T> {
    let mut c = vec![T::default(); deg + 1];
    c[0] = one;
    for i in 1..=m {
        let s = l + i;
        // × (1 − q^s), from the top so that c[k − s] is still the old coefficient.
        for k in (s..=deg).rev() {
            let v = c[k - s];
            c[k] -= v;
        }
        // ÷ (1 − q^i) = × (1 + q^i + q^{2i} + …): running sums with stride i.
        for k in i..=deg {
            let v = c[k - i];
            c[k] += v;
        }
    }
    c
}

// ---------------------------------------------------------------------------------------
// Wilcoxon signed-rank
// ---------------------------------------------------------------------------------------

/// The Wilcoxon signed-rank test of paired samples, as
/// `scipy.stats.wilcoxon(x, y, alternative=alt)` with its defaults
/// (`zero_method="wilcox"`, `correction=False`, `method="auto"`).
///
/// The differences d = x − y that are zero are dropped; the others are ranked by |d|
/// (average ranks for ties); W⁺ and W⁻ are the rank sums of the positive and the
/// negative differences.
///
/// * statistic: min(W⁺, W⁻) for the two-sided test, W⁺ for one-sided ones;
/// * p-value, with n the number of pairs *including* zero differences: n > 50 → normal
///   approximation, z = (W⁺ − n′(n′ + 1)/4) / σ, σ² = (n′(n′ + 1)(2n′ + 1) − Σ(t³ − t)/2)/24
///   with n′ the non-zero differences, no continuity correction; n ≤ 50 without ties or
///   zeros → exact distribution of W⁺; n ≤ 13 with ties or zeros → exact distribution of
///   W⁺ over all 2ⁿ sign flips of the observed ranks (what scipy's permutation test
///   enumerates); otherwise the normal approximation. Two-sided: twice the smaller
///   one-sided p-value, clipped to 1;
/// * effect size: the matched-pairs rank-biserial correlation (W⁺ − W⁻)/(W⁺ + W⁻).
///
/// Errors: mismatched lengths, an empty sample, a non-finite value, or no non-zero
/// difference at all (identical samples).
pub fn wilcoxon_signed_rank(x: &[f64], y: &[f64], alt: Alternative) -> Result<TestResult> {
    const TEST: &str = "Wilcoxon signed-rank";
    check_paired(TEST, x, y, 1)?;
    let n = x.len();
    let d: Vec<f64> = x
        .iter()
        .zip(y)
        .map(|(a, b)| a - b)
        .filter(|&v| v != 0.0)
        .collect();
    let count = d.len();
    if count == 0 {
        return Err(CoreError::InvalidData(format!(
            "{TEST}: all {n} differences x − y are zero; the test is undefined"
        )));
    }
    let abs: Vec<f64> = d.iter().map(|v| v.abs()).collect();
    let (ranks, groups) = average_ranks(&abs);
    let w_plus: f64 = d
        .iter()
        .zip(&ranks)
        .filter(|(v, _)| **v > 0.0)
        .map(|(_, r)| r)
        .sum();
    let w_minus: f64 = d
        .iter()
        .zip(&ranks)
        .filter(|(v, _)| **v < 0.0)
        .map(|(_, r)| r)
        .sum();
    let ties = groups.iter().any(|&t| t > 1);
    let zeros = n - count;

    let method = if n > 50 {
        METHOD_NORMAL_TIE
    } else if !ties && zeros == 0 {
        METHOD_EXACT
    } else if n <= 13 {
        METHOD_PERMUTATION
    } else {
        METHOD_NORMAL_TIE
    };
    let p = if method == METHOD_NORMAL_TIE {
        let c = count as f64;
        let mean = c * (c + 1.0) / 4.0;
        let sd = ((c * (c + 1.0) * (2.0 * c + 1.0) - tie_term(&groups) / 2.0) / 24.0).sqrt();
        let z = (w_plus - mean) / sd;
        match alt {
            Alternative::TwoSided => 2.0 * normal_sf(z.abs()),
            Alternative::Less => normal_cdf(z),
            Alternative::Greater => normal_sf(z),
        }
    } else {
        // Doubled ranks are integers; count the sign patterns for every doubled W⁺.
        let doubled: Vec<usize> = ranks.iter().map(|r| (2.0 * r).round() as usize).collect();
        let dist = signed_rank_counts(&doubled);
        let observed = (2.0 * w_plus).round() as usize;
        let total = (count as f64).exp2();
        let less = dist[..=observed].iter().sum::<u64>() as f64 / total;
        let greater = dist[observed..].iter().sum::<u64>() as f64 / total;
        match alt {
            Alternative::TwoSided => (2.0 * less.min(greater)).min(1.0),
            Alternative::Less => less,
            Alternative::Greater => greater,
        }
    };
    let statistic = match alt {
        Alternative::TwoSided => w_plus.min(w_minus),
        _ => w_plus,
    };
    Ok(TestResult {
        test: TEST.to_string(),
        statistic,
        p_value: p.clamp(0.0, 1.0),
        effect_size: (w_plus - w_minus) / (w_plus + w_minus),
        effect_size_name: "matched-pairs rank-biserial r".to_string(),
        n: vec![n, count],
        method: method.to_string(),
        df: None,
        alternative: alt,
    })
}

/// For each s, the number of the 2^len sign assignments whose positive elements' weights
/// sum to s (a subset-sum count). Used with len ≤ 50, so the counts fit in u64.
fn signed_rank_counts(weights: &[usize]) -> Vec<u64> {
    let max: usize = weights.iter().sum();
    let mut c = vec![0_u64; max + 1];
    c[0] = 1;
    let mut reach = 0;
    for &w in weights {
        reach += w;
        for s in (w..=reach).rev() {
            c[s] += c[s - w];
        }
    }
    c
}

// ---------------------------------------------------------------------------------------
// t-tests
// ---------------------------------------------------------------------------------------

/// Mean and sample variance (ddof = 1, two passes); the variance is exactly 0 for a
/// constant sample, whatever the rounding of its mean.
fn mean_var(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    if x.iter().all(|&v| v == x[0]) {
        return (x[0], 0.0);
    }
    let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, var)
}

/// The p-value of t with `df` degrees of freedom for an alternative.
fn t_p_value(t: f64, df: f64, alt: Alternative) -> f64 {
    match alt {
        Alternative::TwoSided => student_t_two_tail(t, df).min(1.0),
        Alternative::Less => student_t_cdf(t, df),
        Alternative::Greater => student_t_sf(t, df),
    }
}

/// Welch's unequal-variances t-test, as
/// `scipy.stats.ttest_ind(x, y, equal_var=False, alternative=alt)`.
///
/// t = (x̄ − ȳ) / √(s²ₓ/nₓ + s²ᵧ/nᵧ) with sample variances (ddof = 1);
/// Welch–Satterthwaite df = (s²ₓ/nₓ + s²ᵧ/nᵧ)² / ((s²ₓ/nₓ)²/(nₓ − 1) + (s²ᵧ/nᵧ)²/(nᵧ − 1));
/// the p-value from Student's t distribution with that (non-integer) df.
///
/// Effect size: Cohen's d with the average-variance standardiser,
/// d = (x̄ − ȳ) / √((s²ₓ + s²ᵧ)/2) (Cohen's d_av, which does not assume equal variances).
///
/// Errors: a sample with fewer than 2 values, a non-finite value, or both samples
/// constant.
pub fn welch_t_test(x: &[f64], y: &[f64], alt: Alternative) -> Result<TestResult> {
    const TEST: &str = "Welch's t-test";
    check_sample(TEST, "x", x, 2)?;
    check_sample(TEST, "y", y, 2)?;
    let (nx, ny) = (x.len() as f64, y.len() as f64);
    let (mx, vx) = mean_var(x);
    let (my, vy) = mean_var(y);
    let (ax, ay) = (vx / nx, vy / ny);
    let se2 = ax + ay;
    if se2 <= 0.0 {
        return Err(CoreError::InvalidData(format!(
            "{TEST}: both samples are constant; the t statistic is undefined"
        )));
    }
    let t = (mx - my) / se2.sqrt();
    let df = se2 * se2 / (ax * ax / (nx - 1.0) + ay * ay / (ny - 1.0));
    Ok(TestResult {
        test: TEST.to_string(),
        statistic: t,
        p_value: t_p_value(t, df, alt),
        effect_size: (mx - my) / ((vx + vy) / 2.0).sqrt(),
        effect_size_name: "Cohen's d".to_string(),
        n: vec![x.len(), y.len()],
        method: METHOD_WELCH.to_string(),
        df: Some(df),
        alternative: alt,
    })
}

/// Student's equal-variances t-test, as `scipy.stats.ttest_ind(x, y, alternative=alt)`.
///
/// t = (x̄ − ȳ) / (s_p √(1/nₓ + 1/nᵧ)), s²_p = ((nₓ − 1)s²ₓ + (nᵧ − 1)s²ᵧ)/(nₓ + nᵧ − 2),
/// df = nₓ + nᵧ − 2. Effect size: Cohen's d = (x̄ − ȳ)/s_p.
///
/// Errors: a sample with fewer than 2 values, a non-finite value, or both samples
/// constant.
pub fn student_t_test(x: &[f64], y: &[f64], alt: Alternative) -> Result<TestResult> {
    const TEST: &str = "Student's t-test";
    check_sample(TEST, "x", x, 2)?;
    check_sample(TEST, "y", y, 2)?;
    let (nx, ny) = (x.len() as f64, y.len() as f64);
    let (mx, vx) = mean_var(x);
    let (my, vy) = mean_var(y);
    let df = nx + ny - 2.0;
    let pooled = ((nx - 1.0) * vx + (ny - 1.0) * vy) / df;
    if pooled <= 0.0 {
        return Err(CoreError::InvalidData(format!(
            "{TEST}: both samples are constant; the t statistic is undefined"
        )));
    }
    let t = (mx - my) / (pooled * (1.0 / nx + 1.0 / ny)).sqrt();
    Ok(TestResult {
        test: TEST.to_string(),
        statistic: t,
        p_value: t_p_value(t, df, alt),
        effect_size: (mx - my) / pooled.sqrt(),
        effect_size_name: "Cohen's d".to_string(),
        n: vec![x.len(), y.len()],
        method: METHOD_T.to_string(),
        df: Some(df),
        alternative: alt,
    })
}

/// The paired t-test, as `scipy.stats.ttest_rel(x, y, alternative=alt)`: the one-sample
/// t-test of d = x − y, t = d̄ / (s_d/√n), df = n − 1. Effect size: Cohen's
/// d_z = d̄ / s_d (s_d with ddof = 1).
///
/// Errors: mismatched lengths, fewer than 2 pairs, a non-finite value, or all
/// differences equal (identical samples included).
pub fn paired_t_test(x: &[f64], y: &[f64], alt: Alternative) -> Result<TestResult> {
    const TEST: &str = "paired t-test";
    check_paired(TEST, x, y, 2)?;
    let d: Vec<f64> = x.iter().zip(y).map(|(a, b)| a - b).collect();
    let n = d.len() as f64;
    let (md, vd) = mean_var(&d);
    if vd <= 0.0 {
        return Err(CoreError::InvalidData(format!(
            "{TEST}: all {} differences x − y are equal ({}); the t statistic is undefined",
            d.len(),
            d[0]
        )));
    }
    let t = md / (vd / n).sqrt();
    let df = n - 1.0;
    Ok(TestResult {
        test: TEST.to_string(),
        statistic: t,
        p_value: t_p_value(t, df, alt),
        effect_size: md / vd.sqrt(),
        effect_size_name: "Cohen's d_z".to_string(),
        n: vec![d.len()],
        method: METHOD_T.to_string(),
        df: Some(df),
        alternative: alt,
    })
}

/// Both tests of a two-condition comparison (two-sided), parametric first:
/// unpaired → [Welch's t-test, Mann–Whitney U]; paired → [paired t-test, Wilcoxon
/// signed-rank]. No normality pre-test chooses between them (such pre-tests have little
/// power at user-study sample sizes); the report states both or names the one it shows.
///
/// Errors: whatever either test rejects (see each test).
pub fn compare_conditions(x: &[f64], y: &[f64], paired: bool) -> Result<Vec<TestResult>> {
    let alt = Alternative::TwoSided;
    if paired {
        Ok(vec![
            paired_t_test(x, y, alt)?,
            wilcoxon_signed_rank(x, y, alt)?,
        ])
    } else {
        Ok(vec![welch_t_test(x, y, alt)?, mann_whitney_u(x, y, alt)?])
    }
}

/// Holm's step-down adjustment of a family of p-values (Holm 1979), as
/// `statsmodels.stats.multitest.multipletests(p, method="holm")`: with the p-values in
/// ascending order p₍₁₎ ≤ … ≤ p₍ₘ₎, the adjusted p₍ᵢ₎ is max over j ≤ i of
/// min(1, (m − j + 1) p₍ⱼ₎); returned in the input's order. NaN stays NaN and does not
/// count in m.
pub fn holm_adjust(p: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..p.len()).filter(|&i| !p[i].is_nan()).collect();
    order.sort_by(|&i, &j| p[i].total_cmp(&p[j]));
    let m = order.len();
    let mut out = vec![f64::NAN; p.len()];
    let mut running = 0.0f64;
    for (k, &i) in order.iter().enumerate() {
        running = running.max(((m - k) as f64 * p[i]).min(1.0));
        out[i] = running;
    }
    out
}

// ---------------------------------------------------------------------------------------
// Descriptives
// ---------------------------------------------------------------------------------------

/// A sorted copy of a checked sample.
fn sorted(what: &str, x: &[f64]) -> Result<Vec<f64>> {
    check_sample(what, "x", x, 1)?;
    let mut s = x.to_vec();
    s.sort_by(f64::total_cmp);
    Ok(s)
}

/// The q-th percentile (0 ≤ q ≤ 100) of a sorted, non-empty slice, as `np.percentile`'s
/// default `method="linear"`: index h = (n − 1)·q/100, linear interpolation between the
/// neighbouring order statistics (numpy's rounding: a + (b − a)·g for g < ½,
/// b − (b − a)(1 − g) otherwise).
fn percentile_sorted(s: &[f64], q: f64) -> f64 {
    let h = (s.len() - 1) as f64 * (q / 100.0);
    if h >= (s.len() - 1) as f64 {
        return s[s.len() - 1];
    }
    let lo = h.floor();
    let g = h - lo;
    let (a, b) = (s[lo as usize], s[lo as usize + 1]);
    if g >= 0.5 {
        b - (b - a) * (1.0 - g)
    } else {
        a + (b - a) * g
    }
}

/// The q-th percentile (0 ≤ q ≤ 100) of a sample, as `np.percentile(x, q)` (linear
/// interpolation). Errors: an empty sample, a non-finite value, q outside [0, 100].
pub fn percentile(x: &[f64], q: f64) -> Result<f64> {
    if !(0.0..=100.0).contains(&q) {
        return Err(CoreError::InvalidParameter(format!(
            "percentile: q = {q} is outside [0, 100]"
        )));
    }
    Ok(percentile_sorted(&sorted("percentile", x)?, q))
}

/// The median, as `np.median` (the mean of the two middle values for even n).
/// Errors: an empty sample or a non-finite value.
pub fn median(x: &[f64]) -> Result<f64> {
    Ok(median_sorted(&sorted("median", x)?))
}

fn median_sorted(s: &[f64]) -> f64 {
    let n = s.len();
    if n % 2 == 1 {
        s[n / 2]
    } else {
        (s[n / 2 - 1] + s[n / 2]) / 2.0
    }
}

/// The interquartile range P75 − P25 with `np.percentile`'s linear interpolation.
/// Errors: an empty sample or a non-finite value.
pub fn iqr(x: &[f64]) -> Result<f64> {
    let s = sorted("iqr", x)?;
    Ok(percentile_sorted(&s, 75.0) - percentile_sorted(&s, 25.0))
}

/// The descriptive numbers of one sample that a study report tabulates.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Descriptives {
    /// Number of values.
    pub n: usize,
    /// Arithmetic mean.
    pub mean: f64,
    /// Sample standard deviation (ddof = 1); `None` for a single value.
    pub sd: Option<f64>,
    /// Median (`np.median`).
    pub median: f64,
    /// 25th percentile (`np.percentile`, linear).
    pub q1: f64,
    /// 75th percentile (`np.percentile`, linear).
    pub q3: f64,
    /// Interquartile range q3 − q1.
    pub iqr: f64,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
}

/// The [`Descriptives`] of a sample. Errors: an empty sample or a non-finite value.
pub fn describe(x: &[f64]) -> Result<Descriptives> {
    let s = sorted("describe", x)?;
    let (mean, var) = mean_var(x);
    let (q1, q3) = (percentile_sorted(&s, 25.0), percentile_sorted(&s, 75.0));
    Ok(Descriptives {
        n: s.len(),
        mean,
        sd: (s.len() > 1).then(|| var.sqrt()),
        median: median_sorted(&s),
        q1,
        q3,
        iqr: q3 - q1,
        min: s[0],
        max: s[s.len() - 1],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn holm_by_hand() {
        // m = 3: sorted 0.01, 0.03, 0.04 → 0.03, max(0.03, 0.06) = 0.06, max(0.06, 0.04).
        let adj = holm_adjust(&[0.04, 0.01, 0.03]);
        let want = [0.06, 0.03, 0.06];
        for (a, w) in adj.iter().zip(want) {
            assert!((a - w).abs() < 1e-15, "{adj:?}");
        }
        assert_eq!(holm_adjust(&[0.9, 0.8]), vec![1.0, 1.0]);
        let with_nan = holm_adjust(&[f64::NAN, 0.2]);
        assert!(with_nan[0].is_nan() && with_nan[1] == 0.2);
        assert!(holm_adjust(&[]).is_empty());
    }

    #[test]
    fn ranks_average_ties() {
        let (r, g) = average_ranks(&[3.0, 1.0, 2.0, 2.0, 5.0]);
        assert_eq!(r, vec![4.0, 1.0, 2.5, 2.5, 5.0]);
        assert_eq!(g, vec![1, 2, 1, 1]);
    }

    #[test]
    fn q_binomial_counts_sum_to_binomial() {
        // [5 choose 2]_q = 1 + q + 2q² + 2q³ + 2q⁴ + q⁵ + q⁶
        let c = q_binomial_prefix::<i128>(2, 3, 6, 1);
        assert_eq!(c, vec![1, 1, 2, 2, 2, 1, 1]);
        let f = q_binomial_prefix::<f64>(2, 3, 6, 1.0);
        assert_eq!(f, vec![1.0, 1.0, 2.0, 2.0, 2.0, 1.0, 1.0]);
    }

    #[test]
    fn exact_mwu_sf_is_symmetric_and_bounded() {
        for (n1, n2) in [(1, 1), (3, 5), (8, 8), (2, 30)] {
            let mn = (n1 * n2) as u64;
            assert_eq!(mwu_exact_sf(n1, n2, 0), 1.0);
            for k in 0..=mn {
                let p = mwu_exact_sf(n1, n2, k);
                let q = if k == 0 {
                    0.0
                } else {
                    1.0 - mwu_exact_sf(n1, n2, k)
                };
                // P(U ≥ k) = P(U ≤ mn − k) = 1 − P(U ≥ mn − k + 1)
                let sym = 1.0
                    - if k == 0 {
                        0.0
                    } else {
                        mwu_exact_sf(n1, n2, mn - k + 1)
                    };
                assert!((p - sym).abs() < 1e-14, "{n1} {n2} {k}: {p} vs {sym}");
                assert!((0.0..=1.0).contains(&p) && (0.0..=1.0).contains(&q));
            }
        }
    }

    #[test]
    fn float_counts_agree_with_integer_counts() {
        // The f64 fallback of `mwu_exact_sf` (for huge samples) against exact integers.
        let (m, l) = (8, 3000);
        let half = m * l / 2;
        let exact = q_binomial_prefix::<i128>(m, l, half, 1);
        let float = q_binomial_prefix::<f64>(m, l, half, 1.0);
        let total = binomial_i128(m + l, m).unwrap() as f64;
        let (mut ce, mut cf) = (0_i128, 0.0);
        for (e, f) in exact.iter().zip(&float) {
            ce += e;
            cf += f;
            let pe = ce as f64 / total;
            assert!(
                (cf / total - pe).abs() <= 1e-12 * pe + 1e-300,
                "{pe} vs {}",
                cf / total
            );
        }
    }

    #[test]
    fn large_samples_are_fast_and_finite() {
        let x: Vec<f64> = (0..8).map(|i| i as f64 * 7.3 + 0.1).collect();
        let y: Vec<f64> = (0..200_000)
            .map(|i| (i as f64 * 0.618_034).fract() * 60.0)
            .collect();
        let r = mann_whitney_u(&x, &y, Alternative::TwoSided).unwrap();
        assert_eq!(r.method, METHOD_EXACT);
        assert!(r.p_value > 0.0 && r.p_value <= 1.0);
        let z: Vec<f64> = y.iter().map(|v| v + 0.01).collect();
        let w = wilcoxon_signed_rank(&y, &z, Alternative::Less).unwrap();
        assert_eq!(w.method, METHOD_NORMAL_TIE);
        assert!(w.p_value < 1e-10, "{}", w.p_value);
    }

    #[test]
    fn signed_rank_counts_total() {
        let c = signed_rank_counts(&[1, 2, 3]);
        assert_eq!(c, vec![1, 1, 1, 2, 1, 1, 1]);
        assert_eq!(c.iter().sum::<u64>(), 8);
    }

    #[test]
    fn erfc_branches_meet() {
        let below = 1.0 - erf_series(2.0 - 1e-12);
        let above = erfc(2.0);
        assert!((below - above).abs() / above < 1e-11);
    }
}
