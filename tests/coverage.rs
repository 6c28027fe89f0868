//! Coverage (SCENE.md "Coverage and depth"): watertight tilings of the full
//! 1920x1080 screen, closed fans, and the exact spans against an
//! independent brute-force point-in-triangle test on the snapped positions.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use scanline::raster::fixed::SubPx;
use scanline::raster::{setup, Grid, ScreenVertex};

const W: u32 = 1920;
const H: u32 = 1080;

fn sv(x: f64, y: f64) -> ScreenVertex {
    ScreenVertex {
        x: SubPx::snap(x),
        y: SubPx::snap(y),
        inv_w: 1.0,
    }
}

/// Counts, for every sample of `grid`, how many of `tris` cover it, by the
/// rasterizer's spans.
fn hits(grid: &Grid, tris: &[[ScreenVertex; 3]]) -> Vec<u8> {
    let mut count = vec![0u8; (grid.cols * grid.rows) as usize];
    for t in tris {
        let Some(s) = setup(t, grid, 0) else { continue };
        for r in i64::from(s.rows.0)..=i64::from(s.rows.1) {
            if let Some((lo, hi)) = s.span(r) {
                for c in lo..=hi {
                    count[(r * grid.cols + c) as usize] += 1;
                }
            }
        }
    }
    count
}

struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A grid of `nx x ny` cells over the screen, each cut into two triangles
/// along an alternating diagonal, vertices from `vertex(i, j)`.
fn tiling(
    nx: usize,
    ny: usize,
    vertex: &dyn Fn(usize, usize) -> (f64, f64),
) -> Vec<[ScreenVertex; 3]> {
    let mut tris = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            let p = |a: usize, b: usize| {
                let (x, y) = vertex(a, b);
                sv(x, y)
            };
            let (a, b, c, d) = (p(i, j), p(i + 1, j), p(i + 1, j + 1), p(i, j + 1));
            if (i + j) % 2 == 0 {
                tris.push([a, b, c]);
                tris.push([a, c, d]);
            } else {
                // Opposite winding too: both orientations must tile.
                tris.push([a, d, b]);
                tris.push([b, d, c]);
            }
        }
    }
    tris
}

fn assert_exactly_once(count: &[u8], what: &str) {
    let holes = count.iter().filter(|&&c| c == 0).count();
    let doubles = count.iter().filter(|&&c| c > 1).count();
    let covered: usize = count.iter().map(|&c| usize::from(c)).sum();
    assert_eq!(
        (holes, doubles),
        (0, 0),
        "{what}: {holes} holes, {doubles} double hits"
    );
    assert_eq!(covered, 2_073_600, "{what}");
}

#[test]
fn watertight_tiling_with_vertices_on_pixel_corners() {
    let grid = Grid::new(W, H, 1);
    // 48 x 27 cells of 40 x 40 pixels: every vertex on a pixel corner.
    let tris = tiling(48, 27, &|i, j| (i as f64 * 40.0, j as f64 * 40.0));
    assert_exactly_once(&hits(&grid, &tris), "pixel corners");
}

#[test]
fn watertight_tiling_with_edges_through_pixel_centres() {
    let grid = Grid::new(W, H, 1);
    // Interior vertices on pixel centres, so every axis-aligned edge and
    // every 45-degree diagonal runs through a row or column of centres.
    let tris = tiling(64, 36, &|i, j| {
        let x = if i == 0 || i == 64 {
            i as f64 * 30.0
        } else {
            i as f64 * 30.0 + 0.5
        };
        let y = if j == 0 || j == 36 {
            j as f64 * 30.0
        } else {
            j as f64 * 30.0 + 0.5
        };
        (x, y)
    });
    assert_exactly_once(&hits(&grid, &tris), "pixel centres");
}

#[test]
fn watertight_tiling_jittered() {
    let grid = Grid::new(W, H, 1);
    let (nx, ny) = (96, 54);
    let mut rng = Lcg(7);
    let jitter: Vec<(f64, f64)> = (0..(nx + 1) * (ny + 1))
        .map(|_| ((rng.next() - 0.5) * 8.0, (rng.next() - 0.5) * 8.0))
        .collect();
    let tris = tiling(nx, ny, &|i, j| {
        let (jx, jy) = jitter[j * (nx + 1) + i];
        // Up to 4 px each way keeps every 20 px quad convex, so both
        // diagonals tile it; border vertices stay on the border.
        let x = if i == 0 || i == nx {
            i as f64 * 20.0
        } else {
            i as f64 * 20.0 + jx
        };
        let y = if j == 0 || j == ny {
            j as f64 * 20.0
        } else {
            j as f64 * 20.0 + jy
        };
        (x, y)
    });
    assert_exactly_once(&hits(&grid, &tris), "jittered");
}

