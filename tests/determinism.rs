//! Determinism (ARCHITECTURE.md habit 7, SCENE.md "Exactness of every
//! shortcut"): threads 1, 2, 7; band heights 1, 16 and full; every shortcut
//! on and off: identical bytes, for every generated model, every shading
//! mode, samples 1 and 2, with and without spheres.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{render_full, SceneDir};
use scanline::render::Options;

fn variants() -> Vec<(&'static str, Options)> {
    let d = Options::default();
    vec![
        ("threads 1", Options { threads: 1, ..d }),
        ("threads 2", Options { threads: 2, ..d }),
        ("threads 7", Options { threads: 7, ..d }),
        ("band rows 1", Options { band_rows: 1, ..d }),
        ("band rows 16", Options { band_rows: 16, ..d }),
        (
            "one band",
            Options {
                band_rows: u32::MAX,
                ..d
            },
        ),
        (
            "not deferred",
            Options {
                deferred: false,
                ..d
            },
        ),
        (
            "eager flat",
            Options {
                lazy_flat: false,
                ..d
            },
        ),
        (
            "no auto cull",
            Options {
                auto_cull: false,
                ..d
            },
        ),
        (
            "all terms",
            Options {
                skip_terms: false,
                ..d
            },
        ),
        (
            "spans only",
            Options {
                small_triangles: false,
                ..d
            },
        ),
        (
            "no bounds reject",
            Options {
                bounds_reject: false,
                ..d
            },
        ),
        (
            "both sides lit",
            Options {
                one_side: false,
                ..d
            },
        ),
        (
            "colours when first won",
            Options {
                eager_front: false,
                ..d
            },
        ),
        (
            "spans on four lanes",
            Options {
                small_triangles: false,
                wide8: false,
                ..d
            },
        ),
        (
            "every corner lit",
            Options {
                vertex_light_table: false,
                ..d
            },
        ),
        (
            "no prefetch",
            Options {
                prefetch: false,
                ..d
            },
        ),
        (
            "back faces in draw order",
            Options {
                hide_backs: false,
                ..d
            },
        ),
        (
            "clear every sample",
            Options {
                clear_touched: false,
                ..d
            },
        ),
        ("no shortcuts", Options::NO_SHORTCUTS),
    ]
}

#[test]
fn every_layout_and_shortcut_gives_the_same_bytes() {
    let spheres = "[[sphere]]\ncenter = [0.6, 0.3, 0.4]\nradius = 0.5\n[[sphere]]\ncenter = [0, 0, 3.6]\nradius = 0.5\n";
    for model in [
        "cube.obj",
        "icosphere.obj",
        "torus.obj",
        "concave.obj",
        "menger.obj",
        "default.obj",
    ] {
        let text = std::fs::read_to_string(common::models().join(model)).unwrap();
        for shading in ["flat", "faceted", "gouraud", "phong"] {
            for samples in [1, 2] {
                let with_spheres = model == "torus.obj" || model == "cube.obj";
                let scene = format!(
                    "width = 97\nheight = 61\nshading = \"{shading}\"\nsamples = {samples}\n\
                     [[light]]\nposition = [4, 5, 6]\n[[light]]\ndirection = [1, -1, 0]\nintensity = [0.3, 0.2, 0.1]\n\
                     [[model]]\npath = \"m.obj\"\n{}",
                    if with_spheres { spheres } else { "" }
                );
                let dir = SceneDir::new(&[("m.obj", &text), ("s.toml", &scene)]);
                let loaded = dir.load("s.toml");
                let (base, _, base_surfaces) = render_full(&loaded, &Options::default());
                assert!(
                    base.rgb.iter().any(|&b| b != 0),
                    "{model} {shading}: something is drawn"
                );
                // Without the per-sample winners (which some fast paths skip).
                let world = scanline::render::World::new(&loaded, true);
                for (what, opts) in variants() {
                    let (plain, _) = scanline::render::render_world(&loaded.scene, &world, &opts);
                    assert!(
                        plain == base,
                        "{model} {shading} s={samples}: {what} (no winners) changed the image"
                    );
                    let (f, _, surfaces) = render_full(&loaded, &opts);
                    assert!(
                        f == base,
                        "{model} {shading} s={samples}: {what} changed the image"
                    );
                    assert!(
                        surfaces == base_surfaces,
                        "{model} {shading} s={samples}: {what} changed a winner"
                    );
                }
            }
        }
    }
}

