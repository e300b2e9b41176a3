//! The small dense linear algebra the methods need, owned so that results are exact and
//! reproducible: row-major matrices, symmetric eigendecomposition, minimum-norm and
//! regularised solves of normal equations, and one-pass second-moment accumulation.
//!
//! The methods work on second moments: one pass over the samples accumulates, per group
//! of samples, the sum and the scatter of `z = [x, u]` around a shared shift (the first
//! sample), which keeps the subtraction of the mean accurate. Everything else — scaler,
//! per-interval PCA, regressions, cross-validation folds — is then O(p²) to O(p³).

mod top;

pub use top::{top_eigen, TopEigen};

/// A dense row-major matrix of `f64`.
#[derive(Debug, Clone, PartialEq)]
pub struct Mat {
    rows: usize,
    cols: usize,
    data: Vec<f64>,
}

impl Mat {
    /// A rows × cols matrix of zeros.
    pub fn zeros(rows: usize, cols: usize) -> Mat {
        Mat {
            rows,
            cols,
            data: vec![0.0; rows * cols],
        }
    }

    /// The n × n identity.
    pub fn identity(n: usize) -> Mat {
        let mut m = Mat::zeros(n, n);
        for i in 0..n {
            m[(i, i)] = 1.0;
        }
        m
    }

    /// A matrix over row-major `data`; panics if the length is not rows × cols (a
    /// programming error, never a data error).
    pub fn from_vec(rows: usize, cols: usize, data: Vec<f64>) -> Mat {
        assert_eq!(data.len(), rows * cols, "Mat::from_vec: wrong length");
        Mat { rows, cols, data }
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Number of columns.
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// The row-major storage.
    pub fn as_slice(&self) -> &[f64] {
        &self.data
    }

    /// The row-major storage, mutably.
    pub fn as_mut_slice(&mut self) -> &mut [f64] {
        &mut self.data
    }

    /// Row `i`.
    pub fn row(&self, i: usize) -> &[f64] {
        &self.data[i * self.cols..(i + 1) * self.cols]
    }

    /// Row `i`, mutably.
    pub fn row_mut(&mut self, i: usize) -> &mut [f64] {
        &mut self.data[i * self.cols..(i + 1) * self.cols]
    }

    /// The rows as vectors (for serialisation).
    pub fn to_rows(&self) -> Vec<Vec<f64>> {
        (0..self.rows).map(|i| self.row(i).to_vec()).collect()
    }

    /// The transpose.
    pub fn transpose(&self) -> Mat {
        let mut t = Mat::zeros(self.cols, self.rows);
        for i in 0..self.rows {
            for j in 0..self.cols {
                t[(j, i)] = self[(i, j)];
            }
        }
        t
    }

    /// The product self · other.
    pub fn matmul(&self, other: &Mat) -> Mat {
        assert_eq!(
            self.cols, other.rows,
            "Mat::matmul: inner dimensions differ"
        );
        let mut out = Mat::zeros(self.rows, other.cols);
        for i in 0..self.rows {
            for k in 0..self.cols {
                let a = self[(i, k)];
                if a == 0.0 {
                    continue;
                }
                let orow = other.row(k);
                for (o, &b) in out.row_mut(i).iter_mut().zip(orow) {
                    *o += a * b;
                }
            }
        }
        out
    }

    /// The sub-matrix of the given rows and columns.
    pub fn select(&self, rows: &[usize], cols: &[usize]) -> Mat {
        let mut m = Mat::zeros(rows.len(), cols.len());
        for (a, &i) in rows.iter().enumerate() {
            for (b, &j) in cols.iter().enumerate() {
                m[(a, b)] = self[(i, j)];
            }
        }
        m
    }
}

impl std::ops::Index<(usize, usize)> for Mat {
    type Output = f64;
    fn index(&self, (i, j): (usize, usize)) -> &f64 {
        &self.data[i * self.cols + j]
    }
}

impl std::ops::IndexMut<(usize, usize)> for Mat {
    fn index_mut(&mut self, (i, j): (usize, usize)) -> &mut f64 {
        &mut self.data[i * self.cols + j]
    }
}

/// Eigendecomposition of a symmetric matrix: eigenvalues in descending order and the
/// matching unit eigenvectors as the columns of `vectors`.
#[derive(Debug, Clone)]
pub struct SymEigen {
    /// Eigenvalues, largest first.
    pub values: Vec<f64>,
    /// Eigenvectors, column k for `values[k]`.
    pub vectors: Mat,
}

/// Symmetric eigendecomposition (Householder tridiagonalisation and implicit QR, by
/// nalgebra). Only the upper triangle of `a` is trusted; the input must be square.
pub fn sym_eigen(a: &Mat) -> SymEigen {
    assert_eq!(a.rows, a.cols, "sym_eigen needs a square matrix");
    let n = a.rows;
    let m = nalgebra::DMatrix::from_fn(n, n, |i, j| a[(i.min(j), i.max(j))]);
    let eig = nalgebra::SymmetricEigen::new(m);
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&i, &j| eig.eigenvalues[j].total_cmp(&eig.eigenvalues[i]));
    let values = order.iter().map(|&i| eig.eigenvalues[i]).collect();
    let mut vectors = Mat::zeros(n, n);
    for (k, &i) in order.iter().enumerate() {
        for r in 0..n {
            vectors[(r, k)] = eig.eigenvectors[(r, i)];
        }
    }
    SymEigen { values, vectors }
}

