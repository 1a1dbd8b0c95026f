//! `FluidPlugin`: the fluid as Bevy resources, stepped by the core's stages as systems.
//!
//! Each fixed step, the [`SimulationSystems::Sync`] system hands the core's one sync
//! ([`StageParts::sync`]) the config and, when they changed, the [`Wall`] entities and the domain;
//! then [`SimulationSystems::Substeps`] runs the core's one substep loop ([`fluid::step`]) over
//! the resources, a substep being the [`FluidSubstep`] schedule: one system per [`FluidSystems`]
//! stage, each lending the resources to the core's [`StageParts::run`]. The code the core driver
//! and the benchmarks run.

use super::{EditSystems, SimulationSystems};
use crate::sim::fluid::grid::SpatialHash;
use crate::sim::fluid::particles::ParticleStore;
use crate::sim::fluid::simd::Lanes;
use crate::sim::fluid::solver::Solver;
use crate::sim::fluid::stats::FluidStats;
use crate::sim::fluid::threads::{Exec, Threads};
use crate::sim::fluid::timestep::SubstepClock;
use crate::sim::fluid::{self, Counters, StageParts, SubstepHost};
use crate::sim::geom::Aabb;
use crate::sim::physics::Physics;
use crate::sim::walls::WallSet;
use bevy::ecs::schedule::{ScheduleLabel, SingleThreadedExecutor};
use bevy::ecs::system::{SystemParam, SystemState};
use bevy::platform::time::Instant;
use bevy::prelude::*;

pub use crate::sim::fluid::Stage as FluidSystems;

/// The schedule that holds one substep's stages; the substep loop runs it repeatedly.
#[derive(ScheduleLabel, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct FluidSubstep;

/// The settings the solver reads, as a scene sets them and the panel edits them (the core's
/// [`Physics`], unchanged). A value outside its bounds is clamped when the solver takes it, and
/// the clamped value is written back here.
#[derive(Resource, Reflect, Clone, Copy, Debug, Default, PartialEq, Deref, DerefMut)]
#[reflect(Resource)]
pub struct FluidConfig(pub Physics);

/// The box the fluid lives in (m). Default: 4 × 3 m from the origin.
#[derive(Resource, Reflect, Clone, Copy, Debug, PartialEq, Deref)]
#[reflect(Resource)]
pub struct FluidDomain(pub Aabb);

impl Default for FluidDomain {
    fn default() -> Self {
        Self(Aabb { min: Vec2::ZERO, max: Vec2::new(4.0, 3.0) })
    }
}

/// A static wall: an axis-aligned rectangle in world metres (zero thickness allowed).
#[derive(Component, Reflect, Clone, Copy, Debug, PartialEq, Deref)]
#[reflect(Component)]
pub struct Wall(pub Aabb);

/// Every particle, packed: the core's structure-of-arrays store.
#[derive(Resource, Default, Debug, Deref, DerefMut)]
pub struct Particles(pub ParticleStore);

/// The solver with its running state.
#[derive(Resource, Debug, Deref, DerefMut)]
pub struct FluidSolver(pub Solver);

/// The neighbour grid, laid over the domain with cells of h.
#[derive(Resource, Default, Debug, Deref, DerefMut)]
pub struct NeighborGrid(pub SpatialHash);

/// The walls and domain as the collision stage sees them; rebuilt only when walls change.
#[derive(Resource, Debug, Deref)]
pub struct WallCollider(pub WallSet);

/// The current fixed step's substep clock.
#[derive(Resource, Default, Debug, Deref, DerefMut)]
pub struct FluidClock(pub SubstepClock);

/// Threads the passes run on (results are identical either way). Default: rayon's pool, one
/// thread in the browser.
#[derive(Resource, Default, Debug, Clone, Copy, Deref, DerefMut)]
pub struct SimThreads(pub Threads);

/// Vector instructions the passes use (results are identical either way). Default: the widest
/// the CPU has ([`Lanes::detect`]).
#[derive(Resource, Default, Debug, Clone, Copy, Deref, DerefMut)]
pub struct SimLanes(pub Lanes);

/// Running totals of the simulation, and the wall-clock time its substep loop took.
#[derive(Resource, Default, Debug, Clone, Copy, Deref, DerefMut)]
pub struct FluidCounters {
    /// The core's totals.
    #[deref]
    pub counts: Counters,
    /// Wall-clock time spent in the substep loop (s): the simulation's share of each frame.
    pub wall_seconds: f64,
}

super::scheduled_plugin!(
    /// The fluid simulation: its resources, the substep schedule and its stages.
    FluidPlugin
);

