//! Helpers shared by the integration tests: scenes written to a temporary
//! folder, rendered through the library.
#![allow(clippy::unwrap_used, clippy::expect_used)]
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use scanline::render::{render_world_surfaces, Loaded, Options, Surface, World};
use scanline::{Frame, Stats};

/// A scene folder with some files in it.
pub struct SceneDir {
    pub dir: tempfile::TempDir,
}

impl SceneDir {
    pub fn new(files: &[(&str, &str)]) -> SceneDir {
        let dir = tempfile::tempdir().expect("temp dir");
        for (name, text) in files {
            std::fs::write(dir.path().join(name), text).expect("write");
        }
        SceneDir { dir }
    }

    pub fn path(&self, name: &str) -> PathBuf {
        self.dir.path().join(name)
    }

    pub fn load(&self, name: &str) -> Loaded {
        Loaded::from_path(&self.path(name)).expect("scene loads")
    }
}

/// Renders with options, returning the frame, stats and per-sample winners.
pub fn render_full(loaded: &Loaded, options: &Options) -> (Frame, Stats, Vec<Surface>) {
    let world = World::new(loaded, World::needs_vertex_normals(loaded.scene.shading));
    render_world_surfaces(&loaded.scene, &world, options, true)
}

pub fn render(loaded: &Loaded) -> Frame {
    render_full(loaded, &Options::default()).0
}

/// The repository's models folder.
pub fn models() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("models")
}

/// `../shared/models` beside the checkout, when it is there.
pub fn shared_models() -> Option<PathBuf> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/models");
    p.is_dir().then_some(p)
}

/// The 8-bit value of an f64 intensity by the contract.
pub fn byte(i: f64) -> u8 {
    (255.0 * i.clamp(0.0, 1.0) + 0.5).floor() as u8
}

/// The Phong model in f64, written out for the tests.
#[allow(clippy::too_many_arguments)]
pub fn phong64(
    p: [f64; 3],
    n: [f64; 3],
    eye: [f64; 3],
    light: [f64; 3],
    att: [f64; 3],
    ka: f64,
    kd: f64,
    ks: f64,
    shin: f64,
    ia: f64,
    is: f64,
) -> f64 {
    let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let norm = |a: [f64; 3]| {
        let l = dot(a, a).sqrt();
        [a[0] / l, a[1] / l, a[2] / l]
    };
    let n = norm(n);
    let to_l = sub(light, p);
    let d = dot(to_l, to_l).sqrt();
    let l = norm(to_l);
    let v = norm(sub(eye, p));
    let ndl = dot(n, l);
    let r = [
        2.0 * ndl * n[0] - l[0],
        2.0 * ndl * n[1] - l[1],
        2.0 * ndl * n[2] - l[2],
    ];
    let f_att = (1.0 / (att[0] + att[1] * d + att[2] * d * d)).min(1.0);
    let spec = if ndl > 0.0 {
        ks * dot(r, v).max(0.0).powf(shin)
    } else {
        0.0
    };
    ia * ka + f_att * is * (kd * ndl.max(0.0) + spec)
}
