//! Numerical stress scenes, each with an exact expectation: degenerate
//! faces, slivers, a million sub-pixel triangles, extreme magnitudes,
//! cameras inside, on and across surfaces, extreme fields of view and frame
//! sizes, the lighting edge cases of SCENE.md and depth ties.
//!
//! Every scene goes through [`render_checked`], which renders it with every
//! shortcut off and at 1, 2 and 7 threads with bands of 1, 16 and all rows,
//! demands byte-identical frames and identical per-sample winners, and scans
//! the frame for a value no finite shading can make (every scene has a
//! background and an ambient term that are not black, so a NaN, which the
//! clamp turns into 0, shows as a channel below both).

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

#[path = "stress_common/mod.rs"]
mod common;

use std::path::Path;

use common::*;
use glam::Vec3;
use scanline::mesh::Mesh;
use scanline::prepare::FaceId;
use scanline::render::{render_world_surfaces, Loaded, Options, Surface, World};
use scanline::scene::{Camera, Cull, Light, LightKind, Material, ModelSpec, Shading};

// ---------------------------------------------------------------------------
// Degenerate faces and slivers
// ---------------------------------------------------------------------------

/// A backdrop quad at depth 5 covering the middle of a 64x48 frame.
fn backdrop() -> Vec<Vec3> {
    rect(-3.0, -2.0, 3.0, 2.0, -5.0)
}

#[test]
fn degenerate_faces_cover_nothing() {
    let z = -2.0;
    let p = |x: f32, y: f32| Vec3::new(x, y, z);
    // In front of the backdrop, each of these has a zero normal.
    let degenerate: Vec<Vec<Vec3>> = vec![
        vec![p(0.1, 0.1); 3],                            // one point three times
        vec![p(-0.5, 0.0), p(0.0, 0.0), p(0.7, 0.0)],    // collinear (on a row boundary)
        vec![p(-0.5, -0.5), p(0.25, 0.25), p(0.5, 0.5)], // collinear diagonal
        vec![p(0.3, 0.2), p(-0.4, 0.1), p(0.3, 0.2)],    // a repeated vertex
        vec![p(0.0, 0.0), p(0.5, 0.0), p(0.0, 0.0), p(0.5, 0.0)], // a quad folded onto a line
        vec![p(-0.6, 0.0), p(-0.2, 0.0), p(0.2, 0.0), p(0.6, 0.0)], // a collinear quad
        vec![
            Vec3::new(0.2, 0.1, -1.0),
            Vec3::new(0.2, 0.1, -3.0),
            Vec3::new(0.2, 0.1, -4.0),
        ], // along a ray
    ];
    let back = backdrop();
    let mut with: Vec<&[Vec3]> = vec![&back];
    with.extend(degenerate.iter().map(Vec::as_slice));
    let alone = render_checked(&one_model(scene(64, 48), mesh(&obj(&[&back]))));
    let both = render_checked(&one_model(scene(64, 48), mesh(&obj(&with))));
    assert!(
        both.frame == alone.frame,
        "degenerate faces changed the image"
    );
    assert!(both.surfaces.iter().all(|s| matches!(
        s,
        Surface::Background | Surface::Face(FaceId { face: 0, .. })
    )));
    // Only degenerate faces: background everywhere, nothing even set up.
    let only: Vec<&[Vec3]> = degenerate.iter().map(Vec::as_slice).collect();
    let nothing = render_checked(&one_model(scene(64, 48), mesh(&obj(&only))));
    assert_eq!(nothing.covered_count(), 0);
    assert_eq!(nothing.stats.drawn, 0);
}

#[test]
fn a_polygon_with_a_repeated_vertex_draws_as_its_distinct_vertices() {
    let z = -2.0;
    let (a, b, c) = (
        Vec3::new(-1.1, -0.7, z),
        Vec3::new(1.3, -0.9, z),
        Vec3::new(0.2, 1.05, z),
    );
    // Faceted: per-pixel P and the face normal, which the repeat leaves as
    // it is (flat would move the centroid, the mean of all four corners).
    let mut s = scene(64, 48);
    s.shading = Shading::Faceted;
    let tri = render_checked(&one_model(s.clone(), mesh(&obj(&[&[a, b, c]]))));
    for repeated in [[a, b, b, c], [a, a, b, c], [a, b, c, c], [a, b, c, a]] {
        let quad = render_checked(&one_model(s.clone(), mesh(&obj(&[&repeated]))));
        let covered = |r: &Run| {
            r.surfaces
                .iter()
                .map(|s| *s != Surface::Background)
                .collect::<Vec<_>>()
        };
        assert_eq!(
            covered(&quad),
            covered(&tri),
            "{repeated:?} covers other samples"
        );
        assert!(
            quad.frame == tri.frame,
            "{repeated:?} differs from its triangle"
        );
        assert_eq!(quad.stats.samples_tested, tri.stats.samples_tested);
    }
    assert!(tri.covered_count() > 100);
}

/// Pixel (px, py) of the plane w = 1 in a `width x height` frame, back to
/// world x and y (the camera of [`camera`]).
fn world_at(px: f64, py: f64, width: u32, height: u32) -> (f32, f32) {
    let aspect = f64::from(width) / f64::from(height);
    let x = (2.0 * px / f64::from(width) - 1.0) * aspect;
    let y = 1.0 - 2.0 * py / f64::from(height);
    (x as f32, y as f32)
}

