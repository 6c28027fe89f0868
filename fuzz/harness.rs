//! The fuzz harness shared by the cargo-fuzz targets (`fuzz/fuzz_targets/`)
//! and the stable-toolchain fuzzer (`examples/fuzz.rs`): each function takes
//! arbitrary bytes and panics only on a bug.
//!
//! Each returns a short description of what happened (an error message
//! with its numbers and quoted tokens taken out, or the shape of what
//! loaded or rendered), which the stable fuzzer uses as its cheap stand-in
//! for coverage.
//!
//! - [`obj`]: the bytes are OBJ text (and, after the first NUL byte, the
//!   text of every MTL file it names). A loader error must be one line that
//!   names the file; a loaded mesh must be internally consistent and must
//!   place and render without a panic.
//! - [`raster`]: the bytes choose a small scene (camera, lights, materials,
//!   a mesh of arbitrary finite coordinates, spheres); every valid one must
//!   render without a panic and give the same bytes with every shortcut on
//!   and off and in one band or many (SCENE.md "Exactness of every
//!   shortcut").

use std::path::Path;

use glam::Vec3;
use scanline::mesh::{Corner, Mesh, Polygon};
use scanline::render::{render, Loaded, Options};
use scanline::scene::{
    Camera, Cull, Light, LightKind, Material, ModelSpec, Scene, Shading, Sphere,
};

/// Largest mesh the OBJ harness renders (bigger ones are only parsed and
/// placed), so that an execution stays fast.
const RENDER_CORNERS: usize = 4096;

/// An error message or warning reduced to its plain words (no numbers,
/// no `quoted` tokens, no names), so that messages of one kind compare
/// equal.
fn shape(message: &str) -> String {
    let message = message.split('(').next().unwrap_or("");
    message
        .split_whitespace()
        .map(|w| w.trim_matches(|c: char| ",:;.".contains(c)))
        .filter(|w| w.len() > 1 && w.bytes().all(|b| b.is_ascii_lowercase()))
        .collect::<Vec<_>>()
        .join(" ")
}

/// 0, 1, 2-3, 4-7, ...: the bucket of a count.
fn bucket(n: u64) -> u32 {
    64 - n.leading_zeros()
}

/// Loads OBJ (and MTL) text; renders what loads.
pub fn obj(data: &[u8]) -> String {
    let (obj_bytes, mtl_bytes) = match data.iter().position(|&b| b == 0) {
        Some(i) => (&data[..i], Some(&data[i + 1..])),
        None => (data, None),
    };
    let text = String::from_utf8_lossy(obj_bytes);
    let mtl = mtl_bytes.map(|b| String::from_utf8_lossy(b).into_owned());
    let path = Path::new("fuzz.obj");
    let result = Mesh::parse(&text, path, &Material::MODEL_DEFAULT, &mut |_name| {
        mtl.clone().ok_or_else(|| "no such file".to_string())
    });
    let mesh = match result {
        Err(e) => {
            let message = e.to_string();
            assert!(!message.contains('\n'), "multi-line error: {message:?}");
            assert!(
                message.starts_with("fuzz.obj") || message.contains(".mtl") || mtl.is_some(),
                "the error does not name the file: {message:?}"
            );
            return shape(&message);
        }
        Ok(mesh) => mesh,
    };
    check_mesh(&mesh);
    let outcome = format!(
        "ok polygons {} normals {} materials {} warnings {:?}",
        bucket(mesh.polygons.len() as u64),
        bucket(mesh.normals.len() as u64),
        mesh.materials.len().min(4),
        mesh.warnings
            .iter()
            .map(|w| shape(&w.0))
            .collect::<std::collections::BTreeSet<_>>()
    );
    let shading = Shading::ALL[text.len() % 4];
    let scene = Scene {
        width: 24,
        height: 16,
        shading,
        models: vec![ModelSpec::new(path)],
        ..Scene::default()
    };
    let loaded = Loaded {
        scene,
        meshes: vec![mesh],
        warnings: Vec::new(),
    };
    if loaded.meshes[0].corners.len() <= RENDER_CORNERS {
        let _ = render(&loaded, &Options::default());
    } else {
        let _ = scanline::render::World::new(&loaded, true);
    }
    outcome
}

