#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    psi_fuzz::checks::init();
    psi_fuzz::checks::exr(data);
});
