//! Explaining the lighting: SCENE.md "Lighting" (the Phong model,
//!
//! ```text
//! I = Ia*Ka + sum over lights of f_att(d) * Is * (Kd * max(0, N.L) + Ks * max(0, R.V)^n)
//! ```
//!
//! clamped to [0, 1], then `floor(255 * I + 0.5)`), term by term, at the P
//! and N of its table "Where P and N come from".
//!
//! Two views of the same numbers:
//! - [`explain_pixel`]: a [`PixelTrace`] of one pixel (every sample when
//!   supersampled): the winner, its depth, P, N, and for every light L, V,
//!   R, d, `f_att`, N.L, R.V, each term, the sum before and after clamping
//!   and the 8-bit value, which is the byte the renderer writes.
//! - [`term_images`]: one image per term over the whole frame (ambient,
//!   diffuse, specular, `f_att`, N.L, R.V, normals).
//!
//! Nothing here is a second copy of the equation: the renderer's own
//! [`sample_geometry_by_rows`] gives the winner, P and N of every sample (same
//! setup, coverage, depth test and interpolation as a render), and every
//! term comes from [`light_terms`], every sum from [`phong_from_eye`], the
//! functions the shaders call, at the same `P - eye` (the renderer lights
//! relative to the eye, see [`crate::light`]). Gouraud evaluates the
//! equation at the triangle's three vertices and interpolates with the
//! perspective-correct weights, which are the world-space barycentric
//! coordinates of the sample's surface point; the 8-bit value uses the
//! renderer's own interpolation of the clamped vertex colours (the same
//! bits as the image).

use std::fmt;
use std::path::{Path, PathBuf};

use glam::{DVec3, Vec3};

use crate::error::{Error, Result};
use crate::frame::Frame;
use crate::light::{
    box_mean, clamp01, eye_lights, light_terms, phong_from_eye, to_u8, view_vector, LightTerms,
    Terms,
};
use crate::raster::Grid;
use crate::render::{
    corner_from_eye, sample_geometry_by_rows, Loaded, SampleGeometry, Surface, World,
};
use crate::scene::{Light, LightKind, Material, Scene, Shading};

/// The equation evaluated at one point: the contract's quantities, each
/// light's terms from [`light_terms`] and the sum from [`phong_from_eye`].
#[derive(Debug, Clone, PartialEq)]
pub struct PointTerms {
    /// Where the equation is evaluated, in world space (for showing).
    pub p: Vec3,
    /// The same point as the renderer lights it: `P - eye`.
    pub p_from_eye: DVec3,
    /// The unit normal (after the two-sided negation).
    pub n: Vec3,
    /// `V = normalize(eye - P)`.
    pub v: Vec3,
    /// Ka, Kd, Ks, n.
    pub material: Material,
    /// `Ia * Ka`.
    pub ambient: Vec3,
    /// One entry per light, in scene order.
    pub lights: Vec<LightTerms>,
    /// `I` before clamping.
    pub sum: Vec3,
    /// `I` clamped to [0, 1].
    pub clamped: Vec3,
}

impl PointTerms {
    /// The equation of `scene` at world point `p` with unit normal `n`: at
    /// `p - eye` formed in f64, as the renderer lights a flat face.
    pub fn at(scene: &Scene, p: Vec3, n: Vec3, material: Material) -> PointTerms {
        let p_from_eye = p.as_dvec3() - scene.camera.eye.as_dvec3();
        PointTerms::from_eye(scene, p, p_from_eye, n, material)
    }

    /// The equation of `scene` at `p_from_eye = P - eye` (shown as the
    /// world point `p`) with unit normal `n`: the renderer's numbers.
    pub fn from_eye(
        scene: &Scene,
        p: Vec3,
        p_from_eye: DVec3,
        n: Vec3,
        material: Material,
    ) -> PointTerms {
        let eye_lights = eye_lights(&scene.lights, scene.camera.eye.as_dvec3());
        // The same V as `phong_from_eye` computes.
        let v = view_vector(p_from_eye);
        let lights = eye_lights
            .iter()
            .map(|light| light_terms(light, p_from_eye, n, v, &material, Terms::ALL))
            .collect();
        let sum = phong_from_eye(
            p_from_eye,
            n,
            &material,
            scene.ambient,
            &eye_lights,
            Terms::ALL,
        );
        PointTerms {
            p,
            p_from_eye,
            n,
            v,
            material,
            ambient: scene.ambient * material.ka,
            lights,
            sum,
            clamped: clamp01(sum),
        }
    }

    /// Whether clamping changed `I` in some channel.
    pub fn was_clamped(&self) -> bool {
        self.sum != self.clamped
    }
}

/// One vertex of a gouraud triangle.
#[derive(Debug, Clone, PartialEq)]
pub struct VertexTerms {
    /// Index into the model's corner arrays.
    pub corner: u32,
    /// Its perspective-correct weight at the sample.
    pub weight: f32,
    /// The equation at the vertex (its position and vertex normal).
    pub terms: PointTerms,
}

/// Gouraud at one sample: the equation at the three vertices, clamped, then
/// interpolated.
#[derive(Debug, Clone, PartialEq)]
pub struct GouraudTerms {
    /// The triangle's vertices, in its corner order.
    pub vertices: [VertexTerms; 3],
    /// `sum w_i * clamp(I_i)` with the weights above.
    pub interpolated: Vec3,
    /// The renderer's value: the same clamped vertex colours through its
    /// screen planes (equal to `interpolated` up to float rounding).
    pub renderer: Vec3,
}

/// How the equation was evaluated for a sample.
#[derive(Debug, Clone, PartialEq)]
pub enum Lighting {
    /// Once, at the sample's P and N (flat, faceted, phong, spheres).
    AtPoint(PointTerms),
    /// At the triangle's vertices, interpolated (gouraud).
    Gouraud(Box<GouraudTerms>),
}

