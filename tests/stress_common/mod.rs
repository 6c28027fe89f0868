//! Scenes, meshes and the render-every-way check shared by the stress and
//! regression tests.
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)] // test helpers may panic

use std::path::Path;

use glam::Vec3;
use scanline::frame::Frame;
use scanline::mesh::{Corner, Mesh, Polygon};
use scanline::render::{render_world_surfaces, Loaded, Options, Stats, Surface, World};
use scanline::scene::{Camera, Cull, Light, LightKind, Material, ModelSpec, Scene, Shading};

// ---------------------------------------------------------------------------
// Scenes and meshes
// ---------------------------------------------------------------------------

/// Background of every stress scene: no channel is 0.
pub const BACKGROUND: Vec3 = Vec3::new(0.2, 0.4, 0.6);
/// Ambient of every stress scene; with Ka >= 0.5 every lit channel is at
/// least 0.1, byte 26.
pub const AMBIENT: Vec3 = Vec3::splat(0.2);
/// Lowest byte a covered sample can average to (see above), less one.
pub const FLOOR: u8 = 25;

/// The camera at the origin looking down -Z, 90 degrees: at view depth w a
/// point (x, y) lands at `px = (x / (w * aspect) + 1) / 2 * width`,
/// `py = (1 - y / w) / 2 * height`.
pub fn camera() -> Camera {
    Camera {
        eye: Vec3::ZERO,
        target: Vec3::NEG_Z,
        up: Vec3::Y,
        fov_y_deg: 90.0,
        near: 0.1,
        far: 100.0,
    }
}

/// The scene every test starts from: a white point light at the eye.
pub fn scene(width: u32, height: u32) -> Scene {
    Scene {
        width,
        height,
        background: BACKGROUND,
        ambient: AMBIENT,
        shading: Shading::Flat,
        cull: Cull::None,
        camera: camera(),
        lights: vec![point_light(Vec3::ZERO, [1.0, 0.0, 0.0])],
        ..Scene::default()
    }
}

pub fn point_light(at: Vec3, attenuation: [f32; 3]) -> Light {
    Light {
        kind: LightKind::Point(at),
        intensity: Vec3::ONE,
        attenuation,
    }
}

/// A model placed as its file says (no `fit`).
pub fn as_is() -> ModelSpec {
    let mut spec = ModelSpec::new("stress.obj");
    spec.fit = false;
    spec
}

pub fn mesh(obj: &str) -> Mesh {
    Mesh::parse(
        obj,
        Path::new("stress.obj"),
        &Material::MODEL_DEFAULT,
        &mut |_| Err("no MTL in stress scenes".into()),
    )
    .expect("a valid stress model")
}

/// OBJ text of polygons given by their corners (written exactly).
pub fn obj(polygons: &[&[Vec3]]) -> String {
    let mut out = String::new();
    let mut n = 0;
    for poly in polygons {
        for p in *poly {
            out += &format!("v {:?} {:?} {:?}\n", p.x, p.y, p.z);
        }
        out += "f";
        for k in 0..poly.len() {
            out += &format!(" {}", n + k + 1);
        }
        out += "\n";
        n += poly.len();
    }
    out
}

/// An axis-aligned rectangle in the plane z, counter-clockwise from +Z.
pub fn rect(x0: f32, y0: f32, x1: f32, y1: f32, z: f32) -> Vec<Vec3> {
    vec![
        Vec3::new(x0, y0, z),
        Vec3::new(x1, y0, z),
        Vec3::new(x1, y1, z),
        Vec3::new(x0, y1, z),
    ]
}

pub fn loaded(scene: Scene, models: Vec<(ModelSpec, Mesh)>) -> Loaded {
    let mut scene = scene;
    let (specs, meshes): (Vec<_>, Vec<_>) = models.into_iter().unzip();
    scene.models = specs;
    Loaded {
        scene,
        meshes,
        warnings: Vec::new(),
    }
}

