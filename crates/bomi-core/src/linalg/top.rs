//! The leading eigenpair of a symmetric positive semi-definite matrix, which is all that a
//! first principal component needs: power iterations whose result is accepted only once
//! its residual certifies it, else the full decomposition.
//!
//! For a unit vector v with Rayleigh quotient ρ = vᵀAv and residual r = ‖Av − ρv‖, some
//! eigenvalue lies within r of ρ. Since Σ λᵢ² = ‖A‖²_F, every other eigenvalue is at
//! most √(‖A‖²_F − (ρ − r)²) in magnitude; when that is below ρ − r, the eigenvalue near
//! ρ is the largest, and by the Davis–Kahan sin θ theorem v is within r / gap of its
//! eigenvector, gap ≥ ρ − √(‖A‖²_F − (ρ − r)²). A matrix whose leading eigenvalues are
//! too close for that (where the first component is ill-defined anyway) goes to
//! [`sym_eigen`].

use super::{dot, sym_eigen, Mat};

/// The certified angle (radians) between the returned vector and the leading eigenvector.
const ANGLE_TOL: f64 = 1e-12;

/// Power iterations before giving up on a slow convergence (leading eigenvalues close).
const MAX_ITERATIONS: usize = 200;

/// The leading eigenpair of a symmetric matrix.
#[derive(Debug, Clone, PartialEq)]
pub struct TopEigen {
    /// The largest eigenvalue.
    pub value: f64,
    /// Its unit eigenvector, signed so that its largest-magnitude entry is positive.
    pub vector: Vec<f64>,
}

/// The largest eigenvalue of a symmetric positive semi-definite `a` and its unit
/// eigenvector, to an angle of 1e-12 (only the upper triangle of `a` is read). Power
/// iterations when the residual certifies them, the full decomposition otherwise.
pub fn top_eigen(a: &Mat) -> TopEigen {
    assert_eq!(a.rows, a.cols, "top_eigen needs a square matrix");
    let n = a.rows;
    let mut full = vec![0.0; n * n];
    for (i, row) in full.chunks_exact_mut(n).enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = a[(i.min(j), i.max(j))];
        }
    }
    let found = power_iterations(&full, n).unwrap_or_else(|| {
        let e = sym_eigen(a);
        let vector = (0..n).map(|r| e.vectors[(r, 0)]).collect();
        (e.values.first().copied().unwrap_or(0.0), vector)
    });
    let (value, mut vector) = found;
    let lead = vector
        .iter()
        .fold(0.0f64, |m, &v| if v.abs() > m.abs() { v } else { m });
    if lead < 0.0 {
        vector.iter_mut().for_each(|v| *v = -*v);
    }
    TopEigen { value, vector }
}

