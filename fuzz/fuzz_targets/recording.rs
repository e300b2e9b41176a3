//! MCAP recordings: the crash-tolerant reader, and `recover` (salvage a damaged file
//! into a new one) followed by a read of what it wrote, which must succeed.
#![no_main]
use bomi_fuzz::scratch_file;
use bomi_io::recording::{read_recording_with_report, recover, WriterOptions};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let input = scratch_file("damaged.mcap", data);
    let _ = read_recording_with_report(&input);
    let output = input.with_file_name("recovered.mcap");
    if recover(&input, &output, &WriterOptions::offline()).is_ok() {
        if let Err(e) = read_recording_with_report(&output) {
            panic!("a recovered file does not read: {e}");
        }
    }
});
