//! Per-pixel shading (SCENE.md "Where P and N come from", spheres,
//! supersampling) against analytic answers worked out here from the
//! formulas: a sphere lit head-on, a quad under an inverse-square point
//! light, a tilted plane under a directional light, perspective-correct
//! world positions at a grazing angle, gouraud = phong where they must
//! agree, and phong on finer sphere meshes converging to the analytic one.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{byte, phong64, render, SceneDir};
use scanline::render::{surface_points, World};

const W: u32 = 161;
const H: u32 = 121;
const FOV: f64 = 40.0;

/// The eye ray through pixel (i, j) for the camera at (0, 0, 5) looking at
/// the origin: direction with view-depth component 1.
fn ray(i: u32, j: u32) -> [f64; 3] {
    let t = (FOV.to_radians() / 2.0).tan();
    let aspect = f64::from(W) / f64::from(H);
    let x = (2.0 * (f64::from(i) + 0.5) / f64::from(W) - 1.0) * t * aspect;
    let y = (1.0 - 2.0 * (f64::from(j) + 0.5) / f64::from(H)) * t;
    [x, y, -1.0]
}

fn scene(shading: &str, body: &str) -> String {
    format!(
        "width = {W}\nheight = {H}\nshading = \"{shading}\"\nambient = [0.1, 0.1, 0.1]\n\
         [camera]\neye = [0, 0, 5]\ntarget = [0, 0, 0]\nfov_y_deg = {FOV}\n{body}"
    )
}

#[test]
fn unit_sphere_lit_head_on_centre_and_rim() {
    let body = "[[light]]\nposition = [0, 0, 5]\n[[sphere]]\ncenter = [0, 0, 0]\nradius = 1\n\
                material = { ka = [0.2, 0.2, 0.2], kd = [0.6, 0.6, 0.6], ks = [0.3, 0.3, 0.3], shininess = 10 }\n";
    let dir = SceneDir::new(&[("s.toml", &scene("flat", body))]);
    let f = render(&dir.load("s.toml"));
    // Centre: P = (0,0,1), N = L = V = R = +Z: I = 0.1*0.2 + 0.6 + 0.3.
    assert_eq!(f.pixel(80, 60), [byte(0.02 + 0.6 + 0.3); 3]);
    // Across the row to the rim: hit the sphere analytically.
    let mut checked = 0;
    for i in 80..W {
        let d = ray(i, 60);
        let (o, dd) = ([0.0, 0.0, 5.0], d);
        let a = dd[0] * dd[0] + dd[1] * dd[1] + dd[2] * dd[2];
        let b = o[0] * dd[0] + o[1] * dd[1] + o[2] * dd[2];
        let c = 25.0 - 1.0;
        let disc = b * b - a * c;
        if disc < 1e-6 {
            assert_eq!(f.pixel(i, 60), [0; 3], "outside the sphere at column {i}");
            continue;
        }
        let t = (-b - disc.sqrt()) / a;
        let p = [o[0] + t * dd[0], o[1] + t * dd[1], o[2] + t * dd[2]];
        let want = byte(phong64(
            p,
            p,
            [0.0, 0.0, 5.0],
            [0.0, 0.0, 5.0],
            [1.0, 0.0, 0.0],
            0.2,
            0.6,
            0.3,
            10.0,
            0.1,
            1.0,
        ));
        let got = f.pixel(i, 60)[0];
        assert!(got.abs_diff(want) <= 1, "column {i}: {got} vs {want}");
        checked += 1;
    }
    assert!(checked > 20, "the rim was reached ({checked} columns)");
}

/// Where the eye ray through (i, j) meets the plane z = 0.
fn on_ground(i: u32, j: u32) -> [f64; 3] {
    let d = ray(i, j);
    let t = 5.0; // z: 5 - t = 0
    [d[0] * t, d[1] * t, 5.0 + d[2] * t]
}

