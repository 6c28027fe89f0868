//! Stage: the live preview window (after output.rs, behind the default
//! `window` feature). minifb shows the frames that render.rs makes of the
//! state in view.rs, with an overlay drawn in font8x8's 8x8 bitmap font.
//!
//! The loop renders only when something changed: minifb's `set_target_fps`
//! paces `update()`, which polls input and sleeps without rendering when
//! nothing happened. Frames use every core (rayon's pool). While the user
//! drags, holds a camera key, turns the wheel or resizes, frames are drawn
//! at one sample a pixel, at half or a quarter of the resolution if even
//! that is slow, and a scene of more than `PREVIEW_TRIANGLES` triangles
//! from a simplified copy ([`crate::view::preview_world`]); 150 ms after
//! the motion stops the full-quality frame follows.
//!
//! What the window shows is always a rendered [`Frame`] at the window's
//! size with the overlay on top; `--screenshot` and P write that frame
//! without the overlay, so a screenshot is byte for byte what `scanline
//! render` makes of the same scene.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;
use std::time::{Duration, Instant};

use minifb::{HasWindowHandle, KeyRepeat, MouseButton, MouseMode, Window, WindowOptions};

use crate::error::{Error, Result};
use crate::frame::Frame;
use crate::render::{Loaded, Options, Renderer, Stats, World};
use crate::scene::{Scene, MAX_SIZE};
use crate::view::{
    action_for, drag_action, preview_world, screenshot_path, state_toml, wheel_action, Effect, Key,
    Plan, Quality, ViewState, HELP,
};

/// Window updates a second: input is polled this often.
const TARGET_FPS: usize = 60;
/// Full quality follows this long after the last motion.
const SETTLE: Duration = Duration::from_millis(150);
/// Shown again this often when idle (minifb does not repaint on expose).
const REPAINT: Duration = Duration::from_millis(250);
/// How long "saved ..." stays in the overlay.
const MESSAGE_TIME: Duration = Duration::from_secs(3);
/// A preview slower than this tries half the resolution (down to a quarter).
const PREVIEW_SLOW_MS: f64 = 40.0;
/// A preview faster than this tries the finer resolution again.
const PREVIEW_FAST_MS: f64 = 8.0;
/// A coarser preview is kept only if it takes less than this share of the
/// finer one's time (when triangles, not pixels, cost the time, a coarser
/// grid only looks worse).
const PREVIEW_GAIN: f64 = 0.67;

/// The last preview time at each resolution (1, 1/2, 1/4), to pick the
/// finest one that is fast enough or whose coarser neighbour is no faster.
#[derive(Debug, Default, Clone, Copy, PartialEq)]
struct PreviewTimes([Option<f64>; 3]);

impl PreviewTimes {
    fn record(&mut self, divisor: u32, ms: f64) {
        let i = Self::level(divisor);
        self.0[i] = Some(ms);
        if ms < PREVIEW_FAST_MS && i > 0 {
            self.0[i - 1] = None;
        }
    }

    fn level(divisor: u32) -> usize {
        match divisor {
            0 | 1 => 0,
            2 | 3 => 1,
            _ => 2,
        }
    }

    fn divisor(self) -> u32 {
        for i in 0..3 {
            match self.0[i] {
                None => return 1 << i,
                Some(t) if t <= PREVIEW_SLOW_MS => return 1 << i,
                Some(t) => {
                    let coarser_helps = self
                        .0
                        .get(i + 1)
                        .is_none_or(|c| c.is_none_or(|c| c < t * PREVIEW_GAIN));
                    if !coarser_helps {
                        return 1 << i;
                    }
                }
            }
        }
        4
    }
}

/// The rendered frame the window shows.
struct Shown {
    frame: Frame,
    stats: Stats,
    quality: Quality,
    /// Render time, milliseconds.
    ms: f64,
    /// Window size it was made for.
    size: (u32, u32),
}

