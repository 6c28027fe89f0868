//! Stage 1, the scene: reads and validates a scene file (SCENE.md "Scene
//! file (TOML)"), or makes the default scene around a bare `.obj` path.
//!
//! The TOML is walked by hand rather than through serde so that every error
//! can name the dotted key (`light[1].intensity`) and the file on one line,
//! and so that integers are accepted wherever numbers are.

use std::path::{Path, PathBuf};

use glam::{DVec3, Vec3};
use toml::{Table, Value};

use crate::error::{Error, Result};

/// Largest `width` or `height` the contract allows.
pub const MAX_SIZE: u32 = 16384;
/// Largest `samples` the contract allows.
pub const MAX_SAMPLES: u32 = 16;

/// How faces are shaded (SCENE.md "Where P and N come from").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Shading {
    /// The Phong model once a face, at its centroid with the face normal.
    Flat,
    /// The Phong model per pixel with the face normal.
    Faceted,
    /// The Phong model per vertex, colours interpolated.
    Gouraud,
    /// The Phong model per pixel with interpolated vertex normals.
    Phong,
}

impl Shading {
    /// Every mode, in the order of the contract's table.
    pub const ALL: [Shading; 4] = [
        Shading::Flat,
        Shading::Faceted,
        Shading::Gouraud,
        Shading::Phong,
    ];

    /// The scene-file name of the mode.
    pub fn name(self) -> &'static str {
        match self {
            Shading::Flat => "flat",
            Shading::Faceted => "faceted",
            Shading::Gouraud => "gouraud",
            Shading::Phong => "phong",
        }
    }

    /// Parses a scene-file name.
    pub fn parse(s: &str) -> Option<Shading> {
        Shading::ALL.into_iter().find(|m| m.name() == s)
    }
}

/// Which triangles are not drawn (SCENE.md "Exactness of every shortcut").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Cull {
    /// Back faces are culled only where that cannot change the image.
    Auto,
    /// Back faces (clockwise on screen) are never drawn.
    Back,
    /// Every triangle is drawn.
    None,
}

impl Cull {
    /// Every mode.
    pub const ALL: [Cull; 3] = [Cull::Auto, Cull::Back, Cull::None];

    /// The scene-file name.
    pub fn name(self) -> &'static str {
        match self {
            Cull::Auto => "auto",
            Cull::Back => "back",
            Cull::None => "none",
        }
    }

    /// Parses a scene-file name.
    pub fn parse(s: &str) -> Option<Cull> {
        Cull::ALL.into_iter().find(|m| m.name() == s)
    }
}

/// The camera (SCENE.md "Camera and pixels").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Eye position, world space.
    pub eye: Vec3,
    /// Point looked at, world space.
    pub target: Vec3,
    /// Up direction (not necessarily unit or orthogonal).
    pub up: Vec3,
    /// Vertical field of view in degrees, in (0, 180).
    pub fov_y_deg: f32,
    /// Near clip distance, > 0.
    pub near: f32,
    /// Far clip distance, > near.
    pub far: f32,
}

impl Default for Camera {
    fn default() -> Self {
        Camera {
            eye: Vec3::new(2.2, 1.6, 3.8),
            target: Vec3::ZERO,
            up: Vec3::Y,
            fov_y_deg: 45.0,
            near: 0.1,
            far: 100.0,
        }
    }
}

/// Where a light is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LightKind {
    /// A point light at this world position.
    Point(Vec3),
    /// A directional light shining along this (non-zero) direction.
    Directional(Vec3),
}

/// One light (SCENE.md "Lighting").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Light {
    /// Position or direction.
    pub kind: LightKind,
    /// `Is`, per channel, >= 0.
    pub intensity: Vec3,
    /// `c0, c1, c2` of `f_att`, each >= 0, not all 0.
    pub attenuation: [f32; 3],
}

impl Default for Light {
    fn default() -> Self {
        Light {
            kind: LightKind::Point(Vec3::new(4.0, 5.0, 6.0)),
            intensity: Vec3::ONE,
            attenuation: [1.0, 0.0, 0.0],
        }
    }
}

/// Phong material coefficients.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    /// `Ka`, in [0, 1].
    pub ka: Vec3,
    /// `Kd`, in [0, 1].
    pub kd: Vec3,
    /// `Ks`, in [0, 1].
    pub ks: Vec3,
    /// `n`, >= 0.
    pub shininess: f32,
}

impl Material {
    /// The default material of a `[[model]]`.
    pub const MODEL_DEFAULT: Material = Material {
        ka: Vec3::splat(0.8),
        kd: Vec3::splat(0.8),
        ks: Vec3::splat(0.5),
        shininess: 32.0,
    };
    /// The default material of a `[[sphere]]`.
    pub const SPHERE_DEFAULT: Material = Material {
        ka: Vec3::new(0.8, 0.2, 0.2),
        kd: Vec3::new(0.8, 0.2, 0.2),
        ks: Vec3::splat(0.5),
        shininess: 64.0,
    };
}

impl Default for Material {
    fn default() -> Self {
        Material::MODEL_DEFAULT
    }
}

/// One `[[model]]` (SCENE.md "Placement").
#[derive(Debug, Clone, PartialEq)]
pub struct ModelSpec {
    /// The OBJ file, resolved against the scene file's folder.
    pub path: PathBuf,
    /// Whether `F` (centre and scale to extent 2) applies.
    pub fit: bool,
    /// `S`, no component 0.
    pub scale: Vec3,
    /// `R = Rz(z) * Ry(y) * Rx(x)`, degrees.
    pub rotate_deg: Vec3,
    /// `T`.
    pub translate: Vec3,
    /// Crease angle for computed vertex normals, in [0, 180].
    pub crease_deg: f32,
    /// Used for faces that the OBJ gives no material (and key by key as the
    /// fallback for incomplete ones).
    pub material: Material,
}

impl ModelSpec {
    /// A model with every default and this path.
    pub fn new(path: impl Into<PathBuf>) -> Self {
        ModelSpec {
            path: path.into(),
            fit: true,
            scale: Vec3::ONE,
            rotate_deg: Vec3::ZERO,
            translate: Vec3::ZERO,
            crease_deg: 30.0,
            material: Material::MODEL_DEFAULT,
        }
    }
}

/// One `[[sphere]]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sphere {
    /// Centre, world space.
    pub center: Vec3,
    /// Radius, > 0.
    pub radius: f32,
    /// Its material.
    pub material: Material,
}

