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
        .map_init(
            || Scratch::new(block_len, &shift[p..]),
            |scratch, &start| {
                let mut part = Partial::new(&plans);
                part.add_rows(ds, shift, start..(start + chunk).min(n), &group_of, scratch);
                part
            },
        )
        .collect();
    let mut total = Partial::new(&plans);
    for part in partials {
        total.merge(part);
    }
    let mut moments = vec![Moments::new(p + d); groups];
    for (g, commands, gram) in &total.grams {
        gram.spread_into(&mut moments[*g], p, commands, plans[commands.len()].width());
    }
    moments
}

/// One worker's scratch, reused over its chunks and runs so that the pass allocates
/// nothing per run. It never carries values into a result: packing overwrites every
/// column the kernel keeps, and the scan's buffers are cleared for each run.
struct Scratch {
    /// The packing block.
    block: Vec<f64>,
    /// The commands that vary in the current run, ascending.
    commands: Vec<usize>,
    /// The bits of the commands' shift, repeated for [`DIFFER_ROWS`] rows.
    shift_bits: Vec<u64>,
    /// Bits by which the current run's commands differ from their shift, by lane.
    differs: Vec<u64>,
}

impl Scratch {
    /// Scratch for a block of `block_len` values and commands shifted by `su`.
    fn new(block_len: usize, su: &[f64]) -> Scratch {
        let lanes = DIFFER_ROWS * su.len();
        Scratch {
            block: vec![0.0; block_len],
            commands: Vec::with_capacity(su.len()),
            shift_bits: su.iter().cycle().take(lanes).map(|s| s.to_bits()).collect(),
            differs: vec![0; lanes],
        }
    }

    /// Sets `commands` to the commands that differ from their shift on some sample of
    /// `rows`. Compared bit for bit (so −0 differs from +0: a command kept needlessly
    /// still gives exact sums), as integer OR over whole groups of rows so that it
    /// vectorises.
    fn find_varying_commands(&mut self, ds: &Dataset, rows: Range<usize>) {
        let d = ds.n_dofs();
        let lanes = self.differs.len();
        self.differs.fill(0);
        let mut steps = ds.u()[rows.start * d..rows.end * d].chunks_exact(lanes);
        for step in &mut steps {
            let lane = self.differs.iter_mut().zip(step).zip(&self.shift_bits);
            lane.for_each(|((acc, &x), &s)| *acc |= x.to_bits() ^ s);
        }
        // The remainder is whole rows, so it lines up with the start of the lanes.
        let lane = self.differs.iter_mut().zip(steps.remainder());
        lane.zip(&self.shift_bits)
            .for_each(|((acc, &x), &s)| *acc |= x.to_bits() ^ s);
        // Fold the rows' lanes into the first row's: lane k is then command k.
        let (first, rest) = self.differs.split_at_mut(d);
        for row in rest.chunks_exact(d) {
            first.iter_mut().zip(row).for_each(|(a, &b)| *a |= b);
        }
        self.commands.clear();
        self.commands.extend((0..d).filter(|&k| first[k] != 0));
    }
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

/// The Gram matrices of one chunk, by (group, commands packed), in the order the chunk
/// met them (a handful: a run's key recurs in every block of the run).
#[derive(Debug, Clone)]
struct Partial<'a> {
    /// Tile plans by number of commands packed.
    plans: &'a [TilePlan],
    grams: Vec<(usize, Vec<usize>, Gram)>,
}

