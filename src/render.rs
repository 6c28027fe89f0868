//! The pipeline of one frame: cull decision, transform to clip space, clip,
//! project and snap, triangle setup in draw order, binning into horizontal
//! bands, then per band (in parallel) the depth pass and the shading of the
//! winners (SCENE.md, all sections; "Exactness of every shortcut" for the
//! [`Options`]).

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::OnceLock;

use glam::{DMat4, DVec3, DVec4, Vec3};
use rayon::prelude::*;

use crate::clip::{clip_triangle, ClipOutcome, ClipVertex, ClipVolume, ATTRS};
use crate::error::{Result, Warning};
use crate::frame::Frame;
use crate::light::{clamp01, eye_lights, phong_from_eye, to_u8, EyeLight, Terms};
use crate::mesh::Mesh;
use crate::prepare::{prepare, FaceId, WorldModel};
use crate::raster::fixed::SubPx;
use crate::raster::plane::Plane;
use crate::raster::span::{Band, BandStats, Shader, NONE};
use crate::raster::{setup, Grid, ScreenVertex, Setup};
use crate::scene::{Cull, Material, Scene, Shading};
use crate::sphere;
use crate::transform;

/// Switches for every shortcut, so a test can turn each off and compare
/// bytes; and the thread and band layout, which must not change a byte.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Options {
    /// Worker threads; 0 uses rayon's default (all cores).
    pub threads: usize,
    /// Pixel rows per band; 0 picks a size from the thread count and memory.
    pub band_rows: u32,
    /// Shade only the sample that wins, after the depth pass (else shade
    /// every sample that passes the depth test when it passes).
    pub deferred: bool,
    /// Flat: compute a face's colour only when it wins a sample (else every
    /// face's colour up front).
    pub lazy_flat: bool,
    /// `cull = "auto"` may cull back faces where that is proven safe.
    pub auto_cull: bool,
    /// Skip lighting terms that are zero for the whole scene.
    pub skip_terms: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            threads: 0,
            band_rows: 0,
            deferred: true,
            lazy_flat: true,
            auto_cull: true,
            skip_terms: true,
        }
    }
}

impl Options {
    /// Every shortcut off, one thread, one band: the slow twin that exact
    /// tests compare against.
    pub const NO_SHORTCUTS: Options = Options {
        threads: 1,
        band_rows: u32::MAX,
        deferred: false,
        lazy_flat: false,
        auto_cull: false,
        skip_terms: false,
    };
}

/// Counters of one frame.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct Stats {
    /// Triangles of all models (after polygon triangulation).
    pub triangles_in: u64,
    /// Back faces not drawn.
    pub culled: u64,
    /// Triangles cut by the near, far or guard-band planes.
    pub clipped: u64,
    /// Triangles outside the clip volume, or covering no sample.
    pub rejected: u64,
    /// Triangles set up and drawn.
    pub drawn: u64,
    /// Samples inside a triangle (depth tests).
    pub samples_tested: u64,
    /// Depth tests passed.
    pub samples_written: u64,
    /// Samples shaded.
    pub samples_shaded: u64,
    /// Flat face colours computed.
    pub faces_shaded: u64,
}

/// A scene with its meshes loaded.
#[derive(Debug, Clone)]
pub struct Loaded {
    /// The scene.
    pub scene: Scene,
    /// One mesh per `[[model]]`.
    pub meshes: Vec<Mesh>,
    /// Fallbacks taken while loading.
    pub warnings: Vec<Warning>,
}

impl Loaded {
    /// Loads every model of `scene`.
    pub fn new(scene: Scene) -> Result<Loaded> {
        let mut meshes = Vec::with_capacity(scene.models.len());
        let mut warnings = Vec::new();
        for spec in &scene.models {
            let mesh = Mesh::load(&spec.path, &spec.material)?;
            warnings.extend(mesh.warnings.iter().cloned());
            meshes.push(mesh);
        }
        Ok(Loaded {
            scene,
            meshes,
            warnings,
        })
    }

    /// Loads a scene file or a bare `.obj`.
    pub fn from_path(path: &std::path::Path) -> Result<Loaded> {
        Loaded::new(Scene::load(path)?)
    }
}

/// The models placed in the world: independent of camera and image size.
#[derive(Debug, Clone)]
pub struct World {
    /// One per `[[model]]`.
    pub models: Vec<WorldModel>,
    /// Whether vertex normals were computed.
    pub vertex_normals: bool,
}

impl World {
    /// Places every model; vertex normals only if `vertex_normals`.
    pub fn new(loaded: &Loaded, vertex_normals: bool) -> World {
        World {
            models: loaded
                .scene
                .models
                .iter()
                .zip(&loaded.meshes)
                .map(|(spec, mesh)| prepare(spec, mesh, vertex_normals))
                .collect(),
            vertex_normals,
        }
    }

    /// Whether `shading` needs vertex normals.
    pub fn needs_vertex_normals(shading: Shading) -> bool {
        matches!(shading, Shading::Gouraud | Shading::Phong)
    }
}

/// Renders `loaded` (placing its models first).
pub fn render(loaded: &Loaded, options: &Options) -> (Frame, Stats) {
    let world = World::new(loaded, World::needs_vertex_normals(loaded.scene.shading));
    render_world(&loaded.scene, &world, options)
}

