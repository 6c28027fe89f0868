//! Analytic spheres (SCENE.md `[[sphere]]`, "Normals": `N = P - center`,
//! the inside lit with `N` negated): conservative screen bounds, then per
//! sample the ray through the sample centre against the sphere, depth-tested
//! against the meshes with the same strict test (spheres come after all
//! models in the draw order, so a mesh wins an exact tie). The hit is lit
//! at `P - eye = t * dir`, in f64, relative to the eye as the meshes are.

use glam::{DVec3, Vec3};

use crate::raster::span::{Band, BandStats, Run, Shader, NONE};
use crate::raster::Grid;
use crate::render::ShadeContext;
use crate::scene::{Material, Scene};
use crate::transform;

/// The eye's rays: the point at view depth `t` through pixel (px, py) is
/// `eye + t * dir(px, py)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rays {
    /// Eye, world space.
    pub eye: DVec3,
    forward: DVec3,
    right: DVec3,
    up: DVec3,
    width: f64,
    height: f64,
    /// Near distance.
    pub near: f64,
    /// Far distance.
    pub far: f64,
}

impl Rays {
    /// The rays of `scene`'s camera.
    pub fn new(scene: &Scene) -> Rays {
        let c = &scene.camera;
        let eye = c.eye.as_dvec3();
        let forward = (c.target.as_dvec3() - eye).normalize();
        let right = forward.cross(c.up.as_dvec3()).normalize();
        let up = right.cross(forward);
        let tan_half = (f64::from(c.fov_y_deg).to_radians() * 0.5).tan();
        let aspect = f64::from(scene.width) / f64::from(scene.height);
        Rays {
            eye,
            forward,
            right: right * tan_half * aspect,
            up: up * tan_half,
            width: f64::from(scene.width),
            height: f64::from(scene.height),
            near: f64::from(c.near),
            far: f64::from(c.far),
        }
    }

    /// Direction through pixel point (px, py), scaled so its component
    /// along the view direction is 1.
    pub fn dir(&self, px: f64, py: f64) -> DVec3 {
        let ndc_x = 2.0 * px / self.width - 1.0;
        let ndc_y = 1.0 - 2.0 * py / self.height;
        self.forward + self.right * ndc_x + self.up * ndc_y
    }
}

/// A sphere ready to draw.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScreenSphere {
    /// Centre.
    pub center: DVec3,
    /// Radius.
    pub radius: f64,
    /// Material.
    pub material: Material,
    /// Sample rows and columns that can be covered (inclusive).
    pub rows: (i64, i64),
    /// Sample columns.
    pub cols: (i64, i64),
    /// The camera's rays.
    pub rays: Rays,
}

/// Where a sample's ray meets a sphere: view depth and whether it is the
/// inside (the far root, where the near plane cuts the sphere or the eye is
/// inside it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    /// View depth (`w`).
    pub t: f64,
    /// The inside shows.
    pub inside: bool,
}

/// The point a sphere is lit at for one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpherePoint {
    /// The visible hit.
    pub hit: Hit,
    /// `P - eye`: the ray's direction times the hit's depth.
    pub from_eye: DVec3,
    /// Unit `N = P - centre`, negated where the inside shows.
    pub n: Vec3,
}

impl ScreenSphere {
    /// Where the ray through pixel point (px, py) is lit, if it hits:
    /// `P - eye` and `N = (eye - centre) + (P - eye)`, normalised, in f64
    /// (the same for the sphere and its eye moved together).
    pub fn lit_point(&self, px: f64, py: f64) -> Option<SpherePoint> {
        let hit = self.hit(px, py)?;
        let from_eye = self.rays.dir(px, py) * hit.t;
        let n = ((self.rays.eye - self.center) + from_eye).normalize_or_zero();
        let n = if hit.inside { -n } else { n };
        Some(SpherePoint {
            hit,
            from_eye,
            n: n.as_vec3(),
        })
    }