impl<'a> Partial<'a> {
    fn new(plans: &'a [TilePlan]) -> Partial<'a> {
        Partial {
            plans,
            grams: Vec::new(),
        }
    }

    /// Where the Gram matrix of group `g` with `commands` packed is, if there is one.
    fn position(&self, g: usize, commands: &[usize]) -> Option<usize> {
        self.grams
            .iter()
            .position(|(h, c, _)| *h == g && c == commands)
    }

    /// The Gram matrix of group `g` with `commands` packed, made empty if there is none.
    fn gram(&mut self, g: usize, commands: &[usize]) -> &mut Gram {
        let at = self.position(g, commands).unwrap_or_else(|| {
            let width = self.plans[commands.len()].width();
            self.grams.push((g, commands.to_vec(), Gram::new(width)));
            self.grams.len() - 1
        });
        &mut self.grams[at].2
    }

    /// Accumulates the samples `rows` of `ds`, a run of one group at a time.
    fn add_rows(
        &mut self,
        ds: &Dataset,
        shift: &[f64],
        rows: Range<usize>,
        group_of: &impl Fn(usize) -> usize,
        scratch: &mut Scratch,
    ) {
        let plans = self.plans;
        let mut start = rows.start;
        while start < rows.end {
            let g = group_of(start);
            let end = run_end(start, rows.end, |i| group_of(i) == g);
            scratch.find_varying_commands(ds, start..end);
            let commands = &scratch.commands;
            let plan = &plans[commands.len()];
            let (w, capacity) = (plan.width(), scratch.block.len() / plan.width());
            let gram = self.gram(g, commands);
            for from in (start..end).step_by(capacity) {
                let to = (from + capacity).min(end);
                pack(ds, shift, from..to, commands, &mut scratch.block, w);
                gram.n += to - from;
                plan.add(&mut gram.c, &mut gram.sum, &scratch.block, to - from);
            }
            start = end;
        }
    }

    /// Adds another chunk's Gram matrices.
    fn merge(&mut self, other: Partial) {
        for (g, commands, gram) in other.grams {
            match self.position(g, &commands) {
                Some(at) => self.grams[at].2.add(&gram),
                None => self.grams.push((g, commands, gram)),
            }
        }
    }
}

/// The end of the run that starts at sample `start`: the first sample after it for which
/// `same` fails, or `limit`. Samples are tested eight at a time without a branch between
/// them, so a long run costs little more than its comparisons.
fn run_end(start: usize, limit: usize, same: impl Fn(usize) -> bool) -> usize {
    const STEP: usize = 8;
    let mut end = start + 1;
    while end + STEP <= limit && (end..end + STEP).fold(true, |all, i| all & same(i)) {
        end += STEP;
    }
    while end < limit && same(end) {
        end += 1;
    }
    end
}

/// Rows [`Scratch::find_varying_commands`] compares per step: its lanes span them, so
/// that no lane waits long on its own last update.
const DIFFER_ROWS: usize = 16;

/// Writes samples `rows` of `ds` into `block`'s `w`-wide rows as packed rows: x − shift,
/// then the `commands` of u − shift. The padding after them is never read into a kept
/// sum: it is left as it is, or zeroed up to round4(p).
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
    let samples = Samples {
        x: &ds.x()[rows.start * p..rows.end * p],
        sx,
        u: &ds.u()[rows.start * d..rows.end * d],
        su,
        commands,
    };
    let n = rows.len();
    assert!(
        block.len() >= n * w
            && w >= (p + commands.len()).next_multiple_of(4)
            && commands.iter().all(|&k| k < d),
        "packing block shape"
    );
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the processor has AVX2 (checked just above), and each block row holds
        // the packed columns rounded up to a multiple of 4 (asserted above).
        unsafe { pack_avx2(&samples, &mut block[..n * w], w) };
        return;
    }
    pack_portable(&samples, &mut block[..n * w], w);
}

/// Consecutive samples to pack: their features and commands, row-major, with the shifts
/// of both, and the commands packed (indices into a row of `u`, each below `su.len()`).
struct Samples<'a> {
    x: &'a [f64],
    sx: &'a [f64],
    u: &'a [f64],
    su: &'a [f64],
    commands: &'a [usize],
}

/// [`pack`] one value at a time: each of `block`'s `w`-wide rows gets a sample's x − sx,
/// then its packed commands minus their shift.
fn pack_portable(s: &Samples, block: &mut [f64], w: usize) {
    let (p, d) = (s.sx.len(), s.su.len());
    let rows = s.x.chunks_exact(p).zip(s.u.chunks_exact(d));
    for (out, (xr, ur)) in block.chunks_exact_mut(w).zip(rows) {
        for ((o, &v), &sv) in out.iter_mut().zip(xr).zip(s.sx) {
            *o = v - sv;
        }
        for (o, &k) in out[p..].iter_mut().zip(s.commands) {
            *o = ur[k] - s.su[k];
        }
    }
}

