//! The frame: 8-bit linear RGB, row 0 on top (SCENE.md "Camera and pixels"
//! and "Lighting": `floor(255 * I + 0.5)`, no gamma).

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
