//! The `vtk` target with the structure-aware mutator of `src/mutate.rs`.
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    psi_fuzz::checks::init();
    psi_fuzz::checks::vtk(data);
});
libfuzzer_sys::fuzz_mutator!(|data: &mut [u8], size: usize, max_size: usize, seed: u32| {
    psi_fuzz::mutate::mutate(data, size, max_size, seed, psi_fuzz::mutate::Format::Vtk)
});
