//! Run time against error (`scanline tradeoff`): every setting worth
//! choosing is timed on the fast renderer and its image is measured against
//! ground truth, what the scene really looks like: the reference renderer
//! ([`crate::reference`]) in phong mode with 8 x 8 samples (SCENE.md
//! "Coverage and depth" for samples, the shading table of "Lighting" for the
//! modes). Each image is also measured against the reference at the same
//! setting: the implementation error, which should be about zero.
//!
//! A setting is a shading mode, a sample count (1, 2, 4) and the one speed
//! knob that changes the frame time without changing a byte: one worker
//! thread or all of them (the other [`Options`] shortcuts are always on, as
//! they cost nothing in accuracy).
//!
//! Units. Every error is per channel, in 8-bit steps (1 = 1/255):
//! - against ground truth, the frame's bytes against `255 * I`, where `I` is
//!   the truth's f64 intensity (the clamped mean of its 64 samples before
//!   rounding), so the truth's own rounding adds nothing. Rounding to 8 bits
//!   costs up to 0.5 a channel (RMSE 1/sqrt(12) ~ 0.29 where the values are
//!   spread evenly between steps; less where they sit on steps, such as a
//!   black background);
//! - against the reference at the same setting, bytes against bytes: both
//!   round by the same rule, so agreement is exactly 0.
//!
//! "More than one step off" counts the pixels with a channel off by more
//! than 1 step; PSNR is `20 log10(255 / RMSE)`.
//!
//! Frame times: the median of `frames` frames after [`WARMUP_FRAMES`]
//! warm-up frames, with the min and max, of [`Renderer::render`] on a placed
//! [`World`] (loading and placement excluded, as in `scanline bench`). The
//! frames of all settings are interleaved (one frame of each setting a
//! round), so load from elsewhere on the machine is spread over them all.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use plotters::prelude::*;

use crate::error::{Error, Result};
use crate::frame::Frame;
use crate::render::{Loaded, Options, Renderer, World};
use crate::scene::{Scene, Shading};

/// Samples a pixel side of the ground truth.
pub const TRUTH_SAMPLES: u32 = 8;
/// The sample counts (a pixel side) worth choosing.
pub const SAMPLES: [u32; 3] = [1, 2, 4];
/// Frames rendered and thrown away before timing.
pub const WARMUP_FRAMES: u32 = 2;
/// Frames timed per setting by default.
pub const DEFAULT_FRAMES: u32 = 20;

/// The embedded font of the plot's text (DejaVu Sans; `assets/fonts/LICENSE`).
const FONT_TTF: &[u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");
/// Plot size in pixels.
const PLOT_SIZE: (u32, u32) = (1100, 760);

/// Worker threads of the fast renderer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Threads {
    /// One worker.
    One,
    /// Every core (rayon's global pool).
    All,
}

impl Threads {
    /// Both, one thread first.
    pub const ALL: [Threads; 2] = [Threads::One, Threads::All];

    /// The argument of [`Renderer::new`].
    pub fn renderer_threads(self) -> usize {
        match self {
            Threads::One => 1,
            Threads::All => 0,
        }
    }

    /// Threads actually used.
    pub fn count(self) -> usize {
        match self {
            Threads::One => 1,
            Threads::All => rayon::current_num_threads(),
        }
    }

    /// `1t` or `all`, for ids.
    pub fn name(self) -> &'static str {
        match self {
            Threads::One => "1t",
            Threads::All => "all",
        }
    }
}

/// One setting worth choosing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Setting {
    /// Shading mode.
    pub shading: Shading,
    /// Samples a pixel side.
    pub samples: u32,
    /// Worker threads.
    pub threads: Threads,
}

impl Setting {
    /// Every setting: each mode x samples 1, 2, 4 x one thread and all.
    pub fn all() -> Vec<Setting> {
        let mut out = Vec::new();
        for shading in Shading::ALL {
            for samples in SAMPLES {
                for threads in Threads::ALL {
                    out.push(Setting {
                        shading,
                        samples,
                        threads,
                    });
                }
            }
        }
        out
    }

    /// What decides the image: `phong-s2`.
    pub fn image_id(&self) -> String {
        format!("{}-s{}", self.shading.name(), self.samples)
    }

    /// The whole setting: `phong-s2/1t`.
    pub fn id(&self) -> String {
        format!("{}/{}", self.image_id(), self.threads.name())
    }

    /// `scene` at this setting.
    pub fn apply(&self, scene: &Scene) -> Scene {
        let mut s = scene.clone();
        s.shading = self.shading;
        s.samples = self.samples;
        s
    }
}