impl Default for Sphere {
    fn default() -> Self {
        Sphere {
            center: Vec3::ZERO,
            radius: 1.0,
            material: Material::SPHERE_DEFAULT,
        }
    }
}

/// A validated scene: every value within the contract's ranges.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// The file it was read from (for messages); empty for a built scene.
    pub source: PathBuf,
    /// Image width in pixels, 1..=16384.
    pub width: u32,
    /// Image height in pixels, 1..=16384.
    pub height: u32,
    /// Linear RGB in [0, 1].
    pub background: Vec3,
    /// Shading mode.
    pub shading: Shading,
    /// Culling mode.
    pub cull: Cull,
    /// Samples per pixel side, 1..=16.
    pub samples: u32,
    /// `Ia`, per channel, >= 0.
    pub ambient: Vec3,
    /// The camera.
    pub camera: Camera,
    /// The lights, possibly none.
    pub lights: Vec<Light>,
    /// The models, in draw order.
    pub models: Vec<ModelSpec>,
    /// The spheres, drawn after the models.
    pub spheres: Vec<Sphere>,
}

impl Default for Scene {
    fn default() -> Self {
        Scene {
            source: PathBuf::new(),
            width: 800,
            height: 600,
            background: Vec3::ZERO,
            shading: Shading::Flat,
            cull: Cull::Auto,
            samples: 1,
            ambient: Vec3::splat(0.1),
            camera: Camera::default(),
            lights: vec![Light::default()],
            models: Vec::new(),
            spheres: Vec::new(),
        }
    }
}

impl Scene {
    /// The default scene with one model, as for a bare `.obj` path.
    pub fn for_model(obj: &Path) -> Scene {
        Scene {
            source: obj.to_path_buf(),
            models: vec![ModelSpec::new(obj)],
            ..Scene::default()
        }
    }

    /// Loads a scene: a `.obj` path gives the default scene around it, any
    /// other path is read as a TOML scene file.
    pub fn load(path: &Path) -> Result<Scene> {
        let is_obj = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("obj"));
        if is_obj {
            crate::error::check_input(path).map_err(|e| Error::io(path, &e))?;
            return Ok(Scene::for_model(path));
        }
        let bytes = crate::error::read_input(path).map_err(|e| Error::io(path, &e))?;
        let parsed = match String::from_utf8(bytes) {
            Ok(text) => {
                let base = path.parent().unwrap_or(Path::new("")).to_path_buf();
                Scene::parse(&text, path, &base)
            }
            Err(e) => Err(Error::Toml {
                path: path.to_path_buf(),
                line: line_of(
                    &String::from_utf8_lossy(e.as_bytes()),
                    e.utf8_error().valid_up_to(),
                ),
                message: "the file is not UTF-8 text".into(),
            }),
        };
        let is_toml = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("toml"));
        match parsed {
            // A file named otherwise (`bunny.ply`, `model`) that is no TOML
            // is most likely not meant as a scene: say how it was read.
            Err(Error::Toml {
                path,
                line,
                message,
            }) if !is_toml => Err(Error::Toml {
                path,
                line,
                message: format!(
                    "{message} (read as a scene file: scanline reads Wavefront models named `.obj` and scenes in TOML, named `.toml`)"
                ),
            }),
            other => other,
        }
    }

    /// Parses scene text. `source` names the file in errors; model paths
    /// are resolved against `base`.
    pub fn parse(text: &str, source: &Path, base: &Path) -> Result<Scene> {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let table: Table = text.parse().map_err(|e: toml::de::Error| Error::Toml {
            path: source.to_path_buf(),
            line: e.span().map_or(1, |s| line_of(text, s.start)),
            message: toml_message(text, &e),
        })?;
        let mut r = Reader::new(source, String::new(), &table);
        let defaults = Scene::default();
        let mut scene = Scene {
            source: source.to_path_buf(),
            width: r.size("width", defaults.width)?,
            height: r.size("height", defaults.height)?,
            background: r.vec3("background", defaults.background, Range::COLOUR)?,
            shading: r.choice(
                "shading",
                defaults.shading,
                Shading::parse,
                "flat, faceted, gouraud or phong",
            )?,
            cull: r.choice("cull", defaults.cull, Cull::parse, "auto, back or none")?,
            samples: r.samples("samples", defaults.samples)?,
            ambient: r.vec3("ambient", defaults.ambient, Range::NON_NEGATIVE)?,
            camera: defaults.camera,
            lights: defaults.lights.clone(),
            models: Vec::new(),
            spheres: Vec::new(),
        };
        if let Some(t) = r.table("camera")? {
            scene.camera = read_camera(&t)?;
        }
        if let Some(items) = r.array_of_tables("light")? {
            scene.lights = items.iter().map(read_light).collect::<Result<_>>()?;
        }
        if let Some(items) = r.array_of_tables("model")? {
            scene.models = items
                .iter()
                .map(|m| read_model(m, base))
                .collect::<Result<_>>()?;
        }
        if let Some(items) = r.array_of_tables("sphere")? {
            scene.spheres = items.iter().map(read_sphere).collect::<Result<_>>()?;
        }
        r.finish()?;
        Ok(scene)
    }

    /// Validates a scene built or changed in code (for example after the
    /// command line overrode some settings), with the same rules and
    /// messages as the file.
    pub fn validate(&self) -> Result<()> {
        let key = |k: &str, m: String| Error::SceneKey {
            path: self.source.clone(),
            key: k.into(),
            message: m,
        };
        for (k, v) in [("width", self.width), ("height", self.height)] {
            if v == 0 || v > MAX_SIZE {
                return Err(key(k, format!("must be 1..={MAX_SIZE}, got {v}")));
            }
        }
        if !(1..=MAX_SAMPLES).contains(&self.samples) {
            return Err(key(
                "samples",
                format!("must be 1..={MAX_SAMPLES}, got {}", self.samples),
            ));
        }
        check_camera(&self.camera).map_err(|(k, m)| key(&format!("camera.{k}"), m))
    }
}

