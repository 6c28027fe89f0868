//! Stage 6, the scanline rasterizer (SCENE.md "Coverage and depth").
//!
//! [`Setup`] is made once a triangle: snapped vertices in the sample grid,
//! the three edges with their top-left bias, the rows it touches and the
//! `1/w` plane. [`span`] then gives, for each row of samples, the exact
//! range of sample columns inside the triangle, by integer arithmetic.
//!
//! - [`fixed`]: the sub-pixel newtype, snapping, exact division.
//! - [`plane`]: `a*x + b*y + c` planes, perspective-correct interpolation.
//! - [`span`]: the hot loops (depth test and store; shading of winners).
//! - [`wide8`]: the exact spans' depth loop on eight lanes (AVX2), the
//!   crate's one `unsafe`.

pub mod fixed;
pub mod plane;
pub mod span;
pub mod wide8;

use fixed::{ceil_div, floor_div, SubPx, SUBPX};
use plane::{Plane, PlaneBasis};
use wide::i32x4;

/// A projected vertex: snapped pixel position, `1/w`, attributes over `w`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScreenVertex {
    /// x in 1/256 pixel.
    pub x: SubPx,
    /// y in 1/256 pixel, down.
    pub y: SubPx,
    /// `1/w`: affine in screen space; larger is nearer.
    pub inv_w: f64,
}

/// One edge of a set-up triangle, `E(X, Y) = dx (Y - ay) - dy (X - ax)`,
/// positive inside.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Edge {
    ax: i64,
    ay: i64,
    dx: i64,
    dy: i64,
    /// 0 for a top or left edge (a centre on it is inside), 1 otherwise.
    bias: i64,
}

impl Edge {
    /// `E` at the sample-grid point `(xx, yy)` (grid units).
    #[inline(always)]
    fn at(&self, xx: i64, yy: i64) -> i64 {
        self.dx * (yy - self.ay) - self.dy * (xx - self.ax)
    }
}

/// What the rasterizer keeps of a triangle: 84 bytes, so that a frame's
/// setups stream through the cache. The edges are rebuilt from the
/// vertices where they are used (a few integer operations); a tiny
/// triangle's coverage is kept (`cover`), made once at setup.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Setup {
    /// Snapped vertex x in grid units (1/256 sample), in the order that
    /// makes the signed area positive (inside to the right of each edge).
    pub x: [i32; 3],
    /// Snapped vertex y in grid units, same order.
    pub y: [i32; 3],
    /// First and last sample row that can hold a covered sample.
    pub rows: (i32, i32),
    /// First and last sample column that can hold a covered sample.
    pub cols: (i32, i32),
    /// `1/w` as a plane in pixel coordinates: the depth (larger is nearer).
    pub inv_w: Plane,
    /// The caller's tag (below 2^31: the renderer's face slot), with the
    /// top bit set for a back face (clockwise on screen).
    pub tag_back: u32,
    /// For a [`Setup::is_tiny`] triangle, its coverage: [`Setup::tiny_mask`]
    /// (never 0: a tiny triangle that covers nothing is not set up); 0 for
    /// every other.
    pub cover: u32,
    /// The vertices' `1/w` in `f32` (the order of `x` and `y`) where the
    /// line of a top or left edge passes through a sample centre
    /// ([`Setup::on_edges`]: a covered sample can lie exactly on that
    /// edge, where its depth is [`Setup::depth_on_edge`]); `None` for
    /// every other triangle.
    pub edge_z: Option<[f32; 3]>,
}

/// The top bit of [`Setup::tag_back`].
const BACK: u32 = 1 << 31;

/// The signed doubled area in the sample grid; positive is clockwise on
/// screen (y down), the back of a counter-clockwise-in-NDC front face.
pub fn signed_area2(x: [i64; 3], y: [i64; 3]) -> i64 {
    (x[1] - x[0]) * (y[2] - y[0]) - (x[2] - x[0]) * (y[1] - y[0])
}

/// The sample grid of a frame: `samples` points a pixel side.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grid {
    /// Samples a side per pixel, 1..=16.
    pub samples: u32,
    /// Sample columns (`width * samples`).
    pub cols: i64,
    /// Sample rows (`height * samples`).
    pub rows: i64,
    /// `1 / samples`.
    pub inv_samples: f32,
    /// The frame's width and height in 1/256 pixel.
    pub subpx: (i64, i64),
}

impl Grid {
    /// The grid of a `width x height` image.
    pub fn new(width: u32, height: u32, samples: u32) -> Grid {
        Grid {
            samples,
            cols: i64::from(width) * i64::from(samples),
            rows: i64::from(height) * i64::from(samples),
            #[allow(clippy::cast_precision_loss)]
            inv_samples: 1.0 / samples.max(1) as f32,
            subpx: (i64::from(width) * SUBPX, i64::from(height) * SUBPX),
        }
    }

    /// Pixel coordinate of the centre of sample column (or row) `c`:
    /// `(c + 0.5) / samples` (as `(c + 0.5) * (1 / samples)`, exact for
    /// power-of-two sample counts).
    #[inline]
    pub fn coord(&self, c: i64) -> f32 {
        #[allow(clippy::cast_precision_loss)]
        let cf = c as f32;
        (cf + 0.5) * self.inv_samples
    }
}

