//! Fixed point: screen positions snapped to 1/256 pixel (SCENE.md "Coverage
//! and depth"), and exact integer division for span ends.
//!
//! Bit budget: the guard band keeps |px| below `GUARD_PX + 16384 < 2^17`,
//! so a snapped coordinate is below 2^25; scaled by at most 16 samples a
//! side, 2^29. Edge deltas are then below 2^30 and every edge-function
//! product below 2^60, inside i64 (tests run with overflow checks on).

/// Sub-pixel steps per pixel.
pub const SUBPX: i64 = 256;

/// The largest |coordinate| in pixels a snapped position can have: 2^17,
/// beyond the guard band (`GUARD_PX + 16384`).
pub const MAX_ABS_PX: f64 = 131072.0;

/// A coordinate in 1/256 pixel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct SubPx(pub i64);

impl SubPx {
    /// Snaps a pixel coordinate to the nearest 1/256 (ties away from zero).
    /// Non-finite input (which clipping rules out) snaps to 0, and anything
    /// beyond [`MAX_ABS_PX`] (which clipping also rules out, up to rounding
    /// at extreme magnitudes) is clamped to it, so the bit budget above
    /// holds whatever the input.
    pub fn snap(px: f64) -> SubPx {
        let v = (px * SUBPX as f64).round();
        if v.is_finite() {
            let limit = MAX_ABS_PX * SUBPX as f64;
            #[allow(clippy::cast_possible_truncation)]
            SubPx(v.clamp(-limit, limit) as i64)
        } else {
            SubPx(0)
        }
    }

    /// The coordinate in pixels.
    #[allow(clippy::cast_precision_loss)]
    pub fn to_px(self) -> f64 {
        self.0 as f64 / SUBPX as f64
    }
}

/// `floor(a / b)` for `b > 0`.
#[inline]
pub fn floor_div(a: i64, b: i64) -> i64 {
    a.div_euclid(b)
}

/// `ceil(a / b)` for `b > 0`.
#[inline]
pub fn ceil_div(a: i64, b: i64) -> i64 {
    -((-a).div_euclid(b))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn snapping_rounds_to_the_nearest_step() {
        assert_eq!(SubPx::snap(1.0), SubPx(256));
        assert_eq!(SubPx::snap(0.5 + 0.4 / 256.0), SubPx(128));
        assert_eq!(SubPx::snap(0.5 + 0.6 / 256.0), SubPx(129));
        assert_eq!(SubPx::snap(-0.6 / 256.0), SubPx(-1));
        assert_eq!(SubPx::snap(f64::NAN), SubPx(0));
    }

    #[test]
    fn snapping_clamps_to_the_bit_budget_so_edge_functions_cannot_overflow() {
        assert_eq!(SubPx::snap(1e15), SubPx(1 << 25));
        assert_eq!(SubPx::snap(-1e300), SubPx(-(1 << 25)));
        assert_eq!(SubPx::snap(MAX_ABS_PX - 1.0), SubPx((1 << 25) - 256));
    }

    #[test]
    fn integer_division_rounds_the_right_way() {
        for a in -20i64..20 {
            for b in 1i64..6 {
                let q = a as f64 / b as f64;
                assert_eq!(floor_div(a, b), q.floor() as i64, "{a}/{b}");
                assert_eq!(ceil_div(a, b), q.ceil() as i64, "{a}/{b}");
            }
        }
    }
}
