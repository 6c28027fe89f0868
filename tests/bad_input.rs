//! Bad input through the real binary: every malformed OBJ, MTL, scene file
//! and flag of the robustness issue, each with its expected message. Every
//! failure exits 1 (2 for a bad flag) with one line on stderr that names the
//! file and the line or key, never a panic or a backtrace, and leaves no PNG
//! and no temporary file in the output folder. A missing or broken MTL is a
//! warning: the render goes on and writes its PNG.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

use std::path::Path;
use std::process::Command;

/// A triangle in the z = 0 plane, facing +Z.
const TRI: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";

/// How a case must end.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Expect {
    /// Exit 1, one line `scanline: error: <want...>`.
    Error,
    /// Exit 2, clap's usage error naming the flag.
    Usage,
    /// Exit 0 with a `scanline: warning:` line and the PNG written.
    Warning,
}

struct Case {
    name: &'static str,
    /// Files written into the temporary folder first.
    files: Vec<(&'static str, Vec<u8>)>,
    /// Arguments after `render`; `out/x.png` is added unless `-o` is given.
    args: Vec<&'static str>,
    expect: Expect,
    /// Substrings of stderr, in order of appearance not required.
    want: Vec<&'static str>,
}

fn obj_case(name: &'static str, obj: impl Into<Vec<u8>>, want: &'static str) -> Case {
    Case {
        name,
        files: vec![("m.obj", obj.into())],
        args: vec!["m.obj"],
        expect: Expect::Error,
        want: vec!["m.obj: ", want],
    }
}

fn with_tri(rest: &str) -> Vec<u8> {
    format!("{TRI}{rest}").into_bytes()
}

fn mtl_case(name: &'static str, mtl: &'static str, expect: Expect, want: &'static str) -> Case {
    let obj = format!("mtllib a.mtl\nusemtl red\n{TRI}f 1 2 3\n");
    Case {
        name,
        files: vec![("m.obj", obj.into_bytes()), ("a.mtl", mtl.into())],
        args: vec!["m.obj", "--width", "16", "--height", "12"],
        expect,
        want: vec![want],
    }
}

fn scene_case(name: &'static str, toml: &'static str, want: &'static str) -> Case {
    Case {
        name,
        files: vec![("s.toml", toml.into()), ("m.obj", with_tri("f 1 2 3\n"))],
        args: vec!["s.toml"],
        expect: Expect::Error,
        want: vec!["s.toml: ", want],
    }
}

fn flag_case(name: &'static str, args: Vec<&'static str>, want: &'static str) -> Case {
    Case {
        name,
        files: vec![("m.obj", with_tri("f 1 2 3\n"))],
        args,
        expect: Expect::Usage,
        want: vec![want],
    }
}

/// Deterministic noise (an LCG), for the random-bytes cases.
fn noise(len: usize, mut seed: u64) -> Vec<u8> {
    (0..len)
        .map(|_| {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 56) as u8
        })
        .collect()
}

