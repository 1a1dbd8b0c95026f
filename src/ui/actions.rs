//! What the keys and the panel's buttons do: both write [`DemoAction`] messages, and one
//! exclusive system carries them out, so every control has one implementation.

use super::PanelState;
use crate::plugins::fluid_plugin::Particles;
use crate::plugins::maze_plugin::{MazeConfig, RegenerateMaze};
use crate::plugins::scene_plugin::SceneSources;
use crate::view::ViewMode;
use bevy::app::FixedMain;
use bevy::prelude::*;
use bevy_egui::input::EguiWantsInput;

/// The keys, as the panel and the README list them.
pub const KEYS: [(&str, &str); 7] = [
    ("Space", "pause / resume"),
    ("S", "single step (while paused)"),
    ("C", "reset water"),
    ("R", "regenerate the maze"),
    ("N", "new seed and regenerate"),
    ("V", "next view: water, speed, density, pressure"),
    ("H", "hide / show this panel"),
];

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
    /// Pick a fresh seed, then rebuild the maze.
    NewSeed,
    /// Show or hide the panel.
    TogglePanel,
    /// Cycle the particle view.
    NextView,
}

/// The keys' actions, unless an egui text field has the keyboard.
pub(super) fn keys(keys: Res<ButtonInput<KeyCode>>, egui: Res<EguiWantsInput>, mut actions: MessageWriter<DemoAction>) {
    if egui.wants_any_keyboard_input() {
        return;
    }
    let map = [
        (KeyCode::Space, DemoAction::TogglePause),
        (KeyCode::KeyS, DemoAction::Step),
        (KeyCode::KeyC, DemoAction::ResetWater),
        (KeyCode::KeyR, DemoAction::Regenerate),
        (KeyCode::KeyN, DemoAction::NewSeed),
        (KeyCode::KeyH, DemoAction::TogglePanel),
        (KeyCode::KeyV, DemoAction::NextView),
    ];
    for (key, action) in map {
        if keys.just_pressed(key) {
            actions.write(action);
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
            DemoAction::Regenerate => {
                world.write_message(RegenerateMaze);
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
        }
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

/// Removes every particle and restarts the source counts, so live = emitted − drained − erased
/// keeps holding.
pub fn reset_water(world: &mut World) {
    world.resource_mut::<Particles>().remove_where(|_| true);
    world.resource_mut::<SceneSources>().reset_counts();
}