/// What a loaded mesh promises its users.
fn check_mesh(mesh: &Mesh) {
    assert!(!mesh.polygons.is_empty(), "a mesh without faces loaded");
    for p in &mesh.positions {
        assert!(p.is_finite(), "non-finite position {p}");
    }
    for n in &mesh.normals {
        assert!(n.is_finite(), "non-finite normal {n}");
    }
    for poly in &mesh.polygons {
        assert!(poly.count >= 3, "a polygon of {} corners", poly.count);
        assert!((poly.material as usize) < mesh.materials.len());
        for c in mesh.corners_of(poly) {
            assert!((c.position as usize) < mesh.positions.len());
            if let Some(n) = c.normal {
                assert!((n as usize) < mesh.normals.len());
            }
        }
    }
    for m in &mesh.materials {
        for v in [m.ka, m.kd, m.ks] {
            assert!(v.is_finite() && v.min_element() >= 0.0, "material {m:?}");
        }
        assert!(m.shininess.is_finite() && m.shininess >= 0.0);
    }
    for w in &mesh.warnings {
        assert!(!w.0.contains('\n'), "multi-line warning {w}");
    }
}

/// Reads values out of the fuzzer's bytes; zeros once they run out.
struct Bytes<'a> {
    data: &'a [u8],
    at: usize,
}

impl Bytes<'_> {
    fn u8(&mut self) -> u8 {
        let b = self.data.get(self.at).copied().unwrap_or(0);
        self.at += 1;
        b
    }

    fn u16(&mut self) -> u16 {
        u16::from(self.u8()) | (u16::from(self.u8()) << 8)
    }

    fn u32(&mut self) -> u32 {
        u32::from(self.u16()) | (u32::from(self.u16()) << 16)
    }

    /// A finite number: small integers and fractions, raw bit patterns and
    /// the magnitudes that break things.
    fn f32(&mut self) -> f32 {
        const SPECIAL: [f32; 16] = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.5,
            1e-30,
            -1e-30,
            1e30,
            -1e30,
            1e7,
            f32::MAX,
            f32::MIN,
            f32::MIN_POSITIVE,
            1e-7,
            16384.0,
            65536.0,
        ];
        match self.u8() % 4 {
            0 => f32::from(self.u8() as i8) / 8.0,
            1 => {
                let x = f32::from_bits(self.u32());
                if x.is_finite() {
                    x
                } else {
                    0.0
                }
            }
            2 => SPECIAL[usize::from(self.u8() % 16)],
            _ => f32::from(self.u16()) / 256.0 - 128.0,
        }
    }

    fn vec3(&mut self) -> Vec3 {
        Vec3::new(self.f32(), self.f32(), self.f32())
    }

    fn unit(&mut self) -> f32 {
        f32::from(self.u8()) / 255.0
    }

    fn colour(&mut self) -> Vec3 {
        Vec3::new(self.unit(), self.unit(), self.unit())
    }

    fn material(&mut self) -> Material {
        Material {
            ka: self.colour(),
            kd: self.colour(),
            ks: self.colour(),
            shininess: self.f32().abs(),
        }
    }
}

/// Builds a small scene from the bytes and renders it three ways.
pub fn raster(data: &[u8]) -> String {
    let loaded = match raster_scene(data) {
        Ok(l) => l,
        Err(message) => return message,
    };
    if std::env::var_os("FUZZ_DEBUG").is_some() {
        eprintln!("{loaded:#?}");
    }
    // Every shortcut on, every shortcut off, one-row bands: same bytes.
    let (fast, stats) = render(&loaded, &Options::default());
    let (slow, _) = render(&loaded, &Options::NO_SHORTCUTS);
    assert!(fast == slow, "shortcuts changed the image");
    let banded = Options {
        threads: 1,
        band_rows: 1,
        ..Options::default()
    };
    let (rows, _) = render(&loaded, &banded);
    assert!(fast == rows, "one-row bands changed the image");
    let s = &loaded.scene;
    format!(
        "{:?} {:?} lights {} spheres {} culled {} clipped {} drawn {} written {}",
        s.shading,
        s.cull,
        s.lights.len().min(1),
        s.spheres.len().min(1),
        stats.culled.min(1),
        stats.clipped.min(1),
        bucket(stats.drawn).min(3),
        bucket(stats.samples_written).min(6),
    )
}

