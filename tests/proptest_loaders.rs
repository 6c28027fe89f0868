//! Property tests of the loaders: random, structured and mutated OBJ and
//! scene text fed to `Mesh::parse` and `Scene::parse` (of the generated
//! inputs about 80% of the mostly-valid models, 20% of the mutated models,
//! 20% of the random scene entries and 6% of the byte-edited scenes load,
//! and render). No input may panic;
//! every error is one line naming the file; whatever loads renders small
//! (32x24) without a panic, with the same bytes with every shortcut off.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

use std::path::{Path, PathBuf};

use proptest::prelude::*;
use scanline::mesh::Mesh;
use scanline::render::{render, Loaded, Options};
use scanline::scene::{Cull, Material, ModelSpec, Scene, Shading};

fn models_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("models")
}

fn config(cases: u32) -> ProptestConfig {
    ProptestConfig {
        cases,
        // Shrinking a panic of a loader takes long; the case printed is
        // enough to make a regression test of.
        max_shrink_iters: 2000,
        // A fixed seed, so that CI is repeatable; set PROPTEST_RNG_SEED (or
        // change this) to explore other inputs.
        rng_seed: match std::env::var("PROPTEST_RNG_SEED")
            .ok()
            .and_then(|s| s.parse().ok())
        {
            Some(seed) => proptest::test_runner::RngSeed::Fixed(seed),
            None => proptest::test_runner::RngSeed::Fixed(0x005c_a11e),
        },
        ..ProptestConfig::default()
    }
}

/// Parses OBJ text (and an optional MTL for every `mtllib`).
fn parse_obj(obj: &str, mtl: Option<&str>) -> Result<Mesh, String> {
    let mtl = mtl.map(str::to_string);
    Mesh::parse(
        obj,
        Path::new("p.obj"),
        &Material::MODEL_DEFAULT,
        &mut |_| mtl.clone().ok_or_else(|| "missing".to_string()),
    )
    .map_err(|e| e.to_string())
}

/// Checks an OBJ outcome; renders a loaded mesh at 32x24, all shortcuts on
/// and off.
fn check_obj(
    obj: &str,
    mtl: Option<&str>,
    shading: Shading,
    cull: Cull,
) -> Result<(), TestCaseError> {
    let mesh = match parse_obj(obj, mtl) {
        Err(message) => {
            prop_assert!(!message.contains('\n'), "multi-line error {message:?}");
            prop_assert!(
                message.starts_with("p.obj: ") || message.contains(".mtl: "),
                "error without the file: {message:?}"
            );
            return Ok(());
        }
        Ok(mesh) => mesh,
    };
    prop_assert!(!mesh.polygons.is_empty());
    for p in &mesh.polygons {
        prop_assert!(p.count >= 3);
        for c in mesh.corners_of(p) {
            prop_assert!((c.position as usize) < mesh.positions.len());
            prop_assert!(c.normal.is_none_or(|n| (n as usize) < mesh.normals.len()));
        }
    }
    let loaded = Loaded {
        scene: Scene {
            width: 32,
            height: 24,
            shading,
            cull,
            models: vec![ModelSpec::new("p.obj")],
            ..Scene::default()
        },
        meshes: vec![mesh],
        warnings: Vec::new(),
    };
    let (fast, _) = render(&loaded, &Options::default());
    let (slow, _) = render(&loaded, &Options::NO_SHORTCUTS);
    prop_assert!(fast == slow, "shortcuts changed the image");
    Ok(())
}

fn shading() -> impl Strategy<Value = Shading> {
    prop::sample::select(Shading::ALL.to_vec())
}

fn cull() -> impl Strategy<Value = Cull> {
    prop::sample::select(Cull::ALL.to_vec())
}

/// A number as an OBJ exporter (or a broken one) might write it.
fn number() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => (-4.0f32..4.0).prop_map(|x| format!("{x}")),
        2 => (-10i32..10).prop_map(|i| i.to_string()),
        1 => any::<f32>().prop_map(|x| format!("{x:e}")),
        1 => prop::sample::select(vec![
            "nan", "inf", "-inf", "1e39", "-1e39", "1e-45", "1e30", "-1e30", "1e7", "0", "-0",
            "3.4028235e38", "1.", ".5", "1e", "-", "x", "1,5", "",
        ])
        .prop_map(str::to_string),
    ]
}

