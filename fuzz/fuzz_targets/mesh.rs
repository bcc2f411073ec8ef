//! Fuzz target `mesh`: see hoop::fuzzing::mesh and docs/reliability.md.
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| hoop::fuzzing::mesh(data));