/// The scene the bytes choose, or why they choose none (an invalid camera).
pub fn raster_scene(data: &[u8]) -> Result<Loaded, String> {
    let mut b = Bytes { data, at: 0 };
    let mut scene = Scene {
        width: 1 + u32::from(b.u8() % 40),
        height: 1 + u32::from(b.u8() % 30),
        samples: 1 + u32::from(b.u8() % 3),
        shading: Shading::ALL[usize::from(b.u8() % 4)],
        cull: Cull::ALL[usize::from(b.u8() % 3)],
        background: b.colour(),
        ambient: b.colour(),
        ..Scene::default()
    };
    let flags = b.u8();
    let mut camera = Camera::default();
    if flags & 1 != 0 {
        camera.eye = b.vec3();
    }
    if flags & 2 != 0 {
        camera.target = b.vec3();
    }
    if flags & 4 != 0 {
        camera.up = b.vec3();
    }
    if flags & 8 != 0 {
        camera.fov_y_deg = match b.u8() % 4 {
            0 => 0.01,
            1 => 179.9,
            _ => 1.0 + f32::from(b.u8()) * (178.0 / 255.0),
        };
    }
    if flags & 16 != 0 {
        camera.near = b.f32().abs();
        camera.far = camera.near * (1.0 + b.f32().abs());
    }
    scene.camera = camera;
    if let Err(e) = scene.validate() {
        let message = e.to_string();
        assert!(!message.contains('\n'), "multi-line error: {message:?}");
        return Err(shape(&message));
    }
    // Lights: none, or up to three of either kind.
    scene.lights = (0..b.u8() % 4)
        .map(|_| {
            let kind = if b.u8() % 2 == 0 {
                LightKind::Point(b.vec3())
            } else {
                let d = b.vec3();
                LightKind::Directional(if d == Vec3::ZERO || !d.normalize().is_finite() {
                    Vec3::NEG_Y
                } else {
                    d
                })
            };
            let intensity = b.vec3().abs();
            let mut attenuation = b.vec3().abs().to_array();
            if attenuation == [0.0; 3] {
                attenuation[0] = 1.0;
            }
            Light {
                kind,
                intensity,
                attenuation,
            }
        })
        .collect();
    // One mesh of arbitrary finite coordinates.
    let n_positions = 3 + usize::from(b.u8() % 10);
    let positions: Vec<Vec3> = (0..n_positions).map(|_| b.vec3()).collect();
    let n_normals = usize::from(b.u8() % 4);
    let normals: Vec<Vec3> = (0..n_normals).map(|_| b.vec3()).collect();
    let mut corners = Vec::new();
    let mut polygons = Vec::new();
    for _ in 0..1 + b.u8() % 8 {
        let count = 3 + u32::from(b.u8() % 3);
        let first = u32::try_from(corners.len()).unwrap_or(0);
        for _ in 0..count {
            let position = u32::from(b.u8()) % u32::try_from(n_positions).unwrap_or(1);
            let n = b.u8();
            let normal = (n_normals > 0 && n % 2 == 1)
                .then(|| u32::from(n / 2) % u32::try_from(n_normals).unwrap_or(1));
            corners.push(Corner { position, normal });
        }
        polygons.push(Polygon {
            first,
            count,
            material: u32::from(b.u8() % 2),
            line: 1,
        });
    }
    let mut spec = ModelSpec::new("fuzz.obj");
    spec.fit = b.u8() % 2 == 0;
    let scale = b.vec3();
    if scale.x != 0.0 && scale.y != 0.0 && scale.z != 0.0 {
        spec.scale = scale;
    }
    if b.u8() % 2 == 1 {
        spec.rotate_deg = b.vec3();
        spec.translate = b.vec3();
    }
    spec.crease_deg = f32::from(b.u8()) * (180.0 / 255.0);
    spec.material = b.material();
    let materials = vec![spec.material, b.material()];
    scene.models = vec![spec];
    scene.spheres = (0..b.u8() % 3)
        .map(|_| Sphere {
            center: b.vec3(),
            radius: b.f32().abs().max(1e-3),
            material: b.material(),
        })
        .collect();
    let mesh = Mesh {
        path: "fuzz.obj".into(),
        positions,
        normals,
        corners,
        polygons,
        materials,
        warnings: Vec::new(),
    };
    let loaded = Loaded {
        scene,
        meshes: vec![mesh],
        warnings: Vec::new(),
    };
    Ok(loaded)
}
