//! The growth table of issue 5: frame time against triangle count (10k to
//! 10M, at 1920x1080) and against resolution (0.3 to 33 Mpx, with the 100k
//! mesh), with a fitted growth exponent per axis, as markdown.
//!
//! ```sh
//! cargo run --release --example growth -- [--quick] [--threads T] [--frames N] [--warmup W]
//!     [--min-time S] [--phong] [--axis both|triangles|resolution]
//! ```
//!
//! The meshes are unit UV spheres of exact triangle counts
//! (`scanline::gen::uv_sphere_mesh`), built in memory (no OBJ file), placed
//! by `World::new` (not timed in the frame) and seen by the same camera, so
//! the screen coverage (and so the pixel work) stays the same while only the
//! triangle count changes. A frame is `Renderer::render` with the default
//! options: clear + transform + clip + set up + rasterize + shade, as in
//! `cargo bench --bench raster` and `scanline bench`. Each setting gets
//! at least `W` warm-up frames (and a quarter of `S` seconds of them), then
//! at least `N` timed frames (and `S` seconds of them; median and min
//! reported), so cheap settings get many frames: on a shared machine single
//! frames vary by tens of percent.
//!
//! `--quick` is the smoke test: up to 1M triangles and 8.3 Mpx, 3 frames,
//! 0.3 s.
//! The full run holds up to 10M triangles in memory (about 3.5 GiB peak RSS,
//! printed at the end; check it with `/usr/bin/time -v`).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::hint::black_box;
use std::path::PathBuf;
use std::time::Instant;

use clap::Parser;
use glam::Vec3;
use scanline::gen::{uv_sphere_mesh, uv_sphere_triangles};
use scanline::render::{Loaded, Options, Renderer, Stats, World};
use scanline::scene::{Camera, Material, ModelSpec, Scene, Shading};

#[derive(Parser)]
#[command(about = "Frame time over triangle count and resolution (issue 5's growth table)")]
struct Args {
    /// Reduced set (up to 1M triangles and 3840x2160; 3 frames unless --frames).
    #[arg(long)]
    quick: bool,
    /// Worker threads (0: all cores).
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// Timed frames per setting (default 7, or 3 with --quick).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    frames: Option<u32>,
    /// Untimed warm-up frames per setting.
    #[arg(long, default_value_t = 2)]
    warmup: u32,
    /// Keep timing frames until this many seconds have passed (default 1, or
    /// 0.3 with --quick); warm-up lasts at least a quarter of it.
    #[arg(long, value_name = "S")]
    min_time: Option<f64>,
    /// Also run both axes with Phong shading (flat only by default).
    #[arg(long)]
    phong: bool,
    /// Which axis to run.
    #[arg(long, value_enum, default_value_t = Which::Both)]
    axis: Which,
}

/// The `--axis` choice.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum Which {
    /// Triangle count, then resolution.
    Both,
    /// Triangle count only (10k..10M at 1920x1080).
    Triangles,
    /// Resolution only (0.3..33 Mpx with the 100k mesh).
    Resolution,
}

/// UV sphere segments `(slices, bands)` giving exactly 10k, 100k, 1M and 10M
/// triangles (`2 * slices * (bands - 1)`), quads near square at the equator.
const SPHERES: [(u32, u32); 4] = [(100, 51), (250, 201), (1000, 501), (2500, 2001)];
/// The mesh of the resolution axis: 100k triangles.
const RESOLUTION_MESH: (u32, u32) = SPHERES[1];
/// The resolution of the triangle axis.
const FIXED_RESOLUTION: (u32, u32) = (1920, 1080);
/// 0.3, 0.9, 2.1, 8.3 and 33.2 Mpx.
const RESOLUTIONS: [(u32, u32); 5] = [
    (640, 480),
    (1280, 720),
    (1920, 1080),
    (3840, 2160),
    (7680, 4320),
];

/// One measured setting.
struct Row {
    setting: String,
    triangles: u64,
    pixels: u64,
    median_ms: f64,
    min_ms: f64,
    frames: usize,
    place_ms: f64,
    stats: Stats,
}

#[derive(Clone, Copy, PartialEq)]
enum Axis {
    Triangles,
    Pixels,
}

impl Axis {
    fn size(self, r: &Row) -> f64 {
        match self {
            Axis::Triangles => r.triangles as f64,
            Axis::Pixels => r.pixels as f64,
        }
    }
    fn unit(self) -> &'static str {
        match self {
            Axis::Triangles => "triangle",
            Axis::Pixels => "pixel",
        }
    }
}

