//! The fluid: a packed particle store stepped in substeps, each the seed's five stages.
//!
//! [`Stage`] lists the stages and [`StageParts::run`] runs one over borrowed pieces of a fluid.
//! The core driver [`Fluid`] lends its own fields; the Bevy plugin lends its resources, one stage
//! per system. Both run the same code, which `tests/pipeline.rs` checks to the last bit.

pub mod grid;
pub mod kernels;
pub mod particles;
pub mod pbf;
pub mod solver;
pub mod stats;
pub mod tension;
pub mod threads;
pub mod timestep;
pub mod wcsph;

use crate::sim::geom::Aabb;
use crate::sim::physics::Physics;
use crate::sim::walls::WallSet;
use grid::SpatialHash;
use particles::ParticleStore;
use serde::Serialize;
use solver::{Env, Solver};
use stats::FluidStats;
use threads::Threads;
use timestep::SubstepClock;

/// The stages of one substep, run in this order. What each does under each solver:
///
/// | stage | WCSPH | PBF |
/// |---|---|---|
/// | 1. `BuildHash` | sort the particles into the neighbour grid (the store is reordered to match) | the same |
/// | 2. `Density` | density and Tait pressure, walls lending the density they hide | take the substep, predict positions, sort by them, find the pairs, solve the density constraint |
/// | 3. `Forces` | pressure, viscosity, surface tension and gravity as accelerations | velocities from the solved positions, vorticity confinement, XSPH |
/// | 4. `Integrate` | take the substep within the stable bound, symplectic Euler | nothing: the solve moved the particles |
/// | 5. `Collide` | sweep each particle's path against the walls and the domain | the same |
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "app", derive(bevy::ecs::schedule::SystemSet))]
pub enum Stage {
    /// 1. Neighbour grid.
    BuildHash,
    /// 2. Density (PBF: the constraint solve).
    Density,
    /// 3. Forces (PBF: velocities).
    Forces,
    /// 4. Integration (PBF: none).
    Integrate,
    /// 5. Wall collision.
    Collide,
}

impl Stage {
    /// Every stage, in the order a substep runs them.
    pub const ALL: [Stage; 5] = [Self::BuildHash, Self::Density, Self::Forces, Self::Integrate, Self::Collide];
}

/// Running totals of a fluid's stepping.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
#[cfg_attr(feature = "app", derive(bevy::reflect::Reflect))]
pub struct Counters {
    /// Simulated time covered (s).
    pub sim_time: f64,
    /// Fixed steps taken.
    pub steps: u64,
    /// Substeps taken.
    pub substeps: u64,
    /// Σ particles over substeps: the work done.
    pub particle_steps: u64,
    /// Fixed steps whose substep cap bound (time was dropped there).
    pub capped_steps: u64,
    /// Substeps in the last fixed step.
    pub last_substeps: u32,
    /// Substeps the PBF governor halved.
    pub halvings: u64,
    /// Particle-substeps whose path touched a wall, by the independent crossing check (0 unless
    /// the collision response let one through).
    pub crossed: u64,
    /// Times the wall collider was rebuilt.
    pub wall_rebuilds: u64,
    /// Particles moved out of walls that appeared on top of them.
    pub relocated: u64,
}

impl Counters {
    /// Counts a finished substep of `particles` particles.
    pub fn count_substep(&mut self, particles: usize) {
        self.substeps += 1;
        self.particle_steps += particles as u64;
    }

    /// Counts a rebuilt wall collider that moved `relocated` particles out of new walls.
    pub fn walls_installed(&mut self, relocated: usize) {
        self.wall_rebuilds += 1;
        self.relocated += relocated as u64;
    }

    /// Counts a finished fixed step.
    pub fn count_step(&mut self, clock: &SubstepClock) {
        self.sim_time += f64::from(clock.step - clock.remaining);
        self.steps += 1;
        self.last_substeps = clock.taken;
        self.capped_steps += u64::from(clock.capped());
    }
}

/// Mutable borrows of everything a stage touches.
pub struct StageParts<'a> {
    /// Threads each pass runs on.
    pub threads: Threads,
    /// The particles.
    pub store: &'a mut ParticleStore,
    /// The solver and its state.
    pub solver: &'a mut Solver,
    /// The neighbour grid.
    pub grid: &'a mut SpatialHash,
    /// Walls and domain.
    pub walls: &'a WallSet,
    /// The current fixed step's substep clock.
    pub clock: &'a mut SubstepClock,
    /// Running totals.
    pub counters: &'a mut Counters,
}

