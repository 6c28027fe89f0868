//! The command line as a user runs it: exit codes (0 success, 1 failure,
//! 2 usage), one-line messages on stderr naming the file, key or flag.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;
use std::process::{Command, Output};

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

fn models(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("models")
        .join(name)
        .display()
        .to_string()
}

#[test]
fn bare_command_renders_the_default_model_and_says_where() {
    let dir = tempfile::tempdir().unwrap();
    let o = run(dir.path(), &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = dir.path().join("scanline.png");
    let frame = scanline::output::read_png(&out).unwrap();
    assert_eq!((frame.width, frame.height), (800, 600));
    assert!(frame.rgb.iter().any(|&b| b > 0));
    assert!(stderr(&o).contains("scanline.png"), "{}", stderr(&o));
}

#[test]
fn render_writes_the_png_and_flags_override_the_scene() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("s.toml"),
        format!(
            "width = 10\nheight = 10\n[[model]]\npath = \"{}\"\n",
            models("cube.obj").replace('\\', "/")
        ),
    )
    .unwrap();
    let o = run(
        dir.path(),
        &[
            "render",
            "s.toml",
            "-o",
            "x.png",
            "--width",
            "33",
            "--height",
            "22",
            "--shading",
            "phong",
            "--cull",
            "none",
            "--samples",
            "2",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let f = scanline::output::read_png(&dir.path().join("x.png")).unwrap();
    assert_eq!((f.width, f.height), (33, 22));
    // Default output name: the input's stem.
    let o = run(
        dir.path(),
        &[
            "render",
            &models("torus.obj"),
            "--width",
            "20",
            "--height",
            "20",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(dir.path().join("torus.png").is_file());
}

#[test]
fn every_error_path_names_what_is_wrong_with_the_right_exit_code() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("badkey.toml"), "width = 10\nwidht = 3\n").unwrap();
    std::fs::write(d.join("badval.toml"), "[camera]\nnear = -1\n").unwrap();
    std::fs::write(d.join("broken.toml"), "width = \n").unwrap();
    std::fs::write(d.join("nomodel.toml"), "[[model]]\npath = \"gone.obj\"\n").unwrap();
    std::fs::write(d.join("bad.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n").unwrap();
    let cases: &[(&[&str], i32, &str)] = &[
        (&["render", "missing.toml"], 1, "missing.toml"),
        (&["render", "missing.obj"], 1, "missing.obj"),
        (
            &["render", "badkey.toml"],
            1,
            "badkey.toml: `widht`: unknown key",
        ),
        (
            &["render", "badval.toml"],
            1,
            "badval.toml: `camera.near`: must be > 0",
        ),
        (
            &["render", "broken.toml"],
            1,
            "broken.toml: line 1: invalid TOML",
        ),
        (
            &["render", "nomodel.toml"],
            1,
            "nomodel.toml: `model[0].path`: cannot read",
        ),
        (
            &["render", "bad.obj"],
            1,
            "bad.obj: line 4: vertex index 9 is out of range",
        ),
        (
            &["render", "bad.obj", "-o", "/no/such/dir/x.png"],
            1,
            "bad.obj",
        ),
        (&["render", "--width", "0", "x.obj"], 2, "--width"),
        (&["render", "--width", "abc", "x.obj"], 2, "--width"),
        (&["render", "--samples", "17", "x.obj"], 2, "--samples"),
        (&["render", "--shading", "toon", "x.obj"], 2, "--shading"),
        (&["render", "--cull", "front", "x.obj"], 2, "--cull"),
        (&["render"], 2, "<INPUT>"),
        (&["render", "x.obj", "--bogus"], 2, "--bogus"),
        (&["frobnicate"], 2, "frobnicate"),
    ];
    for (args, code, want) in cases {
        let o = run(d, args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(*code), "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: {err:?} lacks {want:?}");
        assert!(
            !err.contains("panicked") && !err.contains("RUST_BACKTRACE"),
            "{args:?}: {err}"
        );
        if *code == 1 {
            assert_eq!(
                err.trim_end().lines().count(),
                1,
                "{args:?}: one line: {err:?}"
            );
            assert!(err.starts_with("scanline: error: "), "{err}");
        }
    }
    // An output into a missing folder is refused before rendering, naming
    // the flag and the folder, and leaves nothing behind.
    let o = run(
        d,
        &["render", &models("cube.obj"), "-o", "/no/such/dir/x.png"],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("--output: the folder /no/such/dir does not exist"),
        "{}",
        stderr(&o)
    );
    let leftovers: Vec<_> = std::fs::read_dir(d)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".png") || n.ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

#[test]
fn threads_above_256_is_a_usage_error_naming_the_flag() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cube = models("cube.obj");
    for command in ["render", "bench"] {
        for threads in ["257", "3000", "18446744073709551615"] {
            let o = run(d, &[command, &cube, "--threads", threads]);
            let err = stderr(&o);
            assert_eq!(o.status.code(), Some(2), "{command} {threads}: {err}");
            assert!(
                err.contains(&format!(
                    "invalid value '{threads}' for '--threads <THREADS>'"
                )) && err.contains("0..=256"),
                "{command} {threads}: {err}"
            );
        }
    }
    // The bounds themselves are accepted: 0 (all cores, the default) and 256.
    for threads in ["0", "256"] {
        let o = run(
            d,
            &[
                "render",
                &cube,
                "--threads",
                threads,
                "--width",
                "16",
                "--height",
                "12",
            ],
        );
        assert_eq!(o.status.code(), Some(0), "{threads}: {}", stderr(&o));
    }
}

/// A negative number is the flag's invalid value, naming the flag and its
/// range, in every command: not clap's "unexpected argument" with a tip to
/// write `-- -5`, which does not work.
#[test]
fn negative_flag_values_are_the_flags_invalid_values() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cube = models("cube.obj");
    let cases: &[(&[&str], &str, &str)] = &[
        (
            &["render", &cube, "--width", "-5"],
            "'--width <WIDTH>'",
            "1..=16384",
        ),
        (
            &["render", &cube, "--height", "-1"],
            "'--height <HEIGHT>'",
            "1..=16384",
        ),
        (
            &["render", &cube, "--samples", "-2"],
            "'--samples <SAMPLES>'",
            "1..=16",
        ),
        (
            &["render", &cube, "--threads", "-1"],
            "'--threads <THREADS>'",
            "0..=256",
        ),
        (
            &["bench", &cube, "--frames", "-3"],
            "'--frames <FRAMES>'",
            "1..=100000",
        ),
        (
            &["bench", &cube, "--threads", "-8"],
            "'--threads <THREADS>'",
            "0..=256",
        ),
        (
            &["view", &cube, "--frames", "-1"],
            "'--frames <FRAMES>'",
            "1..=1000000000000",
        ),
        (
            &["view", &cube, "--frames", "0"],
            "'--frames <FRAMES>'",
            "1..=1000000000000",
        ),
        (
            &["explain", &cube, "--pixel", "-3,4"],
            "'--pixel <X,Y>'",
            "non-negative",
        ),
    ];
    for (args, flag, range) in cases {
        let o = run(d, args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains(&format!("invalid value '{}' for {flag}", args[3]))
                && err.contains(range)
                && !err.contains("unexpected argument"),
            "{args:?}: {err}"
        );
    }
}