/// 1-based line of byte offset `at` in `text`.
fn line_of(text: &str, at: usize) -> usize {
    let at = at.min(text.len());
    text.as_bytes()[..at]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// The parser's message on one line; for an integer beyond 64 bits (which
/// the parser reports as "invalid type: integer `N` as i128, expected any
/// valid TOML value", naming no key), one that names the key of its line
/// and says what is wrong.
fn toml_message(text: &str, e: &toml::de::Error) -> String {
    let raw = one_line(e.message());
    // The whole line the parser points at.
    let line = e.span().and_then(|sp| {
        let start = text.get(..sp.start)?.rfind('\n').map_or(0, |k| k + 1);
        let rest = text.get(start..)?;
        Some(rest.split('\n').next().unwrap_or("").trim())
    });
    if raw == "duplicate key" {
        return match line {
            Some(l) if l.starts_with("[[") => format!(
                "duplicate key: {l} follows a table or key of the same name (write each one \
                 as {l}, and a table such as [model.material] after its [[model]])"
            ),
            Some(l) if l.starts_with('[') => {
                format!(
                    "duplicate key: the table {l} is given twice, or a key of it was set before it"
                )
            }
            Some(l) => match l.split('=').next().map(str::trim) {
                Some(k) if !k.is_empty() => format!("duplicate key: `{k}` is given twice"),
                _ => raw,
            },
            None => raw,
        };
    }
    if !raw.contains("as i128") {
        return raw;
    }
    let number = raw.split('`').nth(1).unwrap_or("");
    let key = e
        .span()
        .and_then(|s| text.get(..s.start))
        .and_then(|before| before.rsplit('\n').next())
        .and_then(|line| line.split('=').next())
        .map(str::trim)
        .filter(|k| !k.is_empty() && !k.contains('['));
    let what = format!(
        "the integer {number} does not fit in 64 bits (TOML's integers are 64-bit; a float such as 1e20 is read as a number)"
    );
    match key {
        Some(k) => format!("`{k}`: {what}"),
        None => what,
    }
}

fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

fn type_name(v: &Value) -> &'static str {
    match v {
        Value::String(_) => "a string",
        Value::Integer(_) => "an integer",
        Value::Float(_) => "a float",
        Value::Boolean(_) => "a boolean",
        Value::Datetime(_) => "a date",
        Value::Array(_) => "an array",
        Value::Table(_) => "a table",
    }
}

/// Pulls keys out of one TOML table, remembering which were used so that
/// the rest can be reported as unknown.
struct Reader<'a> {
    source: &'a Path,
    prefix: String,
    table: &'a Table,
    used: Vec<&'static str>,
}

/// The keys a scene file's top level has.
const TOP_LEVEL_KEYS: [&str; 11] = [
    "width",
    "height",
    "samples",
    "shading",
    "cull",
    "background",
    "ambient",
    "camera",
    "light",
    "model",
    "sphere",
];

/// The key of `known` that `k` is most likely a slip for: the same but
/// for case, one that begins with the other (`rotate` for `rotate_deg`),
/// or at most two edits away (one for short keys), if exactly one is
/// nearest.
fn closest_key<'k>(k: &str, known: &[&'k str]) -> Option<&'k str> {
    let lower = k.to_lowercase();
    if let Some(same) = known.iter().find(|c| c.to_lowercase() == lower) {
        return Some(same);
    }
    let edits = |a: &str, b: &str| {
        // Edits (insert, delete, replace, swap two neighbours) from `a`
        // to `b`: the optimal string alignment distance.
        let (a, b): (Vec<char>, Vec<char>) = (a.chars().collect(), b.chars().collect());
        let w = b.len() + 1;
        let mut d = vec![0usize; (a.len() + 1) * w];
        for (i, row) in d.chunks_mut(w).enumerate() {
            row[0] = i;
        }
        for (j, x) in d.iter_mut().take(w).enumerate() {
            *x = j;
        }
        for i in 1..=a.len() {
            for j in 1..=b.len() {
                let mut best = (d[(i - 1) * w + j - 1] + usize::from(a[i - 1] != b[j - 1]))
                    .min(d[(i - 1) * w + j] + 1)
                    .min(d[i * w + j - 1] + 1);
                if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                    best = best.min(d[(i - 2) * w + j - 2] + 1);
                }
                d[i * w + j] = best;
            }
        }
        d[a.len() * w + b.len()]
    };
    let limit = if lower.chars().count() <= 4 { 1 } else { 2 };
    let mut best: Option<(usize, &'k str)> = None;
    let mut tied = false;
    for &c in known {
        let c_lower = c.to_lowercase();
        let d = if lower.len() >= 3 && (c_lower.starts_with(&lower) || lower.starts_with(&c_lower))
        {
            0
        } else {
            edits(&lower, &c_lower)
        };
        if d > limit {
            continue;
        }
        match best {
            Some((b, _)) if d > b => {}
            Some((b, _)) if d == b => tied = true,
            _ => {
                best = Some((d, c));
                tied = false;
            }
        }
    }
    best.filter(|_| !tied).map(|(_, c)| c)
}

impl<'a> Reader<'a> {
    fn new(source: &'a Path, prefix: String, table: &'a Table) -> Self {
        Reader {
            source,
            prefix,
            table,
            used: Vec::new(),
        }
    }

    fn key(&self, k: &str) -> String {
        if self.prefix.is_empty() {
            k.to_string()
        } else {
            format!("{}.{k}", self.prefix)
        }
    }

    fn err(&self, k: &str, message: impl Into<String>) -> Error {
        Error::SceneKey {
            path: self.source.to_path_buf(),
            key: self.key(k),
            message: message.into(),
        }
    }

