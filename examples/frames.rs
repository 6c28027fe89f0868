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
    let mut frame = scanline::frame::Frame::new(0, 0);
    let options = Options {
        lazy_flat: std::env::var_os("FRAMES_EAGER").is_none(),
        // FRAMES_BAND=N: bands of N pixel rows (0: the default).
        band_rows: std::env::var("FRAMES_BAND")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(0),
        ..Options::default()
    };
    r.render_into(&loaded.scene, &world, &options, &mut frame);
    let cpu0 = cpu_seconds();
    for _ in 0..n {
        let t = std::time::Instant::now();
        r.render_into(&loaded.scene, &world, &options, &mut frame);
        times.push(t.elapsed().as_secs_f64() * 1e3);
        std::hint::black_box(&frame);
    }
    let cpu = cpu_seconds() - cpu0;
    times.sort_by(f64::total_cmp);
    println!(
        "min {:.2} ms, median {:.2} ms, max {:.2} ms, cpu {:.2} ms/frame",
        times[0],
        times[n / 2],
        times[n - 1],
        cpu * 1e3 / n as f64
    );
}

/// User + system CPU time of the whole process (all threads), from
/// /proc/self/stat (clock ticks of 1/100 s), or 0 where that is missing:
/// less disturbed by other processes on a loaded machine than wall time.
fn cpu_seconds() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else {
        return 0.0;
    };
    let after = stat.rsplit(')').next().unwrap_or("");
    let f: Vec<&str> = after.split_whitespace().collect();
    let ticks: f64 = f[11].parse::<f64>().unwrap_or(0.0) + f[12].parse::<f64>().unwrap_or(0.0);
    ticks / 100.0
}