/// Relative eigenvalue cutoff below which a direction of a Gram matrix counts as null.
/// Gram matrices square the condition number, so this is √ε-ish of the data's own
/// `rcond`: directions this weak carry no information at double precision.
pub const GRAM_RCOND: f64 = 1e-12;

/// Solves `g w = rhs` for a symmetric positive semi-definite `g` (p × p) and `rhs`
/// (p × d) in the minimum-norm least-squares sense, through the pseudo-inverse of `g`
/// (eigenvalues below `GRAM_RCOND · λ_max` are treated as zero). For normal equations
/// `g = XᵀX`, `rhs = XᵀY` this is the minimum-norm least-squares solution, as
/// `numpy.linalg.lstsq` gives.
///
/// Where a Cholesky factorisation proves `g` well conditioned (see
/// [`WELL_CONDITIONED_MARGIN`]), no eigenvalue is near the cutoff, so the pseudo-inverse
/// is the inverse and the factorisation solves the system without the eigendecomposition.
pub fn solve_psd_min_norm(g: &Mat, rhs: &Mat) -> Mat {
    match cholesky(g, 0.0, positive_root) {
        Some(l) if certified_well_conditioned(g, &l) => cholesky_solve(&l, rhs),
        _ => pseudo_inverse_solve(g, rhs),
    }
}

/// `g⁺ rhs` through the eigendecomposition of `g`, eigenvalues below
/// `GRAM_RCOND · λ_max` treated as zero.
fn pseudo_inverse_solve(g: &Mat, rhs: &Mat) -> Mat {
    let eig = sym_eigen(g);
    let p = g.rows;
    let d = rhs.cols;
    let lmax = eig.values.first().copied().unwrap_or(0.0).max(0.0);
    let cutoff = GRAM_RCOND * lmax;
    let mut out = Mat::zeros(p, d);
    for k in 0..p {
        let lam = eig.values[k];
        if lam <= cutoff || lam <= 0.0 {
            continue;
        }
        for c in 0..d {
            let proj: f64 = (0..p).map(|r| eig.vectors[(r, k)] * rhs[(r, c)]).sum();
            let coef = proj / lam;
            for r in 0..p {
                out[(r, c)] += coef * eig.vectors[(r, k)];
            }
        }
    }
    out
}

/// How far inside the cutoff [`solve_psd_min_norm`] wants a matrix before it skips the
/// eigendecomposition: the smallest eigenvalue must be proven above
/// `WELL_CONDITIONED_MARGIN · GRAM_RCOND · λ_max`, i.e. the condition number below 10⁹.
/// The margin keeps the factorisation's own rounding (relative ~p·ε of λ_max) far from
/// deciding which path is taken.
pub const WELL_CONDITIONED_MARGIN: f64 = 1e3;

