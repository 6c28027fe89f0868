//! Stage 2, the mesh: Wavefront OBJ and MTL loading (SCENE.md "Normals":
//! non-finite numbers are errors; "Lighting": MTL keys with per-key
//! fallback to the model's material).
//!
//! Polygons are kept whole (they are triangulated later, in world space, by
//! [`crate::prepare`]). The parser is this crate's own rather than tobj's:
//! tobj 4.0 reports no line numbers, accepts `nan` and `inf` silently,
//! replaces a missing `vn` on one corner by the previous corner's normal and
//! panics on an MTL colour with fewer than three numbers. tobj stays as the
//! independent check of this parser (`tests/tobj_agrees.rs`).

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use glam::Vec3;

use crate::error::{Error, Result, Warning};
use crate::scene::Material;

/// One polygon corner: indices into [`Mesh::positions`] and [`Mesh::normals`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Corner {
    /// Index of the position.
    pub position: u32,
    /// Index of the file's `vn`, if the corner gives one.
    pub normal: Option<u32>,
}

/// One `f` line, in file order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Polygon {
    /// First corner in [`Mesh::corners`].
    pub first: u32,
    /// Number of corners, >= 3.
    pub count: u32,
    /// Index into [`Mesh::materials`].
    pub material: u32,
    /// 1-based line of the `f` in the file.
    pub line: u32,
}

/// A loaded model in model space, file order.
#[derive(Debug, Clone, PartialEq)]
pub struct Mesh {
    /// The OBJ file.
    pub path: PathBuf,
    /// Every `v`, in file order (after the optional `w` division).
    pub positions: Vec<Vec3>,
    /// Every `vn`, in file order (not normalised).
    pub normals: Vec<Vec3>,
    /// Every corner of every polygon.
    pub corners: Vec<Corner>,
    /// Every `f`, in file order.
    pub polygons: Vec<Polygon>,
    /// Resolved materials; index 0 is the model's own (for faces without
    /// `usemtl`), the others one per material name the file uses.
    pub materials: Vec<Material>,
    /// Fallbacks taken (missing MTL file, material or key).
    pub warnings: Vec<Warning>,
}

impl Mesh {
    /// The corners of polygon `p`.
    pub fn corners_of(&self, p: &Polygon) -> &[Corner] {
        let start = p.first as usize;
        &self.corners[start..start + p.count as usize]
    }

