//! `ScenePlugin`: puts a [`Scene`] into the world and runs its emitters and sinks.
//!
//! Loading a scene sets the [`FluidConfig`] and [`FluidDomain`], replaces the [`Wall`] entities,
//! fills the fluid blocks and installs the scene's sources. Sources run in `FixedUpdate` before
//! [`FluidStep`], and every particle they add or remove is counted.

use crate::fluid::{FluidConfig, FluidCounters, FluidDomain, FluidStep, Particles, Wall, WallCollider, runtime};
use crate::sim::{Simulation, geom::Aabb, scene::Scene, sources::EmitterState};
use bevy::prelude::*;

/// The scene's emitters, sinks and their counts.
#[derive(Resource, Default, Debug)]
pub struct SceneSources {
    /// Emitters with their running state.
    pub emitters: Vec<EmitterState>,
    /// Drain rectangles.
    pub sinks: Vec<Aabb>,
    /// Particle spacing the emitters fill at (m).
    pub spacing: f32,
    /// Particles added by emitters so far.
    pub emitted: u64,
    /// Particles removed by sinks so far.
    pub drained: u64,
    /// Particles removed by the pointer's eraser so far.
    pub erased: u64,
    /// Simulated time of the first drain (s).
    pub first_drain: Option<f64>,
    /// Particles drained per second, averaged over about the last second (1/s).
    pub flow_rate: f32,
}

/// How far back the flow rate looks (s).
const FLOW_MEMORY: f32 = 1.0;

/// The scene loaded last.
#[derive(Resource, Debug, Clone, Deref)]
pub struct ActiveScene(pub Scene);

/// Scene loading and sources.
pub struct ScenePlugin;

/// The emitters and sinks, run each fixed step before the fluid.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct SourceSystems;

impl Plugin for ScenePlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<SceneSources>()
            .add_systems(FixedUpdate, run_sources.in_set(SourceSystems).before(FluidStep));
    }
}

/// Replaces whatever the world holds with `scene`: config, domain, walls, particles and sources.
pub fn load_scene(world: &mut World, scene: &Scene) {
    let mut old = world.query_filtered::<Entity, With<Wall>>();
    let old: Vec<Entity> = old.iter(world).collect();
    for e in old {
        world.despawn(e);
    }
    let config = FluidConfig::from_settings(&scene.solver, scene.spacing, scene.gravity);
    world.insert_resource(runtime(&config));
    world.insert_resource(config);
    world.insert_resource(FluidDomain(Rect::from_corners(scene.domain.min, scene.domain.max)));
    for w in &scene.walls {
        world.spawn((Name::new("wall"), Wall(Rect::from_corners(w.min, w.max))));
    }
    // The core builds the fill (with densities), so both agree on what a scene holds.
    let sim = Simulation::from_scene(scene);
    world.insert_resource(Particles(sim.store));
    // Measurable before the first step; the wall sync rebuilds it from the entities anyway.
    world.insert_resource(WallCollider(Some(sim.walls)));
    world.insert_resource(SceneSources {
        emitters: scene.emitters.iter().cloned().map(EmitterState::new).collect(),
        sinks: scene.sinks.iter().map(|s| s.area).collect(),
        spacing: scene.spacing,
        emitted: 0,
        drained: 0,
        erased: 0,
        first_drain: None,
        flow_rate: 0.0,
    });
    world.insert_resource(ActiveScene(scene.clone()));
}

fn run_sources(
    time: Res<Time>,
    counters: Res<FluidCounters>,
    collider: Res<WallCollider>,
    mut sources: ResMut<SceneSources>,
    mut particles: ResMut<Particles>,
) {
    let drained = crate::sim::sources::drain(&mut particles.0, &sources.sinks) as u64;
    sources.drained += drained;
    if drained > 0 && sources.first_drain.is_none() {
        sources.first_drain = Some(counters.sim_time);
    }
    let dt = time.delta_secs();
    if dt > 0.0 {
        // An exponential average with a one-second memory.
        let blend = (dt / FLOW_MEMORY).min(1.0);
        sources.flow_rate += (drained as f32 / dt - sources.flow_rate) * blend;
    }
    let Some(walls) = &collider.0 else { return };
    let spacing = sources.spacing;
    let mut emitted = 0u64;
    for e in &mut sources.emitters {
        emitted += e.emit(dt, spacing, &mut particles.0, walls) as u64;
    }
    sources.emitted += emitted;
}
