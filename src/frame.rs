//! The frame: 8-bit linear RGB, row 0 on top (SCENE.md "Camera and pixels"
//! and "Lighting": `floor(255 * I + 0.5)`, no gamma); and the memory floor
//! every frame time is compared with ([`Floor`]).

/// A rendered image.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Frame {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height * 3` bytes, RGB, row-major from the top.
    pub rgb: Vec<u8>,
}

impl Frame {
    /// A frame of the given size, black.
    pub fn new(width: u32, height: u32) -> Frame {
        Frame {
            width,
            height,
            rgb: vec![0; width as usize * height as usize * 3],
        }
    }

    /// Makes the frame `width x height`, keeping its buffer (the pixels are
    /// left as they are: a render writes every one).
    pub fn resize(&mut self, width: u32, height: u32) {
        self.width = width;
        self.height = height;
        self.rgb.resize(width as usize * height as usize * 3, 0);
    }

    /// The RGB of pixel (i, j), column i, row j from the top.
    pub fn pixel(&self, i: u32, j: u32) -> [u8; 3] {
        let o = (j as usize * self.width as usize + i as usize) * 3;
        [self.rgb[o], self.rgb[o + 1], self.rgb[o + 2]]
    }

    /// Pixels as `0x00RRGGBB`, the layout minifb shows.
    pub fn to_u32(&self, out: &mut Vec<u32>) {
        out.clear();
        out.extend(
            self.rgb
                .chunks_exact(3)
                .map(|p| (u32::from(p[0]) << 16) | (u32::from(p[1]) << 8) | u32::from(p[2])),
        );
    }
}

/// The memory floor of a frame of `n` samples: clearing a 32-bit colour
/// and a depth buffer, then one depth-tested write of every sample, in
/// plain safe Rust (selects in the source; on the x86-64 baseline the
/// compiler makes them a scalar loop with a branch a sample, which the
/// always-taken test predicts). It is issue 5's floor, the work of a frame
/// that clears and draws every sample once, and frame times are read as
/// multiples of it (`cargo bench`'s `floor/clear+write`, `scanline
/// bench`'s "floor"). A frame can come in under it where it skips samples
/// (the renderer clears only what the models' bounding boxes can reach) or
/// runs on more threads (the floor is one).
#[derive(Debug, Clone, Default)]
pub struct Floor {
    color: Vec<u32>,
    depth: Vec<f32>,
}

impl Floor {
    /// Buffers for `n` samples.
    pub fn new(n: usize) -> Floor {
        Floor {
            color: vec![0; n],
            depth: vec![0.0; n],
        }
    }

    /// One pass: clear both buffers, then test `z` (alternating with
    /// `z + 1e-7`, so that the test cannot be hoisted out of the loop)
    /// against each sample's depth and write `rgb` where it passes (every
    /// sample, for `z > 0`). Callers pass values the compiler cannot see
    /// (`std::hint::black_box`).
    pub fn pass(&mut self, z: f32, rgb: u32) {
        let zs = [z, z + 1e-7];
        self.color.fill(0);
        self.depth.fill(0.0);
        for (c2, d2) in self
            .color
            .chunks_exact_mut(2)
            .zip(self.depth.chunks_exact_mut(2))
        {
            for j in 0..2 {
                let pass = zs[j] > d2[j];
                d2[j] = if pass { zs[j] } else { d2[j] };
                c2[j] = if pass { rgb } else { c2[j] };
            }
        }
        // An odd count's last sample.
        let odd = self.color.len() % 2 == 1;
        if let (Some(c), Some(d)) = (self.color.last_mut(), self.depth.last_mut()) {
            if odd && zs[0] > *d {
                *d = zs[0];
                *c = rgb;
            }
        }
    }

    /// The buffers after the last pass (colour, depth).
    pub fn buffers(&self) -> (&[u32], &[f32]) {
        (&self.color, &self.depth)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_floor_pass_writes_every_sample_once_cleared() {
        let mut f = Floor::new(11);
        f.pass(0.5, 7);
        let (c, d) = f.buffers();
        assert_eq!(c.len(), 11);
        assert!(c.iter().all(|&c| c == 7), "an odd count too: {c:?}");
        assert_eq!(d[10], 0.5);
        assert_eq!(d[0], 0.5);
        assert_eq!(d[1], 0.5 + 1e-7);
        // A second pass clears first: a nearer depth left by the first
        // pass does not stop it.
        f.pass(0.25, 9);
        let (c, d) = f.buffers();
        assert!(c.iter().all(|&c| c == 9));
        assert_eq!(d[0], 0.25);
    }
}