/// What to run.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Config {
    /// Frames timed per setting (after the warm-up).
    pub frames: u32,
    /// Samples a pixel side of the ground truth ([`TRUTH_SAMPLES`]; fewer
    /// only to keep tests quick).
    pub truth_samples: u32,
    /// The settings, in table order.
    pub settings: Vec<Setting>,
    /// Show a progress bar on stderr (drawn only when stderr is a terminal).
    pub progress: bool,
}

impl Default for Config {
    fn default() -> Self {
        Config {
            frames: DEFAULT_FRAMES,
            truth_samples: TRUTH_SAMPLES,
            settings: Setting::all(),
            progress: true,
        }
    }
}

/// Frame times of one setting, in milliseconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameTimes {
    /// Median.
    pub median_ms: f64,
    /// Fastest frame.
    pub min_ms: f64,
    /// Slowest frame.
    pub max_ms: f64,
}

impl FrameTimes {
    /// From the frames' durations (empty: NaN).
    pub fn from_durations(times: &[Duration]) -> FrameTimes {
        let mut ms: Vec<f64> = times.iter().map(|d| d.as_secs_f64() * 1e3).collect();
        ms.sort_by(f64::total_cmp);
        let n = ms.len();
        let median_ms = match n {
            0 => f64::NAN,
            _ if n % 2 == 1 => ms[n / 2],
            _ => 0.5 * (ms[n / 2 - 1] + ms[n / 2]),
        };
        FrameTimes {
            median_ms,
            min_ms: ms.first().copied().unwrap_or(f64::NAN),
            max_ms: ms.last().copied().unwrap_or(f64::NAN),
        }
    }
}

/// The error of an image, per channel in 8-bit steps (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImageError {
    /// Root mean square over every channel of every pixel.
    pub rmse: f64,
    /// Largest absolute error of any channel.
    pub max_abs: f64,
    /// `20 log10(255 / rmse)` in dB (infinite for an exact image).
    pub psnr_db: f64,
    /// Share (0..=1) of pixels with a channel more than one step off.
    pub off_share: f64,
}

impl ImageError {
    /// Bytes against `255 *` f64 intensities (ground truth).
    pub fn against_intensity(rgb: &[u8], intensity: &[[f64; 3]]) -> ImageError {
        ImageError::from_diffs(
            rgb.chunks_exact(3)
                .zip(intensity)
                .map(|(p, i)| [0, 1, 2].map(|c| f64::from(p[c]) - 255.0 * i[c])),
        )
    }

    /// Bytes against bytes (the reference at the same setting).
    pub fn against_bytes(rgb: &[u8], reference: &[u8]) -> ImageError {
        ImageError::from_diffs(
            rgb.chunks_exact(3)
                .zip(reference.chunks_exact(3))
                .map(|(p, q)| [0, 1, 2].map(|c| f64::from(p[c]) - f64::from(q[c]))),
        )
    }

    fn from_diffs(diffs: impl Iterator<Item = [f64; 3]>) -> ImageError {
        let (mut sum_sq, mut max_abs, mut off, mut pixels) = (0.0f64, 0.0f64, 0u64, 0u64);
        for d in diffs {
            pixels += 1;
            let worst = d.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            max_abs = max_abs.max(worst);
            sum_sq += d.iter().map(|v| v * v).sum::<f64>();
            if worst > 1.0 {
                off += 1;
            }
        }
        #[allow(clippy::cast_precision_loss)]
        let (pixels, off) = (pixels.max(1) as f64, off as f64);
        let rmse = (sum_sq / (3.0 * pixels)).sqrt();
        ImageError {
            rmse,
            max_abs,
            psnr_db: if rmse > 0.0 {
                20.0 * (255.0 / rmse).log10()
            } else {
                f64::INFINITY
            },
            off_share: off / pixels,
        }
    }
}

/// One row of the table.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// The setting.
    pub setting: Setting,
    /// Threads used.
    pub threads_used: usize,
    /// Frame times of the fast renderer.
    pub times: FrameTimes,
    /// Error against ground truth.
    pub vs_truth: ImageError,
    /// Implementation error: against the reference at the same setting.
    pub vs_reference: ImageError,
    /// On the Pareto front of (median time, RMSE against ground truth): no
    /// other setting is at least as fast and as close, and better in one.
    pub pareto: bool,
}

/// The whole measurement.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    /// The scene's name (its path).
    pub scene: String,
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// Frames timed per setting.
    pub frames: u32,
    /// Samples a pixel side of the ground truth.
    pub truth_samples: u32,
    /// Seconds the ground truth took.
    pub truth_seconds: f64,
    /// Seconds the references at the settings took, all together.
    pub reference_seconds: f64,
    /// The rows, in the order of the settings.
    pub rows: Vec<Row>,
    /// The ground truth, rounded to 8 bits.
    pub truth: Frame,
}

