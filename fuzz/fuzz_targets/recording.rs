//! MCAP recordings: the crash-tolerant reader, and `recover` (salvage a damaged file
//! into a new one). `recover` copies records as they were, so the content of what it
//! writes may still be refused by the reader (a mutated robot profile, say); but the
//! file it writes must be whole: recovering it again reads it to the end, complete.
#![no_main]
use bomi_fuzz::scratch_file;
use bomi_io::recording::{read_recording_with_report, recover, WriterOptions};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let input = scratch_file("damaged.mcap", data);
    let _ = read_recording_with_report(&input);
    let output = input.with_file_name("recovered.mcap");
    let options = WriterOptions::offline();
    if recover(&input, &output, &options).is_ok() {
        let again = input.with_file_name("again.mcap");
        match recover(&output, &again, &options) {
            Ok(r) => assert!(
                r.read.complete && r.read.ignored_bytes == 0,
                "a recovered file is damaged: {}",
                r.read
            ),
            Err(e) => panic!("a recovered file does not recover again: {e}"),
        }
    }
});