#[test]
fn quad_under_an_inverse_square_point_light_falls_off_per_pixel() {
    let quad = "v -3 -3 0\nv 3 -3 0\nv 3 3 0\nv -3 3 0\nf 1 2 3 4\n";
    let body = "[[light]]\nposition = [0.3, 0.2, 1]\nattenuation = [0, 0, 1]\n\
                [[model]]\npath = \"q.obj\"\nfit = false\n[model.material]\nka = [0, 0, 0]\nkd = [1, 1, 1]\nks = [0.5, 0.5, 0.5]\nshininess = 3\n";
    for shading in ["faceted", "phong"] {
        let dir = SceneDir::new(&[("q.obj", quad), ("s.toml", &scene(shading, body))]);
        let f = render(&dir.load("s.toml"));
        let mut values = Vec::new();
        for i in (0..W).step_by(3) {
            let p = on_ground(i, 55);
            let want = byte(phong64(
                p,
                [0.0, 0.0, 1.0],
                [0.0, 0.0, 5.0],
                [0.3, 0.2, 1.0],
                [0.0, 0.0, 1.0],
                0.0,
                1.0,
                0.5,
                3.0,
                0.1,
                1.0,
            ));
            let got = f.pixel(i, 55)[0];
            assert!(
                got.abs_diff(want) <= 1,
                "{shading} column {i}: {got} vs {want}"
            );
            values.push(got);
        }
        // It really falls off: bright under the light, dim at the edges.
        assert!(
            values.iter().max().unwrap() - values.iter().min().unwrap() > 100,
            "{shading}: {values:?}"
        );
    }
}

#[test]
fn directional_light_on_a_tilted_plane_every_mode() {
    // The quad tilted by Rx(-30): N = (0, sin 30, cos 30); L = +Z.
    let quad = "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nf 1 2 3 4\n";
    let body = "[[light]]\ndirection = [0, 0, -1]\n[[model]]\npath = \"q.obj\"\nfit = false\nrotate_deg = [-30, 0, 0]\n\
                [model.material]\nka = [0.5, 0.5, 0.5]\nkd = [0.8, 0.8, 0.8]\nks = [0, 0, 0]\n";
    let want = byte(0.1 * 0.5 + 0.8 * (30f64).to_radians().cos());
    for shading in ["flat", "faceted", "gouraud", "phong"] {
        let dir = SceneDir::new(&[("q.obj", quad), ("s.toml", &scene(shading, body))]);
        let f = render(&dir.load("s.toml"));
        for (i, j) in [(80, 60), (70, 50), (90, 66)] {
            assert_eq!(f.pixel(i, j), [want; 3], "{shading} at {i},{j}");
        }
    }
}

#[test]
fn world_positions_interpolate_perspective_correctly_at_a_grazing_angle() {
    // A long plane nearly edge-on: Rx(-84) of the z = 0 plane.
    let quad = "v -2 -8 0\nv 2 -8 0\nv 2 8 0\nv -2 8 0\nf 1 2 3 4\n";
    let angle = (-84f64).to_radians();
    let body = "[[model]]\npath = \"q.obj\"\nfit = false\nrotate_deg = [-84, 0, 0]\n";
    let dir = SceneDir::new(&[("q.obj", quad), ("s.toml", &scene("faceted", body))]);
    let loaded = dir.load("s.toml");
    let world = World::new(&loaded, false);
    let points = surface_points(&loaded.scene, &world);
    // The plane's normal after Rx(angle): (0, -sin a, cos a).
    let n = [0.0, -angle.sin(), angle.cos()];
    let mut checked = 0;
    let mut worst_affine = 0.0f64;
    for j in 0..H {
        for i in 0..W {
            let Some(p) = points[(j * W + i) as usize] else {
                continue;
            };
            // Exact: the ray from (0,0,5) along d meets n.x = 0 at t.
            let exact = |i: u32, j: u32| {
                let d = ray(i, j);
                let t = -(n[2] * 5.0) / (n[1] * d[1] + n[2] * d[2]);
                [d[0] * t, d[1] * t, 5.0 + d[2] * t]
            };
            let e = exact(i, j);
            let e2 = exact(i, if j + 1 < H { j + 1 } else { j - 1 });
            let pixel_size = ((e2[1] - e[1]).powi(2) + (e2[2] - e[2]).powi(2))
                .sqrt()
                .max(1e-6);
            let err = ((f64::from(p.x) - e[0]).powi(2)
                + (f64::from(p.y) - e[1]).powi(2)
                + (f64::from(p.z) - e[2]).powi(2))
            .sqrt();
            // Within the 1/256 px snapping of the vertices and f32 rounding.
            assert!(
                err <= pixel_size / 256.0 + 2e-6 * (1.0 + e[1].abs()),
                "pixel {i},{j}: {p} vs {e:?}, error {err}, pixel {pixel_size}"
            );
            // And on the plane to f32 precision.
            let off = f64::from(p.y) * n[1] + f64::from(p.z) * n[2];
            assert!(
                off.abs() < 1e-5 * (1.0 + e[1].abs()),
                "pixel {i},{j} is {off} off the plane"
            );
            // Screen-affine interpolation between the row's ends would be
            // far off here (kept to show the test can tell).
            worst_affine = worst_affine.max(pixel_size);
            checked += 1;
        }
    }
    assert!(checked > 1000, "{checked}");
    assert!(
        worst_affine > 0.05,
        "the angle is grazing: a pixel spans {worst_affine} world units"
    );
}