    /// Bounding box `(min, max)` of all the file's vertices.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        self.positions.iter().fold(
            (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
            |(lo, hi), &p| (lo.min(p), hi.max(p)),
        )
    }

    /// Loads an OBJ file and the MTL files it names (UTF-8, or UTF-16 with
    /// a byte-order mark, as some Windows tools save them). `fallback` is the
    /// model's material from the scene.
    pub fn load(path: &Path, fallback: &Material) -> Result<Mesh> {
        Mesh::load_noting(path, fallback, &mut Vec::new())
    }

    /// [`Mesh::load`], adding to `read` each MTL file it reads.
    pub fn load_noting(path: &Path, fallback: &Material, read: &mut Vec<PathBuf>) -> Result<Mesh> {
        let bytes = crate::error::read_input(path).map_err(|e| Error::io(path, &e))?;
        let text = text_of(&bytes);
        let base = path.parent().unwrap_or(Path::new(""));
        Mesh::parse(&text, path, fallback, &mut |name: &str| {
            let p = base.join(name);
            let text = crate::error::read_input(&p)
                .map(|b| text_of(&b).into_owned())
                .map_err(|e| format!("{}: {e}", p.display()))?;
            read.push(p);
            Ok(text)
        })
    }

    /// Parses OBJ text. `read_mtl` returns the text of a named MTL file (or
    /// why it cannot); the name is as written after `mtllib`.
    pub fn parse(
        text: &str,
        path: &Path,
        fallback: &Material,
        read_mtl: &mut dyn FnMut(&str) -> std::result::Result<String, String>,
    ) -> Result<Mesh> {
        let err = |line: usize, message: String| Error::Parse {
            path: path.to_path_buf(),
            line,
            message,
        };
        let mut mesh = Mesh {
            path: path.to_path_buf(),
            positions: Vec::new(),
            normals: Vec::new(),
            corners: Vec::new(),
            polygons: Vec::new(),
            materials: vec![*fallback],
            warnings: Vec::new(),
        };
        let mut texcoords = 0usize;
        let mut mtl_libs: Vec<(usize, String)> = Vec::new();
        let mut material_names: Vec<String> = Vec::new();
        // The line of each material's first `usemtl`.
        let mut material_lines: Vec<usize> = Vec::new();
        let mut material_slot: HashMap<String, u32> = HashMap::new();
        let mut current_material = 0u32;
        // Positive indices may refer forward (some exporters do); they are
        // checked once the whole file is read, against these lines.
        let mut index_checks: Vec<(usize, u32, u32, u32)> = Vec::new();

        // A UTF-8 byte-order mark some editors write is not a keyword.
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let mut lines = lines_of(text).enumerate();
        // A continued line's pieces, appended (one buffer for the file, so
        // that a line continued many times costs its length, not its
        // square).
        let mut joined = String::new();
        while let Some((i, raw)) = lines.next() {
            let line_no = i + 1;
            let mut content: &str = raw.split('#').next().unwrap_or("");
            // A `\` ending a line joins the next one to it (the OBJ
            // format's line continuation); errors name the first line.
            if content.trim_end().ends_with('\\') {
                joined.clear();
                let mut piece = content;
                while let Some(head) = piece.trim_end().strip_suffix('\\') {
                    joined.push_str(head);
                    let Some((_, next)) = lines.next() else {
                        piece = "";
                        break;
                    };
                    joined.push(' ');
                    piece = next.split('#').next().unwrap_or("");
                }
                joined.push_str(piece);
                content = &joined;
            }
            let mut words = content.split_whitespace();
            let Some(keyword) = words.next() else {
                continue;
            };
            match keyword {
                "v" => {
                    let nums = parse_numbers(words, line_no, &err, "v")?;
                    if nums.len() < 3 {
                        return Err(err(
                            line_no,
                            format!("`v` needs 3 coordinates, found {}", nums.len()),
                        ));
                    }
                    let mut p = Vec3::new(nums[0], nums[1], nums[2]);
                    if nums.len() == 4 {
                        let w = nums[3];
                        if w == 0.0 {
                            return Err(err(line_no, "`v` has w = 0".into()));
                        }
                        p /= w;
                        if !p.is_finite() {
                            return Err(err(line_no, "`v` divided by its w is not finite".into()));
                        }
                    }
                    mesh.positions.push(p);
                }
                "vn" => {
                    let nums = parse_numbers(words, line_no, &err, "vn")?;
                    if nums.len() < 3 {
                        return Err(err(
                            line_no,
                            format!("`vn` needs 3 components, found {}", nums.len()),
                        ));
                    }
                    mesh.normals.push(Vec3::new(nums[0], nums[1], nums[2]));
                }
                "vt" => {
                    let nums = parse_numbers(words, line_no, &err, "vt")?;
                    if nums.is_empty() {
                        return Err(err(line_no, "`vt` needs at least 1 coordinate".into()));
                    }
                    texcoords += 1;
                }
                "f" | "fo" => {
                    let first = u32::try_from(mesh.corners.len())
                        .map_err(|_| err(line_no, "too many polygon corners".into()))?;
                    for word in words {
                        let (corner, texture) =
                            parse_corner(word, mesh.positions.len(), texcoords, mesh.normals.len())
                                .map_err(|m| err(line_no, m))?;
                        index_checks.push((
                            line_no,
                            corner.position,
                            corner.normal.unwrap_or(u32::MAX),
                            texture.unwrap_or(u32::MAX),
                        ));
                        mesh.corners.push(corner);
                    }
                    let count = u32::try_from(mesh.corners.len()).unwrap_or(u32::MAX) - first;
                    if count < 3 {
                        return Err(err(
                            line_no,
                            format!("a face needs at least 3 vertices, found {count}"),
                        ));
                    }
                    mesh.polygons.push(Polygon {
                        first,
                        count,
                        material: current_material,
                        line: u32::try_from(line_no).unwrap_or(u32::MAX),
                    });
                }
                "usemtl" => {
                    let name = name_of(raw, content, keyword);
                    current_material = if name.is_empty() {
                        0
                    } else if let Some(&slot) = material_slot.get(&name) {
                        slot
                    } else {
                        let slot = u32::try_from(material_names.len() + 1).unwrap_or(0);
                        material_slot.insert(name.clone(), slot);
                        material_names.push(name);
                        material_lines.push(line_no);
                        slot
                    };
                }
                "mtllib" => {
                    let rest = content.trim_start()[keyword.len()..].trim();
                    if !rest.is_empty() {
                        mtl_libs.push((line_no, rest.to_string()));
                    }
                }
                // Groups, objects, smoothing groups, lines, points, curves
                // and everything else do not change what is drawn; but a
                // non-finite number anywhere is an error (the contract),
                // except in the statements whose words are names.
                _ => {
                    if !NAMES.contains(&keyword) {
                        if let Some(w) =
                            words.find(|w| w.parse::<f64>().is_ok_and(|x| !x.is_finite()))
                        {
                            return Err(err(
                                line_no,
                                format!("`{keyword}`: `{w}` is not a finite number"),
                            ));
                        }
                    }
                }
            }
        }

        // Check every index against the whole file.
        let (np, nn, nt) = (mesh.positions.len(), mesh.normals.len(), texcoords);
        for &(line, p, n, t) in &index_checks {
            // `u32::MAX`: no normal, no texture coordinate.
            let checks = [
                (Some(p), np, "vertex", "vertices"),
                ((n != u32::MAX).then_some(n), nn, "normal", "normals"),
                (
                    (t != u32::MAX).then_some(t),
                    nt,
                    "texture",
                    "texture coordinates",
                ),
            ];
            for (index, count, what, things) in checks {
                if let Some(i) = index.filter(|&i| i as usize >= count) {
                    return Err(err(
                        line,
                        format!(
                            "{what} index {} is out of range (the file has {count} {things})",
                            u64::from(i) + 1
                        ),
                    ));
                }
            }
        }
        if mesh.polygons.is_empty() {
            return Err(Error::Model {
                path: path.to_path_buf(),
                message: if mesh.positions.is_empty() {
                    "no vertices and no faces: not a usable OBJ model".into()
                } else {
                    format!("{} vertices but no faces (`f` lines)", mesh.positions.len())
                },
            });
        }

        // Materials: key by key from the MTL files, else the model's own.
        let mut library: HashMap<String, MtlEntry> = HashMap::new();
        // A library named twice (two `mtllib` lines, or one naming it
        // twice) is read once: its materials are not "defined again".
        let mut parsed: Vec<String> = Vec::new();
        for (line, name) in &mtl_libs {
            // Some exporters quote a name with spaces.
            let name = &name
                .strip_prefix('"')
                .and_then(|n| n.strip_suffix('"'))
                .map_or_else(|| name.clone(), str::to_string);
            let candidates: Vec<String> = std::iter::once(name.clone())
                .chain(name.split_whitespace().map(str::to_string))
                .collect();
            let mut loaded = false;
            let mut why = String::new();
            for candidate in candidates
                .iter()
                .take(if name.contains(char::is_whitespace) {
                    usize::MAX
                } else {
                    1
                })
            {
                // A library named with Windows separators (`sub\m.mtl`, as
                // files exported there are) is also looked for with `/`.
                let forward = candidate.replace('\\', "/");
                let read = read_mtl(candidate).map(|t| (t, candidate)).or_else(|e| {
                    if forward == *candidate {
                        Err(e)
                    } else {
                        read_mtl(&forward).map(|t| (t, &forward)).map_err(|_| e)
                    }
                });
                match read {
                    Ok((mtl_text, found)) => {
                        if !parsed.contains(found) {
                            parsed.push(found.clone());
                            let mtl_path = path.parent().unwrap_or(Path::new("")).join(found);
                            parse_mtl(&mtl_text, &mtl_path, &mut library, &mut mesh.warnings)?;
                        }
                        loaded = true;
                        if candidate == name {
                            break;
                        }
                    }
                    Err(e) => why = e,
                }
            }
            if !loaded {
                mesh.warnings.push(Warning(format!(
                    "{}: line {line}: cannot read material library {name} ({why}); using the model's material",
                    path.display()
                )));
            }
        }
        // Only a material some face uses is worth a warning.
        let mut used = vec![false; material_names.len() + 1];
        for poly in &mesh.polygons {
            if let Some(u) = used.get_mut(poly.material as usize) {
                *u = true;
            }
        }
        for (k, name) in material_names.iter().enumerate() {
            let used = used.get(k + 1).copied().unwrap_or(true);
            let resolved = match library.get(name) {
                None => {
                    if used {
                        mesh.warnings.push(Warning(format!(
                            "{}: line {}: material `{name}` is not defined in any MTL file; using the model's material",
                            path.display(),
                            material_lines.get(k).copied().unwrap_or(0)
                        )));
                    }
                    *fallback
                }
                Some(entry) => {
                    let missing: Vec<&str> = [
                        ("Ka", entry.ka.is_none()),
                        ("Kd", entry.kd.is_none()),
                        ("Ks", entry.ks.is_none()),
                        ("Ns", entry.ns.is_none()),
                    ]
                    .into_iter()
                    .filter_map(|(k, m)| m.then_some(k))
                    .collect();
                    if used && !missing.is_empty() {
                        mesh.warnings.push(Warning(format!(
                            "{}: material `{name}` has no {}; using the model's value",
                            entry.path.display(),
                            missing.join(", ")
                        )));
                    }
                    Material {
                        ka: entry.ka.unwrap_or(fallback.ka),
                        kd: entry.kd.unwrap_or(fallback.kd),
                        ks: entry.ks.unwrap_or(fallback.ks),
                        shininess: entry.ns.unwrap_or(fallback.shininess),
                    }
                }
            };
            mesh.materials.push(resolved);
        }
        Ok(mesh)
    }
}