#[test]
fn deferred_shading_shades_each_visible_sample_once_and_flat_only_winning_faces() {
    let text = std::fs::read_to_string(common::models().join("menger.obj")).unwrap();
    for shading in ["flat", "phong"] {
        let scene = format!("width = 160\nheight = 120\nshading = \"{shading}\"\ncull = \"none\"\n[[model]]\npath = \"m.obj\"\n");
        let dir = SceneDir::new(&[("m.obj", &text), ("s.toml", &scene)]);
        let (_, stats, surfaces) = render_full(&dir.load("s.toml"), &Options::default());
        let covered = surfaces
            .iter()
            .filter(|s| **s != scanline::render::Surface::Background)
            .count() as u64;
        assert!(
            stats.samples_written > covered,
            "the menger sponge has overdraw"
        );
        if shading == "flat" {
            // A run of pixels won by one face shares one colour lookup.
            assert!(stats.samples_shaded <= covered && stats.samples_shaded > 0);
            let winners: std::collections::HashSet<_> = surfaces
                .iter()
                .filter(|s| **s != scanline::render::Surface::Background)
                .collect();
            assert!(
                stats.faces_shaded <= 2 * winners.len() as u64
                    && stats.faces_shaded >= winners.len() as u64,
                "{} face colours for {} winning faces",
                stats.faces_shaded,
                winners.len()
            );
        } else {
            assert_eq!(stats.samples_shaded, covered, "phong shades winners only");
        }
        let (_, eager, _) = render_full(&dir.load("s.toml"), &Options::NO_SHORTCUTS);
        assert_eq!(
            eager.samples_shaded, eager.samples_written,
            "without deferral every store is shaded"
        );
    }
}

#[test]
fn a_renderer_reused_for_many_frames_gives_each_frame_its_own_bytes() {
    // One renderer for more frames than the flat colour cache has
    // generations (255). Frame 0 sees the torus from one side under one
    // light; frames 1 to 254 from another side; frame 255 (the first
    // generation again) from the first side under another light: a colour
    // left from frame 0 would show there. Every frame must equal a fresh
    // render of its scene, with colours made at setup and without.
    use scanline::frame::Frame;
    use scanline::render::{Loaded, Renderer, World};
    let text = std::fs::read_to_string(common::models().join("torus.obj")).unwrap();
    let scene = |eye: &str, x: f32| {
        format!(
            "width = 48\nheight = 36\nshading = \"flat\"\nbackground = [0.1, 0.2, 0.3]\n\
             [camera]\neye = {eye}\n[[light]]\nposition = [{x}, 2, 3]\n[[model]]\npath = \"m.obj\"\n"
        )
    };
    let scenes = [
        scene("[0, 0, 4]", -3.0),
        scene("[0, 0, -4]", 1.0),
        scene("[0, 0, 4]", 4.0),
    ];
    let dir = SceneDir::new(&[
        ("m.obj", &text),
        ("0.toml", &scenes[0]),
        ("1.toml", &scenes[1]),
        ("2.toml", &scenes[2]),
    ]);
    let loaded: Vec<Loaded> = ["0.toml", "1.toml", "2.toml"]
        .iter()
        .map(|f| dir.load(f))
        .collect();
    let worlds: Vec<World> = loaded.iter().map(|l| World::new(l, false)).collect();
    for eager_front in [false, true] {
        let options = Options {
            eager_front,
            ..Options::default()
        };
        let fresh: Vec<Frame> = loaded
            .iter()
            .zip(&worlds)
            .map(|(l, w)| Renderer::new(1).render(&l.scene, w, &options).0)
            .collect();
        assert_ne!(fresh[0], fresh[2], "the light moved");
        let mut renderer = Renderer::new(2);
        let mut frame = Frame::new(0, 0);
        for k in 0..300 {
            let i = match k {
                0 => 0,
                255.. => {
                    if k % 2 == 1 {
                        2
                    } else {
                        0
                    }
                }
                _ => 1,
            };
            renderer.render_into(&loaded[i].scene, &worlds[i], &options, &mut frame);
            assert_eq!(
                frame, fresh[i],
                "frame {k} (scene {i}, eager_front {eager_front})"
            );
        }
    }
}

