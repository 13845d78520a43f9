#![no_main]
//! cargo +nightly fuzz run shift (see fsvs_fuzz::harness::shift).
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| fsvs_fuzz::harness::shift(data));
