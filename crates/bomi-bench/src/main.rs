//! `bomi-bench`: times bomi's library calls on feature tables and prints the results as
//! JSON, for `bench/compare_sklearn.py` (see `bench/README.md`).
//!
//! * `bomi-bench fit TABLE` — reads the table (timed on its own), then fits each method
//!   `--repeats` times and reports the median time per fit, the R² of the fitted map on
//!   the same table, the time per frame of `Mapping::apply`, and the memory a fit takes
//!   beyond the dataset (peak resident set size, Linux only).
//! * `bomi-bench grid MANIFEST` — the evaluation grid with noise fixed in advance: every
//!   dataset × method × leave-one-repetition-out fold, fitted once on the clean training
//!   repetition and scored on the held-out repetition both clean and with the noise of a
//!   second table (`clean<TAB>noisy` per manifest line). Parallel over (dataset, method).
//! * `bomi-bench compare TABLE…` — [`bomi_core::eval::compare`] exactly as `bomi evaluate`
//!   calls it (leave-one-repetition-out, bomi's own seeded noise), data in memory.
//! * `bomi-bench read motive|table FILE` — reads a Motive CSV export or a feature table
//!   `--repeats` times with bomi's reader (file read included), for
//!   `bench/compare_pandas.py`; median and every time.
//! * `bomi-bench bandwidth` — memory read bandwidth: a sum over a large `f64` array, best
//!   of several passes, on one thread and on all of the pool's threads.
//! * `bomi-bench fma` — the cores' peak rate of double-precision multiply-adds (see
//!   [`peak`]), on one thread and on all of the pool's threads.
//!
//! Times are wall-clock seconds from [`std::time::Instant`]; `--threads` sets the size of
//! rayon's pool, which the fits (over chunks of samples, DoFs and folds), the grid and
//! `compare` use.

mod peak;

use std::fs;
use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context, Result};
use bomi_core::dataset::Dataset;
use bomi_core::eval::{compare, fold_assignment, mean, r2_score, CvScheme, EvalConfig, NoiseSpec};
use bomi_core::method::{Method, MethodOptions, MethodSpec, METHOD_NAMES};
use clap::{Parser, Subcommand};
use rayon::prelude::*;
use serde_json::{json, Value};

