//! The live preview's headless core (stage: the preview, after frame.rs;
//! SCENE.md "Camera and pixels" for what a valid camera is): the `view`
//! command's arguments, the key map, the orbit camera controller and the
//! view state that turns a loaded scene into the scene of one frame.
//!
//! Everything here is plain functions of plain values, always compiled and
//! tested without a window; `window.rs` (behind the `window` feature) only
//! feeds it minifb's input and shows what it renders. Scripted input
//! (`--keys`) goes through the same [`action_for`] as real key presses, so a
//! test can predict the camera and mode a script ends in by calling these
//! functions.

use std::collections::HashMap;
use std::f64::consts::PI;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use glam::{DVec3, IVec3, Vec3};

use crate::cli::Overrides;
use crate::error::{Error, Result};
use crate::mesh::{Corner, Mesh, Polygon};
use crate::prepare::prepare_with;
use crate::render::{Loaded, World};
use crate::scene::{Camera, Cull, Light, LightKind, Scene, Shading};
use crate::transform::world_from_model;

/// `scanline view`: the command-line arguments.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct ViewArgs {
    /// A scene file (.toml) or a Wavefront model (.obj); default: the bundled model.
    pub input: Option<PathBuf>,
    /// Settings that override the scene (the window opens at this size).
    #[command(flatten)]
    pub overrides: Overrides,
    /// Run this many frames of the event loop, then exit (default: until closed).
    #[arg(long, allow_negative_numbers = true, value_parser = clap::builder::RangedI64ValueParser::<u64>::new().range(1..=1_000_000_000_000))]
    pub frames: Option<u64>,
    /// At exit, write the image the window showed (without the overlay) to this PNG.
    #[arg(long)]
    pub screenshot: Option<PathBuf>,
    /// Scripted key presses, one per frame, e.g. "2 right right +" (see docs/window.md).
    #[arg(long, allow_hyphen_values = true)]
    pub keys: Option<String>,
    /// At exit, print the final size, modes, camera and lights to stdout as scene TOML.
    #[arg(long)]
    pub print_state: bool,
}

/// What the window loop is asked to do, from [`ViewArgs`].
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// Keys applied one per frame from the first frame on.
    pub keys: Vec<Key>,
    /// Frames to run, or until the window is closed.
    pub frames: Option<u64>,
    /// Where to write the final image.
    pub screenshot: Option<PathBuf>,
    /// Print the final state as scene TOML.
    pub print_state: bool,
    /// What screenshots taken with P are named after (`<stem>-view-001.png`).
    pub stem: String,
    /// The window title.
    pub title: String,
}

/// Runs `scanline view`: loads the scene, then opens the window (or says
/// why it cannot).
pub fn main(args: &ViewArgs) -> Result<()> {
    if !cfg!(feature = "window") {
        return Err(Error::Window(
            "this scanline was built without the `window` feature; rebuild it with default \
             features (cargo build --features window), or use `scanline render`"
                .into(),
        ));
    }
    let keys = match &args.keys {
        Some(script) => parse_keys(script)?,
        None => Vec::new(),
    };
    // A screenshot that cannot be written is said before the window opens.
    if let Some(path) = &args.screenshot {
        crate::output::check_output_folder("--screenshot", path)?;
    }
    let mut loaded = match &args.input {
        Some(path) => Loaded::from_path(path)?,
        None => crate::cli::default_model()?,
    };
    args.overrides.apply(&mut loaded.scene);
    loaded.scene.validate()?;
    for w in &loaded.warnings {
        stderrln!("scanline: warning: {w}");
    }
    let shown = args
        .input
        .clone()
        .unwrap_or_else(|| PathBuf::from(crate::cli::DEFAULT_MODEL_NAME));
    let stem = shown
        .file_stem()
        .map_or_else(|| "scanline".into(), |s| s.to_string_lossy().into_owned());
    if let Some(frames) = args.frames {
        if (keys.len() as u64) > frames {
            stderrln!(
                "scanline: warning: --keys: only the first {frames} of {} keys are applied (one a frame, --frames {frames})",
                keys.len()
            );
        }
    }
    let plan = Plan {
        keys,
        frames: args.frames,
        screenshot: args.screenshot.clone(),
        print_state: args.print_state,
        stem,
        title: format!("scanline view: {}", shown.display()),
    };
    run_window(loaded, &plan)
}

#[cfg(feature = "window")]
fn run_window(loaded: Loaded, plan: &Plan) -> Result<()> {
    crate::window::run(&loaded, plan)
}

#[cfg(not(feature = "window"))]
fn run_window(_loaded: Loaded, _plan: &Plan) -> Result<()> {
    Err(Error::Window("built without the `window` feature".into()))
}

/// A key the preview reacts to, independent of the window library.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Key {
    /// `1`
    One,
    /// `2`
    Two,
    /// `3`
    Three,
    /// `4`
    Four,
    /// `C`
    C,
    /// `M`
    M,
    /// `L`
    L,
    /// `P`
    P,
    /// `H`
    H,
    /// `Q`
    Q,
    /// Escape
    Escape,
    /// `R`
    R,
    /// `W`
    W,
    /// `A`
    A,
    /// `S`
    S,
    /// `D`
    D,
    /// Left arrow
    Left,
    /// Right arrow
    Right,
    /// Up arrow
    Up,
    /// Down arrow
    Down,
    /// `+` (or `=`, and the keypad's `+`)
    Plus,
    /// `-` (and the keypad's `-`)
    Minus,
}

impl Key {
    /// Every key, in the order of [`Key::name`]'s table.
    pub const ALL: [Key; 22] = [
        Key::One,
        Key::Two,
        Key::Three,
        Key::Four,
        Key::C,
        Key::M,
        Key::L,
        Key::P,
        Key::H,
        Key::Q,
        Key::Escape,
        Key::R,
        Key::W,
        Key::A,
        Key::S,
        Key::D,
        Key::Left,
        Key::Right,
        Key::Up,
        Key::Down,
        Key::Plus,
        Key::Minus,
    ];

