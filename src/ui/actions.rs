//! What the keys and the panel's buttons do: both write [`DemoAction`] messages, and one
//! exclusive system carries them out, so every control has one implementation.

use super::PanelState;
use super::tools::{ActiveTool, ToolKind};
use super::world_panel::Notice;
use crate::plugins::fluid_plugin::Particles;
use crate::plugins::level_plugin::{LevelState, load_level};
use crate::plugins::sandbox_plugin::{MazeConfig, RegenerateMaze, WorldInput};
use crate::plugins::scene_plugin::SceneSources;
use crate::plugins::scene_plugin::load_scene;
use crate::sim::catalog::POUR_PARTICLES;
use crate::sim::play::level::Level;
use crate::sim::play::replay::LevelRef;
use crate::sim::play::sandbox::{Change, Input};
use crate::sim::play::{daily, pack};
use crate::sim::scene::Scene;
use crate::sim::scene::pour::{self, PourMaze};
use crate::view::{ViewMode, ViewZoom};
use bevy::app::FixedMain;
use bevy::prelude::*;
use bevy_egui::input::EguiWantsInput;

/// The keys, as the panel and the README list them.
pub const KEYS: [(&str, &str); 12] = [
    ("1 – 9", "pick a tool"),
    ("Ctrl+Z", "undo a change to the world"),
    ("Ctrl+Shift+Z, Ctrl+Y", "redo"),
    ("Space", "pause / resume"),
    ("S", "single step (while paused)"),
    ("C", "remove all the water"),
    ("R", "regenerate the maze (in a level: start again)"),
    ("N", "new seed and regenerate"),
    ("V", "next view: water, speed, density, pressure"),
    ("H", "hide / show this panel"),
    ("F", "fit the view to the maze"),
    ("arrows", "pan the view"),
];

/// Opens a scene in place of the one running: its world, its physics and fresh water (from the
/// panel's code field or a saved scene; the core checked it already).
#[derive(Message, Clone, Debug)]
pub struct OpenScene(pub Scene);

/// Something the user asked the demo to do, from a key or a panel button.
#[derive(Message, Clone, Copy, Debug, PartialEq, Eq)]
pub enum DemoAction {
    /// Pause or resume the simulation.
    TogglePause,
    /// Advance one fixed step (while paused).
    Step,
    /// Remove all water and restart the counts.
    ResetWater,
    /// Rebuild the maze from the current settings.
    Regenerate,
    /// Build a level's maze again with the down bias the panel set.
    Rebias,
    /// Pick a fresh seed, then rebuild the maze.
    NewSeed,
    /// Show or hide the panel.
    TogglePanel,
    /// Cycle the particle view.
    NextView,
    /// Take the last change to the world back.
    Undo,
    /// Make the last undone change again.
    Redo,
    /// Back to the world as generated or loaded (one step of undo).
    Revert,
    /// Pick a tool for the left button.
    PickTool(ToolKind),
    /// Back to the view that fits the whole maze.
    FitView,
    /// Play the pack's level of this index (from 0).
    OpenLevel(usize),
    /// Play today's daily maze.
    Daily,
    /// Play the level again from its start.
    Restart,
    /// Leave the level for the sandbox.
    Sandbox,
}

/// The keys' actions, unless an egui text field has the keyboard.
pub(super) fn keys(keys: Res<ButtonInput<KeyCode>>, egui: Res<EguiWantsInput>, mut actions: MessageWriter<DemoAction>) {
    if egui.wants_any_keyboard_input() {
        return;
    }
    let ctrl = held(&keys, [KeyCode::ControlLeft, KeyCode::ControlRight, KeyCode::SuperLeft, KeyCode::SuperRight]);
    let shift = held(&keys, [KeyCode::ShiftLeft, KeyCode::ShiftRight]);
    if ctrl {
        if keys.just_pressed(KeyCode::KeyZ) {
            actions.write(if shift { DemoAction::Redo } else { DemoAction::Undo });
        }
        if keys.just_pressed(KeyCode::KeyY) {
            actions.write(DemoAction::Redo);
        }
        return;
    }
    for tool in ToolKind::ALL {
        if keys.just_pressed(tool.key()) {
            actions.write(DemoAction::PickTool(tool));
        }
    }
    let map = [
        (KeyCode::Space, DemoAction::TogglePause),
        (KeyCode::KeyS, DemoAction::Step),
        (KeyCode::KeyC, DemoAction::ResetWater),
        (KeyCode::KeyR, DemoAction::Regenerate),
        (KeyCode::KeyN, DemoAction::NewSeed),
        (KeyCode::KeyH, DemoAction::TogglePanel),
        (KeyCode::KeyV, DemoAction::NextView),
        (KeyCode::KeyF, DemoAction::FitView),
    ];
    for (key, action) in map {
        if keys.just_pressed(key) {
            actions.write(action);
        }
    }
}