/// Times bomi's library calls on feature tables and prints JSON.
#[derive(Debug, Parser)]
#[command(name = "bomi-bench", version, about)]
struct Cli {
    /// Threads of rayon's pool (default: RAYON_NUM_THREADS, else every core).
    #[arg(long, global = true)]
    threads: Option<usize>,
    /// What to time.
    #[command(subcommand)]
    command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
enum Command {
    /// Fit each method on one table, several times; median time per fit.
    Fit {
        /// The feature table.
        table: PathBuf,
        /// Comma-separated methods.
        #[arg(long, default_value_t = METHOD_NAMES.join(","))]
        methods: String,
        /// Timed fits per method (after one untimed fit that also measures memory).
        #[arg(long, default_value_t = 5)]
        repeats: usize,
        /// Duality-gap tolerance of the lasso (default: the method's, 1e-4).
        #[arg(long)]
        lasso_tol: Option<f64>,
    },
    /// The evaluation grid with precomputed noisy copies of the tables.
    Grid {
        /// A file with one `clean.tsv<TAB>noisy.tsv` pair per line.
        manifest: PathBuf,
        /// Comma-separated methods.
        #[arg(long, default_value_t = METHOD_NAMES.join(","))]
        methods: String,
        /// Timed runs of the whole grid.
        #[arg(long, default_value_t = 3)]
        repeats: usize,
        /// Duality-gap tolerance of the lasso (default: the method's, 1e-4).
        #[arg(long)]
        lasso_tol: Option<f64>,
    },
    /// `bomi_core::eval::compare` as `bomi evaluate --cv reps` runs it.
    Compare {
        /// The feature tables.
        #[arg(required = true)]
        tables: Vec<PathBuf>,
        /// Comma-separated methods.
        #[arg(long, default_value_t = METHOD_NAMES.join(","))]
        methods: String,
        /// Noise on the evaluation data (`1cm,1deg`, `none`).
        #[arg(long, default_value = "1cm,1deg")]
        noise: String,
        /// Seed of the noise.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Timed runs.
        #[arg(long, default_value_t = 3)]
        repeats: usize,
    },
    /// Read a file with bomi's reader, several times; median time per read.
    Read {
        /// The reader: `motive` (Motive CSV export) or `table` (feature table).
        format: ReadFormat,
        /// The file.
        file: PathBuf,
        /// Timed reads (after one untimed read).
        #[arg(long, default_value_t = 7)]
        repeats: usize,
    },
    /// Memory read bandwidth: sum over an array of `f64`.
    Bandwidth {
        /// Size of the array, MiB.
        #[arg(long, default_value_t = 1024)]
        mib: usize,
        /// Passes; the best one counts.
        #[arg(long, default_value_t = 5)]
        repeats: usize,
    },
    /// Peak rate of multiply-adds: independent chains in registers, no memory traffic.
    Fma {
        /// Multiply-adds per thread and run, millions.
        #[arg(long, default_value_t = 2000)]
        millions: usize,
        /// Runs; the best one counts.
        #[arg(long, default_value_t = 5)]
        repeats: usize,
    },
}

fn main() -> Result<()> {
    let cli = Cli::parse();
    if let Some(t) = cli.threads {
        rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build_global()
            .context("building the thread pool")?;
    }
    let out = match cli.command {
        Command::Fit {
            table,
            methods,
            repeats,
            lasso_tol,
        } => fit(&table, &parse_methods(&methods, lasso_tol)?, repeats.max(1))?,
        Command::Grid {
            manifest,
            methods,
            repeats,
            lasso_tol,
        } => grid(
            &manifest,
            &parse_methods(&methods, lasso_tol)?,
            repeats.max(1),
        )?,
        Command::Compare {
            tables,
            methods,
            noise,
            seed,
            repeats,
        } => compare_cmd(
            &tables,
            &parse_methods(&methods, None)?,
            &noise,
            seed,
            repeats.max(1),
        )?,
        Command::Read {
            format,
            file,
            repeats,
        } => read_cmd(format, &file, repeats.max(1))?,
        Command::Bandwidth { mib, repeats } => bandwidth(mib.max(1), repeats.max(1)),
        Command::Fma { millions, repeats } => fma(millions.max(1), repeats.max(1)),
    };
    println!("{}", serde_json::to_string_pretty(&out)?);
    Ok(())
}

/// The readers `bomi-bench read` times.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum ReadFormat {
    /// A Motive CSV export ([`bomi_io::motive::read_motive_csv`]).
    Motive,
    /// A feature table ([`bomi_io::table::read_dataset`]).
    Table,
}

/// Reads `file` once untimed, then `repeats` times timed; the shape read and the times.
fn read_cmd(format: ReadFormat, file: &Path, repeats: usize) -> Result<Value> {
    let once = || -> Result<(usize, usize)> {
        Ok(match format {
            ReadFormat::Motive => {
                let options = bomi_io::motive::MotiveOptions::default();
                let take = bomi_io::motive::read_motive_csv(file, &options)
                    .with_context(|| format!("reading {}", file.display()))?;
                (take.time.len(), take.bodies.len() + take.markers.len())
            }
            ReadFormat::Table => {
                let ds = read(file)?;
                (ds.len(), ds.n_features())
            }
        })
    };
    let (rows, columns) = once()?;
    let mut times = Vec::with_capacity(repeats);
    for _ in 0..repeats {
        let (t, r) = timed(once);
        black_box(r?);
        times.push(t);
    }
    Ok(json!({
        "file": file.display().to_string(),
        "rows": rows,
        "assets_or_features": columns,
        "median_s": median(&times),
        "times_s": times,
    }))
}

/// The methods named in `list`, each with its defaults except the lasso's tolerance.
fn parse_methods(list: &str, lasso_tol: Option<f64>) -> Result<Vec<MethodSpec>> {
    let mut specs = MethodSpec::parse_list(list, MethodOptions::default())?;
    if let Some(tol) = lasso_tol {
        if !(tol.is_finite() && tol > 0.0) {
            bail!("--lasso-tol must be a positive number, got {tol}");
        }
        for s in &mut specs {
            if let MethodSpec::Lasso(p) = s {
                p.tol = tol;
            }
        }
    }
    Ok(specs)
}

/// The median of `v` (the mean of the middle two for an even count).
fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        s[n / 2]
    } else {
        0.5 * (s[n / 2 - 1] + s[n / 2])
    }
}

