#![no_main]
// See src/fuzz_targets.rs: the entry point, and tests/fuzz.rs: its regression test.
libfuzzer_sys::fuzz_target!(|data: &[u8]| ashlar::fuzz_targets::texture(data));