/// The files [`write`](fn@write) wrote.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Written {
    /// `tradeoff.md`.
    pub markdown: PathBuf,
    /// `tradeoff.csv`.
    pub csv: PathBuf,
    /// `tradeoff.png`: time against error.
    pub plot: PathBuf,
    /// `truth.png`: the ground truth.
    pub truth: PathBuf,
}

/// The reference's image of `scene` (without per-sample records).
fn reference_image(scene: &Scene, loaded: &Loaded) -> crate::reference::ReferenceImage {
    crate::reference::render_image(scene, &loaded.meshes)
}

/// Cost of timing one setting in progress units: one unit a frame-sample
/// (a frame at `samples` costs about `samples^2` frames at one sample).
fn timing_cost(samples: u32, frames: u32) -> u64 {
    u64::from(frames.max(1) + WARMUP_FRAMES) * u64::from(samples * samples)
}

/// Cost of a reference image in the units of [`timing_cost`]. Measured on
/// the shared bunny and Cornell box at 640x480: the reference (brute force
/// in f64, but threaded and culled by bounding box) takes 20 to 50 ms a
/// sample a pixel, the fast renderer 7 to 40 ms a frame-sample.
fn reference_cost(samples: u32) -> u64 {
    2 * u64::from(samples * samples)
}

fn progress_bar(total: u64, visible: bool) -> ProgressBar {
    let target = if visible {
        ProgressDrawTarget::stderr()
    } else {
        ProgressDrawTarget::hidden()
    };
    let bar = ProgressBar::with_draw_target(Some(total), target);
    let style = ProgressStyle::with_template(
        "{elapsed_precise} [{wide_bar}] {percent:>3}% (eta {eta}) {msg}",
    )
    .map(|s| s.progress_chars("=> "))
    .unwrap_or_else(|_| ProgressStyle::default_bar());
    bar.set_style(style);
    if visible {
        bar.enable_steady_tick(Duration::from_millis(250));
    }
    bar
}

/// Times every setting of `config` and measures its error (see the module
/// doc). `loaded.scene` gives the size, camera, lights and models; its
/// shading and samples are replaced by each setting's.
pub fn run(loaded: &Loaded, config: &Config) -> Report {
    // Plan: the distinct images (mode, samples), in first-seen order.
    let mut images: Vec<Setting> = Vec::new();
    for s in &config.settings {
        if !images.iter().any(|i| i.image_id() == s.image_id()) {
            images.push(*s);
        }
    }
    let truth_setting = Setting {
        shading: Shading::Phong,
        samples: config.truth_samples,
        threads: Threads::All,
    };
    let total = config
        .settings
        .iter()
        .map(|s| timing_cost(s.samples, config.frames))
        .sum::<u64>()
        + images
            .iter()
            .map(|s| reference_cost(s.samples))
            .sum::<u64>()
        + reference_cost(truth_setting.samples);
    let bar = progress_bar(total, config.progress);

    // Step 1: time the fast renderer. Frames are interleaved: the warm-up
    // frames of every setting, then round after round one timed frame of
    // each, so a burst of load from elsewhere on the machine spreads over
    // all settings instead of skewing the one running at the time.
    let worlds: Vec<(bool, World)> = [false, true]
        .into_iter()
        .filter(|n| {
            config
                .settings
                .iter()
                .any(|s| World::needs_vertex_normals(s.shading) == *n)
        })
        .map(|n| (n, World::new(loaded, n)))
        .collect();
    let scenes: Vec<Scene> = config
        .settings
        .iter()
        .map(|s| s.apply(&loaded.scene))
        .collect();
    let mut one = Renderer::new(Threads::One.renderer_threads());
    let mut all = Renderer::new(Threads::All.renderer_threads());
    let frames = config.frames.max(1);
    let mut frames_out: Vec<Frame> = scenes
        .iter()
        .map(|s| Frame::new(s.width, s.height))
        .collect();
    let mut durations: Vec<Vec<Duration>> = vec![Vec::with_capacity(frames as usize); scenes.len()];
    let options = Options::default();
    for round in 0..WARMUP_FRAMES + frames {
        for (k, (setting, scene)) in config.settings.iter().zip(&scenes).enumerate() {
            bar.set_message(format!(
                "timing {} (frame {}/{})",
                setting.id(),
                round + 1,
                WARMUP_FRAMES + frames
            ));
            let needs = World::needs_vertex_normals(setting.shading);
            let Some((_, world)) = worlds.iter().find(|(n, _)| *n == needs) else {
                continue;
            };
            let renderer = match setting.threads {
                Threads::One => &mut one,
                Threads::All => &mut all,
            };
            let start = Instant::now();
            let (frame, _) = renderer.render(scene, world, &options);
            let elapsed = start.elapsed();
            if round >= WARMUP_FRAMES {
                durations[k].push(elapsed);
            } else if round == 0 {
                frames_out[k] = frame;
            } else {
                std::hint::black_box(frame);
            }
            bar.inc(u64::from(setting.samples * setting.samples));
        }
    }
    drop((one, all));
    let timed: Vec<(FrameTimes, Frame)> = durations
        .iter()
        .map(|d| FrameTimes::from_durations(d))
        .zip(frames_out)
        .collect();

    // Step 2: the reference at every setting's image.
    let reference_start = Instant::now();
    let mut references: Vec<(String, Vec<u8>)> = Vec::with_capacity(images.len());
    for setting in &images {
        bar.set_message(format!("reference {}", setting.image_id()));
        let image = reference_image(&setting.apply(&loaded.scene), loaded);
        references.push((setting.image_id(), image.rgb));
        bar.inc(reference_cost(setting.samples));
    }
    let reference_seconds = reference_start.elapsed().as_secs_f64();

    // Step 3: ground truth.
    bar.set_message(format!(
        "ground truth (reference {})",
        truth_setting.image_id()
    ));
    let truth_start = Instant::now();
    let truth = reference_image(&truth_setting.apply(&loaded.scene), loaded);
    let truth_seconds = truth_start.elapsed().as_secs_f64();
    bar.inc(reference_cost(truth_setting.samples));
    bar.finish_and_clear();

    // Step 4: the errors and the Pareto front.
    let mut rows: Vec<Row> = config
        .settings
        .iter()
        .zip(&timed)
        .map(|(setting, (times, frame))| {
            let empty = Vec::new();
            let reference = references
                .iter()
                .find(|(id, _)| *id == setting.image_id())
                .map_or(&empty, |(_, rgb)| rgb);
            Row {
                setting: *setting,
                threads_used: setting.threads.count(),
                times: *times,
                vs_truth: ImageError::against_intensity(&frame.rgb, &truth.intensity),
                vs_reference: ImageError::against_bytes(&frame.rgb, reference),
                pareto: false,
            }
        })
        .collect();
    mark_pareto(&mut rows);

    Report {
        scene: loaded.scene.source.display().to_string(),
        width: loaded.scene.width,
        height: loaded.scene.height,
        frames: config.frames.max(1),
        truth_samples: config.truth_samples,
        truth_seconds,
        reference_seconds,
        rows,
        truth: Frame {
            width: truth.width,
            height: truth.height,
            rgb: truth.rgb,
        },
    }
}