/// Runs `f` for at least [`WARM_UP_S`]: the first ~0.1 s of back-to-back millisecond fits
/// on this machine run up to 3× slower than the rest (the second core and the clock are
/// still waking up), which one untimed call does not cover.
fn warm_up<T>(mut f: impl FnMut() -> T) {
    let start = Instant::now();
    while start.elapsed().as_secs_f64() < WARM_UP_S {
        black_box(f());
    }
}

/// Seconds of untimed calls before each timed series.
const WARM_UP_S: f64 = 0.3;

/// Seconds taken by `f`, and its result.
fn timed<T>(f: impl FnOnce() -> T) -> (f64, T) {
    let t = Instant::now();
    let r = f();
    (t.elapsed().as_secs_f64(), r)
}

fn read(path: &Path) -> Result<Dataset> {
    bomi_io::table::read_dataset(path).with_context(|| format!("reading {}", path.display()))
}

/// Resident-set figures of this process from `/proc/self/status`, bytes.
mod rss {
    use std::fs;

    fn field(name: &str) -> Option<u64> {
        let status = fs::read_to_string("/proc/self/status").ok()?;
        let line = status.lines().find(|l| l.starts_with(name))?;
        let kb: u64 = line[name.len()..]
            .trim()
            .trim_end_matches("kB")
            .trim()
            .parse()
            .ok()?;
        Some(kb * 1024)
    }

    /// The current resident set size.
    pub fn current() -> Option<u64> {
        field("VmRSS:")
    }

    /// The peak resident set size since the start or the last [`reset_peak`].
    pub fn peak() -> Option<u64> {
        field("VmHWM:")
    }

    /// Resets the peak to the current size (Linux ≥ 4.0); false if that failed.
    pub fn reset_peak() -> bool {
        fs::write("/proc/self/clear_refs", "5").is_ok()
    }
}

fn fit(table: &Path, methods: &[MethodSpec], repeats: usize) -> Result<Value> {
    let (read_s, ds) = timed(|| read(table));
    let ds = ds?;
    let (n, p, d) = (ds.len(), ds.n_features(), ds.n_dofs());
    let x_bytes = (n * p * 8) as f64;
    let peak_after_read = rss::peak();
    let mut results = Vec::new();
    for spec in methods {
        // One untimed fit: warms up, and measures the memory a fit takes on top of what
        // the process holds already (the dataset).
        let before = rss::current();
        let reset = rss::reset_peak();
        let mapping = spec.fit(&ds)?;
        let extra = match (reset, before, rss::peak()) {
            (true, Some(b), Some(pk)) => Some(pk.saturating_sub(b)),
            _ => None,
        };
        warm_up(|| spec.fit(black_box(&ds)).map(black_box));
        let times: Vec<f64> = (0..repeats)
            .map(|_| timed(|| spec.fit(black_box(&ds)).map(black_box)).0)
            .collect();
        let pred = mapping.apply_rows(ds.x());
        let r2 = r2_score(ds.u(), &pred, d);
        let mut u = vec![0.0; d];
        let (apply_s, ()) = timed(|| {
            for i in 0..n {
                mapping.apply(black_box(ds.x_row(i)), &mut u);
                black_box(&u);
            }
        });
        results.push(json!({
            "method": spec.name(),
            "median_s": median(&times),
            "min_s": times.iter().copied().fold(f64::INFINITY, f64::min),
            "times_s": times,
            "r2_per_dof": r2,
            "r2": mean(&r2),
            "params": mapping.params,
            "apply_ns_per_frame": apply_s * 1e9 / n as f64,
            "fit_extra_peak_bytes": extra,
            "fit_extra_peak_x_copies": extra.map(|e| e as f64 / x_bytes),
        }));
    }
    Ok(json!({
        "table": table.display().to_string(),
        "n": n, "p": p, "d": d,
        "x_bytes": x_bytes,
        "read_s": read_s,
        "rss_after_read_bytes": rss::current(),
        "peak_rss_after_read_bytes": peak_after_read,
        "threads": rayon::current_num_threads(),
        "fits": results,
    }))
}

/// One dataset of the grid: the clean table and the noisy copy of its features.
struct GridData {
    name: String,
    clean: Dataset,
    noisy_x: Vec<f64>,
    fold: Vec<usize>,
    folds: usize,
}