#[test]
fn a_lone_sliver_1e_4_px_wide_and_1000_px_long_covers_nothing() {
    let (w, h) = (1024, 64);
    // Centred on the row of sample centres py = 10.5: snapped, it is a line.
    let (x0, y0) = world_at(12.0, 10.5 - 0.5e-4, w, h);
    let (x1, y1) = world_at(1012.0, 10.5 + 0.5e-4, w, h);
    let sliver = [
        Vec3::new(x0, y0, -1.0),
        Vec3::new(x1, y0, -1.0),
        Vec3::new(x1, y1, -1.0),
    ];
    let run = render_checked(&one_model(scene(w, h), mesh(&obj(&[&sliver]))));
    assert_eq!(run.covered_count(), 0);
}

#[test]
fn slivers_1e_4_px_tall_tile_a_1000_px_row_exactly_once() {
    let (w, h) = (1024, 64);
    // The rectangle px 12..1012, py 10..11, cut into 10 000 strips 1e-4 px
    // tall; shared edges use the same positions.
    let strips = 10_000;
    let (x0, _) = world_at(12.0, 0.0, w, h);
    let (x1, _) = world_at(1012.0, 0.0, w, h);
    let ys: Vec<f32> = (0..=strips)
        .map(|k| world_at(0.0, 10.0 + f64::from(k) * 1e-4, w, h).1)
        .collect();
    let quads: Vec<Vec<Vec3>> = ys
        .windows(2)
        .map(|y| rect(x0, y[1], x1, y[0], -1.0))
        .collect();
    let polys: Vec<&[Vec3]> = quads.iter().map(Vec::as_slice).collect();
    let run = render_checked(&one_model(scene(w, h), mesh(&obj(&polys))));
    // Row 10 (centres at py 10.5), columns 12..=1011: each sample once.
    for j in 0..h {
        for i in 0..w {
            let want = j == 10 && (12..1012).contains(&i);
            assert_eq!(run.covered(w, i, j), want, "pixel ({i}, {j})");
        }
    }
    assert_eq!(run.stats.samples_tested, 1000, "a sample covered twice");
}

#[test]
fn a_fan_of_slivers_covers_what_its_hull_covers_exactly_once() {
    let (w, h) = (1024, 64);
    // Apex at the left; 10 000 slivers 1e-4 px wide at the far end, on the
    // line px = 1012 (one x for all: snapping keeps them on it).
    let (ax, ay) = world_at(12.25, 20.375, w, h);
    let apex = Vec3::new(ax, ay, -1.0);
    let n = 10_000;
    let base: Vec<Vec3> = (0..=n)
        .map(|k| {
            let (x, y) = world_at(1012.0, 20.0 + f64::from(k) * 1e-4, w, h);
            Vec3::new(x, y, -1.0)
        })
        .collect();
    let fan: Vec<Vec<Vec3>> = base.windows(2).map(|b| vec![apex, b[1], b[0]]).collect();
    let polys: Vec<&[Vec3]> = fan.iter().map(Vec::as_slice).collect();
    let slivers = render_checked(&one_model(scene(w, h), mesh(&obj(&polys))));
    let hull = [apex, base[n as usize], base[0]];
    let whole = render_checked(&one_model(scene(w, h), mesh(&obj(&[&hull]))));
    let cover = |r: &Run| -> Vec<bool> {
        r.surfaces
            .iter()
            .map(|s| *s != Surface::Background)
            .collect()
    };
    assert_eq!(cover(&slivers), cover(&whole), "pinholes or overdraw");
    assert!(whole.covered_count() > 400);
    assert_eq!(
        slivers.stats.samples_tested,
        whole.covered_count() as u64,
        "a sample covered twice"
    );
}

// ---------------------------------------------------------------------------
// A million sub-pixel triangles
// ---------------------------------------------------------------------------

#[test]
fn a_million_sub_pixel_triangles_of_a_closed_cube_leave_no_pinhole() {
    // 6 faces x 290 x 290 quads = 1 009 200 triangles. The eye on the +Z
    // axis at distance 3: the front face (w = 2) spans pixels 64..192 of a
    // 256 x 256 frame exactly (each quad 0.44 px), and the rest of the cube
    // (the back and the sides) projects onto the same square.
    let n = 290;
    let cube = tessellated_cube(n);
    assert_eq!(cube.polygons.len() * 2, 1_009_200);
    let mut s = scene(256, 256);
    s.camera.eye = Vec3::new(0.0, 0.0, 3.0);
    s.camera.target = Vec3::ZERO;
    s.lights = vec![point_light(Vec3::new(0.0, 0.0, 3.0), [1.0, 0.0, 0.0])];
    let l = one_model(s.clone(), cube.clone());
    let none = render_checked(&l);
    let square = |i: u32, j: u32| (64..192).contains(&i) && (64..192).contains(&j);
    let front_faces = u32::try_from(n * n).expect("fits");
    for j in 0..256 {
        for i in 0..256 {
            let won = none.surfaces[(j * 256 + i) as usize];
            if square(i, j) {
                assert!(
                    matches!(won, Surface::Face(f) if f.face < front_faces),
                    "pixel ({i}, {j}) shows {won:?}, not the front face"
                );
            } else {
                assert_eq!(won, Surface::Background, "pixel ({i}, {j})");
            }
        }
    }
    // Front face once, the rest of the cube once more: no pinhole, no overlap.
    assert_eq!(none.stats.samples_tested, 2 * 128 * 128);
    // Seen from outside, auto culling culls the back and changes nothing.
    let mut auto = s;
    auto.cull = Cull::Auto;
    let culled = render_checked(&one_model(auto, cube));
    assert!(culled.frame == none.frame);
    assert!(culled.fast_stats.culled > 0);
    assert_eq!(culled.fast_stats.samples_tested, 128 * 128);
}