/// A face corner: v, v/vt, v//vn or v/vt/vn, indices in and out of range.
fn corner() -> impl Strategy<Value = String> {
    let index = prop_oneof![
        6 => (1i64..8).prop_map(|i| i.to_string()),
        2 => (-8i64..0).prop_map(|i| i.to_string()),
        1 => Just("0".to_string()),
        1 => prop::sample::select(vec!["99999999999", "-99999999999", "x", "", "4294967296"])
            .prop_map(str::to_string),
    ];
    (index.clone(), index.clone(), index, 0..4u8).prop_map(|(v, t, n, form)| match form {
        0 => v,
        1 => format!("{v}/{t}"),
        2 => format!("{v}//{n}"),
        _ => format!("{v}/{t}/{n}"),
    })
}

/// One OBJ line.
fn obj_line() -> impl Strategy<Value = String> {
    prop_oneof![
        6 => prop::collection::vec(number(), 2..=4).prop_map(|n| format!("v {}", n.join(" "))),
        2 => prop::collection::vec(number(), 2..=3).prop_map(|n| format!("vn {}", n.join(" "))),
        1 => prop::collection::vec(number(), 1..=3).prop_map(|n| format!("vt {}", n.join(" "))),
        5 => prop::collection::vec(corner(), 2..=6).prop_map(|c| format!("f {}", c.join(" "))),
        1 => "[a-z ]{0,6}".prop_map(|n| format!("usemtl {n}")),
        1 => Just("mtllib a.mtl".to_string()),
        1 => "[ -~]{0,20}".prop_map(|s| format!("# {s}")),
        1 => "[ -~]{0,20}",
    ]
}

fn mtl_text() -> impl Strategy<Value = Option<String>> {
    let line = prop_oneof![
        "[a-z ]{0,6}".prop_map(|n| format!("newmtl {n}")),
        (
            prop::sample::select(vec!["Ka", "Kd", "Ks", "Ns", "d", "illum"]),
            prop::collection::vec(number(), 0..=3)
        )
            .prop_map(|(k, n)| format!("{k} {}", n.join(" "))),
        "[ -~]{0,20}",
    ];
    prop::option::of(prop::collection::vec(line, 0..8).prop_map(|l| l.join("\n")))
}

/// Byte edits to apply to a seed text: (position fraction, action, byte).
fn edits() -> impl Strategy<Value = Vec<(f64, u8, u8)>> {
    prop::collection::vec((0.0f64..1.0, 0u8..4, any::<u8>()), 1..4)
}

/// A mostly valid model: 3 to 10 vertices, 0 to 3 normals, 1 to 8 faces
/// of 3 to 6 corners with indices in range (positive or negative), and
/// now and then one line replaced by a broken one.
fn mostly_valid_obj() -> impl Strategy<Value = String> {
    let coord = prop_oneof![
        20 => (-4.0f32..4.0).prop_map(|x| format!("{x}")),
        2 => (-3i32..4).prop_map(|i| i.to_string()),
        1 => prop::sample::select(vec!["1e30", "-1e30", "1e-30", "1e7", "3.4e38", "0", "-0"])
            .prop_map(str::to_string),
    ];
    let vec3 = prop::collection::vec(coord, 3);
    (
        prop::collection::vec(vec3.clone(), 3..10),
        prop::collection::vec(vec3, 0..3),
        prop::collection::vec(
            prop::collection::vec(
                (
                    any::<prop::sample::Index>(),
                    any::<bool>(),
                    any::<prop::sample::Index>(),
                    0..3u8,
                ),
                3..6,
            ),
            1..8,
        ),
        prop::option::weighted(0.2, (any::<prop::sample::Index>(), obj_line())),
        prop::option::of(Just("mtllib a.mtl\nusemtl red".to_string())),
    )
        .prop_map(|(vs, ns, faces, broken, mtl)| {
            let mut lines: Vec<String> = mtl.into_iter().collect();
            lines.extend(vs.iter().map(|v| format!("v {}", v.join(" "))));
            lines.extend(ns.iter().map(|n| format!("vn {}", n.join(" "))));
            let (nv, nn) = (vs.len(), ns.len());
            for face in faces {
                let corners: Vec<String> = face
                    .iter()
                    .map(|(v, negative, n, form)| {
                        let vi = v.index(nv);
                        let v = if *negative {
                            format!("-{}", nv - vi)
                        } else {
                            (vi + 1).to_string()
                        };
                        match (form, nn) {
                            (_, 0) | (0, _) => v,
                            (1, _) => format!("{v}//{}", n.index(nn) + 1),
                            _ => format!("{v}//-{}", nn - n.index(nn)),
                        }
                    })
                    .collect();
                lines.push(format!("f {}", corners.join(" ")));
            }
            if let Some((at, line)) = broken {
                let i = at.index(lines.len());
                lines[i] = line;
            }
            lines.join("\n")
        })
}

