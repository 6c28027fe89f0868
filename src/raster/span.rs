//! The hot loops: for each sample row of a band, the exact span of the
//! triangle, the depth plane evaluated at each sample centre, a strict
//! nearer-than test (so of two equal depths the earlier triangle keeps the
//! sample: SCENE.md "Coverage and depth"), and a store. Shading happens
//! afterwards, once a sample, for the winner only ([`Band::resolve`]).

use glam::{DVec3, Vec3};
use wide::{f32x4, f32x8, i32x4};

use super::fixed::SUBPX;
use super::{Deferred, Grid, Setup, SmallEdges};
use crate::light::{box_mean, clamp01, to_u8};

/// Marks a sample no triangle covers.
pub const NONE: u32 = u32::MAX;

/// A winner's payload not yet computed (never a packed `0x00RRGGBB`
/// colour, the only lazy payloads).
const PENDING: u32 = 0xFF00_0000;

/// What colours a visible sample: one implementation per shading mode,
/// chosen once a draw and monomorphised below it.
pub trait Shader: Sync {
    /// The colour (before clamping) of sample `(px, py)` (pixel
    /// coordinates) won by surface `id`: a triangle's index in the frame's
    /// setup list, or past its end a sphere.
    fn shade(&self, id: u32, px: f32, py: f32) -> Vec3;

    /// The 8-bit colour of a sample with one sample a pixel: by default
    /// [`Shader::shade`] clamped and rounded; a shader with a per-surface
    /// colour (flat) caches the bytes.
    #[inline]
    fn shade_u8(&self, id: u32, px: f32, py: f32) -> [u8; 3] {
        let c = clamp01(self.shade(id, px, py));
        [to_u8(c.x), to_u8(c.y), to_u8(c.z)]
    }

    /// Whether surface `id`'s colour is the same at every sample (so a run
    /// of samples it won can reuse it).
    fn constant_for(&self, _id: u32) -> bool {
        false
    }

    /// The 8-bit colour of a side of the face a setup's tag names, for a
    /// shader whose colour is one a face side (flat): the bytes
    /// [`Shader::shade_u8`] gives every sample of a setup with that tag
    /// and side. `None` for a shader whose colour is not per face.
    fn face_u8(&self, _tag: u32, _back: bool) -> Option<[u8; 3]> {
        None
    }

    /// The 8-bit colours of a run of samples of one sample row `py`, one
    /// sample a pixel, all won by surface `id`: sample column `c0 + k`
    /// into `out[3 k..3 k + 3]`. The same bytes as [`Shader::shade_u8`]
    /// at each sample (the default calls it); a shader may look its
    /// surface up once for the run.
    #[inline]
    fn shade_run_u8(&self, id: u32, grid: &Grid, c0: i64, py: f32, out: &mut [u8]) {
        for (k, px) in out.chunks_exact_mut(3).enumerate() {
            #[allow(clippy::cast_possible_wrap)]
            let c = c0 + k as i64;
            px.copy_from_slice(&self.shade_u8(id, grid.coord(c), py));
        }
    }

    /// A hint that surface `id` is shaded soon: a shader may start loading
    /// what it reads of it (no effect on any value). The default does
    /// nothing.
    #[inline]
    fn prefetch_surface(&self, _id: u32) {}

    /// [`Shader::shade_run_u8`] for several runs of one sample row `py`
    /// (one sample a pixel): run `(id, start, end)` covers sample columns
    /// `start..end` of the row, whose bytes `out` holds (3 a sample). The
    /// runs do not overlap. A shader may light the samples of several runs
    /// together; the default shades run by run, each after
    /// [`prefetch_run_ahead`].
    #[inline]
    fn shade_runs_u8(&self, grid: &Grid, py: f32, runs: &[Run], out: &mut [u8]) {
        for (k, run) in runs.iter().enumerate() {
            prefetch_run_ahead(self, runs, k);
            self.shade_run_u8(
                run.id,
                grid,
                i64::from(run.start),
                py,
                &mut out[3 * run.start as usize..3 * run.end as usize],
            );
        }
    }
}

/// How many runs ahead of the one being shaded a row's shading hints its
/// surface ([`Shader::prefetch_surface`]).
const RUN_PREFETCH_AHEAD: usize = 2;

/// Hints `shader` at the surface of the run `RUN_PREFETCH_AHEAD` (2) after
/// run `k` of `runs` (a run's surface is a random access into the frame's
/// setups), if there is one.
#[inline(always)]
pub fn prefetch_run_ahead<S: Shader + ?Sized>(shader: &S, runs: &[Run], k: usize) {
    if let Some(ahead) = runs.get(k + RUN_PREFETCH_AHEAD) {
        shader.prefetch_surface(ahead.id);
    }
}

/// Sample columns `start..end` of a row, all won by surface `id`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Run {
    /// The winner.
    pub id: u32,
    /// First column.
    pub start: u32,
    /// One past the last column.
    pub end: u32,
}

/// Runs a row's resolve gathers before handing them to the shader.
const RUNS: usize = 64;

/// Fills `out` (whole pixels) with the colour `bytes`: the first pixel,
/// then doubling copies.
#[inline]
fn fill_pixels(out: &mut [u8], bytes: [u8; 3]) {
    let n = out.len() / 3 * 3;
    // Eight pixels a 24-byte store; the pattern repeats every 3 bytes, so
    // the remainder (a multiple of 3) is the block's start.
    let mut block = [0u8; 24];
    for (k, b) in block.iter_mut().enumerate() {
        *b = bytes[k % 3];
    }
    let mut blocks = out[..n].chunks_exact_mut(24);
    for b in &mut blocks {
        b.copy_from_slice(&block);
    }
    let rest = blocks.into_remainder();
    let k = rest.len();
    rest.copy_from_slice(&block[..k]);
}

/// The first sample at or after `from` that some surface won, skipping
/// background eight samples at a time.
#[inline]
fn next_won(ids: &[u32], from: usize) -> Option<usize> {
    let rest = ids.get(from..)?;
    let mut skipped = 0;
    for chunk in rest.chunks_exact(8) {
        // Every id is NONE (all ones) exactly where their AND is.
        if chunk.iter().fold(NONE, |a, &b| a & b) != NONE {
            break;
        }
        skipped += 8;
    }
    rest[skipped..]
        .iter()
        .position(|&i| i != NONE)
        .map(|k| from + skipped + k)
}

/// The samples of a band of whole pixel rows: depth (`1/w`, 0 = nothing)
/// and the winning triangle's index in the frame's setup list.
#[derive(Debug, Default, Clone)]
pub struct Band {
    /// First sample row.
    pub row0: i64,
    /// Sample rows held.
    pub rows: i64,
    /// Sample columns.
    pub cols: i64,
    /// `1/w` of the nearest surface so far.
    pub depth: Vec<f32>,
    /// Index of its setup, or [`NONE`].
    pub id: Vec<u32>,
    /// Colour per sample, used only when shading is not deferred.
    pub color: Vec<Vec3>,
    /// Run exact spans' depth loops eight lanes at a time where the CPU
    /// can ([`wide8`](super::wide8)); the same bytes either way.
    pub wide8: bool,
    /// The samples [`Band::reset_touched`] cleared: the only ones a draw
    /// may change and [`Band::unpack_colours`] and [`Band::resolve`] read
    /// (every other is the background).
    pub touched: Touched,
    /// The least depth of each `TILE x TILE` tile of the band (row-major,
    /// `cols.div_ceil(TILE)` a row) when [`Band::make_tiles`] ran, over the
    /// touched samples; [`Band::is_behind`]'s proof for large triangles.
    /// Depths only grow, so they stay lower bounds as the band is drawn.
    tile_least: Vec<f32>,
    /// Whether `tile_least` is made for this frame.
    tiles_made: bool,
    /// `make_tiles`' column accumulators, kept between frames.
    tile_lanes: Vec<f32x8>,
}

/// The side of [`Band::make_tiles`]' tiles, in samples.
const TILE: usize = 8;

/// The most samples of its bounds [`Band::deferred_behind`] tests one by
/// one (beyond, it reads the tiles).
const DEFERRED_SAMPLES: i64 = 32;

/// A rectangle of a band's samples, band-relative and half-open: columns
/// `cols.0..cols.1` of rows `rows.0..rows.1`.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct Touched {
    /// First and past-the-last column.
    pub cols: (usize, usize),
    /// First and past-the-last row.
    pub rows: (usize, usize),
}

impl Touched {
    /// Every sample of a band `n_cols` samples wide and `n_rows` tall.
    pub fn all(n_cols: i64, n_rows: i64) -> Touched {
        let u = |v: i64| usize::try_from(v).unwrap_or(0);
        Touched {
            cols: (0, u(n_cols)),
            rows: (0, u(n_rows)),
        }
    }

    /// Columns `cols` of rows `rows` (inclusive, in grid samples, any
    /// order: `lo > hi` is empty) clipped to the band of sample rows
    /// `row0..row0 + n_rows` and `n_cols` columns.
    pub fn clipped(
        cols: (i64, i64),
        rows: (i64, i64),
        row0: i64,
        n_rows: i64,
        n_cols: i64,
    ) -> Touched {
        let c0 = cols.0.clamp(0, n_cols);
        let c1 = (cols.1.saturating_add(1)).clamp(c0, n_cols);
        let r0 = (rows.0 - row0).clamp(0, n_rows);
        let r1 = (rows.1.saturating_add(1) - row0).clamp(r0, n_rows);
        let u = |v: i64| usize::try_from(v).unwrap_or(0);
        Touched {
            cols: (u(c0), u(c1)),
            rows: (u(r0), u(r1)),
        }
    }

    /// Whether band row `r` has columns in the rectangle.
    #[inline]
    fn has_row(&self, r: usize) -> bool {
        self.rows.0 <= r && r < self.rows.1 && self.cols.0 < self.cols.1
    }

    /// Whether the sample of band row `r`, column `c` is in the rectangle.
    #[inline]
    fn contains(&self, r: usize, c: usize) -> bool {
        self.has_row(r) && self.cols.0 <= c && c < self.cols.1
    }
}

/// Counters of one band's work.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct BandStats {
    /// Samples inside some triangle (depth tests made).
    pub tested: u64,
    /// Samples that passed the depth test (stores).
    pub written: u64,
    /// Colour look-ups of the direct (flat) path.
    pub shaded: u64,
}

/// Counts of one row's depth loop.
#[derive(Clone, Copy, Default)]
struct RowCount {
    tested: u32,
    written: u32,
}

/// What one row's depth loop needs besides its samples: the first column,
/// the depth plane's value at the row (before the x term), its slope and
/// anchor, the grid's `1 / samples` and what a winner takes. At column
/// `c` a sample's depth is [`Plane::at_row`](super::plane::Plane::at_row)
/// at its centre: `row_depth + plane_a * (px - plane_x0)` with
/// `px = (c + 0.5) * inv_samples`.
#[derive(Clone, Copy, Debug)]
pub(super) struct RowDepth {
    pub c_lo: i32,
    pub inv_samples: f32,
    pub row_depth: f32,
    pub plane_a: f32,
    pub plane_x0: f32,
    pub payload: u32,
}

impl RowDepth {
    /// The same row from `done` samples further on.
    #[inline(always)]
    fn after(self, done: usize) -> RowDepth {
        #[allow(clippy::cast_possible_truncation, clippy::cast_possible_wrap)]
        RowDepth {
            c_lo: self.c_lo.wrapping_add(done as i32),
            ..self
        }
    }
}

/// Gives the winners of a row that took [`PENDING`] (before the lazy
/// payload was known) the payload `v`.
#[inline(always)]
fn settle_pending(ids: &mut [u32], v: u32) {
    for i in ids {
        if *i == PENDING {
            *i = v;
        }
    }
}