/// Sets up a triangle of snapped vertices for `grid`. `None` when it covers
/// no sample (zero area, or no sample row or column inside its bounds):
/// that rejection is exact, since such a triangle can cover nothing.
#[inline(always)]
pub fn setup(v: &[ScreenVertex; 3], grid: &Grid, tag: u32) -> Option<Setup> {
    let s = i64::from(grid.samples);
    let mut x = [v[0].x.0 * s, v[1].x.0 * s, v[2].x.0 * s];
    let mut y = [v[0].y.0 * s, v[1].y.0 * s, v[2].y.0 * s];
    let area2 = signed_area2(x, y);
    if area2 == 0 {
        return None;
    }
    let back = area2 > 0;
    // Front and back faces alternate unpredictably: swap vertices 1 and 2
    // of a counter-clockwise triangle by selects, not a branch.
    let (x1, x2, y1, y2) = (x[1], x[2], y[1], y[2]);
    x = [x[0], if back { x1 } else { x2 }, if back { x2 } else { x1 }];
    y = [y[0], if back { y1 } else { y2 }, if back { y2 } else { y1 }];
    let (cols, rows, small, whole) = bounds(x, y, grid)?;
    let edge_z = if edges_meet_centres(x, y) {
        let z = v.map(|t| t.inv_w);
        let (z1, z2) = if back { (z[1], z[2]) } else { (z[2], z[1]) };
        #[allow(clippy::cast_possible_truncation)]
        Some([z[0], z1, z2].map(|d| d as f32))
    } else {
        None
    };
    #[allow(clippy::cast_possible_truncation)]
    let mut st = Setup {
        // The bit budget (fixed.rs) keeps grid coordinates below 2^29.
        x: x.map(|a| a as i32),
        y: y.map(|a| a as i32),
        rows,
        cols,
        inv_w: Plane::default(),
        tag_back: (tag & !BACK) | if back { BACK } else { 0 },
        cover: 0,
        edge_z,
    };
    // A triangle whose bounds hold a few samples (most of a dense mesh's
    // far triangles) is tested against them now, exactly: if it covers
    // none it is rejected before its plane is made or it is stored.
    if st.is_tiny() {
        st.cover = st.tiny_mask_of(small);
        if st.cover == 0 {
            return None;
        }
    }
    let basis = PlaneBasis::from_snapped(v.map(|t| t.x.0), v.map(|t| t.y.0));
    let inv_w = v.map(|t| t.inv_w);
    st.inv_w = if whole {
        basis.plane(inv_w)
    } else {
        // The bounds by value: a reference to `st` would keep it in memory.
        planes_off_screen(&basis, v, grid, (st.cols, st.rows), &inv_w.map(|d| [d]))[0]
    };
    Some(st)
}

/// Whether the line of some top or left edge of the triangle `(x, y)`
/// (grid units, positive area) passes through a sample centre, so that a
/// sample it covers can lie exactly on that edge (SCENE.md "Coverage and
/// depth": there the depths of two triangles sharing the edge on the same
/// side, a fold, are exactly equal, and the lower face index wins; the
/// `f32` planes would round either way).
///
/// With centres at `(SUBPX c + SUBPX/2, SUBPX r + SUBPX/2)`, the function
/// of the edge from A to B there is `SUBPX (dx r - dy c) + k`, `k = dx
/// (SUBPX/2 - ay) - dy (SUBPX/2 - ax)`: zero for some integers `c, r`
/// exactly when `SUBPX` divides `k` and `gcd(dx, dy)` divides `k /
/// SUBPX`. And `k` is the cross product of A and B less `SUBPX/2` in
/// each coordinate: that first test, on its low bits (wrapping), is most
/// triangles' only cost.
#[inline(always)]
fn edges_meet_centres(x: [i64; 3], y: [i64; 3]) -> bool {
    let (u, w) = (x.map(|a| a - SUBPX / 2), y.map(|a| a - SUBPX / 2));
    let low = |i: usize, j: usize| {
        u[i].wrapping_mul(w[j])
            .wrapping_sub(u[j].wrapping_mul(w[i]))
            & (SUBPX - 1)
    };
    let maybe = (low(0, 1) == 0) | (low(1, 2) == 0) | (low(2, 0) == 0);
    maybe && edges_meet_centres_exactly(x, y)
}

/// The whole test of [`edges_meet_centres`], for the few triangles whose
/// low bits pass.
#[cold]
#[inline(never)]
fn edges_meet_centres_exactly(x: [i64; 3], y: [i64; 3]) -> bool {
    [(0, 1), (1, 2), (2, 0)].into_iter().any(|(i, j)| {
        let (dx, dy) = (x[j] - x[i], y[j] - y[i]);
        let top_left = (dy < 0) || (dy == 0 && dx > 0);
        // Exact: the bit budget keeps coordinates below 2^29.
        let k = dx * (SUBPX / 2 - y[i]) - dy * (SUBPX / 2 - x[i]);
        let g = gcd(dx.unsigned_abs(), dy.unsigned_abs());
        top_left && k % SUBPX == 0 && g != 0 && (k / SUBPX).unsigned_abs() % g == 0
    })
}

/// The greatest common divisor (Euclid); `gcd(0, 0) = 0`.
fn gcd(mut a: u64, mut b: u64) -> u64 {
    while b != 0 {
        (a, b) = (b, a % b);
    }
    a
}

/// A triangle kept as its snapped vertices until it is needed (the direct
/// flat path's back faces, most of which the front faces hide): what bins
/// it (its sample rows), proves it hidden without setting it up
/// ([`Deferred::bound`]) and sets it up later ([`Deferred::setup`], the
/// bits [`setup`] gives now: a pure function of the same values).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Deferred {
    /// Snapped vertex x in 1/256 pixel, in the order given.
    pub x: [i32; 3],
    /// Snapped vertex y in 1/256 pixel.
    pub y: [i32; 3],
    /// The vertices' `1/w`.
    pub inv_w: [f64; 3],
    /// First and last sample row of the bounds (as [`Setup::rows`]).
    pub rows: (i32, i32),
    /// First and last sample column of the bounds (as [`Setup::cols`]).
    pub cols: (i32, i32),
    /// An upper bound on every depth the triangle's setup computes at a
    /// sample it covers, in any draw path; `+inf` where none is made
    /// (a vertex off screen, or more than one sample a pixel).
    pub bound: f64,
    /// The tag for [`setup`].
    pub tag: u32,
}

impl Deferred {
    /// The triangle's setup: [`setup`] of its vertices, so the bits an
    /// eager setup would have had (`None` if it covers no sample).
    #[inline]
    pub fn setup(&self, grid: &Grid) -> Option<Setup> {
        setup(&self.vertices(), grid, self.tag)
    }

    /// The vertices as given to [`defer`].
    #[inline]
    pub fn vertices(&self) -> [ScreenVertex; 3] {
        [0, 1, 2].map(|k| ScreenVertex {
            x: SubPx(i64::from(self.x[k])),
            y: SubPx(i64::from(self.y[k])),
            inv_w: self.inv_w[k],
        })
    }
}

