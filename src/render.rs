//! The pipeline of one frame: cull decision, transform to clip space, clip,
//! project and snap, triangle setup in draw order, binning into horizontal
//! bands, then per band (in parallel) the depth pass and the shading of the
//! winners (SCENE.md, all sections; "Exactness of every shortcut" for the
//! [`Options`]). Back faces wait unset until a band has drawn the rest, and
//! one it cannot prove hidden is set up there (with its attribute planes,
//! as a late face with an id of the band's: `Late`).

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::OnceLock;

use glam::{DMat4, DVec3, DVec4, Vec3};
use rayon::prelude::*;
use wide::f32x4;

use crate::clip::{
    clip_triangle, ClipOutcome, ClipVertex, ClipVolume, ATTRS, GUARD_PX, MAX_POLYGON,
};
use crate::error::{Result, Warning};
use crate::frame::Frame;
use crate::light::{
    clamp01, clamped_u8_x4, phong_from_eye, phong_from_eye_two_sided, phong_from_eye_x4, to_u8,
    EyeLight, Points4, Terms,
};
use crate::mesh::Mesh;
use crate::prepare::{prepare, FaceId, WorldModel, WorldTriangle};
use crate::raster::fixed::{SubPx, MAX_ABS_PX, SUBPX};
use crate::raster::plane::{Plane, PlaneBasis};
use crate::raster::span::{
    prefetch_run_ahead, Band, BandStats, Coverage, Run, Shader, Touched, NONE,
};
use crate::raster::{
    defer, on_screen, planes_off_screen, setup, signed_area2, Deferred, Grid, ScreenVertex, Setup,
};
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
    /// `cull = "auto"` may cull back faces of the closed meshes it can
    /// prove hide them. Snapping can still make such a back face poke
    /// through beside a silhouette, so each one culled is set up and
    /// checked against the frame's finished depths ([`Band::would_show`]);
    /// a frame where one could have stored or tied a sample is drawn
    /// again without culling.
    pub auto_cull: bool,
    /// Skip lighting terms that are zero for the whole scene.
    pub skip_terms: bool,
    /// Draw small triangles by scanning their bounds with 32-bit edge
    /// functions (else every triangle by exact spans, one division an
    /// edge a row).
    pub small_triangles: bool,
    /// Reject a whole model whose bounding box is outside the clip volume
    /// (else each triangle by its vertices' outcodes).
    pub bounds_reject: bool,
    /// Gouraud: light a triangle's vertices for the side it shows only
    /// (else both sides, as its vertices' colours are defined).
    pub one_side: bool,
    /// Flat, one sample, colours straight into the frame: a front-facing
    /// triangle's colour is computed at setup, four faces at a time, where
    /// its face is read in order anyway (else when it first wins a sample,
    /// a random access).
    pub eager_front: bool,
    /// Exact spans' depth loops eight lanes at a time on CPUs with AVX2
    /// (else four).
    pub wide8: bool,
    /// Gouraud: light each distinct (vertex, corner normal, material) of
    /// the frame's models once, both sides, into a table that the
    /// triangles' corners read (else light every corner of every triangle
    /// set up, as it comes).
    pub vertex_light_table: bool,
    /// Ask the CPU to load data a little before it is read (a hint: else
    /// each is loaded when read): the setup loop the vertices of the
    /// triangle a few ahead, the band pass the setups a few bin entries
    /// ahead, and faceted, phong and gouraud shading the surface of the
    /// run a few ahead.
    pub prefetch: bool,
    /// With one sample a pixel, no spheres and no winners read back, clear
    /// and read back only the samples inside the box the models' bounding
    /// boxes project to (every sample where a box reaches the eye's plane):
    /// nothing else can be drawn, so the rest of the frame is the
    /// background. Else every sample.
    pub clear_touched: bool,
    /// No spheres and no winners read back, and one sample a pixel (the
    /// direct flat path) or a power of two a side (frames shaded after
    /// their depth pass): back faces (but clipped ones, drawn in order)
    /// are kept unset (their vertices, bounds and a bound on their depth:
    /// [`Deferred`]) and drawn after every other triangle of the band, and
    /// one that is behind the depths already there wherever it could cover
    /// a sample is skipped ([`Band::deferred_behind`], else set up and
    /// [`Band::is_behind`]); the others are drawn sample by sample (with
    /// attributes: set up with their planes in the band, which keeps them
    /// for its shading), and a depth tie with a sample already
    /// drawn (which the draw order decides) makes the frame be drawn again
    /// in order with this off. A frame shaded after its depth pass with
    /// more than 4096 bands (one-row bands of a very tall image) draws
    /// every triangle in order, as does any with this off.
    pub hide_backs: bool,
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
            small_triangles: true,
            bounds_reject: true,
            one_side: true,
            eager_front: true,
            wide8: true,
            vertex_light_table: true,
            prefetch: true,
            clear_touched: true,
            hide_backs: true,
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
        small_triangles: false,
        bounds_reject: false,
        one_side: false,
        eager_front: false,
        wide8: false,
        vertex_light_table: false,
        prefetch: false,
        clear_touched: false,
        hide_backs: false,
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
    /// Triangles set up and drawn, and the back faces kept for the bands
    /// ([`Options::hide_backs`]: those whose bounds hold a sample; whether
    /// one covers a sample is found only if no band proves it hidden, so a
    /// hidden one that covers none counts here, not as rejected).
    pub drawn: u64,
    /// Samples inside a triangle (depth tests).
    pub samples_tested: u64,
    /// Depth tests passed.
    pub samples_written: u64,
    /// Samples shaded.
    pub samples_shaded: u64,
    /// Flat face colours computed.
    pub faces_shaded: u64,
    /// Back faces skipped in a band as behind what it held
    /// ([`Options::hide_backs`]; a triangle over several bands counts in
    /// each band that skips it).
    pub hidden: u64,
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
        Loaded::new_noting(scene, &mut Vec::new())
    }

    /// [`Loaded::new`], adding to `read` each model and MTL file it reads.
    pub fn new_noting(scene: Scene, read: &mut Vec<std::path::PathBuf>) -> Result<Loaded> {
        let mut meshes = Vec::with_capacity(scene.models.len());
        let mut warnings = Vec::new();
        for (i, spec) in scene.models.iter().enumerate() {
            read.push(spec.path.clone());
            let mesh = Mesh::load_noting(&spec.path, &spec.material, read)?;
            check_placed_range(&scene.source, i, spec, &mesh)?;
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

    /// [`Loaded::from_path`] and every file it read: `path` itself, then
    /// each model and MTL file.
    pub fn from_path_with_inputs(
        path: &std::path::Path,
    ) -> Result<(Loaded, Vec<std::path::PathBuf>)> {
        let mut read = vec![path.to_path_buf()];
        let loaded = Loaded::new_noting(Scene::load(path)?, &mut read)?;
        Ok((loaded, read))
    }
}

/// An error naming `model[i]` of the scene file `source` when its
/// placement (`scale`, `translate`) carries the mesh beyond the f32 range
/// the fast renderer's world positions, normals and interpolants live in
/// (every value then would be infinite and the model would silently
/// vanish). Checked on the corners of the mesh's bounding box, which bound
/// every placed vertex.
fn check_placed_range(
    source: &std::path::Path,
    i: usize,
    spec: &crate::scene::ModelSpec,
    mesh: &Mesh,
) -> Result<()> {
    let (lo, hi) = mesh.bounds();
    if !(lo.is_finite() && hi.is_finite()) {
        // No vertices: nothing is placed.
        return Ok(());
    }
    let m = transform::world_from_model(spec, mesh);
    let reach = box_corners((lo.as_dvec3(), hi.as_dvec3()))
        .iter()
        .map(|&c| m.transform_point3(c).abs().max_element())
        .fold(0.0f64, f64::max);
    if reach <= f64::from(f32::MAX) {
        return Ok(());
    }
    Err(crate::error::Error::SceneKey {
        path: source.to_path_buf(),
        key: format!("model[{i}]"),
        message: format!(
            "placed by its `scale` and `translate`, the model reaches {reach:.2e}, beyond the \
             f32 range (3.4e38) the renderer works in"
        ),
    })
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
    /// Index of the face's material in [`WorldModel::materials`] (kept
    /// here so that shading a pixel need not look at the face).
    pub material: u32,
}

/// One run of consecutive triangles (over all models, in draw order) set
/// up by one task: its setups (tagged with their face slot), their
/// attribute planes (`n_attrs` a setup), the triangle each came from, and per band the setups whose rows touch
/// it. Kept by the [`Renderer`] and refilled each frame.
#[derive(Debug, Default)]
struct Chunk {
    setups: Vec<Setup>,
    attrs: Vec<Plane>,
    /// One a setup, unless the frame does not read them (then empty).
    draws: Vec<Draw>,
    bins: Vec<Vec<u32>>,
    /// With [`Options::hide_backs`], the back faces not culled, kept
    /// unset ([`Deferred`]) until a band finds one it cannot prove hidden.
    deferred: Vec<Deferred>,
    /// The triangle each of `deferred` came from, where the frame reads
    /// the setups' [`Draw`]s (else empty).
    deferred_draws: Vec<Draw>,
    /// With [`Options::hide_backs`], the bins of `deferred` (drawn after
    /// every chunk's `bins`); else empty.
    back_bins: Vec<Vec<u32>>,
    /// The back faces `cull = "auto"` culled, set up, with their bins: the
    /// band pass checks that none of them could have stored or tied a
    /// sample (else the frame is drawn again without culling).
    culled: Vec<Setup>,
    culled_bins: Vec<Vec<u32>>,
    stats: Stats,
    /// A clipped polygon, kept for the next triangle that is clipped.
    polygon: Vec<ClipVertex>,
}

/// Everything the bands share: the chunks in draw order. A setup's id is
/// `chunk << local_bits | index in the chunk`, so ids grow in draw order
/// and the spheres' ids follow every setup's.
#[derive(Debug, Default)]
pub struct Frameset {
    chunks: Vec<Chunk>,
    used: usize,
    local_bits: u32,
    n_attrs: usize,
    /// The sample columns and rows (inclusive: first and last column,
    /// first and last row) that hold every setup's bounds, from the models'
    /// bounding boxes ([`touched_bounds`]); `None`: any sample.
    touched: Option<[i64; 4]>,
    /// Per band, the back faces it set up late ([`Late`]; with
    /// [`Options::hide_backs`], but for the direct flat path).
    late: Vec<LateBand>,
}

/// A back face that a band could not prove hidden and set up itself
/// (with [`Options::hide_backs`], shading after the depth pass): its setup,
/// triangle and attribute planes, the bits the setup loop would have made.
/// Its id is [`LATE`] with the band and its index in the band's list.
#[derive(Debug, Clone, Copy)]
struct Late {
    setup: Setup,
    draw: Draw,
    attrs: [Plane; ATTRS],
}

/// One band's [`Late`] faces: filled by the band while it draws, then
/// read (lock-free) while it shades; the buffer is kept between frames.
#[derive(Debug, Default)]
struct LateBand {
    ready: OnceLock<Vec<Late>>,
    spare: std::sync::Mutex<Vec<Late>>,
}

/// The id bit of a [`Late`] face: below it, the band (12 bits) and the
/// index in the band's list ([`LATE_INDEX_BITS`]). Setup ids stay below
/// 2^31 (see [`build_setups`]), and an index stays below its field's
/// largest value, so no late id is [`NONE`].
const LATE: u32 = 1 << 31;
/// Bits of a [`Late`] face's index in its band's list.
const LATE_INDEX_BITS: u32 = 19;
/// Bands a frame may have for its back faces to be set up late.
const LATE_BANDS: usize = 1 << 12;
/// Late faces a band may hold (the frame is drawn again in order past
/// it); a few in the crate's unit tests, which draw past it.
const LATE_PER_BAND: usize = if cfg!(test) {
    8
} else {
    (1 << LATE_INDEX_BITS) - 1
};

/// The id of a band's late face `index`.
fn late_id(band: usize, index: usize) -> u32 {
    #[allow(clippy::cast_possible_truncation)]
    let id = LATE | ((band as u32) << LATE_INDEX_BITS) | index as u32;
    id
}

impl Frameset {
    /// The late face `id` names, if it is a late id ([`LATE`]): out of
    /// line, so that the setup ids' look-ups stay small where inlined.
    #[inline(always)]
    fn late(&self, id: u32) -> Option<&Late> {
        if id & LATE == 0 {
            return None;
        }
        self.late_face(id)
    }

    /// [`Frameset::late`] of a late id.
    #[cold]
    #[inline(never)]
    fn late_face(&self, id: u32) -> Option<&Late> {
        let band = ((id & !LATE) >> LATE_INDEX_BITS) as usize;
        let index = (id & ((1 << LATE_INDEX_BITS) - 1)) as usize;
        self.late.get(band)?.ready.get()?.get(index)
    }

    /// The setup, triangle and attribute planes of surface `id` (a setup's
    /// or a late face's), or `None` for an id of neither.
    #[inline(always)]
    fn surface(&self, id: u32) -> Option<(&Setup, &Draw, &[Plane])> {
        if let Some(l) = self.late(id) {
            return Some((&l.setup, &l.draw, l.attrs.get(..self.n_attrs)?));
        }
        let (c, i) = self.split(id);
        let chunk = self.chunks.get(c)?;
        let n = self.n_attrs;
        Some((
            chunk.setups.get(i)?,
            chunk.draws.get(i)?,
            chunk.attrs.get(i * n..(i + 1) * n)?,
        ))
    }

    /// [`Frameset::surface`] without the triangle (not read: gouraud reads
    /// its colours' planes only).
    #[inline(always)]
    fn setup_and_planes(&self, id: u32) -> Option<(&Setup, &[Plane])> {
        if let Some(l) = self.late(id) {
            return Some((&l.setup, l.attrs.get(..self.n_attrs)?));
        }
        let (c, i) = self.split(id);
        let chunk = self.chunks.get(c)?;
        let n = self.n_attrs;
        Some((chunk.setups.get(i)?, chunk.attrs.get(i * n..(i + 1) * n)?))
    }

    /// Makes the late lists ready for a frame of `n_bands` bands: last
    /// frame's lists become the bands' spare buffers.
    fn reset_late(&mut self, n_bands: usize) {
        self.late.resize_with(n_bands, LateBand::default);
        for band in &mut self.late {
            if let Some(list) = band.ready.take() {
                *band
                    .spare
                    .get_mut()
                    .unwrap_or_else(std::sync::PoisonError::into_inner) = list;
            }
        }
    }

    /// The chunk number and index in it of setup `id`.
    #[inline(always)]
    fn split(&self, id: u32) -> (usize, usize) {
        (
            (id >> self.local_bits) as usize,
            (id & ((1 << self.local_bits) - 1)) as usize,
        )
    }

    /// The chunk and index of setup `id`.
    #[inline]
    fn locate(&self, id: u32) -> (&Chunk, usize) {
        let (c, i) = self.split(id);
        (&self.chunks[c], i)
    }

    /// Setup `id` (or late face `id`'s).
    #[inline]
    fn setup(&self, id: u32) -> &Setup {
        if let Some(l) = self.late(id) {
            return &l.setup;
        }
        let (c, i) = self.locate(id);
        &c.setups[i]
    }

    /// The triangle setup `id` (or late face `id`) came from.
    #[inline]
    fn draw(&self, id: u32) -> Draw {
        if let Some(l) = self.late(id) {
            return l.draw;
        }
        let (c, i) = self.locate(id);
        c.draws[i]
    }

    /// The attribute planes of setup `id` (or late face `id`).
    #[inline]
    fn attrs(&self, id: u32) -> &[Plane] {
        if let Some(l) = self.late(id) {
            return &l.attrs[..self.n_attrs];
        }
        let (c, i) = self.locate(id);
        &c.attrs[i * self.n_attrs..(i + 1) * self.n_attrs]
    }

    /// The first id past every setup's (the spheres' first id).
    fn end_id(&self) -> usize {
        self.used << self.local_bits
    }

    /// Every setup id in draw order.
    fn ids(&self) -> impl Iterator<Item = u32> + '_ {
        self.chunks[..self.used]
            .iter()
            .enumerate()
            .flat_map(|(k, c)| {
                let base = u32::try_from(k).unwrap_or(0) << self.local_bits;
                (0..c.setups.len()).map(move |i| base | u32::try_from(i).unwrap_or(0))
            })
    }
}