#[test]
fn closed_fan_around_a_sample_centre_covers_each_sample_once() {
    let grid = Grid::new(200, 200, 1);
    // Centre exactly on a pixel centre: every fan edge passes through it.
    let (cx, cy) = (100.5, 100.5);
    for n in [3usize, 4, 8, 17, 64, 360] {
        let rim: Vec<(f64, f64)> = (0..n)
            .map(|k| {
                let a = k as f64 * std::f64::consts::TAU / n as f64;
                (cx + 90.0 * a.cos(), cy + 90.0 * a.sin())
            })
            .collect();
        let tris: Vec<[ScreenVertex; 3]> = (0..n)
            .map(|k| {
                let (a, b) = (rim[k], rim[(k + 1) % n]);
                [sv(cx, cy), sv(a.0, a.1), sv(b.0, b.1)]
            })
            .collect();
        let count = hits(&grid, &tris);
        assert!(count.iter().all(|&c| c <= 1), "fan of {n}: a double hit");
        assert_eq!(
            count[100 * 200 + 100],
            1,
            "fan of {n}: the centre sample is covered once"
        );
        // Every sample strictly inside the rim polygon (by more than the
        // snapping error) is covered.
        let inner = 90.0 * (std::f64::consts::PI / n as f64).cos() - 0.01;
        for j in 0..200 {
            for i in 0..200 {
                let (dx, dy) = (i as f64 + 0.5 - cx, j as f64 + 0.5 - cy);
                if (dx * dx + dy * dy).sqrt() < inner {
                    assert_eq!(count[j * 200 + i], 1, "fan of {n}: hole at {i},{j}");
                }
            }
        }
    }
}

/// An independent inside test: the sample point against the snapped
/// triangle by exact i128 orientation tests, with the top-left rule
/// stated directly: an edge of a clockwise-on-screen (y down) triangle
/// whose interior is below a horizontal edge, or to the right of a rising
/// edge, owns the centres on it.
fn brute_force_inside(t: &[ScreenVertex; 3], s: i64, c: i64, r: i64) -> bool {
    let p = t.map(|v| (i128::from(v.x.0 * s), i128::from(v.y.0 * s)));
    let (qx, qy) = (i128::from(256 * c + 128), i128::from(256 * r + 128));
    let orient = |a: (i128, i128), b: (i128, i128), q: (i128, i128)| {
        (b.0 - a.0) * (q.1 - a.1) - (b.1 - a.1) * (q.0 - a.0)
    };
    let area = orient(p[0], p[1], p[2]);
    if area == 0 {
        return false;
    }
    let order = if area > 0 { [0, 1, 2] } else { [0, 2, 1] };
    (0..3).all(|k| {
        let a = p[order[k]];
        let b = p[order[(k + 1) % 3]];
        let e = orient(a, b, (qx, qy));
        if e != 0 {
            return e > 0;
        }
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let is_top = dy == 0 && dx > 0;
        let is_left = dy < 0;
        is_top || is_left
    })
}

#[test]
fn spans_equal_brute_force_point_in_triangle_including_slivers_and_huge_ones() {
    let mut rng = Lcg(99);
    for &(s, w, h) in &[(1u32, 64u32, 48u32), (2, 40, 30), (3, 24, 20)] {
        let grid = Grid::new(w, h, s);
        for case in 0..1500 {
            let tri = match case % 5 {
                // Ordinary triangles around the screen.
                0 | 1 => [0, 1, 2].map(|_| sv(rng.next() * 90.0 - 13.0, rng.next() * 70.0 - 11.0)),
                // Slivers: two vertices nearly coincident, long and thin.
                2 => {
                    let (x, y) = (rng.next() * 64.0, rng.next() * 48.0);
                    let (dx, dy) = (rng.next() * 200.0 - 100.0, rng.next() * 200.0 - 100.0);
                    let e = rng.next() * 0.02;
                    [
                        sv(x - dx, y - dy),
                        sv(x + dx, y + dy),
                        sv(x + dx + e, y + dy - e),
                    ]
                }
                // Huge: vertices far outside, up to the guard band.
                3 => [0, 1, 2].map(|_| {
                    sv(
                        rng.next() * 130000.0 - 65000.0,
                        rng.next() * 130000.0 - 65000.0,
                    )
                }),
                // Vertices on the sample lattice and pixel corners.
                _ => [0, 1, 2].map(|_| {
                    sv(
                        (rng.next() * 60.0).round() / 2.0,
                        (rng.next() * 50.0).round() / 2.0,
                    )
                }),
            };
            let st = setup(&tri, &grid, 0);
            for r in 0..grid.rows {
                let span = st.and_then(|st| {
                    if r < i64::from(st.rows.0) || r > i64::from(st.rows.1) {
                        None
                    } else {
                        st.span(r)
                    }
                });
                for c in 0..grid.cols {
                    let fast = span.is_some_and(|(lo, hi)| c >= lo && c <= hi);
                    let slow = brute_force_inside(&tri, i64::from(s), c, r);
                    assert_eq!(fast, slow, "s={s} case {case} {tri:?} sample {c},{r}");
                }
            }
        }
    }
}

#[test]
fn shared_edge_centres_belong_to_exactly_one_triangle() {
    // Two triangles sharing a diagonal that runs exactly through centres,
    // in both windings: every centre on it is covered exactly once.
    let grid = Grid::new(16, 16, 1);
    let (a, b, c, d) = (sv(0.5, 0.5), sv(15.5, 0.5), sv(15.5, 15.5), sv(0.5, 15.5));
    for tris in [vec![[a, b, c], [a, c, d]], vec![[a, c, b], [a, d, c]]] {
        let count = hits(&grid, &tris);
        for k in 0..15 {
            assert_eq!(count[k * 16 + k], 1, "diagonal centre {k}");
        }
        assert!(count.iter().all(|&n| n <= 1));
    }
}