/// Back faces drawn after the others ([`Options::hide_backs`], the direct
/// flat path): a double-sided quad (the same corners in both windings, two
/// materials) ties at every sample, and the face earlier in the file wins
/// whichever side it is; an open tube seen at a slant shows its far wall's
/// inside (back faces, drawn) above its near wall, which hides the rest
/// (back faces skipped). The same bytes as in draw order, either way.
#[test]
fn back_faces_drawn_last_keep_ties_and_show_insides() {
    let mtl =
        "newmtl red\nKa 0 0 0\nKd 1 0 0\nKs 0 0 0\nnewmtl green\nKa 0 0 0\nKd 0 1 0\nKs 0 0 0\n";
    let corners = "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\n";
    let in_order = Options {
        hide_backs: false,
        ..Options::default()
    };
    for (faces, first) in [
        ("usemtl red\nf 1 2 3 4\nusemtl green\nf 4 3 2 1\n", [1, 0]),
        ("usemtl green\nf 4 3 2 1\nusemtl red\nf 1 2 3 4\n", [0, 1]),
    ] {
        let obj = format!("mtllib m.mtl\n{corners}{faces}");
        let scene = "width = 40\nheight = 30\nshading = \"flat\"\ncull = \"none\"\n\
                     [camera]\neye = [0, 0, 4]\ntarget = [0, 0, 0]\n\
                     [[light]]\nposition = [0, 0, 5]\n[[model]]\npath = \"m.obj\"\n";
        let dir = SceneDir::new(&[("m.obj", &obj), ("m.mtl", mtl), ("s.toml", scene)]);
        let loaded = dir.load("s.toml");
        let world = scanline::render::World::new(&loaded, false);
        let (fast, _) = scanline::render::render_world(&loaded.scene, &world, &Options::default());
        let (plain, _) = scanline::render::render_world(&loaded.scene, &world, &in_order);
        assert!(fast == plain, "{faces}: a tie changed");
        // A renderer that saw the tie draws this world's later frames in
        // order at once, trying the back faces last again after 32: the
        // same bytes in every frame, nothing hidden.
        let mut renderer = scanline::render::Renderer::new(1);
        for k in 0..70 {
            let (again, stats) = renderer.render(&loaded.scene, &world, &Options::default());
            assert!(again == plain, "{faces}: frame {k}");
            assert_eq!(stats.hidden, 0, "{faces}: frame {k}");
        }
        let centre = (15 * 40 + 20) * 3;
        let [r, g] = [fast.rgb[centre], fast.rgb[centre + 1]];
        assert!(
            (r > 0) == (first[0] == 1) && (g > 0) == (first[1] == 1),
            "{faces}: the first face wins the tie, got {r} {g}"
        );
    }
    let obj = open_tube();
    let scene = |cull: &str| {
        format!(
            "width = 120\nheight = 90\nshading = \"flat\"\ncull = \"{cull}\"\n\
             [camera]\neye = [0, 3.5, 3.5]\ntarget = [0, 0, 0]\n\
             [[light]]\nposition = [2, 5, 4]\n[[model]]\npath = \"m.obj\"\n"
        )
    };
    let dir = SceneDir::new(&[
        ("m.obj", &obj),
        ("auto.toml", &scene("auto")),
        ("back.toml", &scene("back")),
    ]);
    let loaded = dir.load("auto.toml");
    let world = scanline::render::World::new(&loaded, false);
    let (fast, stats) = scanline::render::render_world(&loaded.scene, &world, &Options::default());
    let (plain, plain_stats) = scanline::render::render_world(&loaded.scene, &world, &in_order);
    assert!(fast == plain, "the tube changed");
    assert!(stats.hidden > 0, "some of the far wall is hidden");
    assert_eq!(plain_stats.hidden, 0);
    assert!(stats.samples_tested < plain_stats.samples_tested);
    let culled = dir.load("back.toml");
    let (no_backs, _) = scanline::render::render_world(
        &culled.scene,
        &scanline::render::World::new(&culled, false),
        &Options::default(),
    );
    assert!(no_backs != fast, "the tube's inside shows");
}