/// Whether back faces of `model` can be culled without changing the image:
/// a closed, outward-oriented mesh entirely beyond the near plane (so the
/// eye is outside it and no cut shows its inside).
pub fn auto_cull_is_safe(model: &WorldModel, clip_from_world: &DMat4, near: f64) -> bool {
    let beyond = |p: &glam::DVec3| (*clip_from_world * p.extend(1.0)).w > near;
    // `w` is affine in the world point: if the box's corners are beyond
    // the near plane, so is every vertex inside it.
    model.closed_outward
        && (model
            .bounds
            .is_some_and(|b| box_corners(b).iter().all(beyond))
            || model.positions64.iter().all(beyond))
}

/// The eight corners of a box.
fn box_corners((lo, hi): (glam::DVec3, glam::DVec3)) -> [glam::DVec3; 8] {
    [0, 1, 2, 3, 4, 5, 6, 7].map(|k| {
        glam::DVec3::new(
            if k & 1 == 0 { lo.x } else { hi.x },
            if k & 2 == 0 { lo.y } else { hi.y },
            if k & 4 == 0 { lo.z } else { hi.z },
        )
    })
}

/// Whether every vertex of `model` is outside one plane of the clip
/// volume, proven from its bounding box (planes are affine in the world
/// point): then every triangle is rejected, so none need be looked at.
fn outside_volume(model: &WorldModel, clip_from_world: &DMat4, volume: &ClipVolume) -> bool {
    let Some(b) = model.bounds else {
        return true;
    };
    box_corners(b).iter().fold(u8::MAX, |acc, p| {
        acc & outcode(volume, *clip_from_world * p.extend(1.0))
    }) != 0
}

/// Bit k set: `clip` is outside plane k of [`ClipVolume::distances`].
#[inline]
fn outcode(volume: &ClipVolume, clip: DVec4) -> u8 {
    volume
        .distances(clip)
        .iter()
        .enumerate()
        .fold(0u8, |acc, (k, &d)| acc | (u8::from(d < 0.0) << k))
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

/// A renderer that keeps its thread pool and every buffer between frames
/// (a viewer or a benchmark makes one and renders many frames with it: after
/// the first frame of a size, a frame allocates nothing but what
/// supersampled flat shading or `want_surfaces` ask for).
pub struct Renderer {
    pool: Option<rayon::ThreadPool>,
    scratch: Scratch,
}

/// How far the frame a [`Renderer`] is making has got: pixel rows finished
/// of the frame's rows (read from another thread while it renders, for a
/// progress display; no effect on any byte).
#[derive(Debug, Default)]
pub struct Progress {
    rows_done: AtomicU64,
    rows: AtomicU64,
}

impl Progress {
    /// Pixel rows finished and the frame's rows (0 and 0 before the first
    /// frame's band pass starts).
    pub fn rows(&self) -> (u64, u64) {
        (
            self.rows_done.load(Ordering::Relaxed),
            self.rows.load(Ordering::Relaxed),
        )
    }

    fn start(&self, rows: u32) {
        self.rows_done.store(0, Ordering::Relaxed);
        self.rows.store(u64::from(rows), Ordering::Relaxed);
    }

    fn finished(&self, rows: usize) {
        self.rows_done.fetch_add(rows as u64, Ordering::Relaxed);
    }
}

/// The buffers a [`Renderer`] reuses.
#[derive(Default)]
struct Scratch {
    /// Shared with [`Renderer::progress`]'s callers.
    progress: std::sync::Arc<Progress>,
    verts: Vec<TransformedVertex>,
    set: Frameset,
    /// One band buffer per worker thread.
    bands: Vec<std::sync::Mutex<Band>>,
    /// Flat colours, per face slot and side (`generation << 24 | RGB`).
    flat: Vec<std::sync::atomic::AtomicU32>,
    /// This frame's generation of `flat`, 1..=255.
    flat_gen: u8,
    /// Supersampled flat colours, per face slot and side.
    flat_floats: Vec<OnceLock<Vec3>>,
    /// The lights seen from the eye.
    lights: Vec<EyeLight>,
    /// Per model, what its chunks need.
    model_frames: Vec<ModelFrame>,
    /// Gouraud with [`Options::vertex_light_table`]: the clamped colours,
    /// front then back, of every [`crate::prepare::LightKey`] of the models
    /// (each model's from its [`ModelFrame::light_base`]; a model rejected
    /// whole keeps stale ones, never read).
    vertex_light: Vec<[f32; ATTRS]>,
    /// The world whose back faces tied a depth when drawn last
    /// ([`Options::hide_backs`]), by its models' and triangles' counts, and
    /// how many frames since: double-sided geometry ties in every frame, so
    /// that world's next frames are drawn in order at once rather than
    /// twice, until `TIE_FRAMES` have passed (a tie at one view, say a
    /// vertex on a sample centre, does not switch it off for good).
    backs_tie: Option<((usize, usize), u32)>,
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
        Renderer {
            pool,
            scratch: Scratch::default(),
        }
    }

    /// The worker threads frames really run on: the renderer's own pool's,
    /// or (for 0, or where that pool could not be started) rayon's global
    /// pool's.
    pub fn threads(&self) -> usize {
        self.pool.as_ref().map_or_else(
            rayon::current_num_threads,
            rayon::ThreadPool::current_num_threads,
        )
    }

    /// A handle on the progress of the frame being rendered (the same for
    /// every frame of this renderer): another thread may poll it.
    pub fn progress(&self) -> std::sync::Arc<Progress> {
        std::sync::Arc::clone(&self.scratch.progress)
    }

    /// Renders one frame (`options.threads` is ignored: the renderer's
    /// own pool is used).
    pub fn render(&mut self, scene: &Scene, world: &World, options: &Options) -> (Frame, Stats) {
        let mut frame = Frame::new(0, 0);
        let stats = self.render_into(scene, world, options, &mut frame);
        (frame, stats)
    }

    /// Renders one frame into `frame`, reusing its buffer.
    pub fn render_into(
        &mut self,
        scene: &Scene,
        world: &World,
        options: &Options,
        frame: &mut Frame,
    ) -> Stats {
        self.run(scene, world, options, false, frame).0
    }

    /// [`Renderer::render`] with the per-sample winners.
    pub fn render_surfaces(
        &mut self,
        scene: &Scene,
        world: &World,
        options: &Options,
        want_surfaces: bool,
    ) -> (Frame, Stats, Vec<Surface>) {
        let mut frame = Frame::new(0, 0);
        let (stats, surfaces) = self.run(scene, world, options, want_surfaces, &mut frame);
        (frame, stats, surfaces)
    }

    fn run(
        &mut self,
        scene: &Scene,
        world: &World,
        options: &Options,
        want_surfaces: bool,
        frame: &mut Frame,
    ) -> (Stats, Vec<Surface>) {
        let scratch = &mut self.scratch;
        match &self.pool {
            Some(pool) => {
                pool.install(|| render_inner(scene, world, options, want_surfaces, scratch, frame))
            }
            None => render_inner(scene, world, options, want_surfaces, scratch, frame),
        }
    }
}

/// How many frames of a world whose back faces tied are drawn in order
/// before [`Options::hide_backs`] is tried on it again.
const TIE_FRAMES: u32 = 32;

fn render_inner(
    scene: &Scene,
    world: &World,
    options: &Options,
    want_surfaces: bool,
    scratch: &mut Scratch,
    frame: &mut Frame,
) -> (Stats, Vec<Surface>) {
    let world_key = (
        world.models.len(),
        world
            .models
            .iter()
            .map(|m| m.triangles.len())
            .sum::<usize>(),
    );
    let in_order_now = match scratch.backs_tie.as_mut() {
        Some((key, frames)) if options.hide_backs && *key == world_key => {
            *frames += 1;
            *frames <= TIE_FRAMES
        }
        _ => false,
    };
    if options.hide_backs && !in_order_now && scratch.backs_tie.is_some_and(|t| t.0 == world_key) {
        // Tried again after `TIE_FRAMES`.
        scratch.backs_tie = None;
    }
    if in_order_now {
        let in_order = Options {
            hide_backs: false,
            ..*options
        };
        return render_inner(scene, world, &in_order, want_surfaces, scratch, frame);
    }
    let grid = Grid::new(scene.width, scene.height, scene.samples);
    let clip_from_world = transform::clip_from_world(&scene.camera, scene.width, scene.height);
    let terms = if options.skip_terms {
        needed_terms(scene, world)
    } else {
        Terms::ALL
    };
    let ctx = ShadeContext::reusing(scene, world, terms, std::mem::take(&mut scratch.lights));
    let mut stats = Stats::default();
    let rows_per_band = band_rows(scene, options);
    let band_sample_rows = i64::from(rows_per_band) * i64::from(scene.samples);
    let n_bands = scene.height.div_ceil(rows_per_band) as usize;
    let direct = direct_flat(scene, options, want_surfaces);
    // One flag for the setup loop (which keeps the back faces and their
    // triangles) and the bands (which set them up late): they must agree.
    let late = options.hide_backs && late_backs(scene, options, direct, want_surfaces, n_bands);
    scratch.progress.start(scene.height);
    let light_table = build_setups(
        &ctx,
        &grid,
        &clip_from_world,
        options,
        band_sample_rows,
        n_bands,
        direct && options.eager_front,
        !direct,
        (direct && options.hide_backs) || late,
        scratch,
        &mut stats,
    );
    frame.resize(scene.width, scene.height);
    let spheres = sphere::prepare_spheres(scene, &clip_from_world);
    let threads = rayon::current_num_threads().max(1);
    if scratch.bands.len() < threads {
        scratch.bands.resize_with(threads, Default::default);
    }
    let Scratch {
        progress,
        set,
        bands,
        flat,
        flat_gen,
        flat_floats,
        model_frames,
        vertex_light,
        ..
    } = scratch;
    let set = &*set;
    let base = Surfaces {
        set,
        ctx: &ctx,
        prefetch: options.prefetch,
    };
    let pass = Bands {
        grid: &grid,
        set,
        spheres: &spheres,
        scene,
        options,
        rows_per_band,
        direct,
        buffers: bands,
        progress,
        tie: std::sync::atomic::AtomicBool::new(false),
        culled_shows: std::sync::atomic::AtomicBool::new(false),
        late: late.then(|| LateSource {
            ctx: &ctx,
            frames: model_frames,
            vertex_light: light_table.then_some(&vertex_light[..]),
            one_side: options.one_side,
        }),
        late_full: std::sync::atomic::AtomicBool::new(false),
        ids: want_surfaces.then(|| {
            std::sync::Mutex::new(vec![
                NONE;
                usize::try_from(grid.rows * grid.cols).unwrap_or(0)
            ])
        }),
    };
    let end = set.end_id();
    match scene.shading {
        Shading::Flat => {
            let slots: usize = world.models.iter().map(|m| m.faces.len()).sum();
            // A cell holds `generation << 24 | RGB`: only this frame's
            // generation is valid, so the cells are zeroed only when the
            // generation wraps (every 255 frames) or their number changes.
            *flat_gen = *flat_gen % 255 + 1;
            if *flat_gen == 1 || flat.len() != slots * 2 {
                flat.clear();
                flat.resize_with(slots * 2, Default::default);
                *flat_gen = 1;
            }
            let n_floats = if scene.samples > 1 { slots * 2 } else { 0 };
            flat_floats.resize_with(n_floats, OnceLock::new);
            for cell in flat_floats.iter_mut() {
                cell.take();
            }
            let shader = FlatShader::new(
                base,
                &flat[..slots * 2],
                u32::from(*flat_gen),
                &flat_floats[..n_floats],
            );
            if !options.lazy_flat {
                shader.precompute_all();
            }
            pass.run(
                &sphere::WithSpheres::new(&shader, &spheres, &ctx, end),
                frame,
                &mut stats,
            );
            stats.faces_shaded += shader.computed.load(Ordering::Relaxed);
        }
        Shading::Faceted => {
            let shader = PixelShader::<false> { s: base };
            pass.run(
                &sphere::WithSpheres::new(&shader, &spheres, &ctx, end),
                frame,
                &mut stats,
            );
        }
        Shading::Phong => {
            let shader = PixelShader::<true> { s: base };
            pass.run(
                &sphere::WithSpheres::new(&shader, &spheres, &ctx, end),
                frame,
                &mut stats,
            );
        }
        Shading::Gouraud => {
            let shader = GouraudShader { s: base };
            pass.run(
                &sphere::WithSpheres::new(&shader, &spheres, &ctx, end),
                frame,
                &mut stats,
            );
        }
    }
    let surfaces = match pass.ids {
        None => Vec::new(),
        Some(ids) => {
            let ids = ids
                .into_inner()
                .unwrap_or_else(std::sync::PoisonError::into_inner);
            ids.iter().map(|&id| surface_of(set, end, id)).collect()
        }
    };
    // A back face drawn out of order tied a depth (the draw order decides
    // who wins), or one that `auto` culled could have shown (snapping can
    // make a back face of a closed mesh poke through, at a silhouette):
    // the frame is drawn again in order, or without culling.
    let tie = pass.tie.load(Ordering::Relaxed);
    let culled_shows = pass.culled_shows.load(Ordering::Relaxed);
    let late_full = pass.late_full.load(Ordering::Relaxed);
    scratch.lights = ctx.lights;
    if tie {
        scratch.backs_tie = Some((world_key, 0));
    }
    if tie || culled_shows || late_full {
        let again = Options {
            hide_backs: options.hide_backs && !tie && !late_full,
            auto_cull: options.auto_cull && !culled_shows,
            ..*options
        };
        return render_inner(scene, world, &again, want_surfaces, scratch, frame);
    }
    (stats, surfaces)
}

