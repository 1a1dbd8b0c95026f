//! `MazePlugin`: the pour scene's maze, regenerated on request while the water flows.
//!
//! A [`RegenerateMaze`] message rebuilds the maze from [`MazeConfig`] and lays it out as the
//! catalog's pour scene does: the old wall entities are despawned and new ones spawned, the
//! domain follows, and the sources move to the new entry and exit keeping their rates and caps.
//! The particles stay: the fluid's sync rebuilds its collider and moves any particle a new wall
//! covers to the nearest free spot, so none is lost or left inside.

use super::SimulationSystems;
use super::fluid_plugin::{FluidDomain, Wall};
use super::scene_plugin::SceneSources;
use crate::sim::catalog::{POUR_PARTICLES, pour_layout, pour_scene};
use crate::sim::maze::layout::MazeLayout;
use crate::sim::maze::stats::MazeStats;
use crate::sim::maze::{Maze, MazeSettings};
use bevy::prelude::*;

/// The maze to build: the core's [`MazeSettings`], unchanged. Values outside their bounds are
/// clamped when the maze is generated.
#[derive(Resource, Reflect, Clone, Copy, Debug, Default, PartialEq, Deref, DerefMut)]
#[reflect(Resource)]
pub struct MazeConfig(pub MazeSettings);

/// Asks for the maze to be rebuilt from [`MazeConfig`].
#[derive(Message, Debug, Clone, Copy, Default)]
pub struct RegenerateMaze;

/// The maze standing now, with its layout and statistics.
#[derive(Resource, Debug, Clone)]
pub struct CurrentMaze {
    /// The grid.
    pub maze: Maze,
    /// Where it sits in the world.
    pub layout: MazeLayout,
    /// What the water faces.
    pub stats: MazeStats,
}

super::scheduled_plugin!(
    /// Maze regeneration.
    MazePlugin
);

impl Plugin for MazePlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<MazeConfig>()
            .add_message::<RegenerateMaze>()
            .add_systems(self.schedule, regenerate.in_set(SimulationSystems::Edit));
    }
}

/// Rebuilds the walls, domain and source placement from the config when asked.
fn regenerate(
    mut requests: MessageReader<RegenerateMaze>,
    config: Res<MazeConfig>,
    walls: Query<Entity, With<Wall>>,
    mut commands: Commands,
    mut domain: ResMut<FluidDomain>,
    mut sources: ResMut<SceneSources>,
) {
    if requests.read().count() == 0 {
        return;
    }
    let maze = Maze::generate(&config.0);
    let scene = pour_scene(&maze, POUR_PARTICLES);
    for e in &walls {
        commands.entity(e).despawn();
    }
    for w in &scene.walls {
        commands.spawn((Name::new("maze wall"), Wall(*w)));
    }
    if domain.0 != scene.domain {
        domain.0 = scene.domain;
    }
    sources.relayout(&scene);
    let (layout, stats) = (pour_layout(&maze), maze.stats());
    commands.insert_resource(CurrentMaze { maze, layout, stats });
}
