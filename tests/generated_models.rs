//! The bundled `models/*.obj` must be exactly what `scanline::gen` generates.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;

fn models_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("models")
}

#[test]
fn bundled_models_are_up_to_date() {
    let dir = models_dir();
    for model in scanline::gen::all_models() {
        let path = dir.join(model.file_name);
        let on_disk = match std::fs::read(&path) {
            Ok(bytes) => bytes,
            Err(e) => panic!(
                "cannot read {}: {e}; run `cargo run -- gen models/` to regenerate the models",
                path.display()
            ),
        };
        assert!(
            on_disk == model.obj.as_bytes(),
            "{} is out of date with its generator ({} bytes on disk, {} generated); \
             run `cargo run -- gen models/` to regenerate the models",
            path.display(),
            on_disk.len(),
            model.obj.len()
        );
    }
}

#[test]
fn every_bundled_obj_has_a_generator() {
    let known: Vec<&str> = scanline::gen::all_models()
        .iter()
        .map(|m| m.file_name)
        .collect();
    let dir = models_dir();
    let entries =
        std::fs::read_dir(&dir).unwrap_or_else(|e| panic!("cannot list {}: {e}", dir.display()));
    for entry in entries {
        let path = entry
            .unwrap_or_else(|e| panic!("cannot list {}: {e}", dir.display()))
            .path();
        let is_obj = path
            .extension()
            .is_some_and(|ext| ext.eq_ignore_ascii_case("obj"));
        if !is_obj {
            continue;
        }
        let name = path
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or_default()
            .to_string();
        assert!(
            known.contains(&name.as_str()),
            "{} has no generator in src/gen.rs (known: {known:?}); add one or remove the file",
            path.display()
        );
    }
}