/// A surface that won a sample, and its lighting.
#[derive(Debug, Clone, PartialEq)]
pub struct SurfaceTrace {
    /// Winner, depth, P, N, material, triangle, as the renderer has them.
    pub geometry: SampleGeometry,
    /// The equation's terms.
    pub lighting: Lighting,
}

/// One sample of the pixel.
#[derive(Debug, Clone, PartialEq)]
pub struct SampleTrace {
    /// Sample position, pixels.
    pub px: f32,
    /// Sample position, pixels.
    pub py: f32,
    /// What won it (`None`: the background shows).
    pub surface: Option<SurfaceTrace>,
    /// The value the renderer gives the sample before the final clamp (the
    /// background colour where nothing won).
    pub value: Vec3,
    /// `value` clamped to [0, 1].
    pub clamped: Vec3,
}

/// The trace of one pixel: what [`fmt::Display`] prints for
/// `scanline explain`, and the numbers for a caller (the preview window).
#[derive(Debug, Clone, PartialEq)]
pub struct PixelTrace {
    /// Column.
    pub x: u32,
    /// Row, 0 on top.
    pub y: u32,
    /// Image size.
    pub width: u32,
    /// Image size.
    pub height: u32,
    /// Samples a pixel side.
    pub samples: u32,
    /// The shading mode.
    pub shading: Shading,
    /// The scene file (or model).
    pub source: PathBuf,
    /// The eye.
    pub eye: Vec3,
    /// `Ia`.
    pub ambient: Vec3,
    /// The scene's lights.
    pub lights: Vec<Light>,
    /// Each model's file, for naming the winner.
    pub model_paths: Vec<PathBuf>,
    /// Each sphere's centre and radius.
    pub spheres: Vec<(Vec3, f32)>,
    /// Every sample, row by row.
    pub sample_traces: Vec<SampleTrace>,
    /// The summed intensity: the mean over the samples of `I` before
    /// clamping (the background colour for a background sample).
    pub sum: Vec3,
    /// The mean of the clamped sample intensities (what is rounded).
    pub intensity: Vec3,
    /// `floor(255 * intensity + 0.5)`: the pixel of the rendered image.
    pub rgb: [u8; 3],
}

/// `--pixel X,Y` as typed: two non-negative integers and a comma.
pub fn parse_pixel(s: &str) -> std::result::Result<(u32, u32), String> {
    let (x, y) = s
        .split_once(',')
        .ok_or_else(|| format!("expected X,Y (two pixel coordinates), got `{s}`"))?;
    let coord = |t: &str| {
        t.trim()
            .parse::<u32>()
            .map_err(|_| format!("expected X,Y (two non-negative integers), got `{s}`"))
    };
    Ok((coord(x)?, coord(y)?))
}

/// gouraud and phong read vertex normals, which `world` must have.
fn check_world(scene: &Scene, world: &World) -> Result<()> {
    if World::needs_vertex_normals(scene.shading) && !world.vertex_normals {
        return Err(Error::Flag {
            flag: "--shading".into(),
            message: format!(
                "{} shading needs a world with vertex normals (World::new(loaded, true))",
                scene.shading.name()
            ),
        });
    }
    Ok(())
}

/// Perspective-correct interpolation weights at point `q` of the triangle
/// `t`: `q`'s barycentric coordinates in the triangle's plane (in f64; they
/// sum to 1). Any frame will do as long as `q` and `t` share it (explain
/// uses the renderer's, relative to the eye).
pub fn perspective_weights(q: Vec3, t: [Vec3; 3]) -> [f32; 3] {
    let [a, b, c] = t.map(Vec3::as_dvec3);
    let q = q.as_dvec3();
    let (e1, e2, e) = (b - a, c - a, q - a);
    let (d11, d12, d22) = (e1.dot(e1), e1.dot(e2), e2.dot(e2));
    let (d1, d2) = (e.dot(e1), e.dot(e2));
    let det = d11 * d22 - d12 * d12;
    if det == 0.0 {
        return [1.0, 0.0, 0.0];
    }
    let w1 = (d22 * d1 - d12 * d2) / det;
    let w2 = (d11 * d2 - d12 * d1) / det;
    #[allow(clippy::cast_possible_truncation)]
    let w = [(1.0 - w1 - w2) as f32, w1 as f32, w2 as f32];
    w
}

/// The lighting of one sample won by a surface.
fn lighting(scene: &Scene, world: &World, g: &SampleGeometry) -> Result<Lighting> {
    let corners = match (scene.shading, g.corners) {
        (Shading::Gouraud, Some(c)) => c,
        _ => {
            return Ok(Lighting::AtPoint(PointTerms::from_eye(
                scene,
                g.p,
                g.p_from_eye,
                g.n,
                g.material,
            )))
        }
    };
    let (m, corners) = corners;
    let missing = || Error::Flag {
        flag: "--shading".into(),
        message: "gouraud shading needs the world's vertex normals".into(),
    };
    let model = world.models.get(m as usize).ok_or_else(missing)?;
    let eye = scene.camera.eye.as_dvec3();
    let mut positions = [Vec3::ZERO; 3];
    let mut from_eye = [DVec3::ZERO; 3];
    let mut normals = [Vec3::ZERO; 3];
    for k in 0..3 {
        let c = corners[k] as usize;
        positions[k] = *model.corner_positions.get(c).ok_or_else(missing)?;
        if c >= model.corner_vertex.len() {
            return Err(missing());
        }
        // The renderer lights a gouraud vertex at its P - eye.
        from_eye[k] = corner_from_eye(model, c, eye);
        let n = *model.corner_normals.get(c).ok_or_else(missing)?;
        // Two-sided lighting: a back-facing triangle's normals negated.
        normals[k] = if g.back { -n } else { n };
    }
    let weights = perspective_weights(g.surface_from_eye, from_eye.map(DVec3::as_vec3));
    let vertices = [0, 1, 2].map(|k| VertexTerms {
        corner: corners[k],
        weight: weights[k],
        terms: PointTerms::from_eye(scene, positions[k], from_eye[k], normals[k], g.material),
    });
    let interpolated = vertices
        .iter()
        .map(|v| v.weight * v.terms.clamped)
        .fold(Vec3::ZERO, |acc, x| acc + x);
    Ok(Lighting::Gouraud(Box::new(GouraudTerms {
        renderer: g.gouraud.unwrap_or(interpolated),
        vertices,
        interpolated,
    })))
}

