//! The kernel of the statistics pass: `C += Bᵀ B` and the column sums of B, for a block B
//! of packed rows, on the upper triangle of C only, in register tiles.
//!
//! * A packed row is `[z − shift, 0…]`, `width` values, padded to a multiple of 4.
//! * The tiles of C's first rows span every column, so they also add up the rows they
//!   load (additions run beside the multiply-adds, and no column of ones widens the rows).
//! * C is `width × width`, row-major. Tiles are 4 rows of C by 8 columns (4 by 4 where
//!   only 4 columns are left), starting on or right of the diagonal's 4-block: each tile
//!   keeps its 4 × 8 sums in eight AVX registers for the whole block, so a row costs two
//!   loads, four broadcasts and eight fused multiply-adds.
//! * Rows are streamed from a block small enough to stay in L1 while every tile passes
//!   over it.

/// One tile of C: its first row and column, and whether it is 8 columns wide (else 4).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Tile {
    row: usize,
    col: usize,
    wide: bool,
}

/// The tiles covering the upper triangle of rows `0..rows` (the rows of C whose entries
/// are wanted) of a `width × width` C.
#[derive(Debug, Clone)]
pub(crate) struct TilePlan {
    width: usize,
    tiles: Vec<Tile>,
}

impl TilePlan {
    /// The plan for C's rows `0..rows` within a `width`-wide C (`width` a multiple of 4,
    /// `rows ≤ width`).
    pub(crate) fn new(rows: usize, width: usize) -> TilePlan {
        assert!(
            width.is_multiple_of(4) && rows <= width,
            "gram tiles: {rows} rows, {width} wide"
        );
        let mut tiles = Vec::new();
        for row in (0..rows).step_by(4) {
            let mut col = row;
            while col < width {
                let wide = col + 8 <= width;
                tiles.push(Tile { row, col, wide });
                col += if wide { 8 } else { 4 };
            }
        }
        TilePlan { width, tiles }
    }

    /// The plan for packed rows of q columns padded to a multiple of 4, every row of C
    /// wanted.
    pub(crate) fn for_columns(q: usize) -> TilePlan {
        TilePlan::new(q, q.next_multiple_of(4))
    }

    /// Width of a packed row and of C.
    pub(crate) fn width(&self) -> usize {
        self.width
    }