fn obj_cases() -> Vec<Case> {
    let cube =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("models/cube.obj"))
            .expect("models/cube.obj");
    let cut = |pattern: &str, extra: usize| -> Vec<u8> {
        let at = cube.find(pattern).expect("pattern in cube.obj") + extra;
        cube.as_bytes()[..at].to_vec()
    };
    vec![
        obj_case("empty file", "", "m.obj: no vertices and no faces"),
        obj_case(
            "comments only",
            "# exported by nothing\n   # indented\n\n#\n",
            "m.obj: no vertices and no faces",
        ),
        obj_case(
            "whitespace and unknown keywords only",
            "\t \r\ng default\no thing\ns off\n",
            "m.obj: no vertices and no faces",
        ),
        obj_case("no faces", TRI, "m.obj: 3 vertices but no faces"),
        obj_case(
            "a face with 2 vertices",
            with_tri("f 1 2\n"),
            "m.obj: line 4: a face needs at least 3 vertices, found 2",
        ),
        obj_case(
            "a face with no vertices",
            with_tri("f\n"),
            "m.obj: line 4: a face needs at least 3 vertices, found 0",
        ),
        obj_case(
            "vertex index 0",
            with_tri("f 0 1 2\n"),
            "m.obj: line 4: vertex index 0 is invalid",
        ),
        obj_case(
            "vertex index past the end",
            with_tri("f 1 2 4\n"),
            "m.obj: line 4: vertex index 4 is out of range (the file has 3 vertices)",
        ),
        obj_case(
            "vertex index past the end of a later line",
            with_tri("f 1 2 3\nv 1 1 0\nf 1 2 9\n"),
            "m.obj: line 6: vertex index 9 is out of range (the file has 4 vertices)",
        ),
        obj_case(
            "negative vertex index before the start",
            with_tri("f -4 1 2\n"),
            "m.obj: line 4: vertex index -4 is out of range",
        ),
        obj_case(
            "negative vertex index on the first line",
            "f -1 -2 -3\n",
            "m.obj: line 1: vertex index -1 is out of range",
        ),
        obj_case(
            "vertex index beyond u32",
            with_tri("f 1 2 99999999999\n"),
            "m.obj: line 4: vertex index 99999999999 is out of range",
        ),
        obj_case(
            "vertex index beyond i64",
            with_tri("f 1 2 99999999999999999999\n"),
            "m.obj: line 4: cannot parse `99999999999999999999` as a vertex index",
        ),
        obj_case(
            "normal index past the end",
            with_tri("vn 0 0 1\nf 1//1 2//2 3//1\n"),
            "m.obj: line 5: normal index 2 is out of range (the file has 1 normals)",
        ),
        obj_case(
            "normal index without any normal",
            with_tri("f 1//1 2//1 3//1\n"),
            "m.obj: line 4: normal index 1 is out of range (the file has 0 normals)",
        ),
        obj_case(
            "negative normal index before the start",
            with_tri("vn 0 0 1\nf 1//-2 2//-1 3//-1\n"),
            "m.obj: line 5: normal index -2 is out of range",
        ),
        obj_case(
            "normal index 0",
            with_tri("vn 0 0 1\nf 1//0 2//1 3//1\n"),
            "m.obj: line 5: normal index 0 is invalid",
        ),
        obj_case(
            "texture index past the end",
            with_tri("vt 0 0\nf 1/2 2/1 3/1\n"),
            "m.obj: line 5: texture index 2 is out of range",
        ),
        obj_case(
            "too many slashes",
            with_tri("f 1/1/1/1 2 3\n"),
            "m.obj: line 4: `1/1/1/1` is not a face vertex",
        ),
        obj_case(
            "unparsable coordinate",
            "v 0 0 zero\n",
            "m.obj: line 1: `v`: cannot parse `zero` as a number",
        ),
        obj_case(
            "decimal comma",
            "v 0,5 0 0\n",
            "m.obj: line 1: `v`: cannot parse `0,5` as a number",
        ),
        obj_case(
            "unparsable normal",
            with_tri("vn x 0 1\n"),
            "m.obj: line 4: `vn`: cannot parse `x` as a number",
        ),
        obj_case(
            "unparsable texture coordinate",
            with_tri("vt 0.5 u\n"),
            "m.obj: line 4: `vt`: cannot parse `u` as a number",
        ),
        obj_case(
            "unparsable face index",
            with_tri("f 1 two 3\n"),
            "m.obj: line 4: cannot parse `two` as a vertex index",
        ),
        obj_case(
            "vertex with 2 coordinates",
            "v 1 2\n",
            "m.obj: line 1: `v` needs 3 coordinates, found 2",
        ),
        obj_case(
            "nan coordinate",
            "v 0 0 nan\n",
            "m.obj: line 1: `v`: `nan` is not a finite number",
        ),
        obj_case(
            "NaN coordinate, mixed case, later line",
            with_tri("v 1 NaN 0\n"),
            "m.obj: line 4: `v`: `NaN` is not a finite number",
        ),
        obj_case(
            "inf coordinate",
            "v inf 0 0\n",
            "m.obj: line 1: `v`: `inf` is not a finite number",
        ),
        obj_case(
            "-infinity coordinate",
            "v 0 -infinity 0\n",
            "m.obj: line 1: `v`: `-infinity` is not a finite number",
        ),
        obj_case(
            "nan normal",
            with_tri("vn 0 nan 1\n"),
            "m.obj: line 4: `vn`: `nan` is not a finite number",
        ),
        obj_case(
            "inf texture coordinate",
            with_tri("vt inf 0\n"),
            "m.obj: line 4: `vt`: `inf` is not a finite number",
        ),
        obj_case(
            "inf in a curve's parameter vertex",
            with_tri("vp inf 0 0\n"),
            "m.obj: line 4: `vp`: `inf` is not a finite number",
        ),
        obj_case(
            "nan as a smoothing group",
            with_tri("s nan\n"),
            "m.obj: line 4: `s`: `nan` is not a finite number",
        ),
        obj_case(
            "nan in an unknown statement",
            with_tri("curv 0 nan 1 2\n"),
            "m.obj: line 4: `curv`: `nan` is not a finite number",
        ),
        obj_case(
            "coordinate overflowing f32",
            "v 1e39 0 0\n",
            "m.obj: line 1: `v`: `1e39` overflows a 32-bit float",
        ),
        obj_case(
            "negative coordinate overflowing f32",
            "v 0 -3.5e38 0\n",
            "m.obj: line 1: `v`: `-3.5e38` overflows a 32-bit float",
        ),
        obj_case(
            "normal overflowing f32",
            with_tri("vn 0 0 1e300\n"),
            "m.obj: line 4: `vn`: `1e300` overflows a 32-bit float",
        ),
        obj_case("w = 0", "v 1 1 1 0\n", "m.obj: line 1: `v` has w = 0"),
        obj_case(
            "division by a tiny w overflows",
            "v 1e30 0 0 1e-30\n",
            "m.obj: line 1: `v` divided by its w is not finite",
        ),
        obj_case(
            "truncated mid-vertex",
            cut("v 1.000000 1.000000", 11),
            "m.obj: line 8: `v` needs 3 coordinates, found 1",
        ),
        obj_case(
            "truncated mid-number",
            cut("v -1.000000 -", 13),
            "m.obj: line 3: `v`: cannot parse `-` as a number",
        ),
        obj_case(
            "truncated before the faces",
            cut("\nf ", 1),
            "m.obj: 8 vertices but no faces",
        ),
        obj_case(
            "truncated mid-face",
            cut("\nf ", 6),
            "m.obj: line 11: a face needs at least 3 vertices, found 2",
        ),
        obj_case(
            "truncated inside a negative index",
            with_tri("f 1 2 -"),
            "m.obj: line 4: cannot parse `-` as a vertex index",
        ),
        obj_case("random bytes", noise(4096, 7), "m.obj: "),
        obj_case(
            "random bytes after the vertices",
            [with_tri(""), noise(512, 11)].concat(),
            "m.obj: ",
        ),
        obj_case(
            "not UTF-8 in a number",
            [with_tri("v 0 0 "), vec![0xff], b"\n".to_vec()].concat(),
            "m.obj: line 4: `v`: cannot parse",
        ),
        Case {
            name: "missing model file",
            files: vec![],
            args: vec!["missing.obj"],
            expect: Expect::Error,
            want: vec!["missing.obj: No such file or directory"],
        },
        Case {
            name: "a folder instead of a model",
            files: vec![("dir.obj/keep", Vec::new())],
            args: vec!["dir.obj"],
            expect: Expect::Error,
            want: vec!["dir.obj: not a regular file (a folder)"],
        },
    ]
}

