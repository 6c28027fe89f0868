//! Planes `v(px, py) = v0 + a (px - x0) + b (py - y0)` through the three
//! snapped vertices of a triangle (SCENE.md "Coverage and depth": depth and
//! every interpolated value are planes through the snapped positions).
//!
//! Perspective-correct interpolation uses two of them: `1/w` and `u/w` are
//! affine in screen space, so `u = (u/w) / (1/w)` at any pixel. Every value
//! is a pure function of the plane and the point: nothing is carried from
//! pixel to pixel, so bands and threads cannot change a byte.

use wide::f64x2;

/// An affine function of pixel coordinates, anchored at a vertex.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Plane {
    /// Value at the anchor.
    pub v0: f32,
    /// d/dpx.
    pub a: f32,
    /// d/dpy.
    pub b: f32,
    /// Anchor x, pixels.
    pub x0: f32,
    /// Anchor y, pixels.
    pub y0: f32,
}

impl Plane {
    /// The plane through `(x[i], y[i], v[i])` (pixels). The vertices are
    /// taken in a canonical order (by position) so that the same triangle
    /// given in any vertex order gives the same bits. A degenerate triangle
    /// gives the constant plane `v[0]`.
    pub fn through(x: [f64; 3], y: [f64; 3], v: [f64; 3]) -> Plane {
        PlaneBasis::new(x, y).plane(v)
    }

    /// The value at the start of row `py`, before the x term.
    #[inline]
    pub fn row(&self, py: f32) -> f32 {
        self.v0 + self.b * (py - self.y0)
    }

    /// The value at `px` given [`Plane::row`] of its row.
    #[inline]
    pub fn at_row(&self, row: f32, px: f32) -> f32 {
        row + self.a * (px - self.x0)
    }

    /// The value at a point.
    #[inline]
    pub fn at(&self, px: f32, py: f32) -> f32 {
        self.at_row(self.row(py), px)
    }

    /// An upper bound, in `f64`, on every value [`Plane::at`] computes in
    /// the rectangle of `x` (first, last) by `y` (first, last): the largest
    /// value of the plane's `f32` coefficients (taken exactly in `f64`) at
    /// the rectangle's corners, plus `2^-18` of the sum of its three terms'
    /// magnitudes there, far above the rounding of the `f32` evaluation
    /// (three roundings of at most `2^-24` each, on terms no larger than
    /// those magnitudes). NaN or `+inf` (never below a depth) for a plane
    /// that is not finite.
    pub fn bound_above(&self, x: (f32, f32), y: (f32, f32)) -> f64 {
        let (v0, a, b) = (f64::from(self.v0), f64::from(self.a), f64::from(self.b));
        let (x0, y0) = (f64::from(self.x0), f64::from(self.y0));
        let (ta, tb) = (a * (f64::from(x.0) - x0), a * (f64::from(x.1) - x0));
        let (sa, sb) = (b * (f64::from(y.0) - y0), b * (f64::from(y.1) - y0));
        let most = v0 + ta.max(tb) + sa.max(sb);
        let size = v0.abs() + ta.abs().max(tb.abs()) + sa.abs().max(sb.abs());
        // Every intermediate of the f32 evaluation is at most `size`: past
        // half of f32's range one may overflow to infinity. And a subnormal
        // result is rounded by up to half of 2^-149, not relatively.
        if size.is_nan() || size >= f64::from(f32::MAX) / 2.0 {
            return f64::INFINITY;
        }
        most + size * (1.0 / f64::from(1u32 << 18)) + 4.0 * f64::from(f32::from_bits(1))
    }
}

/// What every plane through one triangle's vertices shares: the canonical
/// vertex order, the edge vectors and the determinant, made once for the
/// depth and all the attribute planes of a triangle.
#[derive(Debug, Clone, Copy)]
pub struct PlaneBasis {
    order: [usize; 3],
    dx1: f64,
    dy1: f64,
    dx2: f64,
    dy2: f64,
    det: f64,
    x0: f32,
    y0: f32,
}

impl PlaneBasis {
    /// The basis of the triangle `(x[i], y[i])` (pixels). The vertices are
    /// taken in a canonical order (by position) so that the same triangle
    /// given in any vertex order gives the same bits.
    pub fn new(x: [f64; 3], y: [f64; 3]) -> PlaneBasis {
        // A three-element sorting network by (x, y).
        let less = |i: usize, j: usize| x[i].total_cmp(&x[j]).then(y[i].total_cmp(&y[j])).is_lt();
        Self::with_order(x, y, less)
    }