#[test]
fn gouraud_equals_phong_on_a_plane_under_a_directional_light_without_specular() {
    let mut obj = String::new();
    for j in 0..=10 {
        for i in 0..=10 {
            obj.push_str(&format!(
                "v {} {} 0\n",
                f64::from(i) / 5.0 - 1.0,
                f64::from(j) / 5.0 - 1.0
            ));
        }
    }
    for j in 0..10 {
        for i in 0..10 {
            let a = j * 11 + i + 1;
            obj.push_str(&format!("f {} {} {} {}\n", a, a + 1, a + 12, a + 11));
        }
    }
    let body = "[[light]]\ndirection = [0.3, -0.2, -1]\nintensity = [0.9, 0.7, 0.5]\n[[model]]\npath = \"p.obj\"\nfit = false\nrotate_deg = [-20, 10, 0]\n\
                [model.material]\nks = [0, 0, 0]\n";
    let g = SceneDir::new(&[("p.obj", &obj), ("s.toml", &scene("gouraud", body))]);
    let p = SceneDir::new(&[("p.obj", &obj), ("s.toml", &scene("phong", body))]);
    let (fg, fp) = (render(&g.load("s.toml")), render(&p.load("s.toml")));
    assert!(fg.rgb.iter().any(|&b| b > 0));
    assert_eq!(fg, fp);
}

#[test]
fn phong_on_finer_sphere_meshes_converges_to_the_analytic_sphere() {
    let body_sphere = "[[sphere]]\ncenter = [0, 0, 0]\nradius = 1\nmaterial = { ka = [0.8, 0.8, 0.8], kd = [0.8, 0.8, 0.8], ks = [0.5, 0.5, 0.5], shininess = 32 }\n";
    let analytic =
        render(&SceneDir::new(&[("s.toml", &scene("phong", body_sphere))]).load("s.toml"));
    let mut errors = Vec::new();
    for level in 1..=5 {
        let obj = scanline::gen::icosphere_obj(level);
        let body = "[[model]]\npath = \"i.obj\"\nfit = false\n";
        let f = render(
            &SceneDir::new(&[("i.obj", &obj), ("s.toml", &scene("phong", body))]).load("s.toml"),
        );
        let mut sum = 0.0;
        let mut n = 0.0;
        for (a, b) in analytic.rgb.chunks(3).zip(f.rgb.chunks(3)) {
            if a != [0, 0, 0] || b != [0, 0, 0] {
                sum += (f64::from(a[0]) - f64::from(b[0])).powi(2);
                n += 1.0;
            }
        }
        errors.push((sum / n).sqrt());
    }
    assert!(
        errors.windows(2).all(|w| w[1] < w[0]),
        "RMSE shrinks with refinement: {errors:?}"
    );
    assert!(errors[4] < 0.25 * errors[0], "{errors:?}");
}