fn mtl_cases() -> Vec<Case> {
    vec![
        Case {
            name: "missing MTL",
            files: vec![(
                "m.obj",
                format!("mtllib nope.mtl\nusemtl red\n{TRI}f 1 2 3\n").into_bytes(),
            )],
            args: vec!["m.obj", "--width", "16", "--height", "12"],
            expect: Expect::Warning,
            want: vec![
                "scanline: warning: m.obj: line 1: cannot read material library nope.mtl",
                "scanline: warning: m.obj: line 2: material `red` is not defined in any MTL file",
            ],
        },
        mtl_case(
            "MTL with unparsable colour",
            "newmtl red\nKd one two three\n",
            Expect::Warning,
            "scanline: warning: a.mtl: line 2: cannot read `Kd`; ignored",
        ),
        mtl_case(
            "MTL with a colour before newmtl",
            "Kd 1 0 0\nnewmtl red\nKd 1 0 0\n",
            Expect::Warning,
            "scanline: warning: a.mtl: line 1: `Kd` before any `newmtl`; ignored",
        ),
        mtl_case(
            "MTL without the material",
            "newmtl blue\nKd 0 0 1\n",
            Expect::Warning,
            "scanline: warning: m.obj: line 2: material `red` is not defined in any MTL file",
        ),
        mtl_case(
            "MTL of random bytes",
            // Noise with no newline-led keyword: nothing defines `red`.
            "\u{7f}\u{1}\u{2}garbage\u{3} \t\u{4}",
            Expect::Warning,
            "material `red` is not defined",
        ),
        mtl_case(
            "NaN in MTL",
            "newmtl red\nKa 0.1 0.1 0.1\nKd 1 nan 0\n",
            Expect::Error,
            "scanline: error: a.mtl: line 3: `Kd`: `nan` is not a finite number",
        ),
        mtl_case(
            "infinity in MTL",
            "newmtl red\nKs inf\n",
            Expect::Error,
            "scanline: error: a.mtl: line 2: `Ks`: `inf` is not a finite number",
        ),
        mtl_case(
            "overflow in MTL",
            "newmtl red\n\nNs 1e39\n",
            Expect::Error,
            "scanline: error: a.mtl: line 3: `Ns`: `1e39` overflows a 32-bit float",
        ),
        mtl_case(
            "NaN dissolve in MTL",
            "newmtl red\nKd 1 0 0\nd nan\n",
            Expect::Error,
            "scanline: error: a.mtl: line 3: `d`: `nan` is not a finite number",
        ),
        mtl_case(
            "negative emission in MTL",
            "newmtl red\nKe -1 0 0\n",
            Expect::Error,
            "scanline: error: a.mtl: line 2: `Ke`: -1 is negative",
        ),
        mtl_case(
            "infinite texture option in MTL",
            "newmtl red\nmap_Kd -o inf 0 0 t.png\n",
            Expect::Error,
            "scanline: error: a.mtl: line 2: `map_Kd`: `inf` is not a finite number",
        ),
        mtl_case(
            "negative number in MTL",
            "newmtl red\nNs -3\n",
            Expect::Error,
            "scanline: error: a.mtl: line 2: `Ns`: -3 is negative",
        ),
    ]
}

