//! The one pass over the samples that every fit starts from: second moments of
//! `z = [x, u]`, shifted by a reference sample, grouped by (phase group, fold).
//!
//! * Consecutive samples of one group (phases and repetitions are contiguous intervals)
//!   form a run. A run is packed, shifted, a block of rows at a time into L1, and each
//!   block is added to a Gram matrix and its column sums by the register-tiled kernel of
//!   [`gram`].
//! * Only the commands that vary in a run are packed: the others equal their shift on
//!   every sample of the run, so their sums and products are exactly zero. During DoF j's
//!   manoeuvres only u_j moves and at rest none does, which removes most of the command
//!   columns from the arithmetic. Gram matrices are kept per (group, commands packed) and
//!   spread into the group's full moments at the end.
//! * The samples are cut into chunks whose boundaries depend only on n, accumulated in
//!   parallel and merged in order, so the result is the same bit for bit whatever the
//!   number of threads.

mod gram;

use std::collections::BTreeMap;
use std::ops::Range;

use rayon::prelude::*;

use crate::dataset::Dataset;
use crate::linalg::Moments;
use gram::TilePlan;

/// Bytes of one block of packed rows (a part of L1, beside the tile's row of C).
const BLOCK_BYTES: usize = 16 * 1024;

/// Fewest samples in a chunk of the parallel pass: a chunk costs its own Gram matrices,
/// zeroed and merged, which below this outweighs the balance it buys.
const MIN_CHUNK: usize = 4096;

/// Most chunks the pass is cut into (bounds the partial accumulators alive at once).
const MAX_CHUNKS: usize = 32;

/// The number of chunks of the pass over n samples: a power of two (so chunks split
/// evenly over 2, 4, 8… threads) of at least [`MIN_CHUNK`] samples each where n allows.
fn chunk_count(n: usize) -> usize {
    let fit = (n / MIN_CHUNK).clamp(1, MAX_CHUNKS);
    1 << fit.ilog2()
}

/// Grouped moments of `ds`'s samples, shifted by `shift`: `group_of(i)` is sample i's
/// group in `0..groups`. Returns one [`Moments`] per group.
pub(crate) fn grouped_moments(
    ds: &Dataset,
    shift: &[f64],
    groups: usize,
    group_of: impl Fn(usize) -> usize + Sync,
) -> Vec<Moments> {
    let (p, d, n) = (ds.n_features(), ds.n_dofs(), ds.len());
    // The tile plans of packed rows with p features and m = 0..=d commands.
    let plans: Vec<TilePlan> = (0..=d).map(|m| TilePlan::for_columns(p + m)).collect();
    let chunk = n.div_ceil(chunk_count(n)).max(1);
    let starts: Vec<usize> = (0..n).step_by(chunk).collect();
    let widest = plans[d].width();
    let block_len = (BLOCK_BYTES / (8 * widest)).max(8) * widest;
    let partials: Vec<Partial> = starts
        .par_iter()
        // The packing block is scratch, one per worker: it never carries values between
        // chunks into a result (packing overwrites every column the kernel keeps).
        .map_init(
            || vec![0.0; block_len],
            |block, &start| {
                let mut part = Partial::new(&plans);
                part.add_rows(ds, shift, start..(start + chunk).min(n), &group_of, block);
                part
            },
        )
        .collect();
    let mut total = Partial::new(&plans);
    for part in partials {
        total.merge(part);
    }
    let mut moments = vec![Moments::new(p + d); groups];
    for ((g, commands), gram) in &total.grams {
        gram.spread_into(&mut moments[*g], p, commands, plans[commands.len()].width());
    }
    moments
}

/// The Gram matrix of packed rows (`width × width`, row-major), their column sums, and
/// how many rows it holds.
#[derive(Debug, Clone, PartialEq)]
struct Gram {
    n: usize,
    sum: Vec<f64>,
    c: Vec<f64>,
}

impl Gram {
    /// The empty Gram matrix of packed rows `width` wide.
    fn new(width: usize) -> Gram {
        Gram {
            n: 0,
            sum: vec![0.0; width],
            c: vec![0.0; width * width],
        }
    }

    /// Adds another Gram matrix of the same packing.
    fn add(&mut self, other: &Gram) {
        self.n += other.n;
        let pairs = self.sum.iter_mut().zip(&other.sum);
        pairs
            .chain(self.c.iter_mut().zip(&other.c))
            .for_each(|(a, b)| *a += b);
    }