    /// The name `--keys` uses for the key.
    pub fn name(self) -> &'static str {
        match self {
            Key::One => "1",
            Key::Two => "2",
            Key::Three => "3",
            Key::Four => "4",
            Key::C => "c",
            Key::M => "m",
            Key::L => "l",
            Key::P => "p",
            Key::H => "h",
            Key::Q => "q",
            Key::Escape => "esc",
            Key::R => "r",
            Key::W => "w",
            Key::A => "a",
            Key::S => "s",
            Key::D => "d",
            Key::Left => "left",
            Key::Right => "right",
            Key::Up => "up",
            Key::Down => "down",
            Key::Plus => "+",
            Key::Minus => "-",
        }
    }

    /// Parses a `--keys` name (case-insensitive; also `escape`, `plus`,
    /// `minus`, `=`).
    pub fn parse(s: &str) -> Option<Key> {
        let s = s.to_ascii_lowercase();
        match s.as_str() {
            "escape" => Some(Key::Escape),
            "plus" | "=" => Some(Key::Plus),
            "minus" => Some(Key::Minus),
            _ => Key::ALL.into_iter().find(|k| k.name() == s),
        }
    }

    /// Whether holding the key moves the camera (so the frame is drawn at
    /// preview quality while it is held).
    pub fn moves_camera(self) -> bool {
        matches!(
            action_for(self),
            Some(Action::Orbit { .. } | Action::Zoom(_) | Action::Pan { .. })
        )
    }
}

/// Parses a `--keys` script: names separated by spaces or commas.
pub fn parse_keys(script: &str) -> Result<Vec<Key>> {
    script
        .split(|c: char| c.is_whitespace() || c == ',')
        .filter(|t| !t.is_empty())
        .map(|t| {
            Key::parse(t).ok_or_else(|| Error::Flag {
                flag: "--keys".into(),
                message: format!(
                    "unknown key `{t}`; known: {}",
                    Key::ALL.map(Key::name).join(" ")
                ),
            })
        })
        .collect()
}

/// Degrees the arrow keys turn the model by, a press.
pub const ORBIT_STEP_DEG: f64 = 10.0;
/// Radians a pixel of mouse drag turns the model by.
pub const ORBIT_RAD_PER_PX: f64 = 0.01;
/// `+` brings the eye this factor closer to the target (`-` the inverse).
pub const ZOOM_STEP: f64 = 0.8;
/// One notch of the mouse wheel brings the eye this factor closer.
pub const WHEEL_STEP: f64 = 0.9;
/// WASD pan by this fraction of the view's height at the target.
pub const PAN_STEP: f64 = 0.1;
/// Orbiting keeps the view at least this far (degrees) from the up axis,
/// so `up` is never parallel to the view direction.
pub const MIN_POLAR_DEG: f64 = 1.0;
/// Intensity of the headlight (L), white, not attenuated.
pub const HEADLIGHT_INTENSITY: f32 = 0.5;

/// What a key does.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Action {
    /// Switch the shading mode.
    Shading(Shading),
    /// Culling auto -> back -> none -> auto.
    CycleCull,
    /// Samples 1 -> 2 -> 4 -> 1 (per pixel side).
    CycleSamples,
    /// A point light at the eye, on or off.
    ToggleHeadlight,
    /// Write a PNG named after the model.
    Screenshot,
    /// Overlay (frame time, counters, modes, key help) on or off.
    ToggleOverlay,
    /// Close the window.
    Quit,
    /// The scene's own camera again.
    Reset,
    /// Orbit the eye around the target ([`Orbit::orbit`], radians).
    Orbit {
        /// Eye to the right (> 0) around the up axis.
        yaw: f64,
        /// Eye up (> 0) towards the up axis.
        pitch: f64,
    },
    /// Multiply the eye's distance to the target ([`Orbit::zoom`]).
    Zoom(f64),
    /// Move eye and target together ([`Orbit::pan`], view heights).
    Pan {
        /// Along the camera's right.
        right: f64,
        /// Along the camera's up.
        up: f64,
    },
}

/// The key map. The arrows turn the model as a drag does (right arrow =
/// drag to the right: the eye orbits to the left); WASD move the camera.
pub fn action_for(key: Key) -> Option<Action> {
    let step = ORBIT_STEP_DEG.to_radians();
    Some(match key {
        Key::One => Action::Shading(Shading::Flat),
        Key::Two => Action::Shading(Shading::Faceted),
        Key::Three => Action::Shading(Shading::Gouraud),
        Key::Four => Action::Shading(Shading::Phong),
        Key::C => Action::CycleCull,
        Key::M => Action::CycleSamples,
        Key::L => Action::ToggleHeadlight,
        Key::P => Action::Screenshot,
        Key::H => Action::ToggleOverlay,
        Key::Q | Key::Escape => Action::Quit,
        Key::R => Action::Reset,
        Key::Left => Action::Orbit {
            yaw: step,
            pitch: 0.0,
        },
        Key::Right => Action::Orbit {
            yaw: -step,
            pitch: 0.0,
        },
        Key::Up => Action::Orbit {
            yaw: 0.0,
            pitch: -step,
        },
        Key::Down => Action::Orbit {
            yaw: 0.0,
            pitch: step,
        },
        Key::Plus => Action::Zoom(ZOOM_STEP),
        Key::Minus => Action::Zoom(1.0 / ZOOM_STEP),
        Key::W => Action::Pan {
            right: 0.0,
            up: PAN_STEP,
        },
        Key::S => Action::Pan {
            right: 0.0,
            up: -PAN_STEP,
        },
        Key::A => Action::Pan {
            right: -PAN_STEP,
            up: 0.0,
        },
        Key::D => Action::Pan {
            right: PAN_STEP,
            up: 0.0,
        },
    })
}