/// The material name a `usemtl` or `newmtl` line gives: the rest of the
/// line after the keyword, `#` included. 3ds Max names materials
/// `Material #25`, and tobj keeps such a name whole; a `#` elsewhere starts
/// a comment. A line continued with a backslash keeps its comment-free pieces.
fn name_of(raw: &str, content: &str, keyword: &str) -> String {
    let line = if raw.starts_with(content) && !content.trim_end().ends_with('\\') {
        raw
    } else {
        content
    };
    let rest = line.trim_start();
    rest.get(keyword.len()..).unwrap_or("").trim().to_string()
}

/// A file's lines: ended by LF or CRLF, or (a file with no LF at all, as
/// classic Mac OS wrote them) by CR.
fn lines_of(text: &str) -> Box<dyn Iterator<Item = &str> + '_> {
    if text.contains('\r') && !text.contains('\n') {
        Box::new(text.split('\r'))
    } else {
        Box::new(text.lines())
    }
}

/// The OBJ statements whose words are names (of groups, objects, files,
/// libraries, curve types or switches), not numbers (`usemtl` and
/// `mtllib` are read by their own arms).
const NAMES: [&str; 12] = [
    "o",
    "g",
    "usemap",
    "maplib",
    "call",
    "csh",
    "shadow_obj",
    "trace_obj",
    "cstype",
    "bevel",
    "c_interp",
    "d_interp",
];

/// Parses the numbers after a keyword; each must be a finite f32.
fn parse_numbers<'a>(
    words: impl Iterator<Item = &'a str>,
    line: usize,
    err: &dyn Fn(usize, String) -> Error,
    keyword: &str,
) -> Result<Vec<f32>> {
    let mut out = Vec::with_capacity(4);
    for w in words {
        let x: f32 = w
            .parse()
            .map_err(|_| err(line, format!("`{keyword}`: cannot parse `{w}` as a number")))?;
        if !x.is_finite() {
            let why = if w.to_ascii_lowercase().contains("nan")
                || w.to_ascii_lowercase().contains("inf")
            {
                "is not a finite number"
            } else {
                "overflows a 32-bit float"
            };
            return Err(err(line, format!("`{keyword}`: `{w}` {why}")));
        }
        out.push(x);
    }
    Ok(out)
}

