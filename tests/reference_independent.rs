//! The reference renderer may use `crate::scene`, `crate::mesh` and
//! `crate::error` and nothing else of the crate (ARCHITECTURE.md "The
//! reference beside the fast renderer"): two implementations that share
//! code can share a bug. This test reads every file under `src/reference/`
//! and fails on any other path into the crate.

use std::path::{Path, PathBuf};

/// Paths of the crate the reference may name after `crate::`.
const ALLOWED: [&str; 3] = ["scene", "mesh", "error"];

/// Every violation in `text` (the file `name`; `is_root` for the module's
/// `mod.rs`, where `super::` is the crate itself).
fn violations(name: &str, text: &str, is_root: bool) -> Vec<String> {
    let mut out = Vec::new();
    // Whitespace may sit around `::`; compare without it.
    let pieces: Vec<&str> = text.split("::").collect();
    let last = pieces.len() - 1;
    let compact: String = pieces
        .iter()
        .enumerate()
        .map(|(k, p)| match (k == 0, k == last) {
            (true, true) => *p,
            (true, false) => p.trim_end(),
            (false, true) => p.trim_start(),
            (false, false) => p.trim(),
        })
        .collect::<Vec<_>>()
        .join("::");
    let mut rest = compact.as_str();
    while let Some(at) = rest.find("crate::") {
        let before = rest[..at].chars().last();
        let after = &rest[at + "crate::".len()..];
        rest = after;
        // `$crate::` and identifiers ending in "crate" (e.g. `mycrate::`) are
        // not this crate's root.
        if before.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == '$') {
            continue;
        }
        let ident: String = after
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect();
        if !ALLOWED.contains(&ident.as_str()) {
            let shown = if ident.is_empty() {
                after.chars().take(12).collect()
            } else {
                ident
            };
            out.push(format!("{name}: `crate::{shown}`"));
        }
    }
    if compact.contains("super::super") {
        out.push(format!(
            "{name}: `super::super` leaves the reference module"
        ));
    }
    if is_root && compact.contains("super::") {
        out.push(format!(
            "{name}: `super::` in the module root is the crate root"
        ));
    }
    for extern_path in ["::scanline::", "scanline::"] {
        if compact.contains(extern_path) {
            out.push(format!(
                "{name}: `{extern_path}` names the crate from outside"
            ));
        }
    }
    out
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let entries = std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    for entry in entries {
        let path = entry
            .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
            .path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

#[test]
fn the_reference_uses_only_scene_mesh_and_error() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("src/reference");
    let mut files = Vec::new();
    rust_files(&root, &mut files);
    assert!(
        files.iter().any(|f| f.ends_with("mod.rs")),
        "no src/reference/mod.rs"
    );
    let mut all = Vec::new();
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        let is_root = f.parent() == Some(root.as_path()) && f.ends_with("mod.rs");
        all.extend(violations(&f.display().to_string(), &text, is_root));
    }
    assert!(
        all.is_empty(),
        "the reference must not use the fast path:\n{}",
        all.join("\n")
    );
}

#[test]
fn the_check_catches_every_kind_of_path() {
    let bad = [
        ("use crate::light::phong;", false),
        ("use crate :: raster;", false),
        ("use crate::{scene, render};", false),
        ("x = crate::transform::rotation(r);", false),
        ("use super::super::clip;", false),
        ("use super::prepare;", true),
        ("use scanline::render;", false),
    ];
    for (text, is_root) in bad {
        assert!(
            !violations("t.rs", text, is_root).is_empty(),
            "{text:?} was not caught"
        );
    }
    let good = [
        ("use crate::scene::Scene;\nuse crate::mesh::Mesh;", true),
        ("use crate::error::Result;", true),
        ("use super::geometry::View;", false),
        ("macro_rules! m { () => { $crate::scene::Scene } }", true),
    ];
    for (text, is_root) in good {
        assert_eq!(violations("t.rs", text, is_root), Vec::<String>::new());
    }
}