// ---------------------------------------------------------------------------
// Magnitudes
// ---------------------------------------------------------------------------

/// A lit scene at scale `k`: a cube of `n x n` quads a face (turned so three
/// faces show), the eye, the light and near/far all scaled by `k`.
fn scaled_cube_scene(k: f32, fit: bool, shading: Shading) -> Loaded {
    let mut cube = tessellated_cube(2);
    let file_scale = if fit { k } else { 1.0 };
    for p in &mut cube.positions {
        *p *= file_scale;
    }
    let mut spec = as_is();
    spec.fit = fit;
    spec.rotate_deg = Vec3::new(20.0, 35.0, 0.0);
    // Without fit, S scales the unit file by k; with fit, F brings the file
    // at scale k to extent 2 and S takes it back to [-k, k]^3.
    spec.scale = Vec3::splat(k);
    let mut s = scene(64, 48);
    s.shading = shading;
    s.camera = Camera {
        eye: Vec3::new(1.0, 2.0, 4.0) * k,
        target: Vec3::ZERO,
        up: Vec3::Y,
        fov_y_deg: 45.0,
        near: 0.5 * k,
        far: 20.0 * k,
    };
    s.lights = vec![point_light(Vec3::new(3.0, 4.0, 5.0) * k, [1.0, 0.0, 0.0])];
    s.spheres = vec![scanline::scene::Sphere {
        center: Vec3::new(1.5, 0.0, 0.0) * k,
        radius: 0.5 * k,
        material: material(0.6, 0.6, 0.3, 16.0),
    }];
    loaded(s, vec![(spec, cube)])
}

/// 2^100 and 2^-100 (1.27e30 and 7.9e-31): scaling by a power of two is
/// exact in binary floating point, so the image must not change a byte.
const HUGE: f32 = 1.2676506e30;
const TINY: f32 = 7.888609e-31;

#[test]
fn models_at_1e30_and_1e_30_scale_render_as_at_unit_scale() {
    assert_eq!(HUGE, 2f32.powi(100));
    assert_eq!(TINY, 2f32.powi(-100));
    for shading in Shading::ALL {
        for fit in [false, true] {
            let unit = render_checked(&scaled_cube_scene(1.0, fit, shading));
            assert!(unit.covered_count() > 500);
            for k in [HUGE, TINY] {
                let run = render_checked(&scaled_cube_scene(k, fit, shading));
                assert!(
                    run.frame == unit.frame,
                    "{shading:?}, fit {fit}, scale {k:e}: {} bytes differ",
                    run.frame
                        .rgb
                        .iter()
                        .zip(&unit.frame.rgb)
                        .filter(|(a, b)| a != b)
                        .count()
                );
            }
        }
    }
}

#[test]
fn fit_brings_a_model_at_1e30_or_1e_30_to_the_unit_model() {
    // The file itself at 1e30 (or 1e-30), placed by `fit` alone.
    let mut s = scene(64, 48);
    s.camera = Camera {
        eye: Vec3::new(1.0, 2.0, 4.0),
        target: Vec3::ZERO,
        ..camera()
    };
    s.lights = vec![point_light(Vec3::new(3.0, 4.0, 5.0), [1.0, 0.0, 0.0])];
    let mut fit = ModelSpec::new("stress.obj");
    fit.rotate_deg = Vec3::new(20.0, 35.0, 0.0);
    let unit = render_checked(&loaded(s.clone(), vec![(fit.clone(), tessellated_cube(3))]));
    for k in [1e30f32, 1e-30, HUGE, TINY] {
        let mut cube = tessellated_cube(3);
        for p in &mut cube.positions {
            *p *= k;
        }
        let run = render_checked(&loaded(s.clone(), vec![(fit.clone(), cube)]));
        // F centres and scales in f64; the f32 world positions it makes
        // come out as those of the unit file.
        assert!(run.frame == unit.frame, "scale {k:e}");
        assert!(run.surfaces == unit.surfaces, "scale {k:e}");
    }
}

/// The cube of models/cube.obj (integer corners, exact in f32 up to 2^24),
/// its camera and its light, moved by `o`.
fn cube_moved_by(o: Vec3, shading: Shading) -> Loaded {
    let mut s = scene(64, 48);
    s.shading = shading;
    s.camera = Camera {
        eye: Vec3::new(3.0, 2.0, 5.0) + o,
        target: o,
        fov_y_deg: 30.0,
        ..camera()
    };
    s.lights = vec![point_light(Vec3::new(4.0, 6.0, 3.0) + o, [1.0, 0.0, 0.0])];
    let mut spec = as_is();
    spec.translate = o;
    loaded(s, vec![(spec, cube_file())])
}

