//! Fuzz target `scenario`: see hoop::fuzzing::scenario and docs/reliability.md.
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| hoop::fuzzing::scenario(data));