/// The viewer between frames.
struct Viewer<'a> {
    base: &'a Scene,
    world: World,
    /// A simplified copy of a big scene, drawn while moving.
    preview_world: Option<World>,
    plan: &'a Plan,
    state: ViewState,
    size: (u32, u32),
    shown: Option<Shown>,
    /// The state changed since `shown` was rendered.
    dirty: bool,
    preview_times: PreviewTimes,
    /// Keeps its thread pool and buffers between frames.
    renderer: Renderer,
    message: Option<(String, Instant)>,
    buffer: Vec<u32>,
    wayland: bool,
}

/// Opens the window and runs until it is closed, Esc or Q, or
/// `plan.frames` frames.
pub fn run(loaded: &Loaded, plan: &Plan) -> Result<()> {
    // Step 1: a display, then the window; both fail with a message.
    check_display()?;
    let base = &loaded.scene;
    let mut window = open_window(&plan.title, base.width, base.height)?;
    window.set_target_fps(TARGET_FPS);
    let presses = Presses::default();
    window.set_input_callback(Box::new(presses.clone()));
    let wayland = window
        .window_handle()
        .is_ok_and(|h| matches!(h.as_raw(), raw_window_handle::RawWindowHandle::Wayland(_)));
    // Step 2: place the models once, with vertex normals, so that every
    // shading mode can be switched to without placing them again; and a
    // simplified copy of a big scene for the frames drawn while moving.
    let mut viewer = Viewer {
        base,
        world: World::new(loaded, true),
        preview_world: preview_world(loaded),
        plan,
        state: ViewState::new(base),
        size: window_size(&window),
        shown: None,
        dirty: true,
        preview_times: PreviewTimes::default(),
        renderer: Renderer::new(0),
        message: None,
        buffer: Vec::new(),
        wayland,
    };
    viewer.event_loop(&mut window, &presses)?;
    // Step 3: what the window showed last, and the state it shows (the
    // state even if the image cannot be written).
    let mut written = Ok(());
    if let Some(path) = &plan.screenshot {
        viewer.ensure_full();
        if window.is_open() {
            viewer.present(&mut window)?;
        }
        written = viewer.write_frame(path);
    }
    if plan.print_state {
        stdout!("{}", state_toml(&viewer.frame_scene(Quality::Full)));
    }
    written
}