/// The trace of one sample.
fn trace_sample(
    scene: &Scene,
    world: &World,
    px: f32,
    py: f32,
    g: Option<SampleGeometry>,
) -> Result<SampleTrace> {
    let (surface, value) = match g {
        None => (None, scene.background),
        Some(g) => {
            let lighting = lighting(scene, world, &g)?;
            let value = match &lighting {
                Lighting::AtPoint(t) => t.sum,
                Lighting::Gouraud(t) => t.renderer,
            };
            (
                Some(SurfaceTrace {
                    geometry: g,
                    lighting,
                }),
                value,
            )
        }
    };
    Ok(SampleTrace {
        px,
        py,
        surface,
        value,
        clamped: clamp01(value),
    })
}

/// The grid indices of pixel (x, y)'s samples, row by row, with their
/// positions in pixels.
fn pixel_samples(grid: &Grid, x: u32, y: u32) -> Vec<(usize, f32, f32)> {
    let s = i64::from(grid.samples);
    let mut out = Vec::with_capacity(usize::try_from(s * s).unwrap_or(1));
    for b in 0..s {
        let r = i64::from(y) * s + b;
        for a in 0..s {
            let c = i64::from(x) * s + a;
            let idx = usize::try_from(r * grid.cols + c).unwrap_or(usize::MAX);
            out.push((idx, grid.coord(c), grid.coord(r)));
        }
    }
    out
}

/// The box filter exactly as the renderer resolves a pixel: the clamped
/// samples summed in row order in f64, then [`box_mean`].
fn pixel_mean(samples: u32, values: impl Iterator<Item = Vec3>) -> Vec3 {
    let sum = values.fold(DVec3::ZERO, |acc, v| acc + v.as_dvec3());
    box_mean(sum, samples * samples)
}

/// The geometry of sample `idx` (of the whole grid) in `row`, the samples
/// of pixel row `y` that [`sample_geometry_by_rows`] gives.
fn in_row(
    grid: &Grid,
    y: u32,
    row: &[Option<SampleGeometry>],
    idx: usize,
) -> Option<SampleGeometry> {
    let first = i64::from(y) * i64::from(grid.samples) * grid.cols;
    let k = usize::try_from(first)
        .ok()
        .and_then(|f| idx.checked_sub(f))?;
    row.get(k).copied().flatten()
}

/// Explains pixel (x, y) of `scene` (`world` placed from it, with vertex
/// normals for gouraud and phong): every sample's winner and terms, and the
/// pixel's value, equal to that pixel of [`crate::render::render_world`].
pub fn explain_pixel(scene: &Scene, world: &World, x: u32, y: u32) -> Result<PixelTrace> {
    if x >= scene.width || y >= scene.height {
        return Err(Error::Flag {
            flag: "--pixel".into(),
            message: format!(
                "{x},{y} is outside the {}x{} image (x must be below {}, y below {})",
                scene.width, scene.height, scene.width, scene.height
            ),
        });
    }
    check_world(scene, world)?;
    let grid = Grid::new(scene.width, scene.height, scene.samples);
    // The geometry of the pixel's row of samples only.
    let mut sample_traces = Vec::new();
    sample_geometry_by_rows(scene, world, y..y + 1, |_, row| {
        for (idx, px, py) in pixel_samples(&grid, x, y) {
            let g = in_row(&grid, y, row, idx);
            sample_traces.push(trace_sample(scene, world, px, py, g)?);
        }
        Ok(())
    })?;
    let sum = pixel_mean(scene.samples, sample_traces.iter().map(|t| t.value));
    let intensity = pixel_mean(scene.samples, sample_traces.iter().map(|t| t.clamped));
    Ok(PixelTrace {
        x,
        y,
        width: scene.width,
        height: scene.height,
        samples: scene.samples,
        shading: scene.shading,
        source: scene.source.clone(),
        eye: scene.camera.eye,
        ambient: scene.ambient,
        lights: scene.lights.clone(),
        model_paths: scene.models.iter().map(|m| m.path.clone()).collect(),
        spheres: scene.spheres.iter().map(|s| (s.center, s.radius)).collect(),
        sample_traces,
        sum,
        intensity,
        rgb: [to_u8(intensity.x), to_u8(intensity.y), to_u8(intensity.z)],
    })
}

// ---------------------------------------------------------------------
// The text of a trace.

/// A number with four decimals (`0.0000`, never `-0.0000`).
struct S(f32);

impl fmt::Display for S {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let text = format!("{:.4}", self.0);
        match text.strip_prefix('-') {
            Some(rest) if rest.bytes().all(|b| b == b'0' || b == b'.') => f.write_str(rest),
            _ => f.write_str(&text),
        }
    }
}

/// A vector with four decimals.
struct V(Vec3);

impl fmt::Display for V {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "({}, {}, {})", S(self.0.x), S(self.0.y), S(self.0.z))
    }
}

/// A file's name without its folder.
fn file_name(p: &Path) -> String {
    p.file_name().map_or_else(
        || p.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    )
}

