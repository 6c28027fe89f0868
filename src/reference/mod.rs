//! The reference renderer: the exact oracle that accuracy tests and the
//! run-time-against-error report measure the fast path against, written
//! from SCENE.md alone (every section), in f64, brute force per sample.
//!
//! It may use [`crate::scene`] and [`crate::mesh`] and nothing else of the
//! crate (`tests/reference_independent.rs` enforces that), so that it
//! cannot share a bug with the fast path. Its own placement, camera,
//! clipping, snapping, triangulation, normals, Phong model and spheres live
//! in [`geometry`], [`faces`] and [`shade`]; this file holds coverage,
//! depth and the frame:
//!
//! - Coverage: for every sample and every triangle (of the convex polygon
//!   clipped to near, far and a band 2^40 pixels around the viewport, then
//!   fan-split) whose bounding box holds it, an exact-sign edge test in
//!   i128 on the snapped positions, in a grid where samples sit on
//!   integers (snapped 1/256 coordinates times `s`, sample centres at
//!   `256 c + 128`), with the top-left rule.
//! - Depth: the view depth `w` where `1/w` is the plane through the snapped
//!   vertices (SCENE.md: "depth and every interpolated value are planes
//!   through the snapped positions"), evaluated in f64 from the exact edge
//!   functions; nearer wins, ties to the earlier surface (models in order,
//!   faces in order, then spheres in order). A sphere's depth is its ray's
//!   root. (The unsnapped world plane's depth differs from it by up to
//!   about 1e-4 relative on faces seen edge-on, which is enough to reorder
//!   the two faces of a silhouette fold.)
//! - Shading: the Phong model at the point and normal the SCENE.md table
//!   gives. Interpolated values (the surface point, vertex normals,
//!   gouraud's vertex colours, clamped to [0, 1] at the vertex) are planes
//!   through the snapped positions, perspective-correct: each clipped
//!   vertex carries its barycentrics in the world triangle, and `b/w`,
//!   `1/w` are interpolated on screen by the exact edge functions.
//! - Per sample it reports margins: the distance to the nearest edge line
//!   (and sphere outline) and the relative gap to the second-nearest depth,
//!   so a comparison can tell a genuine tie from a bug.
//!
//! `cull = "auto"` draws everything: auto culling must not change the
//! image, so not culling is always a correct implementation of it.

pub mod faces;
pub mod geometry;
pub mod shade;

use glam::DVec3;
use rayon::prelude::*;

use crate::mesh::Mesh;
use crate::scene::{Cull, Scene, Shading};
use faces::{build_faces, unit_or_zero, Face};
use geometry::{clip_to_view, snap, View, SUBPX};
use shade::{clamp01, sphere_hit, sphere_outline_margin, to_byte, Coefficients, Lighting};

/// The reference's image and what it knows about every sample.
#[derive(Debug, Clone, PartialEq)]
pub struct ReferenceImage {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Samples a pixel side.
    pub samples: u32,
    /// 8-bit RGB, row-major from the top: `floor(255 * I + 0.5)`.
    pub rgb: Vec<u8>,
    /// Per pixel, the mean of its samples' clamped intensities (before the
    /// 8-bit rounding).
    pub intensity: Vec<[f64; 3]>,
    /// Per sample, row-major over the `width * samples` by
    /// `height * samples` grid; empty from [`render_image`].
    pub samples_info: Vec<SampleInfo>,
}

/// What decided one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleInfo {
    /// What won it.
    pub surface: RefSurface,
    /// View depth of the winner (infinite for the background).
    pub depth: f64,
    /// Distance in pixels from the sample centre to the nearest edge line
    /// of any drawn triangle whose bounding box, grown by one pixel, holds
    /// the sample, or to the outline of a sphere (0 exactly on an edge):
    /// coverage within a small multiple of f32 rounding of this distance
    /// may legitimately differ from the fast path.
    pub edge_margin_px: f64,
    /// `|d1 - d2| / d1` of the nearest and second-nearest depths of the
    /// surfaces covering the sample (infinite with fewer than two).
    pub depth_margin: f64,
    /// The sample's intensity, clamped to [0, 1].
    pub color: [f64; 3],
}

/// A surface of the scene.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum RefSurface {
    /// Nothing: the background shows.
    Background,
    /// Polygon `face` (file order) of `[[model]]` number `model`.
    Face {
        /// Index of the model.
        model: u32,
        /// Index of the polygon in the file.
        face: u32,
    },
    /// `[[sphere]]` number `k`.
    Sphere(u32),
}

