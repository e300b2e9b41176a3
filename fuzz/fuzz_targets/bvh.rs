//! BVH files: the hierarchy, the motion and forward kinematics.
#![no_main]
use bomi_io::bvh::{parse_bvh, BvhOptions};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = parse_bvh(data, "fuzz.bvh".as_ref(), &BvhOptions::default());
});