impl PixelTrace {
    fn write_light(&self, f: &mut fmt::Formatter<'_>, k: usize, light: &Light) -> fmt::Result {
        match light.kind {
            LightKind::Point(pos) => {
                let [c0, c1, c2] = light.attenuation;
                writeln!(
                    f,
                    "light {k}: point at {}, Is = {}, c0 c1 c2 = {} {} {}",
                    V(pos),
                    V(light.intensity),
                    S(c0),
                    S(c1),
                    S(c2)
                )
            }
            LightKind::Directional(dir) => writeln!(
                f,
                "light {k}: directional along {}, Is = {}, f_att = 1",
                V(dir),
                V(light.intensity)
            ),
        }
    }

    /// The block of one evaluation of the equation, indented by `pad`;
    /// `at` names the point (`P`, or `P0` for a gouraud vertex).
    fn write_terms(
        &self,
        f: &mut fmt::Formatter<'_>,
        t: &PointTerms,
        pad: &str,
        at: &str,
    ) -> fmt::Result {
        let m = &t.material;
        writeln!(f, "{pad}V = normalize(eye - {at}) = {}", V(t.v))?;
        writeln!(
            f,
            "{pad}Ka = {}  Kd = {}  Ks = {}  n = {}",
            V(m.ka),
            V(m.kd),
            V(m.ks),
            S(m.shininess)
        )?;
        writeln!(
            f,
            "{pad}ambient   Ia*Ka = {} * {} = {}",
            V(self.ambient),
            V(m.ka),
            V(t.ambient)
        )?;
        for (k, (light, lt)) in self.lights.iter().zip(&t.lights).enumerate() {
            writeln!(f, "{pad}light {k}:")?;
            if lt.l == Vec3::ZERO {
                writeln!(
                    f,
                    "{pad}  L = 0: the light is at {at}, so it adds no diffuse or specular"
                )?;
            } else if matches!(light.kind, LightKind::Directional(_)) {
                writeln!(f, "{pad}  L = -normalize(direction) = {}", V(lt.l))?;
            } else {
                writeln!(f, "{pad}  L = normalize(light - {at}) = {}", V(lt.l))?;
            }
            match light.kind {
                LightKind::Point(_) => {
                    let [c0, c1, c2] = light.attenuation;
                    let d = lt.d;
                    let denom = c0 + c1 * d + c2 * d * d;
                    writeln!(
                        f,
                        "{pad}  d = |light - {at}| = {}   c0 + c1*d + c2*d^2 = {}   f_att = min(1, 1/{}) = {}",
                        S(d),
                        S(denom),
                        S(denom),
                        S(lt.f_att)
                    )?;
                }
                LightKind::Directional(_) => {
                    writeln!(f, "{pad}  d = infinite (directional)   f_att = 1")?;
                }
            }
            let nl = lt.n_dot_l.max(0.0);
            writeln!(
                f,
                "{pad}  N.L = {}   max(0, N.L) = {}",
                S(lt.n_dot_l),
                S(nl)
            )?;
            writeln!(f, "{pad}  R = 2 (N.L) N - L = {}", V(lt.r))?;
            let rv = lt.r_dot_v.max(0.0);
            let rv_n = rv.powf(m.shininess);
            writeln!(
                f,
                "{pad}  R.V = {}   max(0, R.V)^n = {}^{} = {}",
                S(lt.r_dot_v),
                S(rv),
                S(m.shininess),
                S(rv_n)
            )?;
            writeln!(
                f,
                "{pad}  diffuse   f_att*Is*Kd*max(0, N.L)   = {} * {} * {} * {} = {}",
                S(lt.f_att),
                V(light.intensity),
                V(m.kd),
                S(nl),
                V(lt.diffuse)
            )?;
            if lt.n_dot_l > 0.0 {
                writeln!(
                    f,
                    "{pad}  specular  f_att*Is*Ks*max(0, R.V)^n = {} * {} * {} * {} = {}",
                    S(lt.f_att),
                    V(light.intensity),
                    V(m.ks),
                    S(rv_n),
                    V(lt.specular)
                )?;
            } else {
                writeln!(
                    f,
                    "{pad}  specular  = {} (N.L <= 0: the light is behind the surface)",
                    V(lt.specular)
                )?;
            }
        }
        let i = if at == "P" {
            "I".to_string()
        } else {
            format!("I{}", at.trim_start_matches('P'))
        };
        let sum_label = format!("{i} = ambient + sum of diffuse + specular");
        let clamp_label = format!("{i} clamped to [0, 1]");
        writeln!(f, "{pad}{sum_label} = {}   (before clamping)", V(t.sum))?;
        writeln!(
            f,
            "{pad}{clamp_label:width$} = {}",
            V(t.clamped),
            width = sum_label.len()
        )
    }

