//! The preview window under a real X server: `scanline view` opens a window
//! on Xvfb (started here; `.ci/xvfb.sh` installs it), renders, and what it
//! showed (`--screenshot`) must be byte for byte what `scanline render`
//! makes of the same scene. Scripted keys (`--keys`) must end in the camera
//! and modes that the headless controller (`scanline::view`) predicts.
//!
//! Without Xvfb and without a `DISPLAY` the window tests print a notice and
//! pass without running; the no-display error is tested everywhere.
#![cfg(feature = "window")]
// The helpers below are test code too: a failed unwrap is a failed test.
#![allow(clippy::unwrap_used)]

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};

use scanline::view::{parse_keys, state_toml, Quality, ViewState};
use scanline::Scene;

const BIN: &str = env!("CARGO_BIN_EXE_scanline");

fn model(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("models")
        .join(name)
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("scanline-window-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// An X display for the test: our own Xvfb (preferred: a known screen and
/// no window manager to change the window's size), else `DISPLAY`.
struct Display {
    name: String,
    xvfb: Option<Child>,
}

impl Drop for Display {
    fn drop(&mut self) {
        if let Some(child) = &mut self.xvfb {
            let _ = child.kill();
            let _ = child.wait();
        }
    }
}

fn display(test: &str) -> Option<Display> {
    // Xvfb picks a free display number itself and writes it to fd 1.
    let spawned = Command::new("Xvfb")
        .args([
            "-displayfd",
            "1",
            "-screen",
            "0",
            "1024x768x24",
            "-nolisten",
            "tcp",
        ])
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn();
    if let Ok(mut child) = spawned {
        let mut line = String::new();
        if let Some(out) = child.stdout.take() {
            let _ = BufReader::new(out).read_line(&mut line);
        }
        let number = line.trim();
        if !number.is_empty() && number.chars().all(|c| c.is_ascii_digit()) {
            return Some(Display {
                name: format!(":{number}"),
                xvfb: Some(child),
            });
        }
        let _ = child.kill();
        let _ = child.wait();
        panic!("Xvfb started but did not report a display number (got {line:?})");
    }
    match std::env::var("DISPLAY") {
        Ok(d) if !d.is_empty() => Some(Display {
            name: d,
            xvfb: None,
        }),
        _ => {
            println!("skipping {test}: no Xvfb and no DISPLAY (install Xvfb: bash .ci/xvfb.sh)");
            None
        }
    }
}

/// Runs `scanline` in `dir` on `display` (X11 only: no Wayland variables).
fn scanline(dir: &Path, display: Option<&str>, args: &[&str]) -> Output {
    let mut cmd = Command::new(BIN);
    cmd.args(args)
        .current_dir(dir)
        .env_remove("WAYLAND_DISPLAY")
        .env_remove("WAYLAND_SOCKET")
        .env_remove("DISPLAY");
    if let Some(d) = display {
        cmd.env("DISPLAY", d);
    }
    let out = cmd.output().unwrap();
    assert!(
        !String::from_utf8_lossy(&out.stderr).contains("panicked"),
        "scanline {args:?} panicked:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn ok(out: &Output, what: &str) -> String {
    assert!(
        out.status.success(),
        "{what} failed ({}):\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout.clone()).unwrap()
}

fn same_bytes(a: &Path, b: &Path) {
    let (x, y) = (std::fs::read(a).unwrap(), std::fs::read(b).unwrap());
    assert!(
        x == y,
        "{} ({} bytes) differs from {} ({} bytes)",
        a.display(),
        x.len(),
        b.display(),
        y.len()
    );
}

#[test]
fn view_screenshot_is_scanline_render_byte_for_byte() {
    let Some(display) = display("view_screenshot_is_scanline_render_byte_for_byte") else {
        return;
    };
    let dir = temp_dir("plain");
    let torus = model("torus.obj");
    let torus = torus.to_str().unwrap();
    for (shading, samples) in [("flat", "1"), ("phong", "2")] {
        let size = [
            "--width",
            "160",
            "--height",
            "120",
            "--shading",
            shading,
            "--samples",
            samples,
        ];
        let shot = format!("view-{shading}.png");
        let mut view = vec!["view", torus, "--frames", "3", "--screenshot", &shot];
        view.extend(size);
        ok(&scanline(&dir, Some(&display.name), &view), "scanline view");
        let reference = format!("render-{shading}.png");
        let mut render = vec!["render", torus, "-o", &reference];
        render.extend(size);
        ok(&scanline(&dir, None, &render), "scanline render");
        same_bytes(&dir.join(&shot), &dir.join(&reference));
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn scripted_keys_end_in_the_predicted_camera_and_mode() {
    let Some(display) = display("scripted_keys_end_in_the_predicted_camera_and_mode") else {
        return;
    };
    let dir = temp_dir("keys");
    let torus = model("torus.obj");
    let script = "2 right right +";
    // One key a frame, and one frame more to show the last one.
    let out = scanline(
        &dir,
        Some(&display.name),
        &[
            "view",
            torus.to_str().unwrap(),
            "--width",
            "160",
            "--height",
            "120",
            "--keys",
            script,
            "--frames",
            "5",
            "--print-state",
            "--screenshot",
            "view.png",
        ],
    );
    let printed = ok(&out, "scanline view --keys");

    // What the headless controller says the script leads to.
    let mut base = Scene::for_model(&torus);
    base.width = 160;
    base.height = 120;
    let mut state = ViewState::new(&base);
    assert!(!state.apply_keys(&parse_keys(script).unwrap()));
    let expected = state.scene(&base, 160, 120, Quality::Full);
    assert_eq!(expected.shading, scanline::scene::Shading::Faceted);
    assert_ne!(expected.camera, base.camera, "the script moves the camera");
    assert_eq!(printed, state_toml(&expected));
    let back = Scene::parse(&printed, Path::new("printed"), Path::new("")).unwrap();
    assert_eq!(back.camera, expected.camera);
    assert_eq!(back.shading, expected.shading);

    // The window showed what `scanline render` makes of that scene.
    let scene_file = dir.join("state.toml");
    let model_line = format!("\n[[model]]\npath = {:?}\n", torus.to_str().unwrap());
    std::fs::write(&scene_file, format!("{printed}{model_line}")).unwrap();
    ok(
        &scanline(&dir, None, &["render", "state.toml", "-o", "render.png"]),
        "scanline render state.toml",
    );
    same_bytes(&dir.join("view.png"), &dir.join("render.png"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn p_writes_a_screenshot_named_after_the_model_and_q_quits() {
    let Some(display) = display("p_writes_a_screenshot_named_after_the_model_and_q_quits") else {
        return;
    };
    let dir = temp_dir("p");
    let cube = model("cube.obj");
    // No --frames: Q has to end the loop.
    let out = scanline(
        &dir,
        Some(&display.name),
        &[
            "view",
            cube.to_str().unwrap(),
            "--width",
            "64",
            "--height",
            "48",
            "--keys",
            "p p q",
        ],
    );
    ok(&out, "scanline view --keys 'p p q'");
    let stderr = String::from_utf8_lossy(&out.stderr);
    for name in ["cube-view-001.png", "cube-view-002.png"] {
        assert!(
            dir.join(name).exists(),
            "{name} not written; stderr:\n{stderr}"
        );
        assert!(
            stderr.contains(name),
            "the path of {name} is not said:\n{stderr}"
        );
    }
    ok(
        &scanline(
            &dir,
            None,
            &[
                "render",
                cube.to_str().unwrap(),
                "--width",
                "64",
                "--height",
                "48",
                "-o",
                "r.png",
            ],
        ),
        "scanline render",
    );
    same_bytes(&dir.join("cube-view-001.png"), &dir.join("r.png"));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A P screenshot that cannot be written (the current folder is /proc) is
/// said and the window goes on: the next key still acts, and the final
/// `--screenshot` and `--print-state` are written.
#[cfg(target_os = "linux")]
#[test]
fn a_screenshot_that_cannot_be_written_does_not_end_the_window() {
    let Some(display) = display("a_screenshot_that_cannot_be_written_does_not_end_the_window")
    else {
        return;
    };
    let dir = temp_dir("p-fails");
    let cube = model("cube.obj");
    let shot = dir.join("final.png");
    let out = scanline(
        Path::new("/proc"),
        Some(&display.name),
        &[
            "view",
            cube.to_str().unwrap(),
            "--width",
            "64",
            "--height",
            "48",
            "--frames",
            "4",
            "--keys",
            "p 2",
            "--screenshot",
            shot.to_str().unwrap(),
            "--print-state",
        ],
    );
    let state = ok(&out, "scanline view --keys 'p 2' in /proc");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("cube-view-001.png"), "{stderr}");
    assert!(shot.exists(), "the final screenshot is written: {stderr}");
    // The key after the failed screenshot acted.
    assert!(state.contains("shading = \"faceted\""), "{state}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn without_a_display_view_says_so_and_exits_1() {
    let dir = temp_dir("nodisplay");
    let out = scanline(
        &dir,
        None,
        &["view", model("cube.obj").to_str().unwrap(), "--frames", "1"],
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "stderr:\n{stderr}");
    assert!(
        stderr.starts_with(
            "scanline: error: window: cannot open a window (no display: DISPLAY is not set"
        ),
        "{stderr}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn unknown_scripted_keys_are_an_error_naming_the_flag() {
    let dir = temp_dir("badkeys");
    let out = scanline(
        &dir,
        None,
        &[
            "view",
            model("cube.obj").to_str().unwrap(),
            "--keys",
            "2 jump",
        ],
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        out.status.code(),
        Some(2),
        "a bad flag value is a usage error; stderr:\n{stderr}"
    );
    assert!(
        stderr.contains("--keys: unknown key `jump`") && stderr.trim_end().lines().count() == 1,
        "{stderr}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
