//! Times `World::new` (model placement) on a generated UV sphere of about
//! N triangles, with and without vertex normals.
//!
//! `cargo run --release --example place_time -- [TRIANGLES]`
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;
use std::time::Instant;

use scanline::gen::uv_sphere_mesh;
use scanline::render::{Loaded, World};
use scanline::scene::{Material, ModelSpec, Scene};

fn main() {
    let n: u64 = std::env::args()
        .nth(1)
        .map_or(1_000_000, |s| s.parse().unwrap());
    // A UV sphere of s slices and s / 2 bands has about s * s triangles.
    let s = ((n as f64).sqrt().round() as u32).max(4);
    let mesh = uv_sphere_mesh(s, s / 2, &Material::MODEL_DEFAULT).unwrap();
    let loaded = Loaded {
        scene: Scene {
            source: PathBuf::from("uv-sphere"),
            models: vec![ModelSpec::new(mesh.path.clone())],
            ..Scene::default()
        },
        meshes: vec![mesh],
        warnings: Vec::new(),
    };
    for normals in [false, true] {
        let t = Instant::now();
        let world = World::new(&loaded, normals);
        println!(
            "{} triangles, vertex normals {normals}: World::new {:.0} ms",
            world.models[0].triangles.len(),
            t.elapsed().as_secs_f64() * 1e3
        );
    }
}
