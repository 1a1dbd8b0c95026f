//! The Bevy-free simulation core: plain Rust over glam, unit-tested on its own. Besides the
//! fluid it holds the maze generator ([`maze`]).
//!
//! One substep runs the seed's stages in order, each a function here that the Bevy systems in
//! [`crate::fluid`] call unchanged:
//! 1. [`build_hash`]: sort particles by grid cell (and reorder the store to match);
//! 2. [`wcsph::compute_density`]: density and pressure, walls lending the density they hide;
//! 3. [`wcsph::compute_forces`]: pressure (walls pushing back), viscosity, surface tension, gravity;
//! 4. [`integrate`]: choose the substep from the stable bound, then symplectic Euler;
//! 5. [`collide`]: swept collision against walls and the domain.

pub mod geom;
pub mod grid;
pub mod kernels;
pub mod maze;
pub mod particles;
pub mod pbf;
pub mod quadtree;
pub mod reference;
pub mod scene;
pub mod sources;
pub mod stats;
pub mod timestep;
pub mod tools;
pub mod walls;
pub mod wcsph;

use glam::Vec2;
use grid::SpatialHash;
use particles::ParticleStore;
use pbf::{PbfParams, PbfScratch};
use scene::{Scene, SolverKind};
use timestep::{SubstepClock, stable_dt};
use walls::{WallResponse, WallSet};
use wcsph::{ForceReport, SphParams, Threads, for_chunks2};

/// Stage 1: sorts the particles by cell and reorders the store so cell neighbours are contiguous.
pub fn build_hash(store: &mut ParticleStore, hash: &mut SpatialHash) {
    hash.build(&store.pos);
    store.reorder(hash.order());
}

/// The stable substep bound from what the force pass measured: the sound speed of the densest
/// particle, the fastest particle and the largest acceleration.
pub fn stable_substep(params: &SphParams, measured: &ForceReport) -> f32 {
    let nu = params.viscosity / params.rest_density;
    stable_dt(params.h, params.sound_speed_at(measured.max_density), measured.max_speed, nu, measured.max_accel)
}

/// Stage 4: takes the next substep from `clock` within the bound the force pass measured
/// (`measured`) and integrates it; the moment measured there scales the next substep's
/// pressure force.
pub fn integrate(
    threads: Threads,
    params: &mut SphParams,
    measured: &ForceReport,
    store: &mut ParticleStore,
    clock: &mut SubstepClock,
) -> f32 {
    let dt = clock.advance(stable_substep(params, measured));
    wcsph::integrate(threads, store, dt);
    params.pressure_scale = measured.scale_or(params.pressure_scale);
    dt
}

/// Stage 5: moves every particle along its path from `prev` to `pos` as the walls allow.
pub fn collide(threads: Threads, store: &mut ParticleStore, walls: &WallSet, response: WallResponse) {
    let ParticleStore { pos, vel, prev, .. } = store;
    let prev = &prev[..];
    for_chunks2(threads, &mut pos[..], &mut vel[..], |start, x, v| {
        for (k, (x, v)) in x.iter_mut().zip(v.iter_mut()).enumerate() {
            (*x, *v) = walls.collide(prev[start + k], *x, *v, response);
        }
    });
}

/// A self-contained fluid: the core driver used by unit tests and benchmarks, and the reference
/// the Bevy plugin's stages are checked against.
#[derive(Clone, Debug)]
pub struct Simulation {
    /// Particle state.
    pub store: ParticleStore,
    /// Neighbour grid.
    pub hash: SpatialHash,
    /// Walls and domain.
    pub walls: WallSet,
    /// WCSPH parameters.
    pub params: SphParams,
    /// Wall response.
    pub response: WallResponse,
    /// Threads per pass.
    pub threads: Threads,
    /// Substep clock of the current step.
    pub clock: SubstepClock,
    /// Fewest and most substeps per step.
    pub substep_limits: (u32, u32),
    /// The solver.
    pub solver: SolverKind,
    /// PBF settings (used when `solver` is PBF).
    pub pbf: PbfParams,
    /// The fastest particle after the last PBF velocity update (m/s), for the next step bound.
    pub pbf_speed: f32,
    /// PBF's working memory.
    pub pbf_scratch: PbfScratch,
    /// Times the PBF governor halved a substep.
    pub halvings: u64,
}