/// The depth loop of one row of a small triangle: every sample of the
/// bounds, inside where the three 32-bit edge functions are non-negative
/// (`e` holds `E - bias` at the first sample and steps by `step`), then
/// the strict nearer-than test; a winner takes `payload`. Branch-free so
/// that it vectorises.
#[inline(always)]
fn row_small(
    depth: &mut [f32],
    ids: &mut [u32],
    mut e: [i32; 3],
    step: [i32; 3],
    row: RowDepth,
) -> RowCount {
    let RowDepth {
        c_lo,
        inv_samples,
        row_depth,
        plane_a,
        plane_x0,
        payload,
    } = row;
    let mut n = RowCount::default();
    for (k, (d, i)) in depth.iter_mut().zip(ids.iter_mut()).enumerate() {
        #[allow(clippy::cast_possible_truncation, clippy::cast_possible_wrap)]
        let c = c_lo + k as i32;
        #[allow(clippy::cast_precision_loss)]
        let px = (c as f32 + 0.5) * inv_samples;
        let z = row_depth + plane_a * (px - plane_x0);
        let inside = (e[0] | e[1] | e[2]) >= 0;
        let win = inside & (z > *d);
        *d = if win { z } else { *d };
        *i = if win { payload } else { *i };
        n.tested += u32::from(inside);
        n.written += u32::from(win);
        e[0] = e[0].wrapping_add(step[0]);
        e[1] = e[1].wrapping_add(step[1]);
        e[2] = e[2].wrapping_add(step[2]);
    }
    n
}

/// [`row_small`], its first multiple of eight samples by
/// [`wide8::row_small`](super::wide8::row_small) where `wide8` is asked for
/// and the CPU has it (the same bits: the same operations per lane; the
/// edge values after `done` samples are `e + done * step`, wrapping, as
/// `done` wrapping steps make them).
#[inline(always)]
fn row_small_any(
    wide8: bool,
    depth: &mut [f32],
    ids: &mut [u32],
    e: [i32; 3],
    step: [i32; 3],
    row: RowDepth,
) -> RowCount {
    let (done, tested, written) = if wide8 {
        super::wide8::row_small(depth, ids, e, step, row).unwrap_or((0, 0, 0))
    } else {
        (0, 0, 0)
    };
    #[allow(clippy::cast_possible_truncation, clippy::cast_possible_wrap)]
    let d = done as i32;
    let rest = row_small(
        &mut depth[done..],
        &mut ids[done..],
        [0, 1, 2].map(|i| e[i].wrapping_add(step[i].wrapping_mul(d))),
        step,
        row.after(done),
    );
    RowCount {
        tested: tested + rest.tested,
        written: written + rest.written,
    }
}

/// A small triangle's rows of at most `4 G` samples, as `G` groups of four
/// lanes (which may run past the bounds, never past the band's row: the
/// lanes past the bounds are masked off and store back what they read).
/// The per-lane terms are made once a triangle.
struct Block<const G: usize> {
    /// `col * k` per edge and lane.
    lane_e: [[i32x4; G]; 3],
    /// `a * (px - x0)` per lane, the x term of the depth plane.
    lane_z: [f32x4; G],
    /// All ones for the lanes inside the bounds.
    lane_mask: [i32x4; G],
}

/// The bits of a float mask as integers.
#[inline(always)]
fn as_i32(v: f32x4) -> i32x4 {
    i32x4::from_ne_bytes(v.to_ne_bytes())
}

/// The bits of an integer mask as floats.
#[inline(always)]
fn as_f32(v: i32x4) -> f32x4 {
    f32x4::from_ne_bytes(v.to_ne_bytes())
}

impl<const G: usize> Block<G> {
    /// The lanes' terms, four at a time: `col * k` by additions, the
    /// sample centre `(c + 0.5) * inv_samples` and the x term of the depth
    /// by the same IEEE operations as the scalar loops (so the same bits).
    #[inline(always)]
    #[allow(clippy::cast_possible_truncation, clippy::cast_possible_wrap)]
    fn new(
        col: [i32; 3],
        c_lo: i32,
        len: usize,
        inv_samples: f32,
        plane_a: f32,
        plane_x0: f32,
    ) -> Self {
        let k0 = i32x4::new([0, 1, 2, 3]);
        let steps = col.map(|c| {
            let c2 = c.wrapping_add(c);
            i32x4::new([0, c, c2, c2.wrapping_add(c)])
        });
        let (inv, a, x0, half) = (
            f32x4::splat(inv_samples),
            f32x4::splat(plane_a),
            f32x4::splat(plane_x0),
            f32x4::splat(0.5),
        );
        let n = i32x4::splat(len as i32);
        let mut lane_e = [[i32x4::ZERO; G]; 3];
        let mut lane_z = [f32x4::ZERO; G];
        let mut lane_mask = [i32x4::ZERO; G];
        for g in 0..G {
            let k = k0 + i32x4::splat(4 * g as i32);
            for i in 0..3 {
                // col * (4 g + l) = col * 4 g + col * l.
                lane_e[i][g] = steps[i] + i32x4::splat(col[i].wrapping_mul(4 * g as i32));
            }
            let px = ((i32x4::splat(c_lo) + k).round_float() + half) * inv;
            lane_z[g] = a * (px - x0);
            lane_mask[g] = n.simd_gt(k);
        }
        Block {
            lane_e,
            lane_z,
            lane_mask,
        }
    }

    /// One row (`depth` and `ids` hold `4 G` samples): `e` is `E - bias`
    /// at the row's first sample. Adds each lane's tests and wins to
    /// `tested` and `written` (as -1 a hit) and returns whether any won.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn row(
        &self,
        depth: &mut [f32],
        ids: &mut [u32],
        e: [i32; 3],
        row_depth: f32,
        payload: u32,
        tested: &mut i32x4,
        written: &mut i32x4,
    ) -> bool {
        let (e0, e1, e2) = (i32x4::splat(e[0]), i32x4::splat(e[1]), i32x4::splat(e[2]));
        let rd = f32x4::splat(row_depth);
        #[allow(clippy::cast_possible_wrap)]
        let pv = i32x4::splat(payload as i32);
        let mut any = i32x4::ZERO;
        for (g, (d4, i4)) in depth
            .chunks_exact_mut(4)
            .zip(ids.chunks_exact_mut(4))
            .take(G)
            .enumerate()
        {
            let ee = (e0 + self.lane_e[0][g]) | (e1 + self.lane_e[1][g]) | (e2 + self.lane_e[2][g]);
            let inside = ee.simd_gt(i32x4::splat(-1)) & self.lane_mask[g];
            let d = f32x4::new([d4[0], d4[1], d4[2], d4[3]]);
            let z = rd + self.lane_z[g];
            let win = inside & as_i32(z.simd_gt(d));
            d4.copy_from_slice(&as_f32(win).select(z, d).to_array());
            #[allow(clippy::cast_possible_wrap)]
            let old = i32x4::new([i4[0] as i32, i4[1] as i32, i4[2] as i32, i4[3] as i32]);
            #[allow(clippy::cast_sign_loss)]
            let new = win.select(pv, old).to_array().map(|v| v as u32);
            i4.copy_from_slice(&new);
            // Mask lanes are -1: subtracting counts them.
            *tested -= inside;
            *written -= win;
            any |= win;
        }
        any.any()
    }
}

/// [`row_span`], its first multiple of eight samples by
/// [`wide8::row_span`](super::wide8::row_span) where `wide8` is asked for
/// and the CPU has it (the same bits: the same operations per lane).
#[inline(always)]
fn row_span_any(wide8: bool, depth: &mut [f32], ids: &mut [u32], row: RowDepth) -> RowCount {
    let (done, won) = if wide8 {
        super::wide8::row_span(depth, ids, row).unwrap_or((0, 0))
    } else {
        (0, 0)
    };
    let rest = row_span(&mut depth[done..], &mut ids[done..], row.after(done));
    #[allow(clippy::cast_possible_truncation)]
    RowCount {
        tested: depth.len() as u32,
        written: won + rest.written,
    }
}

/// The depth loop of one row's exact span `c_lo..` (every sample inside),
/// four lanes at a time, then the rest one by one; each lane's depth is
/// the same expression as [`Plane::at_row`](super::plane::Plane::at_row)
/// at the sample centre, so the bits match the scalar twin's.
#[inline(always)]
fn row_span(depth: &mut [f32], ids: &mut [u32], row: RowDepth) -> RowCount {
    let RowDepth {
        c_lo,
        inv_samples,
        row_depth,
        plane_a,
        plane_x0,
        payload,
    } = row;
    let mut wins = i32x4::ZERO;
    let (rd, a, x0, inv, half) = (
        f32x4::splat(row_depth),
        f32x4::splat(plane_a),
        f32x4::splat(plane_x0),
        f32x4::splat(inv_samples),
        f32x4::splat(0.5),
    );
    #[allow(clippy::cast_possible_wrap)]
    let pv = i32x4::splat(payload as i32);
    let done = depth.len() / 4 * 4;
    let mut c4 = i32x4::splat(c_lo) + i32x4::new([0, 1, 2, 3]);
    for (d4, i4) in depth.chunks_exact_mut(4).zip(ids.chunks_exact_mut(4)) {
        let px = (c4.round_float() + half) * inv;
        let z = rd + a * (px - x0);
        let d = f32x4::new([d4[0], d4[1], d4[2], d4[3]]);
        let win = z.simd_gt(d);
        d4.copy_from_slice(&win.select(z, d).to_array());
        #[allow(clippy::cast_possible_wrap)]
        let old = i32x4::new([i4[0] as i32, i4[1] as i32, i4[2] as i32, i4[3] as i32]);
        #[allow(clippy::cast_sign_loss)]
        let new = as_i32(win).select(pv, old).to_array().map(|v| v as u32);
        i4.copy_from_slice(&new);
        // A mask lane is -1: subtracting counts (no popcount in SSE2).
        wins -= as_i32(win);
        c4 += i32x4::splat(4);
    }
    #[allow(clippy::cast_sign_loss)]
    let mut written = wins.to_array().iter().sum::<i32>() as u32;
    for (k, (d, i)) in depth[done..]
        .iter_mut()
        .zip(ids[done..].iter_mut())
        .enumerate()
    {
        #[allow(clippy::cast_possible_truncation, clippy::cast_possible_wrap)]
        let c = c_lo + (done + k) as i32;
        #[allow(clippy::cast_precision_loss)]
        let px = (c as f32 + 0.5) * inv_samples;
        let z = row_depth + plane_a * (px - plane_x0);
        let win = z > *d;
        *d = if win { z } else { *d };
        *i = if win { payload } else { *i };
        written += u32::from(win);
    }
    #[allow(clippy::cast_possible_truncation)]
    RowCount {
        tested: depth.len() as u32,
        written,
    }
}

/// `v.fill(x)`, eight at a time: `slice::fill` of an `f32` or a non-zero
/// `u32` compiles to about four instructions an element here (measured
/// with callgrind), this to two wide stores per eight.
fn fill_wide<T: Copy>(v: &mut [T], x: T) {
    let mut chunks = v.chunks_exact_mut(8);
    for c in &mut chunks {
        c.copy_from_slice(&[x; 8]);
    }
    chunks.into_remainder().fill(x);
}

/// Which loop draws a triangle's rows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Coverage {
    /// Small triangles scan their bounds with 32-bit edge functions; the
    /// rest find each row's exact span by division.
    Auto,
    /// Every triangle by spans (the twin the tests compare against).
    Spans,
}

/// The payload a sample takes when it wins: `payload` if known, else (the
/// first time) what `lazy` gives at `(px, py)`, then kept.
#[inline(always)]
fn payload_at(
    payload: &mut Option<u32>,
    lazy: &mut Option<&mut dyn FnMut(f32, f32) -> u32>,
    id: u32,
    px: f32,
    py: f32,
) -> u32 {
    match (*payload, lazy.as_mut()) {
        (Some(p), _) => p,
        (None, Some(f)) => {
            let v = f(px, py);
            *payload = Some(v);
            v
        }
        (None, None) => id,
    }
}

/// A tiny setup's covered samples in a band of `len` samples from sample
/// row `row0`, `cols` a row: `(band index, column, row)`. A sample in a row
/// above the band has a negative index, one below it an index past the
/// band's end (its column is in the grid): both are skipped.
#[inline(always)]
fn tiny_samples(
    setup: &Setup,
    row0: i64,
    cols: i64,
    len: usize,
) -> impl Iterator<Item = (usize, i64, i64)> {
    let (c0, r0) = (i64::from(setup.cols.0), i64::from(setup.rows.0));
    let shift = setup.tiny_shift();
    let base = (r0 - row0) * cols + c0;
    let mut mask = setup.cover;
    std::iter::from_fn(move || {
        while mask != 0 {
            let k = mask.trailing_zeros();
            mask &= mask - 1;
            let (r, c) = (i64::from(k >> shift), i64::from(k & ((1 << shift) - 1)));
            let o = base + r * cols + c;
            // One unsigned comparison for both ends.
            #[allow(clippy::cast_sign_loss)]
            if (o as u64) < len as u64 {
                #[allow(clippy::cast_possible_truncation)]
                return Some((o as usize, c0 + c, r0 + r));
            }
        }
        None
    })
}