/// Marks the rows that no other row dominates in (median time, RMSE
/// against ground truth).
pub fn mark_pareto(rows: &mut [Row]) {
    let points: Vec<(f64, f64)> = rows
        .iter()
        .map(|r| (r.times.median_ms, r.vs_truth.rmse))
        .collect();
    for (k, row) in rows.iter_mut().enumerate() {
        let (t, e) = points[k];
        row.pareto = !points
            .iter()
            .enumerate()
            .any(|(j, &(tj, ej))| j != k && tj <= t && ej <= e && (tj < t || ej < e));
    }
}

/// A number for the table: `inf`, or `digits` decimals.
fn num(v: f64, digits: usize) -> String {
    if v.is_infinite() {
        "inf".into()
    } else {
        format!("{v:.digits$}")
    }
}

/// A share as a percentage.
fn percent(share: f64) -> String {
    format!("{:.2}%", 100.0 * share)
}

impl Report {
    /// "all (2)" or "1".
    fn threads_cell(row: &Row) -> String {
        match row.setting.threads {
            Threads::One => "1".into(),
            Threads::All => format!("all ({})", row.threads_used),
        }
    }

    /// The table in Markdown, with a header that says what the numbers mean.
    pub fn markdown(&self) -> String {
        let mut s = String::new();
        let t = self.truth_samples;
        s.push_str(&format!(
            "### {} at {}x{}\n\n\
             Ground truth: the reference renderer, phong, {t} x {t} samples ({:.1} s; \
             the references at the settings took {:.1} s). Frame times: the fast renderer, \
             median of {} frames after {WARMUP_FRAMES} warm-up frames, with min and max. \
             Errors per channel in 8-bit steps: against ground truth, the frame's bytes \
             against 255 x the truth's f64 intensity (rounding to 8 bits alone costs up \
             to 0.5); `impl`: against the reference's bytes at the same setting \
             (0 = identical). `>1 step`: pixels with a channel more than one step off. \
             `front`: on the Pareto front of (median time, RMSE).\n\n",
            self.scene,
            self.width,
            self.height,
            self.truth_seconds,
            self.reference_seconds,
            self.frames,
        ));
        s.push_str(
            "| setting | threads | median ms | min - max ms | RMSE | max | PSNR dB | >1 step \
             | impl RMSE | impl max | impl >1 step | front |\n",
        );
        s.push_str("| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | :---: |\n");
        for r in &self.rows {
            s.push_str(&format!(
                "| {} | {} | {:.2} | {:.2} - {:.2} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
                r.setting.image_id(),
                Report::threads_cell(r),
                r.times.median_ms,
                r.times.min_ms,
                r.times.max_ms,
                num(r.vs_truth.rmse, 3),
                num(r.vs_truth.max_abs, 1),
                num(r.vs_truth.psnr_db, 2),
                percent(r.vs_truth.off_share),
                num(r.vs_reference.rmse, 4),
                num(r.vs_reference.max_abs, 0),
                percent(r.vs_reference.off_share),
                if r.pareto { "*" } else { "" },
            ));
        }
        s
    }