fn scene_cases() -> Vec<Case> {
    vec![
        // Placed beyond f32: an error naming the model, not a blank image.
        scene_case(
            "model placed beyond f32",
            "[[model]]\npath = \"m.obj\"\nscale = [3e38, 3e38, 3e38]\ntranslate = [3e38, 0, 0]\n",
            "s.toml: `model[0]`: placed by its `scale` and `translate`, the model reaches 6.00e38",
        ),
        // A model path that is a folder names the key, as a missing file does.
        Case {
            name: "model path is a folder",
            files: vec![
                ("s.toml", b"[[model]]\npath = \"sub\"\n".to_vec()),
                ("sub/m.obj", with_tri("f 1 2 3\n")),
            ],
            args: vec!["s.toml"],
            expect: Expect::Error,
            want: vec![
                "s.toml: `model[0].path`: cannot read ",
                "not a regular file (a folder)",
            ],
        },
        // Unknown keys, at every level.
        scene_case("unknown key", "bogus = 1\n", "s.toml: `bogus`: unknown key"),
        scene_case(
            "unknown camera key",
            "[camera]\nfov = 45\n",
            "s.toml: `camera.fov`: unknown key",
        ),
        scene_case(
            "unknown light key",
            "[[light]]\n[[light]]\ncolour = [1, 1, 1]\n",
            "s.toml: `light[1].colour`: unknown key",
        ),
        scene_case(
            "unknown model key",
            "[[model]]\npath = \"m.obj\"\nrotate = [0, 0, 0]\n",
            "s.toml: `model[0].rotate`: unknown key",
        ),
        scene_case(
            "unknown material key",
            "[[model]]\npath = \"m.obj\"\n[model.material]\nkx = [1, 1, 1]\n",
            "s.toml: `model[0].material.kx`: unknown key",
        ),
        scene_case(
            "unknown sphere key",
            "[[sphere]]\nsize = 2\n",
            "s.toml: `sphere[0].size`: unknown key",
        ),
        // Wrong types.
        scene_case(
            "width as a string",
            "width = \"800\"\n",
            "s.toml: `width`: expected an integer, found a string",
        ),
        scene_case(
            "width as a float",
            "width = 800.0\n",
            "s.toml: `width`: expected an integer, found a float",
        ),
        scene_case(
            "samples as a float",
            "samples = 2.5\n",
            "s.toml: `samples`: expected an integer, found a float",
        ),
        scene_case(
            "background as a number",
            "background = 0.5\n",
            "s.toml: `background`: expected an array of 3 numbers, found a float",
        ),
        scene_case(
            "background of 2 numbers",
            "background = [0, 0]\n",
            "s.toml: `background`: expected an array of 3 numbers, found 2 items",
        ),
        scene_case(
            "eye with a string",
            "[camera]\neye = [1, 2, \"3\"]\n",
            "s.toml: `camera.eye[2]`: expected a number, found a string",
        ),
        scene_case(
            "shading not a mode",
            "shading = \"toon\"\n",
            "s.toml: `shading`: expected flat, faceted, gouraud or phong, got \"toon\"",
        ),
        scene_case(
            "cull as a number",
            "cull = 1\n",
            "s.toml: `cull`: expected a string, found an integer",
        ),
        scene_case(
            "cull not a mode",
            "cull = \"front\"\n",
            "s.toml: `cull`: expected auto, back or none, got \"front\"",
        ),
        scene_case(
            "camera as a number",
            "camera = 1\n",
            "s.toml: `camera`: expected a table, found an integer",
        ),
        scene_case(
            "light as a number",
            "light = 3\n",
            "s.toml: `light`: expected an array of tables",
        ),
        scene_case(
            "light array of numbers",
            "light = [1]\n",
            "s.toml: `light[0]`: expected a table, found an integer",
        ),
        scene_case(
            "model path as a number",
            "[[model]]\npath = 3\n",
            "s.toml: `model[0].path`: expected a string, found an integer",
        ),
        scene_case(
            "fit as a number",
            "[[model]]\npath = \"m.obj\"\nfit = 1\n",
            "s.toml: `model[0].fit`: expected true or false, found an integer",
        ),
        scene_case(
            "sphere material as a string",
            "[[sphere]]\nmaterial = \"red\"\n",
            "s.toml: `sphere[0].material`: expected a table, found a string",
        ),
        // Non-finite numbers.
        scene_case(
            "nan near",
            "[camera]\nnear = nan\n",
            "s.toml: `camera.near`: must be a finite number",
        ),
        scene_case(
            "inf far",
            "[camera]\nfar = inf\n",
            "s.toml: `camera.far`: must be a finite number",
        ),
        scene_case(
            "-inf in ambient",
            "ambient = [0, -inf, 0]\n",
            "s.toml: `ambient[1]`: must be a finite number",
        ),
        scene_case(
            "nan in a light position",
            "[[light]]\nposition = [nan, 0, 0]\n",
            "s.toml: `light[0].position[0]`: must be a finite number",
        ),
        scene_case(
            "far overflowing f32",
            "[camera]\nfar = 1e39\n",
            "s.toml: `camera.far`: `1e39` overflows a 32-bit float",
        ),
        scene_case(
            "translate overflowing f32",
            "[[model]]\npath = \"m.obj\"\ntranslate = [0, 0, -1e300]\n",
            "s.toml: `model[0].translate`: ",
        ),
        // Sizes.
        scene_case(
            "width 0",
            "width = 0\n",
            "s.toml: `width`: must be 1..=16384, got 0",
        ),
        scene_case(
            "height 0",
            "height = 0\n",
            "s.toml: `height`: must be 1..=16384, got 0",
        ),
        scene_case(
            "width 99999",
            "width = 99999\n",
            "s.toml: `width`: must be 1..=16384, got 99999",
        ),
        scene_case(
            "height 16385",
            "height = 16385\n",
            "s.toml: `height`: must be 1..=16384, got 16385",
        ),
        scene_case(
            "negative width",
            "width = -1\n",
            "s.toml: `width`: must be 1..=16384, got -1",
        ),
        scene_case(
            "samples 0",
            "samples = 0\n",
            "s.toml: `samples`: must be 1..=16, got 0",
        ),
        scene_case(
            "samples 17",
            "samples = 17\n",
            "s.toml: `samples`: must be 1..=16, got 17",
        ),
        scene_case(
            "samples 99",
            "samples = 99\n",
            "s.toml: `samples`: must be 1..=16, got 99",
        ),
        // Camera.
        scene_case(
            "near 0",
            "[camera]\nnear = 0\n",
            "s.toml: `camera.near`: must be > 0, got 0",
        ),
        scene_case(
            "negative near",
            "[camera]\nnear = -1\n",
            "s.toml: `camera.near`: must be > 0, got -1",
        ),
        scene_case(
            "near equal to far",
            "[camera]\nnear = 5\nfar = 5\n",
            "s.toml: `camera.far`: must be greater than near (5), got 5",
        ),
        scene_case(
            "near beyond far",
            "[camera]\nnear = 10\nfar = 1\n",
            "s.toml: `camera.far`: must be greater than near (10), got 1",
        ),
        scene_case(
            "fov 0",
            "[camera]\nfov_y_deg = 0\n",
            "s.toml: `camera.fov_y_deg`: must be within (0, 180), got 0",
        ),
        scene_case(
            "fov 180",
            "[camera]\nfov_y_deg = 180\n",
            "s.toml: `camera.fov_y_deg`: must be within (0, 180), got 180",
        ),
        scene_case(
            "negative fov",
            "[camera]\nfov_y_deg = -45\n",
            "s.toml: `camera.fov_y_deg`: must be within (0, 180), got -45",
        ),
        scene_case(
            "zero up",
            "[camera]\nup = [0, 0, 0]\n",
            "s.toml: `camera.up`: must not be the zero vector",
        ),
        scene_case(
            "eye at the target",
            "[camera]\neye = [1, 2, 3]\ntarget = [1, 2, 3]\n",
            "s.toml: `camera.target`: must differ from eye",
        ),
        scene_case(
            "up parallel to the view direction",
            "[camera]\neye = [0, 5, 0]\n",
            "s.toml: `camera.up`: is parallel to the view direction",
        ),
        scene_case(
            "up anti-parallel to the view direction",
            "[camera]\neye = [0, 0, 0]\ntarget = [0, 3, 0]\nup = [0, -2, 0]\n",
            "s.toml: `camera.up`: is parallel to the view direction",
        ),
        // Lights.
        scene_case(
            "zero light direction",
            "[[light]]\ndirection = [0, 0, 0]\n",
            "s.toml: `light[0].direction`: must not be the zero vector",
        ),
        scene_case(
            "position and direction",
            "[[light]]\nposition = [1, 1, 1]\ndirection = [0, -1, 0]\n",
            "s.toml: `light[0].direction`: a light has position or direction, not both",
        ),
        scene_case(
            "negative intensity",
            "[[light]]\nintensity = [1, -0.5, 1]\n",
            "s.toml: `light[0].intensity`: must not be negative, got [1, -0.5, 1]",
        ),
        scene_case(
            "negative attenuation",
            "[[light]]\nattenuation = [1, 0, -1]\n",
            "s.toml: `light[0].attenuation`: coefficients must not be negative",
        ),
        scene_case(
            "attenuation all zero",
            "[[light]]\n[[light]]\nattenuation = [0, 0, 0]\n",
            "s.toml: `light[1].attenuation`: c0, c1 and c2 must not all be 0",
        ),
        // Colours and materials.
        scene_case(
            "background above 1",
            "background = [0, 0, 2]\n",
            "s.toml: `background`: a colour must be within [0, 1], got [0, 0, 2]",
        ),
        scene_case(
            "negative ambient",
            "ambient = [-0.1, 0, 0]\n",
            "s.toml: `ambient`: must not be negative",
        ),
        scene_case(
            "negative ka",
            "[[model]]\npath = \"m.obj\"\n[model.material]\nka = [-0.1, 0, 0]\n",
            "s.toml: `model[0].material.ka`: a colour must be within [0, 1]",
        ),
        scene_case(
            "kd above 1",
            "[[sphere]]\nmaterial = { kd = [1.5, 0, 0] }\n",
            "s.toml: `sphere[0].material.kd`: a colour must be within [0, 1]",
        ),
        scene_case(
            "ks above 1",
            "[[model]]\npath = \"m.obj\"\nmaterial = { ks = [0, 0, 1.01] }\n",
            "s.toml: `model[0].material.ks`: a colour must be within [0, 1]",
        ),
        scene_case(
            "negative shininess",
            "[[model]]\npath = \"m.obj\"\nmaterial = { shininess = -1 }\n",
            "s.toml: `model[0].material.shininess`: must not be negative, got -1",
        ),
        scene_case(
            "negative sphere shininess",
            "[[sphere]]\nmaterial = { shininess = -0.5 }\n",
            "s.toml: `sphere[0].material.shininess`: must not be negative",
        ),
        // Models and spheres.
        scene_case(
            "zero scale component",
            "[[model]]\npath = \"m.obj\"\nscale = [1, 0, 1]\n",
            "s.toml: `model[0].scale`: no component may be 0, got [1, 0, 1]",
        ),
        scene_case(
            "crease below 0",
            "[[model]]\npath = \"m.obj\"\ncrease_deg = -1\n",
            "s.toml: `model[0].crease_deg`: must be within [0, 180], got -1",
        ),
        scene_case(
            "crease above 180",
            "[[model]]\npath = \"m.obj\"\ncrease_deg = 181\n",
            "s.toml: `model[0].crease_deg`: must be within [0, 180], got 181",
        ),
        scene_case(
            "radius 0",
            "[[sphere]]\nradius = 0\n",
            "s.toml: `sphere[0].radius`: must be > 0, got 0",
        ),
        scene_case(
            "negative radius",
            "[[sphere]]\n[[sphere]]\nradius = -2\n",
            "s.toml: `sphere[1].radius`: must be > 0, got -2",
        ),
        scene_case(
            "model file that cannot be read",
            "[[model]]\npath = \"missing.obj\"\n",
            "s.toml: `model[0].path`: cannot read ",
        ),
        scene_case(
            "model without a path (the default bunny.obj is not there)",
            "[[model]]\n",
            "s.toml: `model[0].path`: cannot read ",
        ),
        Case {
            name: "a model that is broken, named by its own file",
            files: vec![
                ("s.toml", "[[model]]\npath = \"m.obj\"\n".into()),
                ("m.obj", with_tri("f 1 2 7\n")),
            ],
            args: vec!["s.toml"],
            expect: Expect::Error,
            want: vec!["m.obj: line 4: vertex index 7 is out of range"],
        },
        // Broken TOML.
        scene_case(
            "missing value",
            "width =\n",
            "s.toml: line 1: invalid TOML: ",
        ),
        scene_case(
            "unclosed table header",
            "width = 8\n[camera\nnear = 1\n",
            "s.toml: line 2: invalid TOML: ",
        ),
        scene_case(
            "unclosed array",
            "width = 8\nbackground = [0, 0,\n",
            "s.toml: line ",
        ),
        scene_case(
            "unterminated string",
            "\n\nshading = \"flat\n",
            "s.toml: line 3: invalid TOML: ",
        ),
        scene_case(
            "duplicate key",
            "width = 8\nwidth = 9\n",
            "s.toml: line 2: invalid TOML: ",
        ),
        scene_case(
            "number beyond f64",
            "[camera]\nfar = 1e400\n",
            "s.toml: line 2: invalid TOML: ",
        ),
        scene_case(
            "integer beyond i64",
            "width = 99999999999999999999\n",
            "s.toml: line 1: invalid TOML: ",
        ),
        scene_case(
            "deeply nested arrays",
            // 10 000 levels: the parser's recursion limit, not a stack overflow.
            {
                let s: &'static str =
                    Box::leak(format!("a = {}", "[".repeat(10_000)).into_boxed_str());
                s
            },
            "s.toml: line 1: invalid TOML: ",
        ),
        Case {
            name: "scene file not UTF-8",
            files: vec![("s.toml", b"width = 8\n\xff\xfe\n".to_vec())],
            args: vec!["s.toml"],
            expect: Expect::Error,
            want: vec!["s.toml: line 2: invalid TOML: the file is not UTF-8 text"],
        },
        Case {
            name: "scene file of random bytes",
            files: vec![("s.toml", noise(2048, 3))],
            args: vec!["s.toml"],
            expect: Expect::Error,
            want: vec!["s.toml: line "],
        },
        Case {
            name: "missing scene file",
            files: vec![],
            args: vec!["missing.toml"],
            expect: Expect::Error,
            want: vec!["missing.toml: No such file or directory"],
        },
        // Output that cannot be written.
        Case {
            name: "output folder does not exist",
            files: vec![("m.obj", with_tri("f 1 2 3\n"))],
            args: vec![
                "m.obj",
                "--width",
                "8",
                "--height",
                "8",
                "-o",
                "out/no/x.png",
            ],
            expect: Expect::Usage,
            want: vec!["--output: the folder out/no does not exist"],
        },
        Case {
            name: "output is a folder",
            files: vec![
                ("m.obj", with_tri("f 1 2 3\n")),
                ("out/x.png/keep", Vec::new()),
            ],
            args: vec!["m.obj", "--width", "8", "--height", "8", "-o", "out/x.png"],
            expect: Expect::Usage,
            want: vec!["--output: out/x.png is a folder"],
        },
        Case {
            name: "output ends in a slash",
            files: vec![("m.obj", with_tri("f 1 2 3\n"))],
            args: vec!["m.obj", "--width", "8", "--height", "8", "-o", "newdir/"],
            expect: Expect::Usage,
            want: vec!["--output: newdir/ names a folder"],
        },
    ]
}

