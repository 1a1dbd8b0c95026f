//! `ToolPlugin`: pointer tools as messages. The demo's pointer writes a [`UseTool`] for each
//! tool it uses in a frame (a script or a test can write the same), and [`ToolSystems`] applies
//! them to the particles, counting in the scene's sources every particle they add or remove.
//! Tools act every frame, paused or not, as a hand on the water would.

use super::fluid_plugin::{FluidConfig, Particles, WallCollider};
use super::scene_plugin::SceneSources;
use crate::sim::tools::{Tool, Toolbox};
use bevy::prelude::*;

/// One use of a pointer tool.
#[derive(Message, Clone, Copy, Debug, PartialEq)]
pub struct UseTool(pub Tool);

/// The tools' state between uses.
#[derive(Resource, Default, Debug, Deref, DerefMut)]
pub struct Tools(pub Toolbox);

/// The system that applies the frame's [`UseTool`] messages, in `PostUpdate`; whatever writes
/// them runs before it.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ToolSystems;

/// Pointer tools.
pub struct ToolPlugin;

impl Plugin for ToolPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<Tools>().add_message::<UseTool>().add_systems(PostUpdate, apply_tools.in_set(ToolSystems));
    }
}

fn apply_tools(
    mut uses: MessageReader<UseTool>,
    mut tools: ResMut<Tools>,
    mut particles: ResMut<Particles>,
    mut sources: ResMut<SceneSources>,
    walls: Res<WallCollider>,
    config: Res<FluidConfig>,
) {
    for UseTool(tool) in uses.read() {
        tools.apply(*tool, &mut particles.0, &mut sources.0, &walls.0, config.spacing);
    }
}
