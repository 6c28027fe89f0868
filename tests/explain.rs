//! Explaining the lighting (issue 8): the term images add up to the
//! rendered image, `explain` prints the numbers of a hand-computed scene and
//! its final value is the rendered pixel, in every shading mode and with
//! supersampling; the CLI's `--terms`, `--light` and `explain --pixel`.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::path::Path;
use std::process::{Command, Output};

use common::{models, phong64, SceneDir};
use scanline::explain::{explain_pixel, term_images, Lighting, Term};
use scanline::render::{render_world, Loaded, Options, Surface, World};
use scanline::scene::Shading;

fn world_of(loaded: &Loaded) -> World {
    World::new(loaded, World::needs_vertex_normals(loaded.scene.shading))
}

fn with(loaded: &Loaded, shading: Shading, samples: u32) -> Loaded {
    let mut l = loaded.clone();
    l.scene.shading = shading;
    l.scene.samples = samples;
    l
}

// ---------------------------------------------------------------------
// The hand-computed scene: a trapezoid in z = 0 facing the camera,
// vertices (-4,-3), (4,-3), (2,3), (-2,3), whose vertex mean is the origin,
// which lies inside its first fan triangle (0, 1, 2), off the diagonal.
// The eye at (0,0,5) looks at the origin with fov 90 through a 9x9 image,
// so pixel (4,4)'s centre sees P = (0,0,0), the centroid too.
//
// Light at (3,0,4), attenuation (1, 0.1, 0.02); Ia = 0.5; Is = 1;
// Ka = (0.2, 0.6, 1.0), Kd = (0.5, 0.25, 1.0), Ks = 0.5, n = 2. At P:
//   L = (3,0,4)/5 = (0.6, 0, 0.8), d = 5,
//   c0 + c1 d + c2 d^2 = 1 + 0.5 + 0.5 = 2, f_att = 0.5,
//   N = (0,0,1), N.L = 0.8, V = (0,0,1),
//   R = 2*0.8*N - L = (-0.6, 0, 0.8), R.V = 0.8, (R.V)^2 = 0.64,
//   ambient  = 0.5 * Ka                 = (0.1, 0.3, 0.5)
//   diffuse  = 0.5 * 1 * Kd * 0.8       = (0.2, 0.1, 0.4)
//   specular = 0.5 * 1 * 0.5 * 0.64     = 0.16 each
//   I = (0.46, 0.56, 1.06) -> clamped (0.46, 0.56, 1.0)
//   bytes: floor(117.3 + 0.5) = 117, floor(142.8 + 0.5) = 143, 255.

const QUAD_OBJ: &str = "v -4 -3 0\nv 4 -3 0\nv 2 3 0\nv -2 3 0\nf 1 2 3 4\n";

fn quad_scene(shading: &str, samples: u32, eye_z: f32) -> String {
    format!(
        r#"width = 9
height = 9
shading = "{shading}"
samples = {samples}
cull = "none"
ambient = [0.5, 0.5, 0.5]
[camera]
eye = [0.0, 0.0, {eye_z}]
target = [0.0, 0.0, 0.0]
fov_y_deg = 90.0
[[light]]
position = [3.0, 0.0, 4.0]
attenuation = [1.0, 0.1, 0.02]
[[model]]
path = "quad.obj"
fit = false
[model.material]
ka = [0.2, 0.6, 1.0]
kd = [0.5, 0.25, 1.0]
ks = [0.5, 0.5, 0.5]
shininess = 2.0
"#
    )
}

fn quad(shading: &str, samples: u32, eye_z: f32) -> (SceneDir, Loaded) {
    let dir = SceneDir::new(&[
        ("quad.obj", QUAD_OBJ),
        ("quad.toml", &quad_scene(shading, samples, eye_z)),
    ]);
    let loaded = dir.load("quad.toml");
    (dir, loaded)
}

fn rendered_pixel(loaded: &Loaded, x: u32, y: u32) -> [u8; 3] {
    render_world(&loaded.scene, &world_of(loaded), &Options::default())
        .0
        .pixel(x, y)
}