impl Band {
    /// The band's sample rows that `setup` can cover.
    #[inline(always)]
    fn rows_of(&self, setup: &Setup) -> std::ops::Range<i64> {
        self.rows_in_band(setup.rows)
    }

    /// The band's sample rows among `rows` (first and last, inclusive).
    #[inline(always)]
    fn rows_in_band(&self, rows: (i32, i32)) -> std::ops::Range<i64> {
        // Half-open: an inclusive range's loop is several instructions a
        // step dearer (measured in the block loop).
        i64::from(rows.0).max(self.row0)..(i64::from(rows.1) + 1).min(self.row0 + self.rows)
    }

    /// Resizes and clears the band for sample rows `row0..row0 + rows`:
    /// depth to nothing, ids to `fill`, the colours only if `immediate`.
    /// The buffers are kept between frames.
    pub fn reset(&mut self, row0: i64, rows: i64, cols: i64, immediate: bool, fill: u32) {
        self.reset_touched(row0, rows, cols, immediate, fill, Touched::all(cols, rows));
    }

    /// [`Band::reset`] of only the samples of `touched` (a rectangle that
    /// holds the bounds of every triangle the band will draw): the others
    /// keep whatever they held, and are never read. Immediate shading
    /// clears every sample.
    pub fn reset_touched(
        &mut self,
        row0: i64,
        rows: i64,
        cols: i64,
        immediate: bool,
        fill: u32,
        touched: Touched,
    ) {
        self.row0 = row0;
        self.rows = rows;
        self.cols = cols;
        let n = usize::try_from(rows * cols).unwrap_or(0);
        let width = usize::try_from(cols).unwrap_or(0);
        let all = Touched::all(cols, rows);
        self.touched = if immediate { all } else { touched };
        self.tiles_made = false;
        if self.touched != all && self.depth.len() >= n && self.id.len() >= n {
            self.depth.truncate(n);
            self.id.truncate(n);
            let t = self.touched;
            for r in t.rows.0..t.rows.1 {
                let (a, b) = (r * width + t.cols.0, r * width + t.cols.1);
                fill_wide(&mut self.depth[a..b], 0.0);
                fill_wide(&mut self.id[a..b], fill);
            }
            self.color.clear();
            return;
        }
        self.touched = all;
        // `resize` after `clear` writes element by element (about nine
        // instructions a sample, measured); the kept length is filled in
        // place, by wide stores.
        self.depth.truncate(n);
        fill_wide(&mut self.depth, 0.0);
        self.depth.resize(n, 0.0);
        self.id.truncate(n);
        fill_wide(&mut self.id, fill);
        self.id.resize(n, fill);
        if immediate {
            self.color.truncate(n);
            self.color.fill(Vec3::ZERO);
            self.color.resize(n, Vec3::ZERO);
        } else {
            self.color.clear();
        }
    }

    /// Depth-tests and stores every sample of `setup` in this band, the
    /// winners taking `payload`: the setup's id, or (with `lazy`) the value
    /// `lazy` gives the first time a sample passes, for a triangle whose
    /// payload is its colour. With `immediate`, shades each stored sample
    /// at once (the shortcut-off twin of deferred shading).
    ///
    /// A thin dispatch: each kind of triangle has its own loop, which
    /// builds only what it needs.
    #[inline]
    #[allow(clippy::too_many_arguments)]
    pub fn draw<S: Shader>(
        &mut self,
        grid: &Grid,
        setup: &Setup,
        id: u32,
        lazy: Option<&mut dyn FnMut(f32, f32) -> u32>,
        immediate: Option<&S>,
        coverage: Coverage,
        stats: &mut BandStats,
    ) {
        if let Some(shader) = immediate {
            self.draw_immediate(grid, setup, id, shader, stats);
        } else if coverage == Coverage::Auto && setup.cover != 0 {
            // A setup has coverage exactly when it is tiny (a tiny one that
            // covers nothing is not set up).
            if setup.on_edges() {
                self.draw_tiny::<true>(grid, setup, id, lazy, stats);
            } else {
                self.draw_tiny::<false>(grid, setup, id, lazy, stats);
            }
        } else if setup.on_edges() {
            self.draw_scan::<false, true>(grid, setup, id, lazy, stats);
        } else {
            self.draw_rows(grid, setup, id, lazy, coverage, stats);
        }
    }

    /// The shortcut-off twin: spans only, a shade a store.
    #[inline(never)]
    fn draw_immediate<S: Shader>(
        &mut self,
        grid: &Grid,
        setup: &Setup,
        id: u32,
        shader: &S,
        stats: &mut BandStats,
    ) {
        let edges = setup.edges();
        let rows = self.rows_of(setup);
        let plane = setup.inv_w;
        let cols = usize::try_from(self.cols).unwrap_or(0);
        for r in rows {
            let Some((lo, hi)) = setup.span_with(&edges, r) else {
                continue;
            };
            let py = grid.coord(r);
            let row_depth = plane.row(py);
            let base = usize::try_from(r - self.row0).unwrap_or(0) * cols;
            let o = base + usize::try_from(lo).unwrap_or(0);
            let n = usize::try_from(hi - lo + 1).unwrap_or(0);
            stats.tested += n as u64;
            for k in 0..n {
                let c = lo + k as i64;
                let z = setup.depth_at(&edges, c, r, plane.at_row(row_depth, grid.coord(c)));
                if z > self.depth[o + k] {
                    self.depth[o + k] = z;
                    self.id[o + k] = id;
                    stats.written += 1;
                    self.color[o + k] = shader.shade(id, grid.coord(c), py);
                }
            }
        }
    }

    /// Every triangle that is not tiny: small ones scan their bounds
    /// (four or eight lanes, or a row at a time), the rest by exact spans.
    #[inline(never)]
    fn draw_rows(
        &mut self,
        grid: &Grid,
        setup: &Setup,
        id: u32,
        lazy: Option<&mut dyn FnMut(f32, f32) -> u32>,
        coverage: Coverage,
        stats: &mut BandStats,
    ) {
        let cols = usize::try_from(self.cols).unwrap_or(0);
        let small = coverage == Coverage::Auto && setup.is_small();
        if small {
            let len = usize::try_from(setup.cols.1 - setup.cols.0 + 1).unwrap_or(0);
            let lo = usize::try_from(setup.cols.0).unwrap_or(0);
            if len <= 4 && lo + 4 <= cols {
                self.draw_small::<1>(grid, setup, id, lazy, stats);
                return;
            }
            if len <= 8 && lo + 8 <= cols {
                self.draw_small::<2>(grid, setup, id, lazy, stats);
                return;
            }
            self.draw_scan::<true, false>(grid, setup, id, lazy, stats);
        } else {
            self.draw_scan::<false, false>(grid, setup, id, lazy, stats);
        }
    }

    /// The rows one at a time: a small triangle's whole bounds
    /// (`SMALL`, 32-bit edge functions) or each row's exact span. Each
    /// variant is compiled on its own, so neither loop carries the other's
    /// registers. `ON_EDGES` (with spans, for an [`Setup::on_edges`]
    /// triangle that is not tiny): a span's samples on a top or left edge
    /// (its first, or a whole row on a top edge) are drawn one by one at
    /// [`Setup::depth_on_edge`] ([`Band::draw_on_edge`]), the rest as
    /// usual.
    #[inline(never)]
    fn draw_scan<const SMALL: bool, const ON_EDGES: bool>(
        &mut self,
        grid: &Grid,
        setup: &Setup,
        id: u32,
        mut lazy: Option<&mut dyn FnMut(f32, f32) -> u32>,
        stats: &mut BandStats,
    ) {
        let cols = usize::try_from(self.cols).unwrap_or(0);
        let edges = setup.edges();
        let rows = self.rows_of(setup);
        let plane = setup.inv_w;
        let inv_s = grid.inv_samples;
        // Until the lazy payload is known, winners take PENDING, replaced
        // in the same row once it is.
        let mut payload = if lazy.is_some() { None } else { Some(id) };
        let mut small = SMALL.then(|| setup.small_edges(rows.start));
        for r in rows {
            let py = grid.coord(r);
            let row_depth = plane.row(py);
            let base = usize::try_from(r - self.row0).unwrap_or(0) * cols;
            let p = payload.unwrap_or(PENDING);
            let row = |c_lo: i32| RowDepth {
                c_lo,
                inv_samples: inv_s,
                row_depth,
                plane_a: plane.a,
                plane_x0: plane.x0,
                payload: p,
            };
            let (lo, n) = match &mut small {
                Some(e) => {
                    let (lo, hi) = (setup.cols.0, setup.cols.1);
                    let o = base + usize::try_from(lo).unwrap_or(0);
                    let len = usize::try_from(hi - lo + 1).unwrap_or(0);
                    let n = row_small_any(
                        self.wide8,
                        &mut self.depth[o..o + len],
                        &mut self.id[o..o + len],
                        e.start,
                        e.col,
                        row(lo),
                    );
                    e.next_row();
                    (o..o + len, n)
                }
                None => {
                    let Some((lo, hi)) = setup.span_with(&edges, r) else {
                        continue;
                    };
                    let o = base + usize::try_from(lo).unwrap_or(0);
                    let len = usize::try_from(hi - lo + 1).unwrap_or(0);
                    // The samples on an edge first: through `last`.
                    let (last, on_edge) = match ON_EDGES.then(|| setup.row_on_edges(&edges, r, lo))
                    {
                        Some((Some(k), _)) => {
                            (hi, self.draw_on_edge(setup, k, r, (lo, hi), base, p))
                        }
                        Some((None, Some(k))) => {
                            (lo, self.draw_on_edge(setup, k, r, (lo, lo), base, p))
                        }
                        _ => (lo - 1, 0),
                    };
                    let done = usize::try_from(last + 1 - lo).unwrap_or(0);
                    #[allow(clippy::cast_possible_truncation)]
                    let mut n = if done < len {
                        row_span_any(
                            self.wide8,
                            &mut self.depth[o + done..o + len],
                            &mut self.id[o + done..o + len],
                            row((last + 1) as i32),
                        )
                    } else {
                        RowCount::default()
                    };
                    #[allow(clippy::cast_possible_truncation)]
                    {
                        n.tested = len as u32;
                    }
                    n.written += on_edge;
                    (o..o + len, n)
                }
            };
            stats.tested += u64::from(n.tested);
            stats.written += u64::from(n.written);
            if payload.is_none() && n.written > 0 {
                if let Some(f) = lazy.as_mut() {
                    let c = lo.start % cols.max(1);
                    let v = f(grid.coord(i64::try_from(c).unwrap_or(0)), py);
                    settle_pending(&mut self.id[lo], v);
                    payload = Some(v);
                }
            }
        }
    }

    /// The samples `lo..=last` of row `r` (band offset `base`), which lie
    /// on edge `k` of an [`Setup::on_edges`] triangle, one by one at
    /// [`Setup::depth_on_edge`]; a winner takes `payload`. Returns how
    /// many won.
    #[inline(always)]
    fn draw_on_edge(
        &mut self,
        setup: &Setup,
        k: usize,
        r: i64,
        (lo, last): (i64, i64),
        base: usize,
        payload: u32,
    ) -> u32 {
        let yy = SUBPX * r + SUBPX / 2;
        let mut written = 0;
        for c in lo..=last {
            let z = setup.depth_on_edge(k, SUBPX * c + SUBPX / 2, yy);
            let o = base + usize::try_from(c).unwrap_or(0);
            let (Some(d), Some(i)) = (self.depth.get_mut(o), self.id.get_mut(o)) else {
                continue;
            };
            if z > *d {
                *d = z;
                *i = payload;
                written += 1;
            }
        }
        written
    }

