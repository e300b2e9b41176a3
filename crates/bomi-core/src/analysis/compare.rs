//! Two groups of per-participant values compared with the test their design calls for,
//! and the reason stated — what a study report writes under each figure.
//!
//! * **paired** — the same participants in both groups (a within-subject design: every
//!   participant tried both conditions): Wilcoxon signed-rank as the primary test (no
//!   normality assumption, robust at user-study sizes), with the paired t-test as the
//!   parametric check;
//! * **independent** — different participants (a between-subject design): Mann–Whitney U
//!   as the primary test, with Welch's t-test (no equal-variance assumption) as the
//!   parametric check.
//!
//! The design is read from the participant ids: when at least two participants are in
//! both groups and they make up at least half of the smaller group, the comparison is
//! paired over them; otherwise independent. A participant with several values in a group
//! (training runs, sessions) enters with their mean.

use serde::{Deserialize, Serialize};

use crate::stats::{compare_conditions, holm_adjust, TestResult};
use crate::Result;

/// Whether a comparison pairs its values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Design {
    /// The same participants in both groups.
    Paired,
    /// Different participants.
    Independent,
}

/// One comparison of two groups.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GroupComparison {
    /// The first group's name (the reference).
    pub a: String,
    /// The second group's name.
    pub b: String,
    /// The design used.
    pub design: Design,
    /// Why this design (and so these tests) was chosen, in one sentence.
    pub why: String,
    /// The primary (rank) test, then the parametric check; two-sided.
    pub tests: Vec<TestResult>,
    /// The primary test's p-value adjusted by Holm's method over the comparisons of its
    /// family (see [`holm_family`]); equal to the raw p-value until then.
    pub p_holm: f64,
}

impl GroupComparison {
    /// The primary test (the rank test).
    pub fn primary(&self) -> &TestResult {
        &self.tests[0]
    }
}

/// Each participant once, with the mean of their values, in order of first appearance.
fn per_participant(values: &[(String, f64)]) -> Vec<(String, f64)> {
    let mut acc: Vec<(String, f64, usize)> = Vec::new();
    for (p, v) in values {
        match acc.iter_mut().find(|(x, _, _)| x == p) {
            Some(e) => {
                e.1 += v;
                e.2 += 1;
            }
            None => acc.push((p.clone(), *v, 1)),
        }
    }
    acc.into_iter().map(|(p, s, n)| (p, s / n as f64)).collect()
}

/// Compares group `a` (the reference) with group `b`, given as `(participant, value)`
/// pairs; see the module docs for the design and tests. Errors: what the tests reject
/// (an empty group, non-finite values, no difference at all).
pub fn compare_groups(
    a_name: &str,
    a: &[(String, f64)],
    b_name: &str,
    b: &[(String, f64)],
) -> Result<GroupComparison> {
    let (a, b) = (per_participant(a), per_participant(b));
    let common: Vec<(f64, f64)> = a
        .iter()
        .filter_map(|(p, x)| b.iter().find(|(q, _)| q == p).map(|(_, y)| (*x, *y)))
        .collect();
    let smaller = a.len().min(b.len());
    let (design, why, tests) = if common.len() >= 2 && 2 * common.len() >= smaller {
        let (x, y): (Vec<f64>, Vec<f64>) = common.iter().copied().unzip();
        let left_out = a.len() + b.len() - 2 * common.len();
        let why = format!(
            "paired: the same {} participants in both groups{} → Wilcoxon signed-rank, \
             paired t-test as the parametric check",
            common.len(),
            if left_out > 0 {
                format!(" ({left_out} value(s) without a partner left out)")
            } else {
                String::new()
            }
        );
        let mut t = compare_conditions(&x, &y, true)?;
        t.reverse();
        (Design::Paired, why, t)
    } else {
        let x: Vec<f64> = a.iter().map(|v| v.1).collect();
        let y: Vec<f64> = b.iter().map(|v| v.1).collect();
        let why = format!(
            "independent: {} and {} different participants{} → Mann–Whitney U, Welch's \
             t-test as the parametric check",
            x.len(),
            y.len(),
            if common.is_empty() {
                String::new()
            } else {
                format!(" (only {} in both groups, too few to pair)", common.len())
            }
        );
        let mut t = compare_conditions(&x, &y, false)?;
        t.reverse();
        (Design::Independent, why, t)
    };
    let p_holm = tests[0].p_value;
    Ok(GroupComparison {
        a: a_name.to_string(),
        b: b_name.to_string(),
        design,
        why,
        tests,
        p_holm,
    })
}

/// Sets [`GroupComparison::p_holm`] of each comparison of one family (the comparisons of
/// one table) by Holm's step-down method over their primary p-values.
pub fn holm_family(comparisons: &mut [GroupComparison]) {
    let p: Vec<f64> = comparisons.iter().map(|c| c.primary().p_value).collect();
    for (c, adj) in comparisons.iter_mut().zip(holm_adjust(&p)) {
        c.p_holm = adj;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn g(ids: &[&str], v: &[f64]) -> Vec<(String, f64)> {
        ids.iter()
            .map(|s| s.to_string())
            .zip(v.iter().copied())
            .collect()
    }

    #[test]
    fn design_from_participants() {
        let ids = ["a", "b", "c", "d", "e", "f"];
        let x = g(&ids, &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        let y = g(&ids, &[1.5, 2.9, 3.2, 4.8, 5.1, 6.7]);
        let c = compare_groups("x", &x, "y", &y).unwrap();
        assert_eq!(c.design, Design::Paired);
        assert_eq!(c.primary().test, "Wilcoxon signed-rank");
        assert_eq!(c.tests[1].test, "paired t-test");
        assert!(c.why.contains("same 6 participants"));
        let z = g(&["g", "h", "i", "j"], &[9.0, 8.0, 7.5, 10.0]);
        let c = compare_groups("x", &x, "z", &z).unwrap();
        assert_eq!(c.design, Design::Independent);
        assert_eq!(c.primary().test, "Mann–Whitney U");
        assert_eq!(c.tests[1].test, "Welch's t-test");
        assert_eq!(c.primary().n, vec![6, 4]);
        // Repeated values of a participant enter as their mean: a = 1 and 3 → 2.
        let r = per_participant(&g(&["a", "b", "a"], &[1.0, 5.0, 3.0]));
        assert_eq!(r, g(&["a", "b"], &[2.0, 5.0]));
    }

    #[test]
    fn holm_over_a_family() {
        let ids = ["a", "b", "c", "d", "e", "f", "g", "h"];
        let base = g(&ids, &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0]);
        let far = g(&ids, &[3.0, 4.5, 5.2, 6.1, 7.9, 8.3, 9.4, 10.2]);
        let near = g(&ids, &[1.2, 1.9, 3.3, 3.8, 5.4, 5.7, 7.1, 8.2]);
        let mut fam = vec![
            compare_groups("base", &base, "far", &far).unwrap(),
            compare_groups("base", &base, "near", &near).unwrap(),
        ];
        holm_family(&mut fam);
        let (p0, p1) = (fam[0].primary().p_value, fam[1].primary().p_value);
        assert!(p0 < p1);
        assert!((fam[0].p_holm - (2.0 * p0).min(1.0)).abs() < 1e-15);
        assert!((fam[1].p_holm - p1.max(2.0 * p0).min(1.0)).abs() < 1e-15);
    }
}