#[test]
fn a_model_1e7_from_the_origin_renders_as_at_the_origin() {
    // Flat (the centroid) and Gouraud (the vertices) light exact points;
    // every mode covers exactly the same samples.
    for shading in Shading::ALL {
        let home = render_checked(&cube_moved_by(Vec3::ZERO, shading));
        let far = render_checked(&cube_moved_by(Vec3::splat(1.0e7), shading));
        assert!(home.covered_count() > 500);
        assert!(far.surfaces == home.surfaces, "{shading:?}: coverage moved");
        if matches!(shading, Shading::Flat | Shading::Gouraud) {
            assert!(far.frame == home.frame, "{shading:?}: colours moved");
        }
    }
}

#[test]
fn per_pixel_lighting_1e7_from_the_origin_is_as_at_the_origin() {
    // Faceted and Phong interpolated the world position of each pixel in
    // f32; 1e7 from the origin its step is 1 unit, so P (and with it L and
    // V) was off by up to half a unit: bytes differed by up to 53 levels.
    // They interpolate P - eye (formed in f64) and light relative to the
    // eye, where the far scene has the same numbers as the home one.
    for shading in [Shading::Faceted, Shading::Phong] {
        let home = render_checked(&cube_moved_by(Vec3::ZERO, shading));
        let far = render_checked(&cube_moved_by(Vec3::splat(1.0e7), shading));
        assert!(far.frame == home.frame, "{shading:?}: colours moved");
    }
}

/// The bundled torus (fitted and turned, so its vertices lie on no f32
/// grid), a point light with attenuation, a directional light and a sphere,
/// all with the camera moved by `o`: a power of two, and every scene value
/// a multiple of 1/8, so that 2^20 away (an f32 step of 1/8) the moved scene
/// has exactly the home scene's f32 values.
fn torus_moved_by(o: f32, shading: Shading) -> Loaded {
    let v = |x: f32, y: f32, z: f32| Vec3::new(x, y, z) + Vec3::splat(o);
    let mut s = scene(96, 72);
    s.shading = shading;
    s.camera = Camera {
        eye: v(2.5, 1.5, 3.5),
        target: v(0.0, -0.125, 0.0),
        fov_y_deg: 40.0,
        ..camera()
    };
    s.lights = vec![
        point_light(v(4.0, 5.0, 6.0), [1.0, 0.25, 0.125]),
        Light {
            kind: LightKind::Directional(Vec3::new(-1.0, -0.5, -0.25)),
            intensity: Vec3::new(0.25, 0.375, 0.5),
            attenuation: [1.0, 0.0, 0.0],
        },
    ];
    s.spheres = vec![scanline::scene::Sphere {
        center: v(1.25, 0.0, 0.0),
        radius: 0.375,
        material: material(0.6, 0.6, 0.5, 24.0),
    }];
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/torus.obj");
    let mut spec = ModelSpec::new(&path);
    spec.rotate_deg = Vec3::new(20.0, 35.0, 0.0);
    spec.translate = v(0.0, 0.0, 0.0);
    spec.crease_deg = 60.0;
    let mesh = Mesh::load(&path, &spec.material).unwrap();
    loaded(s, vec![(spec, mesh)])
}

#[test]
fn a_real_model_and_a_sphere_2_20_from_the_origin_light_as_at_the_origin() {
    // Lit relative to the eye, every mode (flat at its f64 centroid,
    // gouraud at its f64 vertices, the sphere at t * dir) has the home
    // scene's numbers but for the f64 rounding of the moved world positions
    // (2^-32 at 2^20), which can move a P - eye by an f32 step now and then:
    // at most a level here and there is allowed (none differs today). With
    // world positions and centroids in f32 (a step of 1/8 here) 290 to 686
    // of the 20736 bytes were off, by up to 3 levels (flat, gouraud) and 5
    // (faceted, phong).
    for shading in Shading::ALL {
        let home = render_checked(&torus_moved_by(0.0, shading));
        let far = render_checked(&torus_moved_by(2f32.powi(20), shading));
        assert!(home.covered_count() > 1000, "{}", home.covered_count());
        assert!(far.surfaces == home.surfaces, "{shading:?}: coverage moved");
        let diffs: Vec<u8> = far
            .frame
            .rgb
            .iter()
            .zip(&home.frame.rgb)
            .filter(|(a, b)| a != b)
            .map(|(a, b)| a.abs_diff(*b))
            .collect();
        assert!(
            diffs.iter().all(|&d| d <= 1) && diffs.len() * 1000 <= home.frame.rgb.len(),
            "{shading:?}: {} bytes differ, by up to {:?}",
            diffs.len(),
            diffs.iter().max()
        );
    }
}

#[test]
fn near_far_ratios_of_1e_7_keep_the_image() {
    // Two quads at depth 2 (left) and 3 (everywhere): only the clip planes
    // move with near and far, and neither touches them.
    let left = rect(-10.0, -10.0, 0.0, 10.0, -2.0);
    let wall = rect(-20.0, -20.0, 20.0, 20.0, -3.0);
    let m = mesh(&obj(&[&left, &wall]));
    let base = render_checked(&one_model(scene(64, 48), m.clone()));
    for (near, far) in [(1e-7f32, 1.0e1f32), (1e-6, 1e1), (1.0, 1e7), (1e-3, 1e4)] {
        let mut s = scene(64, 48);
        s.camera.near = near;
        s.camera.far = far;
        let run = render_checked(&one_model(s, m.clone()));
        assert!(run.frame == base.frame, "near {near}, far {far}");
        assert!(run.surfaces == base.surfaces);
    }
    for j in 0..48 {
        for i in 0..64 {
            let want = if i < 32 { 0 } else { 1 };
            assert_eq!(
                base.surfaces[(j * 64 + i) as usize],
                Surface::Face(FaceId {
                    model: 0,
                    face: want
                }),
                "pixel ({i}, {j})"
            );
        }
    }
    // Far at 1e7: a wall 5e6 away still covers the left half exactly.
    let mut s = scene(64, 48);
    s.camera.near = 1.0;
    s.camera.far = 1e7;
    let distant = rect(-1e8, -1e8, 0.0, 1e8, -5e6);
    let run = render_checked(&one_model(s, mesh(&obj(&[&distant]))));
    for j in 0..48 {
        for i in 0..64 {
            assert_eq!(run.covered(64, i, j), i < 32, "pixel ({i}, {j})");
        }
    }
}

