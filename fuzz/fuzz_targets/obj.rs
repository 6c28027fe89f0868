//! cargo-fuzz target: see `fuzz/harness.rs` (obj).
#![no_main]

#[path = "../harness.rs"]
mod harness;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = harness::obj(data);
});