/// Resolves one OBJ index (1-based, or negative relative to `count`
/// elements read so far) to a 0-based one.
fn resolve_index(text: &str, count: usize, what: &str) -> std::result::Result<u32, String> {
    let i: i64 = text
        .parse()
        .map_err(|_| format!("cannot parse `{text}` as a {what} index"))?;
    if i == 0 {
        return Err(format!(
            "{what} index 0 is invalid (OBJ indices start at 1)"
        ));
    }
    let resolved = if i > 0 {
        i - 1
    } else {
        let r = i64::try_from(count).unwrap_or(i64::MAX).saturating_add(i);
        if r < 0 {
            return Err(format!(
                "{what} index {i} is out of range (only {count} defined before this line)"
            ));
        }
        r
    };
    u32::try_from(resolved).map_err(|_| format!("{what} index {i} is out of range"))
}

/// Parses `v`, `v/vt`, `v//vn` or `v/vt/vn`, with the texture index (which
/// nothing reads, but which must name a `vt` of the file, as a position or
/// normal index must name a `v` or `vn`: forward too).
fn parse_corner(
    word: &str,
    np: usize,
    nt: usize,
    nn: usize,
) -> std::result::Result<(Corner, Option<u32>), String> {
    let mut parts = word.split('/');
    let v = parts.next().unwrap_or("");
    let vt = parts.next();
    let vn = parts.next();
    if parts.next().is_some() {
        return Err(format!(
            "`{word}` is not a face vertex (v, v/vt, v//vn or v/vt/vn)"
        ));
    }
    let position = resolve_index(v, np, "vertex")?;
    let texture = match vt.filter(|t| !t.is_empty()) {
        Some(t) => Some(resolve_index(t, nt, "texture")?),
        None => None,
    };
    let normal = match vn.filter(|n| !n.is_empty()) {
        Some(n) => Some(resolve_index(n, nn, "normal")?),
        None => None,
    };
    Ok((Corner { position, normal }, texture))
}

/// What one `newmtl` defines (only the keys the lighting uses).
#[derive(Debug, Default)]
struct MtlEntry {
    path: PathBuf,
    ka: Option<Vec3>,
    kd: Option<Vec3>,
    ks: Option<Vec3>,
    ns: Option<f32>,
}

fn parse_mtl(
    text: &str,
    path: &Path,
    library: &mut HashMap<String, MtlEntry>,
    warnings: &mut Vec<Warning>,
) -> Result<()> {
    let mut current: Option<String> = None;
    // Said once a file each: texture maps, and colour keys in the wrong case.
    let (mut warned_maps, mut warned_case) = (false, false);
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    for (i, raw) in lines_of(text).enumerate() {
        let line = i + 1;
        let content = raw.split('#').next().unwrap_or("");
        let mut words = content.split_whitespace();
        let Some(keyword) = words.next() else {
            continue;
        };
        if keyword == "newmtl" {
            let name = name_of(raw, content, keyword);
            // A name defined again replaces its first definition whole (as
            // tobj and most loaders do), with a warning.
            let fresh = MtlEntry {
                path: path.to_path_buf(),
                ..MtlEntry::default()
            };
            if let Some(old) = library.insert(name.clone(), fresh) {
                warnings.push(Warning(format!(
                    "{}: line {line}: material `{name}` is defined again (first in {}); this definition replaces it",
                    path.display(),
                    old.path.display()
                )));
            }
            current = Some(name);
            continue;
        }
        // The contract: a non-finite or negative number anywhere in an MTL
        // is an error, whatever the statement. A texture map's options
        // (`-o`, `-s`, `-t` offsets, `-mm` base) are signed by the format,
        // so there only a non-finite one is; its last word is the file.
        // (`norm` is the PBR extension's normal map.)
        let map = keyword.starts_with("map_")
            || matches!(keyword, "bump" | "disp" | "decal" | "refl" | "norm");
        if map && !warned_maps {
            warned_maps = true;
            warnings.push(Warning(format!(
                "{}: line {line}: `{keyword}`: texture maps are not drawn (faces take the material's Ka, Kd, Ks and Ns); every map of this file is ignored",
                path.display()
            )));
        }
        if !warned_case
            && matches!(
                keyword.to_ascii_lowercase().as_str(),
                "ka" | "kd" | "ks" | "ns"
            )
            && !matches!(keyword, "Ka" | "Kd" | "Ks" | "Ns")
        {
            warned_case = true;
            warnings.push(Warning(format!(
                "{}: line {line}: `{keyword}` is not read: MTL keys are case-sensitive (`Ka`, `Kd`, `Ks`, `Ns`)",
                path.display()
            )));
        }
        let n = words.clone().count();
        for w in words
            .clone()
            .take(if map { n.saturating_sub(1) } else { n })
        {
            let Ok(x) = w.parse::<f64>() else {
                continue;
            };
            let message = if !x.is_finite() {
                format!("`{keyword}`: `{w}` is not a finite number")
            } else if x < 0.0 && !map {
                format!("`{keyword}`: {w} is negative")
            } else {
                continue;
            };
            return Err(Error::Parse {
                path: path.to_path_buf(),
                line,
                message,
            });
        }
        if !matches!(keyword, "Ka" | "Kd" | "Ks" | "Ns") {
            continue;
        }
        let mut nums = Vec::new();
        let mut broken = false;
        for w in words {
            if w == "spectral" || w == "xyz" {
                broken = true;
                break;
            }
            match w.parse::<f32>() {
                // Finite as written (checked above, with negatives) but
                // not as an f32: `1e39`.
                Ok(x) if !x.is_finite() => {
                    return Err(Error::Parse {
                        path: path.to_path_buf(),
                        line,
                        message: format!("`{keyword}`: `{w}` overflows a 32-bit float"),
                    })
                }
                Ok(x) => nums.push(x),
                Err(_) => {
                    broken = true;
                    break;
                }
            }
        }
        let Some(entry) = current.as_ref().and_then(|n| library.get_mut(n)) else {
            warnings.push(Warning(format!(
                "{}: line {line}: `{keyword}` before any `newmtl`; ignored",
                path.display()
            )));
            continue;
        };
        if broken || nums.is_empty() {
            warnings.push(Warning(format!(
                "{}: line {line}: cannot read `{keyword}`; ignored",
                path.display()
            )));
            continue;
        }
        // "Ka r [g b]": g and b default to r. The format gives a colour
        // one value or three; two (or more than three) is read as said
        // here, with a warning.
        if keyword != "Ns" && (nums.len() == 2 || nums.len() > 3) {
            warnings.push(Warning(format!(
                "{}: line {line}: `{keyword}` has {} values (a colour has 1 or 3); read as r = {}, g = {}, b = {}",
                path.display(),
                nums.len(),
                nums[0],
                nums[1],
                nums.get(2).unwrap_or(&nums[0]),
            )));
        }
        let colour = || {
            Vec3::new(
                nums[0],
                *nums.get(1).unwrap_or(&nums[0]),
                *nums.get(2).unwrap_or(&nums[0]),
            )
        };
        match keyword {
            "Ka" => entry.ka = Some(colour()),
            "Kd" => entry.kd = Some(colour()),
            "Ks" => entry.ks = Some(colour()),
            _ => entry.ns = Some(nums[0]),
        }
    }
    Ok(())
}