/// Which triangle of which face a setup came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Draw {
    /// Model index.
    pub model: u32,
    /// Face index within the model.
    pub face: u32,
    /// Face index over all models (models in order).
    pub slot: u32,
    /// Index of the triangle in [`WorldModel::triangles`].
    pub triangle: u32,
}

/// Everything the bands share: setups in draw order, their attribute
/// planes and origins.
struct Frameset {
    setups: Vec<Setup>,
    attrs: Vec<Plane>,
    draws: Vec<Draw>,
}

/// Whether back faces of `model` can be culled without changing the image:
/// a closed, outward-oriented mesh entirely beyond the near plane (so the
/// eye is outside it and no cut shows its inside).
pub fn auto_cull_is_safe(model: &WorldModel, clip_from_world: &DMat4, near: f64) -> bool {
    model.closed_outward
        && model
            .positions64
            .iter()
            .all(|p| (*clip_from_world * p.extend(1.0)).w > near)
}

/// The scene's shading terms that can be non-zero.
pub fn needed_terms(scene: &Scene, world: &World) -> Terms {
    let ks_used = world
        .models
        .iter()
        .flat_map(|m| m.materials.iter())
        .chain(scene.spheres.iter().map(|s| &s.material))
        .any(|m| m.ks.max_element() > 0.0);
    Terms {
        specular: ks_used && !scene.lights.is_empty(),
    }
}

/// What won a sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Surface {
    /// Nothing: the background shows.
    Background,
    /// A face of a model.
    Face(FaceId),
    /// A sphere, by index.
    Sphere(u32),
}

/// Renders a placed world.
pub fn render_world(scene: &Scene, world: &World, options: &Options) -> (Frame, Stats) {
    let (frame, stats, _) = render_world_surfaces(scene, world, options, false);
    (frame, stats)
}

/// Renders a placed world and, if `want_surfaces`, reports what won every
/// sample (row-major over the `width * samples` by `height * samples` grid),
/// for accuracy tests against the reference renderer.
pub fn render_world_surfaces(
    scene: &Scene,
    world: &World,
    options: &Options,
    want_surfaces: bool,
) -> (Frame, Stats, Vec<Surface>) {
    Renderer::new(options.threads).render_surfaces(scene, world, options, want_surfaces)
}

/// A renderer that keeps its thread pool between frames (a viewer or a
/// benchmark makes one and renders many frames with it).
pub struct Renderer {
    pool: Option<rayon::ThreadPool>,
}

impl Renderer {
    /// A renderer on `threads` workers (0: rayon's global pool, all cores).
    pub fn new(threads: usize) -> Renderer {
        let pool = (threads != 0)
            .then(|| {
                rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .ok()
            })
            .flatten();
        Renderer { pool }
    }

    /// Renders one frame (`options.threads` is ignored: the renderer's
    /// own pool is used).
    pub fn render(&mut self, scene: &Scene, world: &World, options: &Options) -> (Frame, Stats) {
        let (frame, stats, _) = self.render_surfaces(scene, world, options, false);
        (frame, stats)
    }

    /// [`Renderer::render`] with the per-sample winners.
    pub fn render_surfaces(
        &mut self,
        scene: &Scene,
        world: &World,
        options: &Options,
        want_surfaces: bool,
    ) -> (Frame, Stats, Vec<Surface>) {
        let run = || render_inner(scene, world, options, want_surfaces);
        match &self.pool {
            Some(pool) => pool.install(run),
            None => run(),
        }
    }
}

fn render_inner(
    scene: &Scene,
    world: &World,
    options: &Options,
    want_surfaces: bool,
) -> (Frame, Stats, Vec<Surface>) {
    let grid = Grid::new(scene.width, scene.height, scene.samples);
    let clip_from_world = transform::clip_from_world(&scene.camera, scene.width, scene.height);
    let terms = if options.skip_terms {
        needed_terms(scene, world)
    } else {
        Terms::ALL
    };
    let ctx = ShadeContext::new(scene, world, terms);
    let mut stats = Stats::default();
    let set = build_setups(&ctx, &grid, &clip_from_world, options, &mut stats);
    let mut frame = Frame::new(scene.width, scene.height);
    let spheres = sphere::prepare_spheres(scene, &clip_from_world);
    let base = Surfaces {
        setups: &set.setups,
        attrs: &set.attrs,
        draws: &set.draws,
        ctx: &ctx,
    };
    let bands = Bands {
        grid: &grid,
        setups: &set.setups,
        spheres: &spheres,
        scene,
        options,
        ids: want_surfaces.then(|| {
            std::sync::Mutex::new(vec![
                NONE;
                usize::try_from(grid.rows * grid.cols).unwrap_or(0)
            ])
        }),
    };
    match scene.shading {
        Shading::Flat => {
            let slots = world.models.iter().map(|m| m.faces.len()).sum();
            let shader = FlatShader::new(base, slots, scene.samples);
            if !options.lazy_flat {
                shader.precompute_all();
            }
            bands.run(
                &sphere::WithSpheres::new(&shader, &spheres, &ctx, set.setups.len()),
                &mut frame,
                &mut stats,
            );
            stats.faces_shaded = shader.computed.load(Ordering::Relaxed);
        }
        Shading::Faceted => {
            let shader = PixelShader::<false> { s: base };
            bands.run(
                &sphere::WithSpheres::new(&shader, &spheres, &ctx, set.setups.len()),
                &mut frame,
                &mut stats,
            );
        }
        Shading::Phong => {
            let shader = PixelShader::<true> { s: base };
            bands.run(
                &sphere::WithSpheres::new(&shader, &spheres, &ctx, set.setups.len()),
                &mut frame,
                &mut stats,
            );
        }
        Shading::Gouraud => {
            let shader = GouraudShader { s: base };
            bands.run(
                &sphere::WithSpheres::new(&shader, &spheres, &ctx, set.setups.len()),
                &mut frame,
                &mut stats,
            );
        }
    }
    let surfaces = match bands.ids {
        None => Vec::new(),
        Some(ids) => {
            let ids = ids
                .into_inner()
                .unwrap_or_else(std::sync::PoisonError::into_inner);
            let n_setups = set.setups.len();
            ids.iter()
                .map(|&id| {
                    let i = id as usize;
                    if id == NONE {
                        Surface::Background
                    } else if i < n_setups {
                        let d = set.draws[set.setups[i].draw as usize];
                        Surface::Face(FaceId {
                            model: d.model,
                            face: d.face,
                        })
                    } else {
                        Surface::Sphere(u32::try_from(i - n_setups).unwrap_or(u32::MAX))
                    }
                })
                .collect()
        }
    };
    (frame, stats, surfaces)
}

