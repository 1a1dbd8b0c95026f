//! The windowed demo: the simulation plugins ([`MazeflowPlugins`]) under `DefaultPlugins`, with
//! the view and the control panel. With [`DemoOptions::frames`] it runs that many frames,
//! reports the frame rate it counted, optionally saves a screenshot, and exits.

use crate::plugins::MazeflowPlugins;
use crate::plugins::fluid_plugin::{FluidCounters, Particles, SimThreads};
use crate::plugins::scene_plugin::load_scene;
use crate::sim::fluid::threads::Threads;
use crate::sim::scene::Scene;
use crate::ui::{PanelState, UiPlugin};
use crate::view::{ViewMode, ViewPlugin};
use bevy::diagnostic::FrameCount;
use bevy::platform::time::Instant;
use bevy::prelude::*;
use bevy::render::view::screenshot::{Screenshot, ScreenshotCaptured};
use bevy::window::{PresentMode, WindowResolution};
use std::path::PathBuf;
use std::time::Duration;

/// Window sides the demo accepts (logical px).
pub const WINDOW_RANGE: std::ops::RangeInclusive<u32> = 320..=7680;

/// How the demo runs.
#[derive(Clone, Debug)]
pub struct DemoOptions {
    /// The window's size (logical px). Default: 1280 x 800.
    pub window: UVec2,
    /// Run this many frames, print the measured frame rate and exit.
    pub frames: Option<u32>,
    /// Save a PNG of the window after the last frame (implies exiting then; 120 frames unless
    /// `frames` says otherwise).
    pub screenshot: Option<PathBuf>,
    /// The particle view to start in.
    pub view: ViewMode,
    /// Start with the panel hidden.
    pub hide_panel: bool,
    /// Run the simulation's passes on one thread.
    pub single_thread: bool,
    /// Something for the panel to say from the start (a link's code that was refused).
    pub notice: Option<String>,
    /// A level to play from the start, and what a replay calls it.
    pub level: Option<(crate::sim::play::level::Level, Option<crate::sim::play::replay::LevelRef>)>,
}

impl Default for DemoOptions {
    fn default() -> Self {
        Self {
            window: UVec2::new(1280, 800),
            frames: None,
            screenshot: None,
            view: ViewMode::default(),
            hide_panel: false,
            single_thread: false,
            notice: None,
            level: None,
        }
    }
}

/// Most fixed steps one frame catches up on.
const MAX_STEPS_PER_FRAME: f64 = 2.0;

/// Frames run before the screenshot when only `--screenshot` is given.
pub const DEFAULT_SCREENSHOT_FRAMES: u32 = 120;

/// The scripted run: when to stop and what it measured.
#[derive(Resource, Debug)]
struct Script {
    frames: u32,
    screenshot: Option<PathBuf>,
    warmup_end: Option<(Instant, f64)>,
    /// Frames per whole second since the warm-up.
    seconds: Option<SecondCounter>,
    requested: bool,
}

/// Counts frames in consecutive whole seconds from a start, keeping the fewest any finished
/// second held: how well a frame rate holds, where the mean over a run hides a slow stretch.
#[derive(Debug)]
struct SecondCounter {
    start: Instant,
    count: u32,
    slowest: Option<u32>,
}

impl SecondCounter {
    fn new(start: Instant) -> Self {
        Self { start, count: 0, slowest: None }
    }

    /// Counts a frame that ended at `now`. A frame past the running second's end closes it and
    /// counts in the next; seconds a long frame spans entirely close with no frames.
    fn frame(&mut self, now: Instant) {
        let second = Duration::from_secs(1);
        while now.duration_since(self.start) >= second {
            self.slowest = Some(self.slowest.map_or(self.count, |s| s.min(self.count)));
            self.start += second;
            self.count = 0;
        }
        self.count += 1;
    }

    /// The fewest frames any finished second held (none until one has finished).
    fn slowest(&self) -> Option<u32> {
        self.slowest
    }
}