/// `view`'s arguments are read before a window is needed: a key script that
/// starts with `-` (zoom out) is a script, not an unknown flag, and a
/// `--screenshot` into a missing folder is refused before the window opens.
#[test]
fn view_takes_a_script_starting_with_minus_and_checks_the_screenshot_folder() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cube = models("cube.obj");
    let no_display = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_scanline"))
            .current_dir(d)
            .args(args)
            .env("DISPLAY", ":65000")
            .env_remove("WAYLAND_DISPLAY")
            .output()
            .expect("runs")
    };
    for keys in ["- -", "-,+", "- left"] {
        let o = no_display(&["view", &cube, "--frames", "2", "--keys", keys]);
        let err = stderr(&o);
        // Without a display the window cannot open (exit 1); the script
        // itself was taken.
        assert_eq!(o.status.code(), Some(1), "{keys}: {err}");
        assert!(err.contains("window"), "{keys}: {err}");
    }
    let o = no_display(&["view", &cube, "--screenshot", "missing/shot.png"]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--screenshot") && err.contains("missing"),
        "{err}"
    );
}

#[test]
fn the_reference_renders_on_the_threads_asked_for_and_the_same_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut pngs = Vec::new();
    for (threads, says) in [
        ("1", "reference on 1 thread,"),
        ("2", "reference on 2 threads,"),
    ] {
        let out = format!("ref{threads}.png");
        let o = run(
            d,
            &[
                "render",
                &models("torus.obj"),
                "--reference",
                "--threads",
                threads,
                "--shading",
                "phong",
                "--width",
                "40",
                "--height",
                "30",
                "-o",
                &out,
            ],
        );
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(0), "{err}");
        assert!(err.contains(says), "{threads}: {err}");
        pngs.push(std::fs::read(d.join(&out)).unwrap());
    }
    assert_eq!(pngs[0], pngs[1], "the PNG files differ");
    let frame = scanline::output::read_png(&d.join("ref1.png")).unwrap();
    assert!(frame.rgb.iter().any(|&b| b > 0));
}

