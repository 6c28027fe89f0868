//! Regression tests, each named after the bug it pins (found by the
//! robustness work: the stress scenes and the fuzzers).

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

#[path = "stress_common/mod.rs"]
mod common;

use common::*;
use glam::Vec3;
use scanline::scene::{Light, LightKind, Shading};

#[test]
fn near_clipping_an_edge_to_a_vertex_at_1e30_lost_the_triangle_to_nan_depth() {
    // A just in front of the eye but before the near plane; B and C 1e30
    // away at 45 degrees right and up. Cut from the far end, the cut point
    // cancelled to w = 0 (NaN depth, nothing drawn). The visible part is
    // x, y >= 0 and 0.5 <= x + y <= 1 in NDC (x + y = 0.5 on the near plane).
    let tri = [
        Vec3::new(0.0, 0.0, -0.05),
        Vec3::new(1e30, 0.0, -1e30),
        Vec3::new(0.0, 1e30, -1e30),
    ];
    let mut s = scene(32, 32);
    s.camera.far = 1e31;
    let run = render_checked(&one_model(s, mesh(&obj(&[&tri]))));
    assert_eq!(run.stats.samples_written, run.stats.samples_tested);
    let mut checked = 0;
    for j in 0..32 {
        for i in 0..32 {
            let x = (f64::from(i) + 0.5) / 16.0 - 1.0;
            let y = 1.0 - (f64::from(j) + 0.5) / 16.0;
            // Skip centres within 1/64 px of a boundary (snapping decides).
            let margin = 1.0 / 512.0;
            let lines = [x, y, x + y - 0.5, 1.0 - x - y];
            if lines.iter().any(|d| d.abs() < margin) {
                continue;
            }
            checked += 1;
            let want = lines.iter().all(|&d| d > 0.0);
            assert_eq!(run.covered(32, i, j), want, "({i}, {j})");
        }
    }
    assert!(checked > 900);
}
#[test]
fn a_directional_light_of_length_1e_30_or_1e30_lit_nothing() {
    // normalize() in f32 squares the length: 1e-60 underflows to 0 and
    // 1e60 overflows, so either direction lost the light.
    let m = material(0.6, 0.3, 0.2, 8.0);
    for len in [1e-30f32, 1e-20, 1e20, 1e30, f32::MAX] {
        let light = Light {
            kind: LightKind::Directional(Vec3::new(0.0, 0.0, -len)),
            intensity: Vec3::ONE,
            attenuation: [1.0, 0.0, 0.0],
        };
        let run = head_on(2.0, m, vec![light], Shading::Flat);
        assert_eq!(
            run.frame.pixel(16, 12),
            [expect_byte(0.12 + 0.3 + 0.2); 3],
            "length {len:e}"
        );
    }
}

#[test]
fn a_point_light_or_eye_1e20_away_or_1e_25_close_lit_nothing() {
    // |light - P|^2 in f32 overflows above 1.8e19 and underflows below
    // 1e-22: L (and V) became the zero vector, leaving only the ambient.
    let m = material(0.6, 0.3, 0.2, 8.0);
    for d in [1e20f32, 1e30, 1e-25, 1e-30] {
        let run = head_on(
            d,
            m,
            vec![point_light(Vec3::ZERO, [1.0, 0.0, 0.0])],
            Shading::Flat,
        );
        assert_eq!(
            run.frame.pixel(16, 12),
            [expect_byte(0.12 + 0.3 + 0.2); 3],
            "distance {d:e}"
        );
    }
}