    /// The table as CSV, one row a setting (errors in 8-bit steps, shares
    /// in 0..=1, times in ms).
    pub fn csv(&self) -> String {
        let mut s = String::from(
            "scene,width,height,shading,samples,threads,threads_used,frames,median_ms,min_ms,max_ms,\
             rmse,max_abs,psnr_db,off_share,impl_rmse,impl_max_abs,impl_psnr_db,impl_off_share,\
             pareto,truth_samples\n",
        );
        let scene = format!("\"{}\"", self.scene.replace('"', "\"\""));
        for r in &self.rows {
            s.push_str(&format!(
                "{scene},{},{},{},{},{},{},{},{:.4},{:.4},{:.4},{:.5},{:.4},{},{:.6},{:.5},{:.4},{},{:.6},{},{}\n",
                self.width,
                self.height,
                r.setting.shading.name(),
                r.setting.samples,
                r.setting.threads.name(),
                r.threads_used,
                self.frames,
                r.times.median_ms,
                r.times.min_ms,
                r.times.max_ms,
                r.vs_truth.rmse,
                r.vs_truth.max_abs,
                num(r.vs_truth.psnr_db, 4),
                r.vs_truth.off_share,
                r.vs_reference.rmse,
                r.vs_reference.max_abs,
                num(r.vs_reference.psnr_db, 4),
                r.vs_reference.off_share,
                r.pareto,
                self.truth_samples,
            ));
        }
        s
    }
}

/// Writes `tradeoff.md`, `tradeoff.csv`, `tradeoff.png` and `truth.png`
/// into `dir` (made if missing).
pub fn write(report: &Report, dir: &Path) -> Result<Written> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, &e))?;
    let written = Written {
        markdown: dir.join("tradeoff.md"),
        csv: dir.join("tradeoff.csv"),
        plot: dir.join("tradeoff.png"),
        truth: dir.join("truth.png"),
    };
    std::fs::write(&written.markdown, report.markdown())
        .map_err(|e| Error::io(&written.markdown, &e))?;
    std::fs::write(&written.csv, report.csv()).map_err(|e| Error::io(&written.csv, &e))?;
    plot(report, &written.plot)?;
    crate::output::write_png(&report.truth, &written.truth)?;
    Ok(written)
}

/// Registers the embedded font as plotters' `sans-serif` (once).
fn register_font() -> bool {
    static REGISTERED: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *REGISTERED.get_or_init(|| {
        plotters::style::register_font("sans-serif", FontStyle::Normal, FONT_TTF).is_ok()
    })
}

/// Colours of the modes, in [`Shading::ALL`] order.
const MODE_COLORS: [RGBColor; 4] = [
    RGBColor(0xd6, 0x27, 0x28),
    RGBColor(0xff, 0x7f, 0x0e),
    RGBColor(0x2c, 0xa0, 0x2c),
    RGBColor(0x1f, 0x77, 0xb4),
];

/// Where each mode writes its points' labels, in pixels from the point (so
/// that modes whose points coincide still show every label).
const LABEL_OFFSETS: [(i32, i32); 4] = [(8, -26), (8, 12), (-28, -26), (-28, 12)];