/// What every shader needs of the scene. The lighting is evaluated
/// relative to the eye (see [`crate::light`]): points arrive as `P - eye`.
pub struct ShadeContext<'a> {
    /// The scene (camera, lights, ambient).
    pub scene: &'a Scene,
    /// The placed models.
    pub world: &'a World,
    /// Terms that can be non-zero.
    pub terms: Terms,
    /// The eye, in f64.
    pub eye: DVec3,
    /// The scene's lights seen from the eye (`light - eye` in f64).
    pub lights: Vec<EyeLight>,
}

impl<'a> ShadeContext<'a> {
    /// The context of one frame of `scene`.
    pub fn new(scene: &'a Scene, world: &'a World, terms: Terms) -> ShadeContext<'a> {
        let eye = scene.camera.eye.as_dvec3();
        ShadeContext {
            scene,
            world,
            terms,
            eye,
            lights: eye_lights(&scene.lights, eye),
        }
    }
}

impl ShadeContext<'_> {
    /// Unclamped `I` at world point `p` with unit normal `n` and material
    /// `m`: [`ShadeContext::phong_from_eye`] at `p - eye` formed in f64.
    #[inline]
    pub fn phong(&self, p: Vec3, n: Vec3, m: &Material) -> Vec3 {
        self.phong_from_eye(p.as_dvec3() - self.eye, n, m)
    }

    /// Unclamped `I` at `p = P - eye` with unit normal `n` and material `m`.
    #[inline]
    pub fn phong_from_eye(&self, p: DVec3, n: Vec3, m: &Material) -> Vec3 {
        phong_from_eye(p, n, m, self.scene.ambient, &self.lights, self.terms)
    }

    fn material(&self, d: Draw) -> &Material {
        let model = &self.world.models[d.model as usize];
        let face = &model.faces[d.face as usize];
        &model.materials[face.material as usize]
    }
}

/// `P - eye` of a corner of `model`, formed in f64 from the model's f64
/// world position (what faceted and phong interpolate, gouraud lights).
#[inline]
pub fn corner_from_eye(model: &WorldModel, corner: usize, eye: DVec3) -> DVec3 {
    model.positions64[model.corner_vertex[corner] as usize] - eye
}

/// The attributes a shading mode carries through clipping for one corner:
/// faceted and phong the corner's `P - eye` (rounded to f32; small near the
/// eye, wherever the model is), phong also its normal, gouraud its clamped
/// colours (front and back) lit at `P - eye` in f64.
fn corner_attrs(
    ctx: &ShadeContext<'_>,
    model: &WorldModel,
    corner: usize,
    face: u32,
) -> [f32; ATTRS] {
    let p = corner_from_eye(model, corner, ctx.eye);
    let p32 = p.as_vec3();
    let mut a = [0.0f32; ATTRS];
    match ctx.scene.shading {
        Shading::Flat => {}
        Shading::Faceted => a[..3].copy_from_slice(&p32.to_array()),
        Shading::Phong => {
            a[..3].copy_from_slice(&p32.to_array());
            a[3..].copy_from_slice(&model.corner_normals[corner].to_array());
        }
        Shading::Gouraud => {
            let n = model.corner_normals[corner];
            let f = &model.faces[face as usize];
            let m = &model.materials[f.material as usize];
            a[..3].copy_from_slice(&clamp01(ctx.phong_from_eye(p, n, m)).to_array());
            a[3..].copy_from_slice(&clamp01(ctx.phong_from_eye(p, -n, m)).to_array());
        }
    }
    a
}

/// How many attribute planes a mode needs.
fn attr_count(shading: Shading) -> usize {
    match shading {
        Shading::Flat => 0,
        Shading::Faceted => 3,
        Shading::Phong | Shading::Gouraud => 6,
    }
}

