//! The hot loops: for each sample row of a band, the exact span of the
//! triangle, the depth plane evaluated at each sample centre, a strict
//! nearer-than test (so of two equal depths the earlier triangle keeps the
//! sample: SCENE.md "Coverage and depth"), and a store. Shading happens
//! afterwards, once a sample, for the winner only ([`Band::resolve`]).

use glam::Vec3;

use super::{Grid, Setup};
use crate::light::{clamp01, to_u8};

/// Marks a sample no triangle covers.
pub const NONE: u32 = u32::MAX;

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

/// One row of a triangle's samples in a band: where its span starts and
/// ends (sample columns, and offsets into the band's buffers), the row's
/// pixel coordinate and the depth plane's value at the start of the row.
struct RowSpan {
    c_lo: i64,
    py: f32,
    row_depth: f32,
    base: usize,
    lo: usize,
    hi: usize,
}

impl Band {
    /// The band's sample rows that `setup` can cover.
    #[inline(always)]
    fn rows_of(&self, setup: &Setup) -> std::ops::RangeInclusive<i64> {
        setup.rows.0.max(self.row0)..=setup.rows.1.min(self.row0 + self.rows - 1)
    }

    /// Row `r` of `setup` in this band, or `None` where it covers no sample.
    #[inline(always)]
    fn row_span(&self, setup: &Setup, grid: &Grid, r: i64) -> Option<RowSpan> {
        let (c_lo, c_hi) = setup.span(r)?;
        let py = grid.coord(r);
        Some(RowSpan {
            c_lo,
            py,
            row_depth: setup.inv_w.row(py),
            base: usize::try_from((r - self.row0) * self.cols).unwrap_or(0),
            lo: usize::try_from(c_lo).unwrap_or(0),
            hi: usize::try_from(c_hi).unwrap_or(0),
        })
    }

    /// Resizes and clears the band for sample rows `row0..row0 + rows`
    /// (the ids only if `ids`, the colours only if `immediate`).
    pub fn reset(&mut self, row0: i64, rows: i64, cols: i64, immediate: bool, ids: bool) {
        self.row0 = row0;
        self.rows = rows;
        self.cols = cols;
        let n = usize::try_from(rows * cols).unwrap_or(0);
        self.depth.clear();
        self.depth.resize(n, 0.0);
        self.id.clear();
        if ids {
            self.id.resize(n, NONE);
        }
        self.color.clear();
        if immediate {
            self.color.resize(n, Vec3::ZERO);
        }
    }

    /// Depth-tests and stores every sample of `setup` in this band; with
    /// `immediate`, shades each stored sample at once (the shortcut-off
    /// twin of deferred shading).
    #[inline]
    pub fn draw<S: Shader>(
        &mut self,
        grid: &Grid,
        setups: &[Setup],
        index: u32,
        immediate: Option<&S>,
        stats: &mut BandStats,
    ) {
        let setup = &setups[index as usize];
        for r in self.rows_of(setup) {
            let Some(RowSpan {
                c_lo,
                py,
                row_depth,
                base,
                lo,
                hi,
            }) = self.row_span(setup, grid, r)
            else {
                continue;
            };
            let depth = &mut self.depth[base + lo..=base + hi];
            let id = &mut self.id[base + lo..=base + hi];
            stats.tested += (hi - lo + 1) as u64;
            let a = setup.inv_w.a;
            let x0 = setup.inv_w.x0;
            match immediate {
                None => {
                    // Branch-free so that it vectorises: every lane computes
                    // its depth from the plane; strict `>` keeps ties.
                    let mut written = 0u64;
                    for (k, (d, i)) in depth.iter_mut().zip(id.iter_mut()).enumerate() {
                        let z = row_depth + a * (grid.coord(c_lo + k as i64) - x0);
                        let win = z > *d;
                        *d = if win { z } else { *d };
                        *i = if win { index } else { *i };
                        written += u64::from(win);
                    }
                    stats.written += written;
                }
                Some(shader) => {
                    for (k, (d, i)) in depth.iter_mut().zip(id.iter_mut()).enumerate() {
                        let c = c_lo + k as i64;
                        let z = setup.inv_w.at_row(row_depth, grid.coord(c));
                        if z > *d {
                            *d = z;
                            *i = index;
                            stats.written += 1;
                            self.color[base + lo + k] = shader.shade(index, grid.coord(c), py);
                        }
                    }
                }
            }
        }
    }

