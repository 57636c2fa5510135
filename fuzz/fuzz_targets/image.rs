//! libFuzzer target: see `refshare_fuzz::image` for what it checks.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| refshare_fuzz::image(data));
