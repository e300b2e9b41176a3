//! Feature tables (TSV and CSV): as a dataset (`bomi fit`) and as feature rows
//! (`bomi apply`). The first byte picks the delimiter.
#![no_main]
use bomi_io::table::{parse_dataset, parse_feature_rows};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((&first, rest)) = data.split_first() else {
        return;
    };
    let delimiter = if first & 1 == 0 { b'\t' } else { b',' };
    let Ok(text) = std::str::from_utf8(rest) else {
        return;
    };
    let _ = parse_dataset(text, "fuzz.tsv".as_ref(), delimiter);
    let _ = parse_feature_rows(text, "fuzz.tsv".as_ref(), delimiter);
});
