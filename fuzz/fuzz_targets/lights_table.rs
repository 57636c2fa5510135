//! libFuzzer target: see `refshare_fuzz::lights_table` for what it checks.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| refshare_fuzz::lights_table(data));