fn main() {
    let args = Args::parse();
    let budget = Budget {
        warmup: args.warmup,
        frames: args.frames.unwrap_or(if args.quick { 3 } else { 7 }),
        seconds: args
            .min_time
            .unwrap_or(if args.quick { 0.3 } else { 1.0 })
            .max(0.0),
    };
    let frames = budget.frames;
    let spheres: &[(u32, u32)] = if args.quick { &SPHERES[..3] } else { &SPHERES };
    let resolutions: &[(u32, u32)] = if args.quick {
        &RESOLUTIONS[..4]
    } else {
        &RESOLUTIONS
    };
    let shadings: &[Shading] = if args.phong {
        &[Shading::Flat, Shading::Phong]
    } else {
        &[Shading::Flat]
    };
    let threads = if args.threads == 0 {
        rayon::current_num_threads()
    } else {
        args.threads
    };
    let load_start = loadavg();
    let mut renderer = Renderer::new(args.threads);
    let run = |renderer: &mut Renderer,
               slices: u32,
               bands: u32,
               (w, h): (u32, u32),
               shading: Shading,
               label: String| {
        let loaded = sphere_scene(slices, bands, w, h, shading);
        let start = Instant::now();
        let world = World::new(&loaded, World::needs_vertex_normals(shading));
        let place_ms = start.elapsed().as_secs_f64() * 1e3;
        // The mesh is not needed for rendering: free it before the frames.
        let scene = loaded.scene;
        drop(loaded.meshes);
        eprintln!("{label}: placed in {place_ms:.0} ms, timing");
        let mut row = measure(renderer, &scene, &world, budget);
        eprintln!(
            "{label}: median {:.2} ms over {} frames; RSS now {}, peak so far {}",
            row.median_ms,
            row.frames,
            status_mib("VmRSS:"),
            status_mib("VmHWM:")
        );
        row.setting = label;
        row.place_ms = place_ms;
        row
    };

    let mut tables: Vec<(Axis, Shading, Vec<Row>)> = Vec::new();
    let triangles_axis = args.axis != Which::Resolution;
    let resolution_axis = args.axis != Which::Triangles;
    for &shading in shadings.iter().filter(|_| triangles_axis) {
        let rows = spheres
            .iter()
            .map(|&(s, b)| {
                let label = format!("{} tris", short(uv_sphere_triangles(s, b)));
                run(&mut renderer, s, b, FIXED_RESOLUTION, shading, label)
            })
            .collect();
        tables.push((Axis::Triangles, shading, rows));
    }
    for &shading in shadings.iter().filter(|_| resolution_axis) {
        let (s, b) = RESOLUTION_MESH;
        let loaded = sphere_scene(s, b, 1, 1, shading);
        let start = Instant::now();
        let world = World::new(&loaded, World::needs_vertex_normals(shading));
        let place_ms = start.elapsed().as_secs_f64() * 1e3;
        let rows = resolutions
            .iter()
            .map(|&(w, h)| {
                let mut scene = loaded.scene.clone();
                scene.width = w;
                scene.height = h;
                let label = format!("{w}x{h}");
                eprintln!("{label}: timing");
                let mut row = measure(&mut renderer, &scene, &world, budget);
                row.setting = label;
                row.place_ms = place_ms;
                row
            })
            .collect();
        tables.push((Axis::Pixels, shading, rows));
    }
    let load_end = loadavg();

    println!("# Growth table\n");
    println!(
        "`cargo run --release --example growth --{}{}{}{} --frames {frames} --warmup {} \
         --min-time {}`: {threads} threads; per setting at least {} warm-up frames and \
         {:.2} s of them, then at least {frames} timed frames and {} s of them; \
         load average {load_start} at the start and {load_end} at the end, peak RSS {}.",
        if args.quick { " --quick" } else { "" },
        if args.phong { " --phong" } else { "" },
        match args.axis {
            Which::Both => "",
            Which::Triangles => " --axis triangles",
            Which::Resolution => " --axis resolution",
        },
        if args.threads != 0 {
            format!(" --threads {}", args.threads)
        } else {
            String::new()
        },
        budget.warmup,
        budget.seconds,
        budget.warmup,
        budget.seconds / 4.0,
        budget.seconds,
        status_mib("VmHWM:")
    );
    println!(
        "Meshes: unit UV spheres (`gen::uv_sphere_mesh`), eye at distance 2.94, 45 degree \
         field of view; placement (`World::new`) is not part of the frame time.\n"
    );
    for (axis, shading, rows) in &tables {
        print_table(*axis, *shading, rows);
    }
    // Both axes measure the 100k mesh at 1920x1080: how far apart the two
    // are says how noisy this run was.
    for &shading in shadings {
        let shared = |axis: Axis| {
            tables
                .iter()
                .filter(|t| t.0 == axis && t.1 == shading)
                .flat_map(|t| &t.2)
                .find(|r| {
                    r.triangles == uv_sphere_triangles(RESOLUTION_MESH.0, RESOLUTION_MESH.1)
                        && r.pixels == u64::from(FIXED_RESOLUTION.0 * FIXED_RESOLUTION.1)
                })
                .map(|r| r.median_ms)
        };
        if let (Some(a), Some(b)) = (shared(Axis::Triangles), shared(Axis::Pixels)) {
            println!(
                "Noise check ({}): the setting both axes share (100k triangles at 1920x1080) \
                 took {a:.2} ms and {b:.2} ms (medians), {:.0}% apart.",
                shading.name(),
                100.0 * (a - b).abs() / a.min(b)
            );
        }
    }
}

