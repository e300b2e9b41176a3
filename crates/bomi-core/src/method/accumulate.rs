//! The one pass over the samples that every fit starts from: second moments of
//! `z = [x, u]`, shifted by a reference sample, grouped by (phase group, fold).
//!
//! * Consecutive samples of one group (phases and repetitions are contiguous intervals)
//!   are packed, shifted, into a block of rows that stays in L1, and added to the group's
//!   Gram matrix by the register-tiled kernel of [`gram`]; a change of group or a full
//!   block flushes.
//! * The samples are cut into chunks whose boundaries depend only on n, accumulated in
//!   parallel and merged in order, so the result is the same bit for bit whatever the
//!   number of threads.

mod gram;

use std::ops::Range;

use rayon::prelude::*;

use crate::dataset::Dataset;
use crate::linalg::Moments;
use gram::TilePlan;

/// Bytes of one block of packed rows (a part of L1, beside the tile's row of C).
const BLOCK_BYTES: usize = 16 * 1024;

/// Fewest samples in a chunk of the parallel pass.
const MIN_CHUNK: usize = 1024;

/// Most chunks the pass is cut into (bounds the partial accumulators alive at once).
const MAX_CHUNKS: usize = 32;

/// Grouped moments of `ds`'s samples, shifted by `shift`: `group_of(i)` is sample i's
/// group in `0..groups`. Returns one [`Moments`] per group.
pub(crate) fn grouped_moments(
    ds: &Dataset,
    shift: &[f64],
    groups: usize,
    group_of: impl Fn(usize) -> usize + Sync,
) -> Vec<Moments> {
    let (q, n) = (ds.n_features() + ds.n_dofs(), ds.len());
    // A packed row: z − shift, a 1 (whose column collects the sums), zeros to a multiple of 4.
    let plan = TilePlan::new(q, (q + 1).next_multiple_of(4));
    let chunk = MIN_CHUNK.max(n.div_ceil(MAX_CHUNKS));
    let starts: Vec<usize> = (0..n).step_by(chunk).collect();
    let partials: Vec<Partial> = starts
        .par_iter()
        .map(|&start| {
            let mut part = Partial::new(&plan, groups);
            part.add_rows(ds, shift, start..(start + chunk).min(n), &group_of);
            part
        })
        .collect();
    let mut total = Partial::new(&plan, groups);
    for part in &partials {
        total.merge(part);
    }
    total.groups.iter().map(|g| total.moments(q, g)).collect()
}

/// The Gram matrix of one group's packed rows, and how many rows it holds.
#[derive(Debug, Clone, PartialEq)]
struct Gram {
    n: usize,
    c: Vec<f64>,
}

/// The Gram matrices of one chunk, one per group, allocated when the group first occurs.
#[derive(Debug, Clone)]
struct Partial<'a> {
    plan: &'a TilePlan,
    groups: Vec<Option<Gram>>,
}

impl<'a> Partial<'a> {
    fn new(plan: &'a TilePlan, groups: usize) -> Partial<'a> {
        Partial {
            plan,
            groups: vec![None; groups],
        }
    }

    fn group(&mut self, g: usize) -> &mut Gram {
        let w = self.plan.width();
        self.groups[g].get_or_insert_with(|| Gram {
            n: 0,
            c: vec![0.0; w * w],
        })
    }

    /// Accumulates the samples `rows` of `ds`, a run of one group at a time.
    fn add_rows(
        &mut self,
        ds: &Dataset,
        shift: &[f64],
        rows: Range<usize>,
        group_of: &impl Fn(usize) -> usize,
    ) {
        let w = self.plan.width();
        let capacity = (BLOCK_BYTES / (8 * w)).max(8);
        let mut block = vec![0.0; capacity * w];
        let mut start = rows.start;
        while start < rows.end {
            let g = group_of(start);
            let mut end = start + 1;
            while end < rows.end && group_of(end) == g {
                end += 1;
            }
            for from in (start..end).step_by(capacity) {
                let to = (from + capacity).min(end);
                pack(ds, shift, from..to, &mut block, w);
                self.flush(g, &block, to - from);
            }
            start = end;
        }
    }

    /// Adds the first `filled` rows of `block` to group `g`.
    fn flush(&mut self, g: usize, block: &[f64], filled: usize) {
        let plan = self.plan;
        let gram = self.group(g);
        gram.n += filled;
        plan.add(&mut gram.c, block, filled);
    }

    fn merge(&mut self, other: &Partial) {
        for (g, gram) in other.groups.iter().enumerate() {
            if let Some(gram) = gram {
                let mine = self.group(g);
                mine.n += gram.n;
                mine.c.iter_mut().zip(&gram.c).for_each(|(a, b)| *a += b);
            }
        }
    }

    /// The moments of q-vectors held in a group's Gram matrix (empty for a group that
    /// never occurred).
    fn moments(&self, q: usize, gram: &Option<Gram>) -> Moments {
        let mut m = Moments::new(q);
        let Some(gram) = gram else { return m };
        let w = self.plan.width();
        m.n = gram.n;
        for i in 0..q {
            let row = &gram.c[i * w..(i + 1) * w];
            m.sum[i] = row[q];
            m.scatter_row_tail(i).copy_from_slice(&row[i..q]);
        }
        m
    }
}

/// Writes samples `rows` of `ds` into `block`'s `w`-wide rows as packed rows: z − shift in
/// the first `q = p + d` columns, then a 1 (the padding after it is left as it is).
fn pack(ds: &Dataset, shift: &[f64], rows: Range<usize>, block: &mut [f64], w: usize) {
    let (p, d) = (ds.n_features(), ds.n_dofs());
    let (sx, su) = shift.split_at(p);
    let x = ds.x()[rows.start * p..rows.end * p].chunks_exact(p);
    let u = ds.u()[rows.start * d..rows.end * d].chunks_exact(d);
    for ((out, xr), ur) in block.chunks_exact_mut(w).zip(x).zip(u) {
        let (ox, ou) = out[..p + d].split_at_mut(p);
        for ((o, &v), &s) in ox.iter_mut().zip(xr).zip(sx) {
            *o = v - s;
        }
        for ((o, &v), &s) in ou.iter_mut().zip(ur).zip(su) {
            *o = v - s;
        }
        out[p + d] = 1.0;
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

    /// The result does not depend on the number of threads, bit for bit.
    #[test]
    fn moments_do_not_depend_on_the_thread_count() {
        let ds = crate::method::testdata::mixed(&[[1.0, 0.5], [0.2, -1.0], [0.3, 0.3]], 0.1);
        let shift = vec![0.5; ds.n_features() + ds.n_dofs()];
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| grouped_moments(&ds, &shift, 3, |i| (i / 7) % 3))
        };
        assert_eq!(run(1), run(3));
    }
}
