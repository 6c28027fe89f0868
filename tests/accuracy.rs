//! Accuracy: the fast renderer against the exact reference
//! (`scanline::reference`), sample by sample and pixel by pixel, on every
//! generated model in `models/`, every shared model in `../shared/models`
//! (when that folder exists), all four shading modes, three cameras
//! (default, a close-up cut by the near plane, a grazing view), 1 and 2 x 2
//! samples, and scenes with spheres.
//!
//! What must hold, for every case:
//!
//! 1. Zero surface mismatches away from ties: a sample whose winning
//!    surface differs between the two renderers fails unless the
//!    reference's margins say it is a genuine tie, i.e. unless
//!    `edge_margin_px <= EDGE_EPS_PX` (1e-3 pixel: the sample centre is
//!    that close to a deciding edge line or sphere outline) or
//!    `depth_margin <= DEPTH_EPS` (1e-4: the two nearest depths are that
//!    close, relatively).
//! 2. Every channel of every pixel within 1 step of 255 of the reference,
//!    except pixels holding a tie sample of (1) (two different surfaces
//!    legitimately shown there); those are counted and reported.
//! 3. At least 99.9 % of pixels exactly equal.
//!
//! Each failure prints the case, pixel, sample, both surfaces, the margins
//! and both pixel values. Run with `--nocapture` to see a line of counts
//! per case (tie samples, pixels off by one, max difference, share exact).

use std::path::{Path, PathBuf};

use glam::Vec3;
use scanline::mesh::Mesh;
use scanline::prepare::FaceId;
use scanline::reference::{self, RefSurface};
use scanline::render::{render_world_surfaces, Loaded, Options, Surface, World};
use scanline::scene::{
    Camera, Cull, Light, LightKind, Material, ModelSpec, Scene, Shading, Sphere,
};

/// A sample within this many pixels of a deciding edge may be covered
/// differently.
const EDGE_EPS_PX: f64 = 1e-3;
/// Two depths this close (relatively) may be ordered differently.
const DEPTH_EPS: f64 = 1e-4;
/// Share of pixels that must be exactly equal.
const MIN_EXACT: f64 = 0.999;
/// Failures printed per case.
const SHOWN: usize = 12;

fn manifest() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The counts of one comparison.
#[derive(Debug, Default, Clone, Copy)]
struct Counts {
    samples: usize,
    ties: usize,
    pixels: usize,
    exact: usize,
    tie_pixels: usize,
    max_diff: u8,
    max_diff_untied: u8,
}

fn same(fast: Surface, reference: RefSurface) -> bool {
    match (fast, reference) {
        (Surface::Background, RefSurface::Background) => true,
        (Surface::Face(FaceId { model, face }), RefSurface::Face { model: m, face: f }) => {
            model == m && face == f
        }
        (Surface::Sphere(a), RefSurface::Sphere(b)) => a == b,
        _ => false,
    }
}