/// The default scene around one UV sphere, the camera close enough that the
/// sphere fills about a third of a 16:9 frame.
fn sphere_scene(slices: u32, bands: u32, width: u32, height: u32, shading: Shading) -> Loaded {
    let mesh = uv_sphere_mesh(slices, bands, &Material::MODEL_DEFAULT).unwrap();
    let spec = ModelSpec::new(mesh.path.clone());
    let scene = Scene {
        source: PathBuf::from(format!("uv-sphere-{slices}x{bands}")),
        width,
        height,
        shading,
        camera: Camera {
            eye: Vec3::new(0.0, 0.9, 2.8),
            ..Camera::default()
        },
        models: vec![spec],
        ..Scene::default()
    };
    Loaded {
        scene,
        meshes: vec![mesh],
        warnings: Vec::new(),
    }
}

/// How many frames to render per setting.
#[derive(Clone, Copy)]
struct Budget {
    /// Warm-up frames, at least.
    warmup: u32,
    /// Timed frames, at least.
    frames: u32,
    /// Seconds of timed frames, at least (a quarter of it for the warm-up).
    seconds: f64,
}

/// Timed frames stop here even if `Budget::seconds` has not passed.
const MAX_FRAMES: usize = 2000;

fn measure(r: &mut Renderer, scene: &Scene, world: &World, budget: Budget) -> Row {
    let options = Options::default();
    let start = Instant::now();
    let mut warm = 0;
    while warm < budget.warmup || start.elapsed().as_secs_f64() < budget.seconds / 4.0 {
        black_box(r.render(scene, world, &options));
        warm += 1;
    }
    let mut times = Vec::new();
    let mut stats = Stats::default();
    let start = Instant::now();
    while times.len() < MAX_FRAMES
        && (times.len() < budget.frames as usize || start.elapsed().as_secs_f64() < budget.seconds)
    {
        let frame_start = Instant::now();
        let (frame, st) = r.render(scene, world, &options);
        times.push(frame_start.elapsed().as_secs_f64() * 1e3);
        black_box(frame);
        stats = st;
    }
    times.sort_by(f64::total_cmp);
    Row {
        setting: String::new(),
        triangles: stats.triangles_in,
        pixels: u64::from(scene.width) * u64::from(scene.height),
        median_ms: median(&times),
        min_ms: times[0],
        frames: times.len(),
        place_ms: 0.0,
        stats,
    }
}

fn median(sorted: &[f64]) -> f64 {
    let n = sorted.len();
    if n % 2 == 1 {
        sorted[n / 2]
    } else {
        (sorted[n / 2 - 1] + sorted[n / 2]) / 2.0
    }
}