/// What surface id `id` is (`end`: the first sphere id).
fn surface_of(set: &Frameset, end: usize, id: u32) -> Surface {
    let i = id as usize;
    if id == NONE {
        Surface::Background
    } else if i < end {
        let d = set.draw(id);
        Surface::Face(FaceId {
            model: d.model,
            face: d.face,
        })
    } else {
        Surface::Sphere(u32::try_from(i - end).unwrap_or(u32::MAX))
    }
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
        ShadeContext::reusing(scene, world, terms, Vec::new())
    }

    /// [`ShadeContext::new`] keeping the eye lights in `lights` (a buffer
    /// of an earlier frame, so that a frame need not allocate).
    pub fn reusing(
        scene: &'a Scene,
        world: &'a World,
        terms: Terms,
        mut lights: Vec<EyeLight>,
    ) -> ShadeContext<'a> {
        let eye = scene.camera.eye.as_dvec3();
        lights.clear();
        lights.extend(scene.lights.iter().map(|l| EyeLight::new(l, eye)));
        ShadeContext {
            scene,
            world,
            terms,
            eye,
            lights,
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

    /// The bytes (red, green, blue lanes) of lanes `..live` of `points`,
    /// clamped and rounded, lit together by [`phong_from_eye_x4`] (lane 0
    /// is first copied into the unlit lanes): the bits of
    /// [`ShadeContext::phong_from_eye`], [`clamp01`] and [`to_u8`] per lane.
    #[inline(always)]
    fn phong_bytes_x4(&self, points: &mut Points4<'_>, live: usize) -> [[u8; 4]; 3] {
        points.repeat_first_past(live);
        phong_from_eye_x4(points, live, self.scene.ambient, &self.lights, self.terms)
            .map(clamped_u8_x4)
    }

    fn material(&self, d: Draw) -> &Material {
        &self.world.models[d.model as usize].materials[d.material as usize]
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
/// eye, wherever the model is; infinite beyond `f32::MAX`, where the setup
/// takes the f64 value instead, see [`position_overflowed`]), phong also
/// its normal, gouraud its clamped colours (front and back) lit at
/// `P - eye` in f64.
///
/// `side`: for gouraud, which side's colours to light (`None`: both; the
/// other side's stay 0, for a triangle known to show only one side).
/// `lit`: for gouraud, the model's part of the frame's vertex light table
/// (`Scratch::vertex_light`), read instead of lighting when given.
fn corner_attrs(
    ctx: &ShadeContext<'_>,
    model: &WorldModel,
    corner: usize,
    face: u32,
    side: Option<bool>,
    lit: Option<&[[f32; ATTRS]]>,
) -> [f32; ATTRS] {
    let vertex = model.corner_vertex[corner] as usize;
    corner_attrs_at(ctx, model, vertex, corner, face, side, lit)
}

/// [`corner_attrs`] of a corner whose vertex index (`corner_vertex[corner]`)
/// is known, inlined into the setup loop.
#[inline(always)]
fn corner_attrs_at(
    ctx: &ShadeContext<'_>,
    model: &WorldModel,
    vertex: usize,
    corner: usize,
    face: u32,
    side: Option<bool>,
    lit: Option<&[[f32; ATTRS]]>,
) -> [f32; ATTRS] {
    // `corner_from_eye`, from the vertex index.
    let from_eye = || model.positions64[vertex] - ctx.eye;
    let mut a = [0.0f32; ATTRS];
    match ctx.scene.shading {
        Shading::Flat => {}
        Shading::Faceted => a[..3].copy_from_slice(&from_eye().as_vec3().to_array()),
        Shading::Phong => {
            a[..3].copy_from_slice(&from_eye().as_vec3().to_array());
            a[3..].copy_from_slice(&model.corner_normals[corner].to_array());
        }
        Shading::Gouraud => {
            if let Some(table) = lit {
                // `light_vertices` made these from the same p, n and m.
                let c = &table[model.corner_slot[corner] as usize];
                if side != Some(true) {
                    a[..3].copy_from_slice(&c[..3]);
                }
                if side != Some(false) {
                    a[3..].copy_from_slice(&c[3..]);
                }
                return a;
            }
            let p = from_eye();
            let n = model.corner_normals[corner];
            let f = &model.faces[face as usize];
            let m = &model.materials[f.material as usize];
            if side != Some(true) {
                a[..3].copy_from_slice(&clamp01(ctx.phong_from_eye(p, n, m)).to_array());
            }
            if side != Some(false) {
                a[3..].copy_from_slice(&clamp01(ctx.phong_from_eye(p, -n, m)).to_array());
            }
        }
    }
    a
}

/// The attributes over `w` of an unclipped triangle's corners (vertex
/// indices `vi`, screen vertices `sv`): [`corner_attrs`] times `1/w` (out
/// of line, once a triangle, with the corners' look-ups inlined).
#[inline(never)]
fn triangle_attrs(
    ctx: &ShadeContext<'_>,
    model: &WorldModel,
    tri: &WorldTriangle,
    vi: [u32; 3],
    sv: &[ScreenVertex; 3],
    side: Option<bool>,
    lit: Option<&[[f32; ATTRS]]>,
) -> [[f64; ATTRS]; 3] {
    let mut a = [[0.0; ATTRS]; 3];
    for k in 0..3 {
        let raw = corner_attrs_at(
            ctx,
            model,
            vi[k] as usize,
            tri.corners[k] as usize,
            tri.face,
            side,
            lit,
        );
        a[k] = raw.map(|x| f64::from(x) * sv[k].inv_w);
        if position_overflowed(ctx.scene.shading, &raw) {
            let from_eye = model.positions64[vi[k] as usize] - ctx.eye;
            position_over_w_in_f64(&mut a[k], from_eye, sv[k].inv_w);
        }
    }
    a
}

/// Whether a mode's first three attributes are `P - eye` (faceted and
/// phong).
fn carries_position(shading: Shading) -> bool {
    matches!(shading, Shading::Faceted | Shading::Phong)
}

/// Whether `P - eye` as carried in f32 (`attrs[..3]`, faceted and phong)
/// is not finite, though every corner is: a corner more than `f32::MAX`
/// from the eye (on some axis), or an f32 interpolation between two
/// corners that overflowed. Never true where the f32 values are finite,
/// so every image made from those keeps its bytes.
#[inline(always)]
fn position_overflowed(shading: Shading, attrs: &[f32; ATTRS]) -> bool {
    carries_position(shading)
        && !(attrs[0].is_finite() & attrs[1].is_finite() & attrs[2].is_finite())
}

/// Where [`position_overflowed`]: `P - eye` over `w` from `from_eye`, the
/// same point in f64.
#[cold]
#[inline(never)]
fn position_over_w_in_f64(over_w: &mut [f64; ATTRS], from_eye: DVec3, inv_w: f64) {
    for (o, p) in over_w[..3].iter_mut().zip(from_eye.to_array()) {
        *o = p * inv_w;
    }
}

/// How many attribute planes a mode needs.
fn attr_count(shading: Shading) -> usize {
    match shading {
        Shading::Flat => 0,
        Shading::Faceted => 3,
        Shading::Phong | Shading::Gouraud => 6,
    }
}

/// Triangles a chunk sets up, at most (it may grow, for more than ~268 M
/// triangles, so that ids fit 32 bits).
const CHUNK: usize = 2048;

/// Per model, what its chunks need this frame.
#[derive(Debug, Clone, Copy)]
struct ModelFrame {
    /// Every triangle is outside the clip volume (by the bounding box).
    outside: bool,
    cull_back: bool,
    /// The culling is `auto`'s: each culled back face is kept to be
    /// checked ([`Chunk::culled`]).
    check_culled: bool,
    slot_base: u32,
    vert_base: usize,
    tri_base: usize,
    /// Where its [`WorldModel::light_keys`]' colours start in
    /// `Scratch::vertex_light`.
    light_base: usize,
}

impl ModelFrame {
    /// The part of the frame's vertex light table that `model` (this
    /// frame's model) reads.
    #[inline]
    fn vertex_light<'t>(
        &self,
        table: &'t [[f32; ATTRS]],
        model: &WorldModel,
    ) -> &'t [[f32; ATTRS]] {
        &table[self.light_base..self.light_base + model.light_keys.len()]
    }
}

/// Transforms every vertex and sets up every triangle of the frame into
/// `set` (in parallel chunks, in draw order), binning each setup into the
/// bands of `band_sample_rows` sample rows its rows touch. Returns whether
/// the corners read the frame's vertex light table (gouraud, filled here).
#[allow(clippy::too_many_arguments)]
fn build_setups(
    ctx: &ShadeContext<'_>,
    grid: &Grid,
    clip_from_world: &DMat4,
    options: &Options,
    band_sample_rows: i64,
    n_bands: usize,
    eager_front: bool,
    keep_draws: bool,
    defer_backs: bool,
    scratch: &mut Scratch,
    stats: &mut Stats,
) -> bool {
    let scene = ctx.scene;
    let volume = ClipVolume {
        near: f64::from(scene.camera.near),
        far: f64::from(scene.camera.far),
        width: f64::from(scene.width),
        height: f64::from(scene.height),
    };
    let models = &ctx.world.models;
    let mut frames = std::mem::take(&mut scratch.model_frames);
    frames.clear();
    let (mut slot_base, mut vert_base, mut tri_base, mut light_base) =
        (0u32, 0usize, 0usize, 0usize);
    for model in models {
        let cull_back = match scene.cull {
            Cull::None => false,
            Cull::Back => true,
            Cull::Auto => {
                options.auto_cull && auto_cull_is_safe(model, clip_from_world, volume.near)
            }
        };
        frames.push(ModelFrame {
            outside: options.bounds_reject && outside_volume(model, clip_from_world, &volume),
            cull_back,
            check_culled: cull_back && scene.cull == Cull::Auto,
            slot_base,
            vert_base,
            tri_base,
            light_base,
        });
        slot_base = slot_base.saturating_add(u32::try_from(model.faces.len()).unwrap_or(u32::MAX));
        vert_base += model.positions64.len();
        tri_base += model.triangles.len();
        light_base += model.light_keys.len();
    }
    // Step 1: every vertex once: which planes it is outside and (inside
    // all of them) its snapped screen position.
    let verts = &mut scratch.verts;
    verts.resize(vert_base, TransformedVertex::default());
    let xf = VertexTransform::new(clip_from_world, &volume);
    for (model, mf) in models.iter().zip(&frames).filter(|(_, mf)| !mf.outside) {
        verts[mf.vert_base..mf.vert_base + model.positions64.len()]
            .par_chunks_mut(4096)
            .zip(model.positions64.par_chunks(4096))
            .for_each(|(out, ps)| {
                // A copy of its own, so that its rows stay in registers.
                let rows = xf;
                for (o, p) in out.iter_mut().zip(ps) {
                    *o = rows.apply(*p);
                }
            });
    }
    scratch.set.touched = touched_bounds(models, &frames, clip_from_world, &volume, grid.samples);
    // Gouraud: every distinct vertex colour once, both sides (in parallel).
    let light_table = options.vertex_light_table
        && scene.shading == Shading::Gouraud
        && models
            .iter()
            .all(|m| m.corner_slot.len() == m.corner_positions.len());
    if light_table {
        light_vertices(ctx, &frames, light_base, &mut scratch.vertex_light);
    }
    let vertex_light = &scratch.vertex_light;
    // Step 2: the triangles in chunks (in parallel), each chunk's setups
    // in draw order and binned.
    let mut chunk = CHUNK;
    let local_bits = loop {
        let bits = (chunk * 8).trailing_zeros();
        let n = tri_base.div_ceil(chunk);
        if (n as u64) << bits < (1u64 << 31) {
            break bits;
        }
        chunk *= 2;
    };
    let n_chunks = tri_base.div_ceil(chunk);
    let set = &mut scratch.set;
    if defer_backs && keep_draws {
        set.reset_late(n_bands);
    }
    set.n_attrs = attr_count(scene.shading);
    set.local_bits = local_bits;
    set.used = n_chunks;
    if set.chunks.len() < n_chunks {
        set.chunks.resize_with(n_chunks, Chunk::default);
    }
    let job = ChunkJob {
        ctx,
        grid,
        volume: &volume,
        clip_from_world,
        frames: &frames,
        verts,
        n_attrs: set.n_attrs,
        band_sample_rows: u32::try_from(band_sample_rows).unwrap_or(u32::MAX).max(1),
        n_bands,
        one_side: options.one_side,
        eager_front,
        keep_draws,
        defer_backs,
        vertex_light: light_table.then_some(&vertex_light[..]),
        prefetch: options.prefetch,
    };
    set.chunks[..n_chunks]
        .par_iter_mut()
        .enumerate()
        .for_each(|(k, out)| job.run(k * chunk..((k + 1) * chunk).min(tri_base), out));
    for c in &set.chunks[..n_chunks] {
        stats.triangles_in += c.stats.triangles_in;
        stats.culled += c.stats.culled;
        stats.clipped += c.stats.clipped;
        stats.rejected += c.stats.rejected;
        stats.drawn += c.stats.drawn;
        stats.faces_shaded += c.stats.faces_shaded;
    }
    scratch.model_frames = frames;
    light_table
}