impl Viewer<'_> {
    fn event_loop(&mut self, window: &mut Window, presses: &Presses) -> Result<()> {
        let mut frame_no: u64 = 0;
        let mut last_motion: Option<Instant> = None;
        let mut last_present = Instant::now();
        let mut mouse_prev: Option<(f32, f32)> = None;
        // A left press that is released without moving is a click: it
        // explains the pixel under the pointer.
        let mut press: Option<(f32, f32)> = None;
        let mut dragged = false;
        let mut left_prev = false;
        while window.is_open() {
            let now = Instant::now();
            let mut effects = Vec::new();
            let mut moved = false;
            let mut present = false;
            // Step 1: the scripted key of this frame, then the real ones.
            let scripted = usize::try_from(frame_no)
                .ok()
                .and_then(|i| self.plan.keys.get(i));
            if let Some(a) = scripted.copied().and_then(action_for) {
                effects.push(self.state.apply(a));
            }
            // Every press counts once, from minifb's input callback (a tap
            // released before this frame too, which its held-key state
            // loses); a held camera key repeats, at minifb's repeat rate
            // (its repeats: pressed with repeat, not as a first press).
            let first_presses = window.get_keys_pressed(KeyRepeat::No);
            let repeats = window
                .get_keys_pressed(KeyRepeat::Yes)
                .into_iter()
                .filter(|k| !first_presses.contains(k));
            for (k, repeat) in presses
                .take()
                .into_iter()
                .map(|k| (k, false))
                .chain(repeats.map(|k| (k, true)))
            {
                let Some(key) = key_of(k) else { continue };
                let Some(a) = action_for(key) else { continue };
                if key.moves_camera() || !repeat {
                    effects.push(self.state.apply(a));
                    moved |= key.moves_camera();
                }
            }
            // Step 2: the mouse: drag turns, shift-drag or the right or
            // middle button pans, the wheel zooms.
            let left = window.get_mouse_down(MouseButton::Left);
            let other = window.get_mouse_down(MouseButton::Right)
                || window.get_mouse_down(MouseButton::Middle);
            let pos = window.get_mouse_pos(MouseMode::Pass);
            if let (true, Some((x, y)), Some((px, py))) = (left || other, pos, mouse_prev) {
                let (dx, dy) = (f64::from(x - px), f64::from(y - py));
                if dx != 0.0 || dy != 0.0 {
                    let shift = window.is_key_down(minifb::Key::LeftShift)
                        || window.is_key_down(minifb::Key::RightShift);
                    let pan = other || shift;
                    let a = drag_action(dx, dy, pan, f64::from(self.size.1));
                    effects.push(self.state.apply(a));
                    moved = true;
                }
            }
            if left && !left_prev {
                press = pos;
                dragged = false;
            }
            if left && left_prev {
                if let (Some((x, y)), Some((sx, sy))) = (pos, press) {
                    dragged |= (x - sx).abs() + (y - sy).abs() > 2.0;
                }
            }
            if !left && left_prev && !dragged {
                if let Some((x, y)) = press {
                    self.explain_click(x, y, now);
                    present = true;
                }
            }
            left_prev = left;
            mouse_prev = if left || other { pos } else { None };
            if let Some((_, wheel)) = window.get_scroll_wheel() {
                // X11 reports +1 a notch away from the user, Wayland the
                // scrolled distance (about 10 a notch) the other way.
                let notches = if self.wayland {
                    -f64::from(wheel) / 10.0
                } else {
                    f64::from(wheel)
                };
                if notches != 0.0 {
                    effects.push(self.state.apply(wheel_action(notches)));
                    moved = true;
                }
            }
            // Step 3: a new window size is a new frame.
            let size = window_size(window);
            if size != self.size {
                self.size = size;
                self.dirty = true;
                moved = true;
            }
            if moved {
                last_motion = Some(now);
            }
            let mut screenshot = false;
            let mut quit = false;
            for e in effects {
                match e {
                    Effect::Nothing => {}
                    Effect::Render => self.dirty = true,
                    Effect::Overlay => present = true,
                    Effect::Screenshot => screenshot = true,
                    Effect::Quit => quit = true,
                }
            }
            if quit {
                break;
            }
            // Step 4: render if the state changed, or full quality once the
            // motion has stopped.
            let held = left
                || other
                || window
                    .get_keys()
                    .into_iter()
                    .filter_map(key_of)
                    .any(Key::moves_camera);
            let moving = held || last_motion.is_some_and(|t| now.duration_since(t) < SETTLE);
            let want = if moving {
                Quality::Preview {
                    divisor: self.preview_times.divisor(),
                }
            } else {
                Quality::Full
            };
            let stale = self
                .shown
                .as_ref()
                .is_none_or(|s| s.quality != Quality::Full && want == Quality::Full);
            if (self.dirty || stale) && self.size.0 > 0 && self.size.1 > 0 {
                self.render(want);
                present = true;
            }
            // Step 5: P writes the full-quality frame and says where.
            if screenshot {
                self.ensure_full();
                let path = screenshot_path(Path::new("."), &self.plan.stem);
                // A screenshot that cannot be written is said, in the
                // overlay and on stderr; the window goes on.
                let said = match self.write_frame(&path) {
                    Ok(()) => format!("saved {}", path.display()),
                    Err(e) => {
                        stderrln!("scanline: error: {e}");
                        format!("not saved: {e}")
                    }
                };
                self.message = Some((said, now));
                present = true;
            }
            if self
                .message
                .as_ref()
                .is_some_and(|(_, t)| now.duration_since(*t) > MESSAGE_TIME)
            {
                self.message = None;
                present = true;
            }
            // Step 6: show the frame, or only poll input and sleep.
            if present || now.duration_since(last_present) > REPAINT {
                self.present(window)?;
                last_present = now;
            } else {
                window.update();
            }
            frame_no += 1;
            if self.plan.frames.is_some_and(|n| frame_no >= n) {
                break;
            }
        }
        Ok(())
    }

    /// A click at window point (x, y): prints the lighting trace of that
    /// pixel (the same as `scanline explain`) and shows its sum.
    fn explain_click(&mut self, x: f32, y: f32, now: Instant) {
        if x < 0.0 || y < 0.0 {
            return;
        }
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let (px, py) = (x as u32, y as u32);
        let scene = self.frame_scene(Quality::Full);
        match crate::explain::explain_pixel(&scene, &self.world, px, py) {
            Ok(trace) => {
                // To stderr: stdout is `--print-state`'s scene file.
                stderrln!("{trace}");
                self.message = Some((
                    format!(
                        "pixel {px},{py}: I = ({:.3}, {:.3}, {:.3}) -> {:?}",
                        trace.sum.x, trace.sum.y, trace.sum.z, trace.rgb
                    ),
                    now,
                ));
            }
            Err(e) => self.message = Some((format!("{e}"), now)),
        }
    }

    fn frame_scene(&self, quality: Quality) -> Scene {
        self.state
            .scene(self.base, self.size.0.max(1), self.size.1.max(1), quality)
    }

    fn render(&mut self, quality: Quality) {
        let scene = self.frame_scene(quality);
        let start = Instant::now();
        let world = match (quality, &self.preview_world) {
            (Quality::Preview { .. }, Some(simple)) => simple,
            _ => &self.world,
        };
        let (frame, stats) = self.renderer.render(&scene, world, &Options::default());
        let ms = start.elapsed().as_secs_f64() * 1e3;
        if let Quality::Preview { divisor } = quality {
            self.preview_times.record(divisor, ms);
        }
        self.shown = Some(Shown {
            frame,
            stats,
            quality,
            ms,
            size: self.size,
        });
        self.dirty = false;
    }

    /// Makes sure the shown frame is the full-quality one of the current
    /// state and size.
    fn ensure_full(&mut self) {
        let current = self
            .shown
            .as_ref()
            .is_some_and(|s| s.quality == Quality::Full && s.size == self.size);
        if self.dirty || !current {
            self.render(Quality::Full);
        }
    }

    fn write_frame(&self, path: &Path) -> Result<()> {
        let Some(shown) = &self.shown else {
            return Err(Error::Window("no frame was rendered".into()));
        };
        crate::output::write_png(&shown.frame, path)?;
        let where_ = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf());
        stderrln!("wrote {}", crate::error::shown(&where_));
        Ok(())
    }

    /// Composes the window's pixels (frame, scaled up if a preview, then
    /// the overlay) and shows them.
    fn present(&mut self, window: &mut Window) -> Result<()> {
        let Some(shown) = &self.shown else {
            window.update();
            return Ok(());
        };
        let (w, h) = (shown.size.0 as usize, shown.size.1 as usize);
        match shown.quality {
            Quality::Full => shown.frame.to_u32(&mut self.buffer),
            Quality::Preview { divisor } => upscale(&shown.frame, divisor, w, h, &mut self.buffer),
        }
        if self.state.overlay {
            let lines = overlay_lines(
                &self.state,
                shown,
                self.message.as_ref().map(|(m, _)| m.as_str()),
            );
            draw_overlay(&mut self.buffer, w, h, &lines, overlay_scale(w));
        }
        window
            .update_with_buffer(&self.buffer, w, h)
            .map_err(|e| Error::Window(format!("cannot show the frame: {e}")))
    }
}

