#![no_main]
//! cargo +nightly fuzz run path_following (see fsvs_fuzz::harness::path_following).
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| fsvs_fuzz::harness::path_following(data));