/// The sample columns and rows (inclusive) that hold the bounds of every
/// triangle of the frame, from the models' bounding boxes: `None` (any
/// sample) where a box reaches the eye's plane or rounding could move a
/// vertex by a pixel.
///
/// Every point of a box beyond the eye's plane projects inside the hull
/// of its eight projected corners, and a triangle's vertices, clipped or
/// not, are such points. Each clip coordinate of a point of the box (a
/// corner here, a vertex in [`VertexTransform::apply`], in any order of
/// the sums) is within `e = 8 eps (|m0 x| + |m1 y| + |m2 z| + |m3|)`, at
/// the box's largest magnitudes, of its exact value; the bound on the
/// projection's error that follows is added four times (the corner's and
/// the vertex's, which clipping's interpolation can double), and two
/// pixels more for snapping and the sample centres.
fn touched_bounds(
    models: &[WorldModel],
    frames: &[ModelFrame],
    m: &DMat4,
    volume: &ClipVolume,
    samples: u32,
) -> Option<[i64; 4]> {
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for (model, _) in models.iter().zip(frames).filter(|(_, mf)| !mf.outside) {
        let Some(b) = model.bounds else {
            continue;
        };
        let mag = b.0.abs().max(b.1.abs());
        let err = |k: usize| {
            8.0 * f64::EPSILON
                * (m.x_axis[k].abs() * mag.x
                    + m.y_axis[k].abs() * mag.y
                    + m.z_axis[k].abs() * mag.z
                    + m.w_axis[k].abs())
        };
        let (ex, ey, ew) = (err(0), err(1), err(3));
        let clips = box_corners(b).map(|c| *m * c.extend(1.0));
        // The smallest w anywhere in the box, after rounding (w is affine).
        let w_lo = clips.iter().map(|c| c.w).fold(f64::INFINITY, f64::min) - ew;
        if !(w_lo > 0.0 && w_lo.is_finite()) {
            return None;
        }
        // |x / w| and |y / w| anywhere in the box (exactly: within the
        // corners' hull).
        let ax = clips
            .iter()
            .map(|c| (c.x.abs() + ex) / w_lo)
            .fold(0.0, f64::max);
        let ay = clips
            .iter()
            .map(|c| (c.y.abs() + ey) / w_lo)
            .fold(0.0, f64::max);
        // x~/w~ - x/w = dx/w~ - (x/w) dw/w~, with w~ at least `w_lo - ew`
        // at any point of the box. Four times that bound, in pixels: a
        // corner's projection, and a vertex's, whose clip coordinates a
        // clip's interpolation can round by about as much again; and the
        // final operations' rounding.
        let w_lo = w_lo - ew;
        if w_lo.is_nan() || w_lo <= 0.0 {
            return None;
        }
        let dx = 4.0 * (ex + ax * ew) / w_lo * 0.5 * volume.width
            + 8.0 * f64::EPSILON * (ax + 1.0) * volume.width;
        let dy = 4.0 * (ey + ay * ew) / w_lo * 0.5 * volume.height
            + 8.0 * f64::EPSILON * (ay + 1.0) * volume.height;
        if !(dx < 1.0 && dy < 1.0) {
            return None;
        }
        for c in &clips {
            let (px, py) = transform::pixel_from_ndc(c.x / c.w, c.y / c.w, 1, 1);
            let (px, py) = (px * volume.width, py * volume.height);
            x0 = x0.min(px - dx - 2.0);
            x1 = x1.max(px + dx + 2.0);
            y0 = y0.min(py - dy - 2.0);
            y1 = y1.max(py + dy + 2.0);
        }
    }
    if !(x0.is_finite() && x1.is_finite() && y0.is_finite() && y1.is_finite()) {
        // No model to draw: an empty rectangle (or a non-finite corner:
        // every sample).
        return (x0 == f64::INFINITY && x1 == f64::NEG_INFINITY).then_some([1, 0, 1, 0]);
    }
    // Pixels to sample columns and rows, outward; far beyond the grid
    // is clipped by the band.
    let s = f64::from(samples);
    #[allow(clippy::cast_possible_truncation)]
    let to = |v: f64| (v * s).clamp(-1e15, 1e15) as i64;
    Some([to(x0.floor()), to(x1.ceil()), to(y0.floor()), to(y1.ceil())])
}

/// Fills `table` (grown to `n` entries, kept between frames) with the
/// clamped gouraud colours of every [`crate::prepare::LightKey`] of every
/// model not rejected whole: front (`n`) then back (`-n`), lit at the
/// vertex's `P - eye` in f64 with the face's material, exactly what
/// [`corner_attrs_at`] lights for a corner of that key.
fn light_vertices(
    ctx: &ShadeContext<'_>,
    frames: &[ModelFrame],
    n: usize,
    table: &mut Vec<[f32; ATTRS]>,
) {
    if table.len() < n {
        table.resize(n, [0.0; ATTRS]);
    }
    for (model, mf) in ctx.world.models.iter().zip(frames) {
        if mf.outside {
            continue;
        }
        let keys = &model.light_keys;
        table[mf.light_base..mf.light_base + keys.len()]
            .par_chunks_mut(1024)
            .zip(keys.par_chunks(1024))
            .for_each(|(out, keys)| {
                for (o, k) in out.iter_mut().zip(keys) {
                    let p = model.positions64[k.vertex as usize] - ctx.eye;
                    let m = &model.materials[k.material as usize];
                    // Both sides share the view and light vectors.
                    let (front, back) = phong_from_eye_two_sided(
                        p,
                        k.normal,
                        m,
                        ctx.scene.ambient,
                        &ctx.lights,
                        ctx.terms,
                    );
                    let (front, back) = (clamp01(front), clamp01(back));
                    *o = [front.x, front.y, front.z, back.x, back.y, back.z];
                }
            });
    }
}

/// The frame's vertex transform: the rows of `clip_from_world` that the
/// outcode and the projection read (x, y and w: clip z is never read) and
/// the clip volume's constants, so that [`VertexTransform::apply`] does
/// only the arithmetic [`transform_vertex`] does, operation for operation.
#[derive(Debug, Clone, Copy)]
struct VertexTransform {
    x: [f64; 4],
    y: [f64; 4],
    w: [f64; 4],
    near: f64,
    far: f64,
    width: f64,
    height: f64,
    /// `width + GUARD_PX`, as [`ClipVolume::distances`] forms it.
    right: f64,
    /// `height + GUARD_PX`.
    bottom: f64,
}

impl VertexTransform {
    fn new(clip_from_world: &DMat4, volume: &ClipVolume) -> VertexTransform {
        let m = clip_from_world;
        let row = |k: usize| [m.x_axis[k], m.y_axis[k], m.z_axis[k], m.w_axis[k]];
        VertexTransform {
            x: row(0),
            y: row(1),
            w: row(3),
            near: volume.near,
            far: volume.far,
            width: volume.width,
            height: volume.height,
            right: volume.width + GUARD_PX,
            bottom: volume.height + GUARD_PX,
        }
    }

    /// [`transform_vertex`], the same bits: glam's `m * p.extend(1.0)` is
    /// `((m0 x + m1 y) + m2 z) + m3 * 1` per row (and `m3 * 1` is `m3`);
    /// each of [`ClipVolume::distances`]' `a - b < 0` is `a < b` (and
    /// `a + b < 0` is `a < -b`), exactly, for every IEEE value (a difference
    /// rounds to zero only when it is zero); the projection is [`project`]'s
    /// with `pixel_from_ndc`'s `* 1.0` left out (exact).
    #[inline(always)]
    fn apply(&self, p: DVec3) -> TransformedVertex {
        let row = |r: &[f64; 4]| r[0] * p.x + r[1] * p.y + r[2] * p.z + r[3];
        let (x, y, w) = (row(&self.x), row(&self.y), row(&self.w));
        let px_w = (x + w) * 0.5 * self.width;
        let py_w = (w - y) * 0.5 * self.height;
        let g_w = GUARD_PX * w;
        let code = u8::from(w < self.near)
            | (u8::from(self.far < w) << 1)
            | (u8::from(px_w < -g_w) << 2)
            | (u8::from(self.right * w < px_w) << 3)
            | (u8::from(py_w < -g_w) << 4)
            | (u8::from(self.bottom * w < py_w) << 5);
        if code != 0 {
            return TransformedVertex {
                code,
                ..TransformedVertex::default()
            };
        }
        let inv_w = 1.0 / w;
        let px = (x * inv_w + 1.0) * 0.5;
        let py = (1.0 - y * inv_w) * 0.5;
        TransformedVertex {
            x: snap_i32(px * self.width),
            y: snap_i32(py * self.height),
            inv_w,
            code,
        }
    }
}

/// [`SubPx::snap`] as the `i32` a [`TransformedVertex`] keeps, rounding
/// without a call: below 2^52 in magnitude (so below 2^63, and with its
/// fraction exact) `v - trunc(v)` is exact and says which way half away
/// from zero goes; anything else (huge, infinite, NaN) takes `snap` itself.
#[inline(always)]
#[allow(clippy::cast_possible_truncation, clippy::cast_precision_loss)]
fn snap_i32(px: f64) -> i32 {
    const LIMIT: i64 = (MAX_ABS_PX as i64) * SUBPX;
    let v = px * SUBPX as f64;
    if v.abs() < 4_503_599_627_370_496.0 {
        let t = v as i64;
        let f = v - t as f64;
        let r = t + i64::from(f >= 0.5) - i64::from(f <= -0.5);
        // Below 2^25 in magnitude after the clamp (fixed.rs).
        r.clamp(-LIMIT, LIMIT) as i32
    } else {
        SubPx::snap(px).0 as i32
    }
}

/// One vertex for one frame: outcode and, inside every plane, its snapped
/// screen position (the plain twin of [`VertexTransform::apply`]).
#[cfg(test)]
fn transform_vertex(
    clip_from_world: &DMat4,
    volume: &ClipVolume,
    p: glam::DVec3,
) -> TransformedVertex {
    let clip = *clip_from_world * p.extend(1.0);
    let code = outcode(volume, clip);
    if code != 0 {
        return TransformedVertex {
            code,
            ..TransformedVertex::default()
        };
    }
    let sv = project(clip, volume);
    #[allow(clippy::cast_possible_truncation)]
    TransformedVertex {
        // Snapped coordinates are below 2^25 (fixed.rs).
        x: sv.x.0 as i32,
        y: sv.y.0 as i32,
        inv_w: sv.inv_w,
        code,
    }
}

/// A world vertex transformed for one frame.
#[derive(Debug, Clone, Copy, Default)]
struct TransformedVertex {
    /// Snapped screen position, 1/256 pixel (when `code == 0`).
    x: i32,
    y: i32,
    /// `1/w` (when `code == 0`).
    inv_w: f64,
    /// Bit k set: outside plane k of [`ClipVolume::distances`].
    code: u8,
}

impl TransformedVertex {
    fn screen(&self) -> ScreenVertex {
        ScreenVertex {
            x: SubPx(i64::from(self.x)),
            y: SubPx(i64::from(self.y)),
            inv_w: self.inv_w,
        }
    }
}

/// What setting up a run of triangles needs.
struct ChunkJob<'a> {
    ctx: &'a ShadeContext<'a>,
    grid: &'a Grid,
    volume: &'a ClipVolume,
    clip_from_world: &'a DMat4,
    frames: &'a [ModelFrame],
    verts: &'a [TransformedVertex],
    n_attrs: usize,
    /// Sample rows a band (at least 1).
    band_sample_rows: u32,
    n_bands: usize,
    /// Gouraud: light only the side each triangle shows.
    one_side: bool,
    /// Front-facing triangles carry their flat colour in their tag.
    eager_front: bool,
    /// Whether the band pass reads the setups' [`Draw`]s (the direct flat
    /// path does not: it finds a face from its setup's tag).
    keep_draws: bool,
    /// Back faces go to the chunk's `back_bins` ([`Options::hide_backs`]).
    defer_backs: bool,
    /// Gouraud: the frame's vertex light table (`Scratch::vertex_light`),
    /// if the corners read it.
    vertex_light: Option<&'a [[f32; ATTRS]]>,
    /// [`Options::prefetch`].
    prefetch: bool,
}

impl<'a> ChunkJob<'a> {
    /// Sets up triangles `range` (over all models): reject, set up
    /// directly, or clip; into `out`, cleared first.
    fn run(&self, range: std::ops::Range<usize>, out: &mut Chunk) {
        out.setups.clear();
        out.attrs.clear();
        out.draws.clear();
        out.deferred.clear();
        out.deferred_draws.clear();
        empty_bins(&mut out.bins, self.n_bands);
        out.culled.clear();
        empty_bins(&mut out.culled_bins, self.n_bands);
        empty_bins(
            &mut out.back_bins,
            if self.defer_backs { self.n_bands } else { 0 },
        );
        out.stats = Stats::default();
        let models = &self.ctx.world.models;
        // The models this range overlaps.
        let first_model = self
            .frames
            .partition_point(|f| f.tri_base <= range.start)
            .max(1)
            - 1;
        for (m, (model, mf)) in models.iter().zip(self.frames).enumerate().skip(first_model) {
            let lo = range.start.max(mf.tri_base);
            let hi = range.end.min(mf.tri_base + model.triangles.len());
            if mf.tri_base >= range.end {
                break;
            }
            if lo < hi {
                self.run_model(
                    u32::try_from(m).unwrap_or(u32::MAX),
                    model,
                    mf,
                    lo - mf.tri_base..hi - mf.tri_base,
                    out,
                );
            }
        }
    }