/// Keeps a triangle of snapped vertices for later ([`Deferred`]): `None`
/// when it cannot cover a sample (zero area, or no sample row or column
/// inside its bounds, as [`setup`] rejects). `area2` is [`signed_area2`]
/// of its snapped coordinates (1/256 pixel), as the caller found it in
/// telling a back face from a front one.
///
/// The bound: at a covered sample (inside or on the snapped triangle) the
/// exact plane through the vertices' `1/w` is at most their largest, `m`.
/// The setup's `f32` plane and its evaluation `v0 + b (py - y0) + a (px -
/// x0)` differ from it by at most `4.01 * 2^-24 (|v0| + |a| |px - x0| + |b|
/// |py - y0|)`: the rounding of `v0`, `a` and `b` to `f32`, of the two
/// products and two sums (with a power of two samples a pixel side, at
/// most 16, and an on-screen anchor, the sample's `px = (c + 0.5) / s`, the
/// anchor's `x0` (a multiple of 1/256 below 2^14) and their difference are
/// exact in `f32`), and the `f64`
/// gradient's own error (below `2^-49` of the bound below). With `D` the
/// largest difference of the three `1/w` and `W x H` the triangle's extent
/// in pixels, `|a| <= 2 D H / |det|` and `|b| <= 2 D W / |det|` (Cramer's
/// rule, `det` the doubled area in square pixels), and `|px - x0| <= W`,
/// `|py - y0| <= H` inside it. So every depth is below
/// `m + 2^-19 (max |1/w| + 4 D W H / |det|)`, eight times the error, for
/// normal `f32` values. A subnormal value rounds by up to half of 2^-149
/// absolutely (`a`'s and `b`'s then scaled by up to `W` and `H`), so
/// `(W + H + 8) 2^-149` is added; and where a value or an intermediate
/// could pass half of `f32::MAX` (an infinite depth, which no finite bound
/// is above) the bound is `+inf`. A non-finite value makes the bound NaN
/// or `+inf`: never below a depth. (Both found by a sweep at depths beyond
/// 1e36 and below 3e-38: `determinism::back_faces_drawn_last_at_overflowing_and_subnormal_depths`.)
#[inline(always)]
pub fn defer(v: &[ScreenVertex; 3], area2: i64, grid: &Grid, tag: u32) -> Option<Deferred> {
    let s = i64::from(grid.samples);
    let x = [v[0].x.0 * s, v[1].x.0 * s, v[2].x.0 * s];
    let y = [v[0].y.0 * s, v[1].y.0 * s, v[2].y.0 * s];
    if area2 == 0 {
        return None;
    }
    let (cols, rows, _, whole) = bounds(x, y, grid)?;
    let inv_w = v.map(|t| t.inv_w);
    let bound = if whole && grid.samples.is_power_of_two() {
        let most = inv_w[0].max(inv_w[1]).max(inv_w[2]);
        let least = inv_w[0].min(inv_w[1]).min(inv_w[2]);
        let size = inv_w[0].abs().max(inv_w[1].abs()).max(inv_w[2].abs());
        let extent = |a: [i64; 3]| {
            #[allow(clippy::cast_precision_loss)]
            let e = (a[0].max(a[1]).max(a[2]) - a[0].min(a[1]).min(a[2])) as f64;
            e / 256.0
        };
        // Exact: on screen, `area2` (of the snapped coordinates, in 1/256
        // pixel) is below 2^45. The extents too are in pixels, whatever
        // the samples: the grid's over `s`, a power of two (exact).
        #[allow(clippy::cast_precision_loss)]
        let det = area2.unsigned_abs() as f64 / 65536.0;
        #[allow(clippy::cast_precision_loss)]
        let per_px = 1.0 / s as f64;
        let (w, h) = (extent(x) * per_px, extent(y) * per_px);
        let slope = 4.0 * (most - least) * w * h / det;
        // The relative error terms above hold for normal f32 values only:
        // a subnormal `v0`, `a`, `b` or product is rounded by up to half
        // of 2^-149 absolutely, `a`'s and `b`'s errors then scaled by up to
        // `W` and `H`. And a depth or gradient beyond f32's range gives an
        // infinite depth, which no finite bound is above.
        // The intermediate `v0 + b (py - y0)` (the plane on the anchor's
        // column, outside the triangle) and the products are at most
        // `size + slope`, and the gradients at most `grad`: a bound is
        // made only where none of them can overflow f32.
        let tiny = f64::from(f32::from_bits(1));
        let bound = most + (size + slope) * (1.0 / f64::from(1u32 << 19)) + (w + h + 8.0) * tiny;
        let grad = 2.0 * (most - least) * w.max(h) / det;
        let limit = f64::from(f32::MAX) / 2.0;
        if (size + slope) < limit && grad < limit {
            bound
        } else {
            f64::INFINITY
        }
    } else {
        f64::INFINITY
    };
    #[allow(clippy::cast_possible_truncation)]
    let kept = Deferred {
        // The bit budget (fixed.rs) keeps snapped coordinates below 2^25.
        x: v.map(|t| t.x.0 as i32),
        y: v.map(|t| t.y.0 as i32),
        inv_w,
        rows,
        cols,
        bound,
        tag,
    };
    Some(kept)
}

