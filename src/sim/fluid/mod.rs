//! The fluid: a packed particle store stepped in substeps, each the seed's five stages.
//!
//! [`Stage`] lists the stages and [`StageParts::run`] runs one over borrowed pieces of a fluid.
//! The substep loop ([`step`]) and the sync of settings and walls ([`StageParts::sync`]) are one
//! core driver over a [`SubstepHost`]: the core's [`Fluid`] lends its own fields, and the Bevy
//! plugin lends its resources and runs each stage as a system. Both run the same code, which
//! `tests/pipeline.rs` checks to the last bit.
//!
//! The fluid layer sits on the settings, the geometry, the kernels and the walls, and nothing
//! above it (scenes, mazes, play) is imported here.

pub mod grid;
pub mod params;
pub mod particles;
pub mod pbf;
pub mod simd;
pub mod solver;
pub mod stats;
pub mod tension;
pub mod threads;
pub mod timestep;
pub mod wcsph;

use crate::sim::geom::Aabb;
use crate::sim::physics::Physics;
use crate::sim::walls::{WallResponse, WallSet};
use grid::SpatialHash;
use particles::ParticleStore;
use serde::Serialize;
use simd::Lanes;
use solver::{Env, Solver};
use stats::FluidStats;
use threads::{Exec, Threads};
use timestep::SubstepClock;

/// The stages of one substep, run in this order. What each does under each solver:
///
/// | stage | WCSPH | PBF |
/// |---|---|---|
/// | 1. `BuildHash` | sort the particles into the neighbour grid (the store is reordered to match) | the same |
/// | 2. `Density` | density and Tait pressure, walls lending the density they hide | take the substep, predict positions, sort by them, find the pairs, solve the density constraint |
/// | 3. `Forces` | pressure, viscosity, surface tension and gravity as accelerations | velocities from the solved positions, vorticity confinement, XSPH |
/// | 4. `Integrate` | take the substep within the stable bound, leapfrog | nothing: the solve moved the particles |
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

/// Mutable borrows of everything a stage or the sync touches.
pub struct StageParts<'a> {
    /// Threads and lanes each pass runs on.
    pub exec: Exec,
    /// The particles.
    pub store: &'a mut ParticleStore,
    /// The solver and its state.
    pub solver: &'a mut Solver,
    /// The neighbour grid.
    pub grid: &'a mut SpatialHash,
    /// Walls and domain.
    pub walls: &'a mut WallSet,
    /// The current fixed step's substep clock.
    pub clock: &'a mut SubstepClock,
    /// Running totals.
    pub counters: &'a mut Counters,
}

impl StageParts<'_> {
    /// Runs one stage (see [`Stage`] for what each does).
    pub fn run(&mut self, stage: Stage) {
        let StageParts { exec, store, solver, grid, walls, clock, counters } = self;
        let env = Env { exec: *exec, grid, walls };
        match stage {
            Stage::BuildHash => build_hash(store, grid),
            Stage::Density => counters.halvings += u64::from(solver.density(env, store, clock)),
            Stage::Forces => solver.forces(env, store, clock),
            Stage::Integrate => solver.integrate(env, store, clock),
            Stage::Collide => counters.crossed += collide(*exec, store, walls, solver.physics()),
        }
    }

    /// Hands the solver `physics` (brought into bounds) and, when given, new walls and domain,
    /// and returns the settings as the solver took them. When h or the spacing changed, or the
    /// walls did, the grid and the collider are laid out again and any particle a wall now
    /// covers is moved to the nearest free spot: none is lost. The one sync of the core driver
    /// and the App.
    pub fn sync(&mut self, physics: &Physics, walls: Option<(Aabb, Vec<Aabb>)>) -> Physics {
        let old = *self.solver.physics();
        self.solver.configure(physics);
        let p = *self.solver.physics();
        let relaid = p.h() != old.h() || p.spacing != old.spacing;
        let (domain, rects) = match walls {
            Some(w) => w,
            None if relaid => (self.walls.domain(), self.walls.given().to_vec()),
            None => return p,
        };
        if relaid || domain != self.walls.domain() {
            self.grid.configure(domain, p.h());
        }
        let set = WallSet::for_fluid(domain, rects, p.spacing, p.h());
        self.counters.walls_installed(set.relocate(&mut self.store.pos));
        *self.walls = set;
        p
    }
}

