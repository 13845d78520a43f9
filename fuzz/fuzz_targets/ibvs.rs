#![no_main]
//! cargo +nightly fuzz run ibvs (see fsvs_fuzz::harness::ibvs).
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| fsvs_fuzz::harness::ibvs(data));