/// The planes of `values` (one array of `N` per vertex of `v`) on `basis`
/// (theirs), for a setup of sample bounds `cols` by `rows`, when some
/// vertex lies off screen: anchored as [`PlaneBasis::planes`] anchors
/// them if the anchor vertex is on screen, else at the nearest point
/// of the centres of the sample bounds
/// ([`PlaneBasis::plane_anchored`]). A clipped or wide triangle's
/// vertex can lie up to the guard band (65 536 pixels) off screen.
#[cold]
#[inline(never)]
pub fn planes_off_screen<const N: usize>(
    basis: &PlaneBasis,
    v: &[ScreenVertex; 3],
    grid: &Grid,
    (cols, rows): ((i32, i32), (i32, i32)),
    values: &[[f64; N]; 3],
) -> [Plane; N] {
    let t = v[basis.first()];
    #[allow(clippy::cast_precision_loss)]
    let first = (t.x.0 as f64 / 256.0, t.y.0 as f64 / 256.0);
    let one = |k: usize| [values[0][k], values[1][k], values[2][k]];
    // One at a time (the bits of `PlaneBasis::planes`, for any `N`).
    let mut planes = [Plane::default(); N];
    if vertex_on_screen(&t, grid) {
        for (k, plane) in planes.iter_mut().enumerate() {
            *plane = basis.plane(one(k));
        }
        return planes;
    }
    let c = |k: i32| f64::from(grid.coord(i64::from(k)));
    // `max` then `min`, not `clamp` (which panics on an empty range).
    let near = |p: f64, (lo, hi): (i32, i32)| p.max(c(lo)).min(c(hi));
    // Each is an f32 value: a bound's, or the vertex's own (on screen in
    // that coordinate, so exact in f32).
    #[allow(clippy::cast_possible_truncation)]
    let anchor = (near(first.0, cols) as f32, near(first.1, rows) as f32);
    for (k, plane) in planes.iter_mut().enumerate() {
        *plane = basis.plane_anchored(one(k), first, anchor);
    }
    planes
}

/// Whether a grid holds every vertex (1/256 pixel): none lies off screen.
#[inline]
pub fn on_screen(v: &[ScreenVertex; 3], grid: &Grid) -> bool {
    v.iter().all(|t| vertex_on_screen(t, grid))
}

/// Whether a grid holds the vertex `t`: `0 <= x <= width` and
/// `0 <= y <= height` (1/256 pixel).
#[inline]
fn vertex_on_screen(t: &ScreenVertex, grid: &Grid) -> bool {
    let (w, h) = grid.subpx;
    (0..=w).contains(&t.x.0) & (0..=h).contains(&t.y.0)
}

/// The sample columns and rows a triangle's bounds hold, clipped to the
/// grid, or `None` if either range is empty; whether the triangle is
/// [`Setup::is_small`], and whether every vertex is on screen
/// ([`on_screen`]) (from the same extremes).
#[inline]
#[allow(clippy::cast_possible_truncation, clippy::type_complexity)]
fn bounds(x: [i64; 3], y: [i64; 3], grid: &Grid) -> Option<((i32, i32), (i32, i32), bool, bool)> {
    // Sample centres sit at SUBPX * c + SUBPX / 2 in grid units.
    let half = SUBPX / 2;
    let xmin = x[0].min(x[1]).min(x[2]);
    let xmax = x[0].max(x[1]).max(x[2]);
    let ymin = y[0].min(y[1]).min(y[2]);
    let ymax = y[0].max(y[1]).max(y[2]);
    let c0 = ceil_div(xmin - half, SUBPX).max(0);
    let c1 = floor_div(xmax - half, SUBPX).min(grid.cols - 1);
    let r0 = ceil_div(ymin - half, SUBPX).max(0);
    let r1 = floor_div(ymax - half, SUBPX).min(grid.rows - 1);
    if c0 > c1 || r0 > r1 {
        return None;
    }
    let small = xmax - xmin < SMALL && ymax - ymin < SMALL;
    // In grid units the screen is `cols` (`rows`) samples of SUBPX.
    let whole =
        (xmin >= 0) & (ymin >= 0) & (xmax <= grid.cols * SUBPX) & (ymax <= grid.rows * SUBPX);
    Some(((c0 as i32, c1 as i32), (r0 as i32, r1 as i32), small, whole))
}

impl Setup {
    /// Whether the triangle is clockwise on screen (its back faces the
    /// viewer).
    #[inline]
    pub fn back(&self) -> bool {
        self.tag_back & BACK != 0
    }

    /// The tag given to [`setup`].
    #[inline]
    pub fn tag(&self) -> u32 {
        self.tag_back & !BACK
    }

    /// Replaces the tag (below 2^31), keeping the side.
    #[inline]
    pub fn set_tag(&mut self, tag: u32) {
        self.tag_back = (self.tag_back & BACK) | (tag & !BACK);
    }

    /// The three edges with their top-left bias.
    #[inline(always)]
    pub fn edges(&self) -> [Edge; 3] {
        [self.edge(0, 1), self.edge(1, 2), self.edge(2, 0)]
    }

    /// The edge from vertex `i` to vertex `j`.
    #[inline(always)]
    fn edge(&self, i: usize, j: usize) -> Edge {
        let (ax, ay) = (i64::from(self.x[i]), i64::from(self.y[i]));
        let (dx, dy) = (i64::from(self.x[j]) - ax, i64::from(self.y[j]) - ay);
        // With positive area and y down, the inside is to the right of each
        // edge: a top edge runs right (dy = 0, dx > 0), a left edge runs up.
        // Non-short-circuit `|` and `&`: no branches in a hot path.
        let top_left = (dy < 0) | ((dy == 0) & (dx > 0));
        Edge {
            ax,
            ay,
            dx,
            dy,
            bias: i64::from(!top_left),
        }
    }

    /// Whether a covered sample can lie exactly on a top or left edge
    /// (see [`Setup::edge_z`]): such a triangle is drawn by
    /// [`Band::draw`](span::Band::draw) with [`Setup::depth_on_edge`]
    /// at those samples.
    #[inline(always)]
    pub fn on_edges(&self) -> bool {
        self.edge_z.is_some()
    }

