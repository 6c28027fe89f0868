//! One test per SCENE.md rule, through the whole pipeline, each named after
//! the rule. Expected bytes are worked out here from the contract's
//! formulas, not taken from the renderer.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{byte, phong64, render, render_full, SceneDir};
use scanline::prepare::FaceId;
use scanline::render::{Options, Surface};

/// A unit quad in the z = 0 plane facing +Z, counter-clockwise from +Z.
const QUAD: &str = "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nf 1 2 3 4\n";

/// Camera on +Z looking at the origin, light on the axis.
fn head_on(extra: &str) -> String {
    format!(
        "width = 64\nheight = 48\nambient = [0.2, 0.2, 0.2]\n\
         [camera]\neye = [0, 0, 4]\ntarget = [0, 0, 0]\nfov_y_deg = 60\n\
         [[light]]\nposition = [0, 0, 3]\n\
         [[model]]\npath = \"quad.obj\"\nfit = false\n\
         [model.material]\nka = [0.5, 0.5, 0.5]\nkd = [0.6, 0.6, 0.6]\nks = [0.0, 0.0, 0.0]\n{extra}"
    )
}

#[test]
fn flat_shading_lights_the_centroid_with_the_face_normal() {
    let dir = SceneDir::new(&[("quad.obj", QUAD), ("s.toml", &head_on(""))]);
    let f = render(&dir.load("s.toml"));
    // Centroid (0,0,0), N = +Z, light (0,0,3): N.L = 1, d = 3, c = [1,0,0].
    let want = byte(phong64(
        [0.0; 3],
        [0.0, 0.0, 1.0],
        [0.0, 0.0, 4.0],
        [0.0, 0.0, 3.0],
        [1.0, 0.0, 0.0],
        0.5,
        0.6,
        0.0,
        32.0,
        0.2,
        1.0,
    ));
    assert_eq!(want, byte(0.1 + 0.6));
    assert_eq!(f.pixel(32, 24), [want; 3]);
    // Flat: the same colour over the whole face.
    assert_eq!(f.pixel(27, 20), [want; 3]);
    assert_eq!(f.pixel(0, 0), [0; 3], "background");
}

#[test]
fn flat_shading_with_specular_and_attenuation_matches_the_formula() {
    let extra = "";
    let scene = head_on(extra)
        .replace(
            "ks = [0.0, 0.0, 0.0]",
            "ks = [0.3, 0.3, 0.3]\nshininess = 5",
        )
        .replace(
            "position = [0, 0, 3]",
            "position = [1, 2, 3]\nattenuation = [0.5, 0.1, 0.02]",
        )
        .replace("eye = [0, 0, 4]", "eye = [0.5, -0.5, 4]");
    let dir = SceneDir::new(&[("quad.obj", QUAD), ("s.toml", &scene)]);
    let f = render(&dir.load("s.toml"));
    let want = byte(phong64(
        [0.0; 3],
        [0.0, 0.0, 1.0],
        [0.5, -0.5, 4.0],
        [1.0, 2.0, 3.0],
        [0.5, 0.1, 0.02],
        0.5,
        0.6,
        0.3,
        5.0,
        0.2,
        1.0,
    ));
    let got = f.pixel(32, 24);
    assert!(
        got.iter().all(|&g| g.abs_diff(want) <= 1),
        "{got:?} vs {want}"
    );
}

#[test]
fn two_sided_lighting_negates_the_normal_of_a_clockwise_triangle() {
    // The quad seen from behind (eye on -Z): it is clockwise on screen, so
    // it is lit with N = -Z; the light is behind too, so N.L = 1.
    let scene = head_on("")
        .replace("eye = [0, 0, 4]", "eye = [0, 0, -4]")
        .replace("position = [0, 0, 3]", "position = [0, 0, -3]")
        .replace("width = 64", "width = 64\ncull = \"none\"");
    let dir = SceneDir::new(&[("quad.obj", QUAD), ("s.toml", &scene)]);
    assert_eq!(
        render(&dir.load("s.toml")).pixel(32, 24),
        [byte(0.1 + 0.6); 3]
    );
    // With cull = "back" it is not drawn at all.
    let dir = SceneDir::new(&[
        ("quad.obj", QUAD),
        (
            "s.toml",
            &scene.replace("cull = \"none\"", "cull = \"back\""),
        ),
    ]);
    assert_eq!(render(&dir.load("s.toml")).pixel(32, 24), [0; 3]);
}