// ---------------------------------------------------------------------------
// Cameras
// ---------------------------------------------------------------------------

fn cube_file() -> Mesh {
    mesh(
        &std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("models/cube.obj"))
            .expect("cube.obj"),
    )
}

#[test]
fn a_camera_inside_a_closed_mesh_is_not_culled() {
    for (eye, target) in [
        (Vec3::ZERO, Vec3::NEG_Z),
        (Vec3::new(0.3, -0.2, 0.5), Vec3::new(1.0, 0.4, -1.0)),
        (Vec3::new(0.9, 0.9, 0.9), Vec3::new(-1.0, -1.0, -1.0)),
    ] {
        for shading in [Shading::Flat, Shading::Phong] {
            let mut s = scene(64, 48);
            s.camera.eye = eye;
            s.camera.target = target;
            s.camera.near = 0.01;
            s.lights = vec![point_light(eye, [1.0, 0.0, 0.0])];
            s.shading = shading;
            let none = render_checked(&one_model(s.clone(), cube_file()));
            s.cull = Cull::Auto;
            let auto = render_checked(&one_model(s, cube_file()));
            assert!(auto.frame == none.frame, "auto culling culled from inside");
            assert_eq!(auto.fast_stats.culled, 0);
            assert_eq!(
                none.covered_count(),
                64 * 48,
                "inside, every pixel is a wall"
            );
        }
    }
}

#[test]
fn a_camera_on_a_surface_sees_in_and_not_out() {
    // The eye at the centre of the cube's +Z face.
    let eye = Vec3::new(0.0, 0.0, 1.0);
    let mut s = scene(64, 48);
    s.camera.eye = eye;
    s.camera.near = 0.01;
    s.lights = vec![point_light(eye, [1.0, 0.0, 0.0])];
    // Looking in: walls everywhere, auto culling must not cull.
    s.camera.target = Vec3::ZERO;
    let none = render_checked(&one_model(s.clone(), cube_file()));
    assert_eq!(none.covered_count(), 64 * 48);
    s.cull = Cull::Auto;
    let auto = render_checked(&one_model(s.clone(), cube_file()));
    assert!(auto.frame == none.frame);
    // Looking out: the face the eye is on lies in the eye's plane, the rest
    // behind it: nothing.
    s.camera.target = Vec3::new(0.0, 0.0, 2.0);
    let out = render_checked(&one_model(s, cube_file()));
    assert_eq!(out.covered_count(), 0);
}

#[test]
fn a_floor_running_behind_the_eye_shows_below_the_horizon_only() {
    // The floor y = -1 from 1000 behind the eye to 1000 in front.
    let floor = rect(-1000.0, -1000.0, 1000.0, 1000.0, 0.0)
        .into_iter()
        .map(|p| Vec3::new(p.x, -1.0, -p.y))
        .collect::<Vec<_>>();
    let mut s = scene(64, 48);
    s.camera.far = 5000.0;
    let run = render_checked(&one_model(s, mesh(&obj(&[&floor]))));
    for j in 0..48 {
        for i in 0..64 {
            // Row j's centre looks down at y_ndc = 1 - (j + 0.5) / 24 and
            // meets the floor at w = -1 / y_ndc; rows above the horizon never.
            let y_ndc = 1.0 - (f64::from(j) + 0.5) / 24.0;
            let hit_w = -1.0 / y_ndc;
            let x_extent = (f64::from(i) + 0.5) / 32.0 - 1.0;
            let want =
                y_ndc < 0.0 && hit_w <= 1000.0 && (x_extent * hit_w * 64.0 / 48.0).abs() <= 1000.0;
            assert_eq!(run.covered(64, i, j), want, "pixel ({i}, {j})");
        }
    }
}

#[test]
fn planes_through_the_eye_are_edge_on_and_cover_nothing() {
    let polys: Vec<Vec<Vec3>> = vec![
        // A triangle with a vertex exactly at the eye.
        vec![
            Vec3::ZERO,
            Vec3::new(1.0, -1.0, -1.0),
            Vec3::new(-1.0, -1.0, -1.0),
        ],
        // The plane y = 0 (the eye's own), from behind to far in front.
        vec![
            Vec3::new(-50.0, 0.0, 10.0),
            Vec3::new(50.0, 0.0, 10.0),
            Vec3::new(50.0, 0.0, -90.0),
            Vec3::new(-50.0, 0.0, -90.0),
        ],
        // The plane x = 0, in front only.
        vec![
            Vec3::new(0.0, -5.0, -1.0),
            Vec3::new(0.0, -5.0, -9.0),
            Vec3::new(0.0, 5.0, -9.0),
            Vec3::new(0.0, 5.0, -1.0),
        ],
        // Entirely behind the eye, facing it.
        rect(-5.0, -5.0, 5.0, 5.0, 3.0),
        // Crossing the eye's plane w = 0 but edge-on to the eye: y = 0.
        vec![
            Vec3::new(-1.0, 0.0, 1.0),
            Vec3::new(1.0, 0.0, 1.0),
            Vec3::new(0.0, 0.0, -1.0),
        ],
    ];
    for p in &polys {
        for shading in Shading::ALL {
            let mut s = scene(64, 48);
            s.shading = shading;
            let run = render_checked(&one_model(s, mesh(&obj(&[p]))));
            assert_eq!(run.covered_count(), 0, "{p:?} ({shading:?})");
        }
    }
}