/// Fails with a clear message when there is no display to open a window on.
fn check_display() -> Result<()> {
    let set = |name: &str| std::env::var_os(name).is_some_and(|v| !v.is_empty());
    if set("DISPLAY") || set("WAYLAND_DISPLAY") || set("WAYLAND_SOCKET") {
        return Ok(());
    }
    Err(Error::Window(
        "cannot open a window (no display: DISPLAY is not set, nor WAYLAND_DISPLAY); run it in an \
         X11 or Wayland session, or under Xvfb (xvfb-run scanline view ...), or use `scanline render`"
            .into(),
    ))
}

/// Opens the window; a failure (or a panic inside minifb) is an error.
fn open_window(title: &str, width: u32, height: u32) -> Result<Window> {
    let options = WindowOptions {
        resize: true,
        ..WindowOptions::default()
    };
    // minifb panics in a few places (a failing XInitThreads); keep that
    // from reaching the user as a panic message.
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let opened = catch_unwind(AssertUnwindSafe(|| {
        Window::new(title, width as usize, height as usize, options)
    }));
    std::panic::set_hook(hook);
    match opened {
        Ok(Ok(window)) => Ok(window),
        Ok(Err(e)) => Err(Error::Window(format!(
            "cannot open a window on {} ({e}); check that the display server is running and \
             that libX11 and libXcursor (X11) or libwayland-client and libxkbcommon (Wayland) \
             are installed",
            displays()
        ))),
        Err(_) => Err(Error::Window(
            "cannot open a window (the window library failed)".into(),
        )),
    }
}