impl StageParts<'_> {
    /// Runs one stage (see [`Stage`] for what each does).
    pub fn run(&mut self, stage: Stage) {
        let StageParts { threads, store, solver, grid, walls, clock, counters } = self;
        let env = Env { threads: *threads, grid, walls };
        match stage {
            Stage::BuildHash => build_hash(store, grid),
            Stage::Density => counters.halvings += u64::from(solver.density(env, store, clock)),
            Stage::Forces => solver.forces(env, store, clock),
            Stage::Integrate => solver.integrate(env, store, clock),
            Stage::Collide => counters.crossed += collide(*threads, store, walls, solver.physics()),
        }
    }
}

/// Stage 1: sorts the particles by cell and reorders the store so cell neighbours are contiguous.
pub fn build_hash(store: &mut ParticleStore, grid: &mut SpatialHash) {
    grid.build(&store.pos);
    store.reorder(grid.order());
}

/// Stage 5: moves every particle along its path from `prev` to `pos` as the walls allow, and
/// returns how many paths the independent check found touching a wall.
fn collide(threads: Threads, store: &mut ParticleStore, walls: &WallSet, physics: &Physics) -> u64 {
    let response = physics.wall_response();
    let ParticleStore { pos, vel, prev, .. } = store;
    let prev = &prev[..];
    let crossed = threads::map_chunks2(threads, &mut pos[..], &mut vel[..], |start, x, v| {
        let mut crossed = 0u64;
        for (k, (x, v)) in x.iter_mut().zip(v.iter_mut()).enumerate() {
            let ((p, u), path) = walls.collide_path(prev[start + k], *x, *v, response);
            (*x, *v) = (p, u);
            crossed += u64::from(walls.crossing().path_crosses(path.points()));
        }
        crossed
    });
    crossed.into_iter().sum()
}

/// A whole fluid owned in one place: the core driver the sweep, the benchmarks and the core's
/// own tests step, running the same stages as the Bevy plugin.
#[derive(Clone, Debug)]
pub struct Fluid {
    /// The particles.
    pub store: ParticleStore,
    /// The solver and its state.
    pub solver: Solver,
    /// The neighbour grid.
    pub grid: SpatialHash,
    /// Walls and domain.
    pub walls: WallSet,
    /// The current fixed step's substep clock.
    pub clock: SubstepClock,
    /// Running totals.
    pub counters: Counters,
    /// Threads each pass runs on.
    pub threads: Threads,
}

impl Fluid {
    /// The particles of `store` among `walls`, stepped by a solver for `physics`; densities and
    /// pressures are computed at once, so the first state is complete and measurable.
    pub fn new(physics: &Physics, walls: WallSet, store: ParticleStore) -> Self {
        let solver = Solver::new(physics);
        let grid = SpatialHash::new(walls.domain(), solver.physics().h());
        let mut fluid = Self {
            store,
            solver,
            grid,
            walls,
            clock: SubstepClock::default(),
            counters: Counters::default(),
            threads: Threads::default(),
        };
        fluid.prime();
        fluid
    }

    /// Sorts the store and fills in densities and pressures (by the WCSPH density pass, which
    /// PBF's solve overwrites on its first substep).
    fn prime(&mut self) {
        build_hash(&mut self.store, &mut self.grid);
        wcsph::compute_density(self.threads, self.solver.params(), &self.grid, Some(&self.walls), &mut self.store);
    }