/// Applies `edits` to `seed`, then reads the bytes as (lossy) UTF-8.
fn mutate(seed: &str, edits: &[(f64, u8, u8)]) -> String {
    let mut bytes = seed.as_bytes().to_vec();
    for &(at, action, byte) in edits {
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let i = ((bytes.len() as f64) * at) as usize;
        let i = i.min(bytes.len());
        let nasty =
            [b'\n', b' ', b'/', b'-', b'0', b'#', b'.', b'e', b'n', 0xff][usize::from(byte % 10)];
        match action {
            0 if i < bytes.len() => bytes[i] = nasty,
            1 => bytes.insert(i, if byte % 2 == 0 { nasty } else { byte }),
            2 if i < bytes.len() => {
                bytes.remove(i);
            }
            _ => bytes.truncate(i),
        }
    }
    String::from_utf8_lossy(&bytes).into_owned()
}

const CUBE_AND_MORE: &str = "mtllib a.mtl\nusemtl red\n";

proptest! {
    #![proptest_config(config(1000))]

    #[test]
    fn random_text_never_panics_the_obj_loader(text in "\\PC{0,300}", s in shading(), c in cull()) {
        check_obj(&text, None, s, c)?;
    }

    #[test]
    fn random_bytes_never_panic_the_obj_loader(bytes in prop::collection::vec(any::<u8>(), 0..400)) {
        check_obj(&String::from_utf8_lossy(&bytes), None, Shading::Flat, Cull::Auto)?;
    }

    #[test]
    fn mostly_valid_models_never_panic(
        text in mostly_valid_obj(),
        mtl in mtl_text(),
        s in shading(),
        c in cull(),
    ) {
        check_obj(&text, mtl.as_deref(), s, c)?;
    }

    #[test]
    fn noisy_obj_lines_never_panic(
        lines in prop::collection::vec(obj_line(), 0..24),
        mtl in mtl_text(),
        s in shading(),
        c in cull(),
    ) {
        check_obj(&lines.join("\n"), mtl.as_deref(), s, c)?;
    }

    #[test]
    fn mutated_models_never_panic(
        which in 0usize..3,
        e in edits(),
        s in shading(),
        c in cull(),
    ) {
        let name = ["cube.obj", "concave.obj", "torus.obj"][which];
        let text = std::fs::read_to_string(models_dir().join(name)).expect("bundled model");
        check_obj(&mutate(&format!("{CUBE_AND_MORE}{text}"), &e), Some("newmtl red\nKd 1 0 0\n"), s, c)?;
    }
}

/// A scene key and a value, valid or not.
fn scene_entry() -> impl Strategy<Value = String> {
    let num = || {
        prop_oneof![
            (-2.0f64..200.0).prop_map(|x| format!("{x}")),
            (-3i64..20000).prop_map(|i| i.to_string()),
            prop::sample::select(vec![
                "0", "-1", "1e39", "1e-45", "nan", "inf", "-inf", "\"x\"", "true", "[]", "{}",
                "1e30", "16384", "16385",
            ])
            .prop_map(str::to_string),
        ]
    };
    let vec3 = move || {
        prop_oneof![
            (num(), num(), num()).prop_map(|(a, b, c)| format!("[{a}, {b}, {c}]")),
            (0.0f64..1.0, 0.0f64..1.0, 0.0f64..1.0)
                .prop_map(|(a, b, c)| format!("[{a}, {b}, {c}]")),
            Just("[0, 0, 0]".to_string()),
            Just("[1, 2]".to_string()),
            num(),
        ]
    };
    prop_oneof![
        (
            prop::sample::select(vec!["width", "height", "samples"]),
            num()
        )
            .prop_map(|(k, v)| format!("{k} = {v}")),
        (prop::sample::select(vec!["background", "ambient"]), vec3())
            .prop_map(|(k, v)| format!("{k} = {v}")),
        prop::sample::select(vec![
            "shading = \"phong\"",
            "shading = \"gouraud\"",
            "shading = \"toon\"",
            "cull = \"none\"",
            "cull = \"back\"",
            "cull = 3",
            "bogus = 1",
        ])
        .prop_map(str::to_string),
        (
            prop::sample::select(vec!["eye", "target", "up"]),
            vec3(),
            prop::sample::select(vec!["fov_y_deg", "near", "far"]),
            num()
        )
            .prop_map(|(k, v, k2, v2)| format!("[camera]\n{k} = {v}\n{k2} = {v2}")),
        (
            prop::sample::select(vec!["position", "direction", "intensity", "attenuation"]),
            vec3()
        )
            .prop_map(|(k, v)| format!("[[light]]\n{k} = {v}")),
        (
            prop::sample::select(vec!["scale", "rotate_deg", "translate"]),
            vec3(),
            num(),
            prop::sample::select(vec!["true", "false", "1"])
        )
            .prop_map(|(k, v, crease, fit)| format!(
                "[[model]]\npath = \"cube.obj\"\n{k} = {v}\ncrease_deg = {crease}\nfit = {fit}"
            )),
        (prop::sample::select(vec!["ka", "kd", "ks"]), vec3(), num()).prop_map(
            |(k, v, n)| format!(
                "[[model]]\npath = \"cube.obj\"\n[model.material]\n{k} = {v}\nshininess = {n}"
            )
        ),
        (vec3(), num()).prop_map(|(c, r)| format!("[[sphere]]\ncenter = {c}\nradius = {r}")),
        Just("light = []".to_string()),
        Just("[[model]]\npath = \"missing.obj\"".to_string()),
    ]
}