/// For gouraud samples: the interpolation by the printed weights agrees
/// with the renderer's screen planes.
fn assert_weights_agree(trace: &scanline::explain::PixelTrace) {
    for s in &trace.sample_traces {
        if let Some(Lighting::Gouraud(g)) = s.surface.as_ref().map(|t| &t.lighting) {
            let w: f32 = g.vertices.iter().map(|v| v.weight).sum();
            assert!((w - 1.0).abs() < 1e-5, "weights sum to {w}");
            assert!(
                (g.interpolated - g.renderer).length() < 1e-4,
                "{} vs {}",
                g.interpolated,
                g.renderer
            );
        }
    }
}

fn assert_has(text: &str, line: &str) {
    assert!(text.contains(line), "missing `{line}` in:\n{text}");
}

#[test]
fn explain_prints_the_hand_computed_numbers_at_the_point_modes() {
    for shading in ["flat", "faceted", "phong"] {
        let (_dir, loaded) = quad(shading, 1, 5.0);
        let trace = explain_pixel(&loaded.scene, &world_of(&loaded), 4, 4).unwrap();
        let text = trace.to_string();
        assert_has(&text, "pixel (4, 4) of ");
        assert_has(&text, &format!("{shading} shading, 1 sample a pixel"));
        assert_has(
            &text,
            "won by: model 0 (quad.obj), face 0, triangle of corners 0 1 2, its front",
        );
        assert_has(&text, "depth w = 5.0000");
        assert_has(&text, "P = (0.0000, 0.0000, 0.0000)");
        assert_has(&text, "N = (0.0000, 0.0000, 1.0000)");
        assert_has(&text, "V = normalize(eye - P) = (0.0000, 0.0000, 1.0000)");
        assert_has(
            &text,
            "ambient   Ia*Ka = (0.5000, 0.5000, 0.5000) * (0.2000, 0.6000, 1.0000) = (0.1000, 0.3000, 0.5000)",
        );
        assert_has(&text, "L = normalize(light - P) = (0.6000, 0.0000, 0.8000)");
        assert_has(
            &text,
            "d = |light - P| = 5.0000   c0 + c1*d + c2*d^2 = 2.0000   f_att = min(1, 1/2.0000) = 0.5000",
        );
        assert_has(&text, "N.L = 0.8000   max(0, N.L) = 0.8000");
        assert_has(&text, "R = 2 (N.L) N - L = (-0.6000, 0.0000, 0.8000)");
        assert_has(
            &text,
            "R.V = 0.8000   max(0, R.V)^n = 0.8000^2.0000 = 0.6400",
        );
        assert_has(
            &text,
            "diffuse   f_att*Is*Kd*max(0, N.L)   = 0.5000 * (1.0000, 1.0000, 1.0000) * (0.5000, 0.2500, 1.0000) * 0.8000 = (0.2000, 0.1000, 0.4000)",
        );
        assert_has(
            &text,
            "specular  f_att*Is*Ks*max(0, R.V)^n = 0.5000 * (1.0000, 1.0000, 1.0000) * (0.5000, 0.5000, 0.5000) * 0.6400 = (0.1600, 0.1600, 0.1600)",
        );
        assert_has(
            &text,
            "I = ambient + sum of diffuse + specular = (0.4600, 0.5600, 1.0600)   (before clamping)",
        );
        assert_has(
            &text,
            "I clamped to [0, 1]                     = (0.4600, 0.5600, 1.0000)",
        );
        assert_has(
            &text,
            "8-bit: floor(255*I + 0.5) = floor((117.3000, 142.8000, 255.0000) + 0.5) = (117, 143, 255)",
        );
        assert_eq!(trace.rgb, [117, 143, 255], "{shading}");
        assert!((trace.sum - glam::Vec3::new(0.46, 0.56, 1.06)).length() < 1e-5);
        assert_eq!(trace.rgb, rendered_pixel(&loaded, 4, 4), "{shading}");
    }
}