    fn write_sample(&self, f: &mut fmt::Formatter<'_>, k: usize, s: &SampleTrace) -> fmt::Result {
        let count = self.sample_traces.len();
        if count == 1 {
            writeln!(f, "sample at ({}, {})", S(s.px), S(s.py))?;
        } else {
            writeln!(
                f,
                "sample {} of {count} at ({}, {})",
                k + 1,
                S(s.px),
                S(s.py)
            )?;
        }
        let Some(st) = &s.surface else {
            writeln!(f, "  won by: nothing, the background shows")?;
            writeln!(f, "  I = background = {}", V(s.value))?;
            return writeln!(f, "  I clamped to [0, 1] = {}", V(s.clamped));
        };
        let g = &st.geometry;
        match g.surface {
            Surface::Face(id) => {
                let name = self
                    .model_paths
                    .get(id.model as usize)
                    .map_or_else(String::new, |p| format!(" ({})", file_name(p)));
                let corners = g.corners.map_or_else(String::new, |(_, c)| {
                    format!(", triangle of corners {} {} {}", c[0], c[1], c[2])
                });
                writeln!(
                    f,
                    "  won by: model {}{name}, face {}{corners}, {}",
                    id.model,
                    id.face,
                    if g.back {
                        "its back (clockwise on screen: lit with the normals negated)"
                    } else {
                        "its front (counter-clockwise on screen)"
                    }
                )?;
            }
            Surface::Sphere(k) => {
                let (c, r) = self
                    .spheres
                    .get(k as usize)
                    .copied()
                    .unwrap_or((Vec3::ZERO, 0.0));
                writeln!(
                    f,
                    "  won by: sphere {k} (centre {}, radius {}), {}",
                    V(c),
                    S(r),
                    if g.back {
                        "the inside (N negated)"
                    } else {
                        "the outside"
                    }
                )?;
            }
            Surface::Background => writeln!(f, "  won by: nothing")?,
        }
        writeln!(
            f,
            "  depth w = {}   (view depth, the nearest surface wins)",
            S(g.depth)
        )?;
        let sphere = matches!(g.surface, Surface::Sphere(_));
        let (p_how, n_how) = match (sphere, self.shading) {
            (true, _) => ("the ray's hit", "P - centre, normalised"),
            (false, Shading::Flat) => ("the face's centroid", "the face normal"),
            (false, Shading::Faceted) => ("the surface point", "the face normal"),
            (false, Shading::Phong) => (
                "the surface point",
                "vertex normals interpolated, renormalised",
            ),
            (false, Shading::Gouraud) => (
                "the surface point (not lit: gouraud lights the vertices)",
                "vertex normals interpolated (not lit)",
            ),
        };
        writeln!(f, "  P = {}   {p_how}", V(g.p))?;
        writeln!(f, "  N = {}   {n_how}", V(g.n))?;
        match &st.lighting {
            Lighting::AtPoint(t) => self.write_terms(f, t, "  ", "P")?,
            Lighting::Gouraud(gt) => {
                writeln!(
                    f,
                    "  gouraud: the equation at the triangle's 3 vertices, clamped, then interpolated"
                )?;
                for (k, v) in gt.vertices.iter().enumerate() {
                    writeln!(
                        f,
                        "  vertex {k} (corner {}): weight w{k} = {}",
                        v.corner,
                        S(v.weight)
                    )?;
                    writeln!(f, "    P{k} = {}", V(v.terms.p))?;
                    writeln!(f, "    N{k} = {}   its vertex normal", V(v.terms.n))?;
                    self.write_terms(f, &v.terms, "    ", &format!("P{k}"))?;
                }
                let w = gt.vertices.each_ref().map(|v| v.weight);
                writeln!(
                    f,
                    "  weights (perspective-correct: the world barycentrics of P): {} + {} + {} = {}",
                    S(w[0]),
                    S(w[1]),
                    S(w[2]),
                    S(w[0] + w[1] + w[2])
                )?;
                writeln!(
                    f,
                    "  I = w0*I0' + w1*I1' + w2*I2' (I' the clamped vertex values) = {}",
                    V(gt.interpolated)
                )?;
                writeln!(
                    f,
                    "  the renderer's interpolation of them (screen planes)        = {}",
                    V(gt.renderer)
                )?;
            }
        }
        Ok(())
    }
}

impl fmt::Display for PixelTrace {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let n = self.samples * self.samples;
        writeln!(
            f,
            "pixel ({}, {}) of {}: {}x{}, {} shading, {n} sample{} a pixel",
            self.x,
            self.y,
            crate::error::shown(&self.source),
            self.width,
            self.height,
            self.shading.name(),
            if n == 1 { "" } else { "s" }
        )?;
        writeln!(f)?;
        writeln!(f, "The lecture's equation, per RGB channel:")?;
        writeln!(
            f,
            "  I = Ia*Ka + sum over lights of f_att * Is * (Kd * max(0, N.L) + Ks * max(0, R.V)^n)"
        )?;
        writeln!(
            f,
            "  L = normalize(light - P)   V = normalize(eye - P)   R = 2 (N.L) N - L   d = |light - P|"
        )?;
        writeln!(
            f,
            "  f_att = min(1, 1 / (c0 + c1*d + c2*d^2)); no specular where N.L <= 0"
        )?;
        writeln!(f)?;
        writeln!(f, "eye = {}   Ia = {}", V(self.eye), V(self.ambient))?;
        if self.lights.is_empty() {
            writeln!(f, "no lights: ambient only")?;
        }
        for (k, light) in self.lights.iter().enumerate() {
            self.write_light(f, k, light)?;
        }
        for (k, s) in self.sample_traces.iter().enumerate() {
            writeln!(f)?;
            self.write_sample(f, k, s)?;
        }
        writeln!(f)?;
        if n == 1 {
            writeln!(f, "pixel: I = {}", V(self.intensity))?;
        } else {
            writeln!(
                f,
                "pixel: the mean of the {n} clamped samples I = {}   (of the unclamped: {})",
                V(self.intensity),
                V(self.sum)
            )?;
        }
        writeln!(
            f,
            "8-bit: floor(255*I + 0.5) = floor({} + 0.5) = ({}, {}, {})",
            V(255.0 * self.intensity),
            self.rgb[0],
            self.rgb[1],
            self.rgb[2]
        )
    }
}

// ---------------------------------------------------------------------
// Term images.

/// One image of [`term_images`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Term {
    /// `Ia * Ka`, as colour.
    Ambient,
    /// `f_att * Is * Kd * max(0, N.L)`, as colour.
    Diffuse,
    /// `f_att * Is * Ks * max(0, R.V)^n`, as colour.
    Specular,
    /// `f_att`, a grey ramp (black 0, white 1).
    FAtt,
    /// `N.L`: grey for [0, 1], red for [-1, 0).
    NDotL,
    /// `R.V`: grey for [0, 1], red for [-1, 0).
    RDotV,
    /// `(N + 1) / 2` as RGB.
    Normals,
}

