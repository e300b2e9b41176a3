//! BIDS-Motion: the input is `motion.tsv NUL channels.tsv NUL motion.json [NUL
//! channels.json]`, written as the four sibling files the reader opens.
#![no_main]
use bomi_fuzz::{parts, remove, scratch_file};
use bomi_io::bids::read_bids_motion;
use libfuzzer_sys::fuzz_target;

const NAMES: [&str; 4] = [
    "sub-01_task-x_tracksys-y_motion.tsv",
    "sub-01_task-x_tracksys-y_channels.tsv",
    "sub-01_task-x_tracksys-y_motion.json",
    "sub-01_task-x_tracksys-y_channels.json",
];

fuzz_target!(|data: &[u8]| {
    let p = parts(data, 4);
    let mut motion = None;
    for (k, name) in NAMES.iter().enumerate() {
        match p.get(k) {
            Some(bytes) => {
                let path = scratch_file(name, bytes);
                motion.get_or_insert(path);
            }
            None => remove(&bomi_fuzz::scratch_dir().join(name)),
        }
    }
    if let Some(path) = motion {
        let _ = read_bids_motion(&path);
    }
});