#[test]
fn nearest_surface_wins_and_exact_ties_go_to_the_earlier_face() {
    // Two identical quads, different materials (by MTL), then a third one
    // nearer. Order in the file decides the tie.
    let obj = "mtllib m.mtl\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nv -0.5 -0.5 0.5\nv 0.5 -0.5 0.5\nv 0.5 0.5 0.5\nv -0.5 0.5 0.5\n\
               usemtl red\nf 1 2 3 4\nusemtl green\nf 2 3 4 1\nusemtl blue\nf 5 6 7 8\n";
    let mtl = "newmtl red\nKa 1 0 0\nKd 0 0 0\nKs 0 0 0\nNs 1\nnewmtl green\nKa 0 1 0\nKd 0 0 0\nKs 0 0 0\nNs 1\nnewmtl blue\nKa 0 0 1\nKd 0 0 0\nKs 0 0 0\nNs 1\n";
    let scene = head_on("").replace("ambient = [0.2, 0.2, 0.2]", "ambient = [1, 1, 1]");
    let dir = SceneDir::new(&[("quad.obj", obj), ("m.mtl", mtl), ("s.toml", &scene)]);
    let loaded = dir.load("s.toml");
    for threads in [1, 2, 7] {
        for band_rows in [1, 16, 0] {
            let (f, _, surfaces) = render_full(
                &loaded,
                &Options {
                    threads,
                    band_rows,
                    ..Options::default()
                },
            );
            assert_eq!(f.pixel(32, 24), [0, 0, 255], "nearest (blue) wins");
            // Outside the blue quad but on the duplicated ones: red, face 0, everywhere.
            for j in 0..48u32 {
                for i in 0..64u32 {
                    let s = surfaces[(j * 64 + i) as usize];
                    if s == (Surface::Face(FaceId { model: 0, face: 1 })) {
                        panic!("the later duplicate won at {i},{j} (threads {threads}, band rows {band_rows})");
                    }
                    if s == (Surface::Face(FaceId { model: 0, face: 0 })) {
                        assert_eq!(f.pixel(i, j), [255, 0, 0]);
                    }
                }
            }
        }
    }
}