/// Power iterations on the full symmetric `a` (n × n, row-major) from its column of
/// largest norm, until the residual certifies the leading eigenpair (see the module
/// documentation); `None` if it never does.
fn power_iterations(a: &[f64], n: usize) -> Option<(f64, Vec<f64>)> {
    let frobenius2: f64 = a.iter().map(|v| v * v).sum();
    if n == 0 || !(frobenius2 > 0.0 && frobenius2.is_finite()) {
        return None;
    }
    let norms2: Vec<f64> = (0..n)
        .map(|j| (0..n).map(|i| a[i * n + j] * a[i * n + j]).sum())
        .collect();
    let start = (0..n).fold(0, |b, j| if norms2[j] > norms2[b] { j } else { b });
    let norm = norms2[start].sqrt();
    let mut v: Vec<f64> = (0..n).map(|i| a[i * n + start] / norm).collect();
    let mut av = vec![0.0; n];
    for _ in 0..MAX_ITERATIONS {
        for (out, row) in av.iter_mut().zip(a.chunks_exact(n)) {
            *out = dot(row, &v);
        }
        let rho = dot(&v, &av);
        let residual = av
            .iter()
            .zip(&v)
            .map(|(&x, &y)| (x - rho * y).powi(2))
            .sum::<f64>()
            .sqrt();
        let low = rho - residual;
        if low > 0.0 {
            let others = (frobenius2 - low * low).max(0.0).sqrt();
            if low > others && residual <= ANGLE_TOL * (rho - others) {
                return Some((rho, v));
            }
        }
        let norm = dot(&av, &av).sqrt();
        if !(norm > 0.0 && norm.is_finite()) {
            return None;
        }
        v.iter_mut().zip(&av).for_each(|(x, &y)| *x = y / norm);
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    /// Q diag(values) Qᵀ for a random orthogonal Q (Gram–Schmidt of normal draws).
    fn with_spectrum(values: &[f64], seed: u64) -> (Mat, Mat) {
        let n = values.len();
        let mut rng = Rng::new(seed);
        let mut q = Mat::zeros(n, n);
        for k in 0..n {
            let mut col: Vec<f64> = (0..n).map(|_| rng.normal()).collect();
            for j in 0..k {
                let prev: Vec<f64> = (0..n).map(|i| q[(i, j)]).collect();
                let c = dot(&col, &prev);
                col.iter_mut().zip(&prev).for_each(|(x, p)| *x -= c * p);
            }
            let norm = dot(&col, &col).sqrt();
            for i in 0..n {
                q[(i, k)] = col[i] / norm;
            }
        }
        let mut a = Mat::zeros(n, n);
        for i in 0..n {
            for j in 0..n {
                a[(i, j)] = (0..n).map(|k| q[(i, k)] * values[k] * q[(j, k)]).sum();
            }
        }
        (a, q)
    }

    /// The distance from unit `v` to ±(column k of q), about the angle between them (and,
    /// unlike √(1 − cos²), accurate when small).
    fn angle_to(v: &[f64], q: &Mat, k: usize) -> f64 {
        let dist = |sign: f64| {
            (0..v.len())
                .map(|i| (v[i] - sign * q[(i, k)]).powi(2))
                .sum::<f64>()
                .sqrt()
        };
        dist(1.0).min(dist(-1.0))
    }

    /// Against a matrix built from a known spectrum, for gaps from wide to narrow: the
    /// eigenvalue to rounding, the vector to the certified angle, and unit norm.
    #[test]
    fn leading_pair_of_a_known_spectrum() {
        for (seed, second) in [(1, 0.1), (2, 0.5), (3, 0.9), (4, 0.97)] {
            let mut values = vec![1.0, second];
            values.extend((0..25).map(|k| 0.05 * (k as f64 + 1.0) / 25.0 * second));
            let (a, q) = with_spectrum(&values, seed);
            let top = top_eigen(&a);
            assert!((top.value - 1.0).abs() < 1e-12, "{second}: {}", top.value);
            let angle = angle_to(&top.vector, &q, 0);
            assert!(angle < 1e-11, "{second}: {angle}");
            assert!((dot(&top.vector, &top.vector) - 1.0).abs() < 1e-14);
            assert!(top.vector.iter().any(|&v| v > 0.0));
        }
    }

    /// Power iterations certify themselves on a clear gap and defer when the leading
    /// eigenvalues are equal, where the full decomposition answers.
    #[test]
    fn close_leading_eigenvalues_fall_back_to_the_full_decomposition() {
        let n = 6;
        let full = |a: &Mat| -> Vec<f64> { (0..n * n).map(|k| a[(k / n, k % n)]).collect() };
        let (clear, _) = with_spectrum(&[4.0, 1.0, 0.5, 0.2, 0.1, 0.0], 5);
        assert!(power_iterations(&full(&clear), n).is_some());
        let (tied, _) = with_spectrum(&[2.0, 2.0, 0.5, 0.2, 0.1, 0.0], 6);
        assert!(power_iterations(&full(&tied), n).is_none());
        let top = top_eigen(&tied);
        assert!((top.value - 2.0).abs() < 1e-12);
        // Some unit vector of the tied eigenspace: A v = 2 v.
        let av: Vec<f64> = (0..n).map(|i| dot(tied.row(i), &top.vector)).collect();
        assert!(av
            .iter()
            .zip(&top.vector)
            .all(|(x, v)| (x - 2.0 * v).abs() < 1e-10));
    }

    /// Agrees with the full decomposition's leading pair, up to sign.
    #[test]
    fn agrees_with_sym_eigen() {
        let (a, _) = with_spectrum(&[3.0, 1.2, 0.7, 0.3, 0.3, 0.01, 0.0], 7);
        let top = top_eigen(&a);
        let e = sym_eigen(&a);
        assert!((top.value - e.values[0]).abs() < 1e-13);
        let c: f64 = (0..7).map(|i| top.vector[i] * e.vectors[(i, 0)]).sum();
        assert!((c.abs() - 1.0).abs() < 1e-13);
    }

    /// The zero matrix has no certified pair; the full decomposition gives eigenvalue 0.
    #[test]
    fn zero_matrix() {
        let top = top_eigen(&Mat::zeros(3, 3));
        assert_eq!(top.value, 0.0);
        assert!((dot(&top.vector, &top.vector) - 1.0).abs() < 1e-14);
    }
}
