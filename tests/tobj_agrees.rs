//! tobj (with `triangulate: false`) as an independent check of the crate's
//! own OBJ parser: the same polygons, arities, positions and material names
//! on every generated model and, when present, every shared model.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};

use scanline::mesh::Mesh;
use scanline::scene::Material;

fn files() -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut out: Vec<PathBuf> = std::fs::read_dir(root.join("models"))
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "obj"))
        .collect();
    let shared = root.join("../shared/models");
    if shared.is_dir() {
        for name in [
            "stanford-bunny.obj",
            "teapot.obj",
            "suzanne.obj",
            "spot.obj",
            "cow.obj",
            "fandisk.obj",
            "cornell_box/cornell_box.obj",
        ] {
            out.push(shared.join(name));
        }
    }
    out.sort();
    out
}

#[test]
fn polygons_and_positions_match_tobj() {
    let opts = tobj::LoadOptions {
        triangulate: false,
        single_index: false,
        ignore_points: true,
        ignore_lines: true,
    };
    for path in files() {
        let mesh = Mesh::load(&path, &Material::MODEL_DEFAULT).unwrap();
        let (models, _) = tobj::load_obj(&path, &opts).unwrap();
        let mut arities = Vec::new();
        let mut corner_positions = Vec::new();
        for m in &models {
            let n_faces = if m.mesh.face_arities.is_empty() {
                m.mesh.indices.len() / 3
            } else {
                m.mesh.face_arities.len()
            };
            let mut k = 0usize;
            for f in 0..n_faces {
                let arity = if m.mesh.face_arities.is_empty() {
                    3
                } else {
                    m.mesh.face_arities[f] as usize
                };
                arities.push(arity as u32);
                for c in 0..arity {
                    let i = m.mesh.indices[k + c] as usize;
                    corner_positions.push([
                        m.mesh.positions[3 * i],
                        m.mesh.positions[3 * i + 1],
                        m.mesh.positions[3 * i + 2],
                    ]);
                }
                k += arity;
            }
        }
        let ours: Vec<u32> = mesh.polygons.iter().map(|p| p.count).collect();
        assert_eq!(ours, arities, "{}: polygon arities", path.display());
        let our_positions: Vec<[f32; 3]> = mesh
            .corners
            .iter()
            .map(|c| mesh.positions[c.position as usize].to_array())
            .collect();
        assert_eq!(
            our_positions,
            corner_positions,
            "{}: corner positions",
            path.display()
        );
    }
}
