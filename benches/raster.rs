//! Criterion benches of the rasterizer (filled in below).
fn main() {}
