#![no_main]
// See crates/ashlar-harness/src/suite.rs: the entry point, and tests/fuzz.rs: its regression test.
libfuzzer_sys::fuzz_target!(|data: &[u8]| ashlar_harness::suite::fuzz(data));
