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

pub mod fixed;
pub mod plane;
pub mod span;

use fixed::{ceil_div, floor_div, SubPx, SUBPX};
use plane::Plane;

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

/// What the rasterizer keeps of a triangle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Setup {
    /// The edges, in the order that makes the signed area positive.
    pub edges: [Edge; 3],
    /// First and last sample row that can hold a covered sample.
    pub rows: (i64, i64),
    /// First and last sample column that can hold a covered sample.
    pub cols: (i64, i64),
    /// `1/w` as a plane in pixel coordinates: the depth (larger is nearer).
    pub inv_w: Plane,
    /// Index of the first of this triangle's attribute planes.
    pub attr_first: u32,
    /// Index of the triangle in the frame's draw list.
    pub draw: u32,
    /// Clockwise on screen: its back faces the viewer.
    pub back: bool,
}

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
pub fn setup(v: &[ScreenVertex; 3], grid: &Grid, draw: u32) -> Option<Setup> {
    let s = i64::from(grid.samples);
    let mut x = v.map(|p| p.x.0 * s);
    let mut y = v.map(|p| p.y.0 * s);
    let area2 = signed_area2(x, y);
    if area2 == 0 {
        return None;
    }
    let back = area2 > 0;
    if area2 < 0 {
        x.swap(1, 2);
        y.swap(1, 2);
    }
    // Sample centres sit at SUBPX * c + SUBPX / 2 in grid units.
    let half = SUBPX / 2;
    let (xmin, xmax) = (x.iter().min()?, x.iter().max()?);
    let (ymin, ymax) = (y.iter().min()?, y.iter().max()?);
    let cols = (
        ceil_div(xmin - half, SUBPX).max(0),
        floor_div(xmax - half, SUBPX).min(grid.cols - 1),
    );
    let rows = (
        ceil_div(ymin - half, SUBPX).max(0),
        floor_div(ymax - half, SUBPX).min(grid.rows - 1),
    );
    if cols.0 > cols.1 || rows.0 > rows.1 {
        return None;
    }
    let edges = [0usize, 1, 2].map(|i| {
        let j = (i + 1) % 3;
        let (dx, dy) = (x[j] - x[i], y[j] - y[i]);
        // With positive area and y down, the inside is to the right of each
        // edge: a top edge runs right (dy = 0, dx > 0), a left edge runs up.
        let top_left = (dy == 0 && dx > 0) || dy < 0;
        Edge {
            ax: x[i],
            ay: y[i],
            dx,
            dy,
            bias: i64::from(!top_left),
        }
    });
    let px = v.map(|p| p.x.to_px());
    let py = v.map(|p| p.y.to_px());
    let inv_w = Plane::through(px, py, v.map(|p| p.inv_w));
    Some(Setup {
        edges,
        rows,
        cols,
        inv_w,
        attr_first: 0,
        draw,
        back,
    })
}

impl Setup {
    /// The inclusive range of sample columns of row `r` inside the triangle
    /// (top-left rule), exactly, or `None`.
    #[inline]
    pub fn span(&self, r: i64) -> Option<(i64, i64)> {
        let yy = SUBPX * r + SUBPX / 2;
        let (mut lo, mut hi) = self.cols;
        for e in &self.edges {
            // E(X) = k - dy X; inside where E >= bias.
            let k = e.dx * (yy - e.ay) + e.dy * e.ax;
            if e.dy == 0 {
                if k < e.bias {
                    return None;
                }
            } else if e.dy < 0 {
                let x_min = ceil_div(e.bias - k, -e.dy);
                lo = lo.max(ceil_div(x_min - SUBPX / 2, SUBPX));
            } else {
                let x_max = floor_div(k - e.bias, e.dy);
                hi = hi.min(floor_div(x_max - SUBPX / 2, SUBPX));
            }
        }
        (lo <= hi).then_some((lo, hi))
    }

    /// Whether sample (c, r) is inside, by the edge functions directly (the
    /// brute-force twin of [`Setup::span`], for tests).
    pub fn covers(&self, c: i64, r: i64) -> bool {
        let (xx, yy) = (SUBPX * c + SUBPX / 2, SUBPX * r + SUBPX / 2);
        self.edges
            .iter()
            .all(|e| e.dx * (yy - e.ay) - e.dy * (xx - e.ax) >= e.bias)
    }
}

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
                let span = if r < s.rows.0 || r > s.rows.1 {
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