/// A quad filling the quadrant x <= 0, y >= 0 at depth 1 (its corner on the
/// axis, its far sides `extent` out).
fn quadrant(extent: f32) -> Mesh {
    mesh(&obj(&[&rect(-extent, 0.0, 0.0, extent, -1.0)]))
}

#[test]
fn fov_0_01_and_179_9_degrees_map_the_axes_to_the_centre_lines() {
    for (fov, extent) in [(0.01f32, 1.0f32), (1.0, 1.0), (90.0, 10.0), (179.9, 1e5)] {
        let mut s = scene(64, 48);
        s.camera.fov_y_deg = fov;
        s.shading = Shading::Phong;
        let run = render_checked(&one_model(s, quadrant(extent)));
        for j in 0..48 {
            for i in 0..64 {
                assert_eq!(
                    run.covered(64, i, j),
                    i < 32 && j < 24,
                    "fov {fov}: ({i}, {j})"
                );
            }
        }
    }
}

#[test]
fn a_1x1_frame_is_the_lit_colour_of_its_one_sample() {
    // The quad head-on, the light at the eye: N.L = R.V = 1 at the centroid.
    let m = material(0.6, 0.3, 0.2, 8.0);
    let quad = mesh(&obj(&[&rect(-10.0, -10.0, 10.0, 10.0, -2.0)]));
    let want = expect_byte(0.2 * 0.6 + 0.3 + 0.2);
    for samples in [1, 4, 16] {
        let mut s = scene(1, 1);
        s.samples = samples;
        let run = render_checked(&loaded(s, vec![lit(m, quad.clone())]));
        assert_eq!(
            run.frame.pixel(0, 0),
            [want; 3],
            "{samples}x{samples} samples"
        );
    }
    let empty = render_checked(&loaded(scene(1, 1), vec![]));
    assert_eq!(empty.frame.pixel(0, 0), bytes(BACKGROUND));
}

#[test]
fn frames_16384_wide_and_16384_tall_cover_the_quadrant_exactly() {
    for (w, h) in [(16384, 4), (4, 16384), (16384, 2)] {
        let mut s = scene(w, h);
        s.camera.fov_y_deg = 90.0;
        // Wide enough for any aspect: the guard band clips it.
        let run = render_checked(&one_model(s, quadrant(1e6)));
        let mut count = 0usize;
        for j in 0..h {
            for i in 0..w {
                let want = i < w / 2 && j < h / 2;
                assert_eq!(run.covered(w, i, j), want, "{w}x{h}: ({i}, {j})");
                count += usize::from(want);
            }
        }
        assert_eq!(run.covered_count(), count);
    }
}

#[test]
fn a_16384x16384_frame_renders_its_quadrant() {
    // One render only (it is a 768 MiB frame): the corners and the centre
    // lines of the quadrant are exact, the rest is background or lit.
    let n = 16384u32;
    let s = scene(n, n);
    let l = one_model(s, quadrant(1e6));
    let world = World::new(&l, false);
    let (frame, stats, _) = render_world_surfaces(&l.scene, &world, &Options::default(), false);
    let bg = bytes(BACKGROUND);
    let lit = frame.pixel(0, 0);
    assert_ne!(lit, bg);
    for (i, j, inside) in [
        (0, 0, true),
        (n / 2 - 1, n / 2 - 1, true),
        (n / 2, n / 2 - 1, false),
        (n / 2 - 1, n / 2, false),
        (n - 1, n - 1, false),
        (0, n - 1, false),
        (n - 1, 0, false),
    ] {
        let p = frame.pixel(i, j);
        assert_eq!(p != bg, inside, "({i}, {j}) = {p:?}");
    }
    assert_eq!(stats.samples_tested, u64::from(n / 2) * u64::from(n / 2));
    assert_defined(&frame, BACKGROUND, FLOOR);
}

// ---------------------------------------------------------------------------
// Lighting
// ---------------------------------------------------------------------------

#[test]
fn a_light_exactly_on_the_surface_adds_nothing() {
    // Flat: P is the centroid (0, 0, -2), the light too; c0 = 0 makes the
    // denominator 0 there (f_att = 1) and L is the zero vector: ambient only.
    let m = material(0.6, 0.8, 0.5, 16.0);
    let ambient_only = expect_byte(0.2 * 0.6);
    for att in [[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]] {
        let run = head_on(
            2.0,
            m,
            vec![point_light(Vec3::new(0.0, 0.0, -2.0), att)],
            Shading::Flat,
        );
        assert_eq!(run.frame.pixel(16, 12), [ambient_only; 3], "{att:?}");
        // Per pixel, the light lies in the plane: N.L = 0 up to rounding,
        // nothing visible is added anywhere.
        for shading in [Shading::Faceted, Shading::Phong, Shading::Gouraud] {
            let run = head_on(
                2.0,
                m,
                vec![point_light(Vec3::new(0.0, 0.0, -2.0), att)],
                shading,
            );
            for j in 0..24 {
                for i in 0..32 {
                    assert_eq!(
                        run.frame.pixel(i, j),
                        [ambient_only; 3],
                        "{shading:?} {att:?} ({i}, {j})"
                    );
                }
            }
        }
    }
}