    /// A [`Setup::is_tiny`] triangle: each covered sample of its bounds
    /// depth-tested on its own (`ON_EDGES`: an [`Setup::on_edges`] one,
    /// each depth by [`Setup::depth_at`]).
    #[inline(never)]
    fn draw_tiny<const ON_EDGES: bool>(
        &mut self,
        grid: &Grid,
        setup: &Setup,
        id: u32,
        mut lazy: Option<&mut dyn FnMut(f32, f32) -> u32>,
        stats: &mut BandStats,
    ) {
        let plane = setup.inv_w;
        // Used only `ON_EDGES` (else optimised away).
        let edges = setup.edges();
        let mut payload = if lazy.is_some() { None } else { Some(id) };
        let (c0, r0) = (i64::from(setup.cols.0), i64::from(setup.rows.0));
        let shift = setup.tiny_shift();
        let mut mask = setup.cover;
        // The band index of the bounds' first sample. A sample in a row
        // above the band has a negative index, one below it an index past
        // the band's end (its column is in the grid): both are skipped.
        let base = (r0 - self.row0) * self.cols + c0;
        let (mut tested, mut written) = (0u64, 0u64);
        while mask != 0 {
            let k = mask.trailing_zeros();
            mask &= mask - 1;
            let (r, c) = (i64::from(k >> shift), i64::from(k & ((1 << shift) - 1)));
            let (px, py) = (grid.coord(c0 + c), grid.coord(r0 + r));
            let mut z = plane.row(py) + plane.a * (px - plane.x0);
            if ON_EDGES {
                z = setup.depth_at(&edges, c0 + c, r0 + r, z);
            }
            let Ok(o) = usize::try_from(base + r * self.cols + c) else {
                continue;
            };
            let (Some(d), Some(i)) = (self.depth.get_mut(o), self.id.get_mut(o)) else {
                continue;
            };
            tested += 1;
            if z > *d {
                *d = z;
                *i = payload_at(&mut payload, &mut lazy, id, px, py);
                written += 1;
            }
        }
        stats.tested += tested;
        stats.written += written;
    }

    /// A small triangle at most `4 G` samples wide (whose rows fit in the
    /// band's from its first column): its bounds as blocks of lanes.
    #[inline(never)]
    fn draw_small<const G: usize>(
        &mut self,
        grid: &Grid,
        setup: &Setup,
        id: u32,
        lazy: Option<&mut dyn FnMut(f32, f32) -> u32>,
        stats: &mut BandStats,
    ) {
        let rows = self.rows_of(setup);
        let e = setup.small_edges(rows.start);
        let len = usize::try_from(setup.cols.1 - setup.cols.0 + 1).unwrap_or(0);
        let plane = setup.inv_w;
        let block = Block::<G>::new(
            e.col,
            setup.cols.0,
            len,
            grid.inv_samples,
            plane.a,
            plane.x0,
        );
        self.draw_blocks(grid, setup, &block, e, rows, id, lazy, stats);
    }