/// Per-DoF R² of each fold, clean and noisy, for one (dataset, method).
struct GridCell {
    clean: Vec<Vec<f64>>,
    noisy: Vec<Vec<f64>>,
}

fn grid_cell(g: &GridData, method: &MethodSpec) -> Result<GridCell> {
    let ds = &g.clean;
    let (p, d) = (ds.n_features(), ds.n_dofs());
    let mut cell = GridCell {
        clean: Vec::with_capacity(g.folds),
        noisy: Vec::with_capacity(g.folds),
    };
    for f in 0..g.folds {
        let train: Vec<usize> = (0..ds.len()).filter(|&i| g.fold[i] != f).collect();
        let test: Vec<usize> = (0..ds.len()).filter(|&i| g.fold[i] == f).collect();
        let mapping = method.fit(&ds.select_rows(&train)?)?;
        let mut x_clean = Vec::with_capacity(test.len() * p);
        let mut x_noisy = Vec::with_capacity(test.len() * p);
        let mut u = Vec::with_capacity(test.len() * d);
        for &i in &test {
            x_clean.extend_from_slice(ds.x_row(i));
            x_noisy.extend_from_slice(&g.noisy_x[i * p..(i + 1) * p]);
            u.extend_from_slice(ds.u_row(i));
        }
        cell.clean
            .push(r2_score(&u, &mapping.apply_rows(&x_clean), d));
        cell.noisy
            .push(r2_score(&u, &mapping.apply_rows(&x_noisy), d));
    }
    Ok(cell)
}

/// The mean over folds of each DoF's R², and the mean over folds of the uniform average.
fn fold_means(folds: &[Vec<f64>]) -> (Vec<f64>, f64) {
    let d = folds.first().map_or(0, Vec::len);
    let k = folds.len().max(1) as f64;
    let per_dof = (0..d)
        .map(|j| folds.iter().map(|f| f[j]).sum::<f64>() / k)
        .collect();
    let avg = folds.iter().map(|f| mean(f)).sum::<f64>() / k;
    (per_dof, avg)
}

fn grid(manifest: &Path, methods: &[MethodSpec], repeats: usize) -> Result<Value> {
    let text =
        fs::read_to_string(manifest).with_context(|| format!("reading {}", manifest.display()))?;
    let pairs: Vec<(PathBuf, PathBuf)> = text
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| match l.split_once('\t') {
            Some((a, b)) => Ok((PathBuf::from(a.trim()), PathBuf::from(b.trim()))),
            None => bail!("manifest line `{l}`: expected clean<TAB>noisy"),
        })
        .collect::<Result<_>>()?;
    let (read_s, data) = timed(|| {
        pairs
            .iter()
            .map(|(c, n)| {
                let clean = read(c)?;
                let noisy = read(n)?;
                if noisy.len() != clean.len() || noisy.n_features() != clean.n_features() {
                    bail!("{} and {} differ in shape", c.display(), n.display());
                }
                let (fold, folds) = fold_assignment(&clean, CvScheme::Reps)?;
                Ok(GridData {
                    name: c.display().to_string(),
                    noisy_x: noisy.x().to_vec(),
                    clean,
                    fold,
                    folds,
                })
            })
            .collect::<Result<Vec<_>>>()
    });
    let data = data?;
    let jobs: Vec<(usize, usize)> = (0..data.len())
        .flat_map(|k| (0..methods.len()).map(move |m| (k, m)))
        .collect();
    let run = || -> Result<Vec<GridCell>> {
        jobs.par_iter()
            .map(|&(k, m)| grid_cell(&data[k], &methods[m]))
            .collect()
    };
    let mut times = Vec::with_capacity(repeats);
    let mut cells = Vec::new();
    for _ in 0..repeats {
        let (t, c) = timed(run);
        times.push(t);
        cells = c?;
    }
    let out: Vec<Value> = jobs
        .iter()
        .zip(&cells)
        .map(|(&(k, m), c)| {
            let (clean_dof, clean) = fold_means(&c.clean);
            let (noisy_dof, noisy) = fold_means(&c.noisy);
            json!({
                "dataset": data[k].name,
                "method": methods[m].name(),
                "clean": clean, "clean_per_dof": clean_dof, "clean_folds": c.clean,
                "noisy": noisy, "noisy_per_dof": noisy_dof, "noisy_folds": c.noisy,
            })
        })
        .collect();
    Ok(json!({
        "datasets": data.len(),
        "methods": methods.iter().map(|m| m.name()).collect::<Vec<_>>(),
        "read_s": read_s,
        "median_s": median(&times),
        "times_s": times,
        "threads": rayon::current_num_threads(),
        "cells": out,
    }))
}