/// What the substep loop drives: the core's [`Fluid`], or the App's resources, whose stages run
/// as systems.
pub trait SubstepHost {
    /// Lends every piece a stage touches to `f`.
    fn with_parts<R>(&mut self, f: impl FnOnce(&mut StageParts) -> R) -> R;
    /// Runs one substep: every stage, in order.
    fn substep(&mut self);
}

/// Advances `host` by `step` seconds in as many substeps as the stable bound needs (within the
/// settings' substep limits); returns how many it took. The one substep loop of the core driver
/// and the App.
pub fn step<H: SubstepHost + Send>(host: &mut H, step: f32) -> u32 {
    let threads = host.with_parts(|p| {
        let physics = p.solver.physics();
        p.clock.begin(step, physics.min_substeps, physics.max_substeps);
        p.exec.threads
    });
    threads.run(|| {
        while host.with_parts(|p| p.clock.wants_more()) {
            host.substep();
            host.with_parts(|p| p.counters.count_substep(p.store.len()));
        }
    });
    host.with_parts(|p| {
        p.counters.count_step(p.clock);
        p.clock.taken
    })
}

/// Stage 1: sorts the particles by cell and reorders the store so cell neighbours are contiguous.
pub fn build_hash(store: &mut ParticleStore, grid: &mut SpatialHash) {
    grid.build(&store.pos);
    store.reorder(grid.order());
}