/// A mouse drag of (`dx_px`, `dy_px`) pixels (y down): turns the model with
/// the pointer, or with `pan` moves it with the pointer, in a window
/// `height_px` tall.
pub fn drag_action(dx_px: f64, dy_px: f64, pan: bool, height_px: f64) -> Action {
    if pan {
        // The model follows the pointer: the camera moves the other way.
        let h = height_px.max(1.0);
        Action::Pan {
            right: -dx_px / h,
            up: dy_px / h,
        }
    } else {
        Action::Orbit {
            yaw: -dx_px * ORBIT_RAD_PER_PX,
            pitch: dy_px * ORBIT_RAD_PER_PX,
        }
    }
}

/// The wheel turned by `notches` (> 0 away from the user): zoom in.
pub fn wheel_action(notches: f64) -> Action {
    Action::Zoom(WHEEL_STEP.powf(notches))
}

/// The key help, as (keys, what they do): the overlay and docs/window.md
/// show this table.
pub const HELP: [(&str, &str); 12] = [
    ("drag, arrows", "turn the model"),
    ("wheel, + -", "zoom"),
    ("shift-drag, WASD", "pan"),
    ("R", "reset the camera"),
    ("1 2 3 4", "flat faceted gouraud phong"),
    ("C", "culling auto/back/none"),
    ("M", "samples 1/2/4"),
    ("L", "headlight on/off"),
    ("P", "screenshot PNG"),
    ("H", "overlay on/off"),
    ("click", "explain the pixel (terminal)"),
    ("Esc, Q", "quit"),
];

/// The orbit camera controller: the eye moves on a sphere around the
/// target, with the scene camera's `up` as the pole.
///
/// Every operation computes in f64 and keeps the camera valid by the
/// contract (eye != target, `up` not parallel to the view): orbiting keeps
/// the view at least [`MIN_POLAR_DEG`] from the pole, zooming keeps the
/// distance within bounds, and a result that would still be invalid after
/// rounding to f32 is refused (the camera stays as it was).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Orbit {
    /// The scene's camera (R returns to it).
    pub home: Camera,
    /// The current camera; its `up`, fov and planes are always `home`'s.
    pub camera: Camera,
}

impl Orbit {
    /// A controller starting at (and resetting to) `home`.
    pub fn new(home: Camera) -> Orbit {
        Orbit { home, camera: home }
    }

    /// Back to the scene's camera.
    pub fn reset(&mut self) -> bool {
        let changed = self.camera != self.home;
        self.camera = self.home;
        changed
    }

    fn pole(&self) -> DVec3 {
        self.home.up.as_dvec3().normalize()
    }

    fn distance_bounds(&self) -> (f64, f64) {
        let home = (self.home.eye.as_dvec3() - self.home.target.as_dvec3()).length();
        let far = f64::from(self.home.far);
        (home * 1e-3, home.max(far.min(home * 100.0)))
    }

    /// Orbits the eye around the target: `yaw` radians around the pole
    /// (> 0: the eye moves to the camera's right), `pitch` radians towards
    /// the pole (> 0: the eye moves up), keeping the polar angle within
    /// [`MIN_POLAR_DEG`, 180 - `MIN_POLAR_DEG`].
    pub fn orbit(&mut self, yaw: f64, pitch: f64) -> bool {
        let pole = self.pole();
        let target = self.camera.target.as_dvec3();
        let offset = self.camera.eye.as_dvec3() - target;
        let d = offset.length();
        // Step 1: spherical coordinates of the eye: polar angle from the
        // pole and the unit horizontal direction h.
        let polar = (offset.dot(pole) / d).clamp(-1.0, 1.0).acos();
        let horizontal = offset - pole * offset.dot(pole);
        let h = if horizontal.length() > d * 1e-9 {
            horizontal.normalize()
        } else {
            pole.any_orthonormal_vector()
        };
        // Step 2: yaw rotates h about the pole (right-handed; pole x h is
        // the camera's right, so yaw > 0 moves the eye right).
        let h = h * yaw.cos() + pole.cross(h) * yaw.sin();
        // Step 3: pitch decreases the polar angle, clamped off the pole.
        let min = MIN_POLAR_DEG.to_radians();
        let polar = (polar - pitch).clamp(min, PI - min);
        let eye = target + (pole * polar.cos() + h * polar.sin()) * d;
        self.try_set(eye, target)
    }

    /// Multiplies the eye's distance to the target by `factor` (< 1: closer),
    /// within 1/1000 of the scene camera's distance and the far plane (or
    /// 100 times that distance, whichever is nearer, but never closer than
    /// the scene camera's own distance).
    pub fn zoom(&mut self, factor: f64) -> bool {
        let target = self.camera.target.as_dvec3();
        let offset = self.camera.eye.as_dvec3() - target;
        let d = offset.length();
        let (lo, hi) = self.distance_bounds();
        let wanted = (d * factor).clamp(lo, hi);
        self.try_set(target + offset * (wanted / d), target)
    }

    /// Moves eye and target together by `right` and `up` view heights at the
    /// target (one view height is `2 d tan(fov_y / 2)` world units).
    pub fn pan(&mut self, right: f64, up: f64) -> bool {
        let eye = self.camera.eye.as_dvec3();
        let target = self.camera.target.as_dvec3();
        let forward = (target - eye).normalize();
        let cam_right = forward.cross(self.pole()).normalize();
        let cam_up = cam_right.cross(forward);
        let height = 2.0
            * (eye - target).length()
            * (f64::from(self.camera.fov_y_deg) / 2.0).to_radians().tan();
        let delta = (cam_right * right + cam_up * up) * height;
        self.try_set(eye + delta, target + delta)
    }

    fn try_set(&mut self, eye: DVec3, target: DVec3) -> bool {
        let candidate = Camera {
            eye: eye.as_vec3(),
            target: target.as_vec3(),
            ..self.camera
        };
        if candidate == self.camera || !camera_is_valid(&candidate) {
            return false;
        }
        self.camera = candidate;
        true
    }
}