    /// The depth at the sample-grid point `(xx, yy)` on edge `k` (from
    /// vertex `k` to vertex `k + 1`, as [`Setup::edges`]): `1/w`
    /// interpolated along the edge alone, from its end first by position,
    /// at the fraction of its length found by one division of exact
    /// integers. Any triangle with that edge gets the same bits there, so
    /// two that share it on the same side tie exactly, as their exact
    /// planes do, and the draw order decides (SCENE.md "Coverage and
    /// depth"). At a vertex it is that vertex's `1/w`. (The `1/w` are 0
    /// for a triangle not [`Setup::on_edges`].)
    pub fn depth_on_edge(&self, k: usize, xx: i64, yy: i64) -> f32 {
        let z = self.edge_z.unwrap_or_default();
        let (mut a, mut b) = (k % 3, (k + 1) % 3);
        if (self.x[b], self.y[b]) < (self.x[a], self.y[a]) {
            std::mem::swap(&mut a, &mut b);
        }
        let (ax, ay) = (i64::from(self.x[a]), i64::from(self.y[a]));
        let (bx, by) = (i64::from(self.x[b]), i64::from(self.y[b]));
        // Exact in f64: grid coordinates are below 2^29.
        #[allow(clippy::cast_precision_loss)]
        let t = if bx == ax {
            (yy - ay) as f64 / (by - ay) as f64
        } else {
            (xx - ax) as f64 / (bx - ax) as f64
        };
        let (za, zb) = (f64::from(z[a]), f64::from(z[b]));
        let z = if t == 0.0 {
            za
        } else if t == 1.0 {
            zb
        } else {
            za * (1.0 - t) + zb * t
        };
        #[allow(clippy::cast_possible_truncation)]
        let z = z as f32;
        z
    }

    /// The depth of covered sample `(c, r)` given the plane's, `plane`:
    /// [`Setup::depth_on_edge`] where the sample lies on a top or left
    /// edge of an [`Setup::on_edges`] triangle, else `plane`.
    #[inline]
    pub fn depth_at(&self, edges: &[Edge; 3], c: i64, r: i64, plane: f32) -> f32 {
        if !self.on_edges() {
            return plane;
        }
        let (xx, yy) = (SUBPX * c + SUBPX / 2, SUBPX * r + SUBPX / 2);
        for (k, e) in edges.iter().enumerate() {
            if e.bias == 0 && e.at(xx, yy) == 0 {
                return self.depth_on_edge(k, xx, yy);
            }
        }
        plane
    }

    /// For row `r`'s span from column `lo` (of an [`Setup::on_edges`]
    /// triangle): the top edge the whole row lies on, if any, and the left
    /// edge the first sample lies on, if any. No other covered sample of
    /// the row lies on a top or left edge: a left edge's function grows
    /// along the row.
    #[inline]
    pub fn row_on_edges(
        &self,
        edges: &[Edge; 3],
        r: i64,
        lo: i64,
    ) -> (Option<usize>, Option<usize>) {
        let (xx, yy) = (SUBPX * lo + SUBPX / 2, SUBPX * r + SUBPX / 2);
        let (mut whole, mut first) = (None, None);
        for (k, e) in edges.iter().enumerate() {
            if e.bias == 0 && e.at(xx, yy) == 0 {
                if e.dy == 0 {
                    whole = Some(k);
                } else {
                    first = Some(k);
                }
            }
        }
        (whole, first)
    }

    /// Whether the bounds are small enough for [`Setup::small_start`]:
    /// under 128 samples a side, so every edge function inside the bounds
    /// is below 2^31.
    #[inline]
    pub fn is_small(&self) -> bool {
        let ext =
            |v: [i32; 3]| i64::from(v[0].max(v[1]).max(v[2])) - i64::from(v[0].min(v[1]).min(v[2]));
        ext(self.x) < SMALL && ext(self.y) < SMALL
    }

    /// The inclusive range of sample columns of row `r` inside the triangle
    /// (top-left rule), exactly, or `None`.
    #[inline]
    pub fn span(&self, r: i64) -> Option<(i64, i64)> {
        self.span_with(&self.edges(), r)
    }

    /// [`Setup::span`] with the edges already built.
    #[inline(always)]
    pub fn span_with(&self, edges: &[Edge; 3], r: i64) -> Option<(i64, i64)> {
        let yy = SUBPX * r + SUBPX / 2;
        let (mut lo, mut hi) = (i64::from(self.cols.0), i64::from(self.cols.1));
        for e in edges {
            // E(X) = k - dy X; inside where E >= bias. At the sample
            // centre X = SUBPX c + SUBPX / 2 that is one linear inequality
            // in c, solved by one exact division.
            let k = e.dx * (yy - e.ay) + e.dy * e.ax;
            if e.dy == 0 {
                if k < e.bias {
                    return None;
                }
            } else if e.dy < 0 {
                // -dy (SUBPX c + SUBPX/2) >= bias - k
                let n = e.bias - k + e.dy * (SUBPX / 2);
                lo = lo.max(ceil_div(n, -e.dy * SUBPX));
            } else {
                // dy (SUBPX c + SUBPX/2) <= k - bias
                let n = k - e.bias - e.dy * (SUBPX / 2);
                hi = hi.min(floor_div(n, e.dy * SUBPX));
            }
        }
        (lo <= hi).then_some((lo, hi))
    }

    /// Whether the bounds hold at most 32 samples as 4 rows of at most 8
    /// or 8 rows of at most 4: such a triangle's coverage is
    /// [`Setup::tiny_mask`], and its covered samples are tested one by one.
    #[inline(always)]
    pub fn is_tiny(&self) -> bool {
        // Bounds are never empty, so both differences are non-negative.
        let w = self.cols.1.wrapping_sub(self.cols.0).unsigned_abs();
        let h = self.rows.1.wrapping_sub(self.rows.0).unsigned_abs();
        // Non-short-circuit: no branches on the bounds' shape.
        ((w < 4) & (h < 8)) | ((w < 8) & (h < 4))
    }

    /// The log2 of a tiny mask's row stride: 2 (rows of 4 bits) for bounds
    /// at most 4 samples wide, else 3 (rows of 8 bits).
    #[inline(always)]
    pub fn tiny_shift(&self) -> u32 {
        if self.cols.1.wrapping_sub(self.cols.0).unsigned_abs() < 4 {
            2
        } else {
            3
        }
    }

    /// For a [`Setup::is_tiny`] triangle, which samples of its bounds are
    /// inside: bit `(r << tiny_shift) + c` for the sample `c` columns and
    /// `r` rows from the bounds' first (see [`Setup::tiny_sample`]).
    /// Exact: the edge functions in 64 bits for bounds of at most four
    /// samples, else in 32-bit lanes for a [`Setup::is_small`] triangle
    /// (the values of [`Setup::small_edges`]) and in 64 bits for any other
    /// (as [`Setup::covers`]). 0 for a setup that is not tiny.
    #[inline(always)]
    pub fn tiny_mask(&self) -> u32 {
        self.tiny_mask_of(self.is_small())
    }