impl Simulation {
    /// A simulation of `scene`'s walls and fluid blocks (emitters and sinks are the caller's).
    pub fn from_scene(scene: &Scene) -> Self {
        let params = scene.solver.sph_params(scene.spacing, scene.gravity);
        let offset = WallSet::default_offset(scene.domain, scene.spacing);
        let walls = WallSet::new(scene.domain, scene.walls.clone(), params.h, offset);
        let mut store = ParticleStore::default();
        for block in &scene.fluid {
            for p in scene.lattice(block) {
                if !walls.is_blocked(p) {
                    store.push(p, Vec2::ZERO);
                }
            }
        }
        let mut sim = Self::new(
            store,
            walls,
            params,
            scene.solver.wall_response(),
            (scene.solver.min_substeps, scene.solver.max_substeps),
        );
        sim.solver = scene.solver.kind;
        sim.pbf = scene.solver.pbf_params();
        sim
    }

    /// A simulation of the given particles among `walls`, densities computed.
    pub fn new(
        store: ParticleStore,
        walls: WallSet,
        params: SphParams,
        response: WallResponse,
        substep_limits: (u32, u32),
    ) -> Self {
        let hash = SpatialHash::new(walls.domain(), params.h);
        let mut sim = Self {
            store,
            hash,
            walls,
            params,
            response,
            threads: Threads::Rayon,
            clock: SubstepClock::default(),
            substep_limits,
            solver: SolverKind::Wcsph,
            pbf: PbfParams::default(),
            pbf_speed: 0.0,
            pbf_scratch: PbfScratch::default(),
            halvings: 0,
        };
        // Densities and pressures from the start, so the first state is complete and measurable.
        build_hash(&mut sim.store, &mut sim.hash);
        wcsph::compute_density(sim.threads, &sim.params, &sim.hash, Some(&sim.walls), &mut sim.store);
        sim
    }

    /// One substep through all five stages; returns its length (s).
    pub fn substep(&mut self) -> f32 {
        build_hash(&mut self.store, &mut self.hash);
        let dt = match self.solver {
            SolverKind::Wcsph => {
                wcsph::compute_density(self.threads, &self.params, &self.hash, Some(&self.walls), &mut self.store);
                let report =
                    wcsph::compute_forces(self.threads, &self.params, &self.hash, Some(&self.walls), &mut self.store);
                integrate(self.threads, &mut self.params, &report, &mut self.store, &mut self.clock)
            }
            SolverKind::Pbf => {
                let dt = self.clock.advance(pbf::stable_substep(&self.params, &self.pbf, self.pbf_speed));
                let report = pbf::solve(
                    self.threads,
                    &self.params,
                    &self.pbf,
                    &self.hash,
                    Some(&self.walls),
                    &mut self.store,
                    &mut self.pbf_scratch,
                    dt,
                );
                self.clock.shorten(report.dt);
                self.halvings += u64::from(report.halvings);
                let dt = report.dt;
                self.pbf_speed = pbf::update_velocities(
                    self.threads,
                    &self.params,
                    &self.pbf,
                    &self.pbf_scratch,
                    &mut self.store,
                    dt,
                );
                dt
            }
        };
        collide(self.threads, &mut self.store, &self.walls, self.response);
        dt
    }

    /// Advances `step` seconds in as many substeps as the bound needs; returns how many.
    pub fn step(&mut self, step: f32) -> u32 {
        self.clock.begin(step, self.substep_limits.0, self.substep_limits.1);
        self.threads.run(|| {
            while self.clock.wants_more() {
                self.substep();
            }
        });
        self.clock.taken
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn threaded_and_single_runs_are_identical() {
        for kind in [SolverKind::Wcsph, SolverKind::Pbf] {
            let mut scene = Scene::load("dam-break").unwrap();
            scene.set_particle_count(3000).unwrap();
            scene.solver.kind = kind;
            let mut a = Simulation::from_scene(&scene);
            let mut b = a.clone();
            a.threads = Threads::Single;
            b.threads = Threads::Rayon;
            for _ in 0..10 {
                a.step(1.0 / 60.0);
                b.step(1.0 / 60.0);
            }
            assert_eq!(a.store, b.store, "{kind:?}");
        }
    }

    #[test]
    fn dam_break_core_stays_finite_and_contained() {
        let mut scene = Scene::load("dam-break").unwrap();
        scene.set_particle_count(800).unwrap();
        let mut sim = Simulation::from_scene(&scene);
        let n = sim.store.len();
        for _ in 0..30 {
            sim.step(1.0 / 60.0);
        }
        let stats = stats::FluidStats::measure(&sim.store, &sim.walls, &sim.params);
        assert_eq!(stats.particles, n);
        assert_eq!(stats.nonfinite, 0);
        assert_eq!(stats.escaped, 0);
        // Half a second in, the front has left the column.
        assert!(sim.store.pos.iter().any(|p| p.x > 1.5));
    }
}
