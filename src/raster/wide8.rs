//! Stage 6, the band pass's depth loops and colour unpacking on eight
//! lanes (SCENE.md "Coverage and depth"): the one place with `unsafe` in
//! the crate.
//!
//! On a CPU with AVX2 (detected at run time), the depth loop of an exact
//! span and the row loop of a small triangle run eight samples per step in
//! 256-bit registers: the same IEEE operations per lane as
//! [`span`](super::span)'s four-lane loops, which are their safe twins
//! (tested against them bit for bit in `span`'s tests), so the depths,
//! winners and counts are the same. The direct flat path's packed colours
//! are unpacked to 3-byte pixels eight at a time by a byte shuffle, tested
//! against the plain unpacking. The only `unsafe` is the call of each
//! function compiled for AVX2, made after the CPU was seen to have it, and
//! the loads and stores of whole chunks. BENCHMARKS.md ("Run 5", "Run 6")
//! has what they save.

use super::span::RowDepth;

/// Asks the CPU to start loading the cache lines of `value` into all cache
/// levels, so that a read of it a little later does not wait for memory. A
/// hint only: nothing is read, written or changed, so every result is the
/// same with or without it.
#[inline(always)]
pub fn prefetch<T: ?Sized>(value: &T) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        let first: *const i8 = std::ptr::from_ref(value).cast();
        let size = std::mem::size_of_val(value);
        // Every 64-byte line the value touches: a byte every 64 from its
        // first, and its last.
        let mut offset = 0;
        while offset < size {
            // SAFETY: `_mm_prefetch` needs SSE, which every x86_64 CPU has
            // (it is in the target's baseline). A prefetch never faults and
            // has no effect on memory; the address lies in `value`.
            #[allow(unsafe_code)]
            unsafe {
                _mm_prefetch::<_MM_HINT_T0>(first.wrapping_add(offset));
            }
            offset += 64;
        }
        if size > 0 {
            // SAFETY: as above; the value's last byte.
            #[allow(unsafe_code)]
            unsafe {
                _mm_prefetch::<_MM_HINT_T0>(first.wrapping_add(size - 1));
            }
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = value;
}

/// Whether this CPU runs the eight-lane loop (AVX2), asked once and
/// cached by the standard library.
#[inline]
pub fn available() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// The depth loop over the first multiple of eight samples of `depth` and
/// `ids` (the same length), column `c_lo` first: a sample's depth is
/// `row_depth + plane_a * ((c + 0.5) * inv_samples - plane_x0)` at its
/// column `c`; where it is strictly greater than the stored depth, the
/// sample takes it and `payload`. Returns the samples done and the wins
/// among them, or `None` (nothing done) where the CPU lacks AVX2.
#[inline]
pub(super) fn row_span(depth: &mut [f32], ids: &mut [u32], row: RowDepth) -> Option<(usize, u32)> {
    #[cfg(target_arch = "x86_64")]
    {
        if available() {
            // SAFETY: `row_span_avx2` needs only AVX2, which this CPU has
            // (checked just above).
            #[allow(unsafe_code)]
            return Some(unsafe { row_span_avx2(depth, ids, row) });
        }
    }
    let _ = (depth, ids, row);
    None
}