/// Renders `scene` with `meshes` (one per `[[model]]`, as loaded by
/// [`crate::mesh::Mesh::load`]), keeping every sample's [`SampleInfo`].
pub fn render(scene: &Scene, meshes: &[Mesh]) -> ReferenceImage {
    render_inner(scene, meshes, true)
}

/// [`render`] without [`ReferenceImage::samples_info`] (which at 8 x 8
/// samples a pixel can take gigabytes): the image and intensities only.
pub fn render_image(scene: &Scene, meshes: &[Mesh]) -> ReferenceImage {
    render_inner(scene, meshes, false)
}

/// Runs `f` (a render, say) in a rayon pool of `threads` workers, so that
/// the rows it renders in parallel use that many; 0, or a pool that cannot
/// be made, runs it in the current pool (the global one: all cores). Rows
/// are independent and collected in order, so the image is the same for
/// any number. The reference's own pool, not the fast renderer's.
pub fn on_threads<R: Send>(threads: usize, f: impl FnOnce() -> R + Send) -> R {
    let pool = (threads != 0)
        .then(|| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .ok()
        })
        .flatten();
    match pool {
        Some(pool) => pool.install(f),
        None => f(),
    }
}

/// One triangle of a face's triangulation, in world space, with what
/// shading needs at its corners.
#[derive(Debug, Clone)]
struct WorldTriangle {
    model: u32,
    face: u32,
    corners: [DVec3; 3],
    /// Unit vertex normals (phong).
    corner_normals: [DVec3; 3],
    /// Vertex colours clamped to [0, 1], front and back (gouraud).
    corner_colors: [[DVec3; 3]; 2],
}

/// One triangle of a clipped, fan-split polygon on screen.
#[derive(Debug, Clone)]
struct ScreenTriangle {
    /// Index into the world triangles.
    world: u32,
    /// Snapped positions times `samples` (sample centres at `256 c + 128`),
    /// ordered so that the signed area is positive.
    x: [i64; 3],
    y: [i64; 3],
    /// Edge `k` (vertex `k` to `k + 1`) is a top or a left edge.
    top_left: [bool; 3],
    /// `1 / (|edge k| * 256 * samples)`: an edge function times this is a
    /// distance in pixels.
    inv_len_px: [f64; 3],
    /// `1 / w` of the vertices (in the order above).
    inv_w: [f64; 3],
    /// Barycentrics of the vertices in the world triangle.
    bary: [DVec3; 3],
    /// Twice the area, > 0.
    area2: i128,
    /// Clockwise on screen (its back faces the viewer).
    back: bool,
    /// Sample rows and columns of the bounding box grown by one pixel.
    rows: (i64, i64),
    cols: (i64, i64),
}

/// Everything a frame shares.
struct Prepared<'a> {
    scene: &'a Scene,
    view: View,
    lighting: Lighting,
    faces: Vec<Vec<Face>>,
    world: Vec<WorldTriangle>,
    screen: Vec<ScreenTriangle>,
    /// Per pixel row, the screen triangles (in scene order) whose grown
    /// bounding box touches it.
    bins: Vec<Vec<u32>>,
    /// Sample columns.
    cols: i64,
    /// Samples a pixel side.
    samples: i64,
}

/// The nearest and second-nearest surfaces at a sample so far.
#[derive(Debug, Clone, Copy)]
struct Nearest {
    depth: f64,
    /// Screen triangle index, or `SPHERE_BASE + k`, or `NOTHING`.
    id: u64,
    /// For a sphere, whether its inside shows.
    inside: bool,
    /// For a triangle, the world barycentrics of the sample.
    bary: [f64; 3],
    second: f64,
    edge_margin_px: f64,
}

const NOTHING: u64 = u64::MAX;
const SPHERE_BASE: u64 = 1 << 40;

impl Default for Nearest {
    fn default() -> Self {
        Nearest {
            depth: f64::INFINITY,
            id: NOTHING,
            inside: false,
            bary: [0.0; 3],
            second: f64::INFINITY,
            edge_margin_px: f64::INFINITY,
        }
    }
}

impl Nearest {
    /// Offers a covering surface; a tie keeps the earlier one. `bary` is
    /// computed only when it wins.
    fn offer(&mut self, depth: f64, id: u64, inside: bool, bary: impl FnOnce() -> [f64; 3]) {
        if depth < self.depth {
            self.second = self.depth;
            self.depth = depth;
            self.id = id;
            self.inside = inside;
            self.bary = bary();
        } else if depth < self.second {
            self.second = depth;
        }
    }
}