    /// One sample a pixel, a colour per surface (flat): depth-tests every
    /// pixel of `setup` and writes its 8-bit colour straight into `rgb` (the
    /// band's rows), looking the colour up the first time the triangle wins
    /// a pixel. The band's `rgb` must start as the background.
    #[inline]
    pub fn draw_direct<S: Shader>(
        &mut self,
        grid: &Grid,
        setups: &[Setup],
        index: u32,
        shader: &S,
        rgb: &mut [u8],
        stats: &mut BandStats,
    ) {
        let setup = &setups[index as usize];
        let mut colour: Option<[u8; 3]> = None;
        for r in self.rows_of(setup) {
            let Some(RowSpan {
                c_lo,
                py,
                row_depth,
                base,
                lo,
                hi,
            }) = self.row_span(setup, grid, r)
            else {
                continue;
            };
            let depth = &mut self.depth[base + lo..=base + hi];
            let out = &mut rgb[(base + lo) * 3..(base + hi + 1) * 3];
            stats.tested += (hi - lo + 1) as u64;
            for (k, (d, px)) in depth.iter_mut().zip(out.chunks_exact_mut(3)).enumerate() {
                let z = setup.inv_w.at_row(row_depth, grid.coord(c_lo + k as i64));
                if z > *d {
                    *d = z;
                    stats.written += 1;
                    let c = *colour.get_or_insert_with(|| {
                        stats.shaded += 1;
                        shader.shade_u8(index, grid.coord(c_lo + k as i64), py)
                    });
                    px.copy_from_slice(&c);
                }
            }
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
        #[allow(clippy::cast_precision_loss)]
        let inv_count = 1.0 / (s * s) as f32;
        let immediate = !self.color.is_empty();
        let bg = [
            to_u8(clamp01(background).x),
            to_u8(clamp01(background).y),
            to_u8(clamp01(background).z),
        ];
        if s == 1 && !immediate {
            // One sample a pixel: shade straight to bytes; a run of pixels
            // won by one constant-colour surface reuses its bytes.
            let mut last = (NONE, bg);
            for r in 0..self.rows {
                let py = grid.coord(self.row0 + r);
                let ids = &self.id[usize::try_from(r * self.cols).unwrap_or(0)..]
                    [..usize::try_from(self.cols).unwrap_or(0)];
                let out =
                    &mut rgb[usize::try_from(r * self.cols * 3).unwrap_or(0)..][..ids.len() * 3];
                for (c, (&id, px)) in ids.iter().zip(out.chunks_exact_mut(3)).enumerate() {
                    let bytes = if id == NONE {
                        bg
                    } else if id == last.0 {
                        last.1
                    } else {
                        *shaded += 1;
                        let b = shader.shade_u8(id, grid.coord(c as i64), py);
                        last = if shader.constant_for(id) {
                            (id, b)
                        } else {
                            (NONE, bg)
                        };
                        b
                    };
                    px.copy_from_slice(&bytes);
                }
            }
            return;
        }
        for pj in 0..pixel_rows {
            for pi in 0..width {
                let mut sum = Vec3::ZERO;
                for b in 0..s {
                    let r = pj * s + b;
                    for a in 0..s {
                        let c = pi * s + a;
                        let idx = usize::try_from(r * self.cols + c).unwrap_or(0);
                        let id = self.id[idx];
                        let colour = if id == NONE {
                            background
                        } else if immediate {
                            self.color[idx]
                        } else {
                            *shaded += 1;
                            shader.shade(id, grid.coord(c), grid.coord(self.row0 + r))
                        };
                        sum += clamp01(colour);
                    }
                }
                let mean = if s == 1 { sum } else { sum * inv_count };
                let o = usize::try_from((pj * width + pi) * 3).unwrap_or(0);
                rgb[o] = to_u8(mean.x);
                rgb[o + 1] = to_u8(mean.y);
                rgb[o + 2] = to_u8(mean.z);
            }
        }
    }
}