fn build_setups(
    ctx: &ShadeContext<'_>,
    grid: &Grid,
    clip_from_world: &DMat4,
    options: &Options,
    stats: &mut Stats,
) -> Frameset {
    let scene = ctx.scene;
    let volume = ClipVolume {
        near: f64::from(scene.camera.near),
        far: f64::from(scene.camera.far),
        width: f64::from(scene.width),
        height: f64::from(scene.height),
    };
    let n_attrs = attr_count(scene.shading);
    let triangles: usize = ctx.world.models.iter().map(|m| m.triangles.len()).sum();
    let mut set = Frameset {
        setups: Vec::with_capacity(triangles),
        attrs: Vec::with_capacity(triangles * n_attrs),
        draws: Vec::with_capacity(triangles),
    };
    let mut slot_base = 0u32;
    for (m, model) in ctx.world.models.iter().enumerate() {
        let cull_back = match scene.cull {
            Cull::None => false,
            Cull::Back => true,
            Cull::Auto => {
                options.auto_cull && auto_cull_is_safe(model, clip_from_world, volume.near)
            }
        };
        // Step 1: every vertex once: clip space, which planes it is
        // outside, and (inside all of them) its snapped screen position.
        let verts: Vec<TransformedVertex> = model
            .positions64
            .par_iter()
            .with_min_len(4096)
            .map(|p| {
                let clip = *clip_from_world * p.extend(1.0);
                let code = volume
                    .distances(clip)
                    .iter()
                    .enumerate()
                    .fold(0u8, |acc, (k, &d)| acc | (u8::from(d < 0.0) << k));
                let screen = if code == 0 {
                    project(clip, &volume)
                } else {
                    ScreenVertex {
                        x: SubPx(0),
                        y: SubPx(0),
                        inv_w: 0.0,
                    }
                };
                TransformedVertex { clip, code, screen }
            })
            .collect();
        // Step 2: the triangles in chunks (in parallel), each chunk's
        // setups in draw order; the chunks are joined in order.
        let job = ChunkJob {
            ctx,
            grid,
            volume: &volume,
            model,
            model_index: u32::try_from(m).unwrap_or(u32::MAX),
            slot_base,
            cull_back,
            n_attrs,
            verts: &verts,
        };
        let chunk = 2048usize;
        let parts: Vec<(Frameset, Stats)> = (0..model.triangles.len().div_ceil(chunk))
            .into_par_iter()
            .map(|k| job.run(k * chunk..((k + 1) * chunk).min(model.triangles.len())))
            .collect();
        for (part, st) in parts {
            let draw_offset = u32::try_from(set.draws.len()).unwrap_or(u32::MAX);
            let attr_offset = u32::try_from(set.attrs.len()).unwrap_or(u32::MAX);
            set.setups.extend(part.setups.into_iter().map(|mut s| {
                s.draw += draw_offset;
                s.attr_first += attr_offset;
                s
            }));
            set.draws.extend(part.draws);
            set.attrs.extend(part.attrs);
            stats.triangles_in += st.triangles_in;
            stats.culled += st.culled;
            stats.clipped += st.clipped;
            stats.rejected += st.rejected;
            stats.drawn += st.drawn;
        }
        slot_base = slot_base.saturating_add(u32::try_from(model.faces.len()).unwrap_or(u32::MAX));
    }
    set
}

/// A world vertex transformed for one frame.
#[derive(Debug, Clone, Copy)]
struct TransformedVertex {
    clip: DVec4,
    /// Bit k set: outside plane k of [`ClipVolume::distances`].
    code: u8,
    /// Snapped screen position (when `code == 0`).
    screen: ScreenVertex,
}

/// What setting up a run of one model's triangles needs.
struct ChunkJob<'a> {
    ctx: &'a ShadeContext<'a>,
    grid: &'a Grid,
    volume: &'a ClipVolume,
    model: &'a WorldModel,
    model_index: u32,
    slot_base: u32,
    cull_back: bool,
    n_attrs: usize,
    verts: &'a [TransformedVertex],
}

impl ChunkJob<'_> {
    /// Sets up triangles `range` of the model: reject, set up directly, or
    /// clip. Setup indices are local to the returned set.
    fn run(&self, range: std::ops::Range<usize>) -> (Frameset, Stats) {
        let (ctx, grid, volume, model) = (self.ctx, self.grid, self.volume, self.model);
        let (n_attrs, cull_back, model_index, slot_base) = (
            self.n_attrs,
            self.cull_back,
            self.model_index,
            self.slot_base,
        );
        let mut counts = Stats::default();
        let stats = &mut counts;
        let mut set = Frameset {
            setups: Vec::with_capacity(range.len()),
            attrs: Vec::with_capacity(range.len() * n_attrs),
            draws: Vec::with_capacity(range.len()),
        };
        let mut polygon = Vec::with_capacity(9);
        let first = range.start;
        for (t, tri) in model.triangles[range].iter().enumerate() {
            let t = t + first;
            stats.triangles_in += 1;
            let vi = tri
                .corners
                .map(|c| model.corner_vertex[c as usize] as usize);
            let codes = vi.map(|i| self.verts[i].code);
            let draw = Draw {
                model: model_index,
                face: tri.face,
                slot: slot_base + tri.face,
                triangle: u32::try_from(t).unwrap_or(u32::MAX),
            };
            if codes[0] & codes[1] & codes[2] != 0 {
                stats.rejected += 1;
                continue;
            }
            if codes[0] | codes[1] | codes[2] == 0 {
                let sv = vi.map(|i| self.verts[i].screen);
                let attrs = if n_attrs == 0 {
                    [[0.0; ATTRS]; 3]
                } else {
                    let mut a = [[0.0; ATTRS]; 3];
                    for k in 0..3 {
                        let raw = corner_attrs(ctx, model, tri.corners[k] as usize, tri.face);
                        a[k] = raw.map(|x| f64::from(x) * sv[k].inv_w);
                    }
                    a
                };
                if !push_triangle(&mut set, grid, sv, &attrs, n_attrs, cull_back, draw, stats) {
                    stats.rejected += 1;
                }
                continue;
            }
            let verts = [0, 1, 2].map(|k| ClipVertex {
                clip: self.verts[vi[k]].clip,
                attrs: corner_attrs(ctx, model, tri.corners[k] as usize, tri.face),
            });
            if clip_triangle(&verts, volume, &mut polygon) == ClipOutcome::Rejected {
                stats.rejected += 1;
                continue;
            }
            stats.clipped += 1;
            let mut projected = [(
                ScreenVertex {
                    x: SubPx(0),
                    y: SubPx(0),
                    inv_w: 0.0,
                },
                [0.0f64; ATTRS],
            ); 9];
            for (o, v) in projected.iter_mut().zip(&polygon) {
                let sv = project(v.clip, volume);
                *o = (sv, v.attrs.map(|a| f64::from(a) * sv.inv_w));
            }
            let mut any = false;
            for k in 1..polygon.len().min(9) - 1 {
                let tri3 = [projected[0], projected[k], projected[k + 1]];
                any |= push_triangle(
                    &mut set,
                    grid,
                    tri3.map(|t| t.0),
                    &tri3.map(|t| t.1),
                    n_attrs,
                    cull_back,
                    draw,
                    stats,
                );
            }
            if !any {
                stats.rejected += 1;
            }
        }
        (set, counts)
    }
}