fn render_inner(scene: &Scene, meshes: &[Mesh], keep_samples: bool) -> ReferenceImage {
    let prepared = prepare(scene, meshes);
    let (w, h, s) = (scene.width, scene.height, scene.samples);
    let rows: Vec<RowOut> = (0..h)
        .into_par_iter()
        .map(|j| prepared.render_row(j, keep_samples))
        .collect();
    let mut image = ReferenceImage {
        width: w,
        height: h,
        samples: s,
        rgb: Vec::with_capacity(w as usize * h as usize * 3),
        intensity: Vec::with_capacity(w as usize * h as usize),
        samples_info: Vec::new(),
    };
    if keep_samples {
        image
            .samples_info
            .reserve(w as usize * h as usize * (s * s) as usize);
    }
    for row in rows {
        image.rgb.extend(row.rgb);
        image.intensity.extend(row.intensity);
        image.samples_info.extend(row.samples);
    }
    image
}

/// Places every model, clips, projects and snaps every triangle, and bins
/// the triangles by pixel row.
fn prepare<'a>(scene: &'a Scene, meshes: &[Mesh]) -> Prepared<'a> {
    let view = View::new(&scene.camera, scene.width, scene.height);
    let lighting = Lighting::new(scene);
    let s = i64::from(scene.samples);
    let (cols, rows) = (i64::from(scene.width) * s, i64::from(scene.height) * s);
    let vertex_normals = matches!(scene.shading, Shading::Gouraud | Shading::Phong);
    let faces: Vec<Vec<Face>> = scene
        .models
        .iter()
        .zip(meshes)
        .map(|(spec, mesh)| build_faces(spec, mesh, vertex_normals))
        .collect();

    let mut world = Vec::new();
    let mut screen = Vec::new();
    for (m, model_faces) in faces.iter().enumerate() {
        for (f, face) in model_faces.iter().enumerate() {
            let material = Coefficients::from(&face.material);
            for t in &face.triangles {
                // Step 1: the world triangle and its corner data.
                let corners = t.map(|k| face.positions[k]);
                let corner_normals = if vertex_normals {
                    t.map(|k| face.corner_normals[k])
                } else {
                    [face.unit_normal; 3]
                };
                let corner_colors = if scene.shading == Shading::Gouraud {
                    [1.0, -1.0].map(|side| {
                        [0, 1, 2].map(|k| {
                            clamp01(lighting.phong(corners[k], corner_normals[k] * side, &material))
                        })
                    })
                } else {
                    [[DVec3::ZERO; 3]; 2]
                };
                let world_index = u32::try_from(world.len()).unwrap_or(u32::MAX);
                world.push(WorldTriangle {
                    model: u32::try_from(m).unwrap_or(u32::MAX),
                    face: u32::try_from(f).unwrap_or(u32::MAX),
                    corners,
                    corner_normals,
                    corner_colors,
                });

                // Step 2: clip against near, far and the band, project and snap.
                let bary = [DVec3::X, DVec3::Y, DVec3::Z];
                let clip = [0, 1, 2].map(|k| view.clip_from_world(corners[k], bary[k]));
                let polygon = clip_to_view(clip, &view);
                let snapped: Vec<Projected> = polygon
                    .iter()
                    .map(|&c| {
                        let (px, py) = view.pixel_from_clip(c);
                        Projected {
                            x: snap(px) * s,
                            y: snap(py) * s,
                            w: c.w,
                            bary: c.bary,
                        }
                    })
                    .collect();

                // Step 3: the fan of the convex polygon, one setup each.
                for k in 1..snapped.len().saturating_sub(1) {
                    let tri = [snapped[0], snapped[k], snapped[k + 1]];
                    if let Some(st) = screen_triangle(tri, world_index, s, cols, rows) {
                        if !(scene.cull == Cull::Back && st.back) {
                            screen.push(st);
                        }
                    }
                }
            }
        }
    }

    // Step 4: bin by pixel row.
    let mut bins = vec![Vec::new(); scene.height as usize];
    for (i, st) in screen.iter().enumerate() {
        let first = (st.rows.0.max(0) / s) as usize;
        let last = (st.rows.1.min(rows - 1) / s) as usize;
        for bin in &mut bins[first..=last] {
            bin.push(u32::try_from(i).unwrap_or(u32::MAX));
        }
    }
    Prepared {
        scene,
        view,
        lighting,
        faces,
        world,
        screen,
        bins,
        cols,
        samples: s,
    }
}

