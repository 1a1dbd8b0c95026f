//! The Bevy layer over the core: one plugin per concern, gathered in [`MazeflowPlugins`]. All of
//! them run under `MinimalPlugins`, so the headless runner and the tests use the same group as
//! the demo (which adds the view and the panel on top).
//!
//! | plugin | what |
//! |---|---|
//! | [`FluidPlugin`] | the particles as one resource, the config, the walls, and the substep loop |
//! | [`ScenePlugin`] | loads a scene into the world and runs its emitters and sinks |
//! | [`SandboxPlugin`] | the world a player edits: walls toggled, drawn and erased, the source and drain moved, the maze regenerated, undo and redo |
//! | [`ToolPlugin`] | applies pointer tools to the water, counting what they add and remove |
//! | [`LevelPlugin`] | a level's rules: inputs it refuses, the log a replay is made of, the judgement after each step |

pub mod fluid_plugin;
pub mod level_plugin;
pub mod sandbox_plugin;
pub mod scene_plugin;
pub mod tool_plugin;

pub use fluid_plugin::{FluidPlugin, FluidSubstep, FluidSystems};
pub use level_plugin::LevelPlugin;
pub use sandbox_plugin::SandboxPlugin;
pub use scene_plugin::ScenePlugin;
pub use tool_plugin::ToolPlugin;

use bevy::app::{PluginGroup, PluginGroupBuilder};
use bevy::ecs::schedule::SystemSet;

/// Declares a plugin that runs its fixed-step work in a schedule of the caller's choice:
/// `new(schedule)`, and `Default` in `FixedUpdate`.
macro_rules! scheduled_plugin {
    ($(#[$meta:meta])* $name:ident) => {
        $(#[$meta])*
        pub struct $name {
            schedule: bevy::ecs::schedule::InternedScheduleLabel,
        }

        impl $name {
            /// The plugin with its fixed-step work in `schedule`.
            pub fn new(schedule: impl bevy::ecs::schedule::ScheduleLabel) -> Self {
                Self { schedule: bevy::ecs::schedule::ScheduleLabel::intern(&schedule) }
            }
        }

        impl Default for $name {
            /// In `FixedUpdate`.
            fn default() -> Self {
                Self::new(bevy::app::FixedUpdate)
            }
        }
    };
}

pub(crate) use scheduled_plugin;

/// What one fixed step of the simulation runs, chained in the plugins' schedule:
/// 1. `Edit`: the player's inputs take effect, in [`EditSystems`]' order;
/// 2. `Sync`: the solver takes the config and the collider the walls (a particle a new wall
///    covers is moved out);
/// 3. `Sources`: sinks drain, then emitters pour;
/// 4. `Substeps`: the [`FluidSubstep`] schedule, as many times as the stable bound asks;
/// 5. `Judge`: a level's rules, after the step.
#[derive(SystemSet, Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SimulationSystems {
    /// 1. Player inputs and scene edits.
    Edit,
    /// 2. Config and walls into the solver.
    Sync,
    /// 3. Emitters and sinks.
    Sources,
    /// 4. The substep loop.
    Substeps,
    /// 5. The level's judgement.
    Judge,
}

/// The order inputs take effect in within [`SimulationSystems::Edit`], which a replay keeps:
/// changes to the world, then tools on the water, then changed settings.
#[derive(SystemSet, Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum EditSystems {
    /// The sandbox's inputs.
    World,
    /// Pointer tools.
    Tools,
    /// Settings the panel changed, logged for a replay.
    Settings,
}

scheduled_plugin!(
    /// Every simulation plugin, each running its fixed-step work in one schedule.
    ///
    /// ```no_run
    /// # use bevy::prelude::*;
    /// # use mazeflow::plugins::MazeflowPlugins;
    /// App::new().add_plugins((MinimalPlugins, MazeflowPlugins::default()));
    /// ```
    #[derive(Clone, Copy, Debug)]
    MazeflowPlugins
);

impl PluginGroup for MazeflowPlugins {
    fn build(self) -> PluginGroupBuilder {
        PluginGroupBuilder::start::<Self>()
            .add(FluidPlugin::new(self.schedule))
            .add(ScenePlugin::new(self.schedule))
            .add(SandboxPlugin::new(self.schedule))
            .add(ToolPlugin::new(self.schedule))
            .add(LevelPlugin::new(self.schedule))
    }
}
