//! Reference geometry, from SCENE.md "Placement" and "Camera and pixels"
//! alone: `T * R * S * F`, normals by the inverse transpose, the look-at
//! camera and its perspective, clipping in homogeneous space (near, far and
//! a wide band around the viewport), NDC to pixels and the snap to 1/256
//! pixel. Everything is f64 and written out by hand (no glam camera or
//! rotation helpers), so that it shares no convention with the fast path by
//! accident.

use glam::{DMat3, DVec3};

use crate::mesh::Mesh;
use crate::scene::{Camera, ModelSpec};

/// Sub-pixel steps per pixel (SCENE.md "Coverage and depth": 1/256 pixel).
pub const SUBPX: f64 = 256.0;

/// How far outside the viewport, in pixels, triangles are clipped
/// (SCENE.md "Coverage and depth": a guard band wide enough that snapped
/// coordinates cannot overflow). A vertex in f32 can lie ~1e38 pixels off
/// screen, where no snapped integer can hold it; clipping there, in clip
/// space, keeps each cut vertex's barycentrics true to where it is on
/// right. 2^40 pixels is far beyond any viewport, yet a pixel coordinate
/// there still has f64 steps of 2^-12 pixel, finer than the snap.
///
/// The limit is f64 itself: a cut point (and so the edge through it) is
/// placed to about 1e-16 of the size of the edge's ends. With one end on
/// or near the screen (a single far vertex) that is far below a pixel; an
/// edge whose two ends both lie far off screen on opposite sides is placed
/// only to about 1e-16 of their distance: from some 1e16 pixels out, not
/// even to a pixel.
pub const BAND_PX: f64 = (1u64 << 40) as f64;

/// Snapped coordinates are clamped to this many sub-pixel steps (2^47
/// pixels), so that scaled by 16 samples and multiplied in the edge
/// functions they stay far inside i128. After clipping to [`BAND_PX`] no
/// vertex comes near it; it is only a guard against a NaN or a bug, since
/// a clamped vertex no longer matches its barycentrics.
const SNAP_LIMIT: f64 = (1u64 << 55) as f64;

/// `world_from_model = T * R * S * F` of one model, kept as its parts so
/// that a point is carried step by step in f64.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Placement {
    /// Centre of the file's bounding box (`F` subtracts it), or zero.
    fit_centre: DVec3,
    /// `F`'s uniform scale `2 / largest extent`, or 1.
    fit_scale: f64,
    /// `S`.
    scale: DVec3,
    /// `R = Rz(z) * Ry(y) * Rx(x)`.
    rotation: DMat3,
    /// `T`.
    translate: DVec3,
}

/// `Rx(a)`: y towards z.
fn rotation_x(a: f64) -> DMat3 {
    let (s, c) = a.sin_cos();
    // Columns of [[1, 0, 0], [0, c, -s], [0, s, c]].
    DMat3::from_cols(
        DVec3::new(1.0, 0.0, 0.0),
        DVec3::new(0.0, c, s),
        DVec3::new(0.0, -s, c),
    )
}

/// `Ry(a)`: z towards x.
fn rotation_y(a: f64) -> DMat3 {
    let (s, c) = a.sin_cos();
    // Columns of [[c, 0, s], [0, 1, 0], [-s, 0, c]].
    DMat3::from_cols(
        DVec3::new(c, 0.0, -s),
        DVec3::new(0.0, 1.0, 0.0),
        DVec3::new(s, 0.0, c),
    )
}

/// `Rz(a)`: x towards y.
fn rotation_z(a: f64) -> DMat3 {
    let (s, c) = a.sin_cos();
    // Columns of [[c, -s, 0], [s, c, 0], [0, 0, 1]].
    DMat3::from_cols(
        DVec3::new(c, s, 0.0),
        DVec3::new(-s, c, 0.0),
        DVec3::new(0.0, 0.0, 1.0),
    )
}

