#![no_main]
//! cargo +nightly fuzz run fourier_ibvs (see fsvs_fuzz::harness::fourier_ibvs).
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| fsvs_fuzz::harness::fourier_ibvs(data));