fn flag_cases() -> Vec<Case> {
    vec![
        flag_case(
            "--width 0",
            vec!["m.obj", "--width", "0"],
            "invalid value '0' for '--width <WIDTH>'",
        ),
        flag_case(
            "--width 99999",
            vec!["m.obj", "--width", "99999"],
            "invalid value '99999' for '--width <WIDTH>'",
        ),
        flag_case(
            "--height 0",
            vec!["m.obj", "--height", "0"],
            "invalid value '0' for '--height <HEIGHT>'",
        ),
        // A negative value is the flag's invalid value, not an unexpected
        // argument with a tip to write `-- -5` (which does not work).
        flag_case(
            "--width -5",
            vec!["m.obj", "--width", "-5"],
            "invalid value '-5' for '--width <WIDTH>': -5 is not in 1..=16384",
        ),
        flag_case(
            "--samples -2",
            vec!["m.obj", "--samples", "-2"],
            "invalid value '-2' for '--samples <SAMPLES>'",
        ),
        flag_case(
            "--threads negative",
            vec!["m.obj", "--threads", "-1"],
            "invalid value '-1' for '--threads <THREADS>': -1 is not in 0..=256",
        ),
        flag_case(
            "--width not a number",
            vec!["m.obj", "--width", "wide"],
            "invalid value 'wide' for '--width <WIDTH>'",
        ),
        flag_case(
            "--samples 99",
            vec!["m.obj", "--samples", "99"],
            "invalid value '99' for '--samples <SAMPLES>'",
        ),
        flag_case(
            "--samples 0",
            vec!["m.obj", "--samples", "0"],
            "invalid value '0' for '--samples <SAMPLES>'",
        ),
        flag_case(
            "--shading not a mode",
            vec!["m.obj", "--shading", "toon"],
            "invalid value 'toon' for '--shading <SHADING>'",
        ),
        flag_case(
            "--cull not a mode",
            vec!["m.obj", "--cull", "front"],
            "invalid value 'front' for '--cull <CULL>'",
        ),
        flag_case(
            "--threads not a number",
            vec!["m.obj", "--threads", "many"],
            "invalid value 'many' for '--threads <THREADS>'",
        ),
        flag_case(
            "--threads above 256",
            vec!["m.obj", "--threads", "257"],
            "invalid value '257' for '--threads <THREADS>': 257 is not in 0..=256",
        ),
        flag_case(
            "unknown flag",
            vec!["m.obj", "--bogus"],
            "unexpected argument '--bogus'",
        ),
        flag_case("no input", vec![], "<INPUT>"),
        // Checked before rendering: no image is left.
        Case {
            name: "--terms names a file",
            files: vec![("m.obj", with_tri("f 1 2 3\n")), ("afile", b"x".to_vec())],
            args: vec!["m.obj", "--terms", "afile"],
            expect: Expect::Usage,
            want: vec!["--terms: afile is a file, not a folder"],
        },
        flag_case(
            "flag without its value",
            vec!["m.obj", "--width"],
            "'--width <WIDTH>'",
        ),
    ]
}