/// A file's text: UTF-16 (little or big endian) when it opens with that
/// byte-order mark, else UTF-8; bytes that are neither become U+FFFD (and
/// then an error naming the line, where they matter).
fn text_of(bytes: &[u8]) -> std::borrow::Cow<'_, str> {
    let utf16 = |be: bool| {
        let units: Vec<u16> = bytes[2..]
            .chunks(2)
            .map(|c| {
                let pair = [c[0], c.get(1).copied().unwrap_or(0)];
                if be {
                    u16::from_be_bytes(pair)
                } else {
                    u16::from_le_bytes(pair)
                }
            })
            .collect();
        std::borrow::Cow::Owned(String::from_utf16_lossy(&units))
    };
    match bytes {
        [0xFF, 0xFE, ..] => utf16(false),
        [0xFE, 0xFF, ..] => utf16(true),
        _ => String::from_utf8_lossy(bytes),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse_with(obj: &str, mtl: Option<&str>) -> Result<Mesh> {
        let mtl = mtl.map(str::to_string);
        Mesh::parse(
            obj,
            Path::new("m.obj"),
            &Material::MODEL_DEFAULT,
            &mut |_| mtl.clone().ok_or_else(|| "missing".to_string()),
        )
    }

    fn parse(obj: &str) -> Result<Mesh> {
        parse_with(obj, None)
    }

    /// Parses `obj` with `mtl` giving each MTL file's text by name; also
    /// the names asked for, in order.
    fn parse_asking(
        obj: &str,
        mtl: impl Fn(&str) -> std::result::Result<String, String>,
    ) -> (Mesh, Vec<String>) {
        let mut asked = Vec::new();
        let m = Mesh::parse(
            obj,
            Path::new("m.obj"),
            &Material::MODEL_DEFAULT,
            &mut |name| {
                asked.push(name.to_string());
                mtl(name)
            },
        )
        .unwrap();
        (m, asked)
    }

    fn err(obj: &str) -> String {
        parse(obj).err().map(|e| e.to_string()).unwrap_or_default()
    }

    #[test]
    fn every_index_form_and_negative_indices() {
        let m = parse("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\nf 1 2 3\nf 1/1 2/1 3/1\nf 1//1 2//1 3//1\nf 1/1/1 2/1/1 3/1/1\nf -3 -2 -1\nf -3//-1 -2//-1 -1//-1\n").unwrap();
        assert_eq!(m.polygons.len(), 6);
        for p in &m.polygons {
            let ids: Vec<u32> = m.corners_of(p).iter().map(|c| c.position).collect();
            assert_eq!(ids, vec![0, 1, 2]);
        }
        assert_eq!(m.corners_of(&m.polygons[2])[0].normal, Some(0));
        assert_eq!(m.corners_of(&m.polygons[0])[0].normal, None);
        assert_eq!(m.polygons[5].line, 11);
    }

    #[test]
    fn polygons_stay_whole_and_w_divides() {
        let m = parse("v 0 0 0 2\nv 2 0 0 2\nv 2 2 0\nv 0 2 0\nf 1 2 3 4\n").unwrap();
        assert_eq!(m.polygons[0].count, 4);
        assert_eq!(m.positions[1], Vec3::new(1.0, 0.0, 0.0));
    }

    #[test]
    fn bad_input_names_the_line() {
        let cases = [
            (
                "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n",
                "m.obj: line 4: vertex index 4 is out of range",
            ),
            (
                "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n",
                "line 4: vertex index 0 is invalid",
            ),
            (
                "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -4 1 2\n",
                "line 4: vertex index -4 is out of range",
            ),
            (
                "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1//1 2//1 3//1\n",
                "line 4: normal index 1 is out of range",
            ),
            (
                "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n",
                "line 4: a face needs at least 3 vertices",
            ),
            ("v 0 0 nan\n", "line 1: `v`: `nan` is not a finite number"),
            ("v 0 0 inf\n", "line 1: `v`: `inf` is not a finite number"),
            (
                "v 0 0 1e39\n",
                "line 1: `v`: `1e39` overflows a 32-bit float",
            ),
            ("v 0 0 zero\n", "line 1: `v`: cannot parse `zero`"),
            ("v 0 0\n", "line 1: `v` needs 3 coordinates"),
            ("vn 0 nan 0\n", "line 1: `vn`"),
            (
                "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/x 2 3\n",
                "line 4: cannot parse `x` as a texture index",
            ),
            (
                "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/1 2 3\n",
                "line 4: texture index 1 is out of range",
            ),
            ("", "m.obj: no vertices and no faces"),
            ("# only a comment\n", "no vertices and no faces"),
            ("v 0 0 0\n", "1 vertices but no faces"),
        ];
        for (obj, want) in cases {
            let got = err(obj);
            assert!(got.contains(want), "{obj:?} gave {got:?}, wanted {want:?}");
        }
    }

    #[test]
    fn byte_order_mark_and_crlf_line_ends_are_read() {
        let m = parse("\u{feff}v 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\nf 1 2 3\r\n").unwrap();
        assert_eq!((m.positions.len(), m.polygons.len()), (3, 1));
    }

    /// A `\\` ending a line continues it on the next (CRLF too, and
    /// before a comment); an error after a joined line names its first
    /// line; a backslash on the last line is dropped.
    #[test]
    fn backslash_continues_a_line() {
        let m = parse(
            "v 0 0 0\nv 1 0 \\\r\n 0\nv 0 1 0\nv 1 1 0\nf 1 2 \\ # two more\n 3 \\\n4\nf 1 2 3 \\",
        )
        .unwrap();
        assert_eq!(m.positions.len(), 4);
        assert_eq!(m.positions[1], Vec3::new(1.0, 0.0, 0.0));
        assert_eq!(m.polygons.len(), 2);
        assert_eq!(m.polygons[0].count, 4);
        assert_eq!(m.polygons[0].line, 6);
        assert_eq!(m.polygons[1].line, 9);
        assert!(err("v 0 0 \\\n0\nv 1 0 0\nv 0 1 0\nf 1 2 \\\n 9\n")
            .starts_with("m.obj: line 5: vertex index 9"));
    }

    /// A file with CR alone ending its lines (classic Mac OS) reads as
    /// one with LF, errors naming the same lines; so does its MTL.
    #[test]
    fn carriage_returns_alone_end_lines() {
        let obj = "mtllib a.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl red\nf 1 2 3\n";
        let mtl = "newmtl red\nKd 1 0 0\n";
        let lf = parse_with(obj, Some(mtl)).unwrap();
        let cr = parse_with(&obj.replace('\n', "\r"), Some(&mtl.replace('\n', "\r"))).unwrap();
        assert_eq!(
            (cr.positions.clone(), cr.polygons.len()),
            (lf.positions.clone(), 1)
        );
        assert_eq!(cr.materials[1].kd, Vec3::X);
        assert_eq!(
            err("v 0 0 0\rv 1 0 0\rv 0 x 0\r"),
            err("v 0 0 0\nv 1 0 0\nv 0 x 0\n")
        );
        assert!(err("v 0 0 0\rv 1 0 0\rv 0 x 0\r").starts_with("m.obj: line 3: "));
    }

    /// A line continued many times is one statement (read in one buffer:
    /// the old way copied the line so far at every piece).
    #[test]
    fn a_line_continued_many_times_is_one_face() {
        let n = 20_000;
        let text = format!(
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3 \\\n{}2\nf 1 \\\n 2 x\n",
            "1 \\\n".repeat(n)
        );
        let e = err(&text);
        assert!(e.starts_with(&format!("m.obj: line {}: ", n + 6)), "{e}");
        let m = parse(&text[..text.rfind("f 1").unwrap()]).unwrap();
        assert_eq!(m.polygons.len(), 1);
        assert_eq!(m.polygons[0].count as usize, n + 4);
        assert_eq!(m.polygons[0].line, 4);
    }

    /// A non-finite number is an error in any statement (curves, surfaces,
    /// smoothing groups, unknown ones), but not a name that reads as one.
    #[test]
    fn non_finite_numbers_anywhere_are_errors_but_names_are_not_numbers() {
        let tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
        for (line, word) in [
            ("vp inf 0 0", "inf"),
            ("vp nan", "nan"),
            ("curv 0 inf 1 2", "inf"),
            ("parm u NaN 1", "NaN"),
            ("deg 1e400", "1e400"),
            ("s nan", "nan"),
            ("l 1 -infinity", "-infinity"),
            ("whatever 1 inf", "inf"),
        ] {
            let e = err(&format!("{tri}{line}\n"));
            let keyword = line.split(' ').next().unwrap();
            assert_eq!(
                e,
                format!("m.obj: line 5: `{keyword}`: `{word}` is not a finite number"),
                "{line}"
            );
        }
        for line in [
            "o inf",
            "g nan infinity",
            "s off",
            "s 1",
            "vp 0.5 1e30",
            "cstype bspline",
            "bevel off",
        ] {
            assert!(parse(&format!("{tri}{line}\n")).is_ok(), "{line}");
        }
    }

    /// Any non-finite or negative number in an MTL is an error naming the
    /// file and line, whatever the statement; texture options may be
    /// negative (offsets), and a map's last word is its file.
    #[test]
    fn mtl_numbers_are_checked_in_every_statement() {
        let obj = "mtllib a.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl red\nf 1 2 3\n";
        for (line, message) in [
            ("d nan", "`d`: `nan` is not a finite number"),
            ("Ni inf", "`Ni`: `inf` is not a finite number"),
            ("Tr -0.5", "`Tr`: -0.5 is negative"),
            ("Ke -1 0 0", "`Ke`: -1 is negative"),
            ("illum -2", "`illum`: -2 is negative"),
            ("Ka spectral x.rfl -3", "`Ka`: -3 is negative"),
            ("Ka xyz nan 0 0", "`Ka`: `nan` is not a finite number"),
            (
                "map_Kd -o inf 0 0 t.png",
                "`map_Kd`: `inf` is not a finite number",
            ),
            (
                "bump -bm 1e999 b.png",
                "`bump`: `1e999` is not a finite number",
            ),
        ] {
            let e = parse_with(obj, Some(&format!("newmtl red\nKd 1 0 0\n{line}\n")))
                .unwrap_err()
                .to_string();
            assert_eq!(e, format!("a.mtl: line 3: {message}"), "{line}");
        }
        for line in [
            "map_Kd -o -0.5 0 0 t.png",
            "map_Kd -mm -0.2 1 nan",
            "d -halo 0.5",
            "Ke 0 -0 0",
        ] {
            let m = parse_with(obj, Some(&format!("newmtl red\nKd 1 0 0\n{line}\n")));
            assert!(m.is_ok(), "{line}: {m:?}");
        }
    }

    /// `mtllib "a b.mtl"` reads `a b.mtl`.
    #[test]
    fn quoted_material_library_names_are_unquoted() {
        let obj = "mtllib \"a b.mtl\"\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl red\nf 1 2 3\n";
        let (m, asked) = parse_asking(obj, |_| Ok("newmtl red\nKd 1 0 0\n".to_string()));
        assert_eq!(asked, vec!["a b.mtl".to_string()]);
        assert_eq!(m.materials[1].kd, Vec3::X);
    }

    /// A material defined twice takes its second definition whole, with a
    /// warning naming the line.
    #[test]
    fn a_material_defined_again_replaces_the_first_with_a_warning() {
        let obj = "mtllib a.mtl\nusemtl red\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
        let mtl = "newmtl red\nKa 0 0 0\nKd 1 0 0\nKs 0 0 0\nNs 5\nnewmtl red\nKd 0 1 0\n";
        let m = parse_with(obj, Some(mtl)).unwrap();
        assert_eq!(m.materials[1].kd, Vec3::Y);
        // Its other keys are the model's, not the first definition's.
        assert_eq!(m.materials[1].shininess, Material::MODEL_DEFAULT.shininess);
        assert!(
            m.warnings
                .iter()
                .any(|w| w.0.contains("line 6: material `red` is defined again")),
            "{:?}",
            m.warnings
        );
    }

    /// A file saved as UTF-16 (either byte order, with its mark) reads as
    /// its text.
    #[test]
    fn utf16_text_with_a_byte_order_mark_is_read() {
        let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
        let units: Vec<u16> = text.encode_utf16().collect();
        let le: Vec<u8> = [0xFF, 0xFE]
            .into_iter()
            .chain(units.iter().flat_map(|u| u.to_le_bytes()))
            .collect();
        let be: Vec<u8> = [0xFE, 0xFF]
            .into_iter()
            .chain(units.iter().flat_map(|u| u.to_be_bytes()))
            .collect();
        assert_eq!(text_of(&le), text);
        assert_eq!(text_of(&be), text);
        assert_eq!(text_of(text.as_bytes()), text);
        // An odd trailing byte is not lost silently: it becomes a unit.
        assert_eq!(text_of(&[0xFF, 0xFE, b'v']), "v");
    }

    /// `mtllib sub\\m.mtl` (written on Windows) finds `sub/m.mtl`.
    #[test]
    fn a_material_library_named_with_backslashes_is_found_with_slashes() {
        let obj = "mtllib sub\\m.mtl\nusemtl red\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
        let (m, asked) = parse_asking(obj, |name| {
            if name == "sub/m.mtl" {
                Ok("newmtl red\nKa 0 0 0\nKd 1 0 0\nKs 0 0 0\nNs 1\n".into())
            } else {
                Err("no such file".into())
            }
        });
        assert_eq!(asked, ["sub\\m.mtl", "sub/m.mtl"]);
        assert_eq!(m.materials[1].kd, Vec3::X);
        assert!(m.warnings.is_empty(), "{:?}", m.warnings);
    }

    #[test]
    fn forward_references_are_allowed_when_the_vertex_exists() {
        let m = parse("f 1 2 3\nv 0 0 0\nv 1 0 0\nv 0 1 0\n").unwrap();
        assert_eq!(m.polygons.len(), 1);
        // Texture and normal indices as well, as positions are.
        let m = parse("f 1/1/1 2/1/1 3/2/1\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvn 0 0 1\n")
            .unwrap();
        assert_eq!(m.polygons.len(), 1);
        assert_eq!(
            err("f 1/3 2/1 3/1\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\n"),
            "m.obj: line 1: texture index 3 is out of range (the file has 2 texture coordinates)"
        );
    }

    #[test]
    fn materials_fall_back_key_by_key_with_warnings() {
        let obj = "mtllib a.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nusemtl red\nf 1 2 3\nusemtl nothere\nf 1 2 3\nusemtl red\nf 1 2 3\n";
        let mtl = "newmtl red\nKd 1 0 0 # comment\nKs 0.25\n";
        let m = parse_with(obj, Some(mtl)).unwrap();
        let mats: Vec<u32> = m.polygons.iter().map(|p| p.material).collect();
        assert_eq!(mats, vec![0, 1, 2, 1]);
        let red = m.materials[1];
        assert_eq!(red.kd, Vec3::X);
        assert_eq!(red.ks, Vec3::splat(0.25));
        assert_eq!(red.ka, Material::MODEL_DEFAULT.ka);
        assert_eq!(red.shininess, Material::MODEL_DEFAULT.shininess);
        assert_eq!(m.materials[2], Material::MODEL_DEFAULT);
        assert!(
            m.warnings.iter().any(|w| w.0.contains("has no Ka, Ns")),
            "{:?}",
            m.warnings
        );
        assert!(m
            .warnings
            .iter()
            .any(|w| w.0.contains("`nothere` is not defined")));
    }

    /// 3ds Max names materials `Material #25`: the `#` of a `usemtl` or
    /// `newmtl` name is part of it (as tobj reads it), not a comment, so
    /// two such materials stay two. The PBR normal map `norm` takes signed
    /// options as the other maps do.
    #[test]
    fn material_names_keep_a_hash_and_norm_takes_signed_options() {
        let obj = "mtllib a.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\n\
                   usemtl Material #25\nf 1 2 3\nusemtl Material #26\nf 2 4 3\n";
        let mtl = "newmtl Material #25\nKd 1 0 0\nnewmtl Material #26\nKd 0 0 1\n\
                   norm -o -0.5 0 0 -bm -1 n.png\n";
        let m = parse_with(obj, Some(mtl)).unwrap();
        assert_eq!(m.materials.len(), 3, "{:?}", m.materials);
        assert_eq!(
            (m.materials[1].kd, m.materials[2].kd),
            (Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 0.0, 1.0))
        );
        assert!(
            !m.warnings
                .iter()
                .any(|w| w.0.contains("again") || w.0.contains("not defined")),
            "{:?}",
            m.warnings
        );
    }

    /// A material library named twice (two `mtllib` lines, or one line
    /// naming it twice) is read once, without "defined again" warnings.
    #[test]
    fn a_library_named_twice_is_read_once() {
        for libs in ["mtllib a.mtl\nmtllib a.mtl\n", "mtllib a.mtl a.mtl\n"] {
            let obj = format!("{libs}v 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl red\nf 1 2 3\n");
            let m = parse_with(
                &obj,
                Some("newmtl red\nKa 0 0 0\nKd 1 0 0\nKs 0 0 0\nNs 1\n"),
            )
            .unwrap();
            assert_eq!(m.materials[1].kd, Vec3::new(1.0, 0.0, 0.0));
            assert!(m.warnings.is_empty(), "{libs}: {:?}", m.warnings);
        }
    }

    /// Texture maps and colour keys in the wrong case are read as nothing
    /// (tobj reads neither): each is said once a file.
    #[test]
    fn texture_maps_and_lower_case_keys_are_said_once() {
        let obj = "mtllib a.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl red\nf 1 2 3\n";
        let mtl = "newmtl red\nKa 0 0 0\nkd 1 0 0\nKD 1 0 0\nKd 0 1 0\nKs 0 0 0\nNs 1\n\
                   map_Kd -s 1 1 1 wood grain.png\nmap_Ks s.png\nbump b.png\n";
        let m = parse_with(obj, Some(mtl)).unwrap();
        assert_eq!(m.materials[1].kd, Vec3::new(0.0, 1.0, 0.0));
        let said: Vec<String> = m.warnings.iter().map(|w| w.0.clone()).collect();
        assert_eq!(said.len(), 2, "{said:?}");
        assert!(
            said[0].contains("line 3: `kd` is not read: MTL keys are case-sensitive"),
            "{said:?}"
        );
        assert!(
            said[1].contains("line 8: `map_Kd`: texture maps are not drawn"),
            "{said:?}"
        );
    }

    #[test]
    fn missing_mtl_is_a_warning_and_bad_mtl_numbers_are_errors() {
        let obj = "mtllib a.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl red\nf 1 2 3\n";
        let m = parse_with(obj, None).unwrap();
        assert!(m
            .warnings
            .iter()
            .any(|w| w.0.contains("cannot read material library a.mtl")));
        assert_eq!(m.materials[1], Material::MODEL_DEFAULT);
        let e = parse_with(obj, Some("newmtl red\nKd 1 nan 0\n"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("a.mtl: line 2: `Kd`: `nan` is not a finite number"),
            "{e}"
        );
        let e = parse_with(obj, Some("newmtl red\n\nNs -3\n"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("a.mtl: line 3: `Ns`: -3 is negative"), "{e}");
        let m = parse_with(obj, Some("newmtl red\nKd 0.5 0.25\n")).unwrap();
        assert_eq!(m.materials[1].kd, Vec3::new(0.5, 0.25, 0.5));
        assert!(
            m.warnings.iter().any(|w| w.0
                == "a.mtl: line 2: `Kd` has 2 values (a colour has 1 or 3); read as r = 0.5, g = 0.25, b = 0.5"),
            "{:?}",
            m.warnings
        );
        let m = parse_with(obj, Some("newmtl red\nKd 0.5\nKs 1 0 0\n")).unwrap();
        assert!(
            !m.warnings.iter().any(|w| w.0.contains("values")),
            "{:?}",
            m.warnings
        );
        let m = parse_with(obj, Some("newmtl red\nKd one two\n")).unwrap();
        assert!(m
            .warnings
            .iter()
            .any(|w| w.0.contains("line 2: cannot read `Kd`")));
    }
}
