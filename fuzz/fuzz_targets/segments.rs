//! Segment maps in TOML.
#![no_main]
use bomi_fuzz::scratch_file;
use bomi_io::segments::read_segment_map;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let path = scratch_file("map.toml", data);
    let _ = read_segment_map(&path);
});
