//! libFuzzer target: see `refshare_fuzz::model_file` for what it checks.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| refshare_fuzz::model_file(data));