    /// Lends every piece a stage touches.
    pub fn parts(&mut self) -> StageParts<'_> {
        StageParts {
            threads: self.threads,
            store: &mut self.store,
            solver: &mut self.solver,
            grid: &mut self.grid,
            walls: &self.walls,
            clock: &mut self.clock,
            counters: &mut self.counters,
        }
    }

    /// One substep: every stage in order.
    pub fn substep(&mut self) {
        let mut parts = self.parts();
        for stage in Stage::ALL {
            parts.run(stage);
        }
    }

    /// Advances `step` seconds in as many substeps as the stable bound needs (within the
    /// settings' substep limits); returns how many it took.
    pub fn step(&mut self, step: f32) -> u32 {
        let physics = self.solver.physics();
        self.clock.begin(step, physics.min_substeps, physics.max_substeps);
        self.threads.run(|| {
            while self.clock.wants_more() {
                self.substep();
                self.counters.count_substep(self.store.len());
            }
        });
        self.counters.count_step(&self.clock);
        self.clock.taken
    }

    /// Takes new settings: the solver's, and the grid's and walls' layout when h or the spacing
    /// changed (a particle left inside a wall is moved out).
    pub fn configure(&mut self, physics: &Physics) {
        let (h, spacing) = (self.solver.physics().h(), self.solver.physics().spacing);
        if !self.solver.configure(physics) {
            return;
        }
        let p = *self.solver.physics();
        if p.h() != h || p.spacing != spacing {
            self.grid.configure(self.walls.domain(), p.h());
            let walls = self.walls.for_new_physics(&p);
            self.install_walls(walls);
        }
    }

    /// Replaces the walls and domain; particles a new wall covers are moved out, none is lost.
    pub fn set_walls(&mut self, domain: Aabb, walls: Vec<Aabb>) {
        let set = WallSet::for_physics(domain, walls, self.solver.physics());
        if set.domain() != self.walls.domain() {
            self.grid.configure(domain, self.solver.physics().h());
        }
        self.install_walls(set);
    }

    fn install_walls(&mut self, walls: WallSet) {
        self.counters.walls_installed(walls.relocate(&mut self.store));
        self.walls = walls;
    }

    /// The fluid's health now (densities from the last substep).
    pub fn stats(&self) -> FluidStats {
        FluidStats::measure(&self.store, &self.walls, self.solver.params())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::catalog::builtin;
    use crate::sim::physics::{Preset, SolverKind};
    use crate::sim::simulation::Simulation;
    use glam::Vec2;

    #[test]
    fn threaded_and_single_runs_are_identical() {
        for (solver, preset) in
            [(SolverKind::Wcsph, None), (SolverKind::Pbf, None), (SolverKind::Pbf, Some(Preset::Open))]
        {
            let mut scene = builtin("dam-break").unwrap();
            scene.set_particle_count(3000).unwrap();
            scene.physics.solver = solver;
            if let Some(p) = preset {
                p.apply(&mut scene.physics);
            }
            let mut a = Simulation::from_scene(&scene).fluid;
            let mut b = a.clone();
            a.threads = Threads::Single;
            b.threads = Threads::Rayon;
            for _ in 0..10 {
                a.step(1.0 / 60.0);
                b.step(1.0 / 60.0);
            }
            assert_eq!(a.store, b.store, "{solver} {preset:?}");
        }
    }

    #[test]
    fn a_drop_falling_from_rest_is_where_half_g_t_squared_says() {
        // PBF's substeps are a fixed 1/120 s here, so leapfrog started at the half step is
        // exact; a full first kick would put the drop ½ g Δt t = 2 cm lower at t = 0.5 s.
        let physics = Physics { solver: SolverKind::Pbf, spacing: 0.025, ..Physics::default() };
        let domain = Aabb { min: Vec2::ZERO, max: Vec2::new(1.0, 4.0) };
        let mut store = ParticleStore::default();
        let start = Vec2::new(0.5, 3.5);
        store.push(start, Vec2::ZERO);
        let mut fluid = Fluid::new(&physics, WallSet::for_physics(domain, vec![], &physics), store);
        for _ in 0..30 {
            fluid.step(1.0 / 60.0);
        }
        let t = fluid.counters.sim_time as f32;
        let exact = start.y + 0.5 * physics.gravity.y * t * t;
        assert_eq!(fluid.counters.substeps, 60);
        // Within the rounding of velocities taken from f32 positions 3 m up (about 0.2 mm).
        assert!((fluid.store.pos[0].y - exact).abs() < 1e-3, "{} against {exact}", fluid.store.pos[0].y);
    }

    #[test]
    fn dam_break_core_stays_finite_and_contained() {
        let mut scene = builtin("dam-break").unwrap();
        scene.set_particle_count(800).unwrap();
        let mut fluid = Simulation::from_scene(&scene).fluid;
        let n = fluid.store.len();
        for _ in 0..30 {
            fluid.step(1.0 / 60.0);
        }
        let stats = fluid.stats();
        assert_eq!(stats.particles, n);
        assert_eq!(stats.nonfinite, 0);
        assert_eq!(stats.escaped, 0);
        // Half a second in, the front has left the column.
        assert!(fluid.store.pos.iter().any(|p| p.x > 1.5));
        assert_eq!(fluid.counters.steps, 30);
        assert!((fluid.counters.sim_time - 0.5).abs() < 1e-5);
    }
}