    /// Adds these sums to `m`: packed column k < p is feature k, column p + i is command
    /// `commands[i]` (ascending).
    fn spread_into(&self, m: &mut Moments, p: usize, commands: &[usize], width: usize) {
        let cols = p + commands.len();
        let full = |k: usize| if k < p { k } else { p + commands[k - p] };
        m.n += self.n;
        for a in 0..cols {
            let row = &self.c[a * width..(a + 1) * width];
            let i = full(a);
            m.sum[i] += self.sum[a];
            let tail = m.scatter_row_tail(i);
            // The map is increasing, so the upper triangle stays the upper triangle.
            for (b, &v) in row.iter().enumerate().take(cols).skip(a) {
                tail[full(b) - i] += v;
            }
        }
    }
}

/// The Gram matrices of one chunk, by (group, commands packed).
#[derive(Debug, Clone)]
struct Partial<'a> {
    /// Tile plans by number of commands packed.
    plans: &'a [TilePlan],
    grams: BTreeMap<(usize, Vec<usize>), Gram>,
}

impl<'a> Partial<'a> {
    fn new(plans: &'a [TilePlan]) -> Partial<'a> {
        Partial {
            plans,
            grams: BTreeMap::new(),
        }
    }

    /// Accumulates the samples `rows` of `ds`, a run of one group at a time.
    fn add_rows(
        &mut self,
        ds: &Dataset,
        shift: &[f64],
        rows: Range<usize>,
        group_of: &impl Fn(usize) -> usize,
        block: &mut [f64],
    ) {
        let plans = self.plans;
        let mut start = rows.start;
        while start < rows.end {
            let g = group_of(start);
            let mut end = start + 1;
            while end < rows.end && group_of(end) == g {
                end += 1;
            }
            let commands = varying_commands(ds, &shift[ds.n_features()..], start..end);
            let plan = &plans[commands.len()];
            let (w, capacity) = (plan.width(), block.len() / plan.width());
            let gram = self
                .grams
                .entry((g, commands.clone()))
                .or_insert_with(|| Gram::new(w));
            for from in (start..end).step_by(capacity) {
                let to = (from + capacity).min(end);
                pack(ds, shift, from..to, &commands, block, w);
                gram.n += to - from;
                plan.add(&mut gram.c, &mut gram.sum, block, to - from);
            }
            start = end;
        }
    }

    /// Adds another chunk's Gram matrices.
    fn merge(&mut self, other: Partial) {
        for (key, gram) in other.grams {
            match self.grams.get_mut(&key) {
                Some(mine) => mine.add(&gram),
                None => {
                    self.grams.insert(key, gram);
                }
            }
        }
    }
}

/// The commands (ascending) that differ from their shift `su` on some sample of `rows`.
/// Compared bit for bit (so −0 differs from +0: a command kept needlessly still gives
/// exact sums), as integer OR over whole groups of rows so that it vectorises.
fn varying_commands(ds: &Dataset, su: &[f64], rows: Range<usize>) -> Vec<usize> {
    /// Rows compared per step: the accumulator spans them, so no lane waits on itself.
    const ROWS: usize = 4;
    let d = su.len();
    let shift: Vec<u64> = su
        .iter()
        .cycle()
        .take(ROWS * d)
        .map(|s| s.to_bits())
        .collect();
    let mut differs = vec![0u64; ROWS * d];
    let mut steps = ds.u()[rows.start * d..rows.end * d].chunks_exact(ROWS * d);
    for step in &mut steps {
        for ((acc, &x), &s) in differs.iter_mut().zip(step).zip(&shift) {
            *acc |= x.to_bits() ^ s;
        }
    }
    // The remainder is whole rows, so it lines up with the start of `shift`.
    for ((acc, &x), &s) in differs.iter_mut().zip(steps.remainder()).zip(&shift) {
        *acc |= x.to_bits() ^ s;
    }
    (0..d)
        .filter(|&k| differs.iter().skip(k).step_by(d).any(|&v| v != 0))
        .collect()
}

/// Writes samples `rows` of `ds` into `block`'s `w`-wide rows as packed rows: x − shift,
/// then the `commands` of u − shift (the padding after them is left as it is).
fn pack(
    ds: &Dataset,
    shift: &[f64],
    rows: Range<usize>,
    commands: &[usize],
    block: &mut [f64],
    w: usize,
) {
    let (p, d) = (ds.n_features(), ds.n_dofs());
    let (sx, su) = shift.split_at(p);
    let x = &ds.x()[rows.start * p..rows.end * p];
    let n = rows.len();
    assert!(
        block.len() >= n * w && w >= p + commands.len(),
        "packing block shape"
    );
    pack_features(x, sx, &mut block[..n * w], w);
    let u = ds.u()[rows.start * d..rows.end * d].chunks_exact(d);
    for (out, ur) in block.chunks_exact_mut(w).zip(u) {
        for (o, &k) in out[p..].iter_mut().zip(commands) {
            *o = ur[k] - su[k];
        }
    }
}

/// Writes the rows of `x` (each `sx.len()` long) minus `sx` into the first columns of
/// `block`'s `w`-wide rows; the columns after them up to the next multiple of 4 may be
/// overwritten with zeros.
fn pack_features(x: &[f64], sx: &[f64], block: &mut [f64], w: usize) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") && w >= sx.len().next_multiple_of(4) {
        // SAFETY: the processor has AVX2 (checked just above) and each block row holds
        // the feature columns rounded up to a multiple of 4 (checked beside it).
        unsafe { pack_features_avx2(x, sx, block, w) };
        return;
    }
    pack_features_portable(x, sx, block, w);
}