    /// [`Setup::tiny_mask`] given [`Setup::is_small`].
    #[inline(always)]
    fn tiny_mask_of(&self, small: bool) -> u32 {
        if !self.is_tiny() {
            return 0;
        }
        let w = self.cols.1.wrapping_sub(self.cols.0).unsigned_abs() + 1;
        let h = self.rows.1.wrapping_sub(self.rows.0).unsigned_abs() + 1;
        // Conditional branches, not a jump table over the bounds' shapes
        // (whose indirect jump the shapes' mix mispredicts).
        if w * h == 1 {
            // Most of a dense mesh's far triangles: one lane, not four.
            self.tiny_mask_4::<1>(1, 1)
        } else if w * h <= 4 {
            self.tiny_mask_4::<4>(w, w * h)
        } else if !small {
            self.tiny_mask_64()
        } else if w <= 4 {
            self.tiny_mask_32::<1>()
        } else {
            self.tiny_mask_32::<2>()
        }
    }

    /// [`Setup::tiny_mask`] for bounds `w` samples wide holding `n`
    /// samples, at most `N` (1 or 4; most of a dense mesh's far
    /// triangles): each edge's function in 64 bits at `N` lanes, lane `k`
    /// the sample `(k % w, k / w)` of the bounds, or-ed so that a lane is
    /// inside where no sign bit is set; lanes from `n` on are dropped.
    #[inline(always)]
    fn tiny_mask_4<const N: usize>(&self, w: u32, n: u32) -> u32 {
        // Per width 1..=4: each lane's column and row (rows of 4 bits).
        const COL: [[i64; 4]; 4] = [[0, 0, 0, 0], [0, 1, 0, 1], [0, 1, 2, 0], [0, 1, 2, 3]];
        const ROW: [[i64; 4]; 4] = [[0, 1, 2, 3], [0, 0, 1, 1], [0, 0, 0, 1], [0, 0, 0, 0]];
        let i = (w.clamp(1, 4) - 1) as usize;
        let (cols, rows) = (COL[i], ROW[i]);
        let xx = SUBPX * i64::from(self.cols.0) + SUBPX / 2;
        let yy = SUBPX * i64::from(self.rows.0) + SUBPX / 2;
        let (x, y) = (self.x.map(i64::from), self.y.map(i64::from));
        let mut lanes = [0i64; N];
        for (i, j) in [(0, 1), (1, 2), (2, 0)] {
            let (dx, dy) = (x[j] - x[i], y[j] - y[i]);
            let top_left = (dy < 0) | ((dy == 0) & (dx > 0));
            let e0 = dx * (yy - y[i]) - dy * (xx - x[i]) - i64::from(!top_left);
            let (col, row) = (-dy * SUBPX, dx * SUBPX);
            for (k, lane) in lanes.iter_mut().enumerate() {
                *lane |= e0 + cols[k] * col + rows[k] * row;
            }
        }
        let mut mask = 0u32;
        for (k, lane) in (0u32..).zip(lanes) {
            let (c, r) = (cols[k as usize], rows[k as usize]);
            #[allow(clippy::cast_sign_loss, clippy::cast_possible_truncation)]
            let bit = (4 * r + c) as u32;
            mask |= u32::from((lane >= 0) & (k < n)) << bit;
        }
        mask
    }

    /// [`Setup::tiny_mask`] of a small triangle: each row of the bounds as
    /// `G` groups of four 32-bit lanes per edge (rows of `4 G` bits, at
    /// most `8 / G` rows), or-ed so that a lane is inside where no sign
    /// bit is set. Lanes past the bounds' columns may wrap; they are
    /// masked off.
    #[inline(always)]
    #[allow(clippy::cast_possible_truncation, clippy::cast_possible_wrap)]
    fn tiny_mask_32<const G: usize>(&self) -> u32 {
        let e = self.small_edges(i64::from(self.rows.0));
        let mut lanes = [[i32x4::ZERO; G]; 3];
        for (k, lane) in lanes.iter_mut().enumerate() {
            let c = e.col[k];
            let c2 = c.wrapping_add(c);
            lane[0] = i32x4::splat(e.start[k]) + i32x4::new([0, c, c2, c2.wrapping_add(c)]);
            for g in 1..G {
                lane[g] = lane[g - 1] + i32x4::splat(c2.wrapping_add(c2));
            }
        }
        let stride = 4 * G as u32;
        let rows = (self.rows.1.wrapping_sub(self.rows.0).unsigned_abs() + 1).min(32 / stride);
        // Four rows, a fixed count (no branch on the bounds' height), and
        // the next four of a tall mask (rows of 4 bits) only when its
        // bounds reach them; rows past the bounds are masked off below.
        let mut mask = 0u32;
        let mut row = |r: u32, lanes: &mut [[i32x4; G]; 3]| {
            let mut outside = 0u32;
            for (g, ((a, b), c)) in lanes[0].iter().zip(&lanes[1]).zip(&lanes[2]).enumerate() {
                outside |= (*a | *b | *c).to_bitmask() << (4 * g);
            }
            mask |= (!outside & ((1 << stride) - 1)) << (stride * r);
            for (k, lane) in lanes.iter_mut().enumerate() {
                let step = i32x4::splat(e.row[k]);
                for l in lane.iter_mut() {
                    *l += step;
                }
            }
        };
        for r in 0..4 {
            row(r, &mut lanes);
        }
        if rows > 4 {
            for r in 4..32 / stride {
                row(r, &mut lanes);
            }
        }
        let w = self.cols.1.wrapping_sub(self.cols.0).unsigned_abs() + 1;
        let row_bits = (1u32 << w.min(stride)) - 1;
        #[allow(clippy::cast_possible_truncation)]
        let in_rows = ((1u64 << (stride * rows)) - 1) as u32;
        mask & in_rows & row_bits.wrapping_mul(if G == 1 { 0x1111_1111 } else { 0x0101_0101 })
    }

