//! `ToolPlugin`: pointer tools as messages the fixed step consumes. The demo's pointer writes a
//! [`UseTool`] for each tool it uses in a frame (a script or a test can write the same), and the
//! next fixed step applies them first of all ([`SimulationSystems::Edit`]) through the core's
//! [`Simulation::apply_tool`](crate::sim::simulation::Simulation::apply_tool) arithmetic, counting
//! in the scene's sources every particle they add or remove. While the simulation is paused no
//! fixed step runs, so [`ToolSystems`] applies them at once, as a hand on still water would: either
//! way each is applied once, before the next fixed step.

use super::EditSystems;
use super::fluid_plugin::{FluidSolver, Particles, WallCollider};
use super::level_plugin::{admit, record};
use super::scene_plugin::SceneSources;
use crate::sim::play::level::PlayInput;
use crate::sim::tools::{Tool, Toolbox};
use bevy::prelude::*;

/// One use of a pointer tool.
#[derive(Message, Clone, Copy, Debug, PartialEq)]
pub struct UseTool(pub Tool);

/// The tools' state between uses.
#[derive(Resource, Default, Debug, Deref, DerefMut)]
pub struct Tools(pub Toolbox);

/// The system that applies tool uses while the simulation is paused, in `PostUpdate`; whatever
/// writes them runs before it.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ToolSystems;

super::scheduled_plugin!(
    /// Pointer tools.
    ToolPlugin
);

impl Plugin for ToolPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<Tools>()
            .add_message::<UseTool>()
            .add_systems(self.schedule, apply_tools.in_set(EditSystems::Tools))
            .add_systems(PostUpdate, apply_tools.in_set(ToolSystems).run_if(paused));
    }
}

/// Whether the virtual clock stands still, so no fixed step will consume this frame's tools.
fn paused(time: Res<Time<Virtual>>) -> bool {
    time.is_paused()
}

/// Applies every tool use written so far, each once (they are drained), that a level allows.
fn apply_tools(world: &mut World) {
    let uses: Vec<Tool> = world.resource_mut::<Messages<UseTool>>().drain().map(|u| u.0).collect();
    for tool in uses {
        let play = PlayInput::Tool(tool);
        if admit(world, &play).is_err() {
            continue;
        }
        record(world, play);
        world.resource_scope(|world, mut tools: Mut<Tools>| {
            let spacing = world.resource::<FluidSolver>().physics().spacing;
            world.resource_scope(|world, mut particles: Mut<Particles>| {
                world.resource_scope(|world, mut sources: Mut<SceneSources>| {
                    let walls = &world.resource::<WallCollider>().0;
                    tools.apply(tool, &mut particles.0, &mut sources.0, walls, spacing);
                });
            });
        });
    }
}
