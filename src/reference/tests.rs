//! Hand-worked checks of the reference: expected bytes computed here from
//! the SCENE.md formulas, not from the renderer's own code.

use std::path::Path;

use glam::{DVec3, Vec3};

use super::*;
use crate::scene::{Camera, Light, LightKind, Material, ModelSpec, Sphere};

/// `floor(255 * clamp(I) + 0.5)`, written out again.
fn byte(i: f64) -> u8 {
    (255.0 * i.clamp(0.0, 1.0) + 0.5).floor() as u8
}

/// The model of `scene` (whose material is the fallback of faces without
/// one, as [`Mesh::load`] is given it).
fn mesh(obj: &str, scene: &Scene) -> Mesh {
    Mesh::parse(
        obj,
        Path::new("test.obj"),
        &scene.models[0].material,
        &mut |_| Err("no MTL".into()),
    )
    .unwrap()
}

/// A 2 x 2 quad in the z = 0 plane facing +Z, placed as it is.
const QUAD: &str = "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nf 1 2 3 4\n";

fn quad_scene(shading: Shading, eye: Vec3) -> Scene {
    let mut spec = ModelSpec::new("test.obj");
    spec.fit = false;
    spec.material = Material {
        ka: Vec3::splat(0.3),
        kd: Vec3::new(0.6, 0.4, 0.2),
        ks: Vec3::splat(0.25),
        shininess: 8.0,
    };
    Scene {
        width: 41,
        height: 41,
        shading,
        ambient: Vec3::splat(0.2),
        camera: Camera {
            eye,
            target: Vec3::ZERO,
            up: Vec3::Y,
            fov_y_deg: 45.0,
            near: 0.1,
            far: 100.0,
        },
        lights: vec![Light {
            kind: LightKind::Point(Vec3::new(1.0, 2.0, 3.0)),
            intensity: Vec3::new(1.0, 0.9, 0.8),
            attenuation: [1.0, 0.1, 0.01],
        }],
        models: vec![spec],
        ..Scene::default()
    }
}

/// SCENE.md "Lighting" for one point light, per channel, at `p` with unit
/// normal `n`.
fn expected(scene: &Scene, p: DVec3, n: DVec3, channel: usize) -> f64 {
    let m = scene.models[0].material;
    let light = scene.lights[0];
    let LightKind::Point(lp) = light.kind else {
        unreachable!()
    };
    let ia = f64::from(scene.ambient[channel]);
    let (ka, kd, ks) = (
        f64::from(m.ka[channel]),
        f64::from(m.kd[channel]),
        f64::from(m.ks[channel]),
    );
    let to_light = lp.as_dvec3() - p;
    let d = to_light.length();
    let l = to_light / d;
    let [c0, c1, c2] = light.attenuation.map(f64::from);
    let f_att = (1.0 / (c0 + c1 * d + c2 * d * d)).min(1.0);
    let v = (scene.camera.eye.as_dvec3() - p).normalize();
    let n_dot_l = n.dot(l);
    let r = 2.0 * n_dot_l * n - l;
    let spec = if n_dot_l > 0.0 {
        ks * r.dot(v).max(0.0).powf(f64::from(m.shininess))
    } else {
        0.0
    };
    ia * ka + f_att * f64::from(light.intensity[channel]) * (kd * n_dot_l.max(0.0) + spec)
}

fn pixel(img: &ReferenceImage, i: u32, j: u32) -> [u8; 3] {
    let o = (j as usize * img.width as usize + i as usize) * 3;
    [img.rgb[o], img.rgb[o + 1], img.rgb[o + 2]]
}

