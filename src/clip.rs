//! Stage 5, clipping: triangles in homogeneous clip space against the near
//! and far planes and a guard band around the viewport (SCENE.md "Camera and
//! pixels" and "Coverage and depth"), then projection to pixels.
//!
//! Nothing behind the camera is drawn: the near plane is `w >= near` (with
//! this projection `w` is the distance in front of the eye). The guard band
//! keeps every snapped coordinate within [`GUARD_PX`] pixels of the
//! viewport, so fixed-point edge functions cannot overflow (see
//! [`crate::raster::fixed`]); it is far enough out that it only moves
//! vertices that are far off screen. A plane that no vertex crosses is not
//! applied, so a triangle on screen is never touched.

use glam::{DVec3, DVec4};

/// Attributes carried through clipping (world position and normal, or a
/// colour); linear in clip space.
pub const ATTRS: usize = 6;

/// The most vertices a clipped triangle can have: 3, and one more per plane.
pub const MAX_POLYGON: usize = 9;

/// How far outside the viewport, in pixels, the guard band lies.
pub const GUARD_PX: f64 = 65536.0;

/// A vertex in clip space with its attributes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClipVertex {
    /// `clip_from_world * p_world`.
    pub clip: DVec4,
    /// Attributes, interpolated linearly in clip space.
    pub attrs: [f32; ATTRS],
    /// Faceted and phong: `P - eye` in f64 (zero otherwise), interpolated
    /// alongside. `attrs[..3]` is the same rounded to f32, which overflows
    /// for a corner more than `f32::MAX` from the eye, and whose f32
    /// interpolation overflows between corners of opposite sign near
    /// `f32::MAX`: where those are not finite, this is used instead.
    pub from_eye: DVec3,
}

/// The clip volume of one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClipVolume {
    /// Near distance.
    pub near: f64,
    /// Far distance.
    pub far: f64,
    /// Image width in pixels.
    pub width: f64,
    /// Image height in pixels.
    pub height: f64,
}

impl ClipVolume {
    /// Signed distances to the six planes (>= 0 inside): near, far, and the
    /// guard band's left, right, top and bottom, in pixel terms:
    /// `px = (x/w + 1) / 2 * width`, `py = (1 - y/w) / 2 * height`.
    pub fn distances(&self, c: DVec4) -> [f64; 6] {
        let px_w = (c.x + c.w) * 0.5 * self.width; // px * w
        let py_w = (c.w - c.y) * 0.5 * self.height; // py * w
        [
            c.w - self.near,
            self.far - c.w,
            px_w + GUARD_PX * c.w,
            (self.width + GUARD_PX) * c.w - px_w,
            py_w + GUARD_PX * c.w,
            (self.height + GUARD_PX) * c.w - py_w,
        ]
    }
}

/// What clipping did to a triangle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ClipOutcome {
    /// Entirely inside: drawn as it is.
    Inside,
    /// Entirely outside one plane: not drawn.
    Rejected,
    /// Cut by at least one plane.
    Clipped,
}

fn lerp(a: &ClipVertex, b: &ClipVertex, t: f64) -> ClipVertex {
    let mut attrs = [0.0f32; ATTRS];
    #[allow(clippy::cast_possible_truncation)]
    let tf = t as f32;
    for (k, o) in attrs.iter_mut().enumerate() {
        *o = a.attrs[k] + (b.attrs[k] - a.attrs[k]) * tf;
    }
    ClipVertex {
        clip: a.clip + (b.clip - a.clip) * t,
        attrs,
        from_eye: a.from_eye + (b.from_eye - a.from_eye) * t,
    }
}