fn compare_cmd(
    tables: &[PathBuf],
    methods: &[MethodSpec],
    noise: &str,
    seed: u64,
    repeats: usize,
) -> Result<Value> {
    let (read_s, datasets) = timed(|| {
        tables
            .iter()
            .map(|t| Ok((t.display().to_string(), read(t)?)))
            .collect::<Result<Vec<_>>>()
    });
    let datasets = datasets?;
    let config = EvalConfig {
        scheme: CvScheme::Reps,
        noise: NoiseSpec::parse(noise)?,
        seed,
    };
    let mut times = Vec::with_capacity(repeats);
    let mut result = None;
    for _ in 0..repeats {
        let (t, c) = timed(|| compare(&datasets, methods, &config));
        times.push(t);
        result = Some(c?);
    }
    let result = result.expect("repeats ≥ 1");
    let cells: Vec<Value> = result
        .cells
        .iter()
        .map(|c| {
            json!({
                "dataset": c.dataset, "method": c.method,
                "clean": c.clean.r2, "clean_per_dof": c.clean.r2_per_dof,
                "noisy": c.noisy.as_ref().map(|s| s.r2),
            })
        })
        .collect();
    Ok(json!({
        "datasets": datasets.len(),
        "read_s": read_s,
        "median_s": median(&times),
        "times_s": times,
        "threads": rayon::current_num_threads(),
        "cells": cells,
    }))
}

/// Sum of `v` with eight independent accumulators, so that the loop is limited by memory
/// rather than by the latency of one chain of additions.
fn sum8(v: &[f64]) -> f64 {
    let mut acc = [0.0; 8];
    let chunks = v.chunks_exact(8);
    let rest: f64 = chunks.remainder().iter().sum();
    for c in chunks {
        for k in 0..8 {
            acc[k] += c[k];
        }
    }
    acc.iter().sum::<f64>() + rest
}

fn bandwidth(mib: usize, repeats: usize) -> Value {
    let n = mib * 1024 * 1024 / 8;
    // Distinct non-zero values, so that every page is really written and resident.
    let v: Vec<f64> = (0..n).map(|i| (i % 1024) as f64).collect();
    let bytes = (n * 8) as f64;
    let best = |f: &dyn Fn() -> f64| {
        (0..repeats)
            .map(|_| {
                let (t, s) = timed(f);
                black_box(s);
                t
            })
            .fold(f64::INFINITY, f64::min)
    };
    let one = best(&|| sum8(black_box(&v)));
    let threads = rayon::current_num_threads();
    let chunk = n.div_ceil(threads * 4).max(1);
    let all = best(&|| black_box(&v).par_chunks(chunk).map(sum8).sum::<f64>());
    json!({
        "bytes": bytes,
        "one_thread_s": one,
        "one_thread_gb_s": bytes / one / 1e9,
        "threads": threads,
        "all_threads_s": all,
        "all_threads_gb_s": bytes / all / 1e9,
    })
}

/// `bomi-bench fma`: the best of `repeats` runs of `millions` × 10⁶ multiply-adds, on
/// one thread and on each of the pool's threads at once.
fn fma(millions: usize, repeats: usize) -> Value {
    let iterations = millions * 1_000_000 / peak::PER_ITERATION;
    let per_thread = (iterations * peak::PER_ITERATION) as f64;
    let best = |f: &dyn Fn() -> f64| {
        (0..repeats)
            .map(|_| timed(|| black_box(f())).0)
            .fold(f64::INFINITY, f64::min)
    };
    let fused = peak::multiply_adds(1).1;
    let one = best(&|| peak::multiply_adds(iterations).0);
    let threads = rayon::current_num_threads();
    let all = best(&|| {
        (0..threads)
            .into_par_iter()
            .map(|_| peak::multiply_adds(iterations).0)
            .sum()
    });
    json!({
        "fused": fused,
        "multiply_adds_per_thread": per_thread,
        "one_thread_s": one,
        "one_thread_gfma_s": per_thread / one / 1e9,
        "threads": threads,
        "all_threads_s": all,
        "all_threads_gfma_s": per_thread * threads as f64 / all / 1e9,
    })
}