#[test]
fn flat_quad_is_lit_at_its_centroid_from_the_formula() {
    let scene = quad_scene(Shading::Flat, Vec3::new(0.0, 0.0, 4.0));
    let img = render(&scene, &[mesh(QUAD, &scene)]);
    let want = [0, 1, 2].map(|ch| byte(expected(&scene, DVec3::ZERO, DVec3::Z, ch)));
    // Every covered pixel of a flat face has the centroid's colour.
    for (i, j) in [(20, 20), (15, 25), (25, 14)] {
        assert_eq!(pixel(&img, i, j), want, "pixel ({i}, {j})");
    }
    assert_eq!(pixel(&img, 0, 0), [0, 0, 0], "the corner is background");
    let info = &img.samples_info[20 * 41 + 20];
    assert_eq!(info.surface, RefSurface::Face { model: 0, face: 0 });
    assert!((info.depth - 4.0).abs() < 1e-12);
}

#[test]
fn faceted_quad_seen_from_behind_is_lit_with_the_normal_negated() {
    // From -Z the quad is clockwise on screen: its back, lit with -N.
    let scene = quad_scene(Shading::Faceted, Vec3::new(0.0, 0.0, -4.0));
    let img = render(&scene, &[mesh(QUAD, &scene)]);
    // The centre pixel's ray hits the quad's centre exactly.
    let want = [0, 1, 2].map(|ch| byte(expected(&scene, DVec3::ZERO, -DVec3::Z, ch)));
    assert_eq!(pixel(&img, 20, 20), want);
    // The light is on the +Z side: only ambient reaches the back.
    assert_eq!(want, [byte(0.06); 3]);
}

#[test]
fn sphere_centre_pixel_from_the_formula() {
    let scene = Scene {
        width: 101,
        height: 101,
        ambient: Vec3::splat(0.1),
        camera: Camera {
            eye: Vec3::new(0.0, 0.0, 5.0),
            ..Camera::default()
        },
        lights: vec![Light {
            kind: LightKind::Point(Vec3::new(3.0, 4.0, 5.0)),
            intensity: Vec3::ONE,
            attenuation: [1.0, 0.05, 0.0],
        }],
        spheres: vec![Sphere::default()],
        ..Scene::default()
    };
    let img = render(&scene, &[]);
    // The centre ray hits P = (0, 0, 1), N = V = +Z; L = (3, 4, 4) / sqrt 41.
    let sqrt41 = 41f64.sqrt();
    let n_dot_l = 4.0 / sqrt41;
    let r_dot_v = 2.0 * n_dot_l - 4.0 / sqrt41;
    let f_att = 1.0 / (1.0 + 0.05 * sqrt41);
    let m = Material::SPHERE_DEFAULT;
    let want = [0, 1, 2].map(|ch| {
        byte(
            0.1 * f64::from(m.ka[ch])
                + f_att
                    * (f64::from(m.kd[ch]) * n_dot_l
                        + f64::from(m.ks[ch]) * r_dot_v.powf(f64::from(m.shininess))),
        )
    });
    assert_eq!(pixel(&img, 50, 50), want);
    let info = &img.samples_info[50 * 101 + 50];
    assert_eq!(info.surface, RefSurface::Sphere(0));
    assert!((info.depth - 4.0).abs() < 1e-12);
    assert_eq!(pixel(&img, 0, 0), [0, 0, 0]);
}

#[test]
fn the_inside_of_a_sphere_around_the_eye_is_lit_with_n_negated() {
    let scene = Scene {
        width: 21,
        height: 21,
        ambient: Vec3::ZERO,
        camera: Camera {
            eye: Vec3::ZERO,
            target: Vec3::new(0.0, 0.0, -1.0),
            ..Camera::default()
        },
        lights: vec![Light {
            kind: LightKind::Point(Vec3::ZERO),
            intensity: Vec3::ONE,
            attenuation: [1.0, 0.0, 0.0],
        }],
        spheres: vec![Sphere {
            radius: 2.0,
            ..Sphere::default()
        }],
        ..Scene::default()
    };
    let img = render(&scene, &[]);
    // Centre: P = (0, 0, -2), inward N = +Z = L = V: Kd + Ks.
    let m = Material::SPHERE_DEFAULT;
    let want = [0, 1, 2].map(|ch| byte(f64::from(m.kd[ch]) + f64::from(m.ks[ch])));
    assert_eq!(pixel(&img, 10, 10), want);
    assert!((img.samples_info[10 * 21 + 10].depth - 2.0).abs() < 1e-12);
}