    /// The visible hit of the ray through pixel point (px, py), between the
    /// near and far planes.
    pub fn hit(&self, px: f64, py: f64) -> Option<Hit> {
        let d = self.rays.dir(px, py);
        let oc = self.rays.eye - self.center;
        let a = d.dot(d);
        let b = d.dot(oc);
        let c = oc.dot(oc) - self.radius * self.radius;
        let disc = b * b - a * c;
        if disc < 0.0 {
            return None;
        }
        // Numerically stable roots.
        let q = -(b + b.signum() * disc.sqrt());
        let (r1, r2) = if q == 0.0 { (0.0, 0.0) } else { (q / a, c / q) };
        let (t1, t2) = if r1 <= r2 { (r1, r2) } else { (r2, r1) };
        let visible = |t: f64| t >= self.rays.near && t <= self.rays.far;
        if visible(t1) {
            Some(Hit {
                t: t1,
                inside: false,
            })
        } else if visible(t2) {
            Some(Hit {
                t: t2,
                inside: true,
            })
        } else {
            None
        }
    }
}

/// Screen bounds of every sphere of `scene`, in draw order.
pub fn prepare_spheres(scene: &Scene, clip_from_world: &glam::DMat4) -> Vec<ScreenSphere> {
    let grid = Grid::new(scene.width, scene.height, scene.samples);
    let rays = Rays::new(scene);
    let s = f64::from(scene.samples);
    scene
        .spheres
        .iter()
        .map(|sp| {
            let center = sp.center.as_dvec3();
            let radius = f64::from(sp.radius);
            let full = ((0, grid.rows - 1), (0, grid.cols - 1));
            // A sphere reaching the near plane (or holding the eye) may
            // cover anything; otherwise its bounding box's corners bound it.
            let depth = (center - rays.eye).dot(rays.forward);
            let (rows, cols) = if depth - radius * 1.0001 <= rays.near {
                full
            } else {
                let mut lo = (f64::INFINITY, f64::INFINITY);
                let mut hi = (f64::NEG_INFINITY, f64::NEG_INFINITY);
                for k in 0..8 {
                    let corner = center
                        + DVec3::new(
                            if k & 1 == 0 { -radius } else { radius },
                            if k & 2 == 0 { -radius } else { radius },
                            if k & 4 == 0 { -radius } else { radius },
                        );
                    match transform::pixel_from_world(
                        clip_from_world,
                        corner,
                        scene.width,
                        scene.height,
                    ) {
                        Some((px, py)) => {
                            lo = (lo.0.min(px), lo.1.min(py));
                            hi = (hi.0.max(px), hi.1.max(py));
                        }
                        None => {
                            lo = (f64::NEG_INFINITY, f64::NEG_INFINITY);
                            hi = (f64::INFINITY, f64::INFINITY);
                        }
                    }
                }
                #[allow(clippy::cast_possible_truncation)]
                let to_sample = |v: f64, max: i64| ((v * s).floor() as i64).clamp(0, max);
                (
                    (
                        to_sample(lo.1 - 1.0, grid.rows - 1),
                        to_sample(hi.1 + 1.0, grid.rows - 1),
                    ),
                    (
                        to_sample(lo.0 - 1.0, grid.cols - 1),
                        to_sample(hi.0 + 1.0, grid.cols - 1),
                    ),
                )
            };
            ScreenSphere {
                center,
                radius,
                material: sp.material,
                rows,
                cols,
                rays,
            }
        })
        .collect()
}

/// Depth-tests every sphere's samples in `band` (after its triangles).
/// Sphere `k` gets surface id `first_id + k`.
pub fn draw_spheres<S: Shader>(
    band: &mut Band,
    grid: &Grid,
    spheres: &[ScreenSphere],
    first_id: usize,
    immediate: Option<&S>,
    stats: &mut BandStats,
) {
    for (k, sp) in spheres.iter().enumerate() {
        let id = u32::try_from(first_id + k).unwrap_or(NONE - 1);
        let r_lo = sp.rows.0.max(band.row0);
        let r_hi = sp.rows.1.min(band.row0 + band.rows - 1);
        for r in r_lo..=r_hi {
            let py = grid.coord(r);
            for c in sp.cols.0..=sp.cols.1 {
                let px = grid.coord(c);
                let Some(hit) = sp.hit(f64::from(px), f64::from(py)) else {
                    continue;
                };
                stats.tested += 1;
                #[allow(clippy::cast_possible_truncation)]
                let z = (1.0 / hit.t) as f32;
                let idx = usize::try_from((r - band.row0) * band.cols + c).unwrap_or(0);
                if z > band.depth[idx] {
                    band.depth[idx] = z;
                    band.id[idx] = id;
                    stats.written += 1;
                    if let Some(shader) = immediate {
                        band.color[idx] = shader.shade(id, px, py);
                    }
                }
            }
        }
    }
}

