//! Motive CSV exports.
#![no_main]
use bomi_io::motive::{parse_motive_csv, MotiveOptions};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = parse_motive_csv(data, "fuzz.csv".as_ref(), &MotiveOptions::default());
});