/// Sets up one screen triangle and appends it (unless it covers no sample
/// or is culled). Returns whether it was drawn or culled.
#[allow(clippy::too_many_arguments)]
fn push_triangle(
    set: &mut Frameset,
    grid: &Grid,
    sv: [ScreenVertex; 3],
    attrs_over_w: &[[f64; ATTRS]; 3],
    n_attrs: usize,
    cull_back: bool,
    draw: Draw,
    stats: &mut Stats,
) -> bool {
    let index = u32::try_from(set.draws.len()).unwrap_or(u32::MAX);
    let Some(mut s) = setup(&sv, grid, index) else {
        return false;
    };
    if cull_back && s.back {
        stats.culled += 1;
        return true;
    }
    s.attr_first = u32::try_from(set.attrs.len()).unwrap_or(u32::MAX);
    if n_attrs > 0 {
        let px = sv.map(|t| t.x.to_px());
        let py = sv.map(|t| t.y.to_px());
        for a in 0..n_attrs {
            set.attrs
                .push(Plane::through(px, py, attrs_over_w.map(|t| t[a])));
        }
    }
    set.draws.push(draw);
    set.setups.push(s);
    stats.drawn += 1;
    true
}

/// Perspective divide, viewport and snapping.
fn project(clip: DVec4, volume: &ClipVolume) -> ScreenVertex {
    let inv_w = 1.0 / clip.w;
    let (px, py) = transform::pixel_from_ndc(clip.x * inv_w, clip.y * inv_w, 1, 1);
    ScreenVertex {
        x: SubPx::snap(px * volume.width),
        y: SubPx::snap(py * volume.height),
        inv_w,
    }
}

/// The band height in pixel rows.
fn band_rows(scene: &Scene, options: &Options) -> u32 {
    if options.band_rows != 0 {
        return options.band_rows.min(scene.height);
    }
    let threads = u32::try_from(rayon::current_num_threads().max(1)).unwrap_or(1);
    let by_threads = scene.height.div_ceil(threads * 4).max(1);
    // Keep a band's samples within 4 Mi (32 MiB of depth and ids).
    let samples_per_row = u64::from(scene.width) * u64::from(scene.samples * scene.samples);
    let by_memory = u32::try_from((4u64 << 20) / samples_per_row.max(1))
        .unwrap_or(u32::MAX)
        .max(1);
    by_threads.min(by_memory).clamp(1, 64)
}

/// The band pass of one frame.
struct Bands<'a> {
    grid: &'a Grid,
    setups: &'a [Setup],
    spheres: &'a [sphere::ScreenSphere],
    scene: &'a Scene,
    options: &'a Options,
    /// Per-sample winners of the whole grid, when asked for.
    ids: Option<std::sync::Mutex<Vec<u32>>>,
}

