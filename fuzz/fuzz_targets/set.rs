//! Fuzz target `set`: see hoop::fuzzing::set and docs/reliability.md.
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| hoop::fuzzing::set(data));