/// Renders `scene` both ways and checks the three rules; returns the
/// counts and the failures.
fn compare(label: &str, scene: &Scene, world: &World, meshes: &[Mesh]) -> (Counts, Vec<String>) {
    let (frame, _, surfaces) = render_world_surfaces(scene, world, &Options::default(), true);
    let reference = reference::render(scene, meshes);
    let (w, h, s) = (
        scene.width as usize,
        scene.height as usize,
        scene.samples as usize,
    );
    let cols = w * s;
    assert_eq!(surfaces.len(), w * h * s * s, "{label}: fast surfaces");
    assert_eq!(reference.samples_info.len(), w * h * s * s, "{label}");
    let mut counts = Counts {
        samples: surfaces.len(),
        pixels: w * h,
        ..Counts::default()
    };
    let mut failures = Vec::new();
    let mut tie_pixel = vec![false; w * h];
    let mut ties_shown = Vec::new();
    let value = |rgb: &[u8], i: usize, j: usize| {
        let o = (j * w + i) * 3;
        [rgb[o], rgb[o + 1], rgb[o + 2]]
    };
    for (idx, (&fast, info)) in surfaces.iter().zip(&reference.samples_info).enumerate() {
        if same(fast, info.surface) {
            continue;
        }
        let (c, r) = (idx % cols, idx / cols);
        let (i, j) = (c / s, r / s);
        if info.edge_margin_px <= EDGE_EPS_PX || info.depth_margin <= DEPTH_EPS {
            counts.ties += 1;
            tie_pixel[j * w + i] = true;
            if ties_shown.len() < 3 {
                ties_shown.push(format!(
                    "    tie at pixel ({i}, {j}) sample ({c}, {r}): fast {fast:?}, reference {:?}, \
                     edge margin {:.2e} px, depth margin {:.2e}",
                    info.surface, info.edge_margin_px, info.depth_margin
                ));
            }
            continue;
        }
        failures.push(format!(
            "{label}: pixel ({i}, {j}) sample ({c}, {r}): fast {fast:?}, reference {:?}; \
             edge margin {:.3e} px, depth margin {:.3e}, reference depth {:.6}; \
             fast {:?} vs reference {:?}",
            info.surface,
            info.edge_margin_px,
            info.depth_margin,
            info.depth,
            value(&frame.rgb, i, j),
            value(&reference.rgb, i, j),
        ));
    }
    for j in 0..h {
        for i in 0..w {
            let (a, b) = (value(&frame.rgb, i, j), value(&reference.rgb, i, j));
            let diff = (0..3).map(|k| a[k].abs_diff(b[k])).max().unwrap_or(0);
            counts.max_diff = counts.max_diff.max(diff);
            counts.exact += usize::from(diff == 0);
            if tie_pixel[j * w + i] {
                counts.tie_pixels += 1;
                continue;
            }
            counts.max_diff_untied = counts.max_diff_untied.max(diff);
            if diff > 1 {
                let k = j * w + i;
                failures.push(format!(
                    "{label}: pixel ({i}, {j}): fast {a:?} vs reference {b:?} (intensity {:?}); \
                     its samples' margins: {}",
                    reference.intensity[k],
                    (0..s * s)
                        .map(|q| {
                            let info =
                                &reference.samples_info[(j * s + q / s) * cols + i * s + q % s];
                            format!(
                                "{:?} edge {:.2e} depth {:.2e}",
                                info.surface, info.edge_margin_px, info.depth_margin
                            )
                        })
                        .collect::<Vec<_>>()
                        .join("; ")
                ));
            }
        }
    }
    let share = counts.exact as f64 / counts.pixels as f64;
    if share < MIN_EXACT {
        failures.push(format!(
            "{label}: only {:.3} % of pixels exactly equal ({} of {}), want {} %",
            share * 100.0,
            counts.exact,
            counts.pixels,
            MIN_EXACT * 100.0
        ));
    }
    eprintln!(
        "{label}: {} tie samples of {} ({} pixels), max diff {} ({} away from ties), {:.3} % exact",
        counts.ties,
        counts.samples,
        counts.tie_pixels,
        counts.max_diff,
        counts.max_diff_untied,
        share * 100.0
    );
    for t in ties_shown {
        eprintln!("{t}");
    }
    (counts, failures)
}

