//! A whole scene stepped without Bevy: the fluid and the scene's sources, in the order the Bevy
//! plugins run them each fixed step (sinks and emitters, then the substeps).

use super::fluid::Fluid;
use super::fluid::particles::ParticleStore;
use super::scene::Scene;
use super::scene::sources::Sources;
use super::tools::{Tool, Toolbox};
use super::walls::WallSet;
use glam::Vec2;

/// A scene's fluid and sources.
#[derive(Clone, Debug)]
pub struct Simulation {
    /// The fluid.
    pub fluid: Fluid,
    /// The emitters and sinks, with their counts.
    pub sources: Sources,
    /// The pointer tools' state between uses.
    pub tools: Toolbox,
}

impl Simulation {
    /// The start of `scene`: its fluid blocks filled at the spacing (lattice sites inside a wall
    /// left out), densities computed, sources ready.
    pub fn from_scene(scene: &Scene) -> Self {
        let p = scene.physics.clamped();
        let walls = WallSet::for_fluid(scene.domain, scene.walls.clone(), p.spacing, p.h());
        let mut store = ParticleStore::default();
        for block in &scene.fluid {
            for p in scene.lattice(block) {
                if walls.is_free(p) {
                    store.push(p, Vec2::ZERO);
                }
            }
        }
        let fluid = Fluid::new(&scene.physics, scene.domain, scene.walls.clone(), store);
        Self { fluid, sources: Sources::new(scene), tools: Toolbox::default() }
    }

    /// One fixed step of `dt` seconds: sinks drain and emitters pour, then the fluid substeps.
    pub fn step(&mut self, dt: f32) {
        let f = &mut self.fluid;
        let spacing = f.solver.physics().spacing;
        self.sources.run(dt, f.counters.sim_time, spacing, &mut f.store, &f.walls);
        f.step(dt);
    }

    /// Applies a pointer tool to the water, counting what it adds or removes, as the App does
    /// before its next fixed step; returns how many particles it touched, added or removed.
    pub fn apply_tool(&mut self, tool: Tool) -> usize {
        let f = &mut self.fluid;
        self.tools.apply(tool, &mut f.store, &mut self.sources, &f.walls, f.solver.physics().spacing)
    }

    /// Moves the scene's walls, domain and sources to where `scene` has them (a regenerated
    /// maze); the particles stay, and any a new wall covers is moved out.
    pub fn relayout(&mut self, scene: &Scene) {
        self.fluid.set_walls(scene.domain, scene.walls.clone());
        self.sources.relayout(scene);
    }
}
