#![no_main]
//! cargo +nightly fuzz run correspondence_free (see fsvs_fuzz::harness::correspondence_free).
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| fsvs_fuzz::harness::correspondence_free(data));
