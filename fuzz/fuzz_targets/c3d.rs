//! C3D files: the parameter section, the frames and the take built from them.
#![no_main]
use bomi_io::c3d::{parse_c3d, C3dOptions};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = parse_c3d(data, "fuzz.c3d".as_ref(), &C3dOptions::default());
});
