//! cargo-fuzz target: see `fuzz/harness.rs` (raster).
#![no_main]

#[path = "../harness.rs"]
mod harness;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = harness::raster(data);
});