#[test]
fn explain_prints_the_hand_computed_numbers_for_gouraud() {
    let (_dir, loaded) = quad("gouraud", 1, 5.0);
    let trace = explain_pixel(&loaded.scene, &world_of(&loaded), 4, 4).unwrap();
    let text = trace.to_string();
    // The origin in triangle (-4,-3), (4,-3), (2,3): from y, 3 w2 - 3 (1 -
    // w2) = 0, so w2 = 1/2; from x, -4 w0 + 4 w1 + 1 = 0 with w0 + w1 = 1/2:
    // w1 = 1/8, w0 = 3/8.
    let weights = [0.375, 0.125, 0.5];
    let corners = [[-4.0, -3.0, 0.0], [4.0, -3.0, 0.0], [2.0, 3.0, 0.0]];
    let (ka, kd) = ([0.2, 0.6, 1.0], [0.5, 0.25, 1.0]);
    let mut want = [0.0f64; 3];
    for (k, p) in corners.iter().enumerate() {
        assert_has(
            &text,
            &format!("vertex {k} (corner {k}): weight w{k} = {:.4}", weights[k]),
        );
        assert_has(&text, &format!("P{k} = ({:.4}, {:.4}, 0.0000)", p[0], p[1]));
        // The numbers at the vertex, by hand: light - P = (3 - x, -y, 4).
        let to_l = [3.0 - p[0], -p[1], 4.0];
        let d = (to_l[0] * to_l[0] + to_l[1] * to_l[1] + 16.0f64).sqrt();
        let denom = 1.0 + 0.1 * d + 0.02 * d * d;
        assert_has(
            &text,
            &format!(
                "d = |light - P{k}| = {d:.4}   c0 + c1*d + c2*d^2 = {denom:.4}   f_att = min(1, 1/{denom:.4}) = {:.4}",
                1.0 / denom
            ),
        );
        assert_has(&text, &format!("N.L = {:.4}", 4.0 / d));
        let mut i_k = [0.0; 3];
        for c in 0..3 {
            i_k[c] = phong64(
                *p,
                [0.0, 0.0, 1.0],
                [0.0, 0.0, 5.0],
                [3.0, 0.0, 4.0],
                [1.0, 0.1, 0.02],
                ka[c],
                kd[c],
                0.5,
                2.0,
                0.5,
                1.0,
            );
            want[c] += weights[k] * i_k[c].clamp(0.0, 1.0);
        }
        assert_has(
            &text,
            &format!(
                "I{k} = ambient + sum of diffuse + specular = ({:.4}, {:.4}, {:.4})",
                i_k[0], i_k[1], i_k[2]
            ),
        );
    }
    assert_has(
        &text,
        "weights (perspective-correct: the world barycentrics of P): 0.3750 + 0.1250 + 0.5000 = 1.0000",
    );
    let line = format!("({:.4}, {:.4}, {:.4})", want[0], want[1], want[2]);
    assert_has(
        &text,
        &format!("I = w0*I0' + w1*I1' + w2*I2' (I' the clamped vertex values) = {line}"),
    );
    let bytes = want.map(common::byte);
    assert_has(
        &text,
        &format!("= ({}, {}, {})", bytes[0], bytes[1], bytes[2]),
    );
    assert_eq!(trace.rgb, bytes);
    assert_eq!(trace.rgb, rendered_pixel(&loaded, 4, 4));
    let Some(Lighting::Gouraud(g)) = trace.sample_traces[0]
        .surface
        .as_ref()
        .map(|s| s.lighting.clone())
    else {
        panic!("gouraud lighting expected");
    };
    assert!((g.interpolated - g.renderer).length() < 1e-5);
}