/// Clips triangle `tri` to the volume, writing the resulting convex polygon
/// (in order) to `out`. Where an edge crosses a plane, the new vertex is
/// computed from the end nearer the plane (the inside end on a tie), so two
/// triangles sharing the edge get the same point, and a far end cannot
/// swamp it.
pub fn clip_triangle(
    tri: &[ClipVertex; 3],
    volume: &ClipVolume,
    out: &mut Vec<ClipVertex>,
) -> ClipOutcome {
    out.clear();
    let d = tri.map(|v| volume.distances(v.clip));
    let mut crossing = [false; 6];
    for (plane, crosses) in crossing.iter_mut().enumerate() {
        let outside = d.iter().filter(|dv| dv[plane] < 0.0).count();
        if outside == 3 {
            return ClipOutcome::Rejected;
        }
        *crosses = outside > 0;
    }
    out.extend_from_slice(tri);
    if !crossing.iter().any(|&c| c) {
        return ClipOutcome::Inside;
    }
    // A convex polygon cut by a plane gains at most one vertex: at most
    // 3 + 6 here. On the stack, so that clipping allocates nothing.
    let mut scratch = [tri[0]; MAX_POLYGON];
    for (plane, _) in crossing.iter().enumerate().filter(|(_, &c)| c) {
        let mut len = 0usize;
        let mut push = |v: ClipVertex| {
            if let Some(slot) = scratch.get_mut(len) {
                *slot = v;
                len += 1;
            }
        };
        let n = out.len();
        for i in 0..n {
            let a = out[i];
            let b = out[(i + 1) % n];
            let da = volume.distances(a.clip)[plane];
            let db = volume.distances(b.clip)[plane];
            if da >= 0.0 {
                push(a);
            }
            if (da >= 0.0) != (db >= 0.0) {
                // From the end nearer the plane (the inside one on a tie)
                // towards the other: a choice that depends on the edge
                // alone, and keeps t <= 1/2, so that a far end at 1e30 does
                // not swamp the cut point by cancellation.
                let (inside, outside, di, dout) = if da >= 0.0 {
                    (a, b, da, db)
                } else {
                    (b, a, db, da)
                };
                let cut = if -dout < di {
                    lerp(&outside, &inside, dout / (dout - di))
                } else {
                    lerp(&inside, &outside, di / (di - dout))
                };
                push(cut);
            }
        }
        out.clear();
        out.extend_from_slice(&scratch[..len]);
        if out.len() < 3 {
            out.clear();
            return ClipOutcome::Rejected;
        }
    }
    ClipOutcome::Clipped
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64, w: f64) -> ClipVertex {
        ClipVertex {
            clip: DVec4::new(x, y, 0.0, w),
            attrs: [0.0; ATTRS],
            from_eye: DVec3::ZERO,
        }
    }

    const VOL: ClipVolume = ClipVolume {
        near: 1.0,
        far: 10.0,
        width: 100.0,
        height: 100.0,
    };

    #[test]
    fn inside_triangles_are_untouched() {
        let tri = [v(0.0, 0.0, 2.0), v(1.0, 0.0, 2.0), v(0.0, 1.0, 2.0)];
        let mut out = Vec::new();
        assert_eq!(clip_triangle(&tri, &VOL, &mut out), ClipOutcome::Inside);
        assert_eq!(out, tri.to_vec());
    }

    #[test]
    fn behind_the_eye_is_rejected_and_crossing_the_near_plane_is_cut() {
        let mut out = Vec::new();
        let behind = [v(0.0, 0.0, -2.0), v(1.0, 0.0, -2.0), v(0.0, 1.0, -3.0)];
        assert_eq!(
            clip_triangle(&behind, &VOL, &mut out),
            ClipOutcome::Rejected
        );
        let crossing = [v(0.0, 0.0, 0.5), v(0.5, 0.0, 3.0), v(0.0, 0.5, 3.0)];
        assert_eq!(
            clip_triangle(&crossing, &VOL, &mut out),
            ClipOutcome::Clipped
        );
        assert_eq!(out.len(), 4);
        assert!(out.iter().all(|p| p.clip.w >= 1.0 - 1e-12));
    }

    #[test]
    fn huge_triangles_are_cut_at_the_guard_band() {
        let mut out = Vec::new();
        let huge = [v(-1e7, -1e7, 2.0), v(1e7, -1e7, 2.0), v(0.0, 1e7, 2.0)];
        assert_eq!(clip_triangle(&huge, &VOL, &mut out), ClipOutcome::Clipped);
        for p in &out {
            let px = (p.clip.x / p.clip.w + 1.0) * 50.0;
            let py = (1.0 - p.clip.y / p.clip.w) * 50.0;
            assert!(
                (-GUARD_PX - 1e-6..=100.0 + GUARD_PX + 1e-6).contains(&px),
                "{px}"
            );
            assert!(
                (-GUARD_PX - 1e-6..=100.0 + GUARD_PX + 1e-6).contains(&py),
                "{py}"
            );
        }
    }

    #[test]
    fn a_shared_edge_is_cut_at_the_same_point_from_both_sides() {
        let a = v(-0.5, 0.2, 0.5);
        let b = v(0.7, -0.1, 4.0);
        let mut o1 = Vec::new();
        let mut o2 = Vec::new();
        clip_triangle(&[a, b, v(0.0, 1.0, 3.0)], &VOL, &mut o1);
        clip_triangle(&[b, a, v(0.0, -1.0, 3.0)], &VOL, &mut o2);
        let on_plane = |o: &Vec<ClipVertex>| -> Vec<DVec4> {
            o.iter()
                .filter(|p| (p.clip.w - 1.0).abs() < 1e-12)
                .map(|p| p.clip)
                .collect()
        };
        let shared1: Vec<DVec4> = on_plane(&o1)
            .into_iter()
            .filter(|p| on_plane(&o2).contains(p))
            .collect();
        assert!(
            !shared1.is_empty(),
            "the cut point of edge ab is bit-identical in both"
        );
    }
}