/// Opens the window on `scene` and runs until it is closed (or the scripted frames are done).
pub fn run(scene: Scene, opts: DemoOptions) -> Result<(), String> {
    let scripted = opts.frames.or(opts.screenshot.as_ref().map(|_| DEFAULT_SCREENSHOT_FRAMES));
    let mut app = App::new();
    app.add_plugins(DefaultPlugins.set(WindowPlugin {
        primary_window: Some(Window {
            title: format!("mazeflow: {}", scene.name),
            resolution: {
                let size = opts.window.clamp(UVec2::splat(*WINDOW_RANGE.start()), UVec2::splat(*WINDOW_RANGE.end()));
                WindowResolution::new(size.x, size.y)
            },
            // A measured run must not be held to the display's refresh rate.
            present_mode: if scripted.is_some() { PresentMode::AutoNoVsync } else { PresentMode::AutoVsync },
            // In the browser: draw into the page's canvas and follow its size.
            #[cfg(target_arch = "wasm32")]
            canvas: Some("#mazeflow".into()),
            #[cfg(target_arch = "wasm32")]
            fit_canvas_to_parent: true,
            ..default()
        }),
        ..default()
    }))
    .insert_resource(Time::<Fixed>::from_hz(60.0))
    // A slow frame runs at most two fixed steps: the water slows down instead of the frames
    // spiralling into ever more catching up.
    .insert_resource({
        let mut time = Time::<Virtual>::default();
        time.set_max_delta(Duration::from_secs_f64(MAX_STEPS_PER_FRAME / 60.0));
        time
    })
    .add_plugins((MazeflowPlugins::default(), ViewPlugin, UiPlugin))
    .insert_resource(opts.view)
    .insert_resource(PanelState { visible: !opts.hide_panel })
    .insert_resource(crate::ui::world_panel::Notice(opts.notice.clone()));
    if let Some(frames) = scripted {
        app.insert_resource(Script {
            frames,
            screenshot: opts.screenshot,
            warmup_end: None,
            seconds: None,
            requested: false,
        })
        .add_systems(Last, script);
    }
    #[cfg(target_arch = "wasm32")]
    app.init_resource::<crate::web::CheckFingerprint>()
        .add_systems(FixedPostUpdate, crate::web::record_fingerprint)
        .add_systems(Last, crate::web::report);
    load_scene(app.world_mut(), &scene);
    if let Some((level, level_ref)) = &opts.level {
        crate::ui::actions::open_level(app.world_mut(), level, level_ref.clone());
    }
    if let Some(spec) = &scene.maze {
        app.insert_resource(crate::plugins::sandbox_plugin::MazeConfig(spec.settings));
    }
    app.insert_resource(SimThreads(Threads::parallel(!opts.single_thread)));
    match app.run() {
        AppExit::Success => Ok(()),
        AppExit::Error(code) => Err(format!("the demo stopped with code {code}")),
    }
}

/// Counts frames, measures the last two thirds of them, then screenshots and exits.
fn script(
    frame: Res<FrameCount>,
    mut script: ResMut<Script>,
    counters: Res<FluidCounters>,
    particles: Res<Particles>,
    mut commands: Commands,
    mut exit: MessageWriter<AppExit>,
) {
    let warmup = script.frames / 3;
    let now = Instant::now();
    if let Some(seconds) = &mut script.seconds {
        seconds.frame(now);
    }
    if frame.0 == warmup {
        script.warmup_end = Some((now, counters.wall_seconds));
        script.seconds = Some(SecondCounter::new(now));
    }
    if frame.0 < script.frames || script.requested {
        return;
    }
    script.requested = true;
    if let Some((t0, sim0)) = script.warmup_end {
        let measured = f64::from(script.frames - warmup);
        let secs = t0.elapsed().as_secs_f64();
        let slowest = script
            .seconds
            .as_ref()
            .and_then(SecondCounter::slowest)
            .map_or(String::new(), |n| format!(" (slowest second: {n} frames)"));
        println!(
            "frames: {measured:.0} counted in {secs:.2} s after {warmup} warm-up: {:.1} frames/s{slowest}, \
             simulation {:.2} ms/frame, {} particles",
            measured / secs.max(1e-9),
            (counters.wall_seconds - sim0) * 1000.0 / measured,
            particles.len()
        );
    }
    match script.screenshot.clone() {
        None => {
            exit.write(AppExit::Success);
        }
        Some(path) => {
            commands.spawn(Screenshot::primary_window()).observe(
                move |shot: On<ScreenshotCaptured>, mut exit: MessageWriter<AppExit>| {
                    let saved = shot
                        .image
                        .clone()
                        .try_into_dynamic()
                        .map_err(|e| e.to_string())
                        .and_then(|img| img.to_rgb8().save(&path).map_err(|e| e.to_string()));
                    match saved {
                        Ok(()) => {
                            println!("screenshot: {}", path.display());
                            exit.write(AppExit::Success);
                        }
                        Err(e) => {
                            eprintln!("error: cannot write {}: {e}", path.display());
                            exit.write(AppExit::error());
                        }
                    }
                },
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_slowest_second_counts_frames_and_the_empty_seconds_of_a_stall() {
        let t0 = Instant::now();
        let at = |ms: u64| t0 + Duration::from_millis(ms);
        let mut c = SecondCounter::new(t0);
        // 40 frames in the first second, then 25 in the second.
        (1..=40).for_each(|k| c.frame(at(k * 25 - 1)));
        assert_eq!(c.slowest(), None, "no second has finished");
        (1..=25).for_each(|k| c.frame(at(1000 + k * 39)));
        c.frame(at(2001));
        assert_eq!(c.slowest(), Some(25));
        // A 2.5 s stall closes the third second with its one frame and the fourth with none.
        c.frame(at(4500));
        assert_eq!(c.slowest(), Some(0));
    }
}
