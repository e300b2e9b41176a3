//! OSC packets (messages and nested bundles) and the VMC decoder on top of them.
#![no_main]
use std::time::{Duration, Instant};

use bomi_live::osc::{for_each_message, parse_message};
use bomi_live::source::vmc::VmcDecoder;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(m) = parse_message(data) {
        // parse_message validates every argument, so none may fail to decode now.
        for a in m.args() {
            let a = a.expect("an argument of a validated message decodes");
            let _ = (a.as_f64(), a.as_str());
        }
    }
    let _ = for_each_message(data, |m| {
        let _ = m.args().count();
    });
    let mut decoder = VmcDecoder::new(Duration::from_millis(500));
    let now = Instant::now();
    decoder.feed(data, now);
    let _ = decoder.frame(now);
});