    fn get(&mut self, k: &'static str) -> Option<&'a Value> {
        self.used.push(k);
        self.table.get(k)
    }

    /// Every key not read is unknown.
    fn finish(self) -> Result<()> {
        let mut unknown: Vec<&String> = self
            .table
            .keys()
            .filter(|k| !self.used.contains(&k.as_str()))
            .collect();
        unknown.sort();
        let Some(k) = unknown.first() else {
            return Ok(());
        };
        let hint = match closest_key(k, &self.used) {
            Some(near) => format!(" (did you mean `{near}`?)"),
            None if !self.prefix.is_empty() && TOP_LEVEL_KEYS.contains(&k.as_str()) => {
                " (a top-level key: put it before the first [table] header, or TOML reads it as part of the table above it)".to_string()
            }
            None => String::new(),
        };
        Err(self.err(k, format!("unknown key{hint}")))
    }

    /// One number of key `k` as the file writes it: a finite f64.
    fn written(&self, k: &str, v: &Value) -> Result<f64> {
        let x = match v {
            Value::Float(x) => *x,
            #[allow(clippy::cast_precision_loss)]
            Value::Integer(i) => *i as f64,
            other => {
                return Err(self.err(k, format!("expected a number, found {}", type_name(other))))
            }
        };
        if !x.is_finite() {
            return Err(self.err(k, format!("must be a finite number, got {x}")));
        }
        Ok(x)
    }

    /// Every number of the scene file is read here: key `k`, one number
    /// (`N = 1`) or an array of `N`, or `default` when absent. `range` is
    /// checked on the numbers as written, then each is rounded to f32, which
    /// must neither overflow nor underflow to 0 (a nonzero subnormal is
    /// kept), and `range` is checked once more on the rounded values (so
    /// that `fov_y_deg = 179.99999999`, 180 as an f32, is refused too).
    /// Returns the f32 values and the values as written.
    fn numbers<const N: usize>(
        &mut self,
        k: &'static str,
        default: [f32; N],
        range: Range,
    ) -> Result<([f32; N], [f64; N])> {
        let mut written = default.map(as_written);
        if let Some(v) = self.get(k) {
            let items = match v {
                _ if N == 1 => std::slice::from_ref(v),
                Value::Array(items) if items.len() == N => items.as_slice(),
                Value::Array(items) => {
                    return Err(self.err(
                        k,
                        format!(
                            "expected an array of {N} numbers, found {} items",
                            items.len()
                        ),
                    ))
                }
                other => {
                    return Err(self.err(
                        k,
                        format!(
                            "expected an array of {N} numbers, found {}",
                            type_name(other)
                        ),
                    ))
                }
            };
            for (i, (w, item)) in written.iter_mut().zip(items).enumerate() {
                *w = if N == 1 {
                    self.written(k, item)?
                } else {
                    // A wrong item names its place: `camera.eye[1]`.
                    self.written(k, item).map_err(|e| match e {
                        Error::SceneKey { path, key, message } => Error::SceneKey {
                            path,
                            key: format!("{key}[{i}]"),
                            message,
                        },
                        other => other,
                    })?
                };
            }
        }
        if !written.iter().all(|&x| (range.holds)(x)) {
            return Err(self.err(k, format!("{}, got {}", range.says, show(&written))));
        }
        let mut value = [0.0f32; N];
        for (v, &x) in value.iter_mut().zip(&written) {
            #[allow(clippy::cast_possible_truncation)]
            let x32 = x as f32;
            if !x32.is_finite() {
                return Err(self.err(k, format!("`{}` overflows a 32-bit float", show(&[x]))));
            }
            if x32 == 0.0 && x != 0.0 {
                return Err(self.err(
                    k,
                    format!("`{}` underflows a 32-bit float (rounds to 0)", show(&[x])),
                ));
            }
            *v = x32;
        }
        let rounded = value.map(f64::from);
        if !rounded.iter().all(|&x| (range.holds)(x)) {
            return Err(self.err(
                k,
                format!(
                    "{}, got {}, which is {} at 32-bit float precision",
                    range.says,
                    show(&written),
                    show(&rounded)
                ),
            ));
        }
        Ok((value, written))
    }

    fn number(&mut self, k: &'static str, default: f32, range: Range) -> Result<f32> {
        Ok(self.numbers(k, [default], range)?.0[0])
    }

    fn vec3(&mut self, k: &'static str, default: Vec3, range: Range) -> Result<Vec3> {
        Ok(Vec3::from(self.numbers(k, default.to_array(), range)?.0))
    }

    fn integer(&mut self, k: &'static str) -> Result<Option<i64>> {
        match self.get(k) {
            None => Ok(None),
            Some(Value::Integer(i)) => Ok(Some(*i)),
            Some(other) => Err(self.err(
                k,
                format!("expected an integer, found {}", type_name(other)),
            )),
        }
    }

    fn size(&mut self, k: &'static str, default: u32) -> Result<u32> {
        match self.integer(k)? {
            None => Ok(default),
            Some(i) if (1..=i64::from(MAX_SIZE)).contains(&i) => {
                Ok(u32::try_from(i).unwrap_or(default))
            }
            Some(i) => Err(self.err(k, format!("must be 1..={MAX_SIZE}, got {i}"))),
        }
    }

    fn samples(&mut self, k: &'static str, default: u32) -> Result<u32> {
        match self.integer(k)? {
            None => Ok(default),
            Some(i) if (1..=i64::from(MAX_SAMPLES)).contains(&i) => {
                Ok(u32::try_from(i).unwrap_or(default))
            }
            Some(i) => Err(self.err(k, format!("must be 1..={MAX_SAMPLES}, got {i}"))),
        }
    }

    fn boolean(&mut self, k: &'static str, default: bool) -> Result<bool> {
        match self.get(k) {
            None => Ok(default),
            Some(Value::Boolean(b)) => Ok(*b),
            Some(other) => Err(self.err(
                k,
                format!("expected true or false, found {}", type_name(other)),
            )),
        }
    }

    fn string(&mut self, k: &'static str) -> Result<Option<&'a str>> {
        match self.get(k) {
            None => Ok(None),
            Some(Value::String(s)) => Ok(Some(s.as_str())),
            Some(other) => {
                Err(self.err(k, format!("expected a string, found {}", type_name(other))))
            }
        }
    }

    fn choice<T>(
        &mut self,
        k: &'static str,
        default: T,
        parse: fn(&str) -> Option<T>,
        expected: &str,
    ) -> Result<T> {
        match self.string(k)? {
            None => Ok(default),
            Some(s) => {
                parse(s).ok_or_else(|| self.err(k, format!("expected {expected}, got \"{s}\"")))
            }
        }
    }

    fn table(&mut self, k: &'static str) -> Result<Option<Reader<'a>>> {
        match self.get(k) {
            None => Ok(None),
            Some(Value::Table(t)) => Ok(Some(Reader::new(self.source, self.key(k), t))),
            Some(other) => {
                Err(self.err(k, format!("expected a table, found {}", type_name(other))))
            }
        }
    }

    fn array_of_tables(&mut self, k: &'static str) -> Result<Option<Vec<Reader<'a>>>> {
        let Some(v) = self.get(k) else {
            return Ok(None);
        };
        let Value::Array(items) = v else {
            return Err(self.err(
                k,
                format!(
                    "expected an array of tables ([[{k}]]), found {}",
                    type_name(v)
                ),
            ));
        };
        let mut out = Vec::with_capacity(items.len());
        for (i, item) in items.iter().enumerate() {
            let Value::Table(t) = item else {
                return Err(self.err(
                    &format!("{k}[{i}]"),
                    format!("expected a table, found {}", type_name(item)),
                ));
            };
            out.push(Reader::new(self.source, self.key(&format!("{k}[{i}]")), t));
        }
        Ok(Some(out))
    }
}

/// A contract range for every number of a key (SCENE.md "Scene file"),
/// checked by [`Reader::numbers`] on the value as written and as rounded.
#[derive(Debug, Clone, Copy)]
struct Range {
    holds: fn(f64) -> bool,
    /// The rule as the message states it.
    says: &'static str,
}

impl Range {
    const ANY: Range = Range {
        holds: |_| true,
        says: "",
    };
    const POSITIVE: Range = Range {
        holds: |x| x > 0.0,
        says: "must be > 0",
    };
    const NON_NEGATIVE: Range = Range {
        holds: |x| x >= 0.0,
        says: "must not be negative",
    };
    const COEFFICIENTS: Range = Range {
        holds: |x| x >= 0.0,
        says: "coefficients must not be negative",
    };
    const NON_ZERO: Range = Range {
        holds: |x| x != 0.0,
        says: "no component may be 0",
    };
    const COLOUR: Range = Range {
        holds: |x| (0.0..=1.0).contains(&x),
        says: "a colour must be within [0, 1]",
    };
    const CREASE: Range = Range {
        holds: |x| (0.0..=180.0).contains(&x),
        says: "must be within [0, 180]",
    };
    const FOV: Range = Range {
        holds: |x| x > 0.0 && x < 180.0,
        says: "must be within (0, 180)",
    };
}

/// A default, as the contract writes it: the shortest decimal of the f32
/// (`0.1`, not `0.10000000149011612`), so that a value written next to it
/// compares with what the user reads in SCENE.md.
fn as_written(default: f32) -> f64 {
    default
        .to_string()
        .parse()
        .unwrap_or_else(|_| f64::from(default))
}

/// Numbers for a message, as near as can be to how the file wrote them: the
/// shortest text that reads back as the same f64 (`1e-50`, `180.000000001`),
/// whole numbers without `.0`; one number bare, more as `[a, b, c]`.
fn show(xs: &[f64]) -> String {
    let one = |x: f64| {
        if x.fract() == 0.0 && x.abs() < 1e16 {
            format!("{x}")
        } else {
            format!("{x:?}")
        }
    };
    match xs {
        [x] => one(*x),
        _ => format!(
            "[{}]",
            xs.iter().map(|&x| one(x)).collect::<Vec<_>>().join(", ")
        ),
    }
}

fn fmt3(v: Vec3) -> String {
    format!("[{}, {}, {}]", v.x, v.y, v.z)
}

/// Whether `up` is exactly parallel to `target - eye`, in exact arithmetic
/// on the f32 values: each component of `(target - eye) x up = target x up
/// - eye x up` is a sum of four products of two f32 values, each exact in
/// f64, and the sum is tested for 0 without rounding. (A test on the
/// normalised view direction would let rounding decide: with the default
/// eye, `up = [2.2, 1.6, 3.8]` gives a right vector of 2e-16.)
fn exactly_parallel_to(target: Vec3, eye: Vec3, up: Vec3) -> bool {
    let (t, e, u) = (target.as_dvec3(), eye.as_dvec3(), up.as_dvec3());
    [
        [t.y * u.z, -(t.z * u.y), -(e.y * u.z), e.z * u.y],
        [t.z * u.x, -(t.x * u.z), -(e.z * u.x), e.x * u.z],
        [t.x * u.y, -(t.y * u.x), -(e.x * u.y), e.y * u.x],
    ]
    .iter()
    .all(|terms| sums_to_zero(*terms))
}

/// Whether `xs` sums to exactly 0: Shewchuk's expansion sum, whose two-sums
/// lose nothing (the values here are far from overflow) and whose
/// non-overlapping terms sum to 0 only when every one is 0.
fn sums_to_zero(xs: [f64; 4]) -> bool {
    let mut terms = [0.0f64; 4];
    for (n, &x) in xs.iter().enumerate() {
        let mut q = x;
        for h in &mut terms[..n] {
            let s = q + *h;
            let b = s - q;
            *h = (q - (s - b)) + (*h - b);
            q = s;
        }
        terms[n] = q;
    }
    terms.iter().all(|&h| h == 0.0)
}

/// The camera rules of SCENE.md, as (key, message) so that both the file
/// reader and [`Scene::validate`] report them the same way.
fn check_camera(c: &Camera) -> std::result::Result<(), (&'static str, String)> {
    if c.near <= 0.0 {
        return Err(("near", format!("must be > 0, got {}", c.near)));
    }
    if c.near >= c.far {
        return Err((
            "far",
            format!("must be greater than near ({}), got {}", c.near, c.far),
        ));
    }
    if !(c.fov_y_deg > 0.0 && c.fov_y_deg < 180.0) {
        return Err((
            "fov_y_deg",
            format!("must be within (0, 180), got {}", c.fov_y_deg),
        ));
    }
    if c.up == Vec3::ZERO {
        return Err(("up", "must not be the zero vector".into()));
    }
    if c.eye == c.target {
        return Err(("target", "must differ from eye".into()));
    }
    // No tolerance: `up` is refused when it is exactly parallel to
    // `target - eye` (the contract's rule), or when the look-at's own basis
    // cannot be built from it (`forward x up` rounds to zero or is too short
    // to normalise). Every camera that passes has a finite view matrix.
    let basis = crate::transform::camera_basis(c);
    if !(basis.forward.is_finite() && basis.forward != DVec3::ZERO) {
        return Err((
            "target",
            "eye and target are too close to define a view direction".into(),
        ));
    }
    if exactly_parallel_to(c.target, c.eye, c.up) || !basis.is_finite() {
        return Err((
            "up",
            format!(
                "is parallel to the view direction (target - eye); got {}",
                fmt3(c.up)
            ),
        ));
    }
    Ok(())
}

fn read_camera(r: &Reader<'_>) -> Result<Camera> {
    let mut r = Reader::new(r.source, r.prefix.clone(), r.table);
    let d = Camera::default();
    let (eye, eye_w) = r.numbers("eye", d.eye.to_array(), Range::ANY)?;
    let (target, target_w) = r.numbers("target", d.target.to_array(), Range::ANY)?;
    let up = r.vec3("up", d.up, Range::ANY)?;
    let fov_y_deg = r.number("fov_y_deg", d.fov_y_deg, Range::FOV)?;
    let ([near], [near_w]) = r.numbers("near", [d.near], Range::POSITIVE)?;
    let ([far], [far_w]) = r.numbers("far", [d.far], Range::ANY)?;
    let c = Camera {
        eye: Vec3::from(eye),
        target: Vec3::from(target),
        up,
        fov_y_deg,
        near,
        far,
    };
    // The pairs are compared as written; two that differ there but not
    // after rounding to f32 are refused with that reason.
    let rounding = "the two are equal at 32-bit float precision";
    r.finish_with(|| {
        let (near_s, far_s) = (show(&[near_w]), show(&[far_w]));
        if near_w >= far_w {
            return Err((
                "far",
                format!("must be greater than near ({near_s}), got {far_s}"),
            ));
        }
        if near == far {
            return Err((
                "far",
                format!("must be greater than near ({near_s}), got {far_s}: {rounding}"),
            ));
        }
        if eye_w == target_w {
            return Err(("target", "must differ from eye".into()));
        }
        if c.eye == c.target {
            return Err((
                "target",
                format!(
                    "must differ from eye, got {} and eye {}: {rounding}",
                    show(&target_w),
                    show(&eye_w)
                ),
            ));
        }
        check_camera(&c)
    })?;
    Ok(c)
}

impl Reader<'_> {
    /// Reports unknown keys first, then the table's own rule.
    fn finish_with(
        self,
        rule: impl FnOnce() -> std::result::Result<(), (&'static str, String)>,
    ) -> Result<()> {
        let source = self.source.to_path_buf();
        let prefix = self.prefix.clone();
        self.finish()?;
        rule().map_err(|(k, message)| Error::SceneKey {
            path: source,
            key: format!("{prefix}.{k}"),
            message,
        })
    }
}

fn read_light(r: &Reader<'_>) -> Result<Light> {
    let mut r = Reader::new(r.source, r.prefix.clone(), r.table);
    let d = Light::default();
    let has_position = r.table.contains_key("position");
    let has_direction = r.table.contains_key("direction");
    if has_position && has_direction {
        return Err(r.err("direction", "a light has position or direction, not both"));
    }
    let kind = if has_direction {
        let dir = r.vec3("direction", Vec3::ZERO, Range::ANY)?;
        if dir == Vec3::ZERO || !dir.as_dvec3().normalize().is_finite() {
            return Err(r.err("direction", "must not be the zero vector"));
        }
        LightKind::Directional(dir)
    } else {
        let LightKind::Point(p) = d.kind else {
            return Err(r.err("position", "internal: default light is not a point light"));
        };
        LightKind::Point(r.vec3("position", p, Range::ANY)?)
    };
    let intensity = r.vec3("intensity", d.intensity, Range::NON_NEGATIVE)?;
    let att = r.vec3(
        "attenuation",
        Vec3::from(d.attenuation),
        Range::COEFFICIENTS,
    )?;
    if att == Vec3::ZERO {
        return Err(r.err("attenuation", "c0, c1 and c2 must not all be 0"));
    }
    r.finish()?;
    Ok(Light {
        kind,
        intensity,
        attenuation: att.to_array(),
    })
}

fn read_material(r: &mut Reader<'_>, default: Material) -> Result<Material> {
    let Some(t) = r.table("material")? else {
        return Ok(default);
    };
    let mut t = t;
    let m = Material {
        ka: t.vec3("ka", default.ka, Range::COLOUR)?,
        kd: t.vec3("kd", default.kd, Range::COLOUR)?,
        ks: t.vec3("ks", default.ks, Range::COLOUR)?,
        shininess: t.number("shininess", default.shininess, Range::NON_NEGATIVE)?,
    };
    t.finish()?;
    Ok(m)
}

fn read_model(r: &Reader<'_>, base: &Path) -> Result<ModelSpec> {
    let mut r = Reader::new(r.source, r.prefix.clone(), r.table);
    let d = ModelSpec::new("bunny.obj");
    let given = r.string("path")?;
    let rel = given.unwrap_or("bunny.obj");
    if rel.is_empty() {
        return Err(r.err("path", "is empty: name a model file (.obj)"));
    }
    let path = base.join(rel);
    let m = ModelSpec {
        fit: r.boolean("fit", d.fit)?,
        scale: r.vec3("scale", d.scale, Range::NON_ZERO)?,
        rotate_deg: r.vec3("rotate_deg", d.rotate_deg, Range::ANY)?,
        translate: r.vec3("translate", d.translate, Range::ANY)?,
        crease_deg: r.number("crease_deg", d.crease_deg, Range::CREASE)?,
        material: read_material(&mut r, d.material)?,
        path,
    };
    let unreadable = crate::error::check_input(&m.path).err().map(|e| {
        let default = if given.is_none() {
            " (no `path` given: the default, `bunny.obj` beside the scene)"
        } else {
            ""
        };
        r.err(
            "path",
            format!("cannot read {}{default}: {e}", m.path.display()),
        )
    });
    r.finish()?;
    match unreadable {
        Some(e) => Err(e),
        None => Ok(m),
    }
}

fn read_sphere(r: &Reader<'_>) -> Result<Sphere> {
    let mut r = Reader::new(r.source, r.prefix.clone(), r.table);
    let d = Sphere::default();
    let s = Sphere {
        center: r.vec3("center", d.center, Range::ANY)?,
        radius: r.number("radius", d.radius, Range::POSITIVE)?,
        material: read_material(&mut r, d.material)?,
    };
    r.finish()?;
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Scene> {
        Scene::parse(text, Path::new("scene.toml"), Path::new(""))
    }

    fn err(text: &str) -> String {
        match parse(text) {
            Ok(_) => panic!("expected an error for {text:?}"),
            Err(e) => e.to_string(),
        }
    }

    #[test]
    fn empty_file_is_the_default_scene_with_nothing_in_it() {
        let s = parse("").unwrap();
        assert_eq!((s.width, s.height, s.samples), (800, 600, 1));
        assert_eq!(s.shading, Shading::Flat);
        assert_eq!(s.cull, Cull::Auto);
        assert_eq!(s.ambient, Vec3::splat(0.1));
        assert_eq!(s.camera, Camera::default());
        assert_eq!(s.lights, vec![Light::default()]);
        assert!(s.models.is_empty() && s.spheres.is_empty());
    }

    #[test]
    fn light_empty_array_means_no_lights() {
        assert!(parse("light = []").unwrap().lights.is_empty());
    }

    #[test]
    fn integers_are_numbers_but_sizes_must_be_integers() {
        let s = parse("[camera]\nfov_y_deg = 60\neye = [1, 2, 3]").unwrap();
        assert_eq!(s.camera.fov_y_deg, 60.0);
        assert_eq!(s.camera.eye, Vec3::new(1.0, 2.0, 3.0));
        assert!(err("width = 800.0").contains("`width`: expected an integer"));
    }

    #[test]
    fn directional_light_and_defaults_per_key() {
        let s =
            parse("[[light]]\ndirection = [0, -1, 0]\n[[light]]\nintensity = [2, 2, 2]").unwrap();
        assert_eq!(s.lights[0].kind, LightKind::Directional(Vec3::NEG_Y));
        assert_eq!(s.lights[1].kind, Light::default().kind);
        assert_eq!(s.lights[1].intensity, Vec3::splat(2.0));
    }

    #[test]
    fn sphere_material_defaults_key_by_key() {
        let s = parse("[[sphere]]\nmaterial = { kd = [0, 1, 0] }").unwrap();
        assert_eq!(s.spheres[0].material.kd, Vec3::Y);
        assert_eq!(s.spheres[0].material.ka, Material::SPHERE_DEFAULT.ka);
        assert_eq!(s.spheres[0].material.shininess, 64.0);
    }

    #[test]
    fn every_invalid_key_names_the_key_and_file() {
        let cases = [
            ("bogus = 1", "`bogus`: unknown key"),
            ("[camera]\nbogus = 1", "`camera.bogus`: unknown key"),
            ("width = 0", "`width`: must be 1..=16384"),
            ("height = 16385", "`height`: must be 1..=16384"),
            ("samples = 0", "`samples`: must be 1..=16"),
            ("samples = 17", "`samples`"),
            ("shading = \"toon\"", "`shading`: expected flat"),
            ("cull = 1", "`cull`: expected a string"),
            (
                "background = [0, 0, 2]",
                "`background`: a colour must be within [0, 1]",
            ),
            (
                "background = [0, 0]",
                "`background`: expected an array of 3",
            ),
            ("ambient = [-1, 0, 0]", "`ambient`"),
            ("[camera]\nnear = 0", "`camera.near`: must be > 0"),
            ("[camera]\nnear = 5\nfar = 5", "`camera.far`"),
            ("[camera]\nfov_y_deg = 180", "`camera.fov_y_deg`"),
            ("[camera]\nfov_y_deg = 0", "`camera.fov_y_deg`"),
            (
                "[camera]\nup = [0, 0, 0]",
                "`camera.up`: must not be the zero",
            ),
            ("[camera]\neye = [0, 0, 0]", "`camera.target`: must differ"),
            ("[camera]\neye = [0, 5, 0]", "`camera.up`: is parallel"),
            (
                "[[light]]\ndirection = [0, 0, 0]",
                "`light[0].direction`: must not be the zero",
            ),
            (
                "[[light]]\nposition = [1, 1, 1]\ndirection = [0, 1, 0]",
                "`light[0].direction`: a light has",
            ),
            ("[[light]]\nintensity = [1, -1, 1]", "`light[0].intensity`"),
            (
                "[[light]]\nattenuation = [1, -1, 0]",
                "`light[0].attenuation`",
            ),
            ("[[light]]\nattenuation = [0, 0, 0]", "must not all be 0"),
            (
                "[[light]]\n[[light]]\nbogus = 2",
                "`light[1].bogus`: unknown key",
            ),
            ("[[sphere]]\nradius = 0", "`sphere[0].radius`: must be > 0"),
            (
                "[[sphere]]\nmaterial = { shininess = -1 }",
                "`sphere[0].material.shininess`",
            ),
            (
                "[[sphere]]\nmaterial = { ks = [0, 0, 1.5] }",
                "`sphere[0].material.ks`",
            ),
            (
                "[[model]]\npath = \"no-such-file.obj\"",
                "`model[0].path`: cannot read",
            ),
            ("[[model]]\nscale = [1, 0, 1]", "`model[0].scale`"),
            ("[[model]]\ncrease_deg = 181", "`model[0].crease_deg`"),
            (
                "[[model]]\nfit = 1",
                "`model[0].fit`: expected true or false",
            ),
            ("width = 1e400", "invalid TOML"),
            (
                "[camera]\nnear = nan",
                "`camera.near`: must be a finite number",
            ),
            (
                "[camera]\nfar = inf",
                "`camera.far`: must be a finite number",
            ),
            ("[camera]\nfar = 1e39", "overflows a 32-bit float"),
            ("light = 3", "`light`: expected an array of tables"),
            (
                "width = 8\nwidth = 9",
                "scene.toml: line 2: invalid TOML: duplicate key: `width` is given twice",
            ),
            (
                "[model.material]\nka = [0, 0, 0]\n[[model]]\npath = \"m.obj\"",
                "line 3: invalid TOML: duplicate key: [[model]] follows a table or key of the same name",
            ),
            (
                "[camera]\nnear = 1\n[camera]\nfar = 9",
                "line 3: invalid TOML: duplicate key: the table [camera] is given twice",
            ),
            (
                "width = 99999999999999999999",
                "line 1: invalid TOML: `width`: the integer 99999999999999999999 does not fit in 64 bits",
            ),
            (
                "[camera]\nfov_y_deg = -99999999999999999999",
                "line 2: invalid TOML: `fov_y_deg`: the integer -99999999999999999999 does not fit",
            ),
        ];
        for (text, want) in cases {
            let got = err(text);
            assert!(got.starts_with("scene.toml:"), "{text:?} gave {got:?}");
            assert!(got.contains(want), "{text:?} gave {got:?}, wanted {want:?}");
            assert!(
                !got.contains('\n'),
                "{text:?} gave a multi-line message {got:?}"
            );
        }
    }
    /// SCENE.md's ranges hold for the numbers as written, not as rounded to
    /// f32; a nonzero number that underflows to 0, like one that overflows,
    /// is an error naming the key; pairs that must differ and differ only
    /// below f32 precision say so. Messages quote the number as written.
    #[test]
    fn unknown_keys_say_what_was_likely_meant_and_array_items_their_place() {
        let cases = [
            ("widht = 5", "`widht`: unknown key (did you mean `width`?)"),
            ("Shading = \"flat\"", "`Shading`: unknown key (did you mean `shading`?)"),
            ("lights = []", "`lights`: unknown key (did you mean `light`?)"),
            ("[camera]\nfov = 3", "`camera.fov`: unknown key (did you mean `fov_y_deg`?)"),
            ("[camera]\ntraget = [0, 0, 0]", "`camera.traget`: unknown key (did you mean `target`?)"),
            (
                "[[model]]\npath = \"m.obj\"\n[model.material]\nshinyness = 3",
                "`model[0].material.shinyness`: unknown key (did you mean `shininess`?)",
            ),
            ("bogus = 1", "`bogus`: unknown key"),
            (
                "[camera]\nwidth = 5",
                "`camera.width`: unknown key (a top-level key: put it before the first [table] header",
            ),
            ("[camera]\neye = [1, \"a\", 3]", "`camera.eye[1]`: expected a number, found a string"),
            ("[camera]\nup = [0, 1, true]", "`camera.up[2]`: expected a number, found a boolean"),
        ];
        for (text, want) in cases {
            let got = err(text);
            assert!(got.contains(want), "{text:?} gave {got:?}, wanted {want:?}");
        }
        // Nothing near enough, or two as near: no guess.
        assert!(err("xyz = 1").ends_with("`xyz`: unknown key"));
        assert_eq!(closest_key("abc", &["abd", "abe"]), None);
        assert_eq!(closest_key("ca", &["cull"]), None);
    }

    #[test]
    fn numbers_are_checked_as_written() {
        let cases = [
            (
                "[camera]\nnear = 1e-50",
                "`camera.near`: `1e-50` underflows a 32-bit float (rounds to 0)",
            ),
            (
                "[camera]\nnear = -1e-50",
                "`camera.near`: must be > 0, got -1e-50",
            ),
            (
                "[camera]\nfov_y_deg = 1e-46",
                "`camera.fov_y_deg`: `1e-46` underflows",
            ),
            (
                "[[sphere]]\nradius = 1e-46",
                "`sphere[0].radius`: `1e-46` underflows",
            ),
            (
                "[[model]]\nscale = [1e-46, 1, 1]",
                "`model[0].scale`: `1e-46` underflows",
            ),
            (
                "[camera]\nup = [0, 1e-46, 0]",
                "`camera.up`: `1e-46` underflows",
            ),
            (
                "[[light]]\ndirection = [0, 1e-46, 0]",
                "`light[0].direction`: `1e-46` underflows",
            ),
            (
                "[[light]]\nattenuation = [1e-46, 0, 0]",
                "`light[0].attenuation`: `1e-46` underflows",
            ),
            (
                "[[model]]\ncrease_deg = 180.000000001",
                "`model[0].crease_deg`: must be within [0, 180], got 180.000000001",
            ),
            (
                "background = [1.00000001, 0, 0]",
                "`background`: a colour must be within [0, 1], got [1.00000001, 0, 0]",
            ),
            (
                "[[sphere]]\nmaterial = { kd = [0, -1e-50, 0] }",
                "`sphere[0].material.kd`: a colour must be within [0, 1], got [0, -1e-50, 0]",
            ),
            (
                "ambient = [0, 0, -1e-300]",
                "`ambient`: must not be negative, got [0, 0, -1e-300]",
            ),
            (
                "[[light]]\nintensity = [-1e-50, 1, 1]",
                "`light[0].intensity`: must not be negative, got [-1e-50, 1, 1]",
            ),
            (
                "[[light]]\nattenuation = [1, -1e-50, 0]",
                "`light[0].attenuation`: coefficients must not be negative, got [1, -1e-50, 0]",
            ),
            (
                "[[sphere]]\nmaterial = { shininess = -1e-50 }",
                "`sphere[0].material.shininess`: must not be negative, got -1e-50",
            ),
            (
                "[camera]\nfov_y_deg = 179.99999999",
                "`camera.fov_y_deg`: must be within (0, 180), got 179.99999999, which is 180 \
                 at 32-bit float precision",
            ),
            (
                "[camera]\nnear = 1\nfar = 1.00000001",
                "`camera.far`: must be greater than near (1), got 1.00000001: the two are \
                 equal at 32-bit float precision",
            ),
            (
                "[camera]\nnear = 2\nfar = 1.5",
                "`camera.far`: must be greater than near (2), got 1.5",
            ),
            (
                "[camera]\nfar = 0.1000000001",
                "`camera.far`: must be greater than near (0.1), got 0.1000000001: the two",
            ),
            (
                "[camera]\neye = [0, 0, 1]\ntarget = [0, 0, 1.00000001]",
                "`camera.target`: must differ from eye, got [0, 0, 1.00000001] and eye \
                 [0, 0, 1]: the two are equal at 32-bit float precision",
            ),
            (
                "[camera]\nfar = 1e39",
                "`camera.far`: `1e39` overflows a 32-bit float",
            ),
        ];
        for (text, want) in cases {
            let got = err(text);
            assert!(
                got.starts_with("scene.toml: ") && got.contains(want),
                "{text:?} gave {got:?}, wanted {want:?}"
            );
        }
        // Subnormal f32 values are not 0, and the range ends are in range.
        let s = parse(
            "background = [1, 0, 0]\n[camera]\nnear = 1e-40\n[[sphere]]\nradius = 1e-45\n\
             [[light]]\nattenuation = [1e-45, 0, 0]",
        )
        .unwrap();
        assert!(s.camera.near > 0.0 && s.spheres[0].radius > 0.0);
        assert!(s.lights[0].attenuation[0] > 0.0);
    }

    /// `up` nearly parallel to the view direction has no hidden tolerance:
    /// 1e-6 (and a subnormal 1e-45) off the view axis gives a camera with
    /// finite matrices that renders; exactly parallel is an error, also where
    /// the normalised view direction would leave a rounding-noise right
    /// vector (the default eye with `up` along it).
    #[test]
    fn up_is_parallel_only_exactly() {
        for up in ["[0.000001, 1.0, 0.0]", "[1e-45, 1, 0]", "[0, 1, -1e-6]"] {
            let text = format!(
                "width = 16\nheight = 12\n[camera]\neye = [0, 5, 0]\nup = {up}\n[[sphere]]"
            );
            let scene = parse(&text).unwrap_or_else(|e| panic!("{up}: {e}"));
            scene.validate().unwrap();
            let view = crate::transform::view_from_world(&scene.camera);
            let clip = crate::transform::clip_from_world(&scene.camera, 16, 12);
            assert!(view.is_finite() && clip.is_finite(), "{up}");
            let loaded = crate::render::Loaded::new(scene).unwrap();
            let (frame, _) = crate::render::render(&loaded, &crate::render::Options::default());
            assert!(
                frame.rgb.iter().any(|&b| b != 0),
                "{up}: the sphere is drawn"
            );
        }
        for camera in [
            "eye = [0, 5, 0]",
            "eye = [0, 5, 0]\nup = [0, -3, 0]",
            "up = [2.2, 1.6, 3.8]",
            "up = [-4.4, -3.2, -7.6]",
            "eye = [1, 2, 3]\ntarget = [2, 4, 6]\nup = [-0.5, -1, -1.5]",
        ] {
            let got = err(&format!("[camera]\n{camera}"));
            assert!(
                got.contains("`camera.up`: is parallel to the view direction"),
                "{camera:?} gave {got:?}"
            );
        }
    }
}