/// Whether the Cholesky factor `l` of `g` proves every eigenvalue of `g` above the
/// margin: λ_max ≤ trace(g) and λ_min ≥ 1 / trace(g⁻¹) = 1 / ‖L⁻¹‖²_F, so
/// `trace(g) · ‖L⁻¹‖²_F` bounds the condition number from above.
fn certified_well_conditioned(g: &Mat, l: &Mat) -> bool {
    let p = g.rows;
    let trace: f64 = (0..p).map(|i| g[(i, i)]).sum();
    // ‖L⁻¹‖²_F column by column: solve L y = e_j by forward substitution.
    let mut inverse_norm2 = 0.0;
    let mut y = vec![0.0; p];
    for j in 0..p {
        y.fill(0.0);
        for i in j..p {
            let s = if i == j { 1.0 } else { 0.0 } - dot(&l.row(i)[j..i], &y[j..i]);
            y[i] = s / l[(i, i)];
            inverse_norm2 += y[i] * y[i];
        }
    }
    let bound = trace * inverse_norm2;
    bound.is_finite() && bound * WELL_CONDITIONED_MARGIN * GRAM_RCOND < 1.0
}

/// Solves `(g + alpha I) w = rhs` for a symmetric positive semi-definite `g` and
/// `alpha > 0` by Cholesky factorisation (each pivot clamped to the smallest positive
/// number, so that a numerically singular `g + alpha I` still factors).
pub fn solve_ridge(g: &Mat, alpha: f64, rhs: &Mat) -> Mat {
    let l = cholesky(g, alpha, |s| Some(s.max(f64::MIN_POSITIVE).sqrt()));
    cholesky_solve(&l.expect("clamped pivots are positive"), rhs)
}

/// The square root of a positive pivot; `None` for any other.
fn positive_root(s: f64) -> Option<f64> {
    (s > 0.0).then(|| s.sqrt())
}

/// The lower Cholesky factor of `g + alpha I` (only g's upper triangle is read), each of
/// its diagonal entries made from the pivot by `root`; `None` where `root` refuses one.
fn cholesky(g: &Mat, alpha: f64, root: impl Fn(f64) -> Option<f64>) -> Option<Mat> {
    let p = g.rows;
    let mut l = Mat::zeros(p, p);
    for i in 0..p {
        for j in 0..=i {
            let mut s = g[(i.min(j), i.max(j))] + if i == j { alpha } else { 0.0 };
            for k in 0..j {
                s -= l[(i, k)] * l[(j, k)];
            }
            if i == j {
                l[(i, i)] = root(s)?;
            } else {
                l[(i, j)] = s / l[(j, j)];
            }
        }
    }
    Some(l)
}

/// Solves `L Lᵀ w = rhs` for a lower-triangular `l` (p × p) and `rhs` (p × d).
fn cholesky_solve(l: &Mat, rhs: &Mat) -> Mat {
    let p = l.rows;
    let mut out = rhs.clone();
    for c in 0..rhs.cols {
        for i in 0..p {
            let mut s = out[(i, c)];
            for k in 0..i {
                s -= l[(i, k)] * out[(k, c)];
            }
            out[(i, c)] = s / l[(i, i)];
        }
        for i in (0..p).rev() {
            let mut s = out[(i, c)];
            for k in i + 1..p {
                s -= l[(k, i)] * out[(k, c)];
            }
            out[(i, c)] = s / l[(i, i)];
        }
    }
    out
}

/// Count, sum and scatter of the vectors `z` of a group of samples, all taken around a
/// shared `shift`, so that groups add and subtract exactly (up to rounding) and the mean
/// is removed without catastrophic cancellation.
#[derive(Debug, Clone, PartialEq)]
pub struct Moments {
    /// Number of samples.
    pub n: usize,
    /// Σ (z − shift).
    pub sum: Vec<f64>,
    /// Σ (z − shift)(z − shift)ᵀ, upper triangle only (row-major q × q).
    pub scatter: Mat,
}

impl Moments {
    /// Empty moments of q-vectors.
    pub fn new(q: usize) -> Moments {
        Moments {
            n: 0,
            sum: vec![0.0; q],
            scatter: Mat::zeros(q, q),
        }
    }