/// [`row_span`]'s loop compiled for AVX2: per lane the operations of
/// `span::row_span` (`cvtepi32_ps` rounds to nearest as `as f32` does; no
/// fused multiply-add; `z > d` as an ordered compare, false with a NaN).
/// `unsafe` only for the loads and stores of eight-element chunks.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[allow(unsafe_code)]
fn row_span_avx2(depth: &mut [f32], ids: &mut [u32], row: RowDepth) -> (usize, u32) {
    use std::arch::x86_64::{
        _mm256_add_epi32, _mm256_add_ps, _mm256_blendv_epi8, _mm256_castps_si256, _mm256_cmp_ps,
        _mm256_cvtepi32_ps, _mm256_loadu_ps, _mm256_loadu_si256, _mm256_max_ps, _mm256_mul_ps,
        _mm256_set1_epi32, _mm256_set1_ps, _mm256_setr_epi32, _mm256_setzero_si256,
        _mm256_storeu_ps, _mm256_storeu_si256, _mm256_sub_epi32, _mm256_sub_ps, _CMP_GT_OQ,
    };
    const LANES: usize = 8;
    let RowDepth {
        c_lo,
        inv_samples,
        row_depth,
        plane_a,
        plane_x0,
        payload,
    } = row;
    let n = depth.len().min(ids.len()) / LANES * LANES;
    let (half, inv, rd, a, x0) = (
        _mm256_set1_ps(0.5),
        _mm256_set1_ps(inv_samples),
        _mm256_set1_ps(row_depth),
        _mm256_set1_ps(plane_a),
        _mm256_set1_ps(plane_x0),
    );
    #[allow(clippy::cast_possible_wrap)]
    let pv = _mm256_set1_epi32(payload as i32);
    let step = _mm256_set1_epi32(8);
    // Columns are below 2^25 (fixed.rs): the adds do not wrap.
    let mut col = _mm256_add_epi32(
        _mm256_set1_epi32(c_lo),
        _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7),
    );
    let mut wins = _mm256_setzero_si256();
    for (d8, i8) in depth[..n]
        .chunks_exact_mut(LANES)
        .zip(ids[..n].chunks_exact_mut(LANES))
    {
        let px = _mm256_mul_ps(_mm256_add_ps(_mm256_cvtepi32_ps(col), half), inv);
        let z = _mm256_add_ps(rd, _mm256_mul_ps(a, _mm256_sub_ps(px, x0)));
        // SAFETY: `d8` and `i8` are chunks of exactly eight 4-byte
        // elements, so each unaligned 32-byte load and store stays inside
        // its chunk, which this loop borrows mutably.
        let d = unsafe { _mm256_loadu_ps(d8.as_ptr()) };
        let win = _mm256_cmp_ps::<_CMP_GT_OQ>(z, d);
        let wini = _mm256_castps_si256(win);
        let old = unsafe { _mm256_loadu_si256(i8.as_ptr().cast()) };
        // `max(z, d)` is `z > d ? z : d` lane by lane (with `d` for equal
        // zeros and any NaN): the select, which as a blend the compiler
        // would make a masked store (slow on some CPUs).
        unsafe { _mm256_storeu_ps(d8.as_mut_ptr(), _mm256_max_ps(z, d)) };
        unsafe { _mm256_storeu_si256(i8.as_mut_ptr().cast(), _mm256_blendv_epi8(old, pv, wini)) };
        // A winning lane is -1: subtracting counts it.
        wins = _mm256_sub_epi32(wins, wini);
        col = _mm256_add_epi32(col, step);
    }
    (n, lane_sum(wins))
}

/// The depth loop of one row of a small triangle (`span::row_small`) over
/// the first multiple of eight samples: inside where the three 32-bit edge
/// values `e` (stepping by `step` a sample, wrapping) are all non-negative,
/// then the strict nearer-than test. Returns the samples done, the inside
/// samples and the wins among them, or `None` (nothing done) where the CPU
/// lacks AVX2.
#[inline]
pub(super) fn row_small(
    depth: &mut [f32],
    ids: &mut [u32],
    e: [i32; 3],
    step: [i32; 3],
    row: RowDepth,
) -> Option<(usize, u32, u32)> {
    #[cfg(target_arch = "x86_64")]
    {
        if available() {
            // SAFETY: `row_small_avx2` needs only AVX2, which this CPU has
            // (checked just above).
            #[allow(unsafe_code)]
            return Some(unsafe { row_small_avx2(depth, ids, e, step, row) });
        }
    }
    let _ = (depth, ids, e, step, row);
    None
}