/// A log axis range around `values` (positive), padded a little.
fn log_range(values: impl Iterator<Item = f64>) -> std::ops::Range<f64> {
    let (lo, hi) = values
        .filter(|v| v.is_finite() && *v > 0.0)
        .fold((f64::INFINITY, 0.0f64), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if !lo.is_finite() || hi <= 0.0 {
        return 0.1..10.0;
    }
    let (lo, hi) = if hi / lo < 4.0 {
        let mid = (lo * hi).sqrt();
        (mid / 2.0, mid * 2.0)
    } else {
        (lo, hi)
    };
    lo / 1.35..hi * 1.35
}

/// The values `m * 10^k` inside `range` for every mantissa `m`: axis ticks
/// (1, 2, 5) and grid lines (1..=9) of a log axis.
fn decade_points(range: &std::ops::Range<f64>, mantissas: &[f64]) -> Vec<f64> {
    let mut out = Vec::new();
    #[allow(clippy::cast_possible_truncation)]
    let (k_lo, k_hi) = (
        range.start.log10().floor() as i32,
        range.end.log10().ceil() as i32,
    );
    for k in k_lo..=k_hi {
        for m in mantissas {
            let v = m * 10f64.powi(k);
            if range.contains(&v) {
                out.push(v);
            }
        }
    }
    out
}

/// Labelled ticks of a log axis: 1, 2, 5 a decade, or 1, 2, 3, 5, 7 where
/// that gives fewer than four.
fn log_ticks(range: &std::ops::Range<f64>) -> Vec<f64> {
    let ticks = decade_points(range, &[1.0, 2.0, 5.0]);
    if ticks.len() >= 4 {
        ticks
    } else {
        decade_points(range, &[1.0, 2.0, 3.0, 5.0, 7.0])
    }
}

/// A tick label: few digits, no trailing zeros.
fn tick(v: f64) -> String {
    let s = if v >= 100.0 {
        format!("{v:.0}")
    } else if v >= 1.0 {
        format!("{v:.1}")
    } else if v >= 0.01 {
        format!("{v:.3}")
    } else {
        format!("{v:.1e}")
    };
    if s.contains('.') && !s.contains('e') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// Draws time (x, log) against RMSE against ground truth (y, log), one
/// colour a mode, a circle for all threads and a triangle for one, each
/// image labelled with its samples; the Pareto front joined and ringed;
/// the legend in the lower left, where the fewest points fall (the front
/// runs from the upper left to the lower right).
pub fn plot(report: &Report, path: &Path) -> Result<()> {
    let fail = |e: &dyn std::fmt::Display| Error::Encode {
        path: path.to_path_buf(),
        message: format!("cannot draw the plot: {e}"),
    };
    let text = register_font();
    let (w, h) = PLOT_SIZE;
    let mut buf = vec![255u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| fail(&e))?;
        let x_range = log_range(report.rows.iter().map(|r| r.times.median_ms));
        let y_range = log_range(report.rows.iter().map(|r| r.vs_truth.rmse));
        let point = |r: &Row| (r.times.median_ms, r.vs_truth.rmse.max(y_range.start));
        let mut builder = ChartBuilder::on(&root);
        builder.margin(24);
        if text {
            let t = report.truth_samples;
            builder
                .caption(
                    format!(
                        "{} at {}x{}: frame time against error (ground truth: reference, phong, {t}x{t} samples)",
                        Path::new(&report.scene)
                            .file_name()
                            .map_or_else(|| report.scene.clone(), |n| n.to_string_lossy().into_owned()),
                        report.width,
                        report.height
                    ),
                    ("sans-serif", 20),
                )
                .x_label_area_size(56)
                .y_label_area_size(76);
        }
        let grid = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0];
        let x_axis = x_range
            .clone()
            .log_scale()
            .with_key_points(log_ticks(&x_range))
            .with_light_points(decade_points(&x_range, &grid));
        let y_axis = y_range
            .clone()
            .log_scale()
            .with_key_points(log_ticks(&y_range))
            .with_light_points(decade_points(&y_range, &grid));
        let mut chart = builder
            .build_cartesian_2d(x_axis, y_axis)
            .map_err(|e| fail(&e))?;
        let mut mesh = chart.configure_mesh();
        mesh.light_line_style(RGBColor(235, 235, 235));
        if text {
            mesh.x_desc("median frame time of the fast renderer (ms, log scale)")
                .y_desc("RMSE against ground truth (8-bit steps, log scale)")
                .x_label_formatter(&|v| tick(*v))
                .y_label_formatter(&|v| tick(*v))
                .label_style(("sans-serif", 15))
                .axis_desc_style(("sans-serif", 16));
        } else {
            mesh.disable_x_mesh()
                .disable_y_mesh()
                .x_labels(0)
                .y_labels(0);
        }
        mesh.draw().map_err(|e| fail(&e))?;

        // The Pareto front, joined in time order and ringed.
        let mut front: Vec<(f64, f64)> =
            report.rows.iter().filter(|r| r.pareto).map(point).collect();
        front.sort_by(|a, b| a.0.total_cmp(&b.0));
        let front_style = ShapeStyle::from(&BLACK).stroke_width(2);
        let series = chart
            .draw_series(LineSeries::new(front.clone(), front_style))
            .map_err(|e| fail(&e))?;
        if text {
            series
                .label("Pareto front")
                .legend(move |(x, y)| PathElement::new(vec![(x - 8, y), (x + 8, y)], front_style));
        }
        chart
            .draw_series(front.iter().map(|p| Circle::new(*p, 11, front_style)))
            .map_err(|e| fail(&e))?;

        // The settings: colour = mode, circle = all threads, triangle = one.
        for ((shading, color), offset) in
            Shading::ALL.into_iter().zip(MODE_COLORS).zip(LABEL_OFFSETS)
        {
            let rows: Vec<&Row> = report
                .rows
                .iter()
                .filter(|r| r.setting.shading == shading)
                .collect();
            let all = chart
                .draw_series(
                    rows.iter()
                        .filter(|r| r.setting.threads == Threads::All)
                        .map(|r| Circle::new(point(r), 6, color.filled())),
                )
                .map_err(|e| fail(&e))?;
            if text {
                all.label(shading.name()).legend(move |(x, y)| {
                    Rectangle::new([(x - 6, y - 6), (x + 6, y + 6)], color.filled())
                });
            }
            chart
                .draw_series(
                    rows.iter()
                        .filter(|r| r.setting.threads == Threads::One)
                        .map(|r| TriangleMarker::new(point(r), 8, color.filled())),
                )
                .map_err(|e| fail(&e))?;
            if text {
                // One label per image where its thread variants (which share
                // the error) lie close together, else one per point.
                let mut labels: Vec<(u32, f64, f64)> = Vec::new();
                for samples in SAMPLES {
                    let points: Vec<(f64, f64)> = rows
                        .iter()
                        .filter(|r| r.setting.samples == samples)
                        .map(|r| point(r))
                        .collect();
                    let px: Vec<(i32, i32)> =
                        points.iter().map(|p| chart.backend_coord(p)).collect();
                    let close = px.iter().all(|a| {
                        px.iter()
                            .all(|b| (a.0 - b.0).abs() < 40 && (a.1 - b.1).abs() < 12)
                    });
                    if close && !points.is_empty() {
                        #[allow(clippy::cast_precision_loss)]
                        let n = points.len() as f64;
                        let ln_x = points.iter().map(|p| p.0.ln()).sum::<f64>() / n;
                        labels.push((samples, ln_x.exp(), points[0].1));
                    } else {
                        labels.extend(points.iter().map(|p| (samples, p.0, p.1)));
                    }
                }
                chart
                    .draw_series(labels.iter().map(|&(samples, x, y)| {
                        EmptyElement::at((x, y))
                            + Text::new(
                                format!("s{samples}"),
                                offset,
                                ("sans-serif", 14).into_font().color(&color),
                            )
                    }))
                    .map_err(|e| fail(&e))?;
            }
        }
        if text {
            // Legend entries for the marker shapes.
            let grey = RGBColor(90, 90, 90);
            chart
                .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
                .map_err(|e| fail(&e))?
                .label("all threads")
                .legend(move |(x, y)| Circle::new((x, y), 6, grey.filled()));
            chart
                .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
                .map_err(|e| fail(&e))?
                .label("1 thread")
                .legend(move |(x, y)| TriangleMarker::new((x, y), 8, grey.filled()));
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::LowerLeft)
                .background_style(WHITE.mix(0.9))
                .border_style(BLACK)
                .label_font(("sans-serif", 15))
                .draw()
                .map_err(|e| fail(&e))?;
        }
        root.present().map_err(|e| fail(&e))?;
    }
    crate::output::write_png(
        &Frame {
            width: w,
            height: h,
            rgb: buf,
        },
        path,
    )
}