/// Whether a modifier was down during this frame: held, or released since the last frame, so a
/// quick Ctrl+Z whose four key events all land in one slow frame still counts as a chord.
fn held<const N: usize>(keys: &ButtonInput<KeyCode>, codes: [KeyCode; N]) -> bool {
    keys.any_pressed(codes) || keys.any_just_released(codes)
}

/// Plays `level` from its start, the toolbar on the first tool it allows.
pub fn open_level(world: &mut World, level: &Level, level_ref: Option<LevelRef>) {
    load_level(world, level, level_ref);
    if let Some(spec) = &level.scene.maze {
        world.resource_mut::<MazeConfig>().0 = spec.settings;
    }
    let allowed = level.limits.tools.as_deref();
    let tool = world.resource::<ActiveTool>().0;
    if !tool.allowed(allowed) {
        let first = ToolKind::ALL.into_iter().find(|t| t.allowed(allowed)).unwrap_or_default();
        world.resource_mut::<ActiveTool>().0 = first;
    }
    world.resource_mut::<ViewZoom>().reset();
    // A level waits for the player: edits made before the water starts count as well.
    world.resource_mut::<Time<Virtual>>().pause();
}

/// Plays the level being played again from its start.
fn restart(world: &mut World) {
    if let Some(state) = world.get_resource::<LevelState>() {
        let (level, level_ref) = (state.run.level.clone(), state.level_ref.clone());
        open_level(world, &level, level_ref);
    }
}

/// Opens the scenes the panel asked for (the last one wins), the maze settings following.
pub fn open_scenes(world: &mut World) {
    let opened = world.resource_mut::<Messages<OpenScene>>().drain().last();
    if let Some(OpenScene(scene)) = opened {
        world.remove_resource::<LevelState>();
        load_scene(world, &scene);
        if let Some(spec) = &scene.maze {
            world.resource_mut::<MazeConfig>().0 = spec.settings;
        }
    }
}

/// Carries out the frame's actions; a single step runs one fixed step of the whole simulation.
pub fn apply_actions(world: &mut World) {
    let actions: Vec<DemoAction> = world.resource_mut::<Messages<DemoAction>>().drain().collect();
    for action in actions {
        match action {
            DemoAction::TogglePause => {
                let mut time = world.resource_mut::<Time<Virtual>>();
                if time.is_paused() { time.unpause() } else { time.pause() }
            }
            DemoAction::Step => {
                if world.resource::<Time<Virtual>>().is_paused() {
                    step_once(world);
                }
            }
            DemoAction::ResetWater => reset_water(world),
            // In a level the maze stays: R plays it again.
            DemoAction::Regenerate if world.contains_resource::<LevelState>() => restart(world),
            DemoAction::Regenerate | DemoAction::Rebias => {
                world.write_message(RegenerateMaze);
            }
            DemoAction::OpenLevel(k) => match pack::pack().get(k) {
                Some(level) => open_level(world, level, Some(LevelRef::Pack(k as u32 + 1))),
                None => world.resource_mut::<Notice>().0 = Some(format!("the pack has no level {}", k + 1)),
            },
            DemoAction::Daily => {
                let today = daily::today();
                match daily::level(today) {
                    Ok(level) => open_level(world, &level, Some(LevelRef::Daily(daily::format_date(today)))),
                    Err(why) => world.resource_mut::<Notice>().0 = Some(why),
                }
            }
            DemoAction::Restart => restart(world),
            DemoAction::Sandbox => {
                world.remove_resource::<LevelState>();
                let settings = world.resource::<MazeConfig>().0;
                load_scene(world, &pour::build(&PourMaze::new(settings, POUR_PARTICLES)));
            }
            DemoAction::NewSeed if world.contains_resource::<LevelState>() => {
                world.resource_mut::<Notice>().0 = Some("a level keeps its maze: R plays it again".into());
            }
            DemoAction::NewSeed => {
                // When the key was pressed, to the nanosecond: as good as random for a seed.
                let nanos = world.resource::<Time<Real>>().elapsed().subsec_nanos();
                let mut config = world.resource_mut::<MazeConfig>();
                // Short seeds are easy to read off the panel and type back in.
                config.seed = (config.seed.wrapping_mul(6_364_136_223_846_793_005) ^ u64::from(nanos)) % 1_000_000;
                world.write_message(RegenerateMaze);
            }
            DemoAction::TogglePanel => {
                let mut panel = world.resource_mut::<PanelState>();
                panel.visible = !panel.visible;
            }
            DemoAction::NextView => {
                let mut mode = world.resource_mut::<ViewMode>();
                *mode = mode.next();
            }
            DemoAction::Undo => {
                world.write_message(WorldInput(Input::Undo));
            }
            DemoAction::Redo => {
                world.write_message(WorldInput(Input::Redo));
            }
            DemoAction::Revert => {
                world.write_message(WorldInput(Input::Change(Change::Revert)));
            }
            DemoAction::PickTool(tool) => {
                let allowed = world.get_resource::<LevelState>().and_then(|l| l.run.level.limits.tools.clone());
                if tool.allowed(allowed.as_deref()) {
                    world.resource_mut::<ActiveTool>().0 = tool;
                } else {
                    world.resource_mut::<Notice>().0 =
                        Some(format!("this level does not allow the {} tool", tool.name()));
                }
            }
            DemoAction::FitView => world.resource_mut::<ViewZoom>().reset(),
        }
    }
}

