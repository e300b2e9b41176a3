//! The one pass over the samples that every fit starts from: second moments of
//! `z = [x, u]`, shifted by a reference sample, grouped by (phase group, fold).
//!
//! * Samples are batched while consecutive samples share a group (phases and repetitions
//!   are contiguous intervals) and added [`BATCH`] at a time, a rank-8 update that keeps
//!   each scatter row in registers for eight samples instead of one; a change of group
//!   flushes a zero-padded batch.
//! * The samples are cut into chunks whose boundaries depend only on n, accumulated in
//!   parallel and merged in order, so the result is the same bit for bit whatever the
//!   number of threads.

use std::ops::Range;

use rayon::prelude::*;

use crate::dataset::Dataset;
use crate::linalg::Moments;

/// Rows accumulated per kernel call.
const BATCH: usize = 8;

/// Fewest samples in a chunk of the parallel pass.
const MIN_CHUNK: usize = 4096;

/// Most chunks the pass is cut into (bounds the partial accumulators alive at once).
const MAX_CHUNKS: usize = 16;

/// Grouped moments of `ds`'s samples, shifted by `shift`: `group_of(i)` is sample i's
/// group in `0..groups`. Returns one [`Moments`] per group.
pub(crate) fn grouped_moments(
    ds: &Dataset,
    shift: &[f64],
    groups: usize,
    group_of: impl Fn(usize) -> usize + Sync,
) -> Vec<Moments> {
    let (p, d, n) = (ds.n_features(), ds.n_dofs(), ds.len());
    let chunk = MIN_CHUNK.max(n.div_ceil(MAX_CHUNKS));
    let starts: Vec<usize> = (0..n).step_by(chunk).collect();
    let partials: Vec<Partial> = starts
        .par_iter()
        .map(|&start| {
            let mut part = Partial::new(p, d, groups);
            let rows = start..(start + chunk).min(n);
            part.add_rows(ds, shift, rows, &group_of, add_batch);
            part
        })
        .collect();
    let mut total = Partial::new(p, d, groups);
    for part in &partials {
        total.merge(part);
    }
    let q = p + d;
    total
        .groups
        .into_iter()
        .map(|m| m.unwrap_or_else(|| Moments::new(q)))
        .collect()
}

/// A kernel: adds the BATCH shifted rows of a batch (row-major, q per row) to moments.
type Kernel = fn(&mut Moments, &[f64], usize);

/// The moments of one chunk, one per group, allocated when the group first occurs.
#[derive(Debug, Clone)]
struct Partial {
    p: usize,
    d: usize,
    groups: Vec<Option<Moments>>,
}

impl Partial {
    fn new(p: usize, d: usize, groups: usize) -> Partial {
        Partial {
            p,
            d,
            groups: vec![None; groups],
        }
    }

    fn group(&mut self, g: usize) -> &mut Moments {
        let q = self.p + self.d;
        self.groups[g].get_or_insert_with(|| Moments::new(q))
    }

    /// Accumulates the samples `rows` of `ds` with `kernel`.
    fn add_rows(
        &mut self,
        ds: &Dataset,
        shift: &[f64],
        rows: Range<usize>,
        group_of: &impl Fn(usize) -> usize,
        kernel: Kernel,
    ) {
        let (p, q) = (self.p, self.p + self.d);
        let mut batch = vec![0.0; BATCH * q];
        let mut filled = 0;
        let mut current = None;
        for i in rows {
            let g = group_of(i);
            if current != Some(g) || filled == BATCH {
                if let Some(prev) = current {
                    self.flush(prev, &mut batch, filled, kernel);
                }
                current = Some(g);
                filled = 0;
            }
            let row = &mut batch[filled * q..(filled + 1) * q];
            for ((o, &v), &s) in row[..p].iter_mut().zip(ds.x_row(i)).zip(&shift[..p]) {
                *o = v - s;
            }
            for ((o, &v), &s) in row[p..].iter_mut().zip(ds.u_row(i)).zip(&shift[p..]) {
                *o = v - s;
            }
            filled += 1;
        }
        if let Some(prev) = current {
            self.flush(prev, &mut batch, filled, kernel);
        }
    }

    /// Adds the first `filled` rows of `batch` to group `g`: the rest are zeroed, and
    /// zero rows add nothing.
    fn flush(&mut self, g: usize, batch: &mut [f64], filled: usize, kernel: Kernel) {
        let q = self.p + self.d;
        batch[filled * q..].fill(0.0);
        let m = self.group(g);
        m.n += filled;
        kernel(m, batch, q);
    }

    fn merge(&mut self, other: &Partial) {
        for (g, m) in other.groups.iter().enumerate() {
            if let Some(m) = m {
                self.group(g).merge(m);
            }
        }
    }
}