    /// The dimension q.
    pub fn dim(&self) -> usize {
        self.sum.len()
    }

    /// Adds one already-shifted vector `dz = z − shift`.
    #[inline]
    pub fn add_shifted(&mut self, dz: &[f64]) {
        let q = self.sum.len();
        self.n += 1;
        for i in 0..q {
            let zi = dz[i];
            self.sum[i] += zi;
            let row = &mut self.scatter.data[i * q + i..(i + 1) * q];
            for (s, &zj) in row.iter_mut().zip(&dz[i..]) {
                *s += zi * zj;
            }
        }
    }

    /// Row i of the scatter from the diagonal on (the stored upper triangle), mutably.
    #[inline]
    pub fn scatter_row_tail(&mut self, i: usize) -> &mut [f64] {
        let q = self.sum.len();
        &mut self.scatter.data[i * q + i..(i + 1) * q]
    }

    /// Adds the moments of another group (same shift).
    pub fn merge(&mut self, other: &Moments) {
        self.n += other.n;
        self.sum
            .iter_mut()
            .zip(&other.sum)
            .for_each(|(a, b)| *a += b);
        self.scatter
            .data
            .iter_mut()
            .zip(&other.scatter.data)
            .for_each(|(a, b)| *a += b);
    }

    /// Removes the moments of a subgroup (same shift).
    pub fn remove(&mut self, other: &Moments) {
        self.n -= other.n;
        self.sum
            .iter_mut()
            .zip(&other.sum)
            .for_each(|(a, b)| *a -= b);
        self.scatter
            .data
            .iter_mut()
            .zip(&other.scatter.data)
            .for_each(|(a, b)| *a -= b);
    }

    /// The mean of z, given the shift the moments were taken around.
    pub fn mean(&self, shift: &[f64]) -> Vec<f64> {
        let n = self.n.max(1) as f64;
        self.sum.iter().zip(shift).map(|(s, c)| c + s / n).collect()
    }

    /// The centred scatter Σ (z − z̄)(z − z̄)ᵀ as a full symmetric matrix.
    pub fn centered_scatter(&self) -> Mat {
        let q = self.dim();
        let n = self.n.max(1) as f64;
        let mut c = Mat::zeros(q, q);
        for i in 0..q {
            for j in i..q {
                let v = self.scatter[(i, j)] - self.sum[i] * self.sum[j] / n;
                c[(i, j)] = v;
                c[(j, i)] = v;
            }
        }
        c
    }
}