/// A mesh shader extended with the spheres, whose ids follow the setups.
pub struct WithSpheres<'a, S> {
    inner: &'a S,
    spheres: &'a [ScreenSphere],
    ctx: &'a ShadeContext<'a>,
    first_id: usize,
}

impl<'a, S> WithSpheres<'a, S> {
    /// Wraps `inner`; sphere `k` has id `first_id + k`.
    pub fn new(
        inner: &'a S,
        spheres: &'a [ScreenSphere],
        ctx: &'a ShadeContext<'a>,
        first_id: usize,
    ) -> Self {
        WithSpheres {
            inner,
            spheres,
            ctx,
            first_id,
        }
    }
}

impl<S> WithSpheres<'_, S> {
    /// Whether `id` is a sphere's (ids past the spheres', as the renderer's
    /// late back faces, are the mesh shader's).
    #[inline(always)]
    fn is_sphere(&self, id: u32) -> bool {
        (id as usize).wrapping_sub(self.first_id) < self.spheres.len()
    }
}

impl<S: Shader> Shader for WithSpheres<'_, S> {
    #[inline]
    fn shade_u8(&self, id: u32, px: f32, py: f32) -> [u8; 3] {
        if !self.is_sphere(id) {
            return self.inner.shade_u8(id, px, py);
        }
        let c = crate::light::clamp01(self.shade(id, px, py));
        [
            crate::light::to_u8(c.x),
            crate::light::to_u8(c.y),
            crate::light::to_u8(c.z),
        ]
    }

    fn constant_for(&self, id: u32) -> bool {
        !self.is_sphere(id) && self.inner.constant_for(id)
    }

    fn face_u8(&self, tag: u32, back: bool) -> Option<[u8; 3]> {
        self.inner.face_u8(tag, back)
    }

    #[inline]
    fn shade_runs_u8(&self, grid: &Grid, py: f32, runs: &[Run], out: &mut [u8]) {
        // Consecutive mesh runs go to the inner shader together.
        let mut rest = runs;
        while !rest.is_empty() {
            let meshes = rest
                .iter()
                .position(|r| self.is_sphere(r.id))
                .unwrap_or(rest.len());
            self.inner.shade_runs_u8(grid, py, &rest[..meshes], out);
            if let Some(sphere) = rest.get(meshes) {
                let (a, b) = (3 * sphere.start as usize, 3 * sphere.end as usize);
                self.shade_run_u8(sphere.id, grid, i64::from(sphere.start), py, &mut out[a..b]);
            }
            rest = rest.get(meshes + 1..).unwrap_or(&[]);
        }
    }

    #[inline]
    fn shade_run_u8(&self, id: u32, grid: &Grid, c0: i64, py: f32, out: &mut [u8]) {
        if !self.is_sphere(id) {
            return self.inner.shade_run_u8(id, grid, c0, py, out);
        }
        for (k, px) in out.chunks_exact_mut(3).enumerate() {
            #[allow(clippy::cast_possible_wrap)]
            let c = c0 + k as i64;
            px.copy_from_slice(&self.shade_u8(id, grid.coord(c), py));
        }
    }

    #[inline]
    fn shade(&self, id: u32, px: f32, py: f32) -> Vec3 {
        if !self.is_sphere(id) {
            return self.inner.shade(id, px, py);
        }
        let sp = &self.spheres[id as usize - self.first_id];
        let Some(at) = sp.lit_point(f64::from(px), f64::from(py)) else {
            return Vec3::ZERO;
        };
        self.ctx.phong_from_eye(at.from_eye, at.n, &sp.material)
    }
}