#[test]
fn explain_the_back_of_a_face_negates_its_normal_and_gets_no_specular() {
    // Seen from z = -5 the quad is clockwise on screen: lit with N = -Z,
    // so N.L = -0.8 for the light at z = 4: ambient only.
    for shading in ["flat", "faceted", "gouraud", "phong"] {
        let (_dir, loaded) = quad(shading, 1, -5.0);
        let trace = explain_pixel(&loaded.scene, &world_of(&loaded), 4, 4).unwrap();
        let text = trace.to_string();
        assert_has(&text, "its back (clockwise on screen");
        assert_has(&text, "N = (0.0000, 0.0000, -1.0000)");
        if shading != "gouraud" {
            assert_has(&text, "N.L = -0.8000   max(0, N.L) = 0.0000");
            assert_has(&text, "specular  = (0.0000, 0.0000, 0.0000) (N.L <= 0");
            assert_has(&text, "= (0.1000, 0.3000, 0.5000)   (before clamping)");
        }
        // Ambient only: 0.5 * Ka = (0.1, 0.3, 0.5) -> 25.5 + 0.5, 76.5 + 0.5,
        // 127.5 + 0.5, on the rounding boundaries: gouraud's interpolation
        // of three equal colours may land a float step below them.
        let hand: [u8; 3] = [26, 77, 128];
        if shading == "gouraud" {
            for (h, got) in hand.into_iter().zip(trace.rgb) {
                assert!(h.abs_diff(got) <= 1, "{:?}", trace.rgb);
            }
        } else {
            assert_eq!(trace.rgb, hand, "{shading}");
        }
        assert_eq!(trace.rgb, rendered_pixel(&loaded, 4, 4), "{shading}");
    }
}

#[test]
fn explain_with_two_samples_shows_each_and_equals_the_render() {
    for shading in ["flat", "faceted", "gouraud", "phong"] {
        let (_dir, loaded) = quad(shading, 2, 5.0);
        let world = world_of(&loaded);
        let frame = render_world(&loaded.scene, &world, &Options::default()).0;
        for (x, y) in [(4, 4), (0, 0), (8, 8), (2, 6), (7, 1)] {
            let trace = explain_pixel(&loaded.scene, &world, x, y).unwrap();
            assert_eq!(trace.sample_traces.len(), 4);
            assert_eq!(trace.rgb, frame.pixel(x, y), "{shading} ({x}, {y})");
            let text = trace.to_string();
            // Sample positions (i + (a + 0.5) / 2, j + (b + 0.5) / 2).
            let fx = f64::from(x);
            let fy = f64::from(y);
            assert_has(
                &text,
                &format!("sample 1 of 4 at ({:.4}, {:.4})", fx + 0.25, fy + 0.25),
            );
            assert_has(
                &text,
                &format!("sample 4 of 4 at ({:.4}, {:.4})", fx + 0.75, fy + 0.75),
            );
            assert_has(&text, "pixel: the mean of the 4 clamped samples");
        }
        // Pixel (4,4)'s first sample sees P = ((4.25 - 4.5) * 10/9, -(4.25 -
        // 4.5) * 10/9, 0): a pixel is 10/9 wide at distance 5 with fov 90
        // (up to the snapping of the vertices to 1/256 pixel).
        let trace = explain_pixel(&loaded.scene, &world, 4, 4).unwrap();
        let off = 0.25 * 10.0 / 9.0;
        let want = if shading == "flat" {
            glam::Vec3::ZERO
        } else {
            glam::Vec3::new(-off, off, 0.0)
        };
        let p = trace.sample_traces[0].surface.as_ref().unwrap().geometry.p;
        assert!((p - want).length() < 2e-3, "{shading}: {p} vs {want}");
    }
}

// ---------------------------------------------------------------------
// A bundled model: the torus, two lights (a point light with attenuation
// and a coloured directional one), a sphere, seen close.

fn torus_scene(dir: &Path) -> String {
    format!(
        r#"width = 120
height = 90
background = [0.1, 0.2, 0.3]
ambient = [0.15, 0.1, 0.1]
[camera]
eye = [1.2, 2.2, 2.6]
target = [0.0, 0.0, 0.0]
fov_y_deg = 50.0
[[light]]
position = [2.0, 3.0, 1.5]
attenuation = [0.2, 0.1, 0.05]
[[light]]
direction = [-1.0, -0.5, -0.2]
intensity = [0.2, 0.3, 0.6]
[[model]]
path = "{}"
crease_deg = 60.0
[model.material]
ka = [0.9, 0.6, 0.3]
kd = [0.8, 0.6, 0.3]
ks = [0.6, 0.6, 0.6]
shininess = 24.0
[[sphere]]
center = [0.0, 0.3, 0.0]
radius = 0.3
"#,
        dir.join("torus.obj")
            .display()
            .to_string()
            .replace('\\', "/")
    )
}