#[test]
fn a_light_at_the_eye_gives_full_diffuse_and_specular() {
    let m = material(0.6, 0.3, 0.2, 8.0);
    let run = head_on(
        2.0,
        m,
        vec![point_light(Vec3::ZERO, [1.0, 0.0, 0.0])],
        Shading::Flat,
    );
    assert_eq!(run.frame.pixel(16, 12), [expect_byte(0.12 + 0.3 + 0.2); 3]);
}

#[test]
fn directional_lights_from_the_front_and_from_behind() {
    let m = material(0.6, 0.3, 0.2, 8.0);
    let dir = |d: Vec3| Light {
        kind: LightKind::Directional(d),
        intensity: Vec3::ONE,
        attenuation: [1.0, 0.0, 0.0],
    };
    let front = head_on(2.0, m, vec![dir(Vec3::new(0.0, 0.0, -7.0))], Shading::Flat);
    assert_eq!(
        front.frame.pixel(16, 12),
        [expect_byte(0.12 + 0.3 + 0.2); 3]
    );
    let behind = head_on(2.0, m, vec![dir(Vec3::Z)], Shading::Flat);
    assert_eq!(behind.frame.pixel(16, 12), [expect_byte(0.12); 3]);
    // Attenuation never applies to a directional light.
    let far = head_on(
        1e6,
        m,
        vec![Light {
            attenuation: [0.0, 0.0, 1.0],
            ..dir(Vec3::NEG_Z)
        }],
        Shading::Flat,
    );
    assert_eq!(far.frame.pixel(16, 12), [expect_byte(0.12 + 0.3 + 0.2); 3]);
}

#[test]
fn shininess_0_makes_specular_ks_wherever_n_dot_l_is_positive() {
    // The eye to the right of the quad, a grazing light from the right: R
    // points left, away from V (R.V < 0), and still max(0, R.V)^0 = 0^0 = 1.
    let m = material(0.6, 0.3, 0.2, 0.0);
    let l = Vec3::new(0.995, 0.0, 0.0995).normalize();
    let mut s = scene(32, 24);
    s.camera.eye = Vec3::new(1.0, 0.0, 0.0);
    s.camera.target = Vec3::new(0.0, 0.0, -2.0);
    s.lights = vec![Light {
        kind: LightKind::Directional(-l),
        intensity: Vec3::ONE,
        attenuation: [1.0, 0.0, 0.0],
    }];
    let quad = mesh(&obj(&[&rect(-20.0, -20.0, 20.0, 20.0, -2.0)]));
    let run = render_checked(&loaded(s, vec![lit(m, quad)]));
    let n_dot_l = f64::from(l.z);
    let want = expect_byte(0.12 + 0.3 * n_dot_l + 0.2);
    assert_eq!(run.frame.pixel(16, 12), [want; 3]);
    // The same with the light head-on: R.V = 1, 1^0 = 1.
    let head = head_on(
        2.0,
        m,
        vec![point_light(Vec3::ZERO, [1.0, 0.0, 0.0])],
        Shading::Flat,
    );
    assert_eq!(head.frame.pixel(16, 12), [expect_byte(0.12 + 0.3 + 0.2); 3]);
}

#[test]
fn shininess_1e4_is_a_pin_point_highlight() {
    // Flat: R.V = 1 at the centroid, the full Ks. Faceted: only where R.V
    // rounds to 1 does the highlight show; a pixel away it is gone.
    let m = material(0.6, 0.3, 0.2, 1e4);
    let light = vec![point_light(Vec3::ZERO, [1.0, 0.0, 0.0])];
    let flat = head_on(2.0, m, light.clone(), Shading::Flat);
    assert_eq!(flat.frame.pixel(16, 12), [expect_byte(0.12 + 0.3 + 0.2); 3]);
    let faceted = head_on(2.0, m, light, Shading::Faceted);
    // Pixel (0, 0) sees P = (-2.58, 1.92, -2): N.L = 0.53, R.V = 2 (N.L)^2 - 1
    // < 0 (V = L, the light at the eye): no specular at all.
    let corner = faceted.frame.pixel(0, 0);
    let p = Vec3::new(
        -(1.0 - 0.5 / 16.0) * 2.0 * (32.0 / 24.0),
        (1.0 - 0.5 / 12.0) * 2.0,
        -2.0,
    );
    let n_dot_l = f64::from(p.normalize().dot(Vec3::Z).abs());
    assert_eq!(corner, [expect_byte(0.12 + 0.3 * n_dot_l); 3]);
}