/// Checks a scene outcome; renders a valid scene at 32x24 (at most 2x2
/// samples), all shortcuts on and off.
fn check_scene(text: &str) -> Result<(), TestCaseError> {
    let base = models_dir();
    let scene = match Scene::parse(text, Path::new("p.toml"), &base) {
        Err(e) => {
            let message = e.to_string();
            prop_assert!(!message.contains('\n'), "multi-line error {message:?}");
            prop_assert!(
                message.starts_with("p.toml: "),
                "error without the file: {message:?}"
            );
            return Ok(());
        }
        Ok(s) => s,
    };
    let mut scene = scene;
    scene.width = 32;
    scene.height = 24;
    scene.samples = scene.samples.min(2);
    let loaded = match Loaded::new(scene) {
        Ok(l) => l,
        Err(e) => {
            prop_assert!(!e.to_string().contains('\n'));
            return Ok(());
        }
    };
    let (fast, _) = render(&loaded, &Options::default());
    let (slow, _) = render(&loaded, &Options::NO_SHORTCUTS);
    prop_assert!(fast == slow, "shortcuts changed the image");
    Ok(())
}

const SCENE: &str = r#"width = 32
height = 24
background = [0.2, 0.3, 0.4]
shading = "phong"
cull = "auto"
samples = 2
ambient = [0.1, 0.1, 0.1]

[camera]
eye = [2.2, 1.6, 3.8]
target = [0.0, 0.0, 0.0]
up = [0.0, 1.0, 0.0]
fov_y_deg = 45.0
near = 0.1
far = 100.0

[[light]]
position = [4.0, 5.0, 6.0]
intensity = [1.0, 1.0, 1.0]
attenuation = [1.0, 0.0, 0.0]

[[model]]
path = "cube.obj"
fit = true
scale = [1.0, 1.0, 1.0]
rotate_deg = [0.0, 30.0, 0.0]
translate = [0.0, 0.0, 0.0]
crease_deg = 30.0
[model.material]
ka = [0.8, 0.8, 0.8]
kd = [0.8, 0.8, 0.8]
ks = [0.5, 0.5, 0.5]
shininess = 32.0

[[sphere]]
center = [1.0, 0.0, 0.0]
radius = 0.5
material = { ka = [0.8, 0.2, 0.2], kd = [0.8, 0.2, 0.2], ks = [0.5, 0.5, 0.5], shininess = 64.0 }
"#;

proptest! {
    #![proptest_config(config(1000))]

    #[test]
    fn random_text_never_panics_the_scene_loader(text in "\\PC{0,300}") {
        check_scene(&text)?;
    }

    #[test]
    fn structured_scene_entries_never_panic(entries in prop::collection::vec(scene_entry(), 0..6)) {
        check_scene(&entries.join("\n"))?;
    }

    #[test]
    fn mutated_scenes_never_panic(e in edits()) {
        check_scene(&mutate(SCENE, &e))?;
    }

    #[test]
    fn scenes_with_changed_digits_never_panic(
        e in prop::collection::vec((0.0f64..1.0, prop::sample::select(b"0123456789-.e".to_vec())), 1..6),
    ) {
        // Overwrite only digits with digits, signs, points and exponents:
        // mostly still TOML, with values from valid to absurd.
        let mut bytes = SCENE.as_bytes().to_vec();
        let digits: Vec<usize> = (0..bytes.len()).filter(|&i| bytes[i].is_ascii_digit()).collect();
        for (at, b) in e {
            #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
            let k = ((digits.len() as f64) * at) as usize;
            bytes[digits[k.min(digits.len() - 1)]] = b;
        }
        check_scene(&String::from_utf8_lossy(&bytes))?;
    }
}

#[test]
fn the_mutation_seed_scene_is_valid() {
    let scene = Scene::parse(SCENE, Path::new("p.toml"), &models_dir()).expect("valid");
    assert_eq!(scene.models.len(), 1);
    assert_eq!(scene.spheres.len(), 1);
}