/// Whether `camera` passes the scene file's own camera rules (SCENE.md:
/// a zero `up`, `eye == target`, `up` parallel to the view are errors).
pub fn camera_is_valid(camera: &Camera) -> bool {
    let finite = [camera.eye, camera.target, camera.up]
        .iter()
        .all(|v| v.is_finite());
    finite
        && Scene {
            camera: *camera,
            lights: Vec::new(),
            ..Scene::default()
        }
        .validate()
        .is_ok()
}

/// The next of samples 1, 2, 4 after `samples` (4 and above go back to 1).
pub fn next_samples(samples: u32) -> u32 {
    [1, 2, 4].into_iter().find(|&s| s > samples).unwrap_or(1)
}

/// Culling auto -> back -> none -> auto.
pub fn next_cull(cull: Cull) -> Cull {
    match cull {
        Cull::Auto => Cull::Back,
        Cull::Back => Cull::None,
        Cull::None => Cull::Auto,
    }
}

/// What applying an action asks of the window.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Effect {
    /// Nothing changed.
    Nothing,
    /// The image changed: render again.
    Render,
    /// Only the overlay changed: draw it again over the same image.
    Overlay,
    /// Write a screenshot.
    Screenshot,
    /// Close the window.
    Quit,
}

/// How a frame is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quality {
    /// The view's samples at the window's size.
    Full,
    /// One sample a pixel at 1/`divisor` of the window's size (while moving).
    Preview {
        /// 1, 2 or 4.
        divisor: u32,
    },
}

/// Everything the user can change.
#[derive(Debug, Clone, PartialEq)]
pub struct ViewState {
    /// The camera.
    pub orbit: Orbit,
    /// Shading mode.
    pub shading: Shading,
    /// Culling mode.
    pub cull: Cull,
    /// Samples per pixel side.
    pub samples: u32,
    /// Whether the headlight (a point light at the eye) is on.
    pub headlight: bool,
    /// Whether the overlay is shown.
    pub overlay: bool,
}

impl ViewState {
    /// The state a scene opens in: its camera and modes, headlight off,
    /// overlay on.
    pub fn new(scene: &Scene) -> ViewState {
        ViewState {
            orbit: Orbit::new(scene.camera),
            shading: scene.shading,
            cull: scene.cull,
            samples: scene.samples,
            headlight: false,
            overlay: true,
        }
    }

    /// Applies one action.
    pub fn apply(&mut self, action: Action) -> Effect {
        let render_if = |changed: bool| {
            if changed {
                Effect::Render
            } else {
                Effect::Nothing
            }
        };
        match action {
            Action::Shading(s) => {
                let changed = self.shading != s;
                self.shading = s;
                render_if(changed)
            }
            Action::CycleCull => {
                self.cull = next_cull(self.cull);
                Effect::Render
            }
            Action::CycleSamples => {
                self.samples = next_samples(self.samples);
                Effect::Render
            }
            Action::ToggleHeadlight => {
                self.headlight = !self.headlight;
                Effect::Render
            }
            Action::Screenshot => Effect::Screenshot,
            Action::ToggleOverlay => {
                self.overlay = !self.overlay;
                Effect::Overlay
            }
            Action::Quit => Effect::Quit,
            Action::Reset => render_if(self.orbit.reset()),
            Action::Orbit { yaw, pitch } => render_if(self.orbit.orbit(yaw, pitch)),
            Action::Zoom(f) => render_if(self.orbit.zoom(f)),
            Action::Pan { right, up } => render_if(self.orbit.pan(right, up)),
        }
    }

    /// Applies the actions of `keys` in order (as `--keys` does, one a
    /// frame); returns whether a Quit came (the keys after it are not
    /// applied).
    pub fn apply_keys(&mut self, keys: &[Key]) -> bool {
        for &k in keys {
            if let Some(a) = action_for(k) {
                if self.apply(a) == Effect::Quit {
                    return true;
                }
            }
        }
        false
    }

    /// The headlight: a white point light at the eye.
    pub fn headlight(&self) -> Light {
        Light {
            kind: LightKind::Point(self.orbit.camera.eye),
            intensity: Vec3::splat(HEADLIGHT_INTENSITY),
            attenuation: [1.0, 0.0, 0.0],
        }
    }

    /// The scene of one frame: `base` with this state's camera, modes and
    /// lights, `width` x `height` pixels (at full quality), or a preview.
    pub fn scene(&self, base: &Scene, width: u32, height: u32, quality: Quality) -> Scene {
        let mut scene = base.clone();
        scene.camera = self.orbit.camera;
        scene.shading = self.shading;
        scene.cull = self.cull;
        if self.headlight {
            scene.lights.push(self.headlight());
        }
        match quality {
            Quality::Full => {
                scene.width = width;
                scene.height = height;
                scene.samples = self.samples;
            }
            Quality::Preview { divisor } => {
                let d = divisor.max(1);
                scene.width = width.div_ceil(d).max(1);
                scene.height = height.div_ceil(d).max(1);
                scene.samples = 1;
            }
        }
        scene
    }
}

/// Scenes with more triangles than this are drawn from a simplified copy
/// while the camera moves ([`preview_world`]).
pub const PREVIEW_TRIANGLES: usize = 60_000;

/// Triangles of `mesh` once its polygons are fanned (`count - 2` each).
pub fn triangle_count(mesh: &Mesh) -> usize {
    mesh.polygons
        .iter()
        .map(|p| p.count.saturating_sub(2) as usize)
        .sum()
}

