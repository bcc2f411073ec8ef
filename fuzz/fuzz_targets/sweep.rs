//! Fuzz target `sweep`: see hoop::fuzzing::sweep and docs/reliability.md.
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| hoop::fuzzing::sweep(data));