#[test]
fn power_of_two_samples_of_a_uniform_image_change_nothing() {
    let quad = "v -30 -30 0\nv 30 -30 0\nv 30 30 0\nv -30 30 0\nf 1 2 3 4\n";
    let body = "[[light]]\ndirection = [0, 0, -1]\n[[model]]\npath = \"q.obj\"\nfit = false\n";
    let one =
        render(&SceneDir::new(&[("q.obj", quad), ("s.toml", &scene("flat", body))]).load("s.toml"));
    for s in [2, 4, 8] {
        let text = scene("flat", body).replace("shading", &format!("samples = {s}\nshading"));
        let f = render(&SceneDir::new(&[("q.obj", quad), ("s.toml", &text)]).load("s.toml"));
        assert_eq!(f, one, "samples = {s}");
    }
}

#[test]
fn camera_inside_a_sphere_sees_its_inside_lit_with_the_normal_negated() {
    let body = "[[light]]\nposition = [0, 0, 0.5]\n[[sphere]]\ncenter = [0, 0, 0]\nradius = 1\n\
                material = { ka = [0.2, 0.2, 0.2], kd = [0.5, 0.5, 0.5], ks = [0.25, 0.25, 0.25], shininess = 8 }\n";
    let text = scene("phong", body)
        .replace("eye = [0, 0, 5]", "eye = [0, 0, 0.5]")
        .replace("target = [0, 0, 0]", "target = [0, 0, -1]");
    let dir = SceneDir::new(&[("s.toml", &text)]);
    let f = render(&dir.load("s.toml"));
    // Centre ray hits (0,0,-1); N = -(P - c) = +Z towards the eye and light.
    assert_eq!(f.pixel(80, 60), [byte(0.1 * 0.2 + 0.5 + 0.25); 3]);
    assert!(
        f.rgb.chunks(3).all(|p| p != [0, 0, 0]),
        "every pixel sees the inside"
    );
}

#[test]
fn near_plane_cutting_a_sphere_shows_its_inside() {
    let body = "[[light]]\nposition = [0, 0, 1.05]\n[[sphere]]\ncenter = [0, 0, 0]\nradius = 1\n\
                material = { ka = [0.2, 0.2, 0.2], kd = [0.5, 0.5, 0.5], ks = [0, 0, 0], shininess = 8 }\n";
    let text = scene("flat", body)
        .replace("eye = [0, 0, 5]", "eye = [0, 0, 1.05]")
        .replace("fov_y_deg = 40", "fov_y_deg = 40\nnear = 0.5");
    let dir = SceneDir::new(&[("s.toml", &text)]);
    let f = render(&dir.load("s.toml"));
    // The near root (t = 0.05) is cut away: the far root (0,0,-1) shows,
    // lit from inside: N = +Z, L = +Z, d = 2.05.
    assert_eq!(f.pixel(80, 60), [byte(0.1 * 0.2 + 0.5); 3]);
}

#[test]
fn spheres_and_meshes_depth_test_against_each_other() {
    // A quad at z = 0 cutting a sphere of radius 1 at the origin: the cap
    // in front of the quad shows sphere, the rest of the quad shows quad.
    let quad = "v -3 -3 0\nv 3 -3 0\nv 3 3 0\nv -3 3 0\nf 1 2 3 4\n";
    let body = "ambient = [1, 1, 1]\nlight = []\n[[model]]\npath = \"q.obj\"\nfit = false\n[model.material]\nka = [0, 1, 0]\n\
                [[sphere]]\ncenter = [0, 0, 0]\nradius = 1\nmaterial = { ka = [1, 0, 0] }\n";
    let text = scene("phong", "").replace("ambient = [0.1, 0.1, 0.1]\n", "") + body;
    let text = text
        .replacen("ambient = [1, 1, 1]\nlight = []\n", "", 1)
        .replacen("[camera]", "ambient = [1, 1, 1]\nlight = []\n[camera]", 1);
    let dir = SceneDir::new(&[("q.obj", quad), ("s.toml", &text)]);
    let f = render(&dir.load("s.toml"));
    assert_eq!(f.pixel(80, 60), [255, 0, 0], "the sphere's cap is in front");
    assert_eq!(f.pixel(5, 5), [0, 255, 0], "the quad elsewhere");
}