#[test]
fn help_and_version_exit_zero() {
    let dir = tempfile::tempdir().unwrap();
    for args in [&["--help"][..], &["--version"], &["render", "--help"]] {
        let o = run(dir.path(), args);
        assert_eq!(o.status.code(), Some(0));
        assert!(!o.stdout.is_empty());
    }
}

/// `-o` naming a FIFO (as `/dev/null` or `/dev/stdout` would be) writes the
/// PNG into it: the usual temporary file renamed over the target would
/// replace the device with a file (run as root, `-o /dev/null` replaced
/// the system's `/dev/null` with a PNG). A FIFO in a temporary folder
/// stands in for the device, so that a regression harms nothing.
#[cfg(unix)]
#[test]
fn output_to_a_fifo_is_written_into_not_replaced() {
    use std::os::unix::fs::FileTypeExt;
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("out.png");
    let made = Command::new("mkfifo").arg(&fifo).status();
    if !made.is_ok_and(|s| s.success()) {
        eprintln!("no mkfifo here: skipped");
        return;
    }
    // The reader: everything written into the FIFO until it is closed.
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read(fifo).unwrap())
    };
    let o = run(
        dir.path(),
        &[
            "render",
            &models("cube.obj"),
            "--width",
            "16",
            "--height",
            "12",
            "-o",
            "out.png",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    // Checked before the reader is joined: a replaced FIFO never gets a
    // writer, and its reader would wait for ever.
    let kind = std::fs::symlink_metadata(&fifo).unwrap().file_type();
    assert!(kind.is_fifo(), "out.png is no longer a FIFO: {kind:?}");
    let bytes = reader.join().unwrap();
    assert!(
        bytes.starts_with(b"\x89PNG"),
        "the FIFO got {} bytes",
        bytes.len()
    );
    let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
    assert_eq!(left.len(), 1, "a temporary file was left: {left:?}");
}

/// `-o` (or the default output) naming a file the render reads (the scene
/// or model given, a model of the scene or an MTL file, however the path is
/// spelt) is refused with a usage error naming `--output`, and the file is
/// left as it was; an output that does not exist yet is written.
#[test]
fn output_over_an_input_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::create_dir(d.join("sub")).unwrap();
    let files = [
        (
            "m.obj",
            "mtllib a.mtl\nusemtl red\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
        ),
        ("a.mtl", "newmtl red\nKd 1 0 0\n"),
        (
            "s.toml",
            "width = 8\nheight = 6\n[[model]]\npath = \"m.obj\"\n",
        ),
        // Its default output, `m.png` in the current folder, is its model.
        (
            "sub/m.toml",
            "width = 8\nheight = 6\n[[model]]\npath = \"../m.png\"\n",
        ),
        ("m.png", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"),
    ];
    for (name, text) in files {
        std::fs::write(d.join(name), text).unwrap();
    }
    let cases: [&[&str]; 7] = [
        &["render", "m.obj", "-o", "m.obj"],
        &["render", "m.obj", "--output", "./sub/../m.obj"],
        &["render", "m.obj", "-o", "a.mtl"],
        &["render", "s.toml", "-o", "s.toml"],
        &["render", "s.toml", "-o", "m.obj"],
        &["render", "s.toml", "-o", "a.mtl", "--reference"],
        &["render", "sub/m.toml"],
    ];
    for args in cases {
        let o = run(d, args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains("--output: refusing to write the image to"),
            "{args:?}: {err}"
        );
        assert!(!err.contains("wrote"), "{args:?}: {err}");
    }
    for (name, text) in files {
        assert_eq!(
            std::fs::read_to_string(d.join(name)).unwrap(),
            text,
            "{name} was changed"
        );
    }
    let o = run(d, &["render", "s.toml", "-o", "new.png"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(scanline::output::read_png(&d.join("new.png")).is_ok());
}

#[test]
fn an_output_named_other_than_png_is_written_as_png_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let cube = models("cube.obj");
    for (name, warned) in [("out.jpg", true), ("out.PNG", false)] {
        let args = [
            "render", &cube, "--width", "40", "--height", "30", "-o", name,
        ];
        let o = run(dir.path(), &args);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let bytes = std::fs::read(dir.path().join(name)).unwrap();
        assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n"), "{name}: PNG data");
        let said = stderr(&o).contains(&format!("{name} holds PNG data"));
        assert_eq!(said, warned, "{name}: {}", stderr(&o));
    }
}

/// A closed pipe on stdout or stderr is not a panic: `print!` and
/// `eprint!` panic there ("failed printing to stdout: Broken pipe", exit
/// 101), as in `scanline explain ... | head -1` or `2>&1 | true`. The pipe's
/// read end is closed before the command writes.
#[test]
fn a_closed_pipe_on_stdout_or_stderr_is_not_a_panic() {
    use std::process::Stdio;
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("bad.toml"), "width = 8\nwidth = 9\n").unwrap();
    let bin = env!("CARGO_BIN_EXE_scanline");
    // stdout closed: help, a bench's JSON, an explained pixel.
    let obj = models("cube.obj");
    let cases: [(&[&str], bool); 4] = [
        (&["--help"], true),
        (&["bench", &obj, "--frames", "1", "--json"], true),
        (&["explain", &obj, "--pixel", "1,1"], true),
        // stderr closed: an error message, exit 1.
        (&["render", "bad.toml"], false),
    ];
    for (args, on_stdout) in cases {
        let mut cmd = Command::new(bin);
        cmd.current_dir(dir.path()).args(args).stdin(Stdio::null());
        if on_stdout {
            cmd.stdout(Stdio::piped()).stderr(Stdio::null());
        } else {
            cmd.stdout(Stdio::null()).stderr(Stdio::piped());
        }
        let mut child = cmd.spawn().unwrap();
        drop(child.stdout.take());
        drop(child.stderr.take());
        let status = child.wait().unwrap();
        assert_ne!(status.code(), Some(101), "{args:?}: panicked");
        assert!(status.code().is_some(), "{args:?}: killed by a signal");
        if !on_stdout {
            assert_eq!(status.code(), Some(1), "{args:?}");
        }
    }
}

/// An output name of 250 bytes (the file system allows 255) is written:
/// the temporary file was the target's name plus about 12 bytes, "File
/// name too long".
#[test]
fn an_output_name_near_the_length_limit_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let name = format!("{}.png", "b".repeat(246));
    let o = run(
        dir.path(),
        &[
            "render",
            &models("cube.obj"),
            "--width",
            "8",
            "--height",
            "6",
            "-o",
            &name,
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(dir.path().join(&name).is_file());
    let left: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .filter(|n| n.to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(left.is_empty(), "{left:?}");
}

/// A folder argument that is an existing file is said to be one, naming the
/// argument (`create_dir_all` said only "File exists (os error 17)").
#[test]
fn a_folder_argument_that_is_a_file_is_said_to_be_one() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("afile"), "x").unwrap();
    let o = run(dir.path(), &["gen", "afile"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("DIR: afile is a file, not a folder"),
        "{}",
        stderr(&o)
    );
}

/// `--stats` with `--reference` says it prints nothing (it was silently
/// ignored).
#[test]
fn stats_with_the_reference_warn_that_there_are_none() {
    let dir = tempfile::tempdir().unwrap();
    let o = run(
        dir.path(),
        &[
            "render",
            &models("cube.obj"),
            "--width",
            "8",
            "--height",
            "6",
            "--reference",
            "--stats",
            "-o",
            "r.png",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("scanline: warning: --stats: the reference renderer keeps no counters"),
        "{}",
        stderr(&o)
    );
}

/// `-o -` writes the PNG to stdout (a pipe here; a terminal is refused),
/// a name without `.png` gets the warning every other name does, and a
/// name with a control character is shown escaped in the `wrote` line as
/// in errors.
#[test]
fn output_to_stdout_names_without_png_and_escaped_names() {
    let dir = tempfile::tempdir().unwrap();
    let cube = models("cube.obj");
    let o = run(
        dir.path(),
        &["render", &cube, "-o", "-", "--width", "12", "--height", "9"],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        o.stdout.starts_with(b"\x89PNG\r\n\x1a\n"),
        "PNG bytes on stdout"
    );
    assert!(
        stderr(&o).contains("wrote PNG to stdout (12x9,"),
        "{}",
        stderr(&o)
    );
    assert!(!dir.path().join("-").exists());
    std::fs::write(dir.path().join("p.png"), &o.stdout).unwrap();
    let frame = scanline::output::read_png(&dir.path().join("p.png")).unwrap();
    assert_eq!((frame.width, frame.height), (12, 9));

    let o = run(
        dir.path(),
        &[
            "render", &cube, "-o", "noext", "--width", "4", "--height", "4",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("noext holds PNG data whatever its name says (no `.png`)"),
        "{}",
        stderr(&o)
    );

    let odd = dir.path().join("c\u{1b}[2Jd.obj");
    std::fs::copy(&cube, &odd).unwrap();
    let o = run(
        dir.path(),
        &[
            "render",
            odd.to_str().unwrap(),
            "--width",
            "4",
            "--height",
            "4",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("c\\u{1b}[2Jd.png (4x4, flat, 1 sample a pixel"),
        "{err}"
    );
    assert!(!err.contains('\u{1b}'), "{err}");
}

/// A file that is neither `.obj` nor valid TOML says how it was read, and
/// a model without `path` says the default was tried.
#[test]
fn a_model_not_named_obj_and_a_model_without_a_path_say_so() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("a.ply"), "ply\nformat ascii 1.0\n").unwrap();
    let o = run(dir.path(), &["render", "a.ply"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("a.ply: line 1: invalid TOML")
            && stderr(&o)
                .contains("(read as a scene file: scanline reads Wavefront models named `.obj`"),
        "{}",
        stderr(&o)
    );
    std::fs::write(dir.path().join("s.toml"), "[[model]]\nfit = true\n").unwrap();
    let o = run(dir.path(), &["render", "s.toml"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("`model[0].path`: cannot read bunny.obj (no `path` given: the default"),
        "{}",
        stderr(&o)
    );
    std::fs::write(dir.path().join("e.toml"), "[[model]]\npath = \"\"\n").unwrap();
    let o = run(dir.path(), &["render", "e.toml"]);
    assert!(
        stderr(&o).contains("`model[0].path`: is empty"),
        "{}",
        stderr(&o)
    );
}

/// `--terms DIR` refuses, before rendering, a folder where one of its
/// images (`<stem>.term-*.png`) would replace an input, as `-o` does.
#[test]
fn term_images_never_replace_an_input() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("tt")).unwrap();
    let model = dir.path().join("tt").join("z.term-ambient.png");
    std::fs::copy(models("cube.obj"), &model).unwrap();
    let before = std::fs::read(&model).unwrap();
    std::fs::write(
        dir.path().join("z.toml"),
        "width = 8\nheight = 6\n[[model]]\npath = \"tt/z.term-ambient.png\"\n",
    )
    .unwrap();
    let o = run(dir.path(), &["render", "z.toml", "--terms", "tt"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("--terms: refusing to write term images into"),
        "{}",
        stderr(&o)
    );
    assert_eq!(
        std::fs::read(&model).unwrap(),
        before,
        "the input is untouched"
    );
    assert!(!dir.path().join("z.png").exists(), "nothing rendered");
    // Another stem writes beside it.
    let o = run(
        dir.path(),
        &["render", "z.toml", "-o", "y.png", "--terms", "tt"],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(dir.path().join("tt").join("y.term-ambient.png").exists());
}

/// A file in place of the command renders it (`scanline cube.obj` is
/// `scanline render cube.obj`); a mistyped command is still clap's usage
/// error, and a missing file a failure naming it.
#[test]
fn a_file_in_place_of_the_command_is_rendered() {
    let dir = tempfile::tempdir().unwrap();
    let cube = models("cube.obj");
    let o = run(
        dir.path(),
        &[&cube, "--width", "10", "--height", "8", "-o", "c.png"],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let frame = scanline::output::read_png(&dir.path().join("c.png")).unwrap();
    assert_eq!((frame.width, frame.height), (10, 8));
    let o = run(dir.path(), &["nothere.obj"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("nothere.obj: No such file"),
        "{}",
        stderr(&o)
    );
    let o = run(dir.path(), &["rendr", &cube]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("unrecognized subcommand 'rendr'"),
        "{}",
        stderr(&o)
    );
    let o = run(dir.path(), &["--help"]);
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("A file in place of the command renders it")
    );
}