    /// The rows of a small triangle as blocks of `4 G` lanes from its first
    /// column (see [`Band::draw`]).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn draw_blocks<const G: usize>(
        &mut self,
        grid: &Grid,
        setup: &Setup,
        block: &Block<G>,
        mut e: SmallEdges,
        rows: std::ops::Range<i64>,
        id: u32,
        mut lazy: Option<&mut dyn FnMut(f32, f32) -> u32>,
        stats: &mut BandStats,
    ) {
        let cols = usize::try_from(self.cols).unwrap_or(0);
        let lo = usize::try_from(setup.cols.0).unwrap_or(0);
        let mut payload = if lazy.is_some() { None } else { Some(id) };
        let mut o = usize::try_from(rows.start - self.row0).unwrap_or(0) * cols + lo;
        let (mut tested, mut written) = (i32x4::ZERO, i32x4::ZERO);
        for r in rows {
            let py = grid.coord(r);
            let row_depth = setup.inv_w.row(py);
            let (Some(depth), Some(ids)) = (
                self.depth.get_mut(o..o + 4 * G),
                self.id.get_mut(o..o + 4 * G),
            ) else {
                break;
            };
            let p = payload.unwrap_or(PENDING);
            let won = block.row(depth, ids, e.start, row_depth, p, &mut tested, &mut written);
            if payload.is_none() && won {
                if let Some(f) = lazy.as_mut() {
                    let v = f(grid.coord(i64::from(setup.cols.0)), py);
                    settle_pending(ids, v);
                    payload = Some(v);
                }
            }
            e.next_row();
            o += cols;
        }
        #[allow(clippy::cast_sign_loss)]
        {
            stats.tested += tested.to_array().iter().sum::<i32>() as u64;
            stats.written += written.to_array().iter().sum::<i32>() as u64;
        }
    }

    /// Makes the least depth of every tile from the depths held now
    /// ([`Band::is_behind`] reads them): eight lanes a row of a tile, one
    /// reduction a tile. Samples outside the touched rectangle are left
    /// out (no triangle reaches them); a tile with none is `+inf`.
    pub fn make_tiles(&mut self) {
        let width = usize::try_from(self.cols).unwrap_or(0);
        let per_row = width.div_ceil(TILE);
        let n_rows = usize::try_from(self.rows).unwrap_or(0);
        self.tile_least.clear();
        self.tile_least
            .resize(per_row * n_rows.div_ceil(TILE), f32::INFINITY);
        let t = self.touched;
        // Whole tiles over the touched columns: the samples of a tile
        // outside them are never drawn and hold whatever they hold, and a
        // least over more samples can only be smaller.
        let (k0, k1) = (
            t.cols.0.min(width) / TILE,
            t.cols.1.min(width).div_ceil(TILE),
        );
        let (a, b) = (k0 * TILE, (k1 * TILE).min(width));
        self.tile_lanes.clear();
        self.tile_lanes
            .resize(k1.saturating_sub(k0), f32x8::splat(f32::INFINITY));
        let rows = t.rows.0.min(n_rows)..t.rows.1.min(n_rows);
        for r in rows.clone() {
            let Some(row) = self.depth.get(r * width + a..r * width + b) else {
                break;
            };
            let mut chunks = row.chunks_exact(TILE);
            let mut lanes = self.tile_lanes.iter_mut();
            // The chunks first: `zip` then stops without taking the lane
            // of a partial last tile.
            for (c, lane) in (&mut chunks).zip(&mut lanes) {
                let v = f32x8::new([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]);
                *lane = lane.fast_min(v);
            }
            let rest = chunks.remainder();
            if let (Some(lane), false) = (lanes.next(), rest.is_empty()) {
                let mut v = [f32::INFINITY; TILE];
                v[..rest.len()].copy_from_slice(rest);
                *lane = lane.fast_min(f32x8::from(v));
            }
            if r % TILE == TILE - 1 || r + 1 == rows.end {
                let base = (r / TILE) * per_row + k0;
                for (least, lane) in self.tile_least[base..].iter_mut().zip(&mut self.tile_lanes) {
                    *least = lane.to_array().iter().fold(f32::INFINITY, |m, &d| m.min(d));
                    *lane = f32x8::splat(f32::INFINITY);
                }
            }
        }
        self.tiles_made = true;
    }

    /// Whether `setup` is behind what the band holds wherever it can
    /// cover a sample in this band, so that drawing it now or at any later
    /// point could store nothing: an upper bound on every depth it can
    /// compute in its bounds is below the nearest-so-far depth of each
    /// sample it covers (a tiny triangle's own samples, else every sample
    /// of the [`Band::make_tiles`] tiles its bounds touch, the tiles made
    /// the first time one is needed). Depths only grow as a frame is
    /// drawn, so a `true` stays true.
    ///
    /// The bound is [`Plane::bound_above`](super::plane::Plane::bound_above)
    /// over the bounds' corners, and for an [`Setup::on_edges`] triangle at
    /// least its vertices' largest `f32` depth, above every
    /// [`Setup::depth_on_edge`] (which is near the exact plane, not the
    /// rounded one: at subnormal depths the rounded gradients can put the
    /// plane's bound below a vertex's own value). A non-finite plane is
    /// never behind.
    pub fn is_behind(&mut self, grid: &Grid, setup: &Setup) -> bool {
        let rows = self.rows_of(setup);
        if rows.is_empty() {
            // It covers nothing in this band.
            return true;
        }
        let (c0, c1) = (i64::from(setup.cols.0), i64::from(setup.cols.1));
        let mut bound = setup.inv_w.bound_above(
            (grid.coord(c0), grid.coord(c1)),
            (grid.coord(rows.start), grid.coord(rows.end - 1)),
        );
        if let Some(z) = setup.edge_z {
            // Not `f64::max`, which would make a NaN bound a number.
            let top = f64::from(z[0].max(z[1]).max(z[2]));
            if top > bound {
                bound = top;
            }
        }
        if setup.cover != 0 {
            // A tiny triangle's own samples. `!(bound < d)`, not
            // `d <= bound`: a NaN bound is never behind.
            tiny_samples(setup, self.row0, self.cols, self.depth.len())
                .all(|(o, _, _)| bound < f64::from(self.depth[o]))
        } else {
            self.tiles_behind(bound, (c0, c1), rows)
        }
    }

    /// Whether the depth `bound` is below the least depth of every
    /// [`Band::make_tiles`] tile that holds a sample of columns `c0..=c1`
    /// of `rows` (made the first time they are needed): a least over more
    /// samples can only be smaller.
    fn tiles_behind(
        &mut self,
        bound: f64,
        (c0, c1): (i64, i64),
        rows: std::ops::Range<i64>,
    ) -> bool {
        let width = usize::try_from(self.cols).unwrap_or(0);
        let (Ok(lo), Ok(hi)) = (usize::try_from(c0), usize::try_from(c1)) else {
            return false;
        };
        if !self.tiles_made {
            self.make_tiles();
        }
        let per_row = width.div_ceil(TILE);
        let r0 = usize::try_from(rows.start - self.row0).unwrap_or(0) / TILE;
        let r1 = usize::try_from(rows.end - 1 - self.row0).unwrap_or(0) / TILE;
        let mut nearest = f32::INFINITY;
        for tr in r0..=r1 {
            let Some(tiles) = self
                .tile_least
                .get(tr * per_row + lo / TILE..=tr * per_row + hi / TILE)
            else {
                return false;
            };
            nearest = tiles.iter().fold(nearest, |m, &d| m.min(d));
        }
        // `!(bound < d)` is never behind for a NaN bound.
        bound < f64::from(nearest)
    }

    /// [`Band::is_behind`] for a triangle not yet set up: its
    /// [`Deferred::bound`] is below the depth of every sample of its
    /// bounds in this band (bounds of at most 32 samples in the band
    /// here, one by one), else below the least depths of the tiles its
    /// bounds touch. Each covered sample is one of those, so a `true`
    /// means drawing it now or later stores and ties nothing.
    pub fn deferred_behind(&mut self, d: &Deferred) -> bool {
        let rows = self.rows_in_band(d.rows);
        if rows.is_empty() {
            // It covers nothing in this band.
            return true;
        }
        let (c0, c1) = (i64::from(d.cols.0), i64::from(d.cols.1));
        let n = (c1 - c0 + 1) * (rows.end - rows.start);
        if n > DEFERRED_SAMPLES {
            return self.tiles_behind(d.bound, (c0, c1), rows);
        }
        let (Ok(lo), Ok(len), Ok(width)) = (
            usize::try_from(c0),
            usize::try_from(c1 - c0 + 1),
            usize::try_from(self.cols),
        ) else {
            return false;
        };
        let first = usize::try_from(rows.start - self.row0).unwrap_or(0);
        let count = usize::try_from(rows.end - rows.start).unwrap_or(0);
        // The least depth of the samples (a NaN depth, which no write
        // stores, is passed over: no triangle could replace it anyway).
        let mut least = f32::INFINITY;
        let mut lanes = f32x4::splat(f32::INFINITY);
        // Rows of at most four samples as four lanes (those past the
        // bounds +inf), where the band holds four samples from the row's
        // first.
        let keep = f32x4::from([0.0, 1.0, 2.0, 3.0]).simd_lt(f32x4::splat(len as f32));
        for r in first..first + count {
            let o = r * width + lo;
            if let (true, Some(four)) = (len <= 4, self.depth.get(o..o + 4)) {
                let row = f32x4::from([four[0], four[1], four[2], four[3]]);
                // `fast_min` is `minps`: a NaN lane (never stored) is
                // passed over as in the scalar loop below.
                lanes = keep.select(row, lanes).fast_min(lanes);
                continue;
            }
            let Some(row) = self.depth.get(o..o + len) else {
                return false;
            };
            for &z in row {
                least = if z < least { z } else { least };
            }
        }
        for z in lanes.to_array() {
            least = if z < least { z } else { least };
        }
        // `!(bound < d)` is never behind for a NaN bound.
        d.bound < f64::from(least)
    }

    /// Whether drawing `setup` in this band now would store a sample or
    /// tie a depth held: some sample it covers has a depth at least the
    /// one held (each depth as [`Band::draw`] computes it).
    pub fn would_show(&mut self, grid: &Grid, setup: &Setup) -> bool {
        // The quick proof first: behind everything it could cover.
        if self.is_behind(grid, setup) {
            return false;
        }
        let plane = setup.inv_w;
        let edges = setup.edges();
        let reaches = |o: usize, c: i64, r: i64, row: f32| {
            self.depth.get(o).is_some_and(|&d| {
                setup.depth_at(&edges, c, r, plane.at_row(row, grid.coord(c))) >= d
            })
        };
        if setup.cover != 0 {
            return tiny_samples(setup, self.row0, self.cols, self.depth.len())
                .any(|(o, c, r)| reaches(o, c, r, plane.row(grid.coord(r))));
        }
        let width = usize::try_from(self.cols).unwrap_or(0);
        self.rows_of(setup).any(|r| {
            let Some((lo, hi)) = setup.span_with(&edges, r) else {
                return false;
            };
            let row = plane.row(grid.coord(r));
            let base = usize::try_from(r - self.row0).unwrap_or(0) * width;
            (lo..=hi).any(|c| reaches(base + usize::try_from(c).unwrap_or(0), c, r, row))
        })
    }

    /// Draws `setup` in this band as [`Band::draw`] would (the same
    /// samples, depths and payloads: exact spans, each sample's depth by
    /// [`Plane::at_row`](super::plane::Plane::at_row), or on an edge by
    /// [`Setup::depth_at`]), one sample at a time; returns whether some covered sample's depth equalled the
    /// depth held, a tie that the draw order decides.
    pub fn draw_checking_ties(
        &mut self,
        grid: &Grid,
        setup: &Setup,
        id: u32,
        mut lazy: Option<&mut dyn FnMut(f32, f32) -> u32>,
        stats: &mut BandStats,
    ) -> bool {
        let edges = setup.edges();
        let plane = setup.inv_w;
        let width = usize::try_from(self.cols).unwrap_or(0);
        let mut payload = if lazy.is_some() { None } else { Some(id) };
        let mut tie = false;
        for r in self.rows_of(setup) {
            let Some((lo, hi)) = setup.span_with(&edges, r) else {
                continue;
            };
            let py = grid.coord(r);
            let row_depth = plane.row(py);
            let base = usize::try_from(r - self.row0).unwrap_or(0) * width;
            for c in lo..=hi {
                let px = grid.coord(c);
                let z = setup.depth_at(&edges, c, r, plane.at_row(row_depth, px));
                let o = base + usize::try_from(c).unwrap_or(0);
                let (Some(d), Some(i)) = (self.depth.get_mut(o), self.id.get_mut(o)) else {
                    continue;
                };
                stats.tested += 1;
                if z > *d {
                    *d = z;
                    *i = payload_at(&mut payload, &mut lazy, id, px, py);
                    stats.written += 1;
                } else if z == *d {
                    tie = true;
                }
            }
        }
        tie
    }

    /// Writes the band's packed colours (the direct flat path: bytes `R,
    /// G, B, 0` in memory order) to `rgb` as bytes: four pixels at a time
    /// as one 8-byte and one 4-byte store (their 12 bytes put together by
    /// shifts), the rest one by one. The same bytes as
    /// its plain twin in the tests.
    pub fn unpack_colours(&self, rgb: &mut [u8], background: [u8; 3]) {
        let width = usize::try_from(self.cols).unwrap_or(0);
        let rows = usize::try_from(self.rows).unwrap_or(0);
        let t = self.touched;
        if t == Touched::all(self.cols, self.rows) {
            self.unpack_run(&self.id, rgb);
            return;
        }
        // Outside the touched rectangle every sample is the background.
        for (r, out) in rgb.chunks_exact_mut(3 * width).take(rows).enumerate() {
            if !t.has_row(r) {
                fill_pixels(out, background);
                continue;
            }
            fill_pixels(&mut out[..3 * t.cols.0], background);
            fill_pixels(&mut out[3 * t.cols.1..], background);
            let ids = &self.id[r * width + t.cols.0..r * width + t.cols.1];
            self.unpack_run(ids, &mut out[3 * t.cols.0..3 * t.cols.1]);
        }
    }

    /// [`Band::unpack_colours`] of the samples `ids`, to `rgb`.
    fn unpack_run(&self, ids: &[u32], rgb: &mut [u8]) {
        let n = ids.len().min(rgb.len() / 3);
        let (ids, out) = (&ids[..n], &mut rgb[..3 * n]);
        // Four pixels a shuffle on AVX2 CPUs (when asked for), as far as
        // the last store fits; the rest below.
        let done = if self.wide8 {
            super::wide8::unpack_colours(ids, out).unwrap_or(0)
        } else {
            0
        };
        let (ids, out) = (&ids[done..], &mut out[3 * done..]);
        let mut quads = ids.chunks_exact(4);
        let mut outs = out.chunks_exact_mut(12);
        for (q, o) in (&mut quads).zip(&mut outs) {
            let px = |k: usize| u64::from(q[k] & 0x00ff_ffff);
            let (a, b, c, d) = (px(0), px(1), px(2), px(3));
            let lo = a | (b << 24) | (c << 48);
            #[allow(clippy::cast_possible_truncation)]
            let hi = ((c >> 16) | (d << 8)) as u32;
            o[..8].copy_from_slice(&lo.to_le_bytes());
            o[8..].copy_from_slice(&hi.to_le_bytes());
        }
        for (&v, o) in quads
            .remainder()
            .iter()
            .zip(outs.into_remainder().chunks_exact_mut(3))
        {
            let [r, g, b, _] = v.to_le_bytes();
            o.copy_from_slice(&[r, g, b]);
        }
    }

    /// Shades the winning sample of every position (or takes the colour
    /// already shaded) and averages each pixel's samples into 8-bit RGB,
    /// writing `rgb` (the band's pixel rows, 3 bytes a pixel).
    pub fn resolve<S: Shader>(
        &self,
        grid: &Grid,
        shader: &S,
        background: Vec3,
        rgb: &mut [u8],
        shaded: &mut u64,
    ) {
        let s = i64::from(grid.samples);
        let width = self.cols / s;
        let pixel_rows = self.rows / s;
        let count = u32::try_from(s * s).unwrap_or(1);
        let immediate = !self.color.is_empty();
        let bg = [
            to_u8(clamp01(background).x),
            to_u8(clamp01(background).y),
            to_u8(clamp01(background).z),
        ];
        if s == 1 && !immediate {
            // One sample a pixel: each row is filled with the background,
            // then each run of samples won by one surface is shaded to
            // bytes at once; a constant-colour surface reuses its bytes
            // (also across a gap, until another surface is shaded).
            let cols = usize::try_from(self.cols).unwrap_or(0);
            if cols == 0 {
                return;
            }
            let rows = usize::try_from(self.rows).unwrap_or(0);
            let mut last = (NONE, bg);
            for (r, (ids, out)) in self
                .id
                .chunks_exact(cols)
                .zip(rgb.chunks_exact_mut(cols * 3))
                .take(rows)
                .enumerate()
            {
                #[allow(clippy::cast_possible_wrap)]
                let py = grid.coord(self.row0 + r as i64);
                fill_pixels(out, bg);
                // Outside the touched rectangle, nothing was drawn.
                let t = self.touched;
                if !t.has_row(r) {
                    continue;
                }
                let ids = &ids[..t.cols.1];
                let cols = t.cols.1;
                let mut from = t.cols.0;
                let mut runs = [Run::default(); RUNS];
                let mut n_runs = 0;
                while let Some(k) = next_won(ids, from) {
                    let id = ids[k];
                    let end = ids[k + 1..]
                        .iter()
                        .position(|&i| i != id)
                        .map_or(cols, |e| k + 1 + e);
                    let run = &mut out[3 * k..3 * end];
                    #[allow(clippy::cast_possible_wrap)]
                    let c = k as i64;
                    if id == last.0 {
                        fill_pixels(run, last.1);
                    } else if shader.constant_for(id) {
                        *shaded += 1;
                        let b = shader.shade_u8(id, grid.coord(c), py);
                        fill_pixels(run, b);
                        last = (id, b);
                    } else {
                        *shaded += (end - k) as u64;
                        #[allow(clippy::cast_possible_truncation)]
                        let r = Run {
                            id,
                            start: k as u32,
                            end: end as u32,
                        };
                        runs[n_runs] = r;
                        n_runs += 1;
                        if n_runs == RUNS {
                            shader.shade_runs_u8(grid, py, &runs, out);
                            n_runs = 0;
                        }
                        last = (NONE, bg);
                    }
                    from = end;
                }
                shader.shade_runs_u8(grid, py, &runs[..n_runs], out);
            }
            return;
        }
        for pj in 0..pixel_rows {
            for pi in 0..width {
                let mut sum = DVec3::ZERO;
                for b in 0..s {
                    let r = pj * s + b;
                    for a in 0..s {
                        let c = pi * s + a;
                        let idx = usize::try_from(r * self.cols + c).unwrap_or(0);
                        let drawn = self.touched.contains(
                            usize::try_from(r).unwrap_or(0),
                            usize::try_from(c).unwrap_or(0),
                        );
                        let id = if drawn { self.id[idx] } else { NONE };
                        let colour = if id == NONE {
                            background
                        } else if immediate {
                            self.color[idx]
                        } else {
                            *shaded += 1;
                            shader.shade(id, grid.coord(c), grid.coord(self.row0 + r))
                        };
                        sum += clamp01(colour).as_dvec3();
                    }
                }
                let mean = box_mean(sum, count);
                let o = usize::try_from((pj * width + pi) * 3).unwrap_or(0);
                rgb[o] = to_u8(mean.x);
                rgb[o + 1] = to_u8(mean.y);
                rgb[o + 2] = to_u8(mean.z);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::raster::fixed::SubPx;
    use crate::raster::{setup, ScreenVertex};

    struct NoShade;
    impl Shader for NoShade {
        fn shade(&self, _id: u32, _px: f32, _py: f32) -> Vec3 {
            Vec3::ZERO
        }
    }

    /// Small triangles by blocks and by the generic bounds scan give the
    /// same depth, winners and counts as exact spans, including at the
    /// grid's right edge and for slivers.
    #[test]
    fn wide_fill_fills_every_element() {
        for n in 0..40 {
            let mut v: Vec<u32> = (0..n).collect();
            fill_wide(&mut v, 7);
            assert_eq!(v, vec![7; n as usize]);
        }
        // A band kept from a larger frame is cleared over its new length.
        let mut b = Band::default();
        b.reset(0, 3, 5, false, 9);
        b.depth[14] = 1.0;
        b.reset(0, 2, 5, false, 4);
        assert_eq!((b.depth.len(), b.id.len()), (10, 10));
        assert!(b.depth.iter().all(|&d| d == 0.0) && b.id.iter().all(|&i| i == 4));
        b.reset(0, 4, 5, true, 1);
        assert_eq!((b.depth.len(), b.color.len()), (20, 20));
        assert!(b.id.iter().all(|&i| i == 1) && b.color.iter().all(|&c| c == Vec3::ZERO));
    }

    /// The eight-lane depth loop (where the CPU has AVX2) gives the
    /// four-lane loop's depths, winners and counts bit for bit: random
    /// rows of every length to 40 at random columns, over stored depths
    /// that include equal values, both zeros, infinities and NaN.
    #[test]
    fn eight_lane_span_equals_four_lane_twin() {
        let mut seed = 12345u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 33) as u32
        };
        let specials = [0.0f32, -0.0, f32::INFINITY, f32::NAN, 0.25, 1e-30];
        let mut lanes8 = 0;
        for case in 0..4000 {
            let len = case % 41;
            let c_lo = (rnd() % 5000) as i32 - 100;
            let inv_s = [1.0f32, 0.5, 1.0 / 3.0][case % 3];
            let a = (rnd() as f32 / u32::MAX as f32 - 0.5) * 1e-3;
            let x0 = rnd() as f32 / 7.0;
            let rd = rnd() as f32 / u32::MAX as f32;
            let depth: Vec<f32> = (0..len)
                .map(|k| match rnd() % 4 {
                    0 => specials[(rnd() % 6) as usize],
                    // Equal to the span's own depth there.
                    1 => rd + a * (((c_lo + k as i32) as f32 + 0.5) * inv_s - x0),
                    _ => rnd() as f32 / u32::MAX as f32,
                })
                .collect();
            let ids: Vec<u32> = (0..len).map(|_| rnd()).collect();
            let (mut d4, mut i4) = (depth.clone(), ids.clone());
            let (mut d8, mut i8) = (depth.clone(), ids.clone());
            let row = RowDepth {
                c_lo,
                inv_samples: inv_s,
                row_depth: rd,
                plane_a: a,
                plane_x0: x0,
                payload: 77,
            };
            let n4 = row_span(&mut d4, &mut i4, row);
            let n8 = row_span_any(true, &mut d8, &mut i8, row);
            let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&d4), bits(&d8), "case {case}");
            assert_eq!(i4, i8, "case {case}");
            assert_eq!(
                (n4.tested, n4.written),
                (n8.tested, n8.written),
                "case {case}"
            );
            if len >= 8 {
                lanes8 += usize::from(super::super::wide8::available());
            }
        }
        // Where the CPU has AVX2, the eight-lane loop did run.
        assert_eq!(lanes8 > 0, super::super::wide8::available());
    }

    /// The eight-lane small-triangle row loop gives the scalar loop's
    /// depths, winners and counts bit for bit: random edge values around
    /// zero (inside, outside and on edges), steps of both signs, stored
    /// depths with equal values, zeros of both signs, infinities and NaN.
    #[test]
    fn eight_lane_small_row_equals_scalar_twin() {
        let mut seed = 777u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 33) as u32
        };
        let specials = [
            0.0f32,
            -0.0,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            0.5,
        ];
        let mut wide_runs = 0;
        for case in 0..4000 {
            let len = case % 45;
            let c_lo = (rnd() % 3000) as i32;
            let inv_s = [1.0f32, 0.5, 0.25][case % 3];
            let a = (rnd() as f32 / u32::MAX as f32 - 0.5) * 1e-2;
            let x0 = rnd() as f32 / 11.0;
            let rd = rnd() as f32 / u32::MAX as f32;
            let e = [0; 3].map(|_| (rnd() % 3000) as i32 - 300);
            let step = [0; 3].map(|_| (rnd() % 200) as i32 - 100);
            let depth: Vec<f32> = (0..len)
                .map(|k| match rnd() % 4 {
                    0 => specials[(rnd() % 6) as usize],
                    1 => rd + a * (((c_lo + k as i32) as f32 + 0.5) * inv_s - x0),
                    _ => rnd() as f32 / u32::MAX as f32,
                })
                .collect();
            let ids: Vec<u32> = (0..len).map(|_| rnd()).collect();
            let (mut d1, mut i1) = (depth.clone(), ids.clone());
            let (mut d8, mut i8) = (depth.clone(), ids.clone());
            let row = RowDepth {
                c_lo,
                inv_samples: inv_s,
                row_depth: rd,
                plane_a: a,
                plane_x0: x0,
                payload: 5,
            };
            let n1 = row_small(&mut d1, &mut i1, e, step, row);
            let n8 = row_small_any(true, &mut d8, &mut i8, e, step, row);
            let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&d1), bits(&d8), "case {case}");
            assert_eq!(i1, i8, "case {case}");
            assert_eq!(
                (n1.tested, n1.written),
                (n8.tested, n8.written),
                "case {case}"
            );
            wide_runs += usize::from(len >= 8 && n1.tested > 0);
        }
        assert!(wide_runs > 1000, "{wide_runs}");
    }

    /// The plain twin of [`Band::unpack_colours`]: each pixel's 3 bytes.
    fn unpack_colours_plain(band: &Band, rgb: &mut [u8]) {
        for (&v, o) in band.id.iter().zip(rgb.chunks_exact_mut(3)) {
            o.copy_from_slice(&v.to_le_bytes()[..3]);
        }
    }

    /// Unpacking four pixels at a time gives the plain twin's bytes for
    /// every length (with and without a remainder, and an output shorter
    /// or longer than the band), whatever the ids' top bytes hold.
    #[test]
    fn unpack_colours_equals_plain_twin() {
        let mut seed = 7u32;
        for n in (0..40usize).chain([1920, 1921, 1923]) {
            let mut b = Band::default();
            b.reset(0, 1, n as i64, false, 0);
            for v in &mut b.id {
                seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                *v = seed;
            }
            for out_len in [3 * n, 3 * n + 2, 3 * n.saturating_sub(2) + 1] {
                for wide8 in [false, true] {
                    b.wide8 = wide8;
                    let (mut fast, mut plain) = (vec![0xAAu8; out_len], vec![0xAAu8; out_len]);
                    b.unpack_colours(&mut fast, [0, 0, 0]);
                    unpack_colours_plain(&b, &mut plain);
                    assert_eq!(
                        fast, plain,
                        "{n} pixels into {out_len} bytes, wide8 {wide8}"
                    );
                }
            }
        }
    }

    #[test]
    fn touched_rectangle_clips_to_the_band_and_the_rest_is_background() {
        // Inclusive grid bounds to a band-relative half-open rectangle.
        let t = Touched::clipped((-3, 4), (10, 12), 8, 4, 6);
        assert_eq!(
            t,
            Touched {
                cols: (0, 5),
                rows: (2, 4)
            }
        );
        let empty = Touched::clipped((i64::MAX, i64::MIN), (i64::MAX, i64::MIN), 0, 4, 6);
        assert!(!(0..4).any(|r| empty.has_row(r)));
        assert_eq!(Touched::clipped((2, 1), (0, 9), 0, 4, 6).cols.0, 2);
        // A band whose samples hold stale colours: only the rectangle is
        // cleared, and everything outside it unpacks as the background.
        let bg = [7, 8, 9];
        let packed = u32::from_le_bytes([7, 8, 9, 0]);
        let mut b = Band::default();
        b.reset(0, 4, 6, false, u32::from_le_bytes([1, 2, 3, 0]));
        let t = Touched {
            cols: (1, 3),
            rows: (1, 2),
        };
        b.reset_touched(0, 4, 6, false, packed, t);
        b.id[6 + 2] = u32::from_le_bytes([50, 60, 70, 0]);
        let mut rgb = vec![0u8; 4 * 6 * 3];
        b.unpack_colours(&mut rgb, bg);
        for (k, px) in rgb.chunks_exact(3).enumerate() {
            let want: &[u8] = if k == 8 { &[50, 60, 70] } else { &bg };
            assert_eq!(px, want, "pixel {k}");
        }
        // Immediate shading clears every sample.
        b.reset_touched(0, 4, 6, true, packed, t);
        assert!(b.id.iter().all(|&i| i == packed));
    }

    /// Uniform numbers in `[0, scale)` from a fixed seed (a 64-bit LCG).
    fn uniform(mut seed: u64) -> impl FnMut(f64) -> f64 {
        move |scale: f64| {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) * scale
        }
    }

    #[test]
    fn small_triangle_paths_equal_spans() {
        let mut rnd = uniform(99);
        for samples in [1u32, 2] {
            let grid = Grid::new(40, 24, samples);
            for n in 0..3000 {
                let size = [0.8, 3.0, 6.0, 12.0, 40.0][n % 5];
                let (cx, cy) = (rnd(44.0) - 2.0, rnd(28.0) - 2.0);
                let mut tris = Vec::new();
                for t in 0..4 {
                    let v = [0; 3].map(|_| ScreenVertex {
                        x: SubPx::snap(cx + rnd(size)),
                        y: SubPx::snap(cy + rnd(size)),
                        inv_w: 0.1 + rnd(1.0),
                    });
                    if let Some(s) = setup(&v, &grid, t) {
                        tris.push(s);
                    }
                }
                let mut bands = [Coverage::Auto, Coverage::Spans].map(|cov| {
                    let mut b = Band::default();
                    b.reset(0, grid.rows, grid.cols, false, NONE);
                    let mut st = BandStats::default();
                    for (i, s) in tris.iter().enumerate() {
                        b.draw::<NoShade>(&grid, s, i as u32, None, None, cov, &mut st);
                    }
                    (b, st)
                });
                let (spans, auto) = (bands[1].clone(), &mut bands[0]);
                assert_eq!(auto.0.id, spans.0.id, "winners, case {n}");
                assert_eq!(auto.0.depth, spans.0.depth, "depth, case {n}");
                assert_eq!(auto.1, spans.1, "counts, case {n}");
            }
        }
    }

    /// `make_tiles` gives each tile the least depth of its touched samples
    /// (`+inf` where it has none), for bands whose width and height are not
    /// whole tiles and touched rectangles that cut tiles.
    #[test]
    fn tiles_hold_the_least_depth_of_their_touched_samples() {
        let mut rnd = uniform(3);
        for case in 0..300 {
            let (cols, rows) = (1 + (rnd(40.0) as i64), 1 + (rnd(20.0) as i64));
            let mut band = Band::default();
            band.reset(0, rows, cols, false, NONE);
            for d in &mut band.depth {
                *d = rnd(1.0) as f32;
            }
            let (w, h) = (cols as usize, rows as usize);
            let c0 = rnd(w as f64) as usize;
            let c1 = c0 + 1 + rnd((w - c0) as f64) as usize;
            let r0 = rnd(h as f64) as usize;
            let r1 = r0 + 1 + rnd((h - r0) as f64) as usize;
            band.touched = Touched {
                cols: (c0, c1.min(w)),
                rows: (r0, r1.min(h)),
            };
            band.make_tiles();
            let per_row = w.div_ceil(TILE);
            for (t, &least) in band.tile_least.iter().enumerate() {
                let (tr, tc) = (t / per_row, t % per_row);
                let mut want = f32::INFINITY;
                for r in (tr * TILE..(tr + 1) * TILE).filter(|r| (r0..r1.min(h)).contains(r)) {
                    for c in (tc * TILE..((tc + 1) * TILE).min(w))
                        .filter(|c| (c0..c1.min(w)).contains(c))
                    {
                        want = want.min(band.depth[r * w + c]);
                    }
                }
                // Whole tiles over the touched columns may take untouched
                // samples too: never more than the touched ones' least.
                assert!(least <= want, "case {case}, tile {t}: {least} > {want}");
                if want == f32::INFINITY {
                    continue;
                }
                let mut all = f32::INFINITY;
                for r in (tr * TILE..(tr + 1) * TILE).filter(|r| (r0..r1.min(h)).contains(r)) {
                    for c in tc * TILE..((tc + 1) * TILE).min(w) {
                        all = all.min(band.depth[r * w + c]);
                    }
                }
                assert_eq!(least, all, "case {case}, tile {t}");
            }
        }
    }

    /// [`Deferred::bound`] is above every depth a draw stores for the
    /// triangle (every coverage path, on an empty band), slivers and steep
    /// depths included, and not far above where the depth is smooth; and
    /// [`Deferred::setup`] is the eager setup, bit for bit.
    #[test]
    fn a_deferred_bound_is_above_every_depth_drawn() {
        use crate::raster::{defer, signed_area2};
        let mut rnd = uniform(31);
        let (mut checked, mut tight, mut slivers, mut extreme) = (0, 0, 0, 0);
        let mut supersampled = 0;
        for n in 0..8000 {
            // One sample a pixel, and 2, 4 and 16 a side (sample centres
            // between pixel centres, exact in f32 as with one).
            let samples = [1, 1, 2, 4, 1, 16, 2, 1][n % 8];
            let grid = Grid::new(61, 37, samples);
            // The sample centre at or before `x` (pixels).
            let centre = |x: f64| {
                let s = f64::from(samples);
                ((x * s).floor() + 0.5) / s
            };
            let size = [1.5, 4.0, 12.0, 60.0][n % 4];
            let (cx, cy) = (rnd(56.0) + 2.0, rnd(32.0) + 2.0);
            let mut p = [0; 3].map(|_| (cx + rnd(size), cy + rnd(size)));
            if n % 2 == 0 {
                // A long sliver: the third vertex a hair off the first
                // edge.
                p[1] = (p[0].0 + rnd(40.0) - 20.0, p[0].1 + rnd(30.0) - 15.0);
                let t = rnd(1.0);
                let off = [1e-2, 1e-3, 4.0 / 256.0, 1.0 / 256.0][n / 2 % 4];
                p[2] = (
                    p[0].0 + t * (p[1].0 - p[0].0) + off,
                    p[0].1 + t * (p[1].1 - p[0].1) - off,
                );
            }
            if n % 7 == 3 {
                // A long edge through sample centres, both ends at the
                // nearest depth, and the far apex a hair off it: the
                // gradient across is huge and its terms cancel along the
                // edge, where the plane is at its largest.
                let (x0, y0) = (centre(rnd(20.0)), centre(rnd(10.0)));
                let k = [4.0, 8.0, 12.0][n % 3];
                let hair = [1.0, 2.0, 5.0][n / 3 % 3] / 256.0;
                p = [
                    (x0, y0),
                    (x0 + 4.0 * k, y0 + k),
                    (x0 + 2.0 * k + hair, y0 + k / 2.0 - hair),
                ];
            } else if n % 3 == 1 {
                // Vertices at sample centres: a sample where the plane
                // takes a vertex's value, rounded to f32.
                p = p.map(|(x, y)| (centre(x), centre(y)));
            }
            // Depths from flat to steep (w from 0.01 to 100).
            let (near, depth) = [(0.5, 0.01), (0.01, 10.0), (0.3, 0.3), (1e-4, 1e-5)][n / 4 % 4];
            let mut v = p.map(|(x, y)| ScreenVertex {
                x: SubPx::snap(x.clamp(0.0, 61.0)),
                y: SubPx::snap(y.clamp(0.0, 37.0)),
                inv_w: near + rnd(depth),
            });
            if n % 7 == 3 {
                v[1].inv_w = v[0].inv_w;
                v[2].inv_w = v[0].inv_w * 0.01;
            }
            // Every fifth at a depth scale where f32 is subnormal or near
            // its largest value (an eye 1e-38 from the surface, or 1e38
            // away).
            let scale = [1.0, 1e-40, 3e-39, 1e37, 1.5e38][n % 5];
            for t in &mut v {
                t.inv_w *= scale;
            }
            let Some(kept) = defer(
                &v,
                signed_area2(v.map(|t| t.x.0), v.map(|t| t.y.0)),
                &grid,
                5,
            ) else {
                assert!(
                    setup(&v, &grid, 5).is_none(),
                    "case {n}: deferred rejected it"
                );
                continue;
            };
            assert_eq!(kept.setup(&grid), setup(&v, &grid, 5), "case {n}");
            let Some(s) = kept.setup(&grid) else {
                continue;
            };
            assert!(
                kept.bound.is_finite() || scale > 1.0,
                "case {n}: on screen, {samples} samples"
            );
            for coverage in [Coverage::Auto, Coverage::Spans] {
                let mut band = Band::default();
                band.reset(0, grid.rows, grid.cols, false, NONE);
                let mut st = BandStats::default();
                band.draw::<NoShade>(&grid, &s, 1, None, None, coverage, &mut st);
                let most = band
                    .id
                    .iter()
                    .zip(&band.depth)
                    .filter(|(&i, _)| i == 1)
                    .map(|(_, &z)| f64::from(z))
                    .fold(f64::NEG_INFINITY, f64::max);
                if most == f64::NEG_INFINITY {
                    continue;
                }
                assert!(
                    most <= kept.bound,
                    "case {n} ({samples} samples): {most} above {}",
                    kept.bound
                );
                checked += 1;
                supersampled += usize::from(samples > 1);
                let top = v.iter().map(|t| t.inv_w).fold(0.0, f64::max);
                tight += usize::from(kept.bound - top < 1e-4 * top);
                extreme += usize::from(scale != 1.0 && kept.bound.is_finite());
                slivers += usize::from(n % 2 == 0);
            }
        }
        assert!(
            checked > 5000
                && tight > 500
                && slivers > 1000
                && extreme > 2000
                && supersampled > 2000,
            "{checked} {tight} {slivers} {extreme} {supersampled}"
        );
    }

    /// [`Band::deferred_behind`] is sound (a triangle it calls behind
    /// stores and ties nothing when drawn, in a band that cuts it too) and
    /// not vacuous.
    #[test]
    fn deferred_triangles_proven_behind_store_and_tie_nothing() {
        use crate::raster::{defer, signed_area2};
        let mut rnd = uniform(8);
        let grid = Grid::new(43, 24, 1);
        let (mut behind, mut drawn, mut ties) = (0, 0, 0);
        for n in 0..6000 {
            let mut tri = |size: f64, near: f64, depth: f64| {
                let (cx, cy) = (rnd(40.0), rnd(22.0));
                [0; 3].map(|_| ScreenVertex {
                    x: SubPx::snap((cx + rnd(size)).min(43.0)),
                    y: SubPx::snap((cy + rnd(size)).min(24.0)),
                    inv_w: near + rnd(depth),
                })
            };
            let mut band = Band::default();
            band.reset(5, 11, grid.cols, false, NONE);
            let mut st = BandStats::default();
            let fronts: Vec<_> = (0..8)
                .map(|_| tri([3.0, 12.0, 40.0][n % 3], 0.5, 0.5))
                .collect();
            for (i, f) in fronts.iter().enumerate() {
                if let Some(f) = setup(f, &grid, 0) {
                    band.draw::<NoShade>(&grid, &f, i as u32, None, None, Coverage::Auto, &mut st);
                }
            }
            // Behind everything, a wall at depth 0.25 over the whole grid.
            let wall = |x: f64, y: f64| ScreenVertex {
                x: SubPx::snap(x),
                y: SubPx::snap(y),
                inv_w: 0.25,
            };
            for w in [
                [wall(0.0, 0.0), wall(43.0, 0.0), wall(0.0, 24.0)],
                [wall(43.0, 0.0), wall(43.0, 24.0), wall(0.0, 24.0)],
            ] {
                if let Some(w) = setup(&w, &grid, 0) {
                    band.draw::<NoShade>(&grid, &w, 50, None, None, Coverage::Auto, &mut st);
                }
            }
            // Every third candidate is a front pushed back by a hair, and
            // every third a triangle a hair behind the wall (at 2^-20 to
            // 2^-29 of its depth: as an f32, on it from 2^-25).
            let v = match fronts.last() {
                _ if n % 3 == 1 => {
                    let k = 20 + (n / 3 % 10) as i32;
                    tri([0.8, 2.5, 6.0, 20.0][n % 4], 0.0, 0.0).map(|p| ScreenVertex {
                        inv_w: 0.25 * (1.0 - 2f64.powi(-k)),
                        ..p
                    })
                }
                Some(f) if n % 3 == 0 => {
                    let k = 12 + (n / 3 % 19) as i32;
                    f.map(|p| ScreenVertex {
                        inv_w: p.inv_w * (1.0 - 2f64.powi(-k)),
                        ..p
                    })
                }
                _ => tri([0.8, 2.5, 6.0, 20.0][n % 4], 0.05, 0.75),
            };
            let Some(kept) = defer(
                &v,
                signed_area2(v.map(|t| t.x.0), v.map(|t| t.y.0)),
                &grid,
                99,
            ) else {
                continue;
            };
            let proven = band.deferred_behind(&kept);
            let Some(t) = kept.setup(&grid) else {
                continue;
            };
            let mut plain = band.clone();
            let tie = plain.draw_checking_ties(&grid, &t, 99, None, &mut BandStats::default());
            if proven {
                behind += 1;
                assert!(!tie, "case {n}: behind, yet tied");
                assert_eq!(plain.depth, band.depth, "case {n}: behind, yet stored");
            } else {
                drawn += 1;
                ties += usize::from(tie);
            }
        }
        assert!(
            behind > 1000 && drawn > 1000 && ties > 200,
            "{behind} behind, {drawn} drawn, {ties} ties"
        );
    }

    /// [`Band::is_behind`] is sound (a triangle it calls behind stores
    /// nothing when drawn, in a band that cuts it too), not vacuous (it
    /// says yes for many), and [`Band::draw_checking_ties`] draws exactly
    /// what [`Band::draw`] does, reporting the ties of a triangle drawn
    /// twice.
    #[test]
    fn behind_triangles_store_nothing_and_checked_draws_equal_draws() {
        let mut rnd = uniform(7);
        let (mut behind, mut drawn, mut ties, mut shown) = (0, 0, 0, 0);
        for samples in [1u32, 2] {
            // 43 columns: the last tile of a row is partial.
            let grid = Grid::new(43, 24, samples);
            let s = i64::from(samples);
            for n in 0..4000 {
                let mut tri = |size: f64, near: f64, depth: f64, tag: u32| {
                    let (cx, cy) = (rnd(44.0) - 2.0, rnd(28.0) - 2.0);
                    let v = [0; 3].map(|_| ScreenVertex {
                        x: SubPx::snap(cx + rnd(size)),
                        y: SubPx::snap(cy + rnd(size)),
                        inv_w: near + rnd(depth),
                    });
                    setup(&v, &grid, tag).map(|s| (s, v))
                };
                let mut band = Band::default();
                // Rows 5..16 (in pixels) of the grid: triangles cross its
                // top and bottom.
                band.reset(5 * s, 11 * s, grid.cols, false, NONE);
                let mut st = BandStats::default();
                let (fronts, verts): (Vec<Setup>, Vec<_>) = (0..6)
                    .filter_map(|t| tri([3.0, 12.0, 40.0][n % 3], 0.5, 0.5, t))
                    .unzip();
                for (i, f) in fronts.iter().enumerate() {
                    band.draw::<NoShade>(&grid, f, i as u32, None, None, Coverage::Auto, &mut st);
                }
                let size = [0.8, 2.5, 6.0, 20.0][n % 4];
                // Every third candidate is the last front pushed back by a
                // hair (2^-12 to 2^-30 of its depth): the bound's margin.
                let nudged = verts.last().filter(|_| n % 3 == 0).and_then(|v| {
                    let k = 12 + (n / 3 % 19) as i32;
                    let v = v.map(|p| ScreenVertex {
                        inv_w: p.inv_w * (1.0 - 2f64.powi(-k)),
                        ..p
                    });
                    setup(&v, &grid, 99)
                });
                let Some(t) = nudged.or_else(|| tri(size, 0.05, 0.75, 99).map(|t| t.0)) else {
                    continue;
                };
                let mut plain = band.clone();
                let mut pst = BandStats::default();
                plain.draw::<NoShade>(&grid, &t, 99, None, None, Coverage::Auto, &mut pst);
                if band.is_behind(&grid, &t) {
                    behind += 1;
                    assert_eq!(plain.depth, band.depth, "case {n}: behind, yet stored");
                    assert_eq!(plain.id, band.id, "case {n}");
                } else {
                    drawn += 1;
                }
                let mut checked = band.clone();
                let mut cst = BandStats::default();
                let tie = checked.draw_checking_ties(&grid, &t, 99, None, &mut cst);
                let shows = band.would_show(&grid, &t);
                assert_eq!(shows, tie || cst.written > 0, "case {n}: would show");
                shown += usize::from(shows);
                assert_eq!(checked.depth, plain.depth, "case {n}: depths");
                assert_eq!(checked.id, plain.id, "case {n}: winners");
                assert_eq!(
                    (cst.tested, cst.written),
                    (pst.tested, pst.written),
                    "case {n}"
                );
                // The first front drawn again ties where it still holds a
                // sample (id 0), and there it is not behind.
                if let Some(f) = fronts.first() {
                    let mut again = band.clone();
                    let mut ast = BandStats::default();
                    let tie = again.draw_checking_ties(&grid, f, 0, None, &mut ast);
                    let holds = band.id.contains(&0);
                    assert!(tie || !holds, "case {n}: a front drawn twice");
                    assert_eq!(ast.written, 0, "case {n}");
                    assert!(!holds || !band.is_behind(&grid, f), "case {n}");
                    ties += usize::from(tie);
                }
                let _ = tie;
            }
        }
        assert!(
            behind > 500 && drawn > 500 && ties > 500 && shown > 500,
            "{behind} behind, {drawn} drawn, {ties} ties, {shown} shown"
        );
    }

    /// Two triangles that share an edge and lie on the same side of it (a
    /// fold): at a sample exactly on that edge (a top or left edge of both,
    /// so both cover it) their exact depths are equal, and every draw path
    /// gives both the same bits there ([`Setup::depth_on_edge`]), so the
    /// first drawn keeps it (SCENE.md "Coverage and depth"). Random folds,
    /// tiny to large (apexes up to 40 pixels off screen), whose shared edge
    /// runs through sample centres, at 1 to 4, 8 and 16 samples a pixel; and the test that finds such triangles
    /// ([`Setup::on_edges`]) against every covered sample of random ones.
    #[test]
    fn a_fold_ties_exactly_on_its_shared_edge_in_every_draw_path() {
        let mut rnd = uniform(4242);
        let (mut on_edge, mut folds, mut sizes) = (0usize, 0usize, [0usize; 3]);
        for n in 0..3600 {
            let s = [1u32, 2, 3, 4, 8, 16][n % 6];
            let sf = f64::from(s);
            // A smaller frame at 8 and 16 samples, where the apexes of the
            // larger folds lie off screen (planes anchored there).
            let (w, h) = if s > 4 { (16.0, 10.0) } else { (64.0, 40.0) };
            #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
            let grid = Grid::new(w as u32, h as u32, s);
            let size = [1.5, 6.0, 30.0][n / 6 % 3];
            // A and B at sample centres, B a whole number of samples from A.
            let centre = |v: f64| ((v * sf).floor() + 0.5) / sf;
            let a = (centre(2.0 + rnd(w - 4.0)), centre(2.0 + rnd(h - 4.0)));
            let steps = (size * sf).ceil();
            let (kx, ky) = (
                (rnd(2.0 * steps) - steps).round(),
                (rnd(2.0 * steps) - steps).round(),
            );
            let b = (a.0 + kx / sf, a.1 + ky / sf);
            if kx == 0.0 && ky == 0.0 {
                continue;
            }
            // Both apexes on one side of AB (its left normal), somewhere
            // along it.
            let len = (kx * kx + ky * ky).sqrt() / sf;
            let normal = (-ky / sf / len, kx / sf / len);
            let apex = |t: f64, h: f64| {
                (
                    a.0 + t * (b.0 - a.0) + h * normal.0,
                    a.1 + t * (b.1 - a.1) + h * normal.1,
                )
            };
            let (c1, c2) = (
                apex(rnd(1.4) - 0.2, 0.05 + rnd(size)),
                apex(rnd(1.4) - 0.2, 0.05 + rnd(size)),
            );
            let za = [0.2 + rnd(1.0), 0.2 + rnd(1.0)];
            let vert = |p: (f64, f64), inv_w: f64| ScreenVertex {
                x: SubPx::snap(p.0.clamp(-40.0, w + 40.0)),
                y: SubPx::snap(p.1.clamp(-40.0, h + 40.0)),
                inv_w,
            };
            // The nearer apex (1) and the farther (2), each in some vertex
            // order (so either winding).
            let mut v1 = [vert(a, za[0]), vert(b, za[1]), vert(c1, 2.0 + rnd(1.0))];
            let mut v2 = [vert(a, za[0]), vert(b, za[1]), vert(c2, 0.01 + rnd(0.1))];
            v1.rotate_left(n % 3);
            if n % 5 < 2 {
                v2.swap(0, 1);
            }
            let (Some(t1), Some(t2)) = (setup(&v1, &grid, 1), setup(&v2, &grid, 2)) else {
                continue;
            };
            // The samples on AB that both cover.
            // (`v2` keeps A and B first, in either order.)
            let (ax, ay) = (v2[0].x.0 * i64::from(s), v2[0].y.0 * i64::from(s));
            let (bx, by) = (v2[1].x.0 * i64::from(s), v2[1].y.0 * i64::from(s));
            let mut shared = Vec::new();
            for r in 0..grid.rows {
                for c in 0..grid.cols {
                    let (xx, yy) = (SUBPX * c + SUBPX / 2, SUBPX * r + SUBPX / 2);
                    let on_ab = (bx - ax) * (yy - ay) - (by - ay) * (xx - ax) == 0;
                    if on_ab && t1.covers(c, r) && t2.covers(c, r) {
                        shared.push((c, r));
                    }
                }
            }
            folds += 1;
            if shared.is_empty() {
                continue;
            }
            assert!(t1.on_edges() && t2.on_edges(), "case {n}");
            on_edge += shared.len();
            sizes[n / 6 % 3] += 1;
            let at = |band: &Band, (c, r): (i64, i64)| {
                let o = usize::try_from(r * grid.cols + c).unwrap_or(0);
                (band.depth[o], band.id[o])
            };
            // Each alone, then the farther first and the nearer second, in
            // every path.
            for path in 0..4 {
                let draw = |band: &mut Band, t: &Setup, id: u32| {
                    let mut st = BandStats::default();
                    match path {
                        0 | 1 => {
                            let coverage = [Coverage::Auto, Coverage::Spans][path];
                            band.draw::<NoShade>(&grid, t, id, None, None, coverage, &mut st);
                            false
                        }
                        2 => {
                            band.draw(&grid, t, id, None, Some(&NoShade), Coverage::Auto, &mut st);
                            false
                        }
                        _ => band.draw_checking_ties(&grid, t, id, None, &mut st),
                    }
                };
                let fresh = || {
                    let mut band = Band::default();
                    band.reset(0, grid.rows, grid.cols, path == 2, NONE);
                    band
                };
                let (mut one, mut two, mut both) = (fresh(), fresh(), fresh());
                draw(&mut one, &t1, 1);
                draw(&mut two, &t2, 2);
                draw(&mut both, &t2, 2);
                let tie = draw(&mut both, &t1, 1);
                for &p in &shared {
                    let (z1, z2) = (at(&one, p).0, at(&two, p).0);
                    assert_eq!(
                        z1.to_bits(),
                        z2.to_bits(),
                        "case {n}, path {path}, at {p:?}"
                    );
                    assert_eq!(at(&both, p), (z2, 2), "case {n}, path {path}, at {p:?}");
                }
                assert!(path < 3 || tie, "case {n}: the tie is seen");
                // Either drawn later would store nothing there, and may show.
                assert!(
                    one.would_show(&grid, &t2) && two.would_show(&grid, &t1),
                    "case {n}"
                );
            }
        }
        assert!(
            folds > 1500 && on_edge > 1000 && sizes.iter().all(|&k| k > 100),
            "{folds} folds, {on_edge} shared samples on the edge, by size {sizes:?}"
        );
        // The test for such triangles misses none: any triangle with a
        // covered sample on a top or left edge is `on_edges`. Vertices at
        // random 1/256, on sample centres, and on half and quarter samples.
        let mut found = 0;
        for n in 0..40_000 {
            let s = [1u32, 2, 3][n % 3];
            let grid = Grid::new(24, 16, s);
            let q = [256.0, 1.0, 2.0, 4.0][n / 3 % 4] * f64::from(s);
            let off = if n / 3 % 4 == 1 { 0.5 } else { 0.0 };
            let mut p = || ((rnd(24.0) * q).floor() + off) / q;
            let v = [0; 3].map(|_| ScreenVertex {
                x: SubPx::snap(p()),
                y: SubPx::snap(p() * 16.0 / 24.0),
                inv_w: 1.0,
            });
            let Some(t) = setup(&v, &grid, 0) else {
                continue;
            };
            let edges = t.edges();
            let on = (i64::from(t.rows.0)..=i64::from(t.rows.1)).any(|r| {
                (i64::from(t.cols.0)..=i64::from(t.cols.1)).any(|c| {
                    let (xx, yy) = (SUBPX * c + SUBPX / 2, SUBPX * r + SUBPX / 2);
                    t.covers(c, r) && edges.iter().any(|e| e.bias == 0 && e.at(xx, yy) == 0)
                })
            });
            if on {
                found += 1;
                assert!(t.on_edges(), "case {n}: {t:?}");
            }
        }
        assert!(
            found > 800,
            "{found} triangles with a covered sample on an edge"
        );
    }

    /// At subnormal depths (`far` near f32's largest, so `1/w` near
    /// 3e-39) a vertex's own depth, which [`Setup::depth_on_edge`] gives a
    /// sample on it, can lie above [`Plane::bound_above`] of the rounded
    /// plane: [`Band::is_behind`] must not call such a triangle hidden
    /// (the code review's case: the middle vertex, between two left
    /// edges, 22 * 2^-149 above the plane's bound, behind a wall just
    /// below it). Then random on-edge triangles at such depths: whenever
    /// `would_show` says no, drawing stores nothing.
    #[test]
    fn a_vertex_depth_above_the_planes_bound_is_never_behind() {
        let grid = Grid::new(512, 512, 1);
        let v = |x: i64, y: i64, inv_w: f64| ScreenVertex {
            x: SubPx(x),
            y: SubPx(y),
            inv_w,
        };
        let wall = |band: &mut Band, depth: f64| {
            let (w, h) = (512 * 256, 512 * 256);
            for t in [[(0, 0), (w, 0), (w, h)], [(0, 0), (w, h), (0, h)]] {
                let t = t.map(|(x, y)| v(x, y, depth));
                let s = setup(&t, &grid, 9).expect("the wall covers the grid");
                band.draw::<NoShade>(
                    &grid,
                    &s,
                    9,
                    None,
                    None,
                    Coverage::Auto,
                    &mut BandStats::default(),
                );
            }
        };
        let tri = [
            v(40576, 29824, 9.256568072791637e-39),
            v(40576, 68480, 1.033897876438506e-38),
            v(89222, 68675, 4.841500514606925e-39),
        ];
        let t = setup(&tri, &grid, 1).expect("covers samples");
        assert!(t.on_edges());
        let mut band = Band::default();
        band.reset(0, grid.rows, grid.cols, false, NONE);
        wall(&mut band, 1.033896e-38);
        assert!(!band.is_behind(&grid, &t) && band.would_show(&grid, &t));
        let o = (267 * 512 + 158) as usize;
        let before = band.depth[o];
        band.draw::<NoShade>(
            &grid,
            &t,
            1,
            None,
            None,
            Coverage::Auto,
            &mut BandStats::default(),
        );
        assert!(
            band.depth[o] > before && band.id[o] == 1,
            "the vertex's sample is stored"
        );

        let mut rnd = uniform(77);
        let (mut hidden, mut shown) = (0, 0);
        for n in 0..3000 {
            // Vertices on sample centres (so edges meet them), depths
            // near 3e-39..1.2e-38.
            let centre = |p: f64| (p.floor() + 0.5) * 256.0;
            let tri = [0; 3].map(|_| {
                v(
                    centre(rnd(200.0)) as i64,
                    centre(rnd(200.0)) as i64,
                    3e-39 + rnd(9e-39),
                )
            });
            let Some(t) = setup(&tri, &grid, 1) else {
                continue;
            };
            let top = tri.iter().map(|p| p.inv_w).fold(0.0, f64::max);
            let mut band = Band::default();
            band.reset(0, grid.rows, grid.cols, false, NONE);
            wall(&mut band, top * (1.0 - rnd(4e-6)));
            let shows = band.would_show(&grid, &t);
            let mut drawn = band.clone();
            drawn.draw::<NoShade>(
                &grid,
                &t,
                1,
                None,
                None,
                Coverage::Auto,
                &mut BandStats::default(),
            );
            let stored = drawn.id.contains(&1);
            assert!(shows || !stored, "case {n}: proven hidden, yet drawn");
            if shows {
                shown += 1
            } else {
                hidden += 1
            }
        }
        assert!(
            hidden > 100 && shown > 100,
            "{hidden} hidden, {shown} shown"
        );
    }
}