impl Bands<'_> {
    /// Bins the setups, then per band (in parallel): clear, depth pass in
    /// draw order, spheres, shading of the winners, 8-bit resolve.
    fn run<S: Shader>(&self, shader: &S, frame: &mut Frame, stats: &mut Stats) {
        let (grid, scene) = (self.grid, self.scene);
        let rows_per_band = band_rows(scene, self.options);
        let s = i64::from(scene.samples);
        let band_sample_rows = i64::from(rows_per_band) * s;
        let n_bands = scene.height.div_ceil(rows_per_band) as usize;
        // Bin every setup into the bands its rows touch, once a frame.
        let mut bins: Vec<Vec<u32>> = vec![Vec::new(); n_bands];
        for (i, st) in self.setups.iter().enumerate() {
            let first = usize::try_from(st.rows.0 / band_sample_rows).unwrap_or(0);
            let last = usize::try_from(st.rows.1 / band_sample_rows)
                .unwrap_or(0)
                .min(n_bands - 1);
            for bin in &mut bins[first..=last] {
                bin.push(u32::try_from(i).unwrap_or(u32::MAX));
            }
        }
        let tested = AtomicU64::new(0);
        let written = AtomicU64::new(0);
        let shaded = AtomicU64::new(0);
        let row_bytes = scene.width as usize * 3;
        let immediate = !self.options.deferred;
        // Flat with one sample a pixel: colours go straight into the frame
        // (the visibility of a constant colour needs no second pass).
        let direct = scene.shading == Shading::Flat
            && scene.samples == 1
            && self.spheres.is_empty()
            && self.ids.is_none()
            && self.options.deferred
            && self.options.lazy_flat;
        let bg = clamp01(scene.background);
        let bg = [to_u8(bg.x), to_u8(bg.y), to_u8(bg.z)];
        frame
            .rgb
            .par_chunks_mut(row_bytes * rows_per_band as usize)
            .zip(bins.par_iter())
            .enumerate()
            .for_each_init(Band::default, |band, (b, (rgb, bin))| {
                let row0 = i64::try_from(b).unwrap_or(0) * band_sample_rows;
                let rows = i64::try_from(rgb.len() / row_bytes).unwrap_or(0) * s;
                band.reset(row0, rows, grid.cols, immediate, !direct);
                let mut st = BandStats::default();
                if direct {
                    for px in rgb.chunks_exact_mut(3) {
                        px.copy_from_slice(&bg);
                    }
                    for &i in bin {
                        band.draw_direct(grid, self.setups, i, shader, rgb, &mut st);
                    }
                    tested.fetch_add(st.tested, Ordering::Relaxed);
                    written.fetch_add(st.written, Ordering::Relaxed);
                    shaded.fetch_add(st.shaded, Ordering::Relaxed);
                    return;
                }
                for &i in bin {
                    band.draw(grid, self.setups, i, immediate.then_some(shader), &mut st);
                }
                sphere::draw_spheres(
                    band,
                    grid,
                    self.spheres,
                    self.setups.len(),
                    immediate.then_some(shader),
                    &mut st,
                );
                let mut sh = 0u64;
                band.resolve(grid, shader, scene.background, rgb, &mut sh);
                if let Some(ids) = &self.ids {
                    let mut ids = ids
                        .lock()
                        .unwrap_or_else(std::sync::PoisonError::into_inner);
                    let start = usize::try_from(row0 * grid.cols).unwrap_or(0);
                    ids[start..start + band.id.len()].copy_from_slice(&band.id);
                }
                tested.fetch_add(st.tested, Ordering::Relaxed);
                written.fetch_add(st.written, Ordering::Relaxed);
                shaded.fetch_add(if immediate { st.written } else { sh }, Ordering::Relaxed);
            });
        stats.samples_tested = tested.into_inner();
        stats.samples_written = written.into_inner();
        stats.samples_shaded = shaded.into_inner();
    }
}

/// What the mesh shaders share: the frame's setups and where they came from.
#[derive(Clone, Copy)]
struct Surfaces<'a> {
    setups: &'a [Setup],
    attrs: &'a [Plane],
    draws: &'a [Draw],
    ctx: &'a ShadeContext<'a>,
}

impl Surfaces<'_> {
    /// Perspective-correct value of attributes `k..k+3` of `setup` at a point.
    #[inline]
    fn attr3(&self, setup: &Setup, k: usize, px: f32, py: f32, inv_w: f32) -> Vec3 {
        let a = &self.attrs[setup.attr_first as usize + k..setup.attr_first as usize + k + 3];
        Vec3::new(a[0].at(px, py), a[1].at(px, py), a[2].at(px, py)) / inv_w
    }
}

/// Flat: one colour per face and side, computed the first time the face
/// wins a sample: as 8-bit bytes for one sample a pixel, as clamped floats
/// (to be averaged) for more.
struct FlatShader<'a> {
    s: Surfaces<'a>,
    /// `0x01RRGGBB` once computed, 0 before; per face slot and side.
    bytes: Vec<std::sync::atomic::AtomicU32>,
    /// Clamped colours, only when supersampling.
    floats: Vec<OnceLock<Vec3>>,
    computed: AtomicU64,
}

impl<'a> FlatShader<'a> {
    fn new(s: Surfaces<'a>, slots: usize, samples: u32) -> Self {
        FlatShader {
            s,
            bytes: (0..slots * 2)
                .map(|_| std::sync::atomic::AtomicU32::new(0))
                .collect(),
            floats: if samples > 1 {
                (0..slots * 2).map(|_| OnceLock::new()).collect()
            } else {
                Vec::new()
            },
            computed: AtomicU64::new(0),
        }
    }

    /// The clamped colour of a face side, from the contract's equation.
    fn compute(&self, d: Draw, back: bool) -> Vec3 {
        let m = &self.s.ctx.world.models[d.model as usize];
        let f = &m.faces[d.face as usize];
        let n = if back { -f.unit_normal } else { f.unit_normal };
        let ctx = self.s.ctx;
        clamp01(ctx.phong_from_eye(f.centroid64 - ctx.eye, n, &m.materials[f.material as usize]))
    }

    fn colour_bytes(&self, d: Draw, back: bool) -> [u8; 3] {
        let cell = &self.bytes[d.slot as usize * 2 + usize::from(back)];
        let v = cell.load(Ordering::Relaxed);
        let v = if v != 0 {
            v
        } else {
            let c = self.compute(d, back);
            let packed = 0x0100_0000
                | (u32::from(to_u8(c.x)) << 16)
                | (u32::from(to_u8(c.y)) << 8)
                | u32::from(to_u8(c.z));
            if cell
                .compare_exchange(0, packed, Ordering::Relaxed, Ordering::Relaxed)
                .is_ok()
            {
                self.computed.fetch_add(1, Ordering::Relaxed);
            }
            packed
        };
        let [_, r, g, b] = v.to_be_bytes();
        [r, g, b]
    }