/// Vertex clustering (Rossignac and Borrel): the bounding box is cut into
/// cubes, `cells` along its largest extent; the vertices in one cube merge
/// into their mean, and polygons that collapse to fewer than three
/// distinct corners are dropped. File normals are dropped too (the crease
/// angle smooths the result). Materials stay.
pub fn decimate(mesh: &Mesh, cells: u32) -> Mesh {
    let (lo, hi) = mesh.bounds();
    let extent = f64::from((hi - lo).max_element()).max(f64::MIN_POSITIVE);
    let cell = extent / f64::from(cells.max(1));
    // Step 1: every vertex to its cube's cluster; clusters keep sums.
    let mut cluster_of: HashMap<IVec3, u32> = HashMap::new();
    let mut sums: Vec<(DVec3, f64)> = Vec::new();
    let remap: Vec<u32> = mesh
        .positions
        .iter()
        .map(|p| {
            #[allow(clippy::cast_possible_truncation)]
            let key = ((p.as_dvec3() - lo.as_dvec3()) / cell).floor().as_ivec3();
            let next = u32::try_from(sums.len()).unwrap_or(u32::MAX);
            let id = *cluster_of.entry(key).or_insert(next);
            if id == next {
                sums.push((DVec3::ZERO, 0.0));
            }
            if let Some(s) = sums.get_mut(id as usize) {
                s.0 += p.as_dvec3();
                s.1 += 1.0;
            }
            id
        })
        .collect();
    // Step 2: polygons over the clusters, repeated corners removed.
    let mut corners = Vec::new();
    let mut polygons = Vec::new();
    let mut ids: Vec<u32> = Vec::new();
    for poly in &mesh.polygons {
        ids.clear();
        for c in mesh.corners_of(poly) {
            let id = remap[c.position as usize];
            if ids.last() != Some(&id) {
                ids.push(id);
            }
        }
        while ids.len() > 1 && ids.first() == ids.last() {
            ids.pop();
        }
        let mut distinct = ids.clone();
        distinct.sort_unstable();
        distinct.dedup();
        if distinct.len() < 3 {
            continue;
        }
        let first = u32::try_from(corners.len()).unwrap_or(u32::MAX);
        corners.extend(ids.iter().map(|&position| Corner {
            position,
            normal: None,
        }));
        polygons.push(Polygon {
            first,
            count: u32::try_from(ids.len()).unwrap_or(u32::MAX),
            material: poly.material,
            line: poly.line,
        });
    }
    Mesh {
        path: mesh.path.clone(),
        positions: sums.iter().map(|(s, n)| (*s / *n).as_vec3()).collect(),
        normals: Vec::new(),
        corners,
        polygons,
        materials: mesh.materials.clone(),
        warnings: Vec::new(),
    }
}

/// A copy of `mesh` with about `target` triangles or fewer (a few passes
/// of [`decimate`], the grid sized from the last count).
pub fn simplify(mesh: &Mesh, target: usize) -> Mesh {
    // A closed surface `n` cubes across has about 2 pi n^2 triangles.
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let mut cells = ((target as f64 / (2.0 * PI)).sqrt() as u32).max(2);
    let mut best = decimate(mesh, cells);
    for _ in 0..4 {
        let n = triangle_count(&best);
        if n <= target || cells <= 2 {
            break;
        }
        let shrink = (target as f64 / n as f64).sqrt() * 0.95;
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let smaller = ((f64::from(cells) * shrink) as u32).clamp(2, cells - 1);
        cells = smaller;
        best = decimate(mesh, cells);
    }
    best
}

/// The world drawn while the camera moves, for scenes of more than
/// [`PREVIEW_TRIANGLES`] triangles: each model simplified to its share of
/// that budget, placed with the original model's matrix (so it sits where
/// the model does), with vertex normals. `None` for smaller scenes.
pub fn preview_world(loaded: &Loaded) -> Option<World> {
    let total: usize = loaded.meshes.iter().map(triangle_count).sum();
    if total <= PREVIEW_TRIANGLES {
        return None;
    }
    let models = loaded
        .scene
        .models
        .iter()
        .zip(&loaded.meshes)
        .map(|(spec, mesh)| {
            let share = PREVIEW_TRIANGLES * triangle_count(mesh) / total;
            let simple = simplify(mesh, share.max(16));
            prepare_with(
                &world_from_model(spec, mesh),
                spec.crease_deg,
                &simple,
                true,
            )
        })
        .collect();
    Some(World {
        models,
        vertex_normals: true,
    })
}

/// The parts of `scene` the preview changes, as scene-file TOML (numbers
/// printed exactly: an f32 widened to f64 prints as its exact value, so the
/// text reads back to the same bits).
pub fn state_toml(scene: &Scene) -> String {
    fn v3(v: Vec3) -> String {
        format!("[{}, {}, {}]", num(v.x), num(v.y), num(v.z))
    }
    /// The shortest decimal that reads back (as the scene reader reads it:
    /// an f64 rounded to f32) to `x`, else `x` widened to f64 exactly.
    fn num(x: f32) -> String {
        let short = format!("{x:?}");
        #[allow(clippy::cast_possible_truncation)]
        let back = short.parse::<f64>().map(|y| y as f32);
        if back.is_ok_and(|y| y.to_bits() == x.to_bits()) {
            short
        } else {
            format!("{:?}", f64::from(x))
        }
    }
    let c = &scene.camera;
    let mut s = String::new();
    let _ = writeln!(s, "width = {}", scene.width);
    let _ = writeln!(s, "height = {}", scene.height);
    let _ = writeln!(s, "shading = \"{}\"", scene.shading.name());
    let _ = writeln!(s, "cull = \"{}\"", scene.cull.name());
    let _ = writeln!(s, "samples = {}", scene.samples);
    let _ = writeln!(s, "background = {}", v3(scene.background));
    let _ = writeln!(s, "ambient = {}", v3(scene.ambient));
    let _ = writeln!(s, "\n[camera]");
    let _ = writeln!(s, "eye = {}", v3(c.eye));
    let _ = writeln!(s, "target = {}", v3(c.target));
    let _ = writeln!(s, "up = {}", v3(c.up));
    let _ = writeln!(s, "fov_y_deg = {}", num(c.fov_y_deg));
    let _ = writeln!(s, "near = {}", num(c.near));
    let _ = writeln!(s, "far = {}", num(c.far));
    if scene.lights.is_empty() {
        // An empty array of tables cannot follow [camera]; say it inline.
        s.insert_str(0, "light = []\n");
    }
    for light in &scene.lights {
        let _ = writeln!(s, "\n[[light]]");
        match light.kind {
            LightKind::Point(p) => {
                let _ = writeln!(s, "position = {}", v3(p));
            }
            LightKind::Directional(d) => {
                let _ = writeln!(s, "direction = {}", v3(d));
            }
        }
        let _ = writeln!(s, "intensity = {}", v3(light.intensity));
        let _ = writeln!(s, "attenuation = {}", v3(Vec3::from(light.attenuation)));
    }
    s
}

