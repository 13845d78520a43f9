#![no_main]
//! cargo +nightly fuzz run straight_line (see fsvs_fuzz::harness::straight_line).
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| fsvs_fuzz::harness::straight_line(data));