pub fn one_model(scene: Scene, m: Mesh) -> Loaded {
    loaded(scene, vec![(as_is(), m)])
}

/// The unit cube [-1, 1]^3, each face an n x n grid of quads, outward and
/// closed: every position is made from integer lattice coordinates by one
/// formula, so a vertex shared by faces has the same bits in each.
pub fn tessellated_cube(n: i32) -> Mesh {
    // (origin, u, v) per face in lattice steps, with u x v outward.
    type L = [i32; 3];
    let faces: [(L, L, L); 6] = [
        ([0, 0, n], [1, 0, 0], [0, 1, 0]),  // +Z
        ([n, 0, 0], [-1, 0, 0], [0, 1, 0]), // -Z
        ([n, 0, n], [0, 0, -1], [0, 1, 0]), // +X
        ([0, 0, 0], [0, 0, 1], [0, 1, 0]),  // -X
        ([0, n, n], [1, 0, 0], [0, 0, -1]), // +Y
        ([0, 0, 0], [1, 0, 0], [0, 0, 1]),  // -Y
    ];
    let coord = |k: i32| (2.0 * f64::from(k) / f64::from(n) - 1.0) as f32;
    let mut positions = Vec::new();
    let mut corners = Vec::new();
    let mut polygons = Vec::new();
    let side = u32::try_from(n + 1).expect("fits");
    for (o, u, v) in faces {
        let base = u32::try_from(positions.len()).expect("fits");
        for j in 0..=n {
            for i in 0..=n {
                let k = [0, 1, 2].map(|a| coord(o[a] + i * u[a] + j * v[a]));
                positions.push(Vec3::from(k));
            }
        }
        let m = u32::try_from(n).expect("fits");
        for j in 0..m {
            for i in 0..m {
                let first = u32::try_from(corners.len()).expect("fits");
                for (di, dj) in [(0, 0), (1, 0), (1, 1), (0, 1)] {
                    corners.push(Corner {
                        position: base + (j + dj) * side + i + di,
                        normal: None,
                    });
                }
                polygons.push(Polygon {
                    first,
                    count: 4,
                    material: 0,
                    line: 0,
                });
            }
        }
    }
    Mesh {
        path: "cube.obj".into(),
        positions,
        normals: Vec::new(),
        corners,
        polygons,
        materials: vec![Material::MODEL_DEFAULT],
        warnings: Vec::new(),
    }
}

// ---------------------------------------------------------------------------
// Rendering every way
// ---------------------------------------------------------------------------

/// What a render gives.
pub struct Run {
    pub frame: Frame,
    /// Counters with every shortcut off.
    pub stats: Stats,
    /// Counters with the default options (culling on).
    pub fast_stats: Stats,
    /// What won every sample.
    pub surfaces: Vec<Surface>,
}

impl Run {
    /// Whether the centre sample of pixel (i, j) is covered (samples = 1).
    pub fn covered(&self, width: u32, i: u32, j: u32) -> bool {
        self.surfaces[(j * width + i) as usize] != Surface::Background
    }

    pub fn covered_count(&self) -> usize {
        self.surfaces
            .iter()
            .filter(|s| **s != Surface::Background)
            .count()
    }
}

/// Renders with every shortcut off, then at 1, 2 and 7 threads with bands
/// of 1, 16 and all rows (shortcuts on), and once with the defaults;
/// demands identical bytes and winners; scans the frame for values no
/// finite shading makes (below [`FLOOR`] and not background).
pub fn render_checked(l: &Loaded) -> Run {
    render_checked_with_floor(l, FLOOR)
}