/// The display variables that are set, for messages: `DISPLAY=:0`.
fn displays() -> String {
    let set: Vec<String> = ["WAYLAND_DISPLAY", "WAYLAND_SOCKET", "DISPLAY"]
        .iter()
        .filter_map(|name| {
            let v = std::env::var_os(name)?;
            (!v.is_empty()).then(|| format!("{name}={}", v.to_string_lossy()))
        })
        .collect();
    set.join(" or ")
}

fn window_size(window: &Window) -> (u32, u32) {
    let (w, h) = window.get_size();
    let clamp = |v: usize| u32::try_from(v).unwrap_or(MAX_SIZE).min(MAX_SIZE);
    (clamp(w), clamp(h))
}

/// minifb's keys -> the preview's.
/// The key presses minifb reports as they happen (its input callback): a
/// key pressed and released between two updates, which its held-key state
/// loses, is kept. A key's press counts once until it is released: the
/// display's auto-repeat presses it again while held, and where the display
/// cannot say so (Xvfb) it sends a release and a press together, so a
/// release counts only when no press of the key follows it before the next
/// update.
#[derive(Clone, Default)]
struct Presses(std::rc::Rc<std::cell::RefCell<PressLog>>);

#[derive(Default)]
struct PressLog {
    down: Vec<minifb::Key>,
    released: Vec<minifb::Key>,
    pressed: Vec<minifb::Key>,
}

impl Presses {
    /// The presses since the last call.
    fn take(&self) -> Vec<minifb::Key> {
        let mut log = self.0.borrow_mut();
        let released = std::mem::take(&mut log.released);
        log.down.retain(|k| !released.contains(k));
        std::mem::take(&mut log.pressed)
    }
}

impl minifb::InputCallback for Presses {
    fn add_char(&mut self, _: u32) {}

    fn set_key_state(&mut self, key: minifb::Key, down: bool) {
        let mut log = self.0.borrow_mut();
        if down {
            if let Some(i) = log.released.iter().position(|&k| k == key) {
                // An auto-repeat's release and press: still held.
                log.released.swap_remove(i);
            } else if !log.down.contains(&key) {
                log.down.push(key);
                log.pressed.push(key);
            }
        } else if log.down.contains(&key) && !log.released.contains(&key) {
            log.released.push(key);
        }
    }
}

fn key_of(key: minifb::Key) -> Option<Key> {
    use minifb::Key as K;
    Some(match key {
        K::Key1 | K::NumPad1 => Key::One,
        K::Key2 | K::NumPad2 => Key::Two,
        K::Key3 | K::NumPad3 => Key::Three,
        K::Key4 | K::NumPad4 => Key::Four,
        K::C => Key::C,
        K::M => Key::M,
        K::L => Key::L,
        K::P => Key::P,
        K::H => Key::H,
        K::Q => Key::Q,
        K::Escape => Key::Escape,
        K::R => Key::R,
        K::W => Key::W,
        K::A => Key::A,
        K::S => Key::S,
        K::D => Key::D,
        K::Left => Key::Left,
        K::Right => Key::Right,
        K::Up => Key::Up,
        K::Down => Key::Down,
        K::Equal | K::NumPadPlus => Key::Plus,
        K::Minus | K::NumPadMinus => Key::Minus,
        _ => return None,
    })
}