/// A fold: two faces share the edge AB and lie on the same side of it,
/// face 0 farther and face 1 nearer. At a pixel centre exactly on AB both
/// cover it (it is a left edge of both) at exactly the same depth, so face
/// 0 wins there though face 1 is nearer everywhere else (SCENE.md
/// "Coverage and depth": planes through the snapped positions, the lower
/// face index on a tie). A and B are at pixel centres, with four more
/// centres between them; in every shading mode, winding, sample count and
/// thread count, and in the reference.
#[test]
fn a_fold_ties_on_its_shared_edge_and_the_lower_face_wins() {
    // Eye at z = 1, 90 degrees, 16 x 16: the point (x, y, 0) is at pixel
    // (8 (x + 1), 8 (1 - y)). A at (4.5, 2.5), B at (9.5, 12.5).
    let (a, b) = ("-0.4375 0.6875 0", "0.1875 -0.5625 0");
    let on_ab = [(5u32, 4u32), (6, 6), (7, 8), (8, 10)];
    let mtl = "newmtl red\nKa 1 0 0\nKd 0 0 0\nKs 0 0 0\nNs 1\nnewmtl green\nKa 0 1 0\nKd 0 0 0\nKs 0 0 0\nNs 1\n";
    let mut seen = 0;
    for winding in 0..4 {
        let far = if winding & 1 == 0 { "1 2 3" } else { "2 1 3" };
        let near = if winding & 2 == 0 { "1 2 4" } else { "2 1 4" };
        let obj = format!(
            "mtllib m.mtl\nv {a}\nv {b}\nv 0.7 -0.2 -0.3\nv 0.6 0.3 0.3\n\
             usemtl red\nf {far}\nusemtl green\nf {near}\n"
        );
        for shading in ["flat", "faceted", "gouraud", "phong"] {
            for samples in [1, 3] {
                let scene = format!(
                    "width = 16\nheight = 16\nsamples = {samples}\nshading = \"{shading}\"\n\
                     cull = \"none\"\nambient = [1, 1, 1]\n\
                     [camera]\neye = [0, 0, 1]\ntarget = [0, 0, 0]\nfov_y_deg = 90\n\
                     [[model]]\npath = \"fold.obj\"\nfit = false\n"
                );
                let dir = SceneDir::new(&[("fold.obj", &obj), ("m.mtl", mtl), ("s.toml", &scene)]);
                let loaded = dir.load("s.toml");
                let reference = scanline::reference::render(&loaded.scene, &loaded.meshes);
                for threads in [1, 2] {
                    for band_rows in [0, 1, 5] {
                        let case = format!("winding {winding}, {shading}, {samples} samples, {threads} threads, band rows {band_rows}");
                        let (f, _, surfaces) = render_full(
                            &loaded,
                            &Options {
                                threads,
                                band_rows,
                                ..Options::default()
                            },
                        );
                        let differ = f
                            .rgb
                            .chunks(3)
                            .zip(reference.rgb.chunks(3))
                            .filter(|(a, b)| a != b)
                            .count();
                        assert_eq!(differ, 0, "{case}: pixels unlike the reference's");
                        // Right of the edge, face 1 (nearer) wins.
                        assert_eq!(f.pixel(7, 4), [0, 255, 0], "{case}");
                        if samples == 1 {
                            for &(i, j) in &on_ab {
                                assert_eq!(
                                    surfaces[(j * 16 + i) as usize],
                                    Surface::Face(FaceId { model: 0, face: 0 }),
                                    "{case}: pixel {i},{j} on the shared edge"
                                );
                                assert_eq!(f.pixel(i, j), [255, 0, 0], "{case}: pixel {i},{j}");
                                seen += 1;
                            }
                        }
                    }
                }
            }
        }
    }
    assert_eq!(seen, 4 * 4 * 2 * 3 * on_ab.len());
}

#[test]
fn models_in_order_break_ties_between_models() {
    let scene = head_on("").replace("ambient = [0.2, 0.2, 0.2]", "ambient = [1, 1, 1]")
        + "[[model]]\npath = \"quad.obj\"\nfit = false\n[model.material]\nka = [0, 1, 0]\nkd = [0, 0, 0]\nks = [0, 0, 0]\n";
    let dir = SceneDir::new(&[("quad.obj", QUAD), ("s.toml", &scene)]);
    let (_, _, surfaces) = render_full(&dir.load("s.toml"), &Options::default());
    assert_eq!(
        surfaces[24 * 64 + 32],
        Surface::Face(FaceId { model: 0, face: 0 })
    );
    assert!(!surfaces.contains(&Surface::Face(FaceId { model: 1, face: 0 })));
}

#[test]
fn no_lights_means_ambient_only_and_an_empty_scene_is_background() {
    let scene = head_on("")
        .replace("[[light]]\nposition = [0, 0, 3]\n", "")
        .replace(
            "ambient = [0.2, 0.2, 0.2]",
            "ambient = [0.2, 0.2, 0.2]\nlight = []",
        );
    let dir = SceneDir::new(&[("quad.obj", QUAD), ("s.toml", &scene)]);
    assert_eq!(render(&dir.load("s.toml")).pixel(32, 24), [byte(0.1); 3]);
    let dir = SceneDir::new(&[(
        "s.toml",
        "width = 8\nheight = 4\nbackground = [0.2, 0.4, 1.0]\n",
    )]);
    let f = render(&dir.load("s.toml"));
    assert!(f.rgb.chunks(3).all(|p| p == [byte(0.2), byte(0.4), 255]));
}