/// `ceil(a / b)` and `floor(a / b)` for `b > 0`.
fn ceil_div(a: i64, b: i64) -> i64 {
    -((-a).div_euclid(b))
}

fn floor_div(a: i64, b: i64) -> i64 {
    a.div_euclid(b)
}

/// A clipped vertex on screen: snapped position times `samples`, depth and
/// barycentrics in its world triangle.
#[derive(Debug, Clone, Copy)]
struct Projected {
    x: i64,
    y: i64,
    w: f64,
    bary: DVec3,
}

/// Sets up one screen triangle of snapped vertices: `None` if it has zero
/// area (it covers nothing) or its grown bounding box misses the sample
/// grid.
fn screen_triangle(
    v: [Projected; 3],
    world: u32,
    s: i64,
    cols: i64,
    rows: i64,
) -> Option<ScreenTriangle> {
    let mut x = v.map(|p| p.x);
    let mut y = v.map(|p| p.y);
    let mut w = v.map(|p| p.w);
    let mut bary = v.map(|p| p.bary);
    let area = |x: [i64; 3], y: [i64; 3]| {
        i128::from(x[1] - x[0]) * i128::from(y[2] - y[0])
            - i128::from(x[2] - x[0]) * i128::from(y[1] - y[0])
    };
    let mut area2 = area(x, y);
    if area2 == 0 {
        return None;
    }
    // Positive area in y-down pixels is clockwise on screen: the back.
    let back = area2 > 0;
    if area2 < 0 {
        x.swap(1, 2);
        y.swap(1, 2);
        w.swap(1, 2);
        bary.swap(1, 2);
        area2 = -area2;
    }
    let half = (SUBPX as i64) / 2;
    let step = SUBPX as i64;
    let (xmin, xmax) = (x[0].min(x[1]).min(x[2]), x[0].max(x[1]).max(x[2]));
    let (ymin, ymax) = (y[0].min(y[1]).min(y[2]), y[0].max(y[1]).max(y[2]));
    // Samples c with xmin <= 256 c + 128 <= xmax, grown by one pixel.
    let cols_grown = (
        ceil_div(xmin - half, step) - s,
        floor_div(xmax - half, step) + s,
    );
    let rows_grown = (
        ceil_div(ymin - half, step) - s,
        floor_div(ymax - half, step) + s,
    );
    if cols_grown.1 < 0 || cols_grown.0 >= cols || rows_grown.1 < 0 || rows_grown.0 >= rows {
        return None;
    }
    let mut top_left = [false; 3];
    let mut inv_len_px = [0.0; 3];
    for k in 0..3 {
        let j = (k + 1) % 3;
        let (dx, dy) = (x[j] - x[k], y[j] - y[k]);
        // Inside is to the right of each edge (positive area, y down): a
        // top edge runs right, a left edge runs up.
        top_left[k] = (dy == 0 && dx > 0) || dy < 0;
        inv_len_px[k] = 1.0 / ((dx as f64).hypot(dy as f64) * SUBPX * s as f64);
    }
    Some(ScreenTriangle {
        world,
        x,
        y,
        top_left,
        inv_len_px,
        inv_w: w.map(|w| 1.0 / w),
        bary,
        area2,
        back,
        rows: rows_grown,
        cols: cols_grown,
    })
}

impl ScreenTriangle {
    /// Edge functions at grid point `(xx, yy)`: `E_k` is twice the signed
    /// area of (vertex k, vertex k+1, point), positive inside.
    #[inline]
    fn edges(&self, xx: i64, yy: i64) -> [i128; 3] {
        [0usize, 1, 2].map(|k| {
            let j = (k + 1) % 3;
            i128::from(self.x[j] - self.x[k]) * i128::from(yy - self.y[k])
                - i128::from(self.y[j] - self.y[k]) * i128::from(xx - self.x[k])
        })
    }

    /// Inside by the top-left rule: every edge function positive, or zero
    /// on a top or left edge.
    #[inline]
    fn inside(&self, e: &[i128; 3]) -> bool {
        (0..3).all(|k| e[k] > 0 || (e[k] == 0 && self.top_left[k]))
    }

