//! The shared real-world models (when `../shared/models` is there) and the
//! generated ones render, and the flat colour of the face that wins chosen
//! pixels equals the contract's formula worked out here in f64 from the
//! mesh itself (fit, centroid, cross product or Newell normal, two sides).
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{byte, render_full, SceneDir};
use scanline::mesh::Mesh;
use scanline::render::{Options, Surface};

fn check_model(path: &std::path::Path) {
    let scene = format!(
        "width = 200\nheight = 150\n[[model]]\npath = \"{}\"\n",
        path.display().to_string().replace('\\', "/")
    );
    let dir = SceneDir::new(&[("s.toml", &scene)]);
    let loaded = dir.load("s.toml");
    let (frame, _, surfaces) = render_full(&loaded, &Options::default());
    let mesh: &Mesh = &loaded.meshes[0];
    // F: centre the bounding box of all vertices, largest extent 2.
    let (mut lo, mut hi) = ([f64::MAX; 3], [f64::MIN; 3]);
    for p in &mesh.positions {
        for k in 0..3 {
            lo[k] = lo[k].min(f64::from(p[k]));
            hi[k] = hi[k].max(f64::from(p[k]));
        }
    }
    let c = [
        (lo[0] + hi[0]) / 2.0,
        (lo[1] + hi[1]) / 2.0,
        (lo[2] + hi[2]) / 2.0,
    ];
    let s = 2.0 / (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max);
    let world = |i: u32| {
        let p = mesh.positions[i as usize];
        [
            (f64::from(p.x) - c[0]) * s,
            (f64::from(p.y) - c[1]) * s,
            (f64::from(p.z) - c[2]) * s,
        ]
    };
    let eye = [2.2, 1.6, 3.8];
    let mut checked = 0;
    let covered = surfaces
        .iter()
        .filter(|s| **s != Surface::Background)
        .count();
    assert!(
        covered > 1000,
        "{}: only {covered} samples covered",
        path.display()
    );
    for j in (5..150).step_by(7) {
        for i in (5..200).step_by(7) {
            let Surface::Face(id) = surfaces[j * 200 + i] else {
                continue;
            };
            let poly = mesh.polygons[id.face as usize];
            let pts: Vec<[f64; 3]> = mesh
                .corners_of(&poly)
                .iter()
                .map(|c| world(c.position))
                .collect();
            let n = pts.len() as f64;
            let centroid = [0, 1, 2].map(|k| pts.iter().map(|p| p[k]).sum::<f64>() / n);
            // Newell's vector (equal to the cross product for a triangle).
            let mut normal = [0.0f64; 3];
            for a in 0..pts.len() {
                let (p, q) = (pts[a], pts[(a + 1) % pts.len()]);
                normal[0] += (p[1] - q[1]) * (p[2] + q[2]);
                normal[1] += (p[2] - q[2]) * (p[0] + q[0]);
                normal[2] += (p[0] - q[0]) * (p[1] + q[1]);
            }
            let len = (normal[0].powi(2) + normal[1].powi(2) + normal[2].powi(2)).sqrt();
            let to_eye = [
                eye[0] - centroid[0],
                eye[1] - centroid[1],
                eye[2] - centroid[2],
            ];
            let e_len = (to_eye[0].powi(2) + to_eye[1].powi(2) + to_eye[2].powi(2)).sqrt();
            let facing = (normal[0] * to_eye[0] + normal[1] * to_eye[1] + normal[2] * to_eye[2])
                / (len * e_len);
            if facing.abs() < 0.2 {
                continue; // nearly edge-on: which side shows is a screen-space question
            }
            let n_lit = if facing > 0.0 {
                normal
            } else {
                normal.map(|x| -x)
            };
            let m = mesh.materials[poly.material as usize];
            let got = frame.pixel(i as u32, j as u32);
            for ch in 0..3 {
                let want = byte(common::phong64(
                    centroid,
                    n_lit,
                    eye,
                    [4.0, 5.0, 6.0],
                    [1.0, 0.0, 0.0],
                    f64::from(m.ka[ch]),
                    f64::from(m.kd[ch]),
                    f64::from(m.ks[ch]),
                    f64::from(m.shininess),
                    0.1,
                    1.0,
                ));
                assert!(
                    got[ch].abs_diff(want) <= 1,
                    "{} pixel {i},{j} face {}: {got:?} vs {want} in channel {ch}",
                    path.display(),
                    id.face
                );
            }
            checked += 1;
        }
    }
    assert!(
        checked > 20,
        "{}: only {checked} pixels checked",
        path.display()
    );
}

#[test]
fn generated_models_flat_colours_equal_the_formula() {
    for m in [
        "cube.obj",
        "icosphere.obj",
        "torus.obj",
        "menger.obj",
        "default.obj",
    ] {
        check_model(&common::models().join(m));
    }
}

#[test]
fn shared_models_flat_colours_equal_the_formula() {
    let Some(shared) = common::shared_models() else {
        eprintln!("../shared/models is not here: skipped");
        return;
    };
    for m in [
        "stanford-bunny.obj",
        "teapot.obj",
        "suzanne.obj",
        "spot.obj",
        "cow.obj",
        "fandisk.obj",
        "cornell_box/cornell_box.obj",
    ] {
        check_model(&shared.join(m));
    }
}