    /// [`PlaneBasis::new`] of snapped vertices given in 1/256 pixel
    /// (`sx / 256` and `sy / 256` are the pixel coordinates, exactly): the
    /// order is found on the integers, which is the order of the exact
    /// pixel values, so the bits are those of `new`.
    #[inline]
    pub fn from_snapped(sx: [i64; 3], sy: [i64; 3]) -> PlaneBasis {
        #[allow(clippy::cast_precision_loss)]
        let px = |v: i64| v as f64 / 256.0;
        let (x, y) = (sx.map(px), sy.map(px));
        Self::with_order(x, y, |i, j| (sx[i], sy[i]) < (sx[j], sy[j]))
    }

    #[inline(always)]
    fn with_order(x: [f64; 3], y: [f64; 3], less: impl Fn(usize, usize) -> bool) -> PlaneBasis {
        let (mut i0, mut i1, mut i2) = (0usize, 1usize, 2usize);
        if less(i1, i0) {
            std::mem::swap(&mut i0, &mut i1);
        }
        if less(i2, i1) {
            std::mem::swap(&mut i1, &mut i2);
        }
        if less(i1, i0) {
            std::mem::swap(&mut i0, &mut i1);
        }
        let (dx1, dy1) = (x[i1] - x[i0], y[i1] - y[i0]);
        let (dx2, dy2) = (x[i2] - x[i0], y[i2] - y[i0]);
        #[allow(clippy::cast_possible_truncation)]
        PlaneBasis {
            order: [i0, i1, i2],
            dx1,
            dy1,
            dx2,
            dy2,
            det: dx1 * dy2 - dx2 * dy1,
            x0: x[i0] as f32,
            y0: y[i0] as f32,
        }
    }

    /// The plane through the values `v[i]` at the vertices. A degenerate
    /// triangle gives the constant plane `v[0]`.
    #[inline]
    pub fn plane(&self, v: [f64; 3]) -> Plane {
        let [i0, i1, i2] = self.order;
        let (dv1, dv2) = (v[i1] - v[i0], v[i2] - v[i0]);
        let (a, b) = if self.det == 0.0 {
            (0.0, 0.0)
        } else {
            (
                (dv1 * self.dy2 - dv2 * self.dy1) / self.det,
                (dv2 * self.dx1 - dv1 * self.dx2) / self.det,
            )
        };
        #[allow(clippy::cast_possible_truncation)]
        Plane {
            v0: v[i0] as f32,
            a: a as f32,
            b: b as f32,
            x0: self.x0,
            y0: self.y0,
        }
    }
}

impl PlaneBasis {
    /// The vertex the planes are anchored at (0, 1 or 2).
    #[inline]
    pub fn first(&self) -> usize {
        self.order[0]
    }

    /// [`PlaneBasis::plane`] anchored at the point `anchor` (pixels)
    /// instead of at vertex [`PlaneBasis::first`], which lies at `first`
    /// (pixels, exactly): the value there is taken in f64 from the
    /// gradient before it is rounded. For a triangle whose anchor vertex
    /// lies far off screen, where the `f32` terms `a (px - x0)` at the
    /// pixels would be thousands of pixels' worth of the value and cancel
    /// (and `x0` itself is rounded).
    pub fn plane_anchored(&self, v: [f64; 3], first: (f64, f64), anchor: (f32, f32)) -> Plane {
        let p = self.plane(v);
        let [i0, i1, i2] = self.order;
        let (dv1, dv2) = (v[i1] - v[i0], v[i2] - v[i0]);
        let (a, b) = if self.det == 0.0 {
            (0.0, 0.0)
        } else {
            (
                (dv1 * self.dy2 - dv2 * self.dy1) / self.det,
                (dv2 * self.dx1 - dv1 * self.dx2) / self.det,
            )
        };
        let (ox, oy) = (f64::from(anchor.0) - first.0, f64::from(anchor.1) - first.1);
        #[allow(clippy::cast_possible_truncation)]
        Plane {
            v0: (v[i0] + a * ox + b * oy) as f32,
            x0: anchor.0,
            y0: anchor.1,
            ..p
        }
    }

