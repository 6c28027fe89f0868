//! Criterion benches of the rasterizer. A frame is clear + transform +
//! shade + rasterize (OBJ loading and model placement excluded, as a
//! viewer's frame would be). Ids say what they measure:
//! `flat/bunny@1920x1080/1t` is flat shading of the Stanford bunny on one
//! thread. `floor/...` is the memory floor: clearing a colour + depth pair
//! and one depth-tested write of every pixel (see [`floor`]).
//!
//! The shared models are used when `../shared/models` exists; otherwise a
//! generated icosphere of similar size stands in (the id says `ico82k`).
//!
//! Run: `cargo bench --bench raster` (all), or e.g.
//! `cargo bench --bench raster -- 'flat/bunny'`.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::Duration;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use scanline::frame::{Floor, Frame};
use scanline::render::{Loaded, Options, Renderer, World};
use scanline::scene::Shading;

fn shared(name: &str) -> Option<PathBuf> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/models")
        .join(name);
    p.is_file().then_some(p)
}

/// The bunny, or a generated stand-in of similar size.
fn bunny_scene(dir: &Path, width: u32, height: u32, shading: Shading) -> (String, Loaded) {
    let (name, path) = match shared("stanford-bunny.obj") {
        Some(p) => ("bunny".to_string(), p),
        None => {
            let p = dir.join("ico.obj");
            std::fs::write(&p, scanline::gen::icosphere_obj(6)).unwrap();
            ("ico82k".to_string(), p)
        }
    };
    let mut loaded = Loaded::from_path(&path).unwrap();
    loaded.scene.width = width;
    loaded.scene.height = height;
    loaded.scene.shading = shading;
    (name, loaded)
}

/// The memory floor ([`Floor`]): clear a colour + depth pair, then one
/// depth-tested write of every pixel, in plain safe Rust, with 32-bit
/// colours as minifb's buffer holds them. `clear+write` is the floor every
/// ratio is taken against. `clear+write-rgb8` is the same work on 3-byte
/// colours (the frame's format): the floor of sessions 1 to 5, kept for
/// comparison. It is about twice as slow, so ratios to it flattered the
/// renderer (the 4K fill came out faster than "its floor").
fn floor(c: &mut Criterion) {
    let mut g = c.benchmark_group("floor");
    for (w, h) in [(1920usize, 1080usize), (3840, 2160)] {
        let mut floor = Floor::new(w * h);
        let mut depth = vec![0f32; w * h];
        g.throughput(Throughput::Elements((w * h) as u64));
        g.bench_function(format!("clear+write@{w}x{h}"), |b| {
            b.iter(|| {
                floor.pass(black_box(0.5f32), black_box(0x00c8_6432u32));
                black_box(floor.buffers());
            })
        });
        let mut color = vec![[0u8; 3]; w * h];
        g.bench_function(format!("clear+write-rgb8@{w}x{h}"), |b| {
            b.iter(|| {
                color.fill([0; 3]);
                depth.fill(0.0);
                for (k, (c, d)) in color.iter_mut().zip(depth.iter_mut()).enumerate() {
                    let z = black_box(0.5f32) + (k & 1) as f32 * 1e-7;
                    if z > *d {
                        *d = z;
                        *c = [200, 100, 50];
                    }
                }
                black_box((&color, &depth));
            })
        });
    }
    g.finish();
}

fn modes(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap();
    for shading in Shading::ALL {
        let (name, loaded) = bunny_scene(dir.path(), 1920, 1080, shading);
        let world = World::new(&loaded, true);
        let mut g = c.benchmark_group(shading.name());
        for threads in [1usize, 0] {
            let mut r = Renderer::new(threads);
            let label = if threads == 1 {
                "1t".to_string()
            } else {
                format!("{}t", rayon::current_num_threads())
            };
            g.bench_function(BenchmarkId::new(format!("{name}@1920x1080"), label), |b| {
                let mut frame = Frame::new(0, 0);
                b.iter(|| {
                    r.render_into(&loaded.scene, &world, &Options::default(), &mut frame);
                    black_box(frame.rgb.len())
                })
            });
        }
        g.finish();
    }
}

fn million(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap();
    let Some(bunny) = shared("stanford-bunny.obj") else {
        eprintln!("flat/1M: ../shared/models missing, skipped");
        return;
    };
    let mut scene = String::from(
        "width = 1920\nheight = 1080\n[camera]\neye = [0, 0, 10]\ntarget = [0, 0, 0]\n",
    );
    for j in 0..3 {
        for i in 0..5 {
            let (x, y) = ((i as f32 - 2.0) * 2.2, (j as f32 - 1.0) * 2.2);
            scene.push_str(&format!(
                "[[model]]\npath = \"{}\"\ntranslate = [{x}, {y}, 0]\n",
                bunny.display()
            ));
        }
    }
    let p = dir.path().join("m.toml");
    std::fs::write(&p, scene).unwrap();
    let loaded = Loaded::from_path(&p).unwrap();
    let world = World::new(&loaded, false);
    let tris: usize = world.models.iter().map(|m| m.triangles.len()).sum();
    let mut g = c.benchmark_group("flat");
    g.throughput(Throughput::Elements(tris as u64));
    g.sample_size(20);
    for threads in [1usize, 0] {
        let mut r = Renderer::new(threads);
        let label = if threads == 1 {
            "1t".to_string()
        } else {
            format!("{}t", rayon::current_num_threads())
        };
        g.bench_function(BenchmarkId::new("1M@1920x1080", label), |b| {
            let mut frame = Frame::new(0, 0);
            b.iter(|| {
                r.render_into(&loaded.scene, &world, &Options::default(), &mut frame);
                black_box(frame.rgb.len())
            })
        });
    }
    g.finish();
}

fn fill(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap();
    // Four screen-filling quads, back to front: every sample passes.
    let mut obj = String::new();
    for k in 0..4 {
        let z = -(4 - k) as f32;
        obj.push_str(&format!(
            "v -100 -100 {z}\nv 100 -100 {z}\nv 100 100 {z}\nv -100 100 {z}\n"
        ));
        let b = 4 * k + 1;
        obj.push_str(&format!("f {} {} {} {}\n", b, b + 1, b + 2, b + 3));
    }
    std::fs::write(dir.path().join("q.obj"), obj).unwrap();
    let scene = "width = 3840\nheight = 2160\ncull = \"none\"\n[camera]\neye = [0, 0, 0]\ntarget = [0, 0, -1]\n[[model]]\npath = \"q.obj\"\nfit = false\n";
    std::fs::write(dir.path().join("q.toml"), scene).unwrap();
    let loaded = Loaded::from_path(&dir.path().join("q.toml")).unwrap();
    let world = World::new(&loaded, false);
    let mut g = c.benchmark_group("fill");
    g.throughput(Throughput::Elements(4 * 3840 * 2160));
    for threads in [1usize, 0] {
        let mut r = Renderer::new(threads);
        let label = if threads == 1 {
            "1t".to_string()
        } else {
            format!("{}t", rayon::current_num_threads())
        };
        g.bench_function(BenchmarkId::new("4quads@3840x2160", label), |b| {
            let mut frame = Frame::new(0, 0);
            b.iter(|| {
                r.render_into(&loaded.scene, &world, &Options::default(), &mut frame);
                black_box(frame.rgb.len())
            })
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(4));
    targets = floor, modes, million, fill
}
criterion_main!(benches);
