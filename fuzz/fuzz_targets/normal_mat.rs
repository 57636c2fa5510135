//! libFuzzer target: see `refshare_fuzz::normal_mat` for what it checks.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| refshare_fuzz::normal_mat(data));