/// Nearest-neighbour enlargement of a preview frame to `w` x `h`.
fn upscale(frame: &Frame, divisor: u32, w: usize, h: usize, out: &mut Vec<u32>) {
    let mut small = Vec::new();
    frame.to_u32(&mut small);
    let d = divisor.max(1) as usize;
    let (fw, fh) = (frame.width as usize, frame.height as usize);
    out.clear();
    out.reserve(w * h);
    for y in 0..h {
        let row = (y / d).min(fh.saturating_sub(1)) * fw;
        out.extend((0..w).map(|x| {
            small
                .get(row + (x / d).min(fw.saturating_sub(1)))
                .copied()
                .unwrap_or(0)
        }));
    }
}

/// The overlay's text: modes, frame time and counters, key help, message.
fn overlay_lines(state: &ViewState, shown: &Shown, message: Option<&str>) -> Vec<String> {
    let s = state.samples;
    let mut lines = vec![
        format!(
            "{}  {s}x{s} samples  cull {}  light {}",
            state.shading.name(),
            state.cull.name(),
            if state.headlight { "on" } else { "off" }
        ),
        format!(
            "{:.1} ms  {} triangles drawn  {}x{}{}",
            shown.ms,
            shown.stats.drawn,
            shown.size.0,
            shown.size.1,
            match shown.quality {
                Quality::Full => String::new(),
                Quality::Preview { divisor: 1 } => "  (moving)".into(),
                Quality::Preview { divisor } => format!("  (moving: 1/{divisor} size)"),
            }
        ),
        String::new(),
    ];
    lines.extend(HELP.iter().map(|(keys, what)| format!("{keys:<17} {what}")));
    if let Some(m) = message {
        lines.push(String::new());
        lines.push(m.to_string());
    }
    lines
}

/// Glyph scale for a window `width` pixels wide.
fn overlay_scale(width: usize) -> usize {
    if width >= 1600 {
        2
    } else {
        1
    }
}