/// Every file in `dir`, recursively, relative to it.
fn listing(dir: &Path) -> Vec<String> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).expect("list the temp dir") {
            let path = entry.expect("list the temp dir").path();
            if path.is_dir() {
                stack.push(path);
            } else {
                let rel = path.strip_prefix(dir).expect("inside").display();
                out.push(rel.to_string());
            }
        }
    }
    out.sort();
    out
}

/// Runs one case in a fresh temporary folder and returns what is wrong.
fn run(case: &Case) -> Result<(), String> {
    let dir = tempfile::tempdir().map_err(|e| format!("tempdir: {e}"))?;
    std::fs::create_dir(dir.path().join("out")).map_err(|e| e.to_string())?;
    for (name, bytes) in &case.files {
        let path = dir.path().join(name);
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent).map_err(|e| e.to_string())?;
        }
        std::fs::write(&path, bytes).map_err(|e| e.to_string())?;
    }
    let before = listing(dir.path());
    let mut args = vec!["render"];
    args.extend(&case.args);
    if !case.args.contains(&"-o") {
        args.extend(["-o", "out/x.png"]);
    }
    let output = Command::new(env!("CARGO_BIN_EXE_scanline"))
        .args(&args)
        .current_dir(dir.path())
        .env("RUST_BACKTRACE", "1")
        .output()
        .map_err(|e| format!("cannot run the binary: {e}"))?;
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    let code = output.status.code();
    let fail = |why: &str| Err(format!("{why}; exit {code:?}, stderr:\n{stderr}"));
    if stderr.contains("panicked")
        || stderr.contains("backtrace")
        || stderr.contains("RUST_BACKTRACE")
    {
        return fail("a panic");
    }
    for want in &case.want {
        if !stderr.contains(want) {
            return fail(&format!("stderr lacks {want:?}"));
        }
    }
    let after = listing(dir.path());
    match case.expect {
        Expect::Error | Expect::Usage => {
            if after != before {
                return fail(&format!("files left behind: {after:?} (before {before:?})"));
            }
        }
        Expect::Warning => {
            let mut want_files = before.clone();
            want_files.push("out/x.png".into());
            want_files.sort();
            if after != want_files {
                return fail(&format!("expected only out/x.png more, got {after:?}"));
            }
        }
    }
    match case.expect {
        Expect::Error => {
            if code != Some(1) {
                return fail("exit code is not 1");
            }
            let lines: Vec<&str> = stderr.lines().collect();
            if lines.len() != 1 || !lines[0].starts_with("scanline: error: ") {
                return fail("not one `scanline: error:` line");
            }
        }
        Expect::Usage => {
            if code != Some(2) {
                return fail("exit code is not 2");
            }
            // clap: one `error:` line naming the flag, then its usage hint.
            let errors = stderr.lines().filter(|l| l.starts_with("error: ")).count();
            if errors != 1 || !stderr.starts_with("error: ") {
                return fail("not exactly one leading `error:` line");
            }
        }
        Expect::Warning => {
            if code != Some(0) {
                return fail("exit code is not 0");
            }
            let ok = stderr.lines().all(|l| {
                l.starts_with("scanline: warning: ") && !l.contains('\r') || l.starts_with("wrote ")
            });
            if !ok {
                return fail("a line that is neither a warning nor `wrote`");
            }
        }
    }
    Ok(())
}