impl Placement {
    /// The placement of `mesh` as `spec` says. `F` centres the bounding box
    /// of all the file's vertices (used by a face or not) and scales its
    /// largest extent to 2; a mesh of zero extent is only centred.
    pub fn new(spec: &ModelSpec, mesh: &Mesh) -> Placement {
        let (mut fit_centre, mut fit_scale) = (DVec3::ZERO, 1.0);
        if spec.fit && !mesh.positions.is_empty() {
            let mut lo = DVec3::splat(f64::INFINITY);
            let mut hi = DVec3::splat(f64::NEG_INFINITY);
            for p in &mesh.positions {
                let p = p.as_dvec3();
                lo = lo.min(p);
                hi = hi.max(p);
            }
            fit_centre = (lo + hi) * 0.5;
            let extent = (hi - lo).max_element();
            if extent > 0.0 {
                fit_scale = 2.0 / extent;
            }
        }
        let deg = spec.rotate_deg.as_dvec3() * (std::f64::consts::PI / 180.0);
        Placement {
            fit_centre,
            fit_scale,
            scale: spec.scale.as_dvec3(),
            rotation: rotation_z(deg.z) * rotation_y(deg.y) * rotation_x(deg.x),
            translate: spec.translate.as_dvec3(),
        }
    }

    /// `p_world = T + R (S (F p_model))`.
    pub fn world_from_model(&self, p_model: DVec3) -> DVec3 {
        let fitted = (p_model - self.fit_centre) * self.fit_scale;
        self.translate + self.rotation * (fitted * self.scale)
    }

    /// A file normal carried by the inverse transpose of the linear part
    /// `R S F`: `(R S k)^-T = R S^-1 / k`, and the positive `1/k` does not
    /// change the direction. Not normalised.
    pub fn world_normal(&self, n_model: DVec3) -> DVec3 {
        self.rotation * (n_model / self.scale)
    }
}

/// The camera of SCENE.md "Camera and pixels": a right-handed look-at and a
/// perspective with vertical field of view and aspect `width / height`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct View {
    /// Eye, world space.
    pub eye: DVec3,
    /// Unit view direction (the camera's -Z).
    pub forward: DVec3,
    /// Unit camera +X.
    pub right: DVec3,
    /// Unit camera +Y.
    pub up: DVec3,
    /// `tan(fov_y / 2)`.
    pub tan_half_fov: f64,
    /// `width / height`.
    pub aspect: f64,
    /// Near distance.
    pub near: f64,
    /// Far distance.
    pub far: f64,
    /// Image width, pixels.
    pub width: f64,
    /// Image height, pixels.
    pub height: f64,
}

/// A point in homogeneous clip space: `x, y` in `[-w, w]` inside the field
/// of view, `w` the distance in front of the eye (along `forward`); with
/// its barycentrics in the world triangle it lies on (clip space is affine
/// in world space, so both interpolate linearly along a clipped edge).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Clip {
    /// Clip x.
    pub x: f64,
    /// Clip y.
    pub y: f64,
    /// Depth in front of the eye.
    pub w: f64,
    /// Barycentrics in the world triangle.
    pub bary: DVec3,
}

impl Clip {
    fn lerp(a: Clip, b: Clip, t: f64) -> Clip {
        Clip {
            x: a.x + (b.x - a.x) * t,
            y: a.y + (b.y - a.y) * t,
            w: a.w + (b.w - a.w) * t,
            bary: a.bary + (b.bary - a.bary) * t,
        }
    }
}

impl View {
    /// The view of `camera` for a `width x height` image.
    pub fn new(camera: &Camera, width: u32, height: u32) -> View {
        let eye = camera.eye.as_dvec3();
        let forward = (camera.target.as_dvec3() - eye).normalize();
        // Right-handed: right = forward x up, then the true up.
        let right = forward.cross(camera.up.as_dvec3()).normalize();
        let up = right.cross(forward);
        View {
            eye,
            forward,
            right,
            up,
            tan_half_fov: (f64::from(camera.fov_y_deg) * std::f64::consts::PI / 360.0).tan(),
            aspect: f64::from(width) / f64::from(height),
            near: f64::from(camera.near),
            far: f64::from(camera.far),
            width: f64::from(width),
            height: f64::from(height),
        }
    }

    /// World to clip space: view coordinates `(right, up, forward)` of
    /// `p - eye`, then `x_clip = x_view / (tan(fov/2) aspect)`,
    /// `y_clip = y_view / tan(fov/2)`, `w = depth`; `bary` is the point's
    /// barycentrics in its triangle.
    pub fn clip_from_world(&self, p_world: DVec3, bary: DVec3) -> Clip {
        let d = p_world - self.eye;
        Clip {
            x: d.dot(self.right) / (self.tan_half_fov * self.aspect),
            y: d.dot(self.up) / self.tan_half_fov,
            w: d.dot(self.forward),
            bary,
        }
    }

