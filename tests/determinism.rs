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
