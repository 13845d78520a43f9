#![no_main]
//! cargo +nightly fuzz run geometry (see fsvs_fuzz::harness::geometry).
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| fsvs_fuzz::harness::geometry(data));