fn run_all(cases: Vec<Case>) {
    let failures: Vec<String> = cases
        .iter()
        .filter_map(|c| run(c).err().map(|e| format!("[{}] {e}", c.name)))
        .collect();
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n\n")
    );
}

#[test]
fn malformed_obj_files_name_the_file_and_line() {
    run_all(obj_cases());
}

#[test]
fn broken_or_missing_mtl_is_a_warning_and_bad_numbers_an_error() {
    run_all(mtl_cases());
}

#[test]
fn every_invalid_scene_key_and_broken_toml_names_the_file_and_key() {
    run_all(scene_cases());
}

#[test]
fn bad_flags_are_usage_errors_naming_the_flag() {
    run_all(flag_cases());
}

/// A device or a FIFO where a file is expected is refused, never read: an
/// MTL that is `/dev/zero` would fill memory and a FIFO would block. An MTL
/// is a warning (the render goes on), an OBJ or scene an error naming it.
#[cfg(unix)]
#[test]
fn devices_and_fifos_are_refused_not_read() {
    use std::os::unix::fs::symlink;
    use std::time::{Duration, Instant};
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    symlink("/dev/zero", d.join("zero.mtl")).unwrap();
    symlink("/dev/zero", d.join("zero.obj")).unwrap();
    std::fs::write(d.join("a.obj"), format!("mtllib zero.mtl\n{TRI}f 1 2 3\n")).unwrap();
    std::fs::write(d.join("s.toml"), "[[model]]\npath = \"zero.obj\"\n").unwrap();
    let mut cases = vec![
        (
            vec!["a.obj"],
            0,
            "zero.mtl: not a regular file (a device, FIFO or socket)",
        ),
        (vec!["zero.obj"], 1, "zero.obj: not a regular file"),
        (
            vec!["s.toml"],
            1,
            "`model[0].path`: cannot read zero.obj: not a regular file",
        ),
    ];
    // A FIFO, where `mkfifo` exists.
    let fifo = std::process::Command::new("mkfifo")
        .arg(d.join("f.mtl"))
        .status()
        .is_ok_and(|s| s.success());
    if fifo {
        std::fs::write(d.join("b.obj"), format!("mtllib f.mtl\n{TRI}f 1 2 3\n")).unwrap();
        cases.push((vec!["b.obj"], 0, "f.mtl: not a regular file"));
    }
    for (args, want_code, want) in cases {
        let mut child = Command::new(env!("CARGO_BIN_EXE_scanline"))
            .arg("render")
            .args(&args)
            .args(["--width", "8", "--height", "6", "-o", "x.png"])
            .current_dir(d)
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let start = Instant::now();
        let status = loop {
            if let Some(status) = child.try_wait().unwrap() {
                break status;
            }
            if start.elapsed() > Duration::from_secs(60) {
                child.kill().unwrap();
                panic!("{args:?}: still running after 60 s (reading a device or FIFO?)");
            }
            std::thread::sleep(Duration::from_millis(20));
        };
        let mut stderr = String::new();
        std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut stderr).unwrap();
        assert_eq!(status.code(), Some(want_code), "{args:?}: {stderr}");
        assert!(
            stderr.contains(want),
            "{args:?}: stderr lacks {want:?}:\n{stderr}"
        );
    }
}
