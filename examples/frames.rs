//! Renders a scene N times in one process (for profiling a frame).
//!
//! `cargo run --release --example frames -- SCENE N [WIDTH HEIGHT SHADING THREADS]`
#![allow(clippy::unwrap_used, clippy::expect_used)]

use scanline::render::{Loaded, Options, Renderer, World};

fn main() {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let mut loaded = Loaded::from_path(std::path::Path::new(&a[0])).unwrap();
    let n: usize = a.get(1).map_or(10, |s| s.parse().unwrap());
    if let (Some(w), Some(h)) = (a.get(2), a.get(3)) {
        loaded.scene.width = w.parse().unwrap();
        loaded.scene.height = h.parse().unwrap();
    }
    if let Some(s) = a.get(4) {
        loaded.scene.shading = scanline::scene::Shading::parse(s).unwrap();
    }
    let threads = a.get(5).map_or(1, |s| s.parse().unwrap());
    let world = World::new(&loaded, true);
    let mut r = Renderer::new(threads);
    let mut times = Vec::new();
    for _ in 0..n {
        let t = std::time::Instant::now();
        let (f, _) = r.render(&loaded.scene, &world, &Options::default());
        times.push(t.elapsed().as_secs_f64() * 1e3);
        std::hint::black_box(f);
    }
    times.sort_by(f64::total_cmp);
    println!(
        "min {:.2} ms, median {:.2} ms, max {:.2} ms",
        times[0],
        times[n / 2],
        times[n - 1]
    );
}