    fn colour(&self, d: Draw, back: bool) -> Vec3 {
        match self.floats.get(d.slot as usize * 2 + usize::from(back)) {
            Some(cell) => *cell.get_or_init(|| {
                self.computed.fetch_add(1, Ordering::Relaxed);
                self.compute(d, back)
            }),
            None => self.compute(d, back),
        }
    }

    fn precompute_all(&self) {
        let mut slot = 0u32;
        for (mi, m) in self.s.ctx.world.models.iter().enumerate() {
            for fi in 0..m.faces.len() {
                let d = Draw {
                    model: u32::try_from(mi).unwrap_or(0),
                    face: u32::try_from(fi).unwrap_or(0),
                    slot,
                    triangle: 0,
                };
                for back in [false, true] {
                    self.colour_bytes(d, back);
                    self.colour(d, back);
                }
                slot += 1;
            }
        }
    }
}

impl Shader for FlatShader<'_> {
    #[inline]
    fn shade(&self, id: u32, _px: f32, _py: f32) -> Vec3 {
        let setup = &self.s.setups[id as usize];
        self.colour(self.s.draws[setup.draw as usize], setup.back)
    }

    #[inline]
    fn shade_u8(&self, id: u32, _px: f32, _py: f32) -> [u8; 3] {
        let setup = &self.s.setups[id as usize];
        self.colour_bytes(self.s.draws[setup.draw as usize], setup.back)
    }

    fn constant_for(&self, _id: u32) -> bool {
        true
    }
}

/// Faceted (`PHONG = false`: face normal) and Phong (`PHONG = true`:
/// interpolated vertex normals): the model at the pixel's surface point,
/// interpolated as `P - eye`.
struct PixelShader<'a, const PHONG: bool> {
    s: Surfaces<'a>,
}

impl<const PHONG: bool> Shader for PixelShader<'_, PHONG> {
    #[inline]
    fn shade(&self, id: u32, px: f32, py: f32) -> Vec3 {
        let setup = &self.s.setups[id as usize];
        let d = self.s.draws[setup.draw as usize];
        let ctx = self.s.ctx;
        let model = &ctx.world.models[d.model as usize];
        let face = &model.faces[d.face as usize];
        let inv_w = setup.inv_w.at(px, py);
        let p = self.s.attr3(setup, 0, px, py, inv_w);
        let mut n = face.unit_normal;
        if PHONG {
            let interpolated = self.s.attr3(setup, 3, px, py, inv_w).normalize_or_zero();
            if interpolated != Vec3::ZERO {
                n = interpolated;
            }
        }
        if setup.back {
            n = -n;
        }
        ctx.phong_from_eye(p.as_dvec3(), n, ctx.material(d))
    }
}

/// Gouraud: the clamped vertex colours (front and back), interpolated.
struct GouraudShader<'a> {
    s: Surfaces<'a>,
}

impl Shader for GouraudShader<'_> {
    #[inline]
    fn shade(&self, id: u32, px: f32, py: f32) -> Vec3 {
        let setup = &self.s.setups[id as usize];
        let inv_w = setup.inv_w.at(px, py);
        self.s
            .attr3(setup, if setup.back { 3 } else { 0 }, px, py, inv_w)
    }
}

/// What the renderer evaluates the lighting with at one sample: the
/// winning surface and the P, N and material of SCENE.md's table for the
/// scene's shading mode (for `gouraud`, the surface point and interpolated
/// normal, with the triangle's corners to weigh the vertex colours).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleGeometry {
    /// What won the sample.
    pub surface: Surface,
    /// View depth `w` of the winner at the sample.
    pub depth: f32,
    /// Where the lighting is evaluated (flat: the face centroid), in world
    /// space (`eye + p_from_eye`, rounded to f32, but for flat).
    pub p: Vec3,
    /// `P - eye`: the point the renderer lights, the same bits.
    pub p_from_eye: DVec3,
    /// Its unit normal, after the two-sided negation.
    pub n: Vec3,
    /// The winner is clockwise on screen (its back faces the viewer), or
    /// the inside of a sphere.
    pub back: bool,
    /// The material.
    pub material: Material,
    /// The world triangle (model, corner indices into the model's corner
    /// arrays) for mesh surfaces.
    pub corners: Option<(u32, [u32; 3])>,
    /// The perspective-correct surface point in world space (equal to `p`
    /// but for flat).
    pub surface_point: Vec3,
    /// The surface point as interpolated: `P - eye`, in f32.
    pub surface_from_eye: Vec3,
    /// For a mesh surface under gouraud shading, the value the renderer's
    /// gouraud shader gives this sample: the clamped vertex colours
    /// interpolated through its own screen planes (the same bits).
    pub gouraud: Option<Vec3>,
}

