//! libFuzzer entry point; the harness and its invariants are in
//! `hitl_formation_fuzz::hitl`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| hitl_formation_fuzz::hitl::run(data));