#[test]
fn directional_light_uses_minus_direction_and_no_attenuation() {
    let scene = head_on("").replace(
        "position = [0, 0, 3]",
        "direction = [0, -1, -1]\nattenuation = [0, 0, 5]",
    );
    let dir = SceneDir::new(&[("quad.obj", QUAD), ("s.toml", &scene)]);
    // L = (0, 1, 1)/sqrt 2, N.L = 1/sqrt 2, f_att = 1.
    assert_eq!(
        render(&dir.load("s.toml")).pixel(32, 24),
        [byte(0.1 + 0.6 * std::f64::consts::FRAC_1_SQRT_2); 3]
    );
}

#[test]
fn a_face_with_a_zero_normal_covers_nothing() {
    let obj = "v -1 -1 0\nv 1 -1 0\nv 0 1 0\nv 2 2 0\nf 1 2 2\nf 1 1 1\nf 1 2 4 2\n";
    let dir = SceneDir::new(&[("quad.obj", obj), ("s.toml", &head_on(""))]);
    let (f, stats, _) = render_full(&dir.load("s.toml"), &Options::default());
    assert!(f.rgb.iter().all(|&b| b == 0), "nothing drawn");
    assert_eq!(
        stats.triangles_in, 0,
        "degenerate faces are not triangulated"
    );
}

#[test]
fn concave_polygons_are_filled_exactly_not_fanned() {
    // An arrow whose vertex 0 is the reflex notch: the fan from 0 would
    // cover the notch.
    let obj = "v 0 0.5 0\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nf 1 2 3 4 5\n";
    let scene = head_on("").replace("width = 64\nheight = 48", "width = 100\nheight = 100");
    let dir = SceneDir::new(&[("quad.obj", obj), ("s.toml", &scene)]);
    let f = render(&dir.load("s.toml"));
    // The notch is the triangle (-1,1), (0,0.5), (-1,-1) region between
    // x = -1 and the notch tip; a point at (-0.8, 0.5) world is in it.
    // At distance 4 with fov 60 the half-height is 4 tan 30 = 2.309.
    let to_px = |x: f64, y: f64| {
        let half = 4.0 * (30f64).to_radians().tan();
        (
            ((x / half + 1.0) / 2.0 * 100.0) as u32,
            ((1.0 - y / half) / 2.0 * 100.0) as u32,
        )
    };
    let (i, j) = to_px(-0.8, 0.3);
    assert_eq!(f.pixel(i, j), [0; 3], "the notch is not filled");
    let (i, j) = to_px(0.5, 0.0);
    assert_ne!(f.pixel(i, j), [0; 3], "the body is filled");
    // Area: 4 - 1 = 3 world units^2; 1 world unit = 100/4.619 px.
    let covered = f.rgb.chunks(3).filter(|p| p[0] != 0).count() as f64;
    let want = 3.0 * (100.0 / (2.0 * 4.0 * (30f64).to_radians().tan())).powi(2);
    assert!((covered - want).abs() < 0.05 * want, "{covered} vs {want}");
}

#[test]
fn auto_culling_never_changes_the_image() {
    for model in [
        "cube.obj",
        "icosphere.obj",
        "torus.obj",
        "menger.obj",
        "default.obj",
    ] {
        let path = common::models().join(model);
        let text = std::fs::read_to_string(&path).unwrap();
        for eye in ["[2.2, 1.6, 3.8]", "[0.1, 0.2, 0.3]", "[0.0, 0.0, 1.05]"] {
            let scene = format!("width = 120\nheight = 90\ncull = \"auto\"\n[camera]\neye = {eye}\nnear = 0.01\n[[model]]\npath = \"m.obj\"\n");
            let dir = SceneDir::new(&[("m.obj", &text), ("s.toml", &scene)]);
            let loaded = dir.load("s.toml");
            let (auto, auto_stats, _) = render_full(&loaded, &Options::default());
            let (none, _, _) = render_full(
                &loaded,
                &Options {
                    auto_cull: false,
                    ..Options::default()
                },
            );
            assert_eq!(auto, none, "{model} from {eye}");
            // Auto culls what it can prove safe: closed, outward and
            // star-shaped meshes (the cube and the sphere) seen from outside.
            if eye.starts_with("[2.2") && (model == "cube.obj" || model == "icosphere.obj") {
                assert!(
                    auto_stats.culled > 0,
                    "{model}: a closed star-shaped mesh seen from outside is culled"
                );
            }
        }
    }
}