/// The arrow keys pan the view, half its height a second.
pub(super) fn pan_keys(
    keys: Res<ButtonInput<KeyCode>>,
    egui: Res<EguiWantsInput>,
    real: Res<Time<Real>>,
    window: Single<&Window, With<bevy::window::PrimaryWindow>>,
    mut zoom: ResMut<ViewZoom>,
) {
    if egui.wants_any_keyboard_input() {
        return;
    }
    let dir = [
        (KeyCode::ArrowLeft, -Vec2::X),
        (KeyCode::ArrowRight, Vec2::X),
        (KeyCode::ArrowUp, Vec2::Y),
        (KeyCode::ArrowDown, -Vec2::Y),
    ]
    .iter()
    .filter(|(k, _)| keys.pressed(*k))
    .fold(Vec2::ZERO, |a, (_, d)| a + *d);
    if dir != Vec2::ZERO {
        let speed = 0.5 * window.height() * zoom.metres_per_px();
        zoom.pan_by(dir * speed * real.delta_secs());
    }
}

/// Runs one fixed step with the fixed clock standing in for the paused virtual one, as Bevy's
/// own fixed loop does.
pub fn step_once(world: &mut World) {
    let saved = *world.resource::<Time>();
    let fixed = world.resource::<Time<Fixed>>().as_generic();
    *world.resource_mut::<Time>() = fixed;
    world.run_schedule(FixedMain);
    *world.resource_mut::<Time>() = saved;
}

/// Removes every particle and restarts the source counts, so live = emitted − drained − erased −
/// recycled keeps holding.
pub fn reset_water(world: &mut World) {
    world.resource_mut::<Particles>().remove_where(|_| true);
    world.resource_mut::<SceneSources>().reset_counts();
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The actions `keys` sends after one frame in which `press` went down and `release` came up.
    fn one_frame(press: &[KeyCode], release: &[KeyCode]) -> Vec<DemoAction> {
        let mut app = App::new();
        app.init_resource::<ButtonInput<KeyCode>>().init_resource::<EguiWantsInput>();
        app.add_message::<DemoAction>().add_systems(Update, keys);
        let mut input = app.world_mut().resource_mut::<ButtonInput<KeyCode>>();
        press.iter().for_each(|&k| input.press(k));
        release.iter().for_each(|&k| input.release(k));
        app.update();
        let messages = app.world().resource::<Messages<DemoAction>>();
        messages.get_cursor().read(messages).copied().collect()
    }

    #[test]
    fn a_chord_whose_keys_all_land_in_one_frame_still_counts() {
        use KeyCode::{ControlLeft, KeyZ, ShiftLeft};
        assert_eq!(one_frame(&[ControlLeft, KeyZ], &[]), [DemoAction::Undo]);
        // A fast Ctrl+Z: both keys down and up again before the frame ran.
        assert_eq!(one_frame(&[ControlLeft, KeyZ], &[KeyZ, ControlLeft]), [DemoAction::Undo]);
        assert_eq!(one_frame(&[ControlLeft, ShiftLeft, KeyZ], &[KeyZ, ShiftLeft, ControlLeft]), [DemoAction::Redo]);
        // Z alone picks nothing; 4 alone picks the toggle tool.
        assert_eq!(one_frame(&[KeyZ], &[]), []);
        assert_eq!(one_frame(&[KeyCode::Digit4], &[]), [DemoAction::PickTool(ToolKind::ToggleWall)]);
    }
}