/// An open tube along y, radius 1, 48 sides, outward faces (quads).
fn open_tube() -> String {
    let mut obj = String::new();
    for k in 0..48 {
        let a = std::f64::consts::TAU * f64::from(k) / 48.0;
        obj += &format!(
            "v {} -1 {}\nv {} 1 {}\n",
            a.cos(),
            a.sin(),
            a.cos(),
            a.sin()
        );
    }
    for k in 0..48 {
        let (b0, t0, b1, t1) = (
            2 * k + 1,
            2 * k + 2,
            (2 * k + 2) % 96 + 1,
            (2 * k + 3) % 96 + 1,
        );
        obj += &format!("f {b0} {t0} {t1} {b1}\n");
    }
    obj
}

/// Frames shaded after their depth pass, with a power of two samples a
/// pixel side, keep back faces unset too ([`Options::hide_backs`])
/// and set up in a band those it cannot prove hidden, their attribute
/// planes with them (`Late`, with ids of their own): the slanted open tube
/// (its far wall's inside shows above the near wall, the rest hidden) and
/// a double-sided quad (which ties everywhere: drawn again in order), at
/// one sample and 2x2 (flat: its direct path at one, late faces at 2x2), in bands
/// of 8 rows on one and two threads, with and without gouraud's one-side
/// lighting and vertex light table, and over frames of one renderer whose
/// view moves: the bytes of the draw order.
#[test]
fn back_faces_set_up_late_keep_every_modes_bytes() {
    let tube = open_tube();
    let quad = "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nf 1 2 3 4\nf 4 3 2 1\n";
    for shading in ["flat", "faceted", "gouraud", "phong"] {
        for samples in [1, 2] {
            for (name, obj, eye) in [
                ("tube", tube.as_str(), "[0, 3.5, 3.5]"),
                ("tube from below", tube.as_str(), "[0.4, -3, 3.2]"),
                ("quad", quad, "[0.3, 0.2, 4]"),
            ] {
                let scene = format!(
                    "width = 120\nheight = 90\nshading = \"{shading}\"\nsamples = {samples}\n\
                     cull = \"none\"\n[camera]\neye = {eye}\ntarget = [0, 0, 0]\n\
                     [[light]]\nposition = [2, 5, 4]\n[[model]]\npath = \"m.obj\"\n"
                );
                let dir = SceneDir::new(&[("m.obj", obj), ("s.toml", &scene)]);
                let loaded = dir.load("s.toml");
                let world = scanline::render::World::new(&loaded, true);
                let what = format!("{name} {shading} s={samples}");
                let in_order = Options {
                    hide_backs: false,
                    ..Options::default()
                };
                let (plain, _) = scanline::render::render_world(&loaded.scene, &world, &in_order);
                for opts in [
                    Options::default(),
                    Options {
                        band_rows: 8,
                        threads: 2,
                        ..Options::default()
                    },
                    Options {
                        one_side: false,
                        vertex_light_table: false,
                        band_rows: 8,
                        ..Options::default()
                    },
                ] {
                    let mut renderer = scanline::render::Renderer::new(opts.threads);
                    let (fast, stats) = renderer.render(&loaded.scene, &world, &opts);
                    assert!(fast == plain, "{what}: {opts:?} changed the image");
                    if name != "quad" {
                        assert!(stats.hidden > 0, "{what}: some of the far wall is hidden");
                    }
                    // The next frames from elsewhere and back: nothing of
                    // an earlier frame's late faces is read.
                    let mut moved = loaded.scene.clone();
                    moved.camera.eye = glam::Vec3::new(-0.5, 2.5, 3.8);
                    let (again, _) = renderer.render(&moved, &world, &opts);
                    let (moved_plain, _) =
                        scanline::render::render_world(&moved, &world, &in_order);
                    assert!(again == moved_plain, "{what}: the moved frame changed");
                    let (back, _) = renderer.render(&loaded.scene, &world, &opts);
                    assert!(back == plain, "{what}: the frame after changed");
                }
            }
        }
    }
}