/// [`pack_features`] one value at a time.
fn pack_features_portable(x: &[f64], sx: &[f64], block: &mut [f64], w: usize) {
    let p = sx.len();
    for (out, xr) in block.chunks_exact_mut(w).zip(x.chunks_exact(p)) {
        for ((o, &v), &s) in out.iter_mut().zip(xr).zip(sx) {
            *o = v - s;
        }
    }
}

/// [`pack_features`] four columns at a time; a row's last partial group of four is read
/// with a mask, so no load leaves the row.
///
/// # Safety
/// AVX2 must be available and `w ≥ p` rounded up to a multiple of 4.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn pack_features_avx2(x: &[f64], sx: &[f64], block: &mut [f64], w: usize) {
    use std::arch::x86_64::*;
    let p = sx.len();
    let (whole, tail) = (p - p % 4, p % 4);
    let rows = (x.len() / p).min(block.len() / w);
    // Lanes below `tail` set (the sign bit selects a lane).
    let lanes: [i64; 4] = std::array::from_fn(|l| if l < tail { -1 } else { 0 });
    // SAFETY: every load is inside row r of `x` or inside `sx` (the tail's under the
    // mask), every store inside row r of `block`, which is at least round4(p) wide.
    unsafe {
        let mask = _mm256_loadu_si256(lanes.as_ptr().cast());
        let shift_tail = _mm256_maskload_pd(sx.as_ptr().add(whole), mask);
        for r in 0..rows {
            let (src, dst) = (x.as_ptr().add(r * p), block.as_mut_ptr().add(r * w));
            for c in (0..whole).step_by(4) {
                let v = _mm256_sub_pd(
                    _mm256_loadu_pd(src.add(c)),
                    _mm256_loadu_pd(sx.as_ptr().add(c)),
                );
                _mm256_storeu_pd(dst.add(c), v);
            }
            if tail > 0 {
                let v = _mm256_maskload_pd(src.add(whole), mask);
                _mm256_storeu_pd(dst.add(whole), _mm256_sub_pd(v, shift_tail));
            }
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

    /// About `samples` samples of the fixed-wing protocol with p noisy features.
    fn fixed_wing(samples: f64, p: usize) -> Dataset {
        let robot = RobotProfile::builtin("fixed-wing-2").unwrap();
        let protocol = Protocol::new(&robot, ProtocolParams::default()).unwrap();
        let s = protocol.sampled(samples / protocol.duration()).unwrap();
        let n = s.time.len();
        let mut rng = Rng::new(9);
        let x: Vec<f64> = (0..n * p).map(|_| 3.0 + rng.normal()).collect();
        Dataset::new(DatasetParts {
            feature_names: (0..p).map(|i| format!("f{i}.x")).collect(),
            dof_names: robot.dof_names(),
            time: s.time,
            x,
            u: s.commands,
            phases: s.phases,
            reps: s.reps,
        })
        .unwrap()
    }

    /// Against the one-sample update, on a dataset of several chunks, grouped two ways:
    /// by phase, where each DoF's manoeuvres move only its own command and rests none
    /// (so most runs pack few commands), and in short runs that cut across phases, change
    /// inside blocks and repeat across chunks.
    #[test]
    fn grouped_moments_equal_one_sample_updates() {
        let p = 7;
        let ds = fixed_wing(30_000.0, p);
        let n = ds.len();
        assert!(chunk_count(n) >= 4, "several chunks: {n} samples");
        let q = p + 2;
        // Shifted by a rest sample, so the rests' commands equal the shift.
        let rest = (0..n).find(|&i| ds.phases()[i].dof().is_none()).unwrap();
        assert_eq!(ds.u_row(rest), &[0.0, 0.0]);
        let shift: Vec<f64> = ds
            .x_row(rest)
            .iter()
            .chain(ds.u_row(rest))
            .copied()
            .collect();
        let by_phase = |i: usize| ds.phases()[i].dof().unwrap_or(2);
        let short_runs = |i: usize| (i / 13 + i / 5000) % 4;
        let groupings: [(&(dyn Fn(usize) -> usize + Sync), usize); 2] =
            [(&by_phase, 3), (&short_runs, 5)];
        for (group_of, groups) in groupings {
            let fast = grouped_moments(&ds, &shift, groups, group_of);
            let mut naive = vec![Moments::new(q); groups];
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
            assert_eq!(
                fast.last().unwrap().n,
                if groups == 5 { 0 } else { fast[2].n }
            );
        }
    }

    /// Both packing paths write x − shift into each row's first p columns, for every
    /// remainder of p modulo 4, and leave the columns from round4(p) on alone.
    #[test]
    fn packed_features_are_shifted_rows() {
        let mut rng = Rng::new(3);
        for p in 1..=9usize {
            let w = p.next_multiple_of(4) + 4;
            let rows = 5;
            let x: Vec<f64> = (0..rows * p).map(|_| rng.normal()).collect();
            let sx: Vec<f64> = (0..p).map(|_| rng.normal()).collect();
            let mut fast = vec![7.0; rows * w];
            pack_features(&x, &sx, &mut fast, w);
            let mut portable = vec![7.0; rows * w];
            pack_features_portable(&x, &sx, &mut portable, w);
            for r in 0..rows {
                for c in 0..p {
                    let want = x[r * p + c] - sx[c];
                    assert_eq!(fast[r * w + c], want, "p {p}, ({r}, {c})");
                    assert_eq!(portable[r * w + c], want, "p {p}, ({r}, {c})");
                }
                for c in p.next_multiple_of(4)..w {
                    assert_eq!(fast[r * w + c], 7.0, "p {p}, ({r}, {c})");
                }
            }
        }
    }

    /// Chunk counts are powers of two, of at least `MIN_CHUNK` samples where there are
    /// that many, and at most `MAX_CHUNKS`.
    #[test]
    fn chunk_counts_are_powers_of_two_of_whole_chunks() {
        for (n, want) in [
            (0, 1),
            (1000, 1),
            (8191, 1),
            (8192, 2),
            (20_000, 4),
            (1 << 30, 32),
        ] {
            assert_eq!(chunk_count(n), want, "{n} samples");
        }
        for n in (0..300_000).step_by(997) {
            let c = chunk_count(n);
            assert!(c.is_power_of_two() && c <= MAX_CHUNKS, "{n}: {c}");
            assert!(c == 1 || n / c >= MIN_CHUNK, "{n}: {c}");
        }
    }

    /// A command varies in a run when some sample differs from its shift.
    #[test]
    fn varying_commands_are_those_off_their_shift() {
        let ds = crate::method::testdata::mixed(&[[1.0, 0.5], [0.2, -1.0]], 0.1);
        let n = ds.len();
        let su = ds.u_row(0).to_vec();
        let phases = ds.phases();
        let run = |dof: Option<usize>| {
            let a = (0..n).find(|&i| phases[i].dof() == dof).unwrap();
            let b = (a..n).find(|&i| phases[i].dof() != dof).unwrap_or(n);
            a..b
        };
        assert_eq!(su, vec![0.0, 0.0], "the first sample rests");
        assert!(varying_commands(&ds, &su, run(None)).is_empty());
        assert_eq!(varying_commands(&ds, &su, run(Some(0))), vec![0]);
        assert_eq!(varying_commands(&ds, &su, run(Some(1))), vec![1]);
        assert_eq!(varying_commands(&ds, &[1.0, 0.0], run(None)), vec![0]);
        // A command off its shift only on the last sample, after a whole number of steps
        // of four rows and in the remainder after them.
        // (A DoF 0 sample leads, as a dataset needs every DoF's manoeuvres.)
        let moving = |j: usize| run(Some(j)).find(|&i| ds.u_row(i)[j] != 0.0).unwrap();
        for len in [5, 8] {
            let (a, b) = (moving(0), moving(1));
            let mut rows = vec![a];
            rows.extend((a..b).filter(|&i| phases[i].dof().is_none()).take(len - 1));
            rows.push(b);
            let last_moves = ds.select_rows(&rows).unwrap();
            assert_eq!(
                varying_commands(&last_moves, &su, 1..len + 1),
                vec![1],
                "{len} rows"
            );
            assert!(varying_commands(&last_moves, &su, 1..len).is_empty());
        }
    }

    /// The result does not depend on the number of threads, bit for bit.
    #[test]
    fn moments_do_not_depend_on_the_thread_count() {
        let ds = fixed_wing(20_000.0, 3);
        assert!(
            chunk_count(ds.len()) >= 4,
            "several chunks: {} samples",
            ds.len()
        );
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