/// A UV sphere of 160 x 80 (25 280 triangles, closed, outward, star
/// shaped): snapped to 1/256 pixel, a back face beside the silhouette can
/// come out nearer than the front face over it at a sample (1 pixel in
/// each of these two views at 1080p, found among 120 random ones), so
/// culling it would change the image. `auto` checks every back face it
/// culled against the finished depths and draws such a frame again
/// without culling: the same bytes as `cull = "none"`, in every mode.
#[test]
fn auto_culling_is_exact_at_a_silhouette_where_snapping_shows_a_back_face() {
    let (n, m) = (160, 80);
    let mut obj = String::from("v 0.000000000 1.000000000 0.000000000\n");
    for i in 1..m {
        let ph = std::f64::consts::PI * f64::from(i) / f64::from(m);
        for j in 0..n {
            let th = 2.0 * std::f64::consts::PI * f64::from(j) / f64::from(n);
            obj += &format!(
                "v {:.9} {:.9} {:.9}\n",
                ph.sin() * th.cos(),
                ph.cos(),
                ph.sin() * th.sin()
            );
        }
    }
    obj += "v 0.000000000 -1.000000000 0.000000000\n";
    let at = |i: u32, j: u32| 2 + (i - 1) * n + j % n;
    let last = 2 + (m - 1) * n;
    for j in 0..n {
        obj += &format!("f 1 {} {}\n", at(1, j + 1), at(1, j));
    }
    for i in 1..m - 1 {
        for j in 0..n {
            let (a, b, c, d) = (at(i, j), at(i, j + 1), at(i + 1, j + 1), at(i + 1, j));
            obj += &format!("f {a} {b} {c}\nf {a} {c} {d}\n");
        }
    }
    for j in 0..n {
        obj += &format!("f {last} {} {}\n", at(m - 1, j), at(m - 1, j + 1));
    }
    for (eye, redrawn) in [
        (
            "[-1.7133635775734763, -3.554606759611441, 3.783366997479984]",
            true,
        ),
        (
            "[-2.4774102075986484, -3.2123323894796587, 0.9820781869402025]",
            true,
        ),
        (
            "[-2.2691319184359964, -0.8636988499739666, 0.5371256803074496]",
            false,
        ),
    ] {
        for shading in ["flat", "phong"] {
            let scene = |cull: &str| {
                format!(
                    "width = 1920\nheight = 1080\nshading = \"{shading}\"\ncull = \"{cull}\"\n\
                     [camera]\neye = {eye}\ntarget = [0, 0, 0]\n[[model]]\npath = \"m.obj\"\n"
                )
            };
            let dir = SceneDir::new(&[
                ("m.obj", &obj),
                ("auto.toml", &scene("auto")),
                ("none.toml", &scene("none")),
            ]);
            let auto = dir.load("auto.toml");
            let world = scanline::render::World::new(&auto, shading == "phong");
            let (f, stats) =
                scanline::render::render_world(&auto.scene, &world, &Options::default());
            let none = dir.load("none.toml");
            let (g, _) = scanline::render::render_world(&none.scene, &world, &Options::default());
            assert!(
                f == g,
                "{shading} from {eye}: auto culling changed the image"
            );
            // Drawn again without culling exactly where culling mattered.
            assert_eq!(
                stats.culled == 0,
                redrawn,
                "{shading} from {eye}: {stats:?}"
            );
        }
    }
}