impl Term {
    /// Every term, in the order of the equation.
    pub const ALL: [Term; 7] = [
        Term::Ambient,
        Term::Diffuse,
        Term::Specular,
        Term::FAtt,
        Term::NDotL,
        Term::RDotV,
        Term::Normals,
    ];

    /// The term's name in file names.
    pub fn name(self) -> &'static str {
        match self {
            Term::Ambient => "ambient",
            Term::Diffuse => "diffuse",
            Term::Specular => "specular",
            Term::FAtt => "f_att",
            Term::NDotL => "n_dot_l",
            Term::RDotV => "r_dot_v",
            Term::Normals => "normals",
        }
    }
}

/// The per-light values of one sample (at a point, or interpolated).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct TermValues {
    ambient: Vec3,
    diffuse: Vec3,
    specular: Vec3,
    f_att: f32,
    n_dot_l: f32,
    r_dot_v: f32,
    normal: Vec3,
    clamped: bool,
}

impl TermValues {
    /// The values of `t`: diffuse and specular of light `sum_of` or of all
    /// lights, the factors of light `factors_of`.
    fn of(t: &PointTerms, sum_of: Option<usize>, factors_of: Option<usize>) -> TermValues {
        let chosen = t
            .lights
            .iter()
            .enumerate()
            .filter(|(k, _)| sum_of.is_none_or(|s| s == *k));
        let (diffuse, specular) = chosen.fold((Vec3::ZERO, Vec3::ZERO), |(d, s), (_, lt)| {
            (d + lt.diffuse, s + lt.specular)
        });
        let factors = factors_of.and_then(|k| t.lights.get(k));
        TermValues {
            ambient: t.ambient,
            diffuse,
            specular,
            f_att: factors.map_or(0.0, |lt| lt.f_att),
            n_dot_l: factors.map_or(0.0, |lt| lt.n_dot_l),
            r_dot_v: factors.map_or(0.0, |lt| lt.r_dot_v),
            normal: t.n,
            clamped: t.was_clamped(),
        }
    }

    /// The colour of term `term` (`None`: black).
    fn colour(&self, term: Term) -> Vec3 {
        let signed = |x: f32| {
            if x >= 0.0 {
                Vec3::splat(x.min(1.0))
            } else {
                Vec3::new((-x).min(1.0), 0.0, 0.0)
            }
        };
        match term {
            Term::Ambient => clamp01(self.ambient),
            Term::Diffuse => clamp01(self.diffuse),
            Term::Specular => clamp01(self.specular),
            Term::FAtt => clamp01(Vec3::splat(self.f_att)),
            Term::NDotL => signed(self.n_dot_l),
            Term::RDotV => signed(self.r_dot_v),
            Term::Normals => clamp01((self.normal + Vec3::ONE) * 0.5),
        }
    }
}

/// The per-term values of a sample.
fn sample_values(
    scene: &Scene,
    world: &World,
    g: &SampleGeometry,
    sum_of: Option<usize>,
    factors_of: Option<usize>,
) -> Result<TermValues> {
    Ok(match lighting(scene, world, g)? {
        Lighting::AtPoint(t) => TermValues::of(&t, sum_of, factors_of),
        Lighting::Gouraud(gt) => {
            // Every term interpolated with the vertex weights, so the
            // interpolated terms add up to the interpolated sum.
            let mut out = TermValues {
                normal: g.n,
                ..TermValues::default()
            };
            for v in &gt.vertices {
                let t = TermValues::of(&v.terms, sum_of, factors_of);
                let w = v.weight;
                out.ambient += w * t.ambient;
                out.diffuse += w * t.diffuse;
                out.specular += w * t.specular;
                out.f_att += w * t.f_att;
                out.n_dot_l += w * t.n_dot_l;
                out.r_dot_v += w * t.r_dot_v;
                out.clamped |= t.clamped;
            }
            out
        }
    })
}

/// The term images of a frame, and the per-pixel values they show.
#[derive(Debug, Clone)]
pub struct TermImages {
    /// Image size.
    pub width: u32,
    /// Image size.
    pub height: u32,
    /// The light whose diffuse and specular are shown (`None`: the sum
    /// over all lights).
    pub summed_light: Option<usize>,
    /// The light whose `f_att`, N.L and R.V are shown (`None`: the scene
    /// has no lights, and those images are not made).
    pub factor_light: Option<usize>,
    /// Per pixel (row-major), the mean over its samples of `Ia*Ka`, before
    /// clamping; a background sample counts 0. Likewise the next fields.
    pub ambient: Vec<Vec3>,
    /// Mean diffuse term.
    pub diffuse: Vec<Vec3>,
    /// Mean specular term.
    pub specular: Vec<Vec3>,
    /// Mean attenuation factor.
    pub f_att: Vec<f32>,
    /// Mean N.L.
    pub n_dot_l: Vec<f32>,
    /// Mean R.V.
    pub r_dot_v: Vec<f32>,
    /// Samples of the pixel won by a surface.
    pub covered: Vec<u32>,
    /// Whether clamping changed some covered sample's `I` (for gouraud: a
    /// vertex's `I`), so that the terms need not add up to the image.
    pub clamped: Vec<bool>,
    /// The images, each with its file-name label (e.g.
    /// `diffuse.all-lights`, `n_dot_l.light0`, `normals`).
    pub images: Vec<(Term, String, Frame)>,
}

/// `--light K` checked against the scene.
pub fn check_light(scene: &Scene, light: Option<usize>) -> Result<()> {
    match light {
        Some(k) if k >= scene.lights.len() => Err(Error::Flag {
            flag: "--light".into(),
            message: format!(
                "light {k} does not exist: the scene has {} light{} (0-based)",
                scene.lights.len(),
                if scene.lights.len() == 1 { "" } else { "s" }
            ),
        }),
        _ => Ok(()),
    }
}