    fn run_model(
        &self,
        model_index: u32,
        model: &'a WorldModel,
        mf: &ModelFrame,
        range: std::ops::Range<usize>,
        out: &mut Chunk,
    ) {
        let n = range.len() as u64;
        out.stats.triangles_in += n;
        if mf.outside {
            out.stats.rejected += n;
            return;
        }
        let (ctx, volume) = (self.ctx, self.volume);
        let verts = &self.verts[mf.vert_base..mf.vert_base + model.positions64.len()];
        // The clipped polygon's buffer, kept in the chunk between frames.
        let mut polygon = std::mem::take(&mut out.polygon);
        // Counted here, added to the chunk's once.
        let mut st = SetupCounts::default();
        let mut colours = FaceColours::new();
        let first = range.start;
        let tris = &model.triangles[range.clone()];
        let tri_verts = &model.triangle_vertices[range];
        let lit = self.vertex_light.map(|t| mf.vertex_light(t, model));
        for (t, (tri, vi)) in tris.iter().zip(tri_verts).enumerate() {
            // A mesh's vertices are shared by triangles far apart in its
            // order: start loading those of a triangle a few ahead.
            if let Some(ahead) = tri_verts
                .get(t + VERTEX_PREFETCH_AHEAD)
                .filter(|_| self.prefetch)
            {
                for &i in ahead {
                    if let Some(v) = verts.get(i as usize) {
                        crate::raster::wide8::prefetch(v);
                    }
                }
            }
            let tv = vi.map(|i| verts[i as usize]);
            let face = Face {
                model,
                cull_back: mf.cull_back,
                check_culled: mf.check_culled,
                index: tri.face,
                draw: Draw {
                    model: model_index,
                    face: tri.face,
                    slot: mf.slot_base + tri.face,
                    triangle: u32::try_from(t + first).unwrap_or(u32::MAX),
                    material: if self.keep_draws {
                        model.faces.get(tri.face as usize).map_or(0, |f| f.material)
                    } else {
                        0
                    },
                },
            };
            if tv[0].code & tv[1].code & tv[2].code != 0 {
                st.rejected += 1;
                continue;
            }
            if tv[0].code | tv[1].code | tv[2].code == 0 {
                let sv = tv.map(|v| v.screen());
                let area2 = if self.defer_backs && !face.cull_back {
                    signed_area2(sv.map(|t| t.x.0), sv.map(|t| t.y.0))
                } else {
                    0
                };
                if area2 > 0 {
                    // A back face is kept unset: most are hidden by the
                    // front faces, which the band draws first. (A clipped
                    // one is drawn in order: exact too, and rare.)
                    if self.push_deferred(out, &sv, area2, &face.draw) {
                        st.drawn += 1;
                    } else {
                        st.rejected += 1;
                    }
                    continue;
                }
                // The attributes are made once the triangle is set up and
                // not culled, and (gouraud, with `one_side`) for the side
                // it shows only.
                let one_side = self.one_side;
                let drawn =
                    self.push_triangle(out, &mut st, sv, &face, &mut colours, |back, sv| {
                        triangle_attrs(ctx, model, tri, *vi, sv, one_side.then_some(back), lit)
                    });
                if !drawn {
                    st.rejected += 1;
                }
                continue;
            }
            let cv = [0, 1, 2].map(|k| ClipVertex {
                clip: *self.clip_from_world * model.positions64[vi[k] as usize].extend(1.0),
                attrs: corner_attrs(ctx, model, tri.corners[k] as usize, tri.face, None, lit),
                from_eye: if carries_position(ctx.scene.shading) {
                    model.positions64[vi[k] as usize] - ctx.eye
                } else {
                    DVec3::ZERO
                },
            });
            if clip_triangle(&cv, volume, &mut polygon) == ClipOutcome::Rejected {
                st.rejected += 1;
                continue;
            }
            st.clipped += 1;
            let mut projected = [(
                ScreenVertex {
                    x: SubPx(0),
                    y: SubPx(0),
                    inv_w: 0.0,
                },
                [0.0f64; ATTRS],
            ); MAX_POLYGON];
            for (o, v) in projected.iter_mut().zip(&polygon) {
                let sv = project(v.clip, volume);
                let mut over_w = v.attrs.map(|a| f64::from(a) * sv.inv_w);
                // `P - eye` at a cut point from the f64 positions, not the
                // f32 copies: cut between corners far apart (a wide floor
                // cut by the near plane or the guard band), the f32 one
                // carries the far corner's rounding into the picture.
                if carries_position(ctx.scene.shading) {
                    position_over_w_in_f64(&mut over_w, v.from_eye, sv.inv_w);
                }
                *o = (sv, over_w);
            }
            let mut any = false;
            for k in 1..polygon.len().min(MAX_POLYGON) - 1 {
                let tri3 = [projected[0], projected[k], projected[k + 1]];
                any |= self.push_triangle(
                    out,
                    &mut st,
                    tri3.map(|t| t.0),
                    &face,
                    &mut colours,
                    |_, _| tri3.map(|t| t.1),
                );
            }
            if !any {
                st.rejected += 1;
            }
        }
        colours.flush(self.ctx, &mut out.setups);
        out.polygon = polygon;
        out.stats.culled += st.culled;
        out.stats.clipped += st.clipped;
        out.stats.rejected += st.rejected;
        out.stats.drawn += st.drawn;
        out.stats.faces_shaded += st.faces_shaded;
    }

    /// Appends a set-up triangle's attribute planes (`n_attrs` of them) to
    /// `out` (out of line: the flat loop, which has none, stays small).
    #[inline(never)]
    fn push_planes(
        &self,
        out: &mut Chunk,
        sv: &[ScreenVertex; 3],
        attrs: &[[f64; ATTRS]; 3],
        back: bool,
        bounds: ((i32, i32), (i32, i32)),
    ) {
        let one_side = one_side_planes(self.one_side, self.ctx.scene.shading);
        let n = self.n_attrs;
        attr_planes(self.grid, one_side, sv, attrs, back, bounds, |planes| {
            out.attrs.extend_from_slice(&planes[..n]);
        });
    }

    /// Keeps a back face unset ([`Deferred`]) in `out`, binned; `false` if
    /// it cannot cover a sample.
    #[inline]
    fn push_deferred(
        &self,
        out: &mut Chunk,
        sv: &[ScreenVertex; 3],
        area2: i64,
        draw: &Draw,
    ) -> bool {
        let Some(kept) = defer(sv, area2, self.grid, draw.slot) else {
            return false;
        };
        if self.keep_draws {
            out.deferred_draws.push(*draw);
        }
        let (first, last) = self.bands_of(kept.rows);
        let local = u32::try_from(out.deferred.len()).unwrap_or(u32::MAX);
        for bin in &mut out.back_bins[first..=last] {
            bin.push(local);
        }
        out.deferred.push(kept);
        true
    }

    /// The first and last band that sample rows `rows` (within the grid)
    /// reach.
    #[inline(always)]
    fn bands_of(&self, rows: (i32, i32)) -> (usize, usize) {
        // Rows are within the grid, so not negative.
        let first = (rows.0.unsigned_abs() / self.band_sample_rows) as usize;
        let last = ((rows.1.unsigned_abs() / self.band_sample_rows) as usize).min(self.n_bands - 1);
        (first, last)
    }

    /// Sets up one screen triangle and appends it to `out` (unless it
    /// covers no sample or is culled), binned. Returns whether it was drawn
    /// or culled.
    #[inline]
    fn push_triangle(
        &self,
        out: &mut Chunk,
        st: &mut SetupCounts,
        sv: [ScreenVertex; 3],
        face: &Face<'a>,
        colours: &mut FaceColours<'a>,
        attrs_over_w: impl FnOnce(bool, &[ScreenVertex; 3]) -> [[f64; ATTRS]; 3],
    ) -> bool {
        let draw = face.draw;
        let Some(s) = setup(&sv, self.grid, draw.slot) else {
            return false;
        };
        let (first, last) = self.bands_of(s.rows);
        if face.cull_back && s.back() {
            st.culled += 1;
            if face.check_culled {
                let k = u32::try_from(out.culled.len()).unwrap_or(u32::MAX);
                for bin in &mut out.culled_bins[first..=last] {
                    bin.push(k);
                }
                out.culled.push(s);
            }
            return true;
        }
        let eager = self.eager_front && !s.back() && draw.slot < COLOUR_TAG;
        let local = u32::try_from(out.setups.len()).unwrap_or(u32::MAX);
        if self.n_attrs > 0 {
            // The setup's fields by value: a reference would keep the setup
            // in memory in every mode's loop (a tenth of the flat frame).
            self.push_planes(
                out,
                &sv,
                &attrs_over_w(s.back(), &sv),
                s.back(),
                (s.cols, s.rows),
            );
        }
        if self.keep_draws {
            out.draws.push(draw);
        }
        for bin in &mut out.bins[first..=last] {
            bin.push(local);
        }
        out.setups.push(s);
        st.drawn += 1;
        if eager {
            // Coloured four at a time; its tag is set before the band pass.
            let m = face.model;
            let f = &m.faces[face.index as usize];
            colours.push(
                local as usize,
                f.centroid64 - self.ctx.eye,
                f.unit_normal,
                &m.materials[f.material as usize],
                self.ctx,
                &mut out.setups,
            );
            st.faces_shaded += 1;
        }
        true
    }
}

/// Whether a triangle's planes are made for the side it shows only:
/// gouraud with [`Options::one_side`] (`one_side`).
fn one_side_planes(one_side: bool, shading: Shading) -> bool {
    one_side && shading == Shading::Gouraud
}

/// The attribute planes of a set-up triangle (screen vertices `sv`,
/// attributes over `w` `attrs`, side `back`, sample bounds `bounds`), in
/// the setup loop or in a band ([`Late`]), given to `store` (not returned:
/// returned, the setup loop's copy of them measured 40 instructions a
/// triangle). `one_side`: gouraud with one side lit, whose other side's
/// planes are never read (the shader reads the side the setup shows) and
/// are left zero.
#[inline(always)]
fn attr_planes(
    grid: &Grid,
    one_side: bool,
    sv: &[ScreenVertex; 3],
    attrs: &[[f64; ATTRS]; 3],
    back: bool,
    bounds: ((i32, i32), (i32, i32)),
    store: impl FnOnce(&[Plane; ATTRS]),
) {
    // The basis of `PlaneBasis::new` at the pixel positions, its vertex
    // order found on the snapped integers (the same bits).
    let basis = PlaneBasis::from_snapped(sv.map(|t| t.x.0), sv.map(|t| t.y.0));
    let unread = if one_side {
        if back {
            0..3
        } else {
            3..6
        }
    } else {
        0..0
    };
    // Every attribute's plane in f64 lanes (`PlaneBasis::planes`, the
    // bits of `plane` one at a time); the unread ones are left zero.
    // Anchored on screen where a vertex lies off it, as the depth plane.
    let mut planes = if on_screen(sv, grid) {
        basis.planes(attrs)
    } else {
        planes_off_screen(&basis, sv, grid, bounds, attrs)
    };
    for plane in &mut planes[unread] {
        *plane = Plane::default();
    }
    store(&planes);
}

/// Makes `bins` `n` empty bins, keeping each bin's buffer.
fn empty_bins(bins: &mut Vec<Vec<u32>>, n: usize) {
    bins.resize_with(n, Vec::new);
    bins.truncate(n);
    for b in bins {
        b.clear();
    }
}

/// Front faces waiting for their flat colour (the direct flat path), lit
/// four at a time by [`phong_from_eye_x4`], which has the scalar path's
/// bits in each lane; each colour goes into its setup's tag.
struct FaceColours<'a> {
    points: Points4<'a>,
    setup: [usize; 4],
    live: usize,
}

impl<'a> FaceColours<'a> {
    fn new() -> Self {
        FaceColours {
            points: Points4::empty(),
            setup: [0; 4],
            live: 0,
        }
    }

    /// Queues the face of `setups[setup]`, at `p = centroid - eye` with
    /// unit normal `n`, lighting the four queued when full.
    #[inline(always)]
    fn push(
        &mut self,
        setup: usize,
        p: DVec3,
        n: Vec3,
        m: &'a Material,
        ctx: &ShadeContext<'_>,
        setups: &mut [Setup],
    ) {
        let k = self.live;
        self.points.set(k, p, n, m);
        self.setup[k] = setup;
        self.live = k + 1;
        if self.live == 4 {
            self.flush(ctx, setups);
        }
    }

    /// Lights the queued faces and tags their setups with the colours.
    #[inline(never)]
    fn flush(&mut self, ctx: &ShadeContext<'_>, setups: &mut [Setup]) {
        let live = self.live;
        if live == 0 {
            return;
        }
        let [r, g, b] = ctx.phong_bytes_x4(&mut self.points, live);
        for (k, &i) in self.setup.iter().enumerate().take(live) {
            if let Some(s) = setups.get_mut(i) {
                s.set_tag(COLOUR_TAG | pack([r[k], g[k], b[k]]));
            }
        }
        self.live = 0;
    }
}

/// The counters a chunk's setup loop keeps (added to its [`Stats`] once).
#[derive(Debug, Default, Clone, Copy)]
struct SetupCounts {
    culled: u64,
    clipped: u64,
    rejected: u64,
    drawn: u64,
    faces_shaded: u64,
}

/// The face a triangle comes from, as the setup loop passes it on.
struct Face<'a> {
    model: &'a WorldModel,
    /// Whether its model's back faces are culled this frame.
    cull_back: bool,
    /// Whether they are culled by `auto` (and kept to be checked).
    check_culled: bool,
    /// Index in the model's faces.
    index: u32,
    draw: Draw,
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

