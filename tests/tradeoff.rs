//! `scanline tradeoff` end to end on a tiny scene of generated models (the
//! icosphere in front of a rotated cube) at 64x48: the files exist, the
//! table has every setting, the fast renderer agrees with the reference at
//! every setting (at most one step), and supersampling brings every mode
//! closer to ground truth.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::collections::HashMap;
use std::path::Path;
use std::process::Command;

use scanline::scene::Shading;
use scanline::tradeoff::{Setting, Threads};

fn models(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("models")
        .join(name)
        .display()
        .to_string()
}

fn tiny_scene(dir: &Path) -> std::path::PathBuf {
    let scene = format!(
        r#"
width = 320
height = 240
ambient = [0.1, 0.1, 0.1]

[camera]
eye = [0.4, 0.9, 3.6]
target = [0.0, 0.0, 0.0]
fov_y_deg = 40.0

[[light]]
position = [3.0, 4.0, 5.0]

[[model]]
path = "{}"
translate = [0.3, 0.0, 0.0]
[model.material]
ka = [0.8, 0.3, 0.2]
kd = [0.8, 0.3, 0.2]
ks = [0.6, 0.6, 0.6]
shininess = 40.0

[[model]]
path = "{}"
scale = [0.6, 0.6, 0.6]
rotate_deg = [20.0, 35.0, 0.0]
translate = [-0.9, 0.2, -1.2]
"#,
        models("icosphere.obj").replace('\\', "/"),
        models("cube.obj").replace('\\', "/"),
    );
    let path = dir.join("tiny.toml");
    std::fs::write(&path, scene).unwrap();
    path
}

/// The CSV as rows of column name -> value.
fn read_csv(path: &Path) -> Vec<HashMap<String, String>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    lines
        .map(|line| {
            // The scene name (first column) is quoted and has no commas here.
            let cells: Vec<&str> = line.split(',').collect();
            assert_eq!(cells.len(), header.len(), "{line}");
            header
                .iter()
                .cloned()
                .zip(cells.iter().map(|c| c.to_string()))
                .collect()
        })
        .collect()
}

fn num(row: &HashMap<String, String>, key: &str) -> f64 {
    row[key]
        .parse()
        .unwrap_or_else(|_| panic!("{key} = {}", row[key]))
}

#[test]
fn tradeoff_end_to_end_on_a_tiny_scene() {
    let dir = tempfile::tempdir().unwrap();
    let scene = tiny_scene(dir.path());
    let out = dir.path().join("report");
    let o = Command::new(env!("CARGO_BIN_EXE_scanline"))
        .args(["tradeoff", &scene.display().to_string()])
        .args(["--out", &out.display().to_string()])
        .args(["--frames", "2", "--width", "64", "--height", "48"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{stderr}");

    // The files.
    for name in ["tradeoff.md", "tradeoff.csv", "tradeoff.png", "truth.png"] {
        assert!(out.join(name).is_file(), "{name} missing; stderr: {stderr}");
        assert!(stderr.contains(name), "{stderr}");
    }
    let plot = scanline::output::read_png(&out.join("tradeoff.png")).unwrap();
    assert!(plot.width > 100 && plot.height > 100);
    let truth = scanline::output::read_png(&out.join("truth.png")).unwrap();
    assert_eq!((truth.width, truth.height), (64, 48));
    assert!(
        truth.rgb.iter().any(|&b| b > 0),
        "the truth shows the models"
    );

    // Every setting, once, in the CSV and the Markdown table.
    let rows = read_csv(&out.join("tradeoff.csv"));
    let markdown = std::fs::read_to_string(out.join("tradeoff.md")).unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(rows.len(), Setting::all().len());
    let mut by_setting = HashMap::new();
    for s in Setting::all() {
        let matching: Vec<&HashMap<String, String>> = rows
            .iter()
            .filter(|r| {
                r["shading"] == s.shading.name()
                    && r["samples"] == s.samples.to_string()
                    && r["threads"] == s.threads.name()
            })
            .collect();
        assert_eq!(matching.len(), 1, "{} in the CSV", s.id());
        by_setting.insert(s, matching[0]);
        let threads = match s.threads {
            Threads::One => "| 1 |".to_string(),
            Threads::All => "| all (".to_string(),
        };
        assert!(
            markdown
                .lines()
                .any(|l| l.starts_with(&format!("| {} ", s.image_id())) && l.contains(&threads)),
            "{} in the Markdown table",
            s.id()
        );
        assert!(stdout.contains(&format!("| {} ", s.image_id())), "printed");
    }

    for (s, row) in &by_setting {
        // Frame times are positive and ordered.
        let (lo, mid, hi) = (
            num(row, "min_ms"),
            num(row, "median_ms"),
            num(row, "max_ms"),
        );
        assert!(
            0.0 < lo && lo <= mid && mid <= hi,
            "{}: {lo} {mid} {hi}",
            s.id()
        );
        // The implementation error: at most one step, anywhere.
        assert!(
            num(row, "impl_max_abs") <= 1.0,
            "{}: the fast renderer is {} steps off the reference",
            s.id(),
            row["impl_max_abs"]
        );
        assert!(num(row, "impl_off_share") == 0.0, "{}", s.id());
        assert!(
            num(row, "impl_rmse") < 0.1,
            "{}: {}",
            s.id(),
            row["impl_rmse"]
        );
        // A real error against ground truth, and a consistent PSNR.
        let rmse = num(row, "rmse");
        assert!(rmse > 0.0, "{}", s.id());
        let psnr = num(row, "psnr_db");
        assert!(
            (psnr - 20.0 * (255.0 / rmse).log10()).abs() < 1e-3,
            "{}",
            s.id()
        );
    }

    // Supersampling lowers the error against ground truth, in every mode,
    // and threads change nothing in the image.
    for shading in Shading::ALL {
        let rmse = |samples: u32, threads: Threads| {
            num(
                by_setting[&Setting {
                    shading,
                    samples,
                    threads,
                }],
                "rmse",
            )
        };
        let (s1, s2, s4) = (
            rmse(1, Threads::All),
            rmse(2, Threads::All),
            rmse(4, Threads::All),
        );
        assert!(s1 > s2 && s2 > s4, "{}: {s1} {s2} {s4}", shading.name());
        for samples in [1, 2, 4] {
            assert_eq!(rmse(samples, Threads::One), rmse(samples, Threads::All));
        }
    }

    // Phong at 4 x 4 is the closest setting; some setting is on the front.
    let best = rows
        .iter()
        .min_by(|a, b| num(a, "rmse").total_cmp(&num(b, "rmse")))
        .unwrap();
    assert_eq!(best["shading"], "phong");
    assert_eq!(best["samples"], "4");
    assert!(rows.iter().any(|r| r["pareto"] == "true"));
}

#[test]
fn tradeoff_rejects_zero_frames_naming_the_flag() {
    let dir = tempfile::tempdir().unwrap();
    let scene = tiny_scene(dir.path());
    let o = Command::new(env!("CARGO_BIN_EXE_scanline"))
        .args(["tradeoff", &scene.display().to_string(), "--frames", "0"])
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--frames"));
}