#[test]
fn auto_culling_is_off_inside_a_closed_mesh() {
    let cube = std::fs::read_to_string(common::models().join("cube.obj")).unwrap();
    let scene = "width = 64\nheight = 48\n[camera]\neye = [0.2, 0.1, 0.3]\ntarget = [0, 0, -1]\n[[light]]\nposition = [0, 0, 0]\n[[model]]\npath = \"m.obj\"\n";
    let dir = SceneDir::new(&[("m.obj", &cube), ("s.toml", scene)]);
    let (f, stats, _) = render_full(&dir.load("s.toml"), &Options::default());
    assert_eq!(stats.culled, 0);
    assert!(
        f.rgb.chunks(3).all(|p| p != [0, 0, 0]),
        "inside the cube every pixel sees a wall"
    );
}

#[test]
fn triangles_crossing_the_camera_plane_are_clipped_not_dropped() {
    // A ground plane from far behind the eye to far ahead.
    let obj = "v -100 -1 -100\nv 100 -1 -100\nv 100 -1 100\nv -100 -1 100\nf 1 4 3 2\n";
    let scene = "width = 64\nheight = 48\n[camera]\neye = [0, 0, 0]\ntarget = [0, 0, -1]\nfar = 1000\n[[light]]\ndirection = [0, -1, 0]\n[[model]]\npath = \"g.obj\"\nfit = false\n[model.material]\nks = [0, 0, 0]\n";
    let dir = SceneDir::new(&[("g.obj", obj), ("s.toml", scene)]);
    let (f, stats, _) = render_full(&dir.load("s.toml"), &Options::default());
    assert!(stats.clipped > 0);
    // Below the horizon everything is ground, above it nothing.
    for i in 0..64 {
        assert_ne!(
            f.pixel(i, 47),
            [0; 3],
            "ground at the bottom row, column {i}"
        );
        assert_eq!(f.pixel(i, 0), [0; 3], "sky at the top row, column {i}");
    }
    // Flat: N = +Y (the face turns counter-clockwise seen from above), L = +Y.
    assert_eq!(f.pixel(32, 47), [byte(0.1 * 0.8 + 0.8); 3]);
}

#[test]
fn fit_centres_the_bounding_box_and_scales_the_largest_extent_to_two() {
    let far_away =
        "v 1000 2000 3000\nv 1010 2000 3000\nv 1010 2005 3000\nv 1000 2005 3000\nf 1 2 3 4\n";
    let at_origin = "v -1 -0.5 0\nv 1 -0.5 0\nv 1 0.5 0\nv -1 0.5 0\nf 1 2 3 4\n";
    let scene = "width = 64\nheight = 48\n[[model]]\npath = \"m.obj\"\n";
    let a = SceneDir::new(&[("m.obj", far_away), ("s.toml", scene)]);
    let b = SceneDir::new(&[
        ("m.obj", at_origin),
        (
            "s.toml",
            &scene.replace("path = \"m.obj\"", "path = \"m.obj\"\nfit = false"),
        ),
    ]);
    assert_eq!(render(&a.load("s.toml")), render(&b.load("s.toml")));
}

#[test]
fn mtl_keys_fall_back_to_the_model_material_one_by_one() {
    let obj = "mtllib m.mtl\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nusemtl half\nf 1 2 3 4\n";
    // Only Ka given: Kd, Ks, Ns come from the scene's material.
    let mtl = "newmtl half\nKa 1 0 0.5\n";
    let dir = SceneDir::new(&[("quad.obj", obj), ("m.mtl", mtl), ("s.toml", &head_on(""))]);
    let loaded = dir.load("s.toml");
    assert!(loaded
        .warnings
        .iter()
        .any(|w| w.0.contains("has no Kd, Ks, Ns")));
    let f = render(&loaded);
    assert_eq!(
        f.pixel(32, 24),
        [byte(0.2 + 0.6), byte(0.6), byte(0.1 + 0.6)]
    );
}