/// [`pack_portable`] with the features four columns at a time; a row's last partial
/// group of four is read with a mask, so no load leaves the row, and its lanes past the
/// features are written as zeros before the commands are.
///
/// # Safety
/// AVX2 must be available, `w` ≥ the packed columns rounded up to a multiple of 4, and
/// every packed command below `s.su.len()`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn pack_avx2(s: &Samples, block: &mut [f64], w: usize) {
    use std::arch::x86_64::*;
    let (p, d) = (s.sx.len(), s.su.len());
    let (whole, tail) = (p - p % 4, p % 4);
    let rows = (s.x.len() / p).min(s.u.len() / d).min(block.len() / w);
    // Lanes below `tail` set (the sign bit selects a lane).
    let lanes: [i64; 4] = std::array::from_fn(|l| if l < tail { -1 } else { 0 });
    let (sx, su) = (s.sx.as_ptr(), s.su.as_ptr());
    // SAFETY: every load is inside row r of `x` or `u`, or inside `sx` (the tail's under
    // the mask) or `su`; every store inside row r of `block`, which is at least
    // round4(p + commands) wide.
    unsafe {
        let mask = _mm256_loadu_si256(lanes.as_ptr().cast());
        let shift_tail = _mm256_maskload_pd(sx.add(whole), mask);
        for r in 0..rows {
            let (src, dst) = (s.x.as_ptr().add(r * p), block.as_mut_ptr().add(r * w));
            for c in (0..whole).step_by(4) {
                let v = _mm256_sub_pd(_mm256_loadu_pd(src.add(c)), _mm256_loadu_pd(sx.add(c)));
                _mm256_storeu_pd(dst.add(c), v);
            }
            if tail > 0 {
                let v = _mm256_maskload_pd(src.add(whole), mask);
                _mm256_storeu_pd(dst.add(whole), _mm256_sub_pd(v, shift_tail));
            }
        }
        // The commands after all the features, a column at a time: written row by row
        // among the vector stores, they measured slower.
        for (i, &k) in s.commands.iter().enumerate() {
            let (mut src, mut dst) = (s.u.as_ptr().add(k), block.as_mut_ptr().add(p + i));
            let shift = *su.add(k);
            for _ in 0..rows {
                *dst = *src - shift;
                (src, dst) = (src.add(d), dst.add(w));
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

    /// Both packing paths write x − shift into each row's first p columns and the packed
    /// commands of u − shift after them, for every remainder of p + commands modulo 4,
    /// and leave the columns from round4(p + commands) on alone.
    #[test]
    fn packed_rows_are_shifted_samples() {
        let mut rng = Rng::new(3);
        let d = 3;
        for p in 1..=9usize {
            for commands in [&[][..], &[1], &[0, 2]] {
                let packed = p + commands.len();
                let w = packed.next_multiple_of(4) + 4;
                let rows = 5;
                let normals = |k: usize, rng: &mut Rng| (0..k).map(|_| rng.normal()).collect();
                let (x, u): (Vec<f64>, Vec<f64>) =
                    (normals(rows * p, &mut rng), normals(rows * d, &mut rng));
                let (sx, su): (Vec<f64>, Vec<f64>) = (normals(p, &mut rng), normals(d, &mut rng));
                let samples = Samples {
                    x: &x,
                    sx: &sx,
                    u: &u,
                    su: &su,
                    commands,
                };
                let mut portable = vec![7.0; rows * w];
                pack_portable(&samples, &mut portable, w);
                let mut outputs = vec![portable];
                #[cfg(target_arch = "x86_64")]
                if std::arch::is_x86_feature_detected!("avx2") {
                    let mut fast = vec![7.0; rows * w];
                    // SAFETY: AVX2 is there, and w and the commands are as it needs.
                    unsafe { pack_avx2(&samples, &mut fast, w) };
                    outputs.push(fast);
                }
                for out in &outputs {
                    for r in 0..rows {
                        let want = (0..p)
                            .map(|c| x[r * p + c] - sx[c])
                            .chain(commands.iter().map(|&k| u[r * d + k] - su[k]));
                        for (c, want) in want.enumerate() {
                            assert_eq!(out[r * w + c], want, "p {p}, {commands:?}, ({r}, {c})");
                        }
                        for c in packed.next_multiple_of(4)..w {
                            assert_eq!(out[r * w + c], 7.0, "p {p}, {commands:?}, ({r}, {c})");
                        }
                    }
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

    /// The commands that vary over `rows` of `ds`, shifted by `su`.
    fn varying_commands(ds: &Dataset, su: &[f64], rows: Range<usize>) -> Vec<usize> {
        let mut scratch = Scratch::new(8, su);
        scratch.find_varying_commands(ds, rows);
        scratch.commands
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
        // A command off its shift only on the last sample: in the remainder after no or
        // a whole step of rows, and at the end of a whole step.
        // (A DoF 0 sample leads, as a dataset needs every DoF's manoeuvres.)
        let moving = |j: usize| run(Some(j)).find(|&i| ds.u_row(i)[j] != 0.0).unwrap();
        for len in [5, DIFFER_ROWS, DIFFER_ROWS + 1, 2 * DIFFER_ROWS + 3] {
            let (a, b) = (moving(0), moving(1));
            let mut rows = vec![a];
            rows.extend((a..b).filter(|&i| phases[i].dof().is_none()).take(len - 1));
            rows.push(b);
            assert_eq!(rows.len(), len + 1, "enough rests between the two");
            let last_moves = ds.select_rows(&rows).unwrap();
            assert_eq!(
                varying_commands(&last_moves, &su, 1..len + 1),
                vec![1],
                "{len} rows"
            );
            assert!(varying_commands(&last_moves, &su, 1..len).is_empty());
        }
    }

    /// A run ends at the first sample of another group, or at the limit, whatever the
    /// run's length against the scan's steps of eight.
    #[test]
    fn runs_end_at_the_first_other_group() {
        let mut rng = Rng::new(5);
        let groups: Vec<usize> = (0..400).map(|_| usize::from(rng.normal() > 1.2)).collect();
        for start in 0..groups.len() {
            for limit in [start + 1, (start + 9).min(400), 400] {
                let naive = (start + 1..limit)
                    .find(|&i| groups[i] != groups[start])
                    .unwrap_or(limit);
                let same = |i: usize| groups[i] == groups[start];
                assert_eq!(run_end(start, limit, same), naive, "{start}..{limit}");
            }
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