#[test]
fn attenuation_pure_1_over_d_and_1_over_d_squared() {
    let m = material(0.6, 0.3, 0.2, 8.0);
    let at_eye = |att: [f32; 3]| vec![point_light(Vec3::ZERO, att)];
    for (d, att, f) in [
        (4.0f32, [0.0, 1.0, 0.0], 0.25),
        (4.0, [0.0, 0.0, 1.0], 1.0 / 16.0),
        (0.5, [0.0, 0.0, 1.0], 1.0), // 1 / 0.25 = 4, clamped to 1
        (0.5, [0.0, 1.0, 0.0], 1.0),
        (2.0, [1.0, 1.0, 1.0], 1.0 / 7.0),
    ] {
        let run = head_on(d, m, at_eye(att), Shading::Flat);
        let want = expect_byte(0.12 + f * (0.3 + 0.2));
        assert_eq!(run.frame.pixel(16, 12), [want; 3], "d {d}, {att:?}");
    }
}

#[test]
fn intensities_far_above_1_clamp_to_255() {
    let m = Material {
        ka: Vec3::splat(0.6),
        kd: Vec3::new(0.8, 0.0, 0.3),
        ks: Vec3::ZERO,
        shininess: 4.0,
    };
    for intensity in [1e3f32, 1e30, f32::MAX] {
        let lights = vec![
            Light {
                intensity: Vec3::splat(intensity),
                ..point_light(Vec3::ZERO, [1.0, 0.0, 0.0])
            };
            2
        ];
        for shading in Shading::ALL {
            let run = head_on(2.0, m, lights.clone(), shading);
            // Kd = 0 in green: only the ambient term; red and blue saturate.
            let want = [255, expect_byte(0.12), 255];
            for j in 0..24 {
                for i in 0..32 {
                    assert_eq!(
                        run.frame.pixel(i, j),
                        want,
                        "{intensity:e} {shading:?} ({i}, {j})"
                    );
                }
            }
        }
    }
}

#[test]
fn a_huge_shininess_with_ks_0_adds_nothing() {
    let m = material(0.6, 0.3, 0.0, 1e30);
    for shading in Shading::ALL {
        // render_checked scans for the NaN a Ks * inf would make.
        let run = head_on(
            2.0,
            m,
            vec![point_light(Vec3::ZERO, [1.0, 0.0, 0.0])],
            shading,
        );
        if shading == Shading::Flat {
            assert_eq!(run.frame.pixel(16, 12), [expect_byte(0.12 + 0.3); 3]);
        }
    }
}

// ---------------------------------------------------------------------------
// Depth
// ---------------------------------------------------------------------------

#[test]
fn coplanar_duplicates_the_earlier_wins_everywhere() {
    let a = rect(-2.0, -1.5, 2.0, 1.5, -3.0);
    let rotated = vec![a[2], a[3], a[0], a[1]]; // same triangles, other order
    let tri = vec![a[0], a[1], a[2]];
    let tri_rotated = vec![a[1], a[2], a[0]];
    let tri_reversed = vec![a[0], a[2], a[1]];
    let red = material(0.9, 0.9, 0.0, 1.0);
    let blue = material(0.5, 0.1, 0.3, 1.0);
    // Within a model: the lower face index wins, whatever the copy.
    let within = mesh(&obj(&[&tri, &tri_rotated, &tri_reversed, &tri]));
    let single = mesh(&obj(&[&tri]));
    let first = render_checked(&loaded(scene(64, 48), vec![lit(red, single.clone())]));
    let all = render_checked(&loaded(scene(64, 48), vec![lit(red, within)]));
    assert!(all.frame == first.frame);
    assert!(all.surfaces.iter().all(|s| matches!(
        s,
        Surface::Background | Surface::Face(FaceId { model: 0, face: 0 })
    )));
    // Across models: the earlier model wins, in any material.
    let quads = mesh(&obj(&[&a]));
    let quads_rotated = mesh(&obj(&[&rotated]));
    let alone = render_checked(&loaded(scene(64, 48), vec![lit(red, quads.clone())]));
    let both = render_checked(&loaded(
        scene(64, 48),
        vec![lit(red, quads), lit(blue, quads_rotated)],
    ));
    assert!(both.frame == alone.frame, "the later model showed through");
    assert!(both.surfaces.iter().all(|s| matches!(
        s,
        Surface::Background | Surface::Face(FaceId { model: 0, .. })
    )));
    assert!(alone.covered_count() > 500);
}

#[test]
fn planes_crossing_at_a_grazing_angle_meet_on_the_centre_column() {
    // A at depth 5; B through the same vertical line x = 0, turned by t
    // radians (nearer for x > 0). Each side wins its half exactly.
    for t in [1e-2f32, 1e-3, 1e-4] {
        let a = rect(-20.0, -20.0, 20.0, 20.0, -5.0);
        let b: Vec<Vec3> = a
            .iter()
            .map(|p| Vec3::new(p.x, p.y, -5.0 + t * p.x))
            .collect();
        for shading in [Shading::Flat, Shading::Phong] {
            let mut s = scene(64, 48);
            s.shading = shading;
            let run = render_checked(&loaded(
                s,
                vec![(as_is(), mesh(&obj(&[&a]))), (as_is(), mesh(&obj(&[&b])))],
            ));
            for j in 0..48 {
                for i in 0..64 {
                    let model = u32::from(i >= 32);
                    assert!(
                        matches!(run.surfaces[(j * 64 + i) as usize], Surface::Face(f) if f.model == model),
                        "t {t}: ({i}, {j}) shows {:?}",
                        run.surfaces[(j * 64 + i) as usize]
                    );
                }
            }
        }
    }
}