/// A flat colour keeps its byte at every sample count: the pixel is the
/// mean of equal samples. Summed in f32 and multiplied by `1 / (s * s)`,
/// background 0.1 came out 25 at 5 x 5 to 9 x 9 samples (26 at one), and
/// 0.3 came out 76 at 3 x 3 (77); the reference's `sum * (1 / 49)` gave
/// 0.5 the byte 127 at 7 x 7 (128).
#[test]
fn a_flat_colour_has_the_same_byte_at_every_sample_count() {
    let mut scenes = Vec::new();
    for s in 1..=16 {
        scenes.push((
            format!("s{s}.toml"),
            format!("width = 2\nheight = 2\nsamples = {s}\nbackground = [0.1, 0.3, 0.5]\n"),
        ));
    }
    let files: Vec<(&str, &str)> = scenes
        .iter()
        .map(|(n, t)| (n.as_str(), t.as_str()))
        .collect();
    let dir = SceneDir::new(&files);
    for s in 1..=16 {
        let loaded = dir.load(&format!("s{s}.toml"));
        let f = render(&loaded);
        assert!(
            f.rgb.chunks(3).all(|p| p == [26, 77, 128]),
            "{s} x {s} samples: {:?}",
            &f.rgb[..3]
        );
        let r = scanline::reference::render(&loaded.scene, &loaded.meshes);
        assert!(
            r.rgb.chunks(3).all(|p| p == [26, 77, 128]),
            "reference, {s} x {s} samples: {:?}",
            &r.rgb[..3]
        );
    }
}

#[test]
fn samples_average_clamped_intensities_and_half_covered_pixels_get_half() {
    // A black quad whose right edge runs through the middle of pixel
    // column 32 (x = 32.5 px), so 2 of its 4 sample columns (s = 4, at
    // 32.125, 32.375, 32.625, 32.875) are inside.
    let scene = |s: u32| {
        format!(
            "width = 64\nheight = 48\nsamples = {s}\nbackground = [1, 1, 1]\nlight = []\nambient = [0, 0, 0]\n\
             [camera]\neye = [0, 0, 4]\nfov_y_deg = 60\n[[model]]\npath = \"quad.obj\"\nfit = false\n"
        )
    };
    // One pixel is 2*4*tan(30)/48 world units; the edge at 32.5 px is
    // x = 0.5 px right of the centre line.
    let px = 2.0 * 4.0 * (30f64).to_radians().tan() / 48.0;
    let x = 0.5 * px;
    let obj = format!("v -3 -3 0\nv {x} -3 0\nv {x} 3 0\nv -3 3 0\nf 1 2 3 4\n");
    let dir = SceneDir::new(&[
        ("quad.obj", &obj),
        ("s4.toml", &scene(4)),
        ("s1.toml", &scene(1)),
    ]);
    let f4 = render(&dir.load("s4.toml"));
    assert_eq!(f4.pixel(31, 24), [0; 3], "fully covered: black");
    assert_eq!(
        f4.pixel(32, 24),
        [byte(0.5); 3],
        "half covered: half of white"
    );
    assert_eq!(f4.pixel(33, 24), [255; 3], "uncovered: background");
    let f1 = render(&dir.load("s1.toml"));
    assert_eq!(
        (f1.pixel(31, 24), f1.pixel(33, 24)),
        ([0; 3], [255; 3]),
        "s = 1"
    );
}

#[test]
fn auto_culling_is_off_for_a_closed_mesh_that_passes_through_itself() {
    // Regression (found by the property tests): the torus with one vertex
    // pulled towards the centre (w = 83) is still closed and outward, but its
    // spikes cross the tube, so back faces show from outside.
    let torus = std::fs::read_to_string(common::models().join("torus.obj")).unwrap();
    let mut lines: Vec<String> = torus.lines().map(str::to_string).collect();
    let k = lines.iter().position(|l| l.starts_with("v ")).unwrap() + 500;
    lines[k].push_str(" 83");
    let dented = lines.join("\n");
    for (w, h) in [(32, 24), (120, 90)] {
        let scene = format!("width = {w}\nheight = {h}\n[[model]]\npath = \"m.obj\"\n");
        let dir = SceneDir::new(&[("m.obj", &dented), ("s.toml", &scene)]);
        let loaded = dir.load("s.toml");
        let (auto, stats, _) = render_full(&loaded, &Options::default());
        let (none, _, _) = render_full(&loaded, &Options::NO_SHORTCUTS);
        assert_eq!(stats.culled, 0);
        assert_eq!(auto, none);
    }
}

