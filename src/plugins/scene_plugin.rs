//! `ScenePlugin`: puts a [`Scene`] into the world and runs its emitters and sinks.
//!
//! Loading a scene sets the [`FluidConfig`] and [`FluidDomain`], replaces the [`Wall`] entities,
//! fills the fluid blocks and installs the scene's sources. The sources run each fixed step in
//! [`SimulationSystems::Sources`], and every particle they add or remove is counted.

use super::SimulationSystems;
use super::fluid_plugin::{
    FluidClock, FluidConfig, FluidCounters, FluidDomain, FluidSolver, NeighborGrid, Particles, Wall, WallCollider,
};
use super::sandbox_plugin::SandboxState;
use super::tool_plugin::Tools;
use crate::sim::scene::Scene;
use crate::sim::scene::sources::Sources;
use crate::sim::simulation::Simulation;
use bevy::prelude::*;

/// The scene's emitters and sinks with their counts (the core's [`Sources`]).
#[derive(Resource, Default, Debug, Deref, DerefMut)]
pub struct SceneSources(pub Sources);

/// The scene loaded last.
#[derive(Resource, Debug, Clone, Deref)]
pub struct ActiveScene(pub Scene);

super::scheduled_plugin!(
    /// Scene loading and sources.
    ScenePlugin
);

impl Plugin for ScenePlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<SceneSources>().add_systems(self.schedule, run_sources.in_set(SimulationSystems::Sources));
    }
}

/// Replaces whatever the world holds with `scene`: config, domain, walls, particles, solver,
/// sources and tools, exactly as the core's [`Simulation::from_scene`] builds them.
pub fn load_scene(world: &mut World, scene: &Scene) {
    let mut old = world.query_filtered::<Entity, With<Wall>>();
    let old: Vec<Entity> = old.iter(world).collect();
    for e in old {
        world.despawn(e);
    }
    for w in &scene.walls {
        world.spawn((Name::new("wall"), Wall(*w)));
    }
    let Simulation { fluid, sources, tools } = Simulation::from_scene(scene);
    world.insert_resource(FluidConfig(*fluid.solver.physics()));
    world.insert_resource(FluidDomain(scene.domain));
    world.insert_resource(Particles(fluid.store));
    world.insert_resource(FluidSolver(fluid.solver));
    world.insert_resource(NeighborGrid(fluid.grid));
    world.insert_resource(WallCollider(fluid.walls));
    world.insert_resource(FluidClock(fluid.clock));
    world.insert_resource(FluidCounters::default());
    world.insert_resource(SceneSources(sources));
    world.insert_resource(Tools(tools));
    world.insert_resource(ActiveScene(scene.clone()));
    world.insert_resource(SandboxState::new(scene));
}

fn run_sources(
    time: Res<Time>,
    config: Res<FluidConfig>,
    counters: Res<FluidCounters>,
    collider: Res<WallCollider>,
    mut sources: ResMut<SceneSources>,
    mut particles: ResMut<Particles>,
) {
    sources.run(time.delta_secs(), counters.sim_time, config.spacing, &mut particles.0, &collider.0);
}