/// [`row_small`]'s loop compiled for AVX2: per lane the operations of
/// `span::row_small`. A lane outside the triangle competes with depth
/// `-inf`, which is never nearer (`max(-inf, d)` is `d`, and `-inf > d`
/// is false for every `d`, NaN included), so one `max` stores the depth.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[allow(unsafe_code)]
fn row_small_avx2(
    depth: &mut [f32],
    ids: &mut [u32],
    e: [i32; 3],
    step: [i32; 3],
    row: RowDepth,
) -> (usize, u32, u32) {
    use std::arch::x86_64::{
        __m256i, _mm256_add_epi32, _mm256_add_ps, _mm256_blendv_epi8, _mm256_blendv_ps,
        _mm256_castps_si256, _mm256_castsi256_ps, _mm256_cmp_ps, _mm256_cmpgt_epi32,
        _mm256_cvtepi32_ps, _mm256_loadu_ps, _mm256_loadu_si256, _mm256_max_ps, _mm256_mul_ps,
        _mm256_mullo_epi32, _mm256_or_si256, _mm256_set1_epi32, _mm256_set1_ps, _mm256_setr_epi32,
        _mm256_setzero_si256, _mm256_storeu_ps, _mm256_storeu_si256, _mm256_sub_epi32,
        _mm256_sub_ps, _CMP_GT_OQ,
    };
    const LANES: usize = 8;
    let RowDepth {
        c_lo,
        inv_samples,
        row_depth,
        plane_a,
        plane_x0,
        payload,
    } = row;
    let n = depth.len().min(ids.len()) / LANES * LANES;
    let (half, inv, rd, a, x0, far) = (
        _mm256_set1_ps(0.5),
        _mm256_set1_ps(inv_samples),
        _mm256_set1_ps(row_depth),
        _mm256_set1_ps(plane_a),
        _mm256_set1_ps(plane_x0),
        _mm256_set1_ps(f32::NEG_INFINITY),
    );
    #[allow(clippy::cast_possible_wrap)]
    let pv = _mm256_set1_epi32(payload as i32);
    let k = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
    // Lane l of edge i: e[i] + l step[i], wrapping as the scalar adds do.
    let mut ev = [0, 1, 2].map(|i| {
        _mm256_add_epi32(
            _mm256_set1_epi32(e[i]),
            _mm256_mullo_epi32(k, _mm256_set1_epi32(step[i])),
        )
    });
    let estep = step.map(|s| _mm256_set1_epi32(s.wrapping_mul(8)));
    let minus_one = _mm256_set1_epi32(-1);
    let mut col = _mm256_add_epi32(_mm256_set1_epi32(c_lo), k);
    let col_step = _mm256_set1_epi32(8);
    let (mut tested, mut wins): (__m256i, __m256i) =
        (_mm256_setzero_si256(), _mm256_setzero_si256());
    for (d8, i8) in depth[..n]
        .chunks_exact_mut(LANES)
        .zip(ids[..n].chunks_exact_mut(LANES))
    {
        let px = _mm256_mul_ps(_mm256_add_ps(_mm256_cvtepi32_ps(col), half), inv);
        let z = _mm256_add_ps(rd, _mm256_mul_ps(a, _mm256_sub_ps(px, x0)));
        // All ones where (e0 | e1 | e2) >= 0.
        let inside = _mm256_cmpgt_epi32(
            _mm256_or_si256(_mm256_or_si256(ev[0], ev[1]), ev[2]),
            minus_one,
        );
        let zin = _mm256_blendv_ps(far, z, _mm256_castsi256_ps(inside));
        // SAFETY: `d8` and `i8` are chunks of exactly eight 4-byte
        // elements, so each unaligned 32-byte load and store stays inside
        // its chunk, which this loop borrows mutably.
        let d = unsafe { _mm256_loadu_ps(d8.as_ptr()) };
        let win = _mm256_castps_si256(_mm256_cmp_ps::<_CMP_GT_OQ>(zin, d));
        let old = unsafe { _mm256_loadu_si256(i8.as_ptr().cast()) };
        unsafe { _mm256_storeu_ps(d8.as_mut_ptr(), _mm256_max_ps(zin, d)) };
        unsafe { _mm256_storeu_si256(i8.as_mut_ptr().cast(), _mm256_blendv_epi8(old, pv, win)) };
        tested = _mm256_sub_epi32(tested, inside);
        wins = _mm256_sub_epi32(wins, win);
        for (v, s) in ev.iter_mut().zip(&estep) {
            *v = _mm256_add_epi32(*v, *s);
        }
        col = _mm256_add_epi32(col, col_step);
    }
    (n, lane_sum(tested), lane_sum(wins))
}