fn torus() -> (SceneDir, Loaded) {
    let dir = SceneDir::new(&[("torus.toml", &torus_scene(&models()))]);
    let loaded = dir.load("torus.toml");
    (dir, loaded)
}

#[test]
fn term_images_add_up_to_the_rendered_image_wherever_nothing_was_clamped() {
    let (_dir, base) = torus();
    for shading in Shading::ALL {
        for samples in [1, 2] {
            let loaded = with(&base, shading, samples);
            let (scene, world) = (&loaded.scene, world_of(&loaded));
            let frame = render_world(scene, &world, &Options::default()).0;
            let t = term_images(scene, &world, None).unwrap();
            let full = samples * samples;
            let (mut checked, mut clamped) = (0, 0);
            for k in 0..(scene.width * scene.height) as usize {
                if t.covered[k] != full {
                    continue;
                }
                if t.clamped[k] {
                    clamped += 1;
                    continue;
                }
                let sum = t.ambient[k] + t.diffuse[k] + t.specular[k];
                for (c, s) in sum.to_array().into_iter().enumerate() {
                    assert!((0.0..=1.0).contains(&s), "{s}");
                    let want = (255.0 * s + 0.5).floor();
                    let got = f32::from(frame.rgb[k * 3 + c]);
                    assert!(
                        (got - want).abs() <= 1.0,
                        "{} x{samples}: pixel {k} channel {c}: rendered {got}, terms {sum}",
                        shading.name()
                    );
                }
                checked += 1;
            }
            assert!(checked > 1000, "{}: only {checked} checked", shading.name());
            assert!(clamped > 0, "{}: the highlights clamp", shading.name());
        }
    }
}

#[test]
fn per_light_term_images_sum_to_the_all_lights_ones() {
    let (_dir, base) = torus();
    for shading in [Shading::Faceted, Shading::Gouraud] {
        let loaded = with(&base, shading, 1);
        let (scene, world) = (&loaded.scene, world_of(&loaded));
        let all = term_images(scene, &world, None).unwrap();
        let l0 = term_images(scene, &world, Some(0)).unwrap();
        let l1 = term_images(scene, &world, Some(1)).unwrap();
        assert_eq!(all.factor_light, Some(0));
        assert_eq!(l1.factor_light, Some(1));
        for k in 0..all.diffuse.len() {
            let d = l0.diffuse[k] + l1.diffuse[k] - all.diffuse[k];
            let s = l0.specular[k] + l1.specular[k] - all.specular[k];
            assert!(d.length() < 1e-5 && s.length() < 1e-5, "pixel {k}");
            assert_eq!(all.f_att[k], l0.f_att[k]);
            assert_eq!(all.n_dot_l[k], l0.n_dot_l[k]);
        }
        // The directional light: f_att = 1 on every fully covered pixel.
        for k in 0..l1.f_att.len() {
            if l1.covered[k] == 1 {
                assert!((l1.f_att[k] - 1.0).abs() < 1e-6, "{}", l1.f_att[k]);
            }
        }
        let labels: Vec<&str> = l1.images.iter().map(|(_, l, _)| l.as_str()).collect();
        assert_eq!(
            labels,
            [
                "ambient",
                "diffuse.light1",
                "specular.light1",
                "f_att.light1",
                "n_dot_l.light1",
                "r_dot_v.light1",
                "normals"
            ]
        );
        assert_eq!(all.images[1].1, "diffuse.all-lights");
        assert_eq!(all.images[3].1, "f_att.light0");
        assert_eq!(all.images.len(), Term::ALL.len());
    }
}

