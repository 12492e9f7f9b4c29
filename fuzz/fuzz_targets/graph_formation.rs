//! libFuzzer entry point; the harness and its invariants are in
//! `hitl_formation_fuzz::graph_formation`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| hitl_formation_fuzz::graph_formation::run(data));