/// The dot product of two equal-length slices.
#[inline]
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol * (1.0 + a.abs().max(b.abs()))
    }

    #[test]
    fn eigen_of_known_matrix() {
        // [[2,1],[1,2]] has eigenvalues 3 and 1 with vectors (1,1)/√2 and (1,-1)/√2.
        let a = Mat::from_vec(2, 2, vec![2.0, 1.0, 1.0, 2.0]);
        let e = sym_eigen(&a);
        assert!(close(e.values[0], 3.0, 1e-14) && close(e.values[1], 1.0, 1e-14));
        let v0 = (e.vectors[(0, 0)], e.vectors[(1, 0)]);
        assert!(close(v0.0.abs(), 0.5f64.sqrt(), 1e-14) && close(v0.0, v0.1, 1e-14));
    }

    #[test]
    fn eigen_reconstructs() {
        let n = 7;
        let mut a = Mat::zeros(n, n);
        for i in 0..n {
            for j in 0..n {
                a[(i, j)] = ((i * 7 + j * 3) % 11) as f64 + if i == j { 5.0 } else { 0.0 };
            }
        }
        let a = {
            let t = a.transpose();
            let mut s = a.clone();
            for i in 0..n {
                for j in 0..n {
                    s[(i, j)] = a[(i, j)] + t[(i, j)];
                }
            }
            s
        };
        let e = sym_eigen(&a);
        for i in 0..n {
            for j in 0..n {
                let r: f64 = (0..n)
                    .map(|k| e.vectors[(i, k)] * e.values[k] * e.vectors[(j, k)])
                    .sum();
                assert!(close(r, a[(i, j)], 1e-12), "{i},{j}: {r} vs {}", a[(i, j)]);
            }
        }
        assert!(e.values.windows(2).all(|w| w[0] >= w[1]));
    }

    #[test]
    fn min_norm_splits_duplicated_column() {
        // x2 = x1: the minimum-norm solution of y = 2 x1 gives 1 to each.
        let x = [1.0, -2.0, 0.5, 3.0];
        let mut g = Mat::zeros(2, 2);
        let mut r = Mat::zeros(2, 1);
        for &v in &x {
            for i in 0..2 {
                r[(i, 0)] += v * 2.0 * v;
                for j in 0..2 {
                    g[(i, j)] += v * v;
                }
            }
        }
        let w = solve_psd_min_norm(&g, &r);
        assert!(close(w[(0, 0)], 1.0, 1e-12) && close(w[(1, 0)], 1.0, 1e-12));
    }

    /// A Gram matrix with eigenvalues 1 and `small` (and 0.5 between), rotated.
    fn gram_with_spread(small: f64) -> Mat {
        let (c, s) = (0.6, 0.8);
        let rot = Mat::from_vec(3, 3, vec![c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0]);
        let mut diag = Mat::zeros(3, 3);
        for (i, v) in [1.0, small, 0.5].into_iter().enumerate() {
            diag[(i, i)] = v;
        }
        rot.matmul(&diag).matmul(&rot.transpose())
    }

    /// The condition-number certificate accepts a matrix well inside 10⁹ and refuses one
    /// past it, and either way the solution is the eigendecomposition's pseudo-inverse
    /// one (to rounding where the Cholesky path is taken, exactly where it is not).
    #[test]
    fn well_conditioned_systems_skip_the_eigendecomposition_and_agree() {
        let rhs = Mat::from_vec(3, 2, vec![1.0, -2.0, 0.5, 3.0, -1.5, 0.25]);
        for (small, certified) in [(1e-2, true), (1e-7, true), (1e-10, false), (1e-14, false)] {
            let g = gram_with_spread(small);
            let l = cholesky(&g, 0.0, positive_root);
            let proven = l
                .as_ref()
                .is_some_and(|l| certified_well_conditioned(&g, l));
            assert_eq!(proven, certified, "smallest eigenvalue {small}");
            let (got, want) = (solve_psd_min_norm(&g, &rhs), pseudo_inverse_solve(&g, &rhs));
            let scale = want.as_slice().iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for (a, b) in got.as_slice().iter().zip(want.as_slice()) {
                assert!((a - b).abs() <= 1e-9 * scale, "{small}: {a} vs {b}");
            }
        }
    }

    #[test]
    fn ridge_closed_form_1d() {
        let g = Mat::from_vec(1, 1, vec![4.0]);
        let r = Mat::from_vec(1, 1, vec![8.0]);
        let w = solve_ridge(&g, 4.0, &r);
        assert!(close(w[(0, 0)], 1.0, 1e-15));
    }

    #[test]
    fn moments_match_two_pass() {
        let zs = [[1.0, 2.0], [3.0, 5.0], [4.0, 4.5], [10.0, -1.0]];
        let shift = zs[0];
        let mut m = Moments::new(2);
        for z in &zs {
            m.add_shifted(&[z[0] - shift[0], z[1] - shift[1]]);
        }
        let mean = m.mean(&shift);
        assert!(close(mean[0], 4.5, 1e-15) && close(mean[1], 2.625, 1e-15));
        let c = m.centered_scatter();
        let direct: f64 = zs.iter().map(|z| (z[0] - 4.5) * (z[1] - 2.625)).sum();
        assert!(close(c[(0, 1)], direct, 1e-13) && close(c[(1, 0)], direct, 1e-13));
        let mut half = Moments::new(2);
        half.add_shifted(&[zs[3][0] - shift[0], zs[3][1] - shift[1]]);
        let mut rest = m.clone();
        rest.remove(&half);
        assert_eq!(rest.n, 3);
        rest.merge(&half);
        assert_eq!(rest, m);
    }
}