/// Stage 5: moves every particle along its path from `prev` to `pos` as the walls allow, and
/// returns how many paths the independent check found touching a wall.
fn collide(exec: Exec, store: &mut ParticleStore, walls: &WallSet, physics: &Physics) -> u64 {
    let response = WallResponse { restitution: physics.restitution, friction: physics.friction };
    let ParticleStore { pos, vel, prev, .. } = store;
    let prev = &prev[..];
    let crossed = threads::map_chunks2(exec, &mut pos[..], &mut vel[..], |start, x, v| {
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
    /// Vector instructions each pass uses.
    pub lanes: Lanes,
}

impl Fluid {
    /// The particles of `store` in `domain` among `walls`, stepped by a solver for `physics`;
    /// densities and pressures are computed at once, so the first state is complete and
    /// measurable.
    pub fn new(physics: &Physics, domain: Aabb, walls: Vec<Aabb>, store: ParticleStore) -> Self {
        let solver = Solver::new(physics);
        let p = *solver.physics();
        let grid = SpatialHash::new(domain, p.h());
        let walls = WallSet::for_fluid(domain, walls, p.spacing, p.h());
        let mut fluid = Self {
            store,
            solver,
            grid,
            walls,
            clock: SubstepClock::default(),
            counters: Counters::default(),
            threads: Threads::default(),
            lanes: Lanes::detect(),
        };
        fluid.prime();
        fluid
    }

    /// How the passes run.
    pub fn exec(&self) -> Exec {
        Exec { threads: self.threads, lanes: self.lanes }
    }

    /// Sorts the store and fills in densities and pressures (by the WCSPH density pass, which
    /// PBF's solve overwrites on its first substep).
    fn prime(&mut self) {
        build_hash(&mut self.store, &mut self.grid);
        let pass = wcsph::Pass::new(self.exec(), self.solver.params(), &self.grid, Some(&self.walls));
        wcsph::compute_density(&pass, &mut self.store);
    }

    /// Lends every piece a stage touches.
    pub fn parts(&mut self) -> StageParts<'_> {
        StageParts {
            exec: self.exec(),
            store: &mut self.store,
            solver: &mut self.solver,
            grid: &mut self.grid,
            walls: &mut self.walls,
            clock: &mut self.clock,
            counters: &mut self.counters,
        }
    }

    /// Advances `dt` seconds in as many substeps as the stable bound needs (within the
    /// settings' substep limits); returns how many it took.
    pub fn step(&mut self, dt: f32) -> u32 {
        step(self, dt)
    }

    /// Takes new settings: the solver's, and the grid's and walls' layout when h or the spacing
    /// changed (a particle left inside a wall is moved out).
    pub fn configure(&mut self, physics: &Physics) {
        self.parts().sync(physics, None);
    }

    /// Replaces the walls and domain; particles a new wall covers are moved out, none is lost.
    pub fn set_walls(&mut self, domain: Aabb, walls: Vec<Aabb>) {
        let physics = *self.solver.physics();
        self.parts().sync(&physics, Some((domain, walls)));
    }

    /// The fluid's health now (densities from the last substep).
    pub fn stats(&self) -> FluidStats {
        FluidStats::measure(&self.store, &self.walls, self.solver.params())
    }
}

impl SubstepHost for Fluid {
    fn with_parts<R>(&mut self, f: impl FnOnce(&mut StageParts) -> R) -> R {
        f(&mut self.parts())
    }

    fn substep(&mut self) {
        let mut parts = self.parts();
        for stage in Stage::ALL {
            parts.run(stage);
        }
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

    /// A 10 × 10 block falling from rest for `frames` frames of 1/60 s under `g` (m/s²) with
    /// `solver`: its centroid's drop against ½ g t² (relative error), and the substeps taken.
    fn free_fall(solver: SolverKind, g: f32, frames: usize) -> (f32, u64) {
        let physics = Physics { solver, gravity: Vec2::new(0.0, -g), ..Physics::default() };
        let dx = physics.spacing;
        let top = 0.5 * g * (frames as f32 / 60.0).powi(2) + 1.0;
        let domain = Aabb { min: Vec2::ZERO, max: Vec2::new(1.0, top + 0.5) };
        let mut store = ParticleStore::default();
        for j in 0..10 {
            for i in 0..10 {
                store.push(Vec2::new(0.5 + (i as f32 - 4.5) * dx, top - j as f32 * dx), Vec2::ZERO);
            }
        }
        let start = stats::centroid(&store.pos).unwrap();
        let mut fluid = Fluid::new(&physics, domain, vec![], store);
        for _ in 0..frames {
            fluid.step(1.0 / 60.0);
        }
        let t = fluid.counters.sim_time as f32;
        let fell = start.y - stats::centroid(&fluid.store.pos).unwrap().y;
        assert_eq!(fluid.store.len(), 100);
        (fell / (0.5 * g * t * t) - 1.0, fluid.counters.substeps)
    }

    #[test]
    fn free_fall_is_half_g_t_squared_at_any_sequence_of_substeps() {
        // The substeps shrink as the block speeds up (PBF's CFL bound, WCSPH's speed bound), so a
        // kick of each new substep's length alone would fall short; the kick is the mean of the
        // substep and the last, which is exact.
        for solver in [SolverKind::Pbf, SolverKind::Wcsph] {
            // 9.81 m/s² over 1.5 s (PBF's CFL bound takes over from max_dt at 0.6 s); 900 m/s²
            // over 3 and 13 frames (0.05 s and 0.217 s, 1.1 m and 21 m).
            for (g, frames) in [(9.81, 90), (900.0, 3), (900.0, 13)] {
                let (error, substeps) = free_fall(solver, g, frames);
                let fixed = (frames as f32 / 60.0 * 120.0).round() as u64;
                if solver == SolverKind::Pbf && g > 100.0 {
                    assert!(substeps > 2 * fixed, "{solver} at {g} m/s²: {substeps} substeps, not CFL-limited");
                }
                assert!(error.abs() < 1e-3, "{solver} at {g} m/s² for {frames} frames: {:+.4} % off", 100.0 * error);
            }
        }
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