/// `scanline tradeoff`: loads `input`, applies the size, runs with a
/// progress bar and writes the files into `out` (default
/// `tradeoff-<input stem>`), then prints the Markdown table.
pub fn command(
    input: &Path,
    out: Option<&Path>,
    width: Option<u32>,
    height: Option<u32>,
    config: &Config,
) -> Result<Written> {
    let mut loaded = Loaded::from_path(input)?;
    if let Some(w) = width {
        loaded.scene.width = w;
    }
    if let Some(h) = height {
        loaded.scene.height = h;
    }
    loaded.scene.validate()?;
    for w in &loaded.warnings {
        stderrln!("scanline: warning: {w}");
    }
    let dir = out.map_or_else(
        || {
            let stem = input
                .file_stem()
                .map_or_else(|| "scene".into(), |s| s.to_string_lossy().into_owned());
            PathBuf::from(format!("tradeoff-{stem}"))
        },
        Path::to_path_buf,
    );
    let report = run(&loaded, config);
    let written = write(&report, &dir)?;
    stdoutln!("{}", report.markdown());
    for p in [
        &written.markdown,
        &written.csv,
        &written.plot,
        &written.truth,
    ] {
        stderrln!("wrote {}", crate::error::shown(p));
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(t: f64, e: f64) -> Row {
        let err = ImageError {
            rmse: e,
            max_abs: e,
            psnr_db: 0.0,
            off_share: 0.0,
        };
        Row {
            setting: Setting {
                shading: Shading::Phong,
                samples: 1,
                threads: Threads::One,
            },
            threads_used: 1,
            times: FrameTimes {
                median_ms: t,
                min_ms: t,
                max_ms: t,
            },
            vs_truth: err,
            vs_reference: err,
            pareto: false,
        }
    }

    #[test]
    fn pareto_front_keeps_only_undominated_points() {
        let mut rows = vec![
            row(1.0, 10.0),
            row(2.0, 5.0),
            row(2.0, 6.0),
            row(3.0, 5.0),
            row(4.0, 1.0),
        ];
        mark_pareto(&mut rows);
        let front: Vec<bool> = rows.iter().map(|r| r.pareto).collect();
        assert_eq!(front, [true, true, false, false, true]);
    }

    #[test]
    fn errors_in_steps() {
        let rgb = [10u8, 20, 30, 40, 50, 60];
        let same = ImageError::against_bytes(&rgb, &rgb);
        assert_eq!(same.rmse, 0.0);
        assert!(same.psnr_db.is_infinite());
        let other = [10u8, 20, 30, 40, 50, 63];
        let e = ImageError::against_bytes(&rgb, &other);
        assert!((e.rmse - (9.0f64 / 6.0).sqrt()).abs() < 1e-12);
        assert_eq!(e.max_abs, 3.0);
        assert_eq!(e.off_share, 0.5);
        let intensity = [
            [10.4 / 255.0, 20.0 / 255.0, 30.0 / 255.0],
            [40.0 / 255.0, 50.0 / 255.0, 61.5 / 255.0],
        ];
        let e = ImageError::against_intensity(&rgb, &intensity);
        assert!((e.max_abs - 1.5).abs() < 1e-9);
        assert_eq!(e.off_share, 0.5);
    }

    #[test]
    fn median_of_even_and_odd_counts() {
        let ms = |v: &[u64]| {
            v.iter()
                .map(|m| Duration::from_millis(*m))
                .collect::<Vec<_>>()
        };
        let t = FrameTimes::from_durations(&ms(&[5, 1, 3]));
        assert_eq!((t.min_ms, t.median_ms, t.max_ms), (1.0, 3.0, 5.0));
        let t = FrameTimes::from_durations(&ms(&[4, 1, 2, 3]));
        assert_eq!(t.median_ms, 2.5);
    }

    #[test]
    fn every_setting_once() {
        let all = Setting::all();
        assert_eq!(all.len(), 4 * 3 * 2);
        let ids: std::collections::HashSet<String> = all.iter().map(Setting::id).collect();
        assert_eq!(ids.len(), all.len());
    }

    #[test]
    fn log_axes_get_enough_ticks() {
        assert_eq!(
            log_ticks(&(0.9..120.0)),
            [1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0]
        );
        assert_eq!(log_ticks(&(24.0..190.0)), [30.0, 50.0, 70.0, 100.0]);
    }

    #[test]
    fn tick_labels_are_short() {
        assert_eq!(tick(250.0), "250");
        assert_eq!(tick(2.5), "2.5");
        assert_eq!(tick(3.0), "3");
        assert_eq!(tick(0.25), "0.25");
    }

    /// A report of made-up numbers, one row per setting.
    fn synthetic_report() -> Report {
        let mut rows: Vec<Row> = Setting::all()
            .into_iter()
            .enumerate()
            .map(|(k, setting)| {
                let s = f64::from(setting.samples);
                let mode = Shading::ALL
                    .iter()
                    .position(|m| *m == setting.shading)
                    .unwrap_or(0);
                let t = (1.0 + mode as f64 * 0.4)
                    * s
                    * s
                    * if setting.threads == Threads::One {
                        1.9
                    } else {
                        1.0
                    };
                let e = (4.0 - mode as f64) * 2.0 / s + 0.3 + 0.01 * k as f64;
                let mut r = row(t, e);
                r.setting = setting;
                r
            })
            .collect();
        mark_pareto(&mut rows);
        Report {
            scene: "made/up.toml".into(),
            width: 64,
            height: 48,
            frames: 3,
            truth_samples: 8,
            truth_seconds: 1.0,
            reference_seconds: 1.0,
            rows,
            truth: Frame::new(64, 48),
        }
    }

    #[test]
    fn writes_every_file_with_a_row_per_setting() {
        let dir = tempfile::tempdir().unwrap();
        let report = synthetic_report();
        let written = write(&report, dir.path()).unwrap();
        let csv = std::fs::read_to_string(&written.csv).unwrap();
        assert_eq!(csv.lines().count(), 1 + Setting::all().len());
        let md = std::fs::read_to_string(&written.markdown).unwrap();
        for s in Setting::all() {
            assert!(md.contains(&format!("| {} |", s.image_id())), "{}", s.id());
        }
        let png = crate::output::read_png(&written.plot).unwrap();
        assert_eq!((png.width, png.height), PLOT_SIZE);
        assert!(png.rgb.iter().any(|&b| b < 128), "the plot draws something");
        if let Ok(keep) = std::env::var("SCANLINE_KEEP_PLOT") {
            std::fs::copy(&written.plot, keep).unwrap();
        }
    }
}