/// Adds BATCH shifted rows (row-major in `batch`) to `m`'s sums and scatter (not its
/// count), with AVX2 where the processor has it. Both paths perform the same operations
/// in the same order, so the result is bit-identical either way.
fn add_batch(m: &mut Moments, batch: &[f64], q: usize) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the processor supports AVX2, checked just above.
        unsafe { add_batch_avx2(m, batch, q) };
        return;
    }
    add_batch_portable(m, batch, q);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn add_batch_avx2(m: &mut Moments, batch: &[f64], q: usize) {
    add_batch_body(m, batch, q);
}

fn add_batch_portable(m: &mut Moments, batch: &[f64], q: usize) {
    add_batch_body(m, batch, q);
}

#[inline(always)]
fn add_batch_body(m: &mut Moments, batch: &[f64], q: usize) {
    let rows: [&[f64]; BATCH] = std::array::from_fn(|b| &batch[b * q..(b + 1) * q]);
    for i in 0..q {
        let a: [f64; BATCH] = std::array::from_fn(|b| rows[b][i]);
        m.sum[i] += a.iter().sum::<f64>();
        let tail = m.scatter_row_tail(i);
        let len = tail.len();
        let r: [&[f64]; BATCH] = std::array::from_fn(|b| &rows[b][i..i + len]);
        for k in 0..len {
            let mut acc = 0.0;
            for b in 0..BATCH {
                acc += a[b] * r[b][k];
            }
            tail[k] += acc;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dataset::DatasetParts;
    use crate::protocol::{Protocol, ProtocolParams};
    use crate::rng::Rng;
    use crate::robot::RobotProfile;

    /// Against the one-sample update, on a dataset of several chunks whose groups change
    /// inside batches and repeat across chunks.
    #[test]
    fn grouped_moments_equal_one_sample_updates() {
        let robot = RobotProfile::builtin("fixed-wing-2").unwrap();
        let protocol = Protocol::new(&robot, ProtocolParams::default()).unwrap();
        let s = protocol.sampled(30_000.0 / protocol.duration()).unwrap();
        let n = s.time.len();
        assert!(n > 2 * MIN_CHUNK);
        let p = 7;
        let mut rng = Rng::new(9);
        let x: Vec<f64> = (0..n * p).map(|_| 3.0 + rng.normal()).collect();
        let ds = Dataset::new(DatasetParts {
            feature_names: (0..p).map(|i| format!("f{i}.x")).collect(),
            dof_names: robot.dof_names(),
            time: s.time,
            x,
            u: s.commands,
            phases: s.phases,
            reps: s.reps,
        })
        .unwrap();
        let q = p + 2;
        let shift: Vec<f64> = ds.x_row(0).iter().chain(ds.u_row(0)).copied().collect();
        let group_of = |i: usize| (i / 13 + i / 5000) % 4;
        let fast = grouped_moments(&ds, &shift, 5, group_of);
        let mut naive = vec![Moments::new(q); 5];
        for i in 0..n {
            let dz: Vec<f64> = ds
                .x_row(i)
                .iter()
                .chain(ds.u_row(i))
                .zip(&shift)
                .map(|(v, s)| v - s)
                .collect();
            naive[group_of(i)].add_shifted(&dz);
        }
        assert_eq!(fast[4].n, 0);
        for (f, m) in fast.iter().zip(&naive) {
            assert_eq!(f.n, m.n);
            let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * (1.0 + b.abs());
            assert!(f.sum.iter().zip(&m.sum).all(|(&a, &b)| close(a, b)));
            for i in 0..q {
                for j in i..q {
                    let (a, b) = (f.scatter[(i, j)], m.scatter[(i, j)]);
                    assert!(close(a, b), "({i}, {j}): {a} vs {b}");
                }
            }
        }
    }

    /// The dispatched path (AVX2 where the processor has it) and the portable one give
    /// bit-identical moments.
    #[test]
    fn dispatched_and_portable_paths_agree() {
        let ds = crate::method::testdata::mixed(&[[1.0, 0.5], [0.2, -1.0], [0.3, 0.3]], 0.1);
        let shift = vec![0.5; ds.n_features() + ds.n_dofs()];
        let group_of = |i: usize| (i / 7) % 3;
        let mut fast = Partial::new(ds.n_features(), ds.n_dofs(), 3);
        let mut portable = fast.clone();
        for (part, kernel) in [
            (&mut fast, add_batch as Kernel),
            (&mut portable, add_batch_portable),
        ] {
            part.add_rows(&ds, &shift, 0..ds.len(), &group_of, kernel);
        }
        assert_eq!(fast.groups, portable.groups);
    }
}
