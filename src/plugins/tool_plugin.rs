//! `ToolPlugin`: pointer tools as messages the fixed step consumes. The demo's pointer writes a
//! [`UseTool`] for each tool it uses in a frame (a script or a test can write the same), and the
//! next fixed step applies them first of all ([`SimulationSystems::Edit`]) through the core's
//! [`Simulation::apply_tool`](crate::sim::simulation::Simulation::apply_tool) arithmetic, counting
//! in the scene's sources every particle they add or remove. While the simulation is paused no
//! fixed step runs, so [`ToolSystems`] applies them at once, as a hand on still water would: either
//! way each is applied once, before the next fixed step.

use super::SimulationSystems;
use super::fluid_plugin::{FluidSolver, Particles, WallCollider};
use super::scene_plugin::SceneSources;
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
            .add_systems(self.schedule, apply_tools.in_set(SimulationSystems::Edit))
            .add_systems(PostUpdate, apply_tools.in_set(ToolSystems).run_if(paused));
    }
}

/// Whether the virtual clock stands still, so no fixed step will consume this frame's tools.
fn paused(time: Res<Time<Virtual>>) -> bool {
    time.is_paused()
}

/// Applies every tool use written so far, each once (they are drained).
fn apply_tools(
    mut uses: ResMut<Messages<UseTool>>,
    mut tools: ResMut<Tools>,
    mut particles: ResMut<Particles>,
    mut sources: ResMut<SceneSources>,
    walls: Res<WallCollider>,
    solver: Res<FluidSolver>,
) {
    let spacing = solver.physics().spacing;
    for UseTool(tool) in uses.drain() {
        tools.apply(tool, &mut particles.0, &mut sources.0, &walls.0, spacing);
    }
}