    /// [`Setup::tiny_mask`] of a triangle too big for 32-bit edge
    /// functions (tiny bounds where a long sliver crosses the grid's
    /// edge): each sample of the bounds by [`Setup::covers`].
    #[inline(never)]
    fn tiny_mask_64(&self) -> u32 {
        let shift = self.tiny_shift();
        let (w, h) = (
            i64::from(self.cols.1) - i64::from(self.cols.0) + 1,
            i64::from(self.rows.1) - i64::from(self.rows.0) + 1,
        );
        let mut mask = 0u32;
        for r in 0..h.min(8) {
            for c in 0..w.min(8) {
                let inside = self.covers(i64::from(self.cols.0) + c, i64::from(self.rows.0) + r);
                mask |= u32::from(inside) << ((r << shift) + c);
            }
        }
        mask
    }

    /// The sample column and row of bit `k` of [`Setup::tiny_mask`].
    #[inline(always)]
    pub fn tiny_sample(&self, k: u32) -> (i64, i64) {
        let shift = self.tiny_shift();
        (
            i64::from(self.cols.0) + i64::from(k & ((1 << shift) - 1)),
            i64::from(self.rows.0) + i64::from(k >> shift),
        )
    }

    /// Whether sample (c, r) is inside, by the edge functions directly (the
    /// brute-force twin of [`Setup::span`], for tests).
    pub fn covers(&self, c: i64, r: i64) -> bool {
        let (xx, yy) = (SUBPX * c + SUBPX / 2, SUBPX * r + SUBPX / 2);
        self.edges().iter().all(|e| e.at(xx, yy) >= e.bias)
    }

    /// For a [`Setup::is_small`] triangle, the edge functions from row `r`
    /// on as 32-bit integers: for each edge, `E - bias` at the first column
    /// of the bounds in row `r`, its step a column and its step a row. A
    /// sample is inside where all three are non-negative. Exact: inside the
    /// bounds, `|E| < 2 * 2^15 * 2^15`.
    #[inline(always)]
    #[allow(clippy::cast_possible_truncation)]
    pub fn small_start(&self, edges: &[Edge; 3], r: i64) -> SmallEdges {
        let yy = SUBPX * r + SUBPX / 2;
        let xx = SUBPX * i64::from(self.cols.0) + SUBPX / 2;
        SmallEdges {
            start: edges.map(|e| (e.at(xx, yy) - e.bias) as i32),
            col: edges.map(|e| (-e.dy * SUBPX) as i32),
            row: edges.map(|e| (e.dx * SUBPX) as i32),
        }
    }

    /// [`Setup::small_start`] made in 32-bit arithmetic from the vertices
    /// (no 64-bit edges first): the same values, for a [`Setup::is_small`]
    /// triangle and a row `r` of its bounds, where every difference and
    /// product below is under 2^31.
    #[inline(always)]
    #[allow(clippy::cast_possible_truncation)]
    pub fn small_edges(&self, r: i64) -> SmallEdges {
        const S: i32 = SUBPX as i32;
        let yy = (SUBPX * r + SUBPX / 2) as i32;
        let xx = S.wrapping_mul(self.cols.0).wrapping_add(S / 2);
        let mut e = SmallEdges {
            start: [0; 3],
            col: [0; 3],
            row: [0; 3],
        };
        for (k, (i, j)) in [(0, 1), (1, 2), (2, 0)].into_iter().enumerate() {
            let dx = self.x[j].wrapping_sub(self.x[i]);
            let dy = self.y[j].wrapping_sub(self.y[i]);
            let top_left = (dy < 0) | ((dy == 0) & (dx > 0));
            e.start[k] = dx
                .wrapping_mul(yy.wrapping_sub(self.y[i]))
                .wrapping_sub(dy.wrapping_mul(xx.wrapping_sub(self.x[i])))
                .wrapping_sub(i32::from(!top_left));
            e.col[k] = dy.wrapping_mul(-S);
            e.row[k] = dx.wrapping_mul(S);
        }
        e
    }
}

/// 32-bit edge functions of a small triangle (see [`Setup::small_start`]).
#[derive(Debug, Clone, Copy)]
pub struct SmallEdges {
    /// `E - bias` of each edge at the first sample of the current row.
    pub start: [i32; 3],
    /// Step a column.
    pub col: [i32; 3],
    /// Step a row.
    pub row: [i32; 3],
}

impl SmallEdges {
    /// Moves to the next row (wrapping past the bounds, where the values
    /// are no longer used).
    #[inline(always)]
    pub fn next_row(&mut self) {
        for k in 0..3 {
            self.start[k] = self.start[k].wrapping_add(self.row[k]);
        }
    }
}

/// The bound (grid units, exclusive) on a small triangle's extent.
const SMALL: i64 = 1 << 15;

#[cfg(test)]
mod tests {
    use super::*;

    fn sv(x: f64, y: f64) -> ScreenVertex {
        ScreenVertex {
            x: SubPx::snap(x),
            y: SubPx::snap(y),
            inv_w: 1.0,
        }
    }

    /// The setup of `v` over the whole grid, without any rejection: the
    /// brute-force coverage that `setup` must agree with.
    fn whole_grid(v: &[ScreenVertex; 3], grid: &Grid) -> Setup {
        let s = i64::from(grid.samples);
        let mut x = v.map(|t| (t.x.0 * s) as i32);
        let mut y = v.map(|t| (t.y.0 * s) as i32);
        if signed_area2(x.map(i64::from), y.map(i64::from)) < 0 {
            x.swap(1, 2);
            y.swap(1, 2);
        }
        Setup {
            x,
            y,
            rows: (0, grid.rows as i32 - 1),
            cols: (0, grid.cols as i32 - 1),
            inv_w: Plane::default(),
            tag_back: 0,
            cover: 0,
            edge_z: None,
        }
    }