    /// NDC to pixels: `px = (x + 1) / 2 * width`, `py = (1 - y) / 2 * height`.
    pub fn pixel_from_clip(&self, c: Clip) -> (f64, f64) {
        let (ndc_x, ndc_y) = (c.x / c.w, c.y / c.w);
        (
            (ndc_x + 1.0) / 2.0 * self.width,
            (1.0 - ndc_y) / 2.0 * self.height,
        )
    }

    /// The direction of the eye ray through pixel point `(px, py)`, scaled so
    /// that its component along `forward` is 1: the ray's point at view
    /// depth `t` is `eye + t * dir`.
    pub fn ray_dir(&self, px: f64, py: f64) -> DVec3 {
        let ndc_x = 2.0 * px / self.width - 1.0;
        let ndc_y = 1.0 - 2.0 * py / self.height;
        self.forward
            + self.right * (ndc_x * self.tan_half_fov * self.aspect)
            + self.up * (ndc_y * self.tan_half_fov)
    }
}

/// Snaps a pixel coordinate to the nearest 1/256 pixel, ties away from
/// zero: `round(px * 256)`.
pub fn snap(px: f64) -> i64 {
    let v = (px * SUBPX).round();
    if v.is_nan() {
        return 0;
    }
    // In range after the clamp, and integral: the cast is exact.
    v.clamp(-SNAP_LIMIT, SNAP_LIMIT) as i64
}