/// The [`SampleGeometry`] of every sample of the grid (row-major over the
/// `width * samples` by `height * samples` grid), `None` for background.
/// `world` must have vertex normals for gouraud and phong. This is the same
/// setup, coverage, depth test and interpolation as a render.
pub fn sample_geometry(scene: &Scene, world: &World) -> Vec<Option<SampleGeometry>> {
    // Interpolate P and N (the phong layout) whatever the mode.
    let mut layout = scene.clone();
    layout.shading = if world.vertex_normals {
        Shading::Phong
    } else {
        Shading::Faceted
    };
    let grid = Grid::new(scene.width, scene.height, scene.samples);
    let clip_from_world = transform::clip_from_world(&scene.camera, scene.width, scene.height);
    let ctx = ShadeContext::new(&layout, world, Terms::ALL);
    let mut stats = Stats::default();
    let set = build_setups(
        &ctx,
        &grid,
        &clip_from_world,
        &Options::NO_SHORTCUTS,
        &mut stats,
    );
    let spheres = sphere::prepare_spheres(scene, &clip_from_world);
    let surfaces = Surfaces {
        setups: &set.setups,
        attrs: &set.attrs,
        draws: &set.draws,
        ctx: &ctx,
    };
    // Gouraud: the renderer's own vertex-colour planes, for its exact value
    // (the setups are the same triangles in the same order in any layout).
    let gouraud_ctx = ShadeContext::new(scene, world, Terms::ALL);
    let gouraud_set = (scene.shading == Shading::Gouraud && world.vertex_normals).then(|| {
        build_setups(
            &gouraud_ctx,
            &grid,
            &clip_from_world,
            &Options::NO_SHORTCUTS,
            &mut Stats::default(),
        )
    });
    let mut band = Band::default();
    band.reset(0, grid.rows, grid.cols, false, true);
    let mut st = BandStats::default();
    for i in 0..set.setups.len() {
        band.draw::<GouraudShader<'_>>(
            &grid,
            &set.setups,
            u32::try_from(i).unwrap_or(u32::MAX),
            None,
            &mut st,
        );
    }
    sphere::draw_spheres::<GouraudShader<'_>>(
        &mut band,
        &grid,
        &spheres,
        set.setups.len(),
        None,
        &mut st,
    );
    let n_setups = set.setups.len();
    band.id
        .iter()
        .enumerate()
        .map(|(k, &id)| {
            if id == NONE {
                return None;
            }
            let k = i64::try_from(k).unwrap_or(0);
            let (px, py) = (grid.coord(k % grid.cols), grid.coord(k / grid.cols));
            let i = id as usize;
            if i >= n_setups {
                let sp = &spheres[i - n_setups];
                let at = sp.lit_point(f64::from(px), f64::from(py))?;
                let world_p = (ctx.eye + at.from_eye).as_vec3();
                #[allow(clippy::cast_possible_truncation)]
                return Some(SampleGeometry {
                    surface: Surface::Sphere(u32::try_from(i - n_setups).unwrap_or(u32::MAX)),
                    depth: at.hit.t as f32,
                    p: world_p,
                    p_from_eye: at.from_eye,
                    n: at.n,
                    back: at.hit.inside,
                    material: sp.material,
                    corners: None,
                    surface_point: world_p,
                    surface_from_eye: at.from_eye.as_vec3(),
                    gouraud: None,
                });
            }
            let setup = &set.setups[i];
            let d = set.draws[setup.draw as usize];
            let model = &world.models[d.model as usize];
            let face = &model.faces[d.face as usize];
            let inv_w = setup.inv_w.at(px, py);
            let from_eye = surfaces.attr3(setup, 0, px, py, inv_w);
            let point = (ctx.eye + from_eye.as_dvec3()).as_vec3();
            let mut n = face.unit_normal;
            if world.vertex_normals && matches!(scene.shading, Shading::Phong | Shading::Gouraud) {
                let interpolated = surfaces.attr3(setup, 3, px, py, inv_w).normalize_or_zero();
                if interpolated != Vec3::ZERO {
                    n = interpolated;
                }
            }
            if setup.back {
                n = -n;
            }
            let tri = model.triangles[d.triangle as usize];
            let gouraud = gouraud_set.as_ref().and_then(|g| {
                let g_setup = g.setups.get(i)?;
                let g_surfaces = Surfaces {
                    setups: &g.setups,
                    attrs: &g.attrs,
                    draws: &g.draws,
                    ctx: &gouraud_ctx,
                };
                let k = if g_setup.back { 3 } else { 0 };
                Some(g_surfaces.attr3(g_setup, k, px, py, g_setup.inv_w.at(px, py)))
            });
            let flat = scene.shading == Shading::Flat;
            Some(SampleGeometry {
                surface: Surface::Face(FaceId {
                    model: d.model,
                    face: d.face,
                }),
                depth: 1.0 / inv_w,
                p: if flat { face.centroid } else { point },
                p_from_eye: if flat {
                    face.centroid64 - ctx.eye
                } else {
                    from_eye.as_dvec3()
                },
                n,
                back: setup.back,
                material: model.materials[face.material as usize],
                corners: Some((d.model, tri.corners)),
                surface_point: point,
                surface_from_eye: from_eye,
                gouraud,
            })
        })
        .collect()
}

/// The world point the renderer interpolates (perspective-correctly, as
/// faceted and phong shading do, as `P - eye`, here with the eye added back
/// in f64) at every sample of the grid, `None` where no triangle wins; for
/// tests of the interpolation (spheres are left out).
pub fn surface_points(scene: &Scene, world: &World) -> Vec<Option<Vec3>> {
    let mut meshes_only = scene.clone();
    meshes_only.spheres.clear();
    sample_geometry(&meshes_only, world)
        .into_iter()
        .map(|g| g.map(|g| g.surface_point))
        .collect()
}