    /// Screen-space barycentrics of the snapped vertices at a point with
    /// edge functions `e`: `E_k` weighs the vertex opposite edge k, which
    /// is vertex k + 2.
    fn screen_weights(&self, e: &[i128; 3]) -> [f64; 3] {
        let area = self.area2 as f64;
        [e[1] as f64 / area, e[2] as f64 / area, e[0] as f64 / area]
    }

    /// The view depth `w` at a point with edge functions `e`: `1/w` is the
    /// plane through the snapped vertices (SCENE.md "Coverage and depth").
    fn depth(&self, e: &[i128; 3]) -> f64 {
        let l = self.screen_weights(e);
        1.0 / (l[0] * self.inv_w[0] + l[1] * self.inv_w[1] + l[2] * self.inv_w[2])
    }

    /// Barycentrics in the world triangle at a point with edge functions
    /// `e`, interpolated perspective-correctly through the snapped
    /// vertices (SCENE.md "Coverage and depth": every interpolated value is
    /// a plane through the snapped positions): `b/w` and `1/w` are affine
    /// on screen, `b = (b/w) / (1/w)`.
    fn world_barycentrics(&self, e: &[i128; 3]) -> [f64; 3] {
        let l = self.screen_weights(e);
        let mut over_w = DVec3::ZERO;
        let mut inv_w = 0.0;
        for ((b, l), w) in self.bary.iter().zip(l).zip(self.inv_w) {
            over_w += *b * (l * w);
            inv_w += l * w;
        }
        (over_w / inv_w).to_array()
    }
}

/// What one pixel row yields.
struct RowOut {
    rgb: Vec<u8>,
    intensity: Vec<[f64; 3]>,
    samples: Vec<SampleInfo>,
}