    /// Adds `Bᵀ B` to C's tiles and B's column sums to `sums` (`width` long), B being the
    /// first `rows` packed rows of `block`.
    pub(crate) fn add(&self, c: &mut [f64], sums: &mut [f64], block: &[f64], rows: usize) {
        let w = self.width;
        assert!(
            c.len() == w * w && sums.len() == w && block.len() >= rows * w,
            "gram block shape"
        );
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: the processor has AVX2 and FMA (checked just above); every tile lies
            // inside C and every row inside `block` (the plan's invariant and the assert).
            unsafe { self.add_fma(c, sums, block, rows) };
            return;
        }
        self.add_portable(c, sums, block, rows);
    }

    /// The same sums without SIMD intrinsics (separate multiply and add).
    fn add_portable(&self, c: &mut [f64], sums: &mut [f64], block: &[f64], rows: usize) {
        let w = self.width;
        for z in block[..rows * w].chunks_exact(w) {
            sums.iter_mut().zip(z).for_each(|(s, v)| *s += v);
        }
        for t in &self.tiles {
            let cols = if t.wide { 8 } else { 4 };
            let mut acc = [[0.0f64; 8]; 4];
            for (a, acc_row) in acc.iter_mut().enumerate() {
                let at = (t.row + a) * w + t.col;
                acc_row[..cols].copy_from_slice(&c[at..at + cols]);
            }
            for z in block[..rows * w].chunks_exact(w) {
                let b = &z[t.col..t.col + cols];
                for (a, acc_row) in acc.iter_mut().enumerate() {
                    let s = z[t.row + a];
                    for (o, &v) in acc_row.iter_mut().zip(b) {
                        *o += s * v;
                    }
                }
            }
            for (a, acc_row) in acc.iter().enumerate() {
                let at = (t.row + a) * w + t.col;
                c[at..at + cols].copy_from_slice(&acc_row[..cols]);
            }
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn add_fma(&self, c: &mut [f64], sums: &mut [f64], block: &[f64], rows: usize) {
        for t in &self.tiles {
            // SAFETY: as in `add`; the tile's 4 rows and 4 or 8 columns are inside C, and
            // its columns inside `sums`.
            unsafe {
                match (t.wide, t.row == 0) {
                    (true, true) => tile_fma::<2, true>(c, sums, block, rows, self.width, t),
                    (true, false) => tile_fma::<2, false>(c, sums, block, rows, self.width, t),
                    (false, true) => tile_fma::<1, true>(c, sums, block, rows, self.width, t),
                    (false, false) => tile_fma::<1, false>(c, sums, block, rows, self.width, t),
                }
            }
        }
    }
}

/// One 4 × 4·V tile over `rows` packed rows, with the sums in registers; with `SUMS`, it
/// also adds the rows' 4·V columns into `sums`.
///
/// # Safety
/// AVX2 and FMA must be available; `t.row + 3 < width`, `t.col + 4·V ≤ width`,
/// `c.len() == width²`, `sums.len() == width` and `block.len() ≥ rows · width`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
unsafe fn tile_fma<const V: usize, const SUMS: bool>(
    c: &mut [f64],
    sums: &mut [f64],
    block: &[f64],
    rows: usize,
    width: usize,
    t: &Tile,
) {
    use std::arch::x86_64::*;
    // SAFETY: every pointer below stays inside `c`, `sums` or `block` by the caller's
    // contract.
    unsafe {
        let out = c.as_mut_ptr().add(t.row * width + t.col);
        let total = sums.as_mut_ptr().add(t.col);
        let mut col_sums = [_mm256_setzero_pd(); V];
        let mut acc = [[_mm256_setzero_pd(); V]; 4];
        for (a, acc_row) in acc.iter_mut().enumerate() {
            for (v, reg) in acc_row.iter_mut().enumerate() {
                *reg = _mm256_loadu_pd(out.add(a * width + 4 * v));
            }
        }
        let mut z = block.as_ptr();
        for _ in 0..rows {
            let mut b = [_mm256_setzero_pd(); V];
            for (v, reg) in b.iter_mut().enumerate() {
                *reg = _mm256_loadu_pd(z.add(t.col + 4 * v));
            }
            if SUMS {
                for (s, &bv) in col_sums.iter_mut().zip(&b) {
                    *s = _mm256_add_pd(*s, bv);
                }
            }
            for (a, acc_row) in acc.iter_mut().enumerate() {
                let s = _mm256_broadcast_sd(&*z.add(t.row + a));
                for (reg, &bv) in acc_row.iter_mut().zip(&b) {
                    *reg = _mm256_fmadd_pd(s, bv, *reg);
                }
            }
            z = z.add(width);
        }
        for (a, acc_row) in acc.iter().enumerate() {
            for (v, reg) in acc_row.iter().enumerate() {
                _mm256_storeu_pd(out.add(a * width + 4 * v), *reg);
            }
        }
        if SUMS {
            for (v, s) in col_sums.iter().enumerate() {
                let at = total.add(4 * v);
                _mm256_storeu_pd(at, _mm256_add_pd(_mm256_loadu_pd(at), *s));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    /// Every upper-triangle entry of the wanted rows is covered exactly once, and no tile
    /// leaves C.
    #[test]
    fn tiles_cover_the_upper_triangle_once() {
        for (rows, width) in [
            (1, 4),
            (3, 4),
            (4, 4),
            (16, 16),
            (4, 8),
            (21, 24),
            (22, 24),
            (33, 36),
            (60, 64),
        ] {
            let plan = TilePlan::new(rows, width);
            let mut hits = vec![0u32; width * width];
            for t in &plan.tiles {
                let cols = if t.wide { 8 } else { 4 };
                assert!(
                    t.row + 3 < width && t.col + cols <= width,
                    "{t:?} in {width}"
                );
                for a in 0..4 {
                    for b in 0..cols {
                        hits[(t.row + a) * width + t.col + b] += 1;
                    }
                }
            }
            for i in 0..rows {
                for j in i..width {
                    assert_eq!(
                        hits[i * width + j],
                        1,
                        "({i}, {j}) of {rows} rows, {width} wide"
                    );
                }
            }
        }
    }

    /// Against the plain triple loop, on both paths.
    #[test]
    fn sums_equal_the_plain_product() {
        let mut rng = Rng::new(4);
        for (rows_c, width) in [(5, 8), (16, 16), (21, 24), (33, 36)] {
            let rows = 37;
            let block: Vec<f64> = (0..rows * width).map(|_| rng.normal()).collect();
            let start: Vec<f64> = (0..width * width).map(|_| rng.normal()).collect();
            let plan = TilePlan::new(rows_c, width);
            let sums0: Vec<f64> = (0..width).map(|_| rng.normal()).collect();
            let (mut fast, mut fast_sums) = (start.clone(), sums0.clone());
            plan.add(&mut fast, &mut fast_sums, &block, rows);
            let (mut portable, mut portable_sums) = (start.clone(), sums0.clone());
            plan.add_portable(&mut portable, &mut portable_sums, &block, rows);
            for j in 0..width {
                let want = sums0[j] + (0..rows).map(|r| block[r * width + j]).sum::<f64>();
                for got in [fast_sums[j], portable_sums[j]] {
                    assert!((got - want).abs() < 1e-12 * (1.0 + want.abs()), "sum {j}");
                }
            }
            for i in 0..rows_c {
                for j in i..width {
                    let want = start[i * width + j]
                        + (0..rows)
                            .map(|r| block[r * width + i] * block[r * width + j])
                            .sum::<f64>();
                    for got in [fast[i * width + j], portable[i * width + j]] {
                        assert!((got - want).abs() < 1e-12 * (1.0 + want.abs()), "({i},{j})");
                    }
                }
            }
        }
    }
}
