#![no_main]
//! cargo +nightly fuzz run rotation (see fsvs_fuzz::harness::rotation).
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| fsvs_fuzz::harness::rotation(data));
