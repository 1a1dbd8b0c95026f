//! A whole scene stepped without Bevy: the fluid and the scene's sources, in the order the Bevy
//! plugins run them each fixed step (sinks and emitters, then the substeps).

use super::fluid::Fluid;
use super::fluid::particles::ParticleStore;
use super::scene::Scene;
use super::scene::sources::Sources;
use super::walls::WallSet;
use glam::Vec2;

/// A scene's fluid and sources.
#[derive(Clone, Debug)]
pub struct Simulation {
    /// The fluid.
    pub fluid: Fluid,
    /// The emitters and sinks, with their counts.
    pub sources: Sources,
}

impl Simulation {
    /// The start of `scene`: its fluid blocks filled at the spacing (lattice sites inside a wall
    /// left out), densities computed, sources ready.
    pub fn from_scene(scene: &Scene) -> Self {
        let walls = WallSet::for_physics(scene.domain, scene.walls.clone(), &scene.physics);
        let mut store = ParticleStore::default();
        for block in &scene.fluid {
            for p in scene.lattice(block) {
                if walls.is_free(p) {
                    store.push(p, Vec2::ZERO);
                }
            }
        }
        Self { fluid: Fluid::new(&scene.physics, walls, store), sources: Sources::new(scene) }
    }

    /// One fixed step of `dt` seconds: sinks drain and emitters pour, then the fluid substeps.
    pub fn step(&mut self, dt: f32) {
        let f = &mut self.fluid;
        let spacing = f.solver.physics().spacing;
        self.sources.run(dt, f.counters.sim_time, spacing, &mut f.store, &f.walls);
        f.step(dt);
    }

    /// Moves the scene's walls, domain and sources to where `scene` has them (a regenerated
    /// maze); the particles stay, and any a new wall covers is moved out.
    pub fn relayout(&mut self, scene: &Scene) {
        self.fluid.set_walls(scene.domain, scene.walls.clone());
        self.sources.relayout(scene);
    }
}