/// The direct flat path's unpacking (`Band::unpack_colours`): packed
/// colours (bytes `R, G, B, x` in memory order) to 3-byte pixels, eight
/// pixels a step by one byte shuffle, over as many steps as leave the
/// last 16-byte store in `rgb`. Returns the pixels done, or
/// `None` (nothing done) where the CPU lacks AVX2.
#[inline]
pub(super) fn unpack_colours(ids: &[u32], rgb: &mut [u8]) -> Option<usize> {
    #[cfg(target_arch = "x86_64")]
    {
        if available() {
            // SAFETY: `unpack_colours_avx2` needs only AVX2 (of which it
            // uses SSSE3's byte shuffle), which this CPU has (checked just
            // above).
            #[allow(unsafe_code)]
            return Some(unsafe { unpack_colours_avx2(ids, rgb) });
        }
    }
    let _ = (ids, rgb);
    None
}

/// [`unpack_colours`]'s loop, eight colours (32 bytes) a step: each half
/// of four is shuffled to its 12 pixel bytes (then 4 zero bytes) and
/// stored whole at its pixels' place, the low half first; the 4 bytes past
/// each are overwritten by the next store (or by the caller's remainder).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[allow(unsafe_code)]
fn unpack_colours_avx2(ids: &[u32], rgb: &mut [u8]) -> usize {
    use std::arch::x86_64::{
        _mm256_castsi256_si128, _mm256_extracti128_si256, _mm256_loadu_si256, _mm256_setr_epi8,
        _mm256_shuffle_epi8, _mm_storeu_si128,
    };
    // Steps whose last 16-byte store ends within rgb (24 g + 28 <= len).
    let steps = (ids.len() / 8).min(rgb.len().saturating_sub(4) / 24);
    // In each half: bytes 0-2, 4-6, 8-10, 12-14 of its four colours; -1
    // gives zero.
    #[rustfmt::skip]
    let pick = _mm256_setr_epi8(
        0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14, -1, -1, -1, -1,
        0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14, -1, -1, -1, -1,
    );
    for (g, q) in ids.chunks_exact(8).take(steps).enumerate() {
        let Some(out) = rgb.get_mut(24 * g..24 * g + 28) else {
            return 8 * g;
        };
        // SAFETY: `q` holds exactly eight 4-byte colours (32 bytes), and
        // the two 16-byte stores at 0 and 12 end within the 28 bytes of
        // `out`.
        let v = _mm256_shuffle_epi8(unsafe { _mm256_loadu_si256(q.as_ptr().cast()) }, pick);
        unsafe { _mm_storeu_si128(out.as_mut_ptr().cast(), _mm256_castsi256_si128(v)) };
        unsafe {
            _mm_storeu_si128(
                out[12..].as_mut_ptr().cast(),
                _mm256_extracti128_si256::<1>(v),
            );
        };
    }
    8 * steps
}

/// The sum of a vector's eight 32-bit lanes (counts, so non-negative).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn lane_sum(v: std::arch::x86_64::__m256i) -> u32 {
    use std::arch::x86_64::_mm256_extract_epi32;
    let lanes = [
        _mm256_extract_epi32::<0>(v),
        _mm256_extract_epi32::<1>(v),
        _mm256_extract_epi32::<2>(v),
        _mm256_extract_epi32::<3>(v),
        _mm256_extract_epi32::<4>(v),
        _mm256_extract_epi32::<5>(v),
        _mm256_extract_epi32::<6>(v),
        _mm256_extract_epi32::<7>(v),
    ];
    #[allow(clippy::cast_sign_loss)]
    let sum = lanes.iter().sum::<i32>() as u32;
    sum
}