/// Clips a triangle (in clip space) against `w >= near`, then `w <= far`,
/// then the band of [`BAND_PX`] pixels around the `width x height`
/// viewport (`-BAND_PX <= px <= width + BAND_PX`, the same for `py`, each
/// multiplied by `w > 0` so that it is a plane in clip space),
/// Sutherland-Hodgman style: a vertex on a plane is inside, and a crossing
/// point is computed from the inside vertex towards the outside one.
/// Returns the convex polygon in order (empty when nothing is left).
pub fn clip_to_view(tri: [Clip; 3], view: &View) -> Vec<Clip> {
    let (near, far, band) = (view.near, view.far, BAND_PX);
    let (half_w, half_h) = (view.width / 2.0, view.height / 2.0);
    // `px * w = (x + w) * width / 2` and `py * w = (w - y) * height / 2`.
    let planes: [&dyn Fn(Clip) -> f64; 6] = [
        &|c: Clip| c.w - near,
        &|c: Clip| far - c.w,
        &|c: Clip| (c.x + c.w) * half_w + band * c.w,
        &|c: Clip| (view.width + band) * c.w - (c.x + c.w) * half_w,
        &|c: Clip| (c.w - c.y) * half_h + band * c.w,
        &|c: Clip| (view.height + band) * c.w - (c.w - c.y) * half_h,
    ];
    let mut poly: Vec<Clip> = tri.to_vec();
    for dist in planes {
        let n = poly.len();
        let mut out = Vec::with_capacity(n + 1);
        for i in 0..n {
            let (a, b) = (poly[i], poly[(i + 1) % n]);
            let (da, db) = (dist(a), dist(b));
            if da >= 0.0 {
                out.push(a);
            }
            if (da >= 0.0) != (db >= 0.0) {
                let (inside, outside, d_in, d_out) = if da >= 0.0 {
                    (a, b, da, db)
                } else {
                    (b, a, db, da)
                };
                out.push(Clip::lerp(inside, outside, d_in / (d_in - d_out)));
            }
        }
        if out.len() < 3 {
            return Vec::new();
        }
        poly = out;
    }
    poly
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    fn camera() -> Camera {
        Camera {
            eye: Vec3::ZERO,
            target: Vec3::new(0.0, 0.0, -1.0),
            up: Vec3::Y,
            fov_y_deg: 90.0,
            near: 0.5,
            far: 10.0,
        }
    }

    #[test]
    fn pixels_of_points_in_front_of_the_camera() {
        // fov 90: at depth 2 the view spans y in [-2, 2], x in [-4, 4] (aspect 2).
        let v = View::new(&camera(), 200, 100);
        let px = |x: f64, y: f64, z: f64| {
            v.pixel_from_clip(v.clip_from_world(DVec3::new(x, y, z), DVec3::ZERO))
        };
        let close =
            |a: (f64, f64), b: (f64, f64)| (a.0 - b.0).abs() < 1e-9 && (a.1 - b.1).abs() < 1e-9;
        assert!(close(px(0.0, 0.0, -2.0), (100.0, 50.0)));
        assert!(close(px(-4.0, 0.0, -2.0), (0.0, 50.0)));
        assert!(close(px(0.0, 2.0, -2.0), (100.0, 0.0)), "up is row 0");
        assert!(close(px(-2.0, 1.0, -2.0), (50.0, 25.0)));
        assert!((v.clip_from_world(DVec3::new(1.0, 1.0, -3.0), DVec3::ZERO).w - 3.0).abs() < 1e-12);
        // The ray through a pixel point meets the point at its depth.
        let d = v.ray_dir(50.0, 25.0);
        assert!((d * 2.0 - DVec3::new(-2.0, 1.0, -2.0)).length() < 1e-12);
    }

    #[test]
    fn rotation_order_is_x_then_y_then_z() {
        let mut spec = ModelSpec::new("m.obj");
        spec.fit = false;
        spec.rotate_deg = Vec3::new(90.0, 90.0, 0.0);
        let mesh = Mesh {
            path: "m.obj".into(),
            positions: vec![],
            normals: vec![],
            corners: vec![],
            polygons: vec![],
            materials: vec![],
            warnings: vec![],
        };
        // Rx 90 takes +Y to +Z, then Ry 90 takes +Z to +X.
        let p = Placement::new(&spec, &mesh);
        assert!((p.world_from_model(DVec3::Y) - DVec3::X).length() < 1e-12);
        spec.rotate_deg = Vec3::new(0.0, 0.0, 90.0);
        let p = Placement::new(&spec, &mesh);
        assert!((p.world_from_model(DVec3::X) - DVec3::Y).length() < 1e-12);
    }

    #[test]
    fn snapping_rounds_half_away_from_zero() {
        assert_eq!(snap(0.5 / 256.0), 1);
        assert_eq!(snap(-0.5 / 256.0), -1);
        assert_eq!(snap(1.0), 256);
        assert_eq!(snap(0.49 / 256.0), 0);
    }

    #[test]
    fn near_clipping_keeps_only_what_is_in_front() {
        let v = View::new(&camera(), 200, 100);
        let c = |x: f64, w: f64| Clip {
            x,
            y: 0.0,
            w,
            bary: DVec3::ZERO,
        };
        assert!(clip_to_view([c(0.0, -1.0), c(1.0, -2.0), c(0.0, 0.2)], &v).is_empty());
        let poly = clip_to_view([c(0.0, 0.0), c(1.0, 2.0), c(-1.0, 2.0)], &v);
        assert_eq!(poly.len(), 4);
        assert!(poly.iter().all(|p| p.w >= 0.5 - 1e-15));
    }

    #[test]
    fn a_vertex_far_off_screen_is_cut_at_the_band_with_true_barycentrics() {
        // One vertex 1e38 pixels to the right: snapping it would overflow,
        // and clamping it would move it on screen but not in barycentrics.
        let v = View::new(&camera(), 200, 100);
        let c = |x: f64, y: f64, bary: DVec3| Clip { x, y, w: 2.0, bary };
        let tri = [
            c(-1.0, -1.0, DVec3::X),
            c(1e36, -1.0, DVec3::Y),
            c(-1.0, 1.0, DVec3::Z),
        ];
        let poly = clip_to_view(tri, &v);
        assert_eq!(poly.len(), 4);
        for p in &poly {
            let (px, py) = v.pixel_from_clip(*p);
            assert!(px <= 200.0 + BAND_PX * (1.0 + 1e-12), "{px}");
            assert!((-BAND_PX..=100.0 + BAND_PX).contains(&py));
            assert!(snap(px).abs() < (1i64 << 50));
            // The clip point is the barycentric mix of the corners.
            let want = tri[0].x * p.bary.x + tri[1].x * p.bary.y + tri[2].x * p.bary.z;
            assert!(
                (want - p.x).abs() <= 1e-9 * p.x.abs().max(1.0),
                "{want} {}",
                p.x
            );
        }
    }
}