impl Prepared<'_> {
    /// Pixel coordinate of sample column (or row) `c`: `(c + 0.5) / s`.
    fn coord(&self, c: i64) -> f64 {
        (c as f64 + 0.5) / self.samples as f64
    }

    /// Covers, depth-tests and shades every sample of pixel row `j`.
    fn render_row(&self, j: u32, keep_samples: bool) -> RowOut {
        let s = self.samples;
        let r0 = i64::from(j) * s;
        let cols = self.cols;
        let mut nearest = vec![Nearest::default(); (s * cols) as usize];

        // Step 1: every triangle in the bin, in scene order, over its
        // grown bounding box: margins, coverage and depth.
        for &ti in &self.bins[j as usize] {
            let st = &self.screen[ti as usize];
            let r_lo = st.rows.0.max(r0);
            let r_hi = st.rows.1.min(r0 + s - 1);
            let c_lo = st.cols.0.max(0);
            let c_hi = st.cols.1.min(cols - 1);
            for r in r_lo..=r_hi {
                let yy = (SUBPX as i64) * r + (SUBPX as i64) / 2;
                let row = &mut nearest[((r - r0) * cols) as usize..((r - r0 + 1) * cols) as usize];
                for c in c_lo..=c_hi {
                    let xx = (SUBPX as i64) * c + (SUBPX as i64) / 2;
                    let e = st.edges(xx, yy);
                    let acc = &mut row[c as usize];
                    for (ek, inv_len) in e.iter().zip(st.inv_len_px) {
                        let d = (*ek as f64).abs() * inv_len;
                        acc.edge_margin_px = acc.edge_margin_px.min(d);
                    }
                    if !st.inside(&e) {
                        continue;
                    }
                    acc.offer(st.depth(&e), u64::from(ti), false, || {
                        st.world_barycentrics(&e)
                    });
                }
            }
        }

        // Step 2: spheres, after every model, in order.
        for (k, sphere) in self.scene.spheres.iter().enumerate() {
            for b in 0..s {
                let r = r0 + b;
                let py = self.coord(r);
                for c in 0..cols {
                    let px = self.coord(c);
                    let acc = &mut nearest[(b * cols + c) as usize];
                    let outline = sphere_outline_margin(&self.view, sphere, px, py);
                    acc.edge_margin_px = acc.edge_margin_px.min(outline);
                    if let Some(hit) = sphere_hit(&self.view, sphere, self.view.ray_dir(px, py)) {
                        acc.offer(hit.t, SPHERE_BASE + k as u64, hit.inside, || [0.0; 3]);
                    }
                }
            }
        }

        // Step 3: shade every sample and average each pixel.
        let width = self.scene.width as usize;
        let mut out = RowOut {
            rgb: Vec::with_capacity(width * 3),
            intensity: Vec::with_capacity(width),
            samples: Vec::with_capacity(if keep_samples { nearest.len() } else { 0 }),
        };
        let infos: Vec<SampleInfo> = (0..nearest.len())
            .map(|idx| {
                let (b, c) = (idx as i64 / cols, idx as i64 % cols);
                self.sample_info(&nearest[idx], c, r0 + b)
            })
            .collect();
        // The mean by division: `sum * (1 / 49)` of 49 samples of 0.5 is
        // below 0.5, and its byte 127.
        let count = (s * s) as f64;
        for i in 0..width as i64 {
            let mut sum = DVec3::ZERO;
            for b in 0..s {
                for a in 0..s {
                    sum += DVec3::from_array(infos[(b * cols + i * s + a) as usize].color);
                }
            }
            let mean = sum / count;
            out.intensity.push(mean.to_array());
            out.rgb
                .extend([to_byte(mean.x), to_byte(mean.y), to_byte(mean.z)]);
        }
        if keep_samples {
            out.samples = infos;
        }
        out
    }

    /// The sample's surface, margins and clamped colour.
    fn sample_info(&self, n: &Nearest, c: i64, r: i64) -> SampleInfo {
        let depth_margin = if n.second.is_finite() {
            (n.second - n.depth).abs() / n.depth
        } else {
            f64::INFINITY
        };
        let background = SampleInfo {
            surface: RefSurface::Background,
            depth: f64::INFINITY,
            edge_margin_px: n.edge_margin_px,
            depth_margin: f64::INFINITY,
            color: clamp01(self.scene.background.as_dvec3()).to_array(),
        };
        if n.id == NOTHING {
            return background;
        }
        let (surface, intensity) = if n.id >= SPHERE_BASE {
            let k = (n.id - SPHERE_BASE) as usize;
            let dir = self.view.ray_dir(self.coord(c), self.coord(r));
            let p = self.view.eye + dir * n.depth;
            let sphere = &self.scene.spheres[k];
            let outward = unit_or_zero(p - sphere.center.as_dvec3());
            let normal = if n.inside { -outward } else { outward };
            let m = Coefficients::from(&sphere.material);
            (
                RefSurface::Sphere(u32::try_from(k).unwrap_or(u32::MAX)),
                self.lighting.phong(p, normal, &m),
            )
        } else {
            let st = &self.screen[n.id as usize];
            let wt = &self.world[st.world as usize];
            let face = &self.faces[wt.model as usize][wt.face as usize];
            (
                RefSurface::Face {
                    model: wt.model,
                    face: wt.face,
                },
                self.shade_face(st, wt, face, n.bary),
            )
        };
        SampleInfo {
            surface,
            depth: n.depth,
            edge_margin_px: n.edge_margin_px,
            depth_margin,
            color: clamp01(intensity).to_array(),
        }
    }

    /// SCENE.md "Where P and N come from", with the sample's world
    /// barycentrics `l`; a triangle's back is lit with its normals negated.
    fn shade_face(
        &self,
        st: &ScreenTriangle,
        wt: &WorldTriangle,
        face: &Face,
        l: [f64; 3],
    ) -> DVec3 {
        let side = if st.back { -1.0 } else { 1.0 };
        let m = Coefficients::from(&face.material);
        let p = wt.corners[0] * l[0] + wt.corners[1] * l[1] + wt.corners[2] * l[2];
        match self.scene.shading {
            Shading::Flat => self
                .lighting
                .phong(face.centroid, face.unit_normal * side, &m),
            Shading::Faceted => self.lighting.phong(p, face.unit_normal * side, &m),
            Shading::Gouraud => {
                let colors = &wt.corner_colors[usize::from(st.back)];
                colors[0] * l[0] + colors[1] * l[1] + colors[2] * l[2]
            }
            Shading::Phong => {
                let terms = [0, 1, 2].map(|k| wt.corner_normals[k] * l[k]);
                let n = terms[0] + terms[1] + terms[2];
                // Zero length as exact arithmetic would find it: a sum far
                // below its terms is their rounding (opposite normals
                // halfway, where the weights are 0.5 give or take 1e-17),
                // not a direction.
                let size: f64 = terms.iter().map(|t| t.length()).sum();
                let n = if n.length() <= size * 1e-12 {
                    DVec3::ZERO
                } else {
                    unit_or_zero(n)
                };
                let n = if n == DVec3::ZERO {
                    face.unit_normal
                } else {
                    n
                };
                self.lighting.phong(p, n * side, &m)
            }
        }
    }
}

#[cfg(test)]
mod tests;