#[test]
fn explain_equals_the_render_on_a_grid_of_pixels_of_a_bundled_model() {
    let (_dir, base) = torus();
    for shading in Shading::ALL {
        for samples in [1, 2] {
            let loaded = with(&base, shading, samples);
            let (scene, world) = (&loaded.scene, world_of(&loaded));
            let frame = render_world(scene, &world, &Options::default()).0;
            let mut winners = std::collections::HashSet::new();
            for y in (3..scene.height).step_by(7) {
                for x in (1..scene.width).step_by(9) {
                    let trace = explain_pixel(scene, &world, x, y).unwrap();
                    assert_weights_agree(&trace);
                    for s in &trace.sample_traces {
                        winners.insert(match &s.surface {
                            None => "background",
                            Some(t) => match t.geometry.surface {
                                Surface::Sphere(_) => "sphere",
                                _ => "torus",
                            },
                        });
                    }
                    assert_eq!(
                        trace.rgb,
                        frame.pixel(x, y),
                        "{} x{samples} ({x}, {y})\n{trace}",
                        shading.name()
                    );
                }
            }
            assert_eq!(winners.len(), 3, "{winners:?}");
        }
    }
}

#[test]
fn explain_equals_the_render_2_20_from_the_origin() {
    // The torus scene with its camera, lights, model and sphere moved 2^20
    // away: the renderer lights P - eye, and explain must show the same
    // numbers (and gouraud's weights must still reproduce its planes).
    let (_dir, base) = torus();
    let o = glam::Vec3::splat(2f32.powi(20));
    let mut far = base.clone();
    far.scene.camera.eye += o;
    far.scene.camera.target += o;
    for light in &mut far.scene.lights {
        if let scanline::scene::LightKind::Point(p) = &mut light.kind {
            *p += o;
        }
    }
    for m in &mut far.scene.models {
        m.translate += o;
    }
    for s in &mut far.scene.spheres {
        s.center += o;
    }
    for shading in Shading::ALL {
        let loaded = with(&far, shading, 1);
        let (scene, world) = (&loaded.scene, world_of(&loaded));
        let frame = render_world(scene, &world, &Options::default()).0;
        let mut winners = std::collections::HashSet::new();
        for y in (3..scene.height).step_by(11) {
            for x in (1..scene.width).step_by(13) {
                let trace = explain_pixel(scene, &world, x, y).unwrap();
                assert_weights_agree(&trace);
                for s in &trace.sample_traces {
                    winners.insert(match &s.surface {
                        None => "background",
                        Some(t) => match t.geometry.surface {
                            Surface::Sphere(_) => "sphere",
                            _ => "torus",
                        },
                    });
                }
                assert_eq!(
                    trace.rgb,
                    frame.pixel(x, y),
                    "{} ({x}, {y})\n{trace}",
                    shading.name()
                );
            }
        }
        assert_eq!(winners.len(), 3, "{winners:?}");
    }
}

#[test]
fn explain_pixel_outside_the_image_names_the_flag() {
    let (_dir, loaded) = quad("phong", 1, 5.0);
    let e = explain_pixel(&loaded.scene, &world_of(&loaded), 9, 0)
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("--pixel: 9,0 is outside the 9x9 image"),
        "{e}"
    );
    let e = term_images(&loaded.scene, &world_of(&loaded), Some(1))
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("--light:"), "{e}");
}

// ---------------------------------------------------------------------
// The command line.