fn print_table(axis: Axis, shading: Shading, rows: &[Row]) {
    match axis {
        Axis::Triangles => println!(
            "## Triangle count, {}x{}, {} shading\n",
            FIXED_RESOLUTION.0,
            FIXED_RESOLUTION.1,
            shading.name()
        ),
        Axis::Pixels => println!(
            "## Resolution, {} triangles, {} shading\n",
            short(uv_sphere_triangles(RESOLUTION_MESH.0, RESOLUTION_MESH.1)),
            shading.name()
        ),
    }
    println!(
        "| setting | triangles | drawn | pixels | samples tested | median ms | min ms \
         | ns per triangle | ns per pixel | local exponent | frames | place ms |"
    );
    println!(
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"
    );
    for (k, r) in rows.iter().enumerate() {
        let local = match k.checked_sub(1).map(|j| &rows[j]) {
            Some(p) => format!(
                "{:.2}",
                (r.median_ms / p.median_ms).ln() / (axis.size(r) / axis.size(p)).ln()
            ),
            None => "-".to_string(),
        };
        println!(
            "| {} | {} | {} | {} | {} | {:.2} | {:.2} | {:.1} | {:.2} | {local} | {} | {:.0} |",
            r.setting,
            group(r.triangles),
            group(r.stats.drawn),
            group(r.pixels),
            group(r.stats.samples_tested),
            r.median_ms,
            r.min_ms,
            r.median_ms * 1e6 / r.triangles as f64,
            r.median_ms * 1e6 / r.pixels as f64,
            r.frames,
            r.place_ms
        );
    }
    println!();
    let pts: Vec<(f64, f64)> = rows.iter().map(|r| (axis.size(r), r.median_ms)).collect();
    let unit = axis.unit();
    let exponents = |time: fn(&Row) -> f64| {
        let logs: Vec<(f64, f64)> = rows
            .iter()
            .map(|r| (axis.size(r).ln(), time(r).ln()))
            .collect();
        let all = format!("{:.2} over all {} points", slope(&logs), logs.len());
        match logs.len() {
            0..=2 => all,
            _ => format!("{all}, {:.2} without the smallest", slope(&logs[1..])),
        }
    };
    println!(
        "Growth exponent (least-squares slope of ln time against ln {unit}s): median \
         {}; min {}.",
        exponents(|r| r.median_ms),
        exponents(|r| r.min_ms)
    );
    let (a, b) = affine(&pts);
    let worst = pts
        .iter()
        .map(|&(n, t)| ((a + b * n) - t).abs() / t)
        .fold(0.0, f64::max);
    let (first, last) = (pts[0].1, pts[pts.len() - 1].1);
    println!(
        "Affine fit (relative least squares), median = a + b * {unit}s: a = {a:.2} ms, \
         b = {:.2} ns per {unit}, worst point off by {:.0}%.",
        b * 1e6,
        worst * 100.0,
    );
    if a < 0.0 {
        println!(
            "The fit needs a negative fixed part: over these points the cost grows faster \
             than linearly in {unit}s (see the local exponents above 1)."
        );
    } else {
        println!(
            "The fixed part a is {:.0}% of the smallest setting's time and {:.0}% of the \
             largest's.",
            100.0 * a / first,
            100.0 * a / last
        );
    }
    if a / first > 0.25 {
        println!(
            "At the small end the fixed part dominates ({}), so the exponent there is \
             below 1; read linearity off the large settings and the affine fit.",
            match axis {
                Axis::Triangles => "the per-pixel work of the fixed frame: clear, shading",
                Axis::Pixels => "the per-triangle work of the fixed mesh: transform, setup",
            }
        );
    }
    println!();
}

/// Least-squares slope of y on x.
fn slope(p: &[(f64, f64)]) -> f64 {
    let n = p.len() as f64;
    let mx = p.iter().map(|q| q.0).sum::<f64>() / n;
    let my = p.iter().map(|q| q.1).sum::<f64>() / n;
    let sxy: f64 = p.iter().map(|q| (q.0 - mx) * (q.1 - my)).sum();
    let sxx: f64 = p.iter().map(|q| (q.0 - mx) * (q.0 - mx)).sum();
    sxy / sxx
}

/// `(a, b)` of `y = a + b x` by least squares of the relative residuals
/// (weights `1 / y^2`), so that decade-spaced points count alike rather than
/// the largest deciding alone.
fn affine(p: &[(f64, f64)]) -> (f64, f64) {
    let (mut s, mut sx, mut sy, mut sxx, mut sxy) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for &(x, y) in p {
        let w = 1.0 / (y * y);
        s += w;
        sx += w * x;
        sy += w * y;
        sxx += w * x * x;
        sxy += w * x * y;
    }
    let b = (s * sxy - sx * sy) / (s * sxx - sx * sx);
    ((sy - b * sx) / s, b)
}

/// 10k, 100k, 1M, 10M.
fn short(n: u64) -> String {
    match n {
        n if n >= 1_000_000 && n % 1_000_000 == 0 => format!("{}M", n / 1_000_000),
        n if n >= 1_000 && n % 1_000 == 0 => format!("{}k", n / 1_000),
        n => n.to_string(),
    }
}

/// 1234567 -> "1,234,567".
fn group(n: u64) -> String {
    let s = n.to_string();
    let mut out = String::new();
    for (k, c) in s.chars().enumerate() {
        if k > 0 && (s.len() - k) % 3 == 0 {
            out.push(',');
        }
        out.push(c);
    }
    out
}

/// The 1, 5 and 15 minute load averages (Linux), or "unknown".
fn loadavg() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|| "unknown".to_string())
}

/// A size of this process from /proc/self/status (Linux; `VmHWM:` is the
/// peak resident set, `VmRSS:` the current one) in MiB, or "unknown".
fn status_mib(key: &str) -> String {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with(key))
                .and_then(|l| l.split_whitespace().nth(1)?.parse::<f64>().ok())
        })
        .map_or_else(
            || "unknown".to_string(),
            |kb| format!("{:.0} MiB", kb / 1024.0),
        )
}