/// Whether a frame that is not [`direct_flat`] (`direct`) can keep its
/// back faces unset ([`Options::hide_backs`]) and set up in a band those
/// it cannot prove hidden ([`Late`]): shaded after the depth pass, a power
/// of two samples a pixel side (where [`Deferred::bound`] proves most
/// hidden before their setup; with 3, 5 and the like it is `+inf`, every
/// one was set up in the band, and that measured 1 to 7 % more
/// instructions than in order), no spheres (whose ids follow the setups'),
/// no winners read back, and few enough bands for a late id.
fn late_backs(
    scene: &Scene,
    options: &Options,
    direct: bool,
    want_ids: bool,
    n_bands: usize,
) -> bool {
    !direct
        && scene.samples.is_power_of_two()
        && options.deferred
        && scene.spheres.is_empty()
        && !want_ids
        && n_bands <= LATE_BANDS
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
    set: &'a Frameset,
    spheres: &'a [sphere::ScreenSphere],
    scene: &'a Scene,
    options: &'a Options,
    rows_per_band: u32,
    /// The direct flat path (see [`direct_flat`]).
    direct: bool,
    /// Band buffers, one per worker thread.
    buffers: &'a [std::sync::Mutex<Band>],
    /// Per-sample winners of the whole grid, when asked for.
    ids: Option<std::sync::Mutex<Vec<u32>>>,
    /// Rows finished, counted as bands finish.
    progress: &'a Progress,
    /// Set when a back face drawn after the others tied a depth already
    /// held ([`Options::hide_backs`]): the frame must be drawn again.
    tie: std::sync::atomic::AtomicBool,
    /// Set when a back face that `cull = "auto"` culled could have stored
    /// or tied a sample: the frame must be drawn again without culling.
    culled_shows: std::sync::atomic::AtomicBool,
    /// With [`Options::hide_backs`], shading after the depth pass: what a
    /// band needs to set up a back face it cannot prove hidden ([`Late`]).
    late: Option<LateSource<'a>>,
    /// Set when a band had more than [`LATE_PER_BAND`] late faces: the
    /// frame must be drawn again in order.
    late_full: std::sync::atomic::AtomicBool,
}

/// What a band needs to set up a back face late: the triangle's corners'
/// attributes and planes as the setup loop makes them
/// ([`ChunkJob::push_triangle`]), the same bits.
struct LateSource<'a> {
    ctx: &'a ShadeContext<'a>,
    frames: &'a [ModelFrame],
    /// The frame's vertex light table, if the corners read it.
    vertex_light: Option<&'a [[f32; ATTRS]]>,
    /// [`Options::one_side`].
    one_side: bool,
}

impl LateSource<'_> {
    /// The late face of back face `kept`, set up as `setup`, from
    /// triangle `draw`.
    #[inline(never)]
    fn late(&self, grid: &Grid, kept: &Deferred, setup: Setup, draw: Draw) -> Late {
        let ctx = self.ctx;
        let model = &ctx.world.models[draw.model as usize];
        let t = draw.triangle as usize;
        let sv = kept.vertices();
        let back = setup.back();
        let lit = self
            .vertex_light
            .zip(self.frames.get(draw.model as usize))
            .map(|(table, mf)| mf.vertex_light(table, model));
        let over_w = triangle_attrs(
            ctx,
            model,
            &model.triangles[t],
            model.triangle_vertices[t],
            &sv,
            self.one_side.then_some(back),
            lit,
        );
        let one_side = one_side_planes(self.one_side, ctx.scene.shading);
        let mut late = Late {
            setup,
            draw,
            attrs: [Plane::default(); ATTRS],
        };
        let bounds = (setup.cols, setup.rows);
        attr_planes(grid, one_side, &sv, &over_w, back, bounds, |p| {
            late.attrs = *p
        });
        late
    }
}

/// How many triangles ahead the setup loop prefetches vertices.
const VERTEX_PREFETCH_AHEAD: usize = 8;

/// How many bin entries ahead the band pass prefetches setups.
const PREFETCH_AHEAD: usize = 8;

/// In a setup's tag: the rest is the triangle's packed colour (see
/// [`Options::eager_front`]), not its face slot.
const COLOUR_TAG: u32 = 1 << 30;

/// Whether a frame takes the direct flat path: flat, one sample a pixel, no
/// spheres, no per-sample winners asked for, deferred and lazy colours. Each
/// sample's payload is then its colour (the visibility of a constant colour
/// needs no second pass).
fn direct_flat(scene: &Scene, options: &Options, want_ids: bool) -> bool {
    scene.shading == Shading::Flat
        && scene.samples == 1
        && scene.spheres.is_empty()
        && !want_ids
        && options.deferred
        && options.lazy_flat
}

/// An 8-bit colour as the direct path's payload: the bytes `R, G, B, 0` in
/// memory order (`0x00BBGGRR`), never [`PENDING`](crate::raster::span).
fn pack(c: [u8; 3]) -> u32 {
    u32::from_le_bytes([c[0], c[1], c[2], 0])
}

impl Bands<'_> {
    /// Per band (in parallel): clear, depth pass over the band's bins in
    /// draw order, spheres, shading of the winners, 8-bit resolve.
    fn run<S: Shader>(&self, shader: &S, frame: &mut Frame, stats: &mut Stats) {
        let (grid, scene, set) = (self.grid, self.scene, self.set);
        let s = i64::from(scene.samples);
        let band_sample_rows = i64::from(self.rows_per_band) * s;
        let tested = AtomicU64::new(0);
        let written = AtomicU64::new(0);
        let shaded = AtomicU64::new(0);
        let hidden_total = AtomicU64::new(0);
        let row_bytes = scene.width as usize * 3;
        let immediate = !self.options.deferred;
        let coverage = if self.options.small_triangles {
            Coverage::Auto
        } else {
            Coverage::Spans
        };
        // Flat with one sample a pixel: each sample's payload is its colour
        // (the visibility of a constant colour needs no second pass).
        let direct = self.direct;
        let bg = clamp01(scene.background);
        let bg = [to_u8(bg.x), to_u8(bg.y), to_u8(bg.z)];
        let chunks = &set.chunks[..set.used];
        let prefetch = self.options.prefetch;
        // The samples the bands' setups can touch (every sample where
        // spheres are drawn, samples are averaged or every winner is read
        // back).
        let touched_box = set.touched.filter(|_| {
            self.options.clear_touched && s == 1 && self.spheres.is_empty() && self.ids.is_none()
        });
        frame
            .rgb
            .par_chunks_mut(row_bytes * self.rows_per_band as usize)
            .enumerate()
            .for_each(|(b, rgb)| {
                let slot = rayon::current_thread_index().unwrap_or(0) % self.buffers.len().max(1);
                let mut own = None;
                let mut guard = self.buffers.get(slot).and_then(|m| m.try_lock().ok());
                let band: &mut Band = match guard.as_deref_mut() {
                    Some(band) => band,
                    None => own.insert(Band::default()),
                };
                let row0 = i64::try_from(b).unwrap_or(0) * band_sample_rows;
                let pixel_rows = rgb.len() / row_bytes;
                let rows = i64::try_from(pixel_rows).unwrap_or(0) * s;
                let touched = match touched_box {
                    Some(t) => Touched::clipped((t[0], t[1]), (t[2], t[3]), row0, rows, grid.cols),
                    None => Touched::all(grid.cols, rows),
                };
                band.reset_touched(
                    row0,
                    rows,
                    grid.cols,
                    immediate,
                    if direct { pack(bg) } else { NONE },
                    touched,
                );
                band.wide8 = self.options.wide8;
                let mut st = BandStats::default();
                let mut looked_up = 0u64;
                let mut hidden = 0u64;
                for (ci, chunk) in chunks.iter().enumerate() {
                    let first = u32::try_from(ci).unwrap_or(0) << set.local_bits;
                    let Some(bin) = chunk.bins.get(b) else {
                        continue;
                    };
                    for (k, &local) in bin.iter().enumerate() {
                        // The setups a band reads are spread over the
                        // frame's: start loading one a few entries ahead.
                        if let Some(ahead) = bin.get(k + PREFETCH_AHEAD).filter(|_| prefetch) {
                            if let Some(s) = chunk.setups.get(*ahead as usize) {
                                crate::raster::wide8::prefetch(s);
                            }
                        }
                        let setup = &chunk.setups[local as usize];
                        let id = first | local;
                        if direct && setup.tag() & COLOUR_TAG != 0 {
                            // Coloured at setup.
                            band.draw::<S>(
                                grid,
                                setup,
                                setup.tag() & !COLOUR_TAG,
                                None,
                                None,
                                coverage,
                                &mut st,
                            );
                        } else if direct {
                            let mut colour = |px: f32, py: f32| {
                                looked_up += 1;
                                pack(shader.shade_u8(id, px, py))
                            };
                            band.draw::<S>(
                                grid,
                                setup,
                                id,
                                Some(&mut colour),
                                None,
                                coverage,
                                &mut st,
                            );
                        } else {
                            band.draw(
                                grid,
                                setup,
                                id,
                                None,
                                immediate.then_some(shader),
                                coverage,
                                &mut st,
                            );
                        }
                    }
                }
                // The back faces (kept unset), in draw order, after every
                // other triangle: each proven hidden from its vertices,
                // else set up and proven hidden by its coverage, else drawn
                // (with attributes: kept in the band's late list).
                let mut late = self.late.as_ref().map(|_| {
                    let mut list = self
                        .set
                        .late
                        .get(b)
                        .map(|l| {
                            std::mem::take(
                                &mut *l
                                    .spare
                                    .lock()
                                    .unwrap_or_else(std::sync::PoisonError::into_inner),
                            )
                        })
                        .unwrap_or_default();
                    list.clear();
                    list
                });
                for chunk in chunks {
                    let Some(bin) = chunk.back_bins.get(b) else {
                        continue;
                    };
                    for &local in bin {
                        let Some(kept) = chunk.deferred.get(local as usize) else {
                            continue;
                        };
                        if band.deferred_behind(kept) {
                            hidden += 1;
                            continue;
                        }
                        let Some(setup) = kept.setup(grid) else {
                            // It covers no sample.
                            continue;
                        };
                        if band.is_behind(grid, &setup) {
                            hidden += 1;
                            continue;
                        }
                        if let (Some(list), Some(source)) = (late.as_mut(), self.late.as_ref()) {
                            // Its id names it in the band's list (a draw is
                            // kept with every back face here).
                            let Some(&draw) = chunk.deferred_draws.get(local as usize) else {
                                continue;
                            };
                            if list.len() >= LATE_PER_BAND {
                                self.late_full.store(true, Ordering::Relaxed);
                                continue;
                            }
                            let id = late_id(b, list.len());
                            list.push(source.late(grid, kept, setup, draw));
                            if band.draw_checking_ties(grid, &setup, id, None, &mut st) {
                                self.tie.store(true, Ordering::Relaxed);
                            }
                            continue;
                        }
                        // The direct path's shader is flat: its colour is
                        // one a face side, found when first stored.
                        let (tag, back) = (setup.tag(), setup.back());
                        let mut colour = |_: f32, _: f32| {
                            looked_up += 1;
                            let bytes = shader.face_u8(tag, back);
                            debug_assert!(bytes.is_some(), "the direct path is flat");
                            pack(bytes.unwrap_or_default())
                        };
                        if band.draw_checking_ties(grid, &setup, 0, Some(&mut colour), &mut st) {
                            self.tie.store(true, Ordering::Relaxed);
                        }
                    }
                }
                if let (Some(list), Some(slot)) = (late, self.set.late.get(b)) {
                    // Each band sets its own once a frame.
                    let set = slot.ready.set(list);
                    debug_assert!(set.is_ok(), "band {b} set its late faces twice");
                }
                // Whether a back face that `auto` culled could have stored
                // or tied a sample of the band as drawn (everything else
                // is): if so, culling it changed the image.
                let check_culled = |band: &mut Band| {
                    for chunk in chunks {
                        let Some(bin) = chunk.culled_bins.get(b) else {
                            continue;
                        };
                        for &k in bin {
                            if self.culled_shows.load(Ordering::Relaxed) {
                                return;
                            }
                            if band.would_show(grid, &chunk.culled[k as usize]) {
                                self.culled_shows.store(true, Ordering::Relaxed);
                            }
                        }
                    }
                };
                let band_shaded = if direct {
                    check_culled(band);
                    band.unpack_colours(rgb, bg);
                    looked_up
                } else {
                    sphere::draw_spheres(
                        band,
                        grid,
                        self.spheres,
                        set.end_id(),
                        immediate.then_some(shader),
                        &mut st,
                    );
                    check_culled(band);
                    let mut sh = 0u64;
                    band.resolve(grid, shader, scene.background, rgb, &mut sh);
                    if let Some(ids) = &self.ids {
                        let mut ids = ids
                            .lock()
                            .unwrap_or_else(std::sync::PoisonError::into_inner);
                        let start = usize::try_from(row0 * grid.cols).unwrap_or(0);
                        ids[start..start + band.id.len()].copy_from_slice(&band.id);
                    }
                    if immediate {
                        st.written
                    } else {
                        sh
                    }
                };
                tested.fetch_add(st.tested, Ordering::Relaxed);
                written.fetch_add(st.written, Ordering::Relaxed);
                shaded.fetch_add(band_shaded, Ordering::Relaxed);
                hidden_total.fetch_add(hidden, Ordering::Relaxed);
                self.progress.finished(pixel_rows);
            });
        stats.samples_tested = tested.into_inner();
        stats.samples_written = written.into_inner();
        stats.samples_shaded = shaded.into_inner();
        stats.hidden = hidden_total.into_inner();
    }
}

/// What the mesh shaders share: the frame's setups and where they came from.
#[derive(Clone, Copy)]
struct Surfaces<'a> {
    set: &'a Frameset,
    ctx: &'a ShadeContext<'a>,
    /// [`Options::prefetch`].
    prefetch: bool,
}

impl Surfaces<'_> {
    /// Prefetches what shading a sample of surface `id` reads: its setup,
    /// draw and attribute planes (a hint: no effect on any value), where
    /// [`Options::prefetch`] asks for it.
    #[inline(always)]
    fn prefetch_surface(&self, id: u32) {
        if !self.prefetch || id as usize >= self.set.end_id() {
            return;
        }
        let (chunk, i) = self.set.locate(id);
        let n = self.set.n_attrs;
        if let (Some(s), Some(d), Some(a)) = (
            chunk.setups.get(i),
            chunk.draws.get(i),
            chunk.attrs.get(i * n..(i + 1) * n),
        ) {
            crate::raster::wide8::prefetch(s);
            crate::raster::wide8::prefetch(d);
            crate::raster::wide8::prefetch(a);
        }
    }

    /// Perspective-correct value of attributes `k..k+3` of setup `id` at a
    /// point.
    #[inline(always)]
    fn attr3(&self, id: u32, k: usize, px: f32, py: f32, inv_w: f32) -> Vec3 {
        attr3_of(&self.set.attrs(id)[k..k + 3], px, py, inv_w)
    }
}

