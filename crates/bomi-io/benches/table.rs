//! Criterion benchmarks of reading a feature table.
//!
//! `cargo bench -p bomi-io --bench table` — the table `bomi fit` reads in the benchmark
//! suite, `bench/out/tables/fit_n20000_p15_d6.tsv` (20 000 rows: time `%.2f`, 15
//! features `%.6f`, 6 commands `%.9f`, phase, rep) when it is there, else a table of the
//! same shape generated here:
//!
//! * `table/parse_dataset` — the text, already in memory, to a validated dataset;
//! * `table/parse_feature_rows` — the same text, time and features only (`bomi apply`);
//! * `table/read_dataset` — from the file (written to a temporary one if generated).
//!
//! Throughput is in bytes of table text.

use std::fmt::Write as _;
use std::hint::black_box;
use std::path::{Path, PathBuf};

use bomi_io::table::{parse_dataset, parse_feature_rows, read_dataset};
use criterion::{criterion_group, criterion_main, Criterion, Throughput};

/// The benchmark suite's table, relative to this crate.
const SUITE_TABLE: &str = "../../bench/out/tables/fit_n20000_p15_d6.tsv";

/// The DoFs of the generated table.
const DOFS: [&str; 6] = ["x", "y", "z", "roll", "pitch", "yaw"];

/// A table shaped like the suite's: `n` rows at 100 Hz, 15 features, 6 commands, each
/// DoF imitated in turn (one manoeuvre of 100 rows, then 50 of rest).
fn generated(n: usize) -> String {
    let mut s = String::from("time");
    for f in 0..15 {
        let _ = write!(s, "\tf{f}");
    }
    for d in DOFS {
        let _ = write!(s, "\tcmd.{d}");
    }
    s.push_str("\tphase\trep\n");
    let mut state: u64 = 0x2545_f491_4f6c_dd1d;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    for i in 0..n {
        let block = i / 150;
        let moving = i % 150 < 100;
        let _ = write!(s, "{:.2}", i as f64 / 100.0);
        for _ in 0..15 {
            let _ = write!(s, "\t{:.6}", 4.0 * next() - 1.0);
        }
        for d in 0..DOFS.len() {
            let u = if moving && block % DOFS.len() == d {
                next()
            } else {
                0.0
            };
            let _ = write!(s, "\t{u:.9}");
        }
        let phase = if moving {
            format!("{}+", DOFS[block % DOFS.len()])
        } else {
            "rest".to_string()
        };
        let _ = writeln!(s, "\t{phase}\t{}", block / DOFS.len());
    }
    s
}

fn bench_table(c: &mut Criterion) {
    let suite = Path::new(env!("CARGO_MANIFEST_DIR")).join(SUITE_TABLE);
    let _tmp;
    let (path, text): (PathBuf, String) = match std::fs::read_to_string(&suite) {
        Ok(text) => (suite, text),
        Err(_) => {
            let dir = tempfile::tempdir().expect("a temporary directory");
            let path = dir.path().join("generated.tsv");
            let text = generated(20_000);
            std::fs::write(&path, &text).expect("the generated table written");
            _tmp = dir;
            (path, text)
        }
    };
    let mut g = c.benchmark_group("table");
    g.throughput(Throughput::Bytes(text.len() as u64));
    g.bench_function("parse_dataset", |b| {
        b.iter(|| parse_dataset(black_box(&text), &path, b'\t').expect("the table parses"))
    });
    g.bench_function("parse_feature_rows", |b| {
        b.iter(|| parse_feature_rows(black_box(&text), &path, b'\t').expect("the table parses"))
    });
    g.bench_function("read_dataset", |b| {
        b.iter(|| read_dataset(black_box(&path)).expect("the table reads"))
    });
    g.finish();
}

criterion_group!(benches, bench_table);
criterion_main!(benches);