/// The cameras every model is seen from: the default, a close-up whose
/// near plane cuts into the model, and a low grazing view.
fn cameras() -> [(&'static str, Camera); 3] {
    [
        ("default", Camera::default()),
        (
            "close-up",
            Camera {
                eye: Vec3::new(0.35, 0.25, 1.1),
                target: Vec3::new(0.0, 0.0, 0.0),
                near: 0.5,
                fov_y_deg: 60.0,
                ..Camera::default()
            },
        ),
        (
            "grazing",
            Camera {
                eye: Vec3::new(3.5, 0.02, 0.3),
                target: Vec3::new(0.0, 0.0, 0.0),
                fov_y_deg: 35.0,
                ..Camera::default()
            },
        ),
    ]
}

/// Sample counts and image sizes of every case; the last (3 x 3 samples,
/// whose sample positions are not exact in binary) only from the first
/// camera.
const SIZES: [(u32, u32, u32); 3] = [(1, 200, 150), (2, 160, 120), (3, 120, 90)];

/// Every mode, camera and sample count of `loaded`'s scene (and, from the
/// first camera, `cull = "back"` and `"none"` as well as the scene's own);
/// panics with every failure.
fn check_loaded(name: &str, loaded: &Loaded, cameras: &[(&str, Camera)]) {
    let worlds = [World::new(loaded, false), World::new(loaded, true)];
    let mut failures = Vec::new();
    for (k, (camera_name, camera)) in cameras.iter().enumerate() {
        for shading in Shading::ALL {
            for (samples, width, height) in SIZES.into_iter().take(if k == 0 { 3 } else { 2 }) {
                let culls: &[Cull] = if k == 0 && samples == 1 {
                    &[loaded.scene.cull, Cull::Back, Cull::None]
                } else {
                    &[loaded.scene.cull]
                };
                for &cull in culls {
                    let scene = Scene {
                        width,
                        height,
                        samples,
                        shading,
                        cull,
                        camera: *camera,
                        ..loaded.scene.clone()
                    };
                    let world = &worlds[usize::from(World::needs_vertex_normals(shading))];
                    let label = format!(
                        "{name} {camera_name} {} cull={} s={samples} {width}x{height}",
                        shading.name(),
                        cull.name()
                    );
                    let (_, f) = compare(&label, &scene, world, &loaded.meshes);
                    failures.extend(f.into_iter().take(SHOWN));
                }
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

fn check_model(path: &Path) {
    let loaded = Loaded::from_path(path).unwrap_or_else(|e| panic!("{e}"));
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    check_loaded(&name, &loaded, &cameras());
}

fn shared(rel: &str) -> Option<PathBuf> {
    let path = manifest().join("../shared/models").join(rel);
    if path.exists() {
        Some(path)
    } else {
        eprintln!("{} is not here: skipped", path.display());
        None
    }
}

macro_rules! generated {
    ($($test:ident => $file:literal),* $(,)?) => {$(
        #[test]
        fn $test() {
            check_model(&manifest().join("models").join($file));
        }
    )*};
}

macro_rules! shared {
    ($($test:ident => $file:literal),* $(,)?) => {$(
        #[test]
        fn $test() {
            if let Some(path) = shared($file) {
                check_model(&path);
            }
        }
    )*};
}

generated! {
    generated_cube => "cube.obj",
    generated_icosphere => "icosphere.obj",
    generated_torus => "torus.obj",
    generated_concave => "concave.obj",
    generated_menger => "menger.obj",
    generated_default => "default.obj",
}

shared! {
    shared_bunny => "stanford-bunny.obj",
    shared_teapot => "teapot.obj",
    shared_suzanne => "suzanne.obj",
    shared_spot => "spot.obj",
    shared_cow => "cow.obj",
    shared_fandisk => "fandisk.obj",
    shared_cornell_box => "cornell_box/cornell_box.obj",
}

/// A scene of the given models and spheres, loaded.
fn scene_of(models: &[ModelSpec], spheres: Vec<Sphere>) -> Loaded {
    let scene = Scene {
        models: models.to_vec(),
        spheres,
        lights: vec![
            Light::default(),
            Light {
                kind: LightKind::Directional(Vec3::new(1.0, -0.5, -1.0)),
                intensity: Vec3::new(0.3, 0.3, 0.4),
                attenuation: [1.0, 0.0, 0.0],
            },
        ],
        ..Scene::default()
    };
    Loaded::new(scene).unwrap_or_else(|e| panic!("{e}"))
}

fn generated_spec(file: &str) -> ModelSpec {
    ModelSpec::new(manifest().join("models").join(file))
}

#[test]
fn spheres_intersecting_a_mesh() {
    // The torus tube (major radius 0.74 after fitting) pierced by a sphere.
    let loaded = scene_of(
        &[generated_spec("torus.obj")],
        vec![
            Sphere {
                center: Vec3::new(0.74, 0.0, 0.0),
                radius: 0.3,
                ..Sphere::default()
            },
            Sphere {
                center: Vec3::new(-0.5, 0.1, 0.4),
                radius: 0.35,
                material: Material {
                    ka: Vec3::new(0.2, 0.3, 0.8),
                    kd: Vec3::new(0.2, 0.3, 0.8),
                    ks: Vec3::splat(0.7),
                    shininess: 16.0,
                },
            },
        ],
    );
    check_loaded("torus+spheres", &loaded, &cameras());
}

#[test]
fn sphere_cut_by_the_near_plane() {
    // Eye at depth 1.2 in front of a unit sphere with near = 0.5: the near
    // plane cuts it and its inside shows; a cube stands behind.
    let mut cube = generated_spec("cube.obj");
    cube.translate = Vec3::new(0.0, 0.0, -2.5);
    let loaded = scene_of(
        &[cube],
        vec![Sphere {
            center: Vec3::new(0.1, -0.05, 0.0),
            radius: 1.0,
            ..Sphere::default()
        }],
    );
    let camera = Camera {
        eye: Vec3::new(0.0, 0.0, 1.2),
        target: Vec3::new(0.0, 0.0, -1.0),
        near: 0.5,
        fov_y_deg: 70.0,
        ..Camera::default()
    };
    check_loaded("near-cut sphere", &loaded, &[("near-cut", camera)]);
}

#[test]
fn camera_inside_a_sphere() {
    // The eye inside a big sphere that also holds an icosphere mesh and a
    // small sphere: the big sphere's inside shows all around.
    let loaded = scene_of(
        &[generated_spec("icosphere.obj")],
        vec![
            Sphere {
                center: Vec3::new(0.0, 0.0, 0.0),
                radius: 4.5,
                ..Sphere::default()
            },
            Sphere {
                center: Vec3::new(1.0, 0.8, 0.0),
                radius: 0.4,
                ..Sphere::default()
            },
        ],
    );
    let mut light_inside = loaded.clone();
    light_inside.scene.lights = vec![Light {
        kind: LightKind::Point(Vec3::new(0.5, 2.0, 1.5)),
        intensity: Vec3::ONE,
        attenuation: [0.5, 0.2, 0.05],
    }];
    let camera = Camera {
        eye: Vec3::new(1.5, 1.0, 3.0),
        target: Vec3::ZERO,
        fov_y_deg: 75.0,
        ..Camera::default()
    };
    check_loaded("inside sphere", &light_inside, &[("inside", camera)]);
}

#[test]
fn exact_depth_ties_go_to_the_earlier_model() {
    // The same model twice at the same place: every covered sample is an
    // exact depth tie, which the earlier model must win in both renderers.
    let spec = generated_spec("torus.obj");
    let loaded = scene_of(&[spec.clone(), spec], Vec::new());
    for shading in [Shading::Flat, Shading::Phong] {
        let scene = Scene {
            width: 160,
            height: 120,
            shading,
            ..loaded.scene.clone()
        };
        let world = World::new(&loaded, World::needs_vertex_normals(shading));
        let (frame, _, surfaces) = render_world_surfaces(&scene, &world, &Options::default(), true);
        let reference = reference::render(&scene, &loaded.meshes);
        assert!(
            surfaces
                .iter()
                .all(|s| !matches!(s, Surface::Face(FaceId { model: 1, .. }))),
            "fast: the later model won a tie"
        );
        assert!(
            reference
                .samples_info
                .iter()
                .all(|s| !matches!(s.surface, RefSurface::Face { model: 1, .. })),
            "reference: the later model won a tie"
        );
        let covered = surfaces
            .iter()
            .filter(|s| matches!(s, Surface::Face(_)))
            .count();
        assert!(covered > 1000, "{covered}");
        let (_, failures) = compare(
            &format!("torus twice {}", shading.name()),
            &scene,
            &world,
            &loaded.meshes,
        );
        assert!(failures.is_empty(), "{}", failures.join("\n"));
        assert_eq!(frame.rgb.len(), reference.rgb.len());
    }
}

/// The fast path rounds world positions to f32 before it projects them
/// (`prepare.rs`, step 1), so about 0.03 % of vertex coordinates snap one
/// 1/256 pixel step away from the nearest step of their exact position; in
/// this view the teapot's vertex 2362 (1-based) has exact `py * 256` =
/// 50783.49979 (snaps to 50783) but 50783.50001 in the fast path (50784).
/// Its faces 14 and 16 then cover samples up to 1/256 pixel beyond their
/// exact edges, which the reference gives to face 816 (edge margins 1.0e-3
/// to 2.2e-3 pixel, a single surface covering). At the small sizes above
/// it happens not to show.
#[test]

fn teapot_at_640x480_with_4x4_samples() {
    let Some(path) = shared("teapot.obj") else {
        return;
    };
    let loaded = Loaded::from_path(&path).unwrap_or_else(|e| panic!("{e}"));
    let scene = Scene {
        width: 640,
        height: 480,
        samples: 4,
        shading: Shading::Flat,
        ..loaded.scene.clone()
    };
    let world = World::new(&loaded, false);
    let (_, failures) = compare("teapot 640x480 s=4", &scene, &world, &loaded.meshes);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// A floor far wider than the view under a model, and a wall 1e6 wide: the
/// near plane and the guard band cut their triangles between corners
/// thousands of units apart, and their planes' anchor vertices lie far off
/// screen. Faceted and phong used to carry `P - eye` at a cut point in f32
/// (the far corner's rounding, about 1e-7 of thousands of units, in a value
/// of a few units) and evaluate each plane from an anchor up to the guard
/// band away: the floor differed from the reference by one level at 0.5 %
/// of pixels, the wall at 7 % (rule 3 wants 99.9 % exact). Cut points now
/// take `P - eye` from the f64 positions, and planes are anchored on
/// screen (`PlaneBasis::on_screen`).
#[test]
fn floors_and_walls_far_wider_than_the_view() {
    let slab = |scale: Vec3, translate: Vec3| ModelSpec {
        fit: false,
        scale,
        translate,
        ..generated_spec("cube.obj")
    };
    let low = Camera {
        eye: Vec3::new(0.3, 0.4, 3.0),
        target: Vec3::new(0.0, 0.2, 0.0),
        far: 1e7,
        ..Camera::default()
    };
    let floor = scene_of(
        &[
            slab(Vec3::new(5000.0, 0.01, 5000.0), Vec3::new(0.0, -1.01, 0.0)),
            generated_spec("torus.obj"),
        ],
        Vec::new(),
    );
    check_loaded("wide floor", &floor, &[("low", low)]);
    let wall = scene_of(&[slab(Vec3::new(1e6, 1.0, 1.0), Vec3::ZERO)], Vec::new());
    let near = Camera {
        eye: Vec3::new(0.5, 0.7, 3.0),
        target: Vec3::ZERO,
        ..Camera::default()
    };
    check_loaded("wide wall", &wall, &[("near", near)]);
}
