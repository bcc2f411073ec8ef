//! Fuzz target `checkpoint`: see hoop::fuzzing::checkpoint and docs/reliability.md.
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| hoop::fuzzing::checkpoint(data));