/// The first `<stem>-view-NNN.png` (from 001) that does not exist in `dir`.
pub fn screenshot_path(dir: &Path, stem: &str) -> PathBuf {
    let mut n = 1u32;
    loop {
        let p = dir.join(format!("{stem}-view-{n:03}.png"));
        if !p.exists() || n == u32::MAX {
            return p;
        }
        n += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cam() -> Camera {
        Camera::default()
    }

    fn close(a: Vec3, b: Vec3, eps: f32) -> bool {
        (a - b).abs().max_element() <= eps
    }

    #[test]
    fn every_key_has_an_action_and_a_name_that_parses_back() {
        for k in Key::ALL {
            assert!(action_for(k).is_some(), "{k:?}");
            assert_eq!(Key::parse(k.name()), Some(k));
            assert_eq!(Key::parse(&k.name().to_uppercase()), Some(k));
        }
    }

    #[test]
    fn key_map_follows_the_issue() {
        assert_eq!(action_for(Key::One), Some(Action::Shading(Shading::Flat)));
        assert_eq!(
            action_for(Key::Two),
            Some(Action::Shading(Shading::Faceted))
        );
        assert_eq!(
            action_for(Key::Three),
            Some(Action::Shading(Shading::Gouraud))
        );
        assert_eq!(action_for(Key::Four), Some(Action::Shading(Shading::Phong)));
        assert_eq!(action_for(Key::C), Some(Action::CycleCull));
        assert_eq!(action_for(Key::M), Some(Action::CycleSamples));
        assert_eq!(action_for(Key::L), Some(Action::ToggleHeadlight));
        assert_eq!(action_for(Key::P), Some(Action::Screenshot));
        assert_eq!(action_for(Key::H), Some(Action::ToggleOverlay));
        assert_eq!(action_for(Key::Q), Some(Action::Quit));
        assert_eq!(action_for(Key::Escape), Some(Action::Quit));
        assert_eq!(action_for(Key::R), Some(Action::Reset));
        for k in [
            Key::Left,
            Key::Right,
            Key::Up,
            Key::Down,
            Key::Plus,
            Key::Minus,
            Key::W,
            Key::A,
            Key::S,
            Key::D,
        ] {
            assert!(k.moves_camera(), "{k:?}");
        }
        assert!(!Key::Two.moves_camera());
    }

    #[test]
    fn scripts_parse_and_unknown_keys_name_the_flag() {
        assert_eq!(
            parse_keys("2 right right +").unwrap(),
            vec![Key::Two, Key::Right, Key::Right, Key::Plus]
        );
        assert_eq!(
            parse_keys(" Esc,plus  minus ").unwrap(),
            vec![Key::Escape, Key::Plus, Key::Minus]
        );
        assert_eq!(parse_keys("").unwrap(), vec![]);
        let err = parse_keys("2 jump").unwrap_err().to_string();
        assert!(err.starts_with("--keys: unknown key `jump`"), "{err}");
    }

    #[test]
    fn orbit_keeps_distance_target_and_up() {
        let mut o = Orbit::new(cam());
        let d0 = (cam().eye - cam().target).length();
        for _ in 0..50 {
            assert!(o.orbit(0.3, 0.2) || o.orbit(0.3, 0.0));
            let c = o.camera;
            assert!(((c.eye - c.target).length() - d0).abs() < 1e-4);
            assert_eq!(c.target, cam().target);
            assert_eq!(c.up, cam().up);
            assert!(camera_is_valid(&c));
        }
    }

    #[test]
    fn yaw_moves_the_eye_to_the_right_and_pitch_up() {
        let home = Camera {
            eye: Vec3::new(0.0, 0.0, 5.0),
            ..cam()
        };
        // Looking down -Z with +Y up, the camera's right is +X.
        let mut o = Orbit::new(home);
        o.orbit(90f64.to_radians(), 0.0);
        assert!(
            close(o.camera.eye, Vec3::new(5.0, 0.0, 0.0), 1e-5),
            "{:?}",
            o.camera.eye
        );
        let mut o = Orbit::new(home);
        o.orbit(0.0, 30f64.to_radians());
        let e = o.camera.eye;
        assert!(
            close(e, Vec3::new(0.0, 2.5, 5.0 * 0.75f32.sqrt()), 1e-5),
            "{e:?}"
        );
    }

    #[test]
    fn right_arrow_turns_the_model_like_a_drag_to_the_right() {
        let mut by_key = ViewState::new(&Scene::default());
        by_key.apply(action_for(Key::Right).unwrap());
        let mut by_drag = ViewState::new(&Scene::default());
        let px = ORBIT_STEP_DEG.to_radians() / ORBIT_RAD_PER_PX;
        by_drag.apply(drag_action(px, 0.0, false, 600.0));
        assert!(close(
            by_key.orbit.camera.eye,
            by_drag.orbit.camera.eye,
            1e-5
        ));
        // The eye went to the camera's left (-X for the default camera).
        assert!(by_key.orbit.camera.eye.x < Camera::default().eye.x);
    }

    #[test]
    fn pitch_stops_short_of_the_pole() {
        for dir in [1.0, -1.0] {
            let mut o = Orbit::new(cam());
            for _ in 0..100 {
                o.orbit(0.0, dir * 0.5);
            }
            let c = o.camera;
            assert!(camera_is_valid(&c), "{c:?}");
            let view = (c.target - c.eye).normalize().as_dvec3();
            let angle = view.angle_between(c.up.as_dvec3()).to_degrees();
            assert!(
                (angle - 180.0).abs() >= MIN_POLAR_DEG - 1e-3 && angle >= MIN_POLAR_DEG - 1e-3,
                "{angle}"
            );
            // Yawing there still works and stays valid.
            assert!(o.orbit(1.0, 0.0));
            assert!(camera_is_valid(&o.camera));
        }
    }

    #[test]
    fn zoom_scales_the_distance_and_never_reaches_the_target() {
        let mut o = Orbit::new(cam());
        let d0 = (cam().eye - cam().target).length();
        assert!(o.zoom(0.5));
        let d = (o.camera.eye - o.camera.target).length();
        assert!((d - d0 * 0.5).abs() < 1e-5);
        for _ in 0..1000 {
            o.zoom(0.5);
        }
        let d = (o.camera.eye - o.camera.target).length();
        assert!(d > 0.0 && (d - d0 * 1e-3).abs() < 1e-5, "{d}");
        assert!(camera_is_valid(&o.camera));
        for _ in 0..1000 {
            o.zoom(2.0);
        }
        let d = (o.camera.eye - o.camera.target).length();
        assert!(d <= cam().far + 1e-3, "{d}");
        assert!(!o.zoom(2.0), "at the far bound nothing changes");
    }

    #[test]
    fn pan_moves_eye_and_target_together_across_the_view() {
        let home = Camera {
            eye: Vec3::new(0.0, 0.0, 5.0),
            ..cam()
        };
        let mut o = Orbit::new(home);
        assert!(o.pan(0.5, 0.0));
        // Half a view height to the right (+X): 5 * tan(22.5 deg).
        let dx = 5.0 * 22.5f32.to_radians().tan();
        assert!(close(o.camera.target, Vec3::new(dx, 0.0, 0.0), 1e-5));
        assert!(close(o.camera.eye, Vec3::new(dx, 0.0, 5.0), 1e-5));
        assert!(o.pan(0.0, -0.5));
        assert!(close(o.camera.target, Vec3::new(dx, -dx, 0.0), 1e-5));
        // A shift-drag to the right moves the model right: the camera left.
        let mut o = Orbit::new(home);
        let a = drag_action(60.0, 0.0, true, 600.0);
        assert_eq!(
            a,
            Action::Pan {
                right: -0.1,
                up: 0.0
            }
        );
        if let Action::Pan { right, up } = a {
            o.pan(right, up);
        }
        assert!(o.camera.target.x < 0.0);
    }

    #[test]
    fn reset_returns_exactly_to_the_scene_camera() {
        let mut s = ViewState::new(&Scene::default());
        assert_eq!(s.apply(Action::Reset), Effect::Nothing);
        s.apply_keys(&parse_keys("left up + d w").unwrap());
        assert_ne!(s.orbit.camera, Camera::default());
        assert_eq!(s.apply(action_for(Key::R).unwrap()), Effect::Render);
        assert_eq!(s.orbit.camera, Camera::default());
    }

    #[test]
    fn no_sequence_of_moves_makes_an_invalid_camera() {
        // A deterministic pseudo-random walk over every camera action.
        let mut s = ViewState::new(&Scene::default());
        let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
        for _ in 0..5000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let f = (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            let a = match x % 4 {
                0 => Action::Orbit {
                    yaw: f * 3.0,
                    pitch: f * 7.0,
                },
                1 => Action::Zoom((f * 6.0).exp()),
                2 => Action::Pan {
                    right: f * 4.0,
                    up: -f * 2.0,
                },
                _ => drag_action(f * 900.0, -f * 500.0, x % 8 == 3, 600.0),
            };
            s.apply(a);
            assert!(camera_is_valid(&s.orbit.camera), "{:?}", s.orbit.camera);
        }
    }

    #[test]
    fn wheel_up_zooms_in() {
        let mut o = Orbit::new(cam());
        let d0 = (o.camera.eye - o.camera.target).length();
        if let Action::Zoom(f) = wheel_action(2.0) {
            o.zoom(f);
        }
        let d = (o.camera.eye - o.camera.target).length();
        assert!((d - d0 * 0.81).abs() < 1e-5);
    }

    #[test]
    fn modes_cycle() {
        assert_eq!(
            [1, 2, 3, 4, 16].map(next_samples),
            [2, 4, 4, 1, 1],
            "1 -> 2 -> 4 -> 1; other counts join the cycle"
        );
        assert_eq!(next_cull(Cull::Auto), Cull::Back);
        assert_eq!(next_cull(Cull::Back), Cull::None);
        assert_eq!(next_cull(Cull::None), Cull::Auto);
        let mut s = ViewState::new(&Scene::default());
        assert_eq!(s.apply(Action::Shading(Shading::Flat)), Effect::Nothing);
        s.apply_keys(&parse_keys("3 c m m l").unwrap());
        assert_eq!(
            (s.shading, s.cull, s.samples, s.headlight),
            (Shading::Gouraud, Cull::Back, 4, true)
        );
        assert_eq!(s.apply(Action::ToggleOverlay), Effect::Overlay);
        assert!(!s.overlay);
        assert_eq!(s.apply(Action::Screenshot), Effect::Screenshot);
        assert!(s.apply_keys(&[Key::Q, Key::One]), "Q quits");
        assert_eq!(s.shading, Shading::Gouraud, "keys after Q are not applied");
    }

    #[test]
    fn frame_scene_carries_the_state_and_the_headlight_follows_the_eye() {
        let base = Scene::default();
        let mut s = ViewState::new(&base);
        s.apply_keys(&parse_keys("4 m l left").unwrap());
        let full = s.scene(&base, 320, 200, Quality::Full);
        assert_eq!((full.width, full.height, full.samples), (320, 200, 2));
        assert_eq!(full.shading, Shading::Phong);
        assert_eq!(full.camera, s.orbit.camera);
        assert_eq!(full.lights.len(), base.lights.len() + 1);
        assert_eq!(
            full.lights.last().map(|l| l.kind),
            Some(LightKind::Point(s.orbit.camera.eye))
        );
        let preview = s.scene(&base, 321, 200, Quality::Preview { divisor: 2 });
        assert_eq!(
            (preview.width, preview.height, preview.samples),
            (161, 100, 1)
        );
        assert!(full.validate().is_ok() && preview.validate().is_ok());
    }

    #[test]
    fn state_toml_reads_back_to_the_same_scene() {
        // A scene's own background and ambient light are part of the state.
        let base = Scene {
            background: Vec3::new(0.1, 0.25, 0.3),
            ambient: Vec3::new(0.05, 0.5, 0.7),
            ..Scene::default()
        };
        let mut s = ViewState::new(&base);
        s.apply_keys(&parse_keys("2 right right + l c").unwrap());
        let scene = s.scene(&base, 64, 48, Quality::Full);
        let text = state_toml(&scene);
        // Numbers as short as read back the same: the scene's 0.1, not
        // 0.10000000149011612.
        assert!(text.contains("near = 0.1\n"), "{text}");
        assert!(text.contains("background = [0.1, 0.25, 0.3]\n"), "{text}");
        let back = Scene::parse(&text, Path::new("state.toml"), Path::new("")).unwrap();
        assert_eq!(back.camera, scene.camera);
        assert_eq!(back.lights, scene.lights);
        assert_eq!(
            (back.background, back.ambient),
            (base.background, base.ambient)
        );
        assert_eq!(
            (
                back.width,
                back.height,
                back.shading,
                back.cull,
                back.samples
            ),
            (64, 48, Shading::Faceted, Cull::Back, 1)
        );
        let no_lights = Scene {
            lights: Vec::new(),
            ..scene
        };
        let back = Scene::parse(&state_toml(&no_lights), Path::new("s"), Path::new("")).unwrap();
        assert!(back.lights.is_empty());
    }

    #[test]
    fn screenshots_are_numbered_after_the_model() {
        let dir = std::env::temp_dir().join(format!("scanline-view-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let first = screenshot_path(&dir, "bunny");
        assert_eq!(first, dir.join("bunny-view-001.png"));
        std::fs::write(&first, b"x").unwrap();
        assert_eq!(
            screenshot_path(&dir, "bunny"),
            dir.join("bunny-view-002.png")
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    fn grid_mesh(n: usize) -> Mesh {
        // An n x n grid of quads in the z = 0 plane, bulged so it is not flat.
        let mut obj = String::new();
        for j in 0..=n {
            for i in 0..=n {
                let (x, y) = (i as f64 / n as f64, j as f64 / n as f64);
                let z = (x * 7.0).sin() * (y * 5.0).cos() * 0.1;
                obj.push_str(&format!("v {x} {y} {z}\n"));
            }
        }
        for j in 0..n {
            for i in 0..n {
                let a = j * (n + 1) + i + 1;
                obj.push_str(&format!("f {} {} {} {}\n", a, a + 1, a + n + 2, a + n + 1));
            }
        }
        Mesh::parse(
            &obj,
            Path::new("grid.obj"),
            &crate::scene::Material::MODEL_DEFAULT,
            &mut |_| Err("none".into()),
        )
        .unwrap()
    }

    #[test]
    fn decimation_merges_vertices_and_drops_collapsed_polygons() {
        let mesh = grid_mesh(40);
        assert_eq!(triangle_count(&mesh), 40 * 40 * 2);
        let fine = decimate(&mesh, 4096);
        assert_eq!(
            fine.positions.len(),
            mesh.positions.len(),
            "no two vertices share a cell"
        );
        assert_eq!(triangle_count(&fine), triangle_count(&mesh));
        let coarse = decimate(&mesh, 10);
        assert!(
            coarse.positions.len() <= 11 * 11 * 2,
            "{}",
            coarse.positions.len()
        );
        assert!(triangle_count(&coarse) < triangle_count(&mesh) / 8);
        let (lo, hi) = mesh.bounds();
        for p in &coarse.positions {
            assert!(
                p.cmpge(lo - 1e-6).all() && p.cmple(hi + 1e-6).all(),
                "{p:?}"
            );
        }
        for poly in &coarse.polygons {
            let mut ids: Vec<u32> = coarse.corners_of(poly).iter().map(|c| c.position).collect();
            assert!(ids.len() >= 3);
            ids.sort_unstable();
            ids.dedup();
            assert!(ids.len() >= 3, "a collapsed polygon survived");
        }
    }

    #[test]
    fn big_scenes_get_a_preview_world_within_budget() {
        let small = Loaded {
            scene: Scene::for_model(Path::new("grid.obj")),
            meshes: vec![grid_mesh(20)],
            warnings: Vec::new(),
        };
        assert!(preview_world(&small).is_none());
        let big = Loaded {
            meshes: vec![grid_mesh(250)],
            ..small
        };
        assert!(triangle_count(&big.meshes[0]) > PREVIEW_TRIANGLES);
        let world = preview_world(&big).unwrap();
        let n = world.models[0].triangles.len();
        assert!(n <= PREVIEW_TRIANGLES && n > PREVIEW_TRIANGLES / 10, "{n}");
        assert!(!world.models[0].corner_normals.is_empty());
        // Placed by the original model's matrix: the same bounds, nearly.
        let full = World::new(&big, false);
        let bounds = |m: &crate::prepare::WorldModel| {
            m.positions
                .iter()
                .fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), &p| {
                    (lo.min(p), hi.max(p))
                })
        };
        let (a, b) = (bounds(&world.models[0]), bounds(&full.models[0]));
        assert!((a.0 - b.0).abs().max_element() < 0.05 && (a.1 - b.1).abs().max_element() < 0.05);
    }

    #[test]
    fn help_names_every_key() {
        let text: String = HELP.iter().map(|(k, _)| format!("{k} ")).collect();
        for k in [
            "1", "2", "3", "4", "C", "M", "L", "P", "H", "Q", "Esc", "R", "WASD", "+", "-",
            "arrows", "wheel", "drag",
        ] {
            assert!(text.contains(k), "{k} missing from the help");
        }
    }
}