pub fn render_checked_with_floor(l: &Loaded, floor: u8) -> Run {
    let world = World::new(l, World::needs_vertex_normals(l.scene.shading));
    let (frame, stats, surfaces) =
        render_world_surfaces(&l.scene, &world, &Options::NO_SHORTCUTS, true);
    // Without the winners asked for, the frame takes every shortcut that
    // needs them not (the direct flat path, clearing only what the models
    // can reach): the same bytes.
    let (fast_frame, fast_stats, _) =
        render_world_surfaces(&l.scene, &world, &Options::default(), false);
    assert!(
        fast_frame == frame,
        "the default options without winners changed the image ({} bytes differ)",
        fast_frame
            .rgb
            .iter()
            .zip(&frame.rgb)
            .filter(|(a, b)| a != b)
            .count()
    );
    let mut layouts = vec![Options::default()];
    for threads in [1, 2, 7] {
        for band_rows in [1, 16, u32::MAX] {
            layouts.push(Options {
                threads,
                band_rows,
                ..Options::default()
            });
        }
    }
    for options in &layouts {
        let (f, _, s) = render_world_surfaces(&l.scene, &world, options, true);
        assert!(
            f == frame,
            "{options:?} changed the image ({} bytes differ)",
            f.rgb.iter().zip(&frame.rgb).filter(|(a, b)| a != b).count()
        );
        assert!(s == surfaces, "{options:?} changed the winners");
    }
    assert_defined(&frame, l.scene.background, floor);
    Run {
        frame,
        stats,
        fast_stats,
        surfaces,
    }
}

pub fn byte(i: f64) -> u8 {
    let v = (255.0 * i.clamp(0.0, 1.0) + 0.5).floor();
    v as u8
}

pub fn bytes(c: Vec3) -> [u8; 3] {
    [
        byte(f64::from(c.x)),
        byte(f64::from(c.y)),
        byte(f64::from(c.z)),
    ]
}

/// Every pixel is the background or has every channel at least `floor`.
pub fn assert_defined(frame: &Frame, background: Vec3, floor: u8) {
    let bg = bytes(background);
    for j in 0..frame.height {
        for i in 0..frame.width {
            let p = frame.pixel(i, j);
            assert!(
                p == bg || p.iter().all(|&c| c >= floor),
                "pixel ({i}, {j}) = {p:?}: neither background {bg:?} nor lit (>= {floor})"
            );
        }
    }
}

/// The expected byte of `I` computed in f64 from the contract's formula,
/// checked to sit clear of a rounding boundary (so f32 shading must agree).
pub fn expect_byte(i: f64) -> u8 {
    let scaled = 255.0 * i.clamp(0.0, 1.0) + 0.5;
    let frac = scaled - scaled.floor();
    assert!(
        i >= 1.0 || (0.01..0.99).contains(&frac),
        "test constants too close to a rounding boundary: {i}"
    );
    byte(i)
}

pub fn material(ka: f32, kd: f32, ks: f32, shininess: f32) -> Material {
    Material {
        ka: Vec3::splat(ka),
        kd: Vec3::splat(kd),
        ks: Vec3::splat(ks),
        shininess,
    }
}

/// A model (placed as is) whose faces have material `m`: the scene's
/// `material` and the mesh's slot 0, as loading would make it.
pub fn lit(m: Material, mesh: Mesh) -> (ModelSpec, Mesh) {
    let mut spec = as_is();
    spec.material = m;
    let mut mesh = mesh;
    mesh.materials[0] = m;
    (spec, mesh)
}

/// A head-on quad at depth `d` (centroid straight ahead) with material `m`,
/// lit by `lights`, rendered flat; returns the byte at the centre pixel.
pub fn head_on(d: f32, m: Material, lights: Vec<Light>, shading: Shading) -> Run {
    let mut s = scene(32, 24);
    s.lights = lights;
    s.shading = shading;
    s.camera.near = 0.1 * d;
    s.camera.far = 10.0 * d;
    let quad = mesh(&obj(&[&rect(-4.0 * d, -3.0 * d, 4.0 * d, 3.0 * d, -d)]));
    render_checked(&loaded(s, vec![lit(m, quad)]))
}