#[test]
fn specular_of_r_dot_v_a_hair_above_1_was_infinite_or_nan() {
    // With the light and the eye along N, R.V is 1, but as computed in f32
    // it lands a hair above 1 for about half of all normals, and
    // (1 + 1e-7)^1e30 is infinite: Ks = 0 gave NaN (a black channel), any
    // other Ks a saturated one. (R.V)^n is at most 1, so the specular term
    // at most Ks.
    let mut seed = 1u64;
    let mut next = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 40) as f32 / 16_777_216.0
    };
    for ks in [0.0, 0.25] {
        let m = material(0.0, 0.3, ks, 1e30);
        for _ in 0..2000 {
            let (a, b) = (
                next() * std::f32::consts::TAU,
                next() * std::f32::consts::PI,
            );
            let n = Vec3::new(a.cos() * b.sin(), a.sin() * b.sin(), b.cos()).normalize();
            let light = point_light(n * 3.0, [1.0, 0.0, 0.0]);
            let i = scanline::light::phong(
                Vec3::ZERO,
                n,
                n * 5.0,
                &m,
                Vec3::ZERO,
                &[light],
                scanline::light::Terms::ALL,
            );
            // Diffuse 0.3; specular between 0 (R.V a hair below 1, whose
            // 1e30th power is 0) and Ks, never more.
            let (lo, hi) = (0.3 - 1e-5, 0.3 + ks + 1e-5);
            assert!(
                i.is_finite() && i.min_element() >= lo && i.max_element() <= hi,
                "{n}: {i}"
            );
        }
    }
}

#[test]
fn auto_culling_culled_an_inside_out_shell_beside_an_outward_one() {
    // One model: the unit cube, and beside it a half-size cube with its
    // faces reversed. Closed, and its total volume is positive, but the
    // small shell is inside out: seen from outside its back faces show,
    // and culling them changed 189 bytes.
    let cube = [
        [-1.0, -1.0, -1.0],
        [-1.0, -1.0, 1.0],
        [-1.0, 1.0, 1.0],
        [-1.0, 1.0, -1.0],
        [1.0, -1.0, -1.0],
        [1.0, 1.0, -1.0],
        [1.0, 1.0, 1.0],
        [1.0, -1.0, 1.0],
    ];
    let quads = [
        [1, 2, 3, 4],
        [5, 6, 7, 8],
        [1, 5, 8, 2],
        [4, 3, 7, 6],
        [1, 4, 6, 5],
        [2, 8, 7, 3],
    ];
    let mut text = String::new();
    for v in cube {
        text += &format!("v {} {} {}\n", v[0], v[1], v[2]);
    }
    for v in cube {
        text += &format!("v {} {} {}\n", v[0] * 0.5 + 2.5, v[1] * 0.5, v[2] * 0.5);
    }
    for q in quads {
        text += &format!("f {} {} {} {}\n", q[0], q[1], q[2], q[3]);
    }
    for q in quads {
        text += &format!("f {} {} {} {}\n", q[3] + 8, q[2] + 8, q[1] + 8, q[0] + 8);
    }
    let mut s = scene(64, 48);
    s.camera.eye = Vec3::new(1.0, 2.0, 8.0);
    s.camera.target = Vec3::new(1.0, 0.0, 0.0);
    s.camera.fov_y_deg = 45.0;
    s.lights = vec![point_light(Vec3::new(3.0, 4.0, 9.0), [1.0, 0.0, 0.0])];
    let none = render_checked(&one_model(s.clone(), mesh(&text)));
    s.cull = scanline::scene::Cull::Auto;
    let auto = render_checked(&one_model(s, mesh(&text)));
    assert!(auto.frame == none.frame, "auto culling changed the image");
    assert_eq!(auto.fast_stats.culled, 0);
}