    #[test]
    fn tiny_masks_and_rejections_match_brute_force() {
        let mut seed = 777u64;
        let mut rnd = |scale: f64| {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) * scale
        };
        let (mut tiny, mut rejected, mut big_tiny, mut far) = (0, 0, 0, 0);
        // Tiny bounds of the 32-bit lanes: rows of 8 bits (wider than 4
        // samples) and more than 4 rows of 4 bits.
        let (mut wide_tiny, mut tall_tiny) = (0, 0);
        for samples in [1u32, 2, 3] {
            let grid = Grid::new(12, 9, samples);
            for n in 0..20000 {
                // Sub-pixel to a few pixels, some across the grid's edges,
                // some on exact sample centres (where the top-left rule
                // decides).
                // Every sixth: a long sliver reaching far off the grid, so
                // that tiny bounds hold a triangle too big for 32 bits.
                let size = [0.3, 0.8, 1.5, 3.0, 0.05, 1.0][n % 6];
                let (cx, cy) = (rnd(16.0) - 2.0, rnd(13.0) - 2.0);
                let mut corner = 0;
                let v = [0; 3].map(|_| {
                    let (mut x, mut y) = (cx + rnd(size), cy + rnd(size));
                    if n % 6 == 5 {
                        // One corner near the grid's top-left corner, two
                        // far up and left of it.
                        corner += 1;
                        (x, y) = match corner {
                            1 => (rnd(2.5) - 1.0, rnd(2.5) - 1.0),
                            2 => (-150.0 - rnd(60.0), rnd(3.0) - 1.0),
                            _ => (rnd(3.0) - 1.0, -150.0 - rnd(60.0)),
                        };
                    }
                    if n % 7 == 0 {
                        x = (x * 2.0).round() / 2.0;
                        y = (y * 2.0).round() / 2.0;
                    }
                    ScreenVertex {
                        x: SubPx::snap(x),
                        y: SubPx::snap(y),
                        inv_w: 1.0,
                    }
                });
                let brute = whole_grid(&v, &grid);
                let area = signed_area2(brute.x.map(i64::from), brute.y.map(i64::from));
                let any =
                    area != 0 && (0..grid.rows).any(|r| (0..grid.cols).any(|c| brute.covers(c, r)));
                let Some(s) = setup(&v, &grid, 0) else {
                    assert!(!any, "rejected but covers a sample: {v:?}");
                    if n % 6 == 5 {
                        far += 1;
                    }
                    rejected += 1;
                    continue;
                };
                if !s.is_tiny() {
                    assert_eq!(s.tiny_mask(), 0);
                    assert_eq!(s.cover, 0);
                    continue;
                }
                tiny += 1;
                big_tiny += usize::from(!s.is_small());
                let h = s.rows.1 - s.rows.0 + 1;
                wide_tiny += usize::from(s.is_small() && s.tiny_shift() == 3);
                tall_tiny += usize::from(s.is_small() && h > 4);
                let mask = s.tiny_mask();
                assert_ne!(mask, 0, "a tiny setup that covers nothing: {v:?}");
                assert_eq!(s.cover, mask);
                let mut from_mask = std::collections::BTreeSet::new();
                for k in 0..32 {
                    if mask >> k & 1 != 0 {
                        from_mask.insert(s.tiny_sample(k));
                    }
                }
                let mut brute_set = std::collections::BTreeSet::new();
                for r in 0..grid.rows {
                    for c in 0..grid.cols {
                        if brute.covers(c, r) {
                            brute_set.insert((c, r));
                        }
                    }
                }
                assert_eq!(from_mask, brute_set, "{v:?}");
            }
        }
        // The cases exercised both branches many times.
        assert!(
            tiny > 2000 && rejected > 2000,
            "{tiny} tiny, {rejected} rejected"
        );
        assert!(
            wide_tiny > 500 && tall_tiny > 500,
            "{wide_tiny} wide and {tall_tiny} tall tiny setups"
        );
        // Tiny bounds of triangles reaching far off the grid (edge
        // functions beyond 32 bits) were among them.
        assert!(
            big_tiny > 20,
            "{big_tiny} tiny setups too big for 32 bits ({far})"
        );
    }

    #[test]
    fn small_edges_in_32_bits_equal_the_64_bit_ones() {
        let mut seed = 4242u64;
        let mut rnd = |scale: f64| {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) * scale
        };
        let mut checked = 0;
        for samples in [1u32, 4, 16] {
            let grid = Grid::new(400, 300, samples);
            for n in 0..3000 {
                // Up to the 128-sample bound, some across the grid's edges.
                let size = [2.0, 20.0, 127.0 / f64::from(samples)][n % 3];
                let (cx, cy) = (rnd(420.0) - 10.0, rnd(320.0) - 10.0);
                let v = [0; 3].map(|_| ScreenVertex {
                    x: SubPx::snap(cx + rnd(size)),
                    y: SubPx::snap(cy + rnd(size)),
                    inv_w: 1.0,
                });
                let Some(s) = setup(&v, &grid, 0) else {
                    continue;
                };
                if !s.is_small() {
                    continue;
                }
                let edges = s.edges();
                for r in i64::from(s.rows.0)..=i64::from(s.rows.1) {
                    let (a, b) = (s.small_start(&edges, r), s.small_edges(r));
                    assert_eq!(
                        (a.start, a.col, a.row),
                        (b.start, b.col, b.row),
                        "{v:?} row {r}"
                    );
                    checked += 1;
                }
            }
        }
        assert!(checked > 10000, "{checked}");
    }

    #[test]
    fn span_matches_brute_force_on_random_triangles() {
        let grid = Grid::new(64, 48, 1);
        let mut seed = 12345u64;
        let mut rnd = |scale: f64| {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.25) * scale
        };
        for _ in 0..2000 {
            let tri = [
                sv(rnd(90.0), rnd(70.0)),
                sv(rnd(90.0), rnd(70.0)),
                sv(rnd(90.0), rnd(70.0)),
            ];
            let Some(s) = setup(&tri, &grid, 0) else {
                continue;
            };
            for r in 0..grid.rows {
                let span = if r < i64::from(s.rows.0) || r > i64::from(s.rows.1) {
                    None
                } else {
                    s.span(r)
                };
                for c in 0..grid.cols {
                    let inside = span.is_some_and(|(lo, hi)| c >= lo && c <= hi);
                    assert_eq!(inside, s.covers(c, r), "{tri:?} at {c},{r}");
                }
            }
        }
    }
}