/// Perspective-correct value of three attribute planes at a point.
#[inline(always)]
fn attr3_of(a: &[Plane], px: f32, py: f32, inv_w: f32) -> Vec3 {
    Vec3::new(a[0].at(px, py), a[1].at(px, py), a[2].at(px, py)) / inv_w
}

/// Flat: one colour per face and side, computed the first time the face
/// wins a sample: as 8-bit bytes for one sample a pixel, as clamped floats
/// (to be averaged) for more.
struct FlatShader<'a> {
    s: Surfaces<'a>,
    /// `0x01RRGGBB` once computed, 0 before; per face slot and side.
    bytes: &'a [std::sync::atomic::AtomicU32],
    /// Clamped colours, only when supersampling (else empty).
    floats: &'a [OnceLock<Vec3>],
    computed: AtomicU64,
    /// The frame's generation: a cell whose top byte differs is stale.
    generation: u32,
}

impl<'a> FlatShader<'a> {
    /// `bytes` holds two cells per face slot, none of generation
    /// `generation` (1..=255); `floats` as many empty cells when
    /// supersampling, else none.
    fn new(
        s: Surfaces<'a>,
        bytes: &'a [std::sync::atomic::AtomicU32],
        generation: u32,
        floats: &'a [OnceLock<Vec3>],
    ) -> Self {
        FlatShader {
            s,
            bytes,
            floats,
            computed: AtomicU64::new(0),
            generation,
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

    /// The model and face of face slot `slot` (a draw without a
    /// triangle), found from the models' face counts rather than read from
    /// the setup's draw: one memory access fewer on the way to a colour.
    fn draw_of_slot(&self, slot: u32) -> Draw {
        let mut base = 0u32;
        for (m, model) in self.s.ctx.world.models.iter().enumerate() {
            let n = u32::try_from(model.faces.len()).unwrap_or(u32::MAX);
            if slot - base < n {
                let face = slot - base;
                return Draw {
                    model: u32::try_from(m).unwrap_or(0),
                    face,
                    slot,
                    triangle: 0,
                    material: model.faces[face as usize].material,
                };
            }
            base = base.saturating_add(n);
        }
        Draw {
            model: 0,
            face: 0,
            slot,
            triangle: 0,
            material: 0,
        }
    }

    /// The bytes of a side of face slot `slot` (a setup's tag).
    #[inline]
    fn side_u8(&self, slot: u32, back: bool) -> [u8; 3] {
        self.colour_bytes_with(slot, back, || self.draw_of_slot(slot))
    }

    fn colour_bytes(&self, d: Draw, back: bool) -> [u8; 3] {
        self.colour_bytes_with(d.slot, back, || d)
    }

    /// The bytes of face slot `slot`'s side, computing them (for the face
    /// `draw` gives) the first time.
    #[inline]
    fn colour_bytes_with(&self, slot: u32, back: bool, draw: impl FnOnce() -> Draw) -> [u8; 3] {
        let cell = &self.bytes[slot as usize * 2 + usize::from(back)];
        let v = cell.load(Ordering::Relaxed);
        let v = if v >> 24 == self.generation {
            v
        } else {
            let c = self.compute(draw(), back);
            let packed = (self.generation << 24)
                | (u32::from(to_u8(c.x)) << 16)
                | (u32::from(to_u8(c.y)) << 8)
                | u32::from(to_u8(c.z));
            if cell
                .compare_exchange(v, packed, Ordering::Relaxed, Ordering::Relaxed)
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
                    material: m.faces[fi].material,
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
        self.colour(self.s.set.draw(id), self.s.set.setup(id).back())
    }

    #[inline]
    fn shade_u8(&self, id: u32, _px: f32, _py: f32) -> [u8; 3] {
        let setup = self.s.set.setup(id);
        self.side_u8(setup.tag(), setup.back())
    }

    fn face_u8(&self, tag: u32, back: bool) -> Option<[u8; 3]> {
        Some(self.side_u8(tag, back))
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
        // One look-up for the setup, triangle and planes.
        let Some((setup, &d, attrs)) = self.s.set.surface(id) else {
            return Vec3::ZERO;
        };
        let ctx = self.s.ctx;
        let inv_w = setup.inv_w.at(px, py);
        let p = attr3_of(&attrs[..3], px, py, inv_w);
        let interpolated = if PHONG {
            attr3_of(&attrs[3..6], px, py, inv_w).normalize_or_zero()
        } else {
            Vec3::ZERO
        };
        // The face normal where there is no interpolated one (faceted, or
        // vertex normals that cancel).
        let mut n = if interpolated == Vec3::ZERO {
            ctx.world.models[d.model as usize].faces[d.face as usize].unit_normal
        } else {
            interpolated
        };
        if setup.back() {
            n = -n;
        }
        ctx.phong_from_eye(p.as_dvec3(), n, ctx.material(d))
    }

    #[inline]
    fn shade_run_u8(&self, id: u32, grid: &Grid, c0: i64, py: f32, out: &mut [u8]) {
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let run = Run {
            id,
            start: c0 as u32,
            end: (c0 as usize + out.len() / 3) as u32,
        };
        // The row's bytes from column 0, of which `out` is the run's part.
        let mut lanes = Lanes::new(self.s.ctx);
        self.gather(&mut lanes, grid, py, &run, out, 3 * run.start as usize);
        lanes.flush(out);
    }

    /// [`PixelShader::shade`] clamped and rounded at each sample of the
    /// runs, four samples lit at once ([`phong_from_eye_x4`]); each run's
    /// surface (setup, planes, face, material) is looked up once and each
    /// plane's row term made once (`Plane::at` is `at_row(row(py), px)`),
    /// so every value has the scalar path's bits.
    #[inline]
    fn shade_runs_u8(&self, grid: &Grid, py: f32, runs: &[Run], out: &mut [u8]) {
        let mut lanes = Lanes::new(self.s.ctx);
        for (k, run) in runs.iter().enumerate() {
            prefetch_run_ahead(self, runs, k);
            self.gather(&mut lanes, grid, py, run, out, 0);
        }
        lanes.flush(out);
    }

    #[inline]
    fn prefetch_surface(&self, id: u32) {
        self.s.prefetch_surface(id);
    }
}

/// Up to four samples waiting to be lit together: their points and where
/// their bytes go.
struct Lanes<'a> {
    ctx: &'a ShadeContext<'a>,
    points: Points4<'a>,
    at: [usize; 4],
    live: usize,
}

impl<'a> Lanes<'a> {
    fn new(ctx: &'a ShadeContext<'a>) -> Self {
        Lanes {
            ctx,
            points: Points4::empty(),
            at: [0; 4],
            live: 0,
        }
    }

    /// Queues a sample whose bytes go to `out[at..at + 3]`, lighting the
    /// four queued when full.
    #[inline(always)]
    fn push(&mut self, p: Vec3, n: Vec3, m: &'a Material, at: usize, out: &mut [u8]) {
        let k = self.live & 3;
        self.points.set(k, p.as_dvec3(), n, m);
        self.at[k] = at;
        self.live = k + 1;
        if self.live == 4 {
            self.flush(out);
        }
    }

    /// Lights the queued samples and writes their bytes.
    #[inline(always)]
    fn flush(&mut self, out: &mut [u8]) {
        let live = self.live;
        if live == 0 {
            return;
        }
        let [r, g, b] = self.ctx.phong_bytes_x4(&mut self.points, live);
        for (k, &at) in self.at.iter().enumerate().take(live) {
            if let Some(o) = out.get_mut(at..at + 3) {
                o.copy_from_slice(&[r[k], g[k], b[k]]);
            }
        }
        self.live = 0;
    }
}

impl<'a, const PHONG: bool> PixelShader<'a, PHONG> {
    /// Queues the samples of `run` (bytes at `out[3 (c - base)..]` for
    /// column `c`... as `3 c - offset`).
    #[inline(always)]
    fn gather(
        &self,
        lanes: &mut Lanes<'a>,
        grid: &Grid,
        py: f32,
        run: &Run,
        out: &mut [u8],
        offset: usize,
    ) {
        let Some((setup, d, attrs)) = self.s.set.surface(run.id) else {
            return;
        };
        let ctx: &'a ShadeContext<'a> = self.s.ctx;
        let model = &ctx.world.models[d.model as usize];
        let m = &model.materials[d.material as usize];
        let back = setup.back();
        let face_n = || {
            let n = model.faces[d.face as usize].unit_normal;
            if back {
                -n
            } else {
                n
            }
        };
        // Faceted: one normal for the run.
        let flat_n = if PHONG { Vec3::ZERO } else { face_n() };
        let w = setup.inv_w;
        let w_row = w.row(py);
        let Some(&p_planes) = attrs.first_chunk::<3>() else {
            return;
        };
        let p_rows = p_planes.map(|a| a.row(py));
        let n_planes = match attrs.get(3..).and_then(<[Plane]>::first_chunk::<3>) {
            Some(&a) if PHONG => a,
            _ => [Plane::default(); 3],
        };
        let n_rows = n_planes.map(|a| a.row(py));
        for c in run.start..run.end {
            let px = grid.coord(i64::from(c));
            let inv_w = w.at_row(w_row, px);
            let p = Vec3::new(
                p_planes[0].at_row(p_rows[0], px),
                p_planes[1].at_row(p_rows[1], px),
                p_planes[2].at_row(p_rows[2], px),
            ) / inv_w;
            let n = if PHONG {
                let v = Vec3::new(
                    n_planes[0].at_row(n_rows[0], px),
                    n_planes[1].at_row(n_rows[1], px),
                    n_planes[2].at_row(n_rows[2], px),
                ) / inv_w;
                // glam's `normalize_or_zero` (`rcp = 1 / length`, kept if
                // finite and positive: 0 < rcp < infinity, which NaN fails).
                let rcp = 1.0 / v.length();
                let interpolated = if rcp > 0.0 && rcp < f32::INFINITY {
                    v * rcp
                } else {
                    Vec3::ZERO
                };
                if interpolated == Vec3::ZERO {
                    face_n()
                } else if back {
                    -interpolated
                } else {
                    interpolated
                }
            } else {
                flat_n
            };
            lanes.push(p, n, m, 3 * c as usize - offset, out);
        }
    }
}

/// Gouraud: the clamped vertex colours (front and back), interpolated.
struct GouraudShader<'a> {
    s: Surfaces<'a>,
}

impl Shader for GouraudShader<'_> {
    #[inline]
    fn shade(&self, id: u32, px: f32, py: f32) -> Vec3 {
        let Some((setup, attrs)) = self.s.set.setup_and_planes(id) else {
            return Vec3::ZERO;
        };
        let inv_w = setup.inv_w.at(px, py);
        let k = if setup.back() { 3 } else { 0 };
        attr3_of(&attrs[k..k + 3], px, py, inv_w)
    }

    /// [`GouraudShader::shade`] clamped and rounded at each sample of the
    /// run, the planes looked up and their row terms made once (the same
    /// bits: `Plane::at` is `at_row(row(py), px)`).
    #[inline]
    fn shade_run_u8(&self, id: u32, grid: &Grid, c0: i64, py: f32, out: &mut [u8]) {
        let Some((setup, attrs)) = self.s.set.setup_and_planes(id) else {
            return;
        };
        let k0 = if setup.back() { 3 } else { 0 };
        let Some(a) = attrs.get(k0..k0 + 3) else {
            return;
        };
        // Lanes: the three colour planes and `1/w`, each lane the scalar
        // `at_row(row(py), px)`; then the colours over `1/w`, clamped and
        // rounded four lanes at once (the fourth, `1/w / 1/w`, unused).
        let planes = [a[0], a[1], a[2], setup.inv_w];
        let rows = f32x4::new(planes.map(|a| a.row(py)));
        let slope = f32x4::new(planes.map(|a| a.a));
        let x0 = f32x4::new(planes.map(|a| a.x0));
        for (k, o) in out.chunks_exact_mut(3).enumerate() {
            #[allow(clippy::cast_possible_wrap)]
            let px = grid.coord(c0 + k as i64);
            let v = rows + slope * (f32x4::splat(px) - x0);
            let inv_w = v.to_array()[3];
            let [r, g, b, _] = clamped_u8_x4(v / f32x4::splat(inv_w));
            o.copy_from_slice(&[r, g, b]);
        }
    }

