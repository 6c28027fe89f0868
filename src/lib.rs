//! scanline: an exact CPU scanline rasterizer. Wavefront OBJ models in,
//! Phong-lit PNG images (or a live window) out, by the contract in
//! `docs/scene.md`.
//!
//! ```text
//! scene file / .obj
//!   -> scene.rs      Scene: validated settings, camera, lights, models, spheres
//!   -> mesh.rs       Mesh: positions, normals, polygons kept whole, materials
//!   -> transform.rs  world_from_model (T*R*S*F), normal matrix, view_from_world, clip_from_view
//!   -> prepare.rs    WorldFace (normal, centroid, material), triangulation, vertex normals, cull facts
//!   -> clip.rs       ClipVertex: near/far + guard-band clipping in homogeneous space
//!   -> raster/       84-byte Setup once a triangle; exact coverage (top-left rule); z-buffer
//!        fixed.rs    sub-pixel newtype, snapping, exact integer division
//!        plane.rs    a*x + b*y + c planes, perspective-correct interpolation
//!        span.rs     the hot loops (wide SIMD): small triangles as 4/8-lane blocks of
//!                    32-bit edge functions, the rest by exact spans; then shading of winners
//!        wide8.rs    the span and small-row depth loops on eight AVX2 lanes (run-time
//!                    detected; the crate's one `unsafe`, tested against its safe twins)
//!   -> light.rs      phong(): the SCENE.md equation
//!   -> explain.rs    the equation term by term: one pixel's trace, term images
//!   -> sphere.rs     analytic spheres: screen bounds, ray-sphere per sample
//!   -> render.rs     one frame: a Renderer reusing its buffers; vertices, then setups in
//!                    parallel chunks binned by band, then bands in parallel; shaders
//!   -> frame.rs      Frame: 8-bit RGB, row 0 on top
//!   -> output.rs     PNG via image
//!   -> view.rs       the preview's headless core: key map, orbit camera, view state
//!   -> window.rs     the minifb preview window and its overlay (`window` feature)
//! reference/         the exact oracle: f64, brute force per sample, from SCENE.md alone
//! tradeoff.rs        run time against error: every setting timed and measured against the reference
//! gen.rs             the generators of the bundled models/
//! cli.rs             argument parsing (pure, testable); main.rs prints errors
//! error.rs           one Error enum whose messages name the file, line, key or flag
//! ```
//!
//! | stage | module | SCENE.md section |
//! | --- | --- | --- |
//! | scene | [`scene`] | Scene file (TOML) |
//! | mesh | [`mesh`] | Normals (non-finite numbers), Lighting (MTL) |
//! | transforms | [`transform`] | Placement; Camera and pixels |
//! | world faces | [`prepare`] | Normals |
//! | clipping | [`clip`] | Camera and pixels; Coverage and depth |
//! | rasterizer | [`raster`] | Coverage and depth |
//! | lighting | [`light`] | Lighting |
//! | explaining the lighting | [`explain`] | Lighting; Where P and N come from |
//! | spheres | [`sphere`] | Scene file; Normals |
//! | frame | [`render`](mod@render), [`frame`](mod@frame), [`output`] | every section; Exactness of every shortcut |
//! | preview | [`view`], `window` | Camera and pixels (valid cameras) |
//! | reference | [`reference`](mod@reference) | every section, independently of the stages above |
//! | run time against error | [`tradeoff`] | Coverage and depth (samples); Lighting (8-bit values) |

/// `print!` to stdout that ignores a write error: `print!` panics when
/// stdout is a closed pipe (`scanline explain ... | head -1`).
macro_rules! stdout {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = write!(std::io::stdout().lock(), $($t)*);
    }};
}

/// `println!` that ignores a write error, as [`stdout!`].
macro_rules! stdoutln {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout().lock(), $($t)*);
    }};
}

/// `eprint!` that ignores a write error: `eprint!` panics when stderr is a
/// closed pipe (`scanline render ... 2>&1 | true`).
macro_rules! stderr {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = write!(std::io::stderr().lock(), $($t)*);
    }};
}

/// `eprintln!` that ignores a write error, as [`stderr!`].
macro_rules! stderrln {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr().lock(), $($t)*);
    }};
}

pub mod cli;
pub mod clip;
pub mod error;
pub mod explain;
pub mod frame;
pub mod gen;
pub mod light;
pub mod mesh;
pub mod output;
pub mod prepare;
pub mod raster;
pub mod reference;
pub mod render;
pub mod scene;
pub mod sphere;
pub mod tradeoff;
pub mod transform;
pub mod view;
#[cfg(feature = "window")]
pub mod window;

pub use error::{Error, Result};
pub use frame::Frame;
pub use render::{render, Loaded, Options, Stats};
pub use scene::Scene;