    /// [`PlaneBasis::plane`] of each of the `N` values `v[corner][k]`, the
    /// same bits: the same IEEE operations in f64 lanes, two at a time
    /// (`N` even).
    #[inline(always)]
    pub fn planes<const N: usize>(&self, v: &[[f64; N]; 3]) -> [Plane; N] {
        let [i0, i1, i2] = self.order;
        let mut out = [Plane::default(); N];
        let (dx1, dy1, dx2, dy2) = (
            f64x2::splat(self.dx1),
            f64x2::splat(self.dy1),
            f64x2::splat(self.dx2),
            f64x2::splat(self.dy2),
        );
        let det = f64x2::splat(self.det);
        for (k, pair) in out.chunks_exact_mut(2).enumerate() {
            let lane = |c: usize| f64x2::new([v[c][2 * k], v[c][2 * k + 1]]);
            let (p0, p1, p2) = (lane(i0), lane(i1), lane(i2));
            let (dv1, dv2) = (p1 - p0, p2 - p0);
            let (a, b) = if self.det == 0.0 {
                ([0.0; 2], [0.0; 2])
            } else {
                (
                    ((dv1 * dy2 - dv2 * dy1) / det).to_array(),
                    ((dv2 * dx1 - dv1 * dx2) / det).to_array(),
                )
            };
            let v0 = p0.to_array();
            for (j, plane) in pair.iter_mut().enumerate() {
                #[allow(clippy::cast_possible_truncation)]
                {
                    *plane = Plane {
                        v0: v0[j] as f32,
                        a: a[j] as f32,
                        b: b[j] as f32,
                        x0: self.x0,
                        y0: self.y0,
                    };
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn planes_in_lanes_have_the_bits_of_one_at_a_time() {
        let mut seed = 11u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 40) as i64 % 2000 - 1000
        };
        let mut degenerate = 0;
        for n in 0..20000 {
            let k = if n % 2 == 0 { 1 } else { 300 };
            let sx = [0; 3].map(|_| rnd() * k);
            let sy = [0; 3].map(|_| if n % 5 == 0 { 7 } else { rnd() * k });
            let basis = PlaneBasis::from_snapped(sx, sy);
            degenerate += usize::from(basis.det == 0.0);
            let v: [[f64; 6]; 3] = [0; 3].map(|_| {
                [0; 6].map(|_| match rnd() % 7 {
                    0 => 0.0,
                    1 => rnd() as f64 * 1e30,
                    _ => rnd() as f64 / 977.0,
                })
            });
            let lanes = basis.planes(&v);
            for (a, got) in lanes.iter().enumerate() {
                let want = basis.plane([v[0][a], v[1][a], v[2][a]]);
                assert_eq!(
                    [got.v0, got.a, got.b, got.x0, got.y0].map(f32::to_bits),
                    [want.v0, want.a, want.b, want.x0, want.y0].map(f32::to_bits),
                    "{sx:?} {sy:?} {v:?}"
                );
            }
        }
        assert!(degenerate > 100, "{degenerate}");
    }

    #[test]
    fn snapped_basis_has_the_bits_of_the_float_one() {
        let mut seed = 5u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            // Small ranges so that equal coordinates (ties) are common.
            (seed >> 40) as i64 % 2000 - 1000
        };
        for n in 0..20000 {
            let k = if n % 2 == 0 { 1 } else { 300 };
            let sx = [0; 3].map(|_| rnd() * k);
            let sy = [0; 3].map(|_| if n % 3 == 0 { 7 } else { rnd() * k });
            let v = [0; 3].map(|_| rnd() as f64 / 977.0);
            let px = sx.map(|t| t as f64 / 256.0);
            let py = sy.map(|t| t as f64 / 256.0);
            let a = PlaneBasis::new(px, py).plane(v);
            let b = PlaneBasis::from_snapped(sx, sy).plane(v);
            assert_eq!(
                [a.v0, a.a, a.b, a.x0, a.y0].map(f32::to_bits),
                [b.v0, b.a, b.b, b.x0, b.y0].map(f32::to_bits),
                "{sx:?} {sy:?}"
            );
        }
    }

    #[test]
    fn plane_reproduces_its_vertices_and_is_order_independent() {
        let x = [1.0, 9.0, 3.0];
        let y = [2.0, 4.0, 8.0];
        let v = [0.5, 0.25, 1.0];
        let p = Plane::through(x, y, v);
        for i in 0..3 {
            #[allow(clippy::cast_possible_truncation)]
            let got = p.at(x[i] as f32, y[i] as f32);
            assert!((got - v[i] as f32).abs() < 1e-6, "{got}");
        }
        let q = Plane::through([x[2], x[0], x[1]], [y[2], y[0], y[1]], [v[2], v[0], v[1]]);
        assert_eq!(p, q);
    }
}