fn run(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_scanline"))
        .current_dir(dir)
        .args(args)
        .output()
        .expect("runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn render_terms_writes_one_named_image_per_term() {
    let (dir, _) = torus();
    let o = run(
        dir.dir.path(),
        &["render", "torus.toml", "-o", "t.png", "--terms", "terms"],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let image = scanline::output::read_png(&dir.path("t.png")).unwrap();
    for name in [
        "t.term-ambient.png",
        "t.term-diffuse.all-lights.png",
        "t.term-specular.all-lights.png",
        "t.term-f_att.light0.png",
        "t.term-n_dot_l.light0.png",
        "t.term-r_dot_v.light0.png",
        "t.term-normals.png",
    ] {
        let f = scanline::output::read_png(&dir.path("terms").join(name)).unwrap();
        assert_eq!((f.width, f.height), (image.width, image.height), "{name}");
        assert!(f.rgb.iter().any(|&b| b > 0), "{name} is black");
        assert!(stderr(&o).contains(name), "{}", stderr(&o));
    }
    let o = run(
        dir.dir.path(),
        &["render", "torus.toml", "--terms", "t1", "--light", "1"],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(dir.path("t1/torus.term-n_dot_l.light1.png").is_file());
    assert!(dir.path("t1/torus.term-diffuse.light1.png").is_file());
}

#[test]
fn bad_light_and_pixel_flags_are_usage_errors_naming_the_flag() {
    let (dir, _) = torus();
    let p = dir.dir.path();
    let o = run(p, &["render", "torus.toml", "--terms", "t", "--light", "2"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--light"), "{}", stderr(&o));
    assert!(!dir.path("torus.png").exists(), "nothing written on error");
    let o = run(p, &["render", "torus.toml", "--light", "0"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--terms"), "{}", stderr(&o));
    for (pixel, says) in [
        ("120,10", "outside the 120x90 image"),
        ("10,90", "outside the 120x90 image"),
        ("10", "X,Y"),
        ("a,b", "X,Y"),
    ] {
        let o = run(p, &["explain", "torus.toml", "--pixel", pixel]);
        assert_eq!(o.status.code(), Some(2), "{pixel}: {}", stderr(&o));
        assert!(stderr(&o).contains("--pixel"), "{}", stderr(&o));
        assert!(stderr(&o).contains(says), "{}", stderr(&o));
    }
    let o = run(p, &["explain", "torus.toml"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

#[test]
fn explain_on_the_command_line_prints_the_rendered_bytes() {
    let (dir, _) = torus();
    let p = dir.dir.path();
    for shading in ["flat", "gouraud"] {
        let o = run(
            p,
            &[
                "render",
                "torus.toml",
                "-o",
                "r.png",
                "--shading",
                shading,
                "--samples",
                "2",
            ],
        );
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let frame = scanline::output::read_png(&dir.path("r.png")).unwrap();
        let o = run(
            p,
            &[
                "explain",
                "torus.toml",
                "--pixel",
                "60,45",
                "--shading",
                shading,
                "--samples",
                "2",
            ],
        );
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let text = String::from_utf8_lossy(&o.stdout);
        let [r, g, b] = frame.pixel(60, 45);
        let last = text.lines().last().unwrap();
        assert!(last.starts_with("8-bit: floor(255*I + 0.5)"), "{last}");
        assert!(last.ends_with(&format!("= ({r}, {g}, {b})")), "{last}");
        assert!(text.contains("sample 4 of 4"), "{text}");
        assert!(
            text.contains("light 1: directional along (-1.0000, -0.5000, -0.2000)"),
            "{text}"
        );
        // (1, 0.5, 0.2) / sqrt(1.29)
        assert!(
            text.contains("L = -normalize(direction) = (0.8805, 0.4402, 0.1761)"),
            "{text}"
        );
        assert!(
            text.contains("d = infinite (directional)   f_att = 1"),
            "{text}"
        );
    }
}

#[test]
fn explain_equals_the_render_where_the_near_plane_clips_the_triangles() {
    // A ground plane reaching behind the eye: every triangle is clipped, so
    // the renderer interpolates clipped vertices, and gouraud's weights are
    // still those of the original triangle's corners.
    let obj = "v -50 0 -50\nv 50 0 -50\nv 50 0 50\nv -50 0 50\nf 4 3 2 1\n";
    for shading in Shading::ALL {
        let scene = format!(
            r#"width = 40
height = 30
shading = "{}"
[camera]
eye = [0.0, 1.0, 0.0]
target = [0.0, 0.0, -4.0]
[[light]]
position = [1.0, 2.0, -3.0]
attenuation = [0.0, 0.3, 0.1]
[[model]]
path = "ground.obj"
fit = false
"#,
            shading.name()
        );
        let dir = SceneDir::new(&[("ground.obj", obj), ("s.toml", &scene)]);
        let loaded = dir.load("s.toml");
        let world = world_of(&loaded);
        let (frame, stats) = render_world(&loaded.scene, &world, &Options::default());
        assert!(stats.clipped > 0);
        for y in (0..30).step_by(3) {
            for x in (0..40).step_by(3) {
                let trace = explain_pixel(&loaded.scene, &world, x, y).unwrap();
                assert_eq!(
                    trace.rgb,
                    frame.pixel(x, y),
                    "{} ({x}, {y})",
                    shading.name()
                );
                assert_weights_agree(&trace);
            }
        }
    }
}