    #[inline]
    fn prefetch_surface(&self, id: u32) {
        self.s.prefetch_surface(id);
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
    let mut all = Vec::new();
    let rows = 0..scene.height;
    let _: Result<()> = sample_geometry_by_rows(scene, world, rows, |_, row| {
        all.extend_from_slice(row);
        Ok(())
    });
    all
}

/// [`sample_geometry`] a row of pixels at a time: `f(y, geometry)` for each
/// pixel row `y` of `pixel_rows`, in order, with the geometry of its
/// `samples` rows of samples (row-major, `width * samples` a row), all of
/// one frame. The geometry of a whole frame is about 170 bytes a sample (a
/// 1024 x 1024 frame at 16 x 16 samples, 45 GB); a row at a time it is
/// `width * samples^2` of them. Stops at `f`'s first error.
pub fn sample_geometry_by_rows(
    scene: &Scene,
    world: &World,
    pixel_rows: std::ops::Range<u32>,
    mut f: impl FnMut(u32, &[Option<SampleGeometry>]) -> Result<()>,
) -> Result<()> {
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
    let n_rows = grid.rows.max(1);
    let mut scratch = Scratch::default();
    build_setups(
        &ctx,
        &grid,
        &clip_from_world,
        &Options::NO_SHORTCUTS,
        n_rows,
        1,
        false,
        true,
        false,
        &mut scratch,
        &mut Stats::default(),
    );
    let set = &scratch.set;
    let spheres = sphere::prepare_spheres(scene, &clip_from_world);
    let surfaces = Surfaces {
        set,
        ctx: &ctx,
        prefetch: false,
    };
    // Gouraud: the renderer's own vertex-colour planes, for its exact value
    // (the setups are the same triangles in the same order in any layout).
    let gouraud_ctx = ShadeContext::new(scene, world, Terms::ALL);
    let gouraud_scratch = (scene.shading == Shading::Gouraud && world.vertex_normals).then(|| {
        let mut g = Scratch::default();
        build_setups(
            &gouraud_ctx,
            &grid,
            &clip_from_world,
            &Options::NO_SHORTCUTS,
            n_rows,
            1,
            false,
            true,
            false,
            &mut g,
            &mut Stats::default(),
        );
        g
    });
    let mut band = Band::default();
    band.reset(0, grid.rows, grid.cols, false, NONE);
    let mut st = BandStats::default();
    for id in set.ids() {
        band.draw::<GouraudShader<'_>>(
            &grid,
            set.setup(id),
            id,
            None,
            None,
            Coverage::Spans,
            &mut st,
        );
    }
    let end = set.end_id();
    sphere::draw_spheres::<GouraudShader<'_>>(&mut band, &grid, &spheres, end, None, &mut st);
    let geometry_at = |k: usize, id: u32| -> Option<SampleGeometry> {
        if id == NONE {
            return None;
        }
        let k = i64::try_from(k).unwrap_or(0);
        let (px, py) = (grid.coord(k % grid.cols), grid.coord(k / grid.cols));
        let i = id as usize;
        if i >= end {
            let sp = &spheres[i - end];
            let at = sp.lit_point(f64::from(px), f64::from(py))?;
            let world_p = (ctx.eye + at.from_eye).as_vec3();
            #[allow(clippy::cast_possible_truncation)]
            return Some(SampleGeometry {
                surface: Surface::Sphere(u32::try_from(i - end).unwrap_or(u32::MAX)),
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
        let setup = set.setup(id);
        let d = set.draw(id);
        let model = &world.models[d.model as usize];
        let face = &model.faces[d.face as usize];
        let inv_w = setup.inv_w.at(px, py);
        let from_eye = surfaces.attr3(id, 0, px, py, inv_w);
        let point = (ctx.eye + from_eye.as_dvec3()).as_vec3();
        let mut n = face.unit_normal;
        if world.vertex_normals && matches!(scene.shading, Shading::Phong | Shading::Gouraud) {
            let interpolated = surfaces.attr3(id, 3, px, py, inv_w).normalize_or_zero();
            if interpolated != Vec3::ZERO {
                n = interpolated;
            }
        }
        if setup.back() {
            n = -n;
        }
        let tri = model.triangles[d.triangle as usize];
        let gouraud = gouraud_scratch.as_ref().map(|g| {
            let g_surfaces = Surfaces {
                set: &g.set,
                ctx: &gouraud_ctx,
                prefetch: false,
            };
            let g_setup = g.set.setup(id);
            let k = if g_setup.back() { 3 } else { 0 };
            g_surfaces.attr3(id, k, px, py, g_setup.inv_w.at(px, py))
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
            back: setup.back(),
            material: model.materials[face.material as usize],
            corners: Some((d.model, tri.corners)),
            surface_point: point,
            surface_from_eye: from_eye,
            gouraud,
        })
    };
    let s = usize::try_from(grid.samples).unwrap_or(1);
    let cols = usize::try_from(grid.cols).unwrap_or(0);
    let mut row = Vec::with_capacity(s * cols);
    for y in pixel_rows {
        let first = y as usize * s * cols;
        let ids = band.id.get(first..first + s * cols).unwrap_or(&[]);
        row.clear();
        row.extend(
            ids.iter()
                .enumerate()
                .map(|(k, &id)| geometry_at(first + k, id)),
        );
        f(y, &row)?;
    }
    Ok(())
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The world of one mesh placed as it is, with vertex normals.
    fn world_of(mesh: &crate::mesh::Mesh) -> World {
        World {
            models: vec![crate::prepare::prepare_with(
                &DMat4::IDENTITY,
                30.0,
                mesh,
                true,
            )],
            vertex_normals: true,
        }
    }

    /// A band with more late back faces than its list holds
    /// ([`LATE_PER_BAND`], 8 here) draws the frame again in order: a tube's
    /// insides seen through its open end, the same bytes either way.
    #[test]
    fn a_band_past_its_late_faces_draws_the_frame_again_in_order() {
        let mut obj = String::new();
        for k in 0..64 {
            let a = std::f64::consts::TAU * f64::from(k) / 64.0;
            let (x, z) = (a.cos(), a.sin());
            obj += &format!("v {x} -1 {z}\nv {x} 1 {z}\n");
        }
        for k in 0..64 {
            let (b0, t0) = (2 * k + 1, 2 * k + 2);
            let (b1, t1) = ((2 * k + 2) % 128 + 1, (2 * k + 3) % 128 + 1);
            obj += &format!("f {b0} {t0} {t1} {b1}\n");
        }
        let mesh = crate::mesh::Mesh::parse(
            &obj,
            std::path::Path::new("t.obj"),
            &Material::MODEL_DEFAULT,
            &mut |_| Err("none".into()),
        )
        .unwrap();
        let world = world_of(&mesh);
        for (shading, band_rows) in [("phong", 0), ("gouraud", 6), ("faceted", 0)] {
            let mut scene = Scene::parse(
                &format!(
                    "width = 64\nheight = 48\nshading = \"{shading}\"\ncull = \"none\"\n\
                     [camera]\neye = [0.2, 3.5, 1.5]\ntarget = [0, 0, 0]\n"
                ),
                std::path::Path::new("s.toml"),
                std::path::Path::new("."),
            )
            .unwrap();
            scene.models = vec![crate::scene::ModelSpec::new("t.obj")];
            let options = Options {
                band_rows,
                ..Options::default()
            };
            let in_order = Options {
                hide_backs: false,
                ..options
            };
            let (plain, _) = render_world(&scene, &world, &in_order);
            // Past the limit a band leaves out the faces it cannot list
            // (that frame is wrong) and the frame is drawn again in order.
            let (fast, stats) = render_world(&scene, &world, &options);
            assert!(fast == plain, "{shading}: the image changed");
            assert_eq!(stats.hidden, 0, "{shading}: drawn again in order");
            assert!(
                plain.rgb.iter().any(|&b| b != 0),
                "{shading}: the tube shows"
            );
        }
    }

    /// A renderer reports the threads its frames run on: its own pool's
    /// count, or the global pool's for 0.
    #[test]
    fn progress_counts_every_row_of_every_frame() {
        let mesh = crate::prepare::tests::seam_mesh();
        let world = world_of(&mesh);
        for shading in ["flat", "phong"] {
            let mut scene = Scene::parse(
                &format!(
                    "width = 40\nheight = 37\nshading = \"{shading}\"\n[camera]\neye = [1, 2, 6]\n"
                ),
                std::path::Path::new("s.toml"),
                std::path::Path::new("."),
            )
            .unwrap();
            scene.models = vec![crate::scene::ModelSpec::new("m.obj")];
            let mut renderer = Renderer::new(2);
            let progress = renderer.progress();
            assert_eq!(progress.rows(), (0, 0));
            for band_rows in [0, 5] {
                let options = Options {
                    band_rows,
                    ..Options::default()
                };
                renderer.render(&scene, &world, &options);
                assert_eq!(progress.rows(), (37, 37), "{shading}, bands of {band_rows}");
            }
        }
    }

    #[test]
    fn renderer_reports_its_threads() {
        assert_eq!(Renderer::new(3).threads(), 3);
        assert_eq!(Renderer::new(1).threads(), 1);
        assert_eq!(Renderer::new(0).threads(), rayon::current_num_threads());
    }

    /// A small deterministic generator of awkward doubles: ordinary values
    /// at many scales, exact halves of a snapping step, and the edge cases.
    struct Doubles(u64);

    impl Doubles {
        fn next_u64(&mut self) -> u64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            self.0 >> 11
        }

        fn unit(&mut self) -> f64 {
            self.next_u64() as f64 / (1u64 << 53) as f64
        }

        fn any(&mut self) -> f64 {
            const SPECIAL: [f64; 12] = [
                0.0,
                -0.0,
                0.5,
                -0.5,
                1.5,
                -2.5,
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::NAN,
                f64::MIN_POSITIVE,
                1e300,
                -1e300,
            ];
            match self.next_u64() % 8 {
                0 => SPECIAL[(self.next_u64() % 12) as usize],
                // An exact half step (a tie) at some magnitude.
                1 => ((self.next_u64() % (1 << 30)) as f64 - (1 << 29) as f64 + 0.5) / 256.0,
                2 => f64::from_bits(self.next_u64() << 11 | self.next_u64() & 0x7ff),
                _ => (self.unit() - 0.5) * 10f64.powi((self.next_u64() % 24) as i32 - 8),
            }
        }
    }

    #[test]
    fn vertex_light_table_is_direct_gouraud_lighting_bit_for_bit() {
        let mesh = crate::prepare::tests::seam_mesh();
        let mut scene = Scene::parse(
            "shading = \"gouraud\"\nambient = [0.1, 0.1, 0.1]\n\
             [camera]\neye = [1, 2, 6]\ntarget = [1, 1, 1]\n\
             [[light]]\nposition = [4, 5, 6]\n\
             [[light]]\ndirection = [1, -1, 0]\nintensity = [0.3, 0.2, 0.1]\n\
",
            std::path::Path::new("s.toml"),
            std::path::Path::new("."),
        )
        .unwrap();
        scene.models = vec![crate::scene::ModelSpec::new("m.obj"); 2];
        // Two models, the second moved and turned: its table part starts
        // after the first's.
        let turned =
            DMat4::from_rotation_y(0.7) * DMat4::from_translation(DVec3::new(0.5, -1.0, 0.25));
        let world = World {
            models: vec![
                crate::prepare::prepare_with(&DMat4::IDENTITY, 30.0, &mesh, true),
                crate::prepare::prepare_with(&turned, 30.0, &mesh, true),
            ],
            vertex_normals: true,
        };
        let ctx = ShadeContext::new(&scene, &world, Terms::ALL);
        let mut frames = Vec::new();
        let mut base = 0;
        for m in &world.models {
            frames.push(ModelFrame {
                outside: false,
                cull_back: false,
                check_culled: false,
                slot_base: 0,
                vert_base: 0,
                tri_base: 0,
                light_base: base,
            });
            base += m.light_keys.len();
        }
        let mut table = Vec::new();
        light_vertices(&ctx, &frames, base, &mut table);
        assert_eq!(table.len(), base);
        let mut lit_back = 0;
        for (model, mf) in world.models.iter().zip(&frames) {
            let part = &table[mf.light_base..mf.light_base + model.light_keys.len()];
            for tri in &model.triangles {
                for &c in &tri.corners {
                    for side in [None, Some(true), Some(false)] {
                        let direct = corner_attrs(&ctx, model, c as usize, tri.face, side, None);
                        let read =
                            corner_attrs(&ctx, model, c as usize, tri.face, side, Some(part));
                        assert_eq!(direct.map(f32::to_bits), read.map(f32::to_bits));
                        lit_back += usize::from(side.is_none() && direct[3..] != [0.0; 3]);
                    }
                }
            }
        }
        // Both sides are lit somewhere (the test compares something).
        assert!(lit_back > 0);
    }

    #[test]
    fn snap_i32_is_snap_for_every_kind_of_value() {
        let mut d = Doubles(7);
        for _ in 0..200_000 {
            let px = d.any();
            assert_eq!(
                snap_i32(px),
                SubPx::snap(px).0 as i32,
                "{px:e} ({:#x})",
                px.to_bits()
            );
        }
        for px in [
            MAX_ABS_PX,
            -MAX_ABS_PX,
            MAX_ABS_PX + 0.5 / 256.0,
            4_503_599_627_370_496.0 / 256.0,
            4_503_599_627_370_495.5 / 256.0,
            0.49999999999999994 / 256.0,
            -0.49999999999999994 / 256.0,
        ] {
            assert_eq!(snap_i32(px), SubPx::snap(px).0 as i32, "{px:e}");
        }
    }

    #[test]
    fn vertex_transform_is_transform_vertex_bit_for_bit() {
        let cameras = [
            ([0.0, 0.0, 10.0], [0.0, 0.0, 0.0], 0.1, 100.0),
            ([3.0, -2.0, 1.5], [0.2, 0.4, -0.3], 0.5, 20.0),
            ([1e4, 2e4, -3e4], [1e4, 2e4, -3e4 + 1.0], 1e-3, 1e6),
        ];
        let mut d = Doubles(11);
        for (eye, target, near, far) in cameras {
            let camera = crate::scene::Camera {
                eye: Vec3::from(eye),
                target: Vec3::from(target),
                near,
                far,
                ..crate::scene::Camera::default()
            };
            for (w, h) in [(1920u32, 1080u32), (64, 48), (3840, 2160)] {
                let m = transform::clip_from_world(&camera, w, h);
                let volume = ClipVolume {
                    near: f64::from(near),
                    far: f64::from(far),
                    width: f64::from(w),
                    height: f64::from(h),
                };
                let xf = VertexTransform::new(&m, &volume);
                let centre = DVec3::from(target.map(f64::from));
                let dist = (DVec3::from(eye.map(f64::from)) - centre).length();
                let mut inside = 0;
                for k in 0..30_000 {
                    // Mostly around the target at every scale (inside,
                    // outside each plane, near the planes), some anywhere.
                    let p = if k % 10 == 0 {
                        DVec3::new(d.any(), d.any(), d.any())
                    } else {
                        let s = 10f64.powi(k % 6 - 3);
                        centre
                            + DVec3::new(d.unit() - 0.5, d.unit() - 0.5, d.unit() - 0.5)
                                * (s * dist)
                    };
                    let a = xf.apply(p);
                    let b = transform_vertex(&m, &volume, p);
                    assert_eq!(a.code, b.code, "{p}");
                    if a.code == 0 {
                        inside += 1;
                        assert_eq!((a.x, a.y), (b.x, b.y), "{p}");
                        assert_eq!(a.inv_w.to_bits(), b.inv_w.to_bits(), "{p}");
                    }
                }
                assert!(inside > 5_000, "{inside} vertices inside");
            }
        }
    }
}