/// Draws `lines` in the top-left corner at `scale` pixels a font pixel,
/// white on a darkened panel, clipped to the `w` x `h` buffer.
fn draw_overlay(buf: &mut [u32], w: usize, h: usize, lines: &[String], scale: usize) {
    const PAD: usize = 4;
    let line_h = 10 * scale;
    let cols = lines.iter().map(|l| l.chars().count()).max().unwrap_or(0);
    let panel_w = (cols * 8 * scale + 2 * PAD).min(w);
    let panel_h = (lines.len() * line_h + 2 * PAD).min(h);
    // Step 1: halve the brightness behind the text.
    for y in 0..panel_h {
        for p in buf.iter_mut().skip(y * w).take(panel_w) {
            *p = (*p >> 1) & 0x007F_7F7F;
        }
    }
    // Step 2: the glyphs, font8x8's rows with bit 0 the leftmost pixel.
    for (row, line) in lines.iter().enumerate() {
        let y0 = PAD + row * line_h + scale;
        for (col, ch) in line.chars().enumerate() {
            let glyph = font8x8::legacy::BASIC_LEGACY
                .get(ch as usize)
                .copied()
                .unwrap_or(font8x8::legacy::BASIC_LEGACY[usize::from(b'?')]);
            let x0 = PAD + col * 8 * scale;
            for (gy, bits) in glyph.iter().enumerate() {
                for gx in 0..8 {
                    if bits >> gx & 1 == 0 {
                        continue;
                    }
                    for sy in 0..scale {
                        for sx in 0..scale {
                            let (x, y) = (x0 + gx * scale + sx, y0 + gy * scale + sy);
                            if x < w && y < h {
                                if let Some(p) = buf.get_mut(y * w + x) {
                                    *p = 0x00FF_FFFF;
                                }
                            }
                        }
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shown() -> Shown {
        Shown {
            frame: Frame::new(4, 3),
            stats: Stats {
                drawn: 1234,
                ..Stats::default()
            },
            quality: Quality::Full,
            ms: 12.34,
            size: (4, 3),
        }
    }

    #[test]
    fn overlay_says_frame_time_triangles_mode_samples_and_keys() {
        let mut state = ViewState::new(&Scene::default());
        state.samples = 2;
        let lines = overlay_lines(&state, &shown(), Some("saved x.png")).join("\n");
        for needle in [
            "12.3 ms",
            "1234 triangles",
            "flat",
            "2x2 samples",
            "cull auto",
            "quit",
            "saved x.png",
        ] {
            assert!(lines.contains(needle), "{needle} missing from:\n{lines}");
        }
    }

    #[test]
    fn glyphs_come_from_font8x8() {
        let (w, h) = (40, 20);
        let mut buf = vec![0x0020_4060; w * h];
        draw_overlay(&mut buf, w, h, &["A".to_string()], 1);
        let glyph = font8x8::legacy::BASIC_LEGACY[usize::from(b'A')];
        for (gy, bits) in glyph.iter().enumerate() {
            for gx in 0..8 {
                let p = buf[(4 + 1 + gy) * w + 4 + gx];
                let lit = bits >> gx & 1 == 1;
                assert_eq!(
                    p,
                    if lit { 0x00FF_FFFF } else { 0x0010_2030 },
                    "({gx}, {gy})"
                );
            }
        }
        // Outside the panel nothing changed.
        assert_eq!(buf[w - 1], 0x0020_4060);
        assert_eq!(buf[(h - 1) * w], 0x0020_4060);
    }

    #[test]
    fn overlay_is_clipped_to_tiny_windows() {
        for (w, h) in [(1, 1), (3, 50), (200, 2)] {
            let mut buf = vec![0; w * h];
            let lines = overlay_lines(&ViewState::new(&Scene::default()), &shown(), None);
            draw_overlay(&mut buf, w, h, &lines, 2);
            assert_eq!(buf.len(), w * h);
        }
    }

    #[test]
    fn previews_are_enlarged_to_the_window() {
        let mut f = Frame::new(2, 2);
        f.rgb = vec![1, 0, 0, 2, 0, 0, 3, 0, 0, 4, 0, 0];
        let mut out = Vec::new();
        upscale(&f, 2, 3, 3, &mut out);
        let r: Vec<u32> = out.iter().map(|p| p >> 16).collect();
        assert_eq!(r, vec![1, 1, 2, 1, 1, 2, 3, 3, 4]);
    }

    #[test]
    fn previews_get_coarser_only_while_that_helps() {
        let mut t = PreviewTimes::default();
        assert_eq!(t.divisor(), 1);
        t.record(1, 20.0);
        assert_eq!(t.divisor(), 1, "fast enough");
        t.record(1, 100.0);
        assert_eq!(t.divisor(), 2, "slow: try half");
        t.record(2, 30.0);
        assert_eq!(t.divisor(), 2, "half is fast enough");
        t.record(2, 50.0);
        assert_eq!(t.divisor(), 4, "still slow: try a quarter");
        t.record(4, 45.0);
        assert_eq!(t.divisor(), 2, "a quarter is hardly faster than half");
        t.record(2, 5.0);
        assert_eq!(t.divisor(), 1, "very fast: full resolution is tried again");
        let mut t = PreviewTimes::default();
        t.record(1, 100.0);
        t.record(2, 90.0);
        assert_eq!(t.divisor(), 1, "triangle-bound: keep full resolution");
    }

    #[test]
    fn keys_map_from_minifb() {
        assert_eq!(key_of(minifb::Key::Equal), Some(Key::Plus));
        assert_eq!(key_of(minifb::Key::NumPadMinus), Some(Key::Minus));
        assert_eq!(key_of(minifb::Key::Key3), Some(Key::Three));
        assert_eq!(key_of(minifb::Key::Escape), Some(Key::Escape));
        assert_eq!(key_of(minifb::Key::F1), None);
    }
}