#[test]
fn a_model_outside_the_view_is_rejected_whole_with_the_same_image() {
    // The torus in view, one copy behind the eye and one far to the side;
    // the bounding-box rejection must give the same bytes and counts as
    // rejecting each triangle by its vertices.
    let text = std::fs::read_to_string(common::models().join("torus.obj")).unwrap();
    let scene = "width = 120\nheight = 90\n[camera]\neye = [0, 0, 4]\ntarget = [0, 0, 0]\n\
        [[model]]\npath = \"m.obj\"\n\
        [[model]]\npath = \"m.obj\"\ntranslate = [0, 0, 9]\n\
        [[model]]\npath = \"m.obj\"\ntranslate = [40, 0, 0]\n";
    let dir = SceneDir::new(&[("m.obj", &text), ("s.toml", scene)]);
    let loaded = dir.load("s.toml");
    let (whole, whole_stats, whole_ids) = render_full(&loaded, &Options::default());
    let (each, each_stats, each_ids) = render_full(
        &loaded,
        &Options {
            bounds_reject: false,
            ..Options::default()
        },
    );
    assert_eq!(whole, each);
    assert_eq!(whole_ids, each_ids);
    assert_eq!(whole_stats, each_stats);
    let per_model = whole_stats.triangles_in / 3;
    assert!(
        whole_stats.rejected >= 2 * per_model,
        "the two hidden copies are rejected: {whole_stats:?}"
    );
    assert!(whole_stats.drawn > 0, "the copy in view is drawn");
}

/// Phong's interpolated normal is exactly zero halfway between opposite
/// vertex normals (SCENE.md: "an interpolated phong normal of zero length
/// is replaced by the face's normal"). The reference's f64 weights there
/// are 0.5 give or take 1e-17, and it lit the noise-sized sum as a
/// direction: 7 of 24 pixels of column 32 off by up to 244 levels. Found
/// by session 13's lighting sweep.
#[test]
fn a_phong_normal_that_cancels_exactly_takes_the_face_normal_in_the_reference() {
    let obj = "v -4 3 0\nv -4 -3 0\nv 4.125 3 0\nvn 1 0 0\nvn 1 0 0\nvn -1 0 0\nf 1//1 2//2 3//3\n";
    let scene = |shading: &str| {
        format!(
            "width = 64\nheight = 48\nshading = \"{shading}\"\n[camera]\neye = [0, 0, 3]\n\
             fov_y_deg = 90\n[[light]]\nposition = [0, 0, 2]\n[[model]]\npath = \"z.obj\"\n\
             fit = false\n[model.material]\nka = [0.2, 0.3, 0.4]\nkd = [0.7, 0.5, 0.3]\n\
             ks = [0.6, 0.6, 0.6]\nshininess = 20.0\n"
        )
    };
    let dir = SceneDir::new(&[
        ("z.obj", obj),
        ("p.toml", &scene("phong")),
        ("f.toml", &scene("faceted")),
    ]);
    let (phong, faceted) = (dir.load("p.toml"), dir.load("f.toml"));
    let fast = render(&phong);
    let reference = scanline::reference::render(&phong.scene, &phong.meshes);
    let flat_face = scanline::reference::render(&faceted.scene, &faceted.meshes);
    let mut covered = 0;
    for y in 0..48u32 {
        // Pixel centre 32.5 is halfway to vertex 3 (x = 65 px): N = 0.
        let o = ((y * 64 + 32) * 3) as usize;
        if fast.rgb[o..o + 3] == [0, 0, 0] {
            continue;
        }
        covered += 1;
        assert_eq!(
            reference.rgb[o..o + 3],
            flat_face.rgb[o..o + 3],
            "reference, row {y}"
        );
        assert_eq!(fast.rgb[o..o + 3], flat_face.rgb[o..o + 3], "fast, row {y}");
    }
    assert!(covered >= 20, "{covered}");
}
