//! Tiles PNG images into one grid (for looking at many renders at once and
//! for the README's side-by-side pictures).
//!
//! `cargo run --release --example montage -- OUT.png COLUMNS IN1.png IN2.png ...`

use std::path::Path;

fn main() -> std::process::ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 3 {
        eprintln!("usage: montage OUT.png COLUMNS IN.png...");
        return std::process::ExitCode::from(2);
    }
    let columns: usize = match args[1].parse() {
        Ok(c) if c > 0 => c,
        _ => {
            eprintln!(
                "montage: COLUMNS must be a positive integer, got {}",
                args[1]
            );
            return std::process::ExitCode::from(2);
        }
    };
    let mut frames = Vec::new();
    for p in &args[2..] {
        match scanline::output::read_png(Path::new(p)) {
            Ok(f) => frames.push(f),
            Err(e) => {
                eprintln!("montage: {e}");
                return std::process::ExitCode::from(1);
            }
        }
    }
    let cell_w = frames.iter().map(|f| f.width).max().unwrap_or(1);
    let cell_h = frames.iter().map(|f| f.height).max().unwrap_or(1);
    let rows = frames.len().div_ceil(columns);
    let cols = columns.min(frames.len());
    let mut out = scanline::Frame::new(cell_w * cols as u32, cell_h * rows as u32);
    for (k, f) in frames.iter().enumerate() {
        let (ox, oy) = ((k % columns) as u32 * cell_w, (k / columns) as u32 * cell_h);
        for j in 0..f.height {
            for i in 0..f.width {
                let o = (((oy + j) * out.width + ox + i) * 3) as usize;
                out.rgb[o..o + 3].copy_from_slice(&f.pixel(i, j));
            }
        }
    }
    if let Err(e) = scanline::output::write_png(&out, Path::new(&args[0])) {
        eprintln!("montage: {e}");
        return std::process::ExitCode::from(1);
    }
    std::process::ExitCode::SUCCESS
}