/// Back faces drawn last at depths outside f32's normal range: a depth
/// `1/w` beyond f32 (the eye 1e-39 from a double-sided surface: every
/// depth is +inf and ties, the earlier face must win) and subnormal
/// depths (w ~ 2e38, where a gradient's rounding is absolute, up to half
/// of 2^-149 a pixel): [`Options::hide_backs`] must not change a byte.
#[test]
fn back_faces_drawn_last_at_overflowing_and_subnormal_depths() {
    let mtl = "newmtl red\nKa 0.5 0 0\nKd 0 0 0\nKs 0 0 0\nNs 1\nnewmtl green\nKa 0 0.5 0\nKd 0 0 0\nKs 0 0 0\nNs 1\n";
    let f32s = |v: [f64; 3]| format!("v {:?} {:?} {:?}\n", v[0] as f32, v[1] as f32, v[2] as f32);
    let cases = [
        // (width, height, near, far, [B's three (px, py, w)], F's w, faces)
        {
            let w = 1e-39;
            (
                40u32,
                30u32,
                "1e-42",
                "1.0",
                [(10.0, 5.0, w), (30.0, 5.0, w), (30.0, 25.0, w)],
                w,
                "usemtl green\nf 1 2 3\nusemtl red\nf 4 5 6 7\n",
            )
        },
        {
            let ulp = 2f64.powi(-149);
            let m = 1.0 / 2e38;
            let v0 = m - 0.7 * 280.0 * ulp;
            (
                320,
                240,
                "1e30",
                "3e38",
                [
                    (20.0, 20.0, 1.0 / v0),
                    (300.0, 20.0, 1.0 / m),
                    (300.0, 220.0, 1.0 / m),
                ],
                1.0 / (m + 30.0 * ulp),
                "usemtl red\nf 4 5 6 7\nusemtl green\nf 1 2 3\n",
            )
        },
        // Every 1/w finite in f32 (at most 1.46e38), but the plane on the
        // anchor's column, `v0 + b (py - y0)`, overflows: +inf at two
        // samples, in front of the quad at 3.3e38.
        (
            282,
            151,
            "1e-42",
            "1.0",
            [
                (50560.0 / 256.0, 3456.0 / 256.0, 1.0 / 1.3932437373745116e38),
                (
                    64384.0 / 256.0,
                    31104.0 / 256.0,
                    1.0 / 1.3079672027630226e38,
                ),
                (
                    57216.0 / 256.0,
                    18048.0 / 256.0,
                    1.0 / 1.4592756825163127e38,
                ),
            ],
            1.0 / 3.3e38,
            "usemtl red\nf 4 5 6 7\nusemtl green\nf 1 2 3\n",
        ),
    ];
    for (width, height, near, far, back, front_w, faces) in cases {
        let (wf, hf) = (f64::from(width), f64::from(height));
        let at = |px: f64, py: f64, w: f64| {
            [
                (2.0 * px / wf - 1.0) * w * wf / hf,
                (1.0 - 2.0 * py / hf) * w,
                -w,
            ]
        };
        let mut obj = String::from("mtllib m.mtl\n");
        for (px, py, w) in back {
            obj += &f32s(at(px, py, w));
        }
        for (px, py) in [
            (-5.0, -5.0),
            (-5.0, hf + 5.0),
            (wf + 5.0, hf + 5.0),
            (wf + 5.0, -5.0),
        ] {
            obj += &f32s(at(px, py, front_w));
        }
        obj += faces;
        let scene = format!(
            "width = {width}\nheight = {height}\nshading = \"flat\"\ncull = \"none\"\nambient = [1, 1, 1]\n\
             [camera]\neye = [0, 0, 0]\ntarget = [0, 0, -1]\nfov_y_deg = 90.0\nnear = {near}\nfar = {far}\n\
             [[model]]\npath = \"m.obj\"\nfit = false\n"
        );
        let dir = SceneDir::new(&[("m.obj", &obj), ("m.mtl", mtl), ("s.toml", &scene)]);
        let loaded = dir.load("s.toml");
        let world = scanline::render::World::new(&loaded, false);
        let (fast, _) = scanline::render::render_world(&loaded.scene, &world, &Options::default());
        let (plain, _) =
            scanline::render::render_world(&loaded.scene, &world, &Options::NO_SHORTCUTS);
        let green = plain.rgb.chunks(3).filter(|p| p[1] > 0).count();
        assert!(
            green > 0,
            "{width}x{height}: the back face shows in draw order"
        );
        assert!(
            fast == plain,
            "{width}x{height}: hiding back faces changed the image"
        );
    }
}