/// The term images of `scene` (`world` placed from it). With `light =
/// Some(k)` the diffuse, specular, `f_att`, N.L and R.V images show light
/// `k`; with `None`, diffuse and specular are summed over all lights (so
/// ambient + diffuse + specular is `I`) and the factors show light 0.
/// Each pixel is the box filter of its samples, background black.
pub fn term_images(scene: &Scene, world: &World, light: Option<usize>) -> Result<TermImages> {
    check_light(scene, light)?;
    check_world(scene, world)?;
    let factor_light = light.or_else(|| (!scene.lights.is_empty()).then_some(0));
    let grid = Grid::new(scene.width, scene.height, scene.samples);
    let pixels = scene.width as usize * scene.height as usize;
    let terms: Vec<Term> = Term::ALL
        .into_iter()
        .filter(|t| factor_light.is_some() || !matches!(t, Term::FAtt | Term::NDotL | Term::RDotV))
        .collect();
    let mut out = TermImages {
        width: scene.width,
        height: scene.height,
        summed_light: light,
        factor_light,
        ambient: Vec::with_capacity(pixels),
        diffuse: Vec::with_capacity(pixels),
        specular: Vec::with_capacity(pixels),
        f_att: Vec::with_capacity(pixels),
        n_dot_l: Vec::with_capacity(pixels),
        r_dot_v: Vec::with_capacity(pixels),
        covered: Vec::with_capacity(pixels),
        clamped: Vec::with_capacity(pixels),
        images: Vec::new(),
    };
    let mut frames: Vec<Frame> = terms
        .iter()
        .map(|_| Frame::new(scene.width, scene.height))
        .collect();
    let mut values = Vec::new();
    // A row of pixels' geometry at a time (a whole frame's would be about
    // 170 bytes a sample).
    sample_geometry_by_rows(scene, world, 0..scene.height, |y, row| {
        for x in 0..scene.width {
            // The samples' values, row by row (None: background).
            values.clear();
            for (idx, _, _) in pixel_samples(&grid, x, y) {
                values.push(match in_row(&grid, y, row, idx) {
                    None => None,
                    Some(g) => Some(sample_values(scene, world, &g, light, factor_light)?),
                });
            }
            let mean = |f: &dyn Fn(&TermValues) -> Vec3| {
                pixel_mean(
                    scene.samples,
                    values.iter().map(|v| v.as_ref().map_or(Vec3::ZERO, f)),
                )
            };
            out.ambient.push(mean(&|v| v.ambient));
            out.diffuse.push(mean(&|v| v.diffuse));
            out.specular.push(mean(&|v| v.specular));
            out.f_att.push(mean(&|v| Vec3::splat(v.f_att)).x);
            out.n_dot_l.push(mean(&|v| Vec3::splat(v.n_dot_l)).x);
            out.r_dot_v.push(mean(&|v| Vec3::splat(v.r_dot_v)).x);
            let covered = values.iter().filter(|v| v.is_some()).count();
            out.covered.push(u32::try_from(covered).unwrap_or(u32::MAX));
            out.clamped.push(values.iter().flatten().any(|v| v.clamped));
            let o = (y as usize * scene.width as usize + x as usize) * 3;
            for (term, frame) in terms.iter().zip(&mut frames) {
                let c = mean(&|v| v.colour(*term));
                frame.rgb[o..o + 3].copy_from_slice(&[to_u8(c.x), to_u8(c.y), to_u8(c.z)]);
            }
        }
        Ok(())
    })?;
    let which =
        |k: Option<usize>| k.map_or_else(|| "all-lights".to_string(), |k| format!("light{k}"));
    out.images = terms
        .into_iter()
        .zip(frames)
        .map(|(term, frame)| {
            let label = match term {
                Term::Ambient | Term::Normals => term.name().to_string(),
                Term::Diffuse | Term::Specular => format!("{}.{}", term.name(), which(light)),
                Term::FAtt | Term::NDotL | Term::RDotV => {
                    format!("{}.{}", term.name(), which(factor_light))
                }
            };
            (term, label, frame)
        })
        .collect();
    Ok(out)
}

impl TermImages {
    /// Writes every image as `DIR/<stem>.term-<label>.png` (creating
    /// `dir`), returning the paths in the order of the equation.
    pub fn write(&self, dir: &Path, stem: &str) -> Result<Vec<PathBuf>> {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, &e))?;
        self.images
            .iter()
            .map(|(_, label, frame)| {
                let path = dir.join(format!("{stem}.term-{label}.png"));
                crate::output::write_png(frame, &path)?;
                Ok(path)
            })
            .collect()
    }
}

/// `scanline render --terms DIR [--light K]`: the term images of a loaded
/// scene, named after the image `output` (`<stem>.term-<label>.png`).
pub fn write_term_images(
    loaded: &Loaded,
    dir: &Path,
    light: Option<usize>,
    output: &Path,
) -> Result<Vec<PathBuf>> {
    let scene = &loaded.scene;
    let world = World::new(loaded, World::needs_vertex_normals(scene.shading));
    term_images(scene, &world, light)?.write(dir, &term_stem(output))
}

/// The stem of the term images named after the image `output`: theirs are
/// `<stem>.term-<label>.png`.
pub fn term_stem(output: &Path) -> String {
    output.file_stem().map_or_else(
        || "scanline".to_string(),
        |s| s.to_string_lossy().into_owned(),
    )
}