#[test]
fn nothing_behind_the_eye_and_the_near_plane_cuts() {
    // The quad lies along the view axis from behind the eye to in front:
    // only the part with w >= near may show.
    let obj = "v -1 -1 6\nv 1 -1 6\nv 1 -1 -6\nv -1 -1 -6\nf 1 2 3 4\n";
    let mut scene = quad_scene(Shading::Flat, Vec3::new(0.0, 0.0, 0.0));
    scene.camera.target = Vec3::new(0.0, 0.0, -1.0);
    scene.camera.near = 1.0;
    let img = render(&scene, &[mesh(obj, &scene)]);
    for info in &img.samples_info {
        if info.surface != RefSurface::Background {
            assert!(info.depth >= 1.0 - 1e-12 && info.depth <= 6.0 + 1e-12);
        }
    }
    // The floor shows in the bottom half only.
    assert!(img.samples_info[40 * 41 + 20].surface != RefSurface::Background);
    assert!(img.samples_info[5 * 41 + 20].surface == RefSurface::Background);
}

#[test]
fn a_shared_edge_through_sample_centres_is_covered_once() {
    // Two triangles share the diagonal of the quad; seen straight on at 4 x
    // 4 samples, many sample centres lie exactly on it (x = y on screen).
    let scene = Scene {
        samples: 4,
        ..quad_scene(Shading::Flat, Vec3::new(0.0, 0.0, 2.0))
    };
    let obj = "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nf 1 2 3\nf 1 3 4\n";
    let img = render(&scene, &[mesh(obj, &scene)]);
    let (cols, rows) = (41 * 4, 41 * 4);
    let mut on_diagonal = 0;
    for r in 0..rows {
        for c in 0..cols {
            let info = &img.samples_info[r * cols + c];
            if r + c + 1 == rows {
                on_diagonal += usize::from(info.edge_margin_px == 0.0);
            }
            assert!(
                info.depth_margin.is_infinite(),
                "sample {c}, {r} covered twice"
            );
            // The whole view is inside the quad (it spans 2 / 2 at depth 2
            // against tan(22.5) * 2 = 0.83): nothing is background.
            assert!(info.surface != RefSurface::Background, "sample {c}, {r}");
        }
    }
    assert!(on_diagonal > 100, "{on_diagonal} samples on the diagonal");
}

#[test]
fn threads_set_the_pool_size_and_change_no_byte() {
    // The rows run in a pool of the asked size (0: the current pool).
    assert_eq!(on_threads(1, rayon::current_num_threads), 1);
    assert_eq!(on_threads(3, rayon::current_num_threads), 3);
    assert_eq!(
        on_threads(0, rayon::current_num_threads),
        rayon::current_num_threads()
    );
    // A quad and a sphere, phong, 2 x 2 samples: every byte, intensity and
    // sample record the same on 1 and on 2 threads.
    let mut scene = quad_scene(Shading::Phong, Vec3::new(0.5, 0.8, 4.0));
    scene.samples = 2;
    scene.spheres.push(Sphere {
        center: Vec3::new(0.3, 0.2, 0.4),
        radius: 0.5,
        material: Material::MODEL_DEFAULT,
    });
    let meshes = [mesh(QUAD, &scene)];
    let one = on_threads(1, || render(&scene, &meshes));
    let two = on_threads(2, || render(&scene, &meshes));
    assert!(one.rgb.iter().any(|&b| b > 0));
    assert_eq!(one.rgb, two.rgb);
    assert_eq!(one, two);
}