/// The contract's `I` (SCENE.md "Lighting") at the centre of pixel (i, j)
/// of a `width x height` image from [`camera`]-like axes (looking down -Z,
/// 90 degrees, eye at `eye`) on the plane 2 in front of the eye, normal
/// +Z, lit by one unattenuated white point light at `eye + to_light`:
/// worked out in f64 by ray and plane, independently of both renderers.
fn expected_on_plane(
    (width, height): (u32, u32),
    (i, j): (u32, u32),
    to_light: [f64; 3],
    (ka, kd, ks, n): (f64, f64, f64, f64),
) -> f64 {
    let (w, aspect) = (2.0, f64::from(width) / f64::from(height));
    let ndc_x = 2.0 * (f64::from(i) + 0.5) / f64::from(width) - 1.0;
    let ndc_y = 1.0 - 2.0 * (f64::from(j) + 0.5) / f64::from(height);
    // P - eye; N = +Z.
    let p = [ndc_x * w * aspect, ndc_y * w, -w];
    let unit = |v: [f64; 3]| {
        let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        [v[0] / l, v[1] / l, v[2] / l]
    };
    let l = unit([to_light[0] - p[0], to_light[1] - p[1], to_light[2] - p[2]]);
    let v = unit([-p[0], -p[1], -p[2]]);
    let n_dot_l = l[2];
    let r = [-l[0], -l[1], 2.0 * n_dot_l - l[2]];
    let r_dot_v = r[0] * v[0] + r[1] * v[1] + r[2] * v[2];
    let specular = if n_dot_l > 0.0 {
        ks * r_dot_v.max(0.0).powf(n)
    } else {
        0.0
    };
    f64::from(AMBIENT.x) * ka + kd * n_dot_l.max(0.0) + specular
}

/// One triangle with a vertex far off screen (`far`, 3e38 to the right
/// of `left`): its visible part is the strip between y = -1 and y = 1 right
/// of x = `left`, on the plane 2 in front of an eye at `eye`, lit from
/// `eye + (0.5, 1, 0)`; rendered fast and by the reference in every mode.
/// Every pixel must agree within 1, and where the strip shows, both must
/// give the contract's value.
/// Pixel `(i, j)` of the fast frame and of the reference's bytes (the
/// same size), and their largest channel difference.
fn fast_and_reference(
    fast: &scanline::frame::Frame,
    reference: &[u8],
    i: u32,
    j: u32,
) -> ([u8; 3], [u8; 3], u8) {
    let o = ((j * fast.width + i) * 3) as usize;
    let (a, b) = (fast.pixel(i, j), [0, 1, 2].map(|k| reference[o + k]));
    let diff = (0..3).map(|k| a[k].abs_diff(b[k])).max().unwrap_or(0);
    (a, b, diff)
}

fn assert_far_vertex_lit(eye: Vec3, left: f32, far: f32, what: &str) {
    let (width, height) = (32, 24);
    let m = material(0.5, 0.6, 0.3, 8.0);
    let tri = [
        Vec3::new(left, -1.0, -2.0),
        Vec3::new(far, -1.0, -2.0),
        Vec3::new(left, 1.0, -2.0),
    ];
    let to_light = Vec3::new(0.5, 1.0, 0.0);
    for shading in [
        Shading::Flat,
        Shading::Faceted,
        Shading::Gouraud,
        Shading::Phong,
    ] {
        let mut s = scene(width, height);
        s.shading = shading;
        s.camera.eye = eye;
        s.camera.target = eye + Vec3::NEG_Z;
        s.lights = vec![point_light(eye + to_light, [1.0, 0.0, 0.0])];
        let l = loaded(s, vec![lit(m, mesh(&obj(&[&tri])))]);
        let fast = render_checked(&l);
        let reference = scanline::reference::render_image(&l.scene, &l.meshes);
        let mut strip = 0;
        // Where x = `left` is on screen (plane depth 2, aspect 4/3).
        let left_px = (f64::from(left - eye.x) / (2.0 * 4.0 / 3.0) + 1.0) / 2.0 * f64::from(width);
        for j in 0..height {
            for i in 0..width {
                let (a, b, diff) = fast_and_reference(&fast.frame, &reference.rgb, i, j);
                assert!(
                    diff <= 1,
                    "{what}, {shading:?}: pixel ({i}, {j}) fast {a:?}, reference {b:?}"
                );
                // Centres clear of the strip's edges (y = +-1 are rows 6
                // and 18): P and N are those of the plane. Flat lights the
                // centroid, far off; gouraud interpolates the colours of
                // the corners.
                let inside = f64::from(i) > left_px + 0.5 && (7..17).contains(&j);
                if inside && matches!(shading, Shading::Faceted | Shading::Phong) {
                    strip += 1;
                    let want = expected_on_plane(
                        (width, height),
                        (i, j),
                        to_light.as_dvec3().to_array(),
                        (0.5, 0.6, 0.3, 8.0),
                    );
                    let got = reference.intensity[(j * width + i) as usize][0];
                    assert!(
                        (got - want).abs() < 1e-3,
                        "{what}, {shading:?}: pixel ({i}, {j}) reference I = {got}, want {want}"
                    );
                    let fast_i = f64::from(fast.frame.pixel(i, j)[0]) / 255.0;
                    assert!(
                        (fast_i - want).abs() <= 1.0 / 255.0,
                        "{what}, {shading:?}: pixel ({i}, {j}) fast {fast_i}, want {want}"
                    );
                }
            }
        }
        assert!(
            !matches!(shading, Shading::Faceted | Shading::Phong) || strip > 100,
            "{what}: {strip}"
        );
    }
}

