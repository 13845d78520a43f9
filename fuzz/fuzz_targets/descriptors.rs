#![no_main]
//! cargo +nightly fuzz run descriptors (see fsvs_fuzz::harness::descriptors).
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| fsvs_fuzz::harness::descriptors(data));