impl Plugin for FluidPlugin {
    fn build(&self, app: &mut App) {
        let physics = Physics::default();
        let domain = FluidDomain::default();
        app.insert_resource(FluidConfig(physics))
            .insert_resource(domain)
            .insert_resource(FluidSolver(Solver::new(&physics)))
            .insert_resource(NeighborGrid(SpatialHash::new(domain.0, physics.h())))
            .insert_resource(WallCollider(WallSet::for_fluid(domain.0, vec![], physics.spacing, physics.h())))
            .init_resource::<Particles>()
            .init_resource::<FluidClock>()
            .init_resource::<FluidCounters>()
            .init_resource::<SimThreads>()
            .init_resource::<SimLanes>()
            // The stages are a strict chain run thousands of times a second: the multi-threaded
            // executor would only add hand-offs (the passes parallelise inside themselves).
            .add_schedule({
                let mut substep = Schedule::new(FluidSubstep);
                substep.set_executor(SingleThreadedExecutor::new());
                substep
            })
            .configure_sets(
                FluidSubstep,
                (
                    FluidSystems::BuildHash,
                    FluidSystems::Density,
                    FluidSystems::Forces,
                    FluidSystems::Integrate,
                    FluidSystems::Collide,
                )
                    .chain(),
            )
            .configure_sets(
                self.schedule,
                (
                    SimulationSystems::Edit,
                    SimulationSystems::Sync,
                    SimulationSystems::Sources,
                    SimulationSystems::Substeps,
                    SimulationSystems::Judge,
                )
                    .chain(),
            )
            .configure_sets(
                self.schedule,
                (EditSystems::World, EditSystems::Tools, EditSystems::Settings).chain().in_set(SimulationSystems::Edit),
            )
            .add_systems(self.schedule, sync.in_set(SimulationSystems::Sync))
            .add_systems(self.schedule, run_substeps.in_set(SimulationSystems::Substeps));
        for stage in crate::sim::fluid::Stage::ALL {
            app.add_systems(FluidSubstep, (move |mut parts: FluidParts| parts.run(stage)).in_set(stage));
        }
    }
}

/// The resources a stage and the sync work on, lent to the core as [`StageParts`].
#[derive(SystemParam)]
pub struct FluidParts<'w> {
    threads: Res<'w, SimThreads>,
    lanes: Res<'w, SimLanes>,
    particles: ResMut<'w, Particles>,
    solver: ResMut<'w, FluidSolver>,
    grid: ResMut<'w, NeighborGrid>,
    walls: ResMut<'w, WallCollider>,
    clock: ResMut<'w, FluidClock>,
    counters: ResMut<'w, FluidCounters>,
}

impl FluidParts<'_> {
    /// The resources as the core's [`StageParts`].
    fn parts(&mut self) -> StageParts<'_> {
        StageParts {
            exec: Exec { threads: self.threads.0, lanes: self.lanes.0 },
            store: &mut self.particles.0,
            solver: &mut self.solver.0,
            grid: &mut self.grid.0,
            walls: &mut self.walls.0,
            clock: &mut self.clock.0,
            counters: &mut self.counters.counts,
        }
    }

    /// Runs one stage of the core.
    fn run(&mut self, stage: FluidSystems) {
        self.parts().run(stage);
    }
}

/// What the sync step reads besides the fluid's resources.
#[derive(SystemParam)]
struct SyncParams<'w, 's> {
    config: ResMut<'w, FluidConfig>,
    domain: Res<'w, FluidDomain>,
    walls: Query<'w, 's, &'static Wall>,
    changed: Query<'w, 's, (), Changed<Wall>>,
    removed: RemovedComponents<'w, 's, Wall>,
    fluid: FluidParts<'w>,
}

/// Hands the core's sync a changed config (the clamp written back) and, when the walls or the
/// domain changed, the walls and domain: the grid and collider are laid out again as needed and
/// any particle a new wall covers is moved out.
fn sync(mut p: SyncParams) {
    let walls_changed = !p.changed.is_empty() || p.removed.read().count() > 0 || p.domain.is_changed();
    if !p.config.is_changed() && !walls_changed {
        return;
    }
    let walls = walls_changed.then(|| (p.domain.0, p.walls.iter().map(|w| w.0).collect()));
    let taken = p.fluid.parts().sync(&p.config.0, walls);
    if taken != p.config.0 {
        p.config.0 = taken;
    }
}

/// The App as the core's substep loop sees it: the resources, lent through a cached
/// [`SystemState`], and a substep that runs the [`FluidSubstep`] schedule.
struct AppHost<'a> {
    world: &'a mut World,
    state: &'a mut SystemState<FluidParts<'static>>,
}

impl SubstepHost for AppHost<'_> {
    fn with_parts<R>(&mut self, f: impl FnOnce(&mut StageParts) -> R) -> R {
        // FluidPlugin inserts every resource FluidParts names, and nothing removes them.
        let mut fluid = self.state.get_mut(self.world).expect("the fluid's resources are in the world");
        f(&mut fluid.parts())
    }

    fn substep(&mut self) {
        self.world.run_schedule(FluidSubstep);
    }
}

/// Runs the core's substep loop over the resources for the frame's step, timing it.
fn run_substeps(world: &mut World, state: &mut SystemState<FluidParts<'static>>) {
    let step = world.resource::<Time>().delta_secs();
    let started = Instant::now();
    fluid::step(&mut AppHost { world, state }, step);
    world.resource_mut::<FluidCounters>().wall_seconds += started.elapsed().as_secs_f64();
}

/// Measures the fluid now (densities from the last substep).
pub fn measure(world: &World) -> FluidStats {
    let walls = &world.resource::<WallCollider>().0;
    FluidStats::measure(&world.resource::<Particles>().0, walls, world.resource::<FluidSolver>().params())
}
