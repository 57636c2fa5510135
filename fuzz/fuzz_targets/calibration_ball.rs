//! libFuzzer target: see `refshare_fuzz::calibration_ball` for what it checks.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| refshare_fuzz::calibration_ball(data));