#[test]
fn the_reference_lit_a_face_with_a_vertex_at_3e38_by_its_ambient_only() {
    // SCENE.md: a huge triangle is drawn as exactly as a small one. The
    // reference clamped a snapped coordinate to 2^47 pixels instead of
    // clipping: the vertex at 3e38 moved on screen but kept its
    // barycentrics, so the surface point of faceted and phong (a
    // barycentric mix of the corners) landed ~1e24 to the right, and N.L
    // there is 0: ambient only on every pixel, while the fast path was
    // right.
    assert_far_vertex_lit(Vec3::ZERO, -1.0, 3e38, "3e38");
    assert_far_vertex_lit(Vec3::ZERO, -1.0, f32::MAX, "f32::MAX");
}

#[test]
fn a_corner_more_than_f32_max_from_the_eye_made_faceted_and_phong_nan() {
    // The eye at y = -1e38 looks along +X at a triangle in the plane
    // x = depth with two corners below the screen and one far above, at
    // y = 3e38: 4e38 from the eye, which `P - eye` in f32 (what faceted
    // and phong interpolate) cannot hold. Infinite there, the surface
    // point came out NaN, lit by the ambient only. At depth 1e38 the far
    // corner lies inside the guard band (the triangle is drawn as it is);
    // at depth 1e34 beyond it (cut, and the f32 interpolation towards an
    // infinite corner stays infinite). The reference, in f64, holds every
    // point; the light at the eye lights the face nearly head-on.
    for depth in [1e38f32, 1e34] {
        let eye = Vec3::new(0.0, -1e38, 0.0);
        let tri = [
            Vec3::new(depth, -1e38 - 0.8 * depth, 1.2 * depth),
            Vec3::new(depth, -1e38 - 0.8 * depth, -1.2 * depth),
            Vec3::new(depth, 3e38, 0.0),
        ];
        for shading in [Shading::Faceted, Shading::Phong] {
            let mut s = scene(32, 24);
            s.shading = shading;
            s.camera.eye = eye;
            s.camera.target = eye + Vec3::X;
            s.camera.far = 3e38;
            s.camera.near = 1e-3 * depth;
            s.lights = vec![point_light(eye, [1.0, 0.0, 0.0])];
            let m = material(0.5, 0.6, 0.3, 8.0);
            let l = loaded(s, vec![lit(m, mesh(&obj(&[&tri])))]);
            let fast = render_checked(&l);
            assert_eq!(fast.stats.clipped > 0, depth < 1e36, "depth {depth:e}");
            let reference = scanline::reference::render_image(&l.scene, &l.meshes);
            let mut lit_pixels = 0;
            for j in 0..24 {
                for i in 0..32 {
                    let (a, b, diff) = fast_and_reference(&fast.frame, &reference.rgb, i, j);
                    assert!(
                        diff <= 1,
                        "depth {depth:e}, {shading:?}: pixel ({i}, {j}) fast {a:?}, reference {b:?}"
                    );
                    // Ambient alone is 0.1 (byte 26); head-on, N.L is
                    // nearly 1.
                    lit_pixels += usize::from(a[0] > 100);
                }
            }
            assert!(
                lit_pixels > 100,
                "depth {depth:e}, {shading:?}: {lit_pixels} lit"
            );
        }
    }
}