/// `scanline explain`: [`explain_pixel`] of a loaded scene.
pub fn explain_loaded(loaded: &Loaded, x: u32, y: u32) -> Result<PixelTrace> {
    let scene = &loaded.scene;
    let world = World::new(loaded, World::needs_vertex_normals(scene.shading));
    explain_pixel(scene, &world, x, y)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_pixel_reads_two_integers() {
        assert_eq!(parse_pixel("12,7"), Ok((12, 7)));
        assert_eq!(parse_pixel(" 3 , 4 "), Ok((3, 4)));
        assert!(parse_pixel("12").is_err());
        assert!(parse_pixel("-1,2").is_err());
        assert!(parse_pixel("1.5,2").is_err());
        assert!(parse_pixel("1,2,3").is_err());
    }

    #[test]
    fn perspective_weights_are_barycentric_and_sum_to_one() {
        let t = [
            Vec3::new(-4.0, -3.0, 0.0),
            Vec3::new(4.0, -3.0, 0.0),
            Vec3::new(2.0, 3.0, 0.0),
        ];
        let w = perspective_weights(Vec3::ZERO, t);
        assert_eq!(w, [0.375, 0.125, 0.5]);
        for k in 0..3 {
            let w = perspective_weights(t[k], t);
            for (j, wj) in w.iter().enumerate() {
                let want = if j == k { 1.0 } else { 0.0 };
                assert!((wj - want).abs() < 1e-6, "{w:?}");
            }
        }
        // A tilted triangle: the weights reproduce the point.
        let t = [
            Vec3::new(0.0, 0.0, 1.0),
            Vec3::new(1.0, 0.0, 3.0),
            Vec3::new(0.0, 2.0, -1.0),
        ];
        let q = 0.2 * t[0] + 0.3 * t[1] + 0.5 * t[2];
        let w = perspective_weights(q, t);
        let back = w[0] * t[0] + w[1] * t[1] + w[2] * t[2];
        assert!((back - q).length() < 1e-6, "{w:?}");
    }

    fn two_lights() -> Scene {
        let mut scene = Scene {
            ambient: Vec3::splat(0.5),
            ..Scene::default()
        };
        scene.lights = vec![
            Light {
                kind: LightKind::Point(Vec3::new(3.0, 0.0, 4.0)),
                intensity: Vec3::ONE,
                attenuation: [1.0, 0.1, 0.02],
            },
            Light {
                kind: LightKind::Directional(Vec3::new(0.0, -1.0, -1.0)),
                intensity: Vec3::new(0.5, 0.25, 0.0),
                attenuation: [1.0, 0.0, 0.0],
            },
        ];
        scene.camera.eye = Vec3::new(0.0, 0.0, 5.0);
        scene
    }

    #[test]
    fn point_terms_add_up_to_phong() {
        let scene = two_lights();
        let m = Material {
            ka: Vec3::new(0.2, 0.6, 1.0),
            kd: Vec3::new(0.5, 0.25, 1.0),
            ks: Vec3::splat(0.5),
            shininess: 2.0,
        };
        let t = PointTerms::at(&scene, Vec3::ZERO, Vec3::Z, m);
        // Light 0: d = 5, 1 + 0.5 + 0.5 = 2, N.L = 0.8, R.V = 0.8.
        let l0 = &t.lights[0];
        assert!((l0.d - 5.0).abs() < 1e-6);
        assert!((l0.f_att - 0.5).abs() < 1e-6);
        assert!((l0.n_dot_l - 0.8).abs() < 1e-6);
        assert!((l0.r_dot_v - 0.8).abs() < 1e-6);
        let by_hand = t.ambient
            + t.lights
                .iter()
                .map(|l| l.diffuse + l.specular)
                .sum::<Vec3>();
        assert!((by_hand - t.sum).length() < 1e-6, "{by_hand} vs {}", t.sum);
        // Sum of the term values of all lights is the sum.
        let v = TermValues::of(&t, None, Some(0));
        assert!((v.ambient + v.diffuse + v.specular - t.sum).length() < 1e-6);
        assert_eq!(v.f_att, l0.f_att);
        // One light's values are that light's.
        let v1 = TermValues::of(&t, Some(1), Some(1));
        assert_eq!(v1.diffuse, t.lights[1].diffuse);
        assert_eq!(v1.f_att, 1.0);
        assert_eq!(t.clamped, clamp01(t.sum));
        assert!(t.was_clamped(), "blue: 0.5 + 0.4 + 0.16 + ... > 1");
    }

    #[test]
    fn term_colours_follow_the_documented_ranges() {
        let v = TermValues {
            ambient: Vec3::new(0.1, 0.2, 1.5),
            f_att: 0.25,
            n_dot_l: 0.5,
            r_dot_v: -0.75,
            normal: Vec3::new(0.0, -1.0, 1.0),
            ..TermValues::default()
        };
        assert_eq!(v.colour(Term::Ambient), Vec3::new(0.1, 0.2, 1.0));
        assert_eq!(v.colour(Term::FAtt), Vec3::splat(0.25));
        assert_eq!(v.colour(Term::NDotL), Vec3::splat(0.5));
        assert_eq!(v.colour(Term::RDotV), Vec3::new(0.75, 0.0, 0.0));
        assert_eq!(v.colour(Term::Normals), Vec3::new(0.5, 0.0, 1.0));
    }

    #[test]
    fn box_mean_is_the_renderers_resolve() {
        let vals = [0.1f32, 0.2, 0.3, 0.4].map(Vec3::splat);
        assert_eq!(pixel_mean(1, vals[..1].iter().copied()), vals[0]);
        let sum = vals.iter().fold(DVec3::ZERO, |a, v| a + v.as_dvec3());
        assert_eq!(pixel_mean(2, vals.iter().copied()), (sum / 4.0).as_vec3());
    }

    #[test]
    fn a_light_out_of_range_names_the_flag() {
        let scene = two_lights();
        assert!(check_light(&scene, Some(1)).is_ok());
        let e = check_light(&scene, Some(2)).unwrap_err().to_string();
        assert!(e.starts_with("--light:"), "{e}");
        assert!(e.contains("2 lights"), "{e}");
    }
}
