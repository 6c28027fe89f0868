//! Criterion benches of the settings of `scanline tradeoff` (every shading
//! mode x samples 1, 2, 4 x one thread and all), on the Stanford bunny at
//! 640x480 in its default scene. A frame is what `scanline tradeoff` times:
//! [`Renderer::render`] on a placed world (loading and placement excluded).
//! Ids: `tradeoff/phong-s2@640x480/1t` is phong shading, 2 x 2 samples a
//! pixel, one thread; `.../all` uses every core. The errors of these
//! settings are in `docs/tradeoff.md`.
//!
//! The shared bunny is used when `../shared/models` exists; otherwise a
//! generated icosphere of similar size stands in (the id says `ico82k`).
//!
//! Run: `cargo bench --bench tradeoff` (all), or e.g.
//! `cargo bench --bench tradeoff -- 'tradeoff/phong'`;
//! `cargo bench --bench tradeoff -- --test` runs each once.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use scanline::render::{Loaded, Options, Renderer, World};
use scanline::tradeoff::{Setting, Threads};

const WIDTH: u32 = 640;
const HEIGHT: u32 = 480;

fn tradeoff(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap();
    let shared = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/models/stanford-bunny.obj");
    let (name, path) = if shared.is_file() {
        ("bunny", shared)
    } else {
        let p = dir.path().join("ico.obj");
        std::fs::write(&p, scanline::gen::icosphere_obj(6)).unwrap();
        ("ico82k", p)
    };
    let mut loaded = Loaded::from_path(&path).unwrap();
    loaded.scene.width = WIDTH;
    loaded.scene.height = HEIGHT;
    let worlds = [World::new(&loaded, false), World::new(&loaded, true)];
    let mut one = Renderer::new(Threads::One.renderer_threads());
    let mut all = Renderer::new(Threads::All.renderer_threads());

    let mut g = c.benchmark_group("tradeoff");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    for setting in Setting::all() {
        let scene = setting.apply(&loaded.scene);
        let world = &worlds[usize::from(World::needs_vertex_normals(setting.shading))];
        let renderer = match setting.threads {
            Threads::One => &mut one,
            Threads::All => &mut all,
        };
        let id = BenchmarkId::new(
            format!("{}@{WIDTH}x{HEIGHT}", setting.image_id()),
            setting.threads.name(),
        );
        g.bench_function(id, |b| {
            b.iter(|| {
                black_box(
                    renderer
                        .render(&scene, world, &Options::default())
                        .0
                        .rgb
                        .len(),
                )
            })
        });
    }
    g.finish();
    eprintln!("tradeoff: scene {name} ({})", path.display());
}

criterion_group!(benches, tradeoff);
criterion_main!(benches);
