//! `FluidPlugin`: the core's WCSPH stages as Bevy systems, substepped inside `FixedUpdate`.
//!
//! Each fixed step, [`FluidStep`] first syncs the wall collider with the [`Wall`] entities (only
//! when they were added, changed or removed), then runs the [`FluidSubstep`] schedule as many
//! times as the stable time-step bound asks. Everything here runs under `MinimalPlugins`.

use crate::sim::{
    self,
    geom::Aabb,
    grid::SpatialHash,
    particles::ParticleStore,
    pbf::{PbfParams, PbfReport, PbfScratch},
    scene::{SolverKind, SolverSettings},
    stats::FluidStats,
    timestep::SubstepClock,
    walls::WallSet,
    wcsph::ForceReport,
    wcsph::SphParams,
    wcsph::Threads,
};
use bevy::ecs::schedule::{ScheduleLabel, SingleThreadedExecutor};
use bevy::prelude::*;

/// The schedule that holds one substep's stages; [`FluidStep`] runs it repeatedly.
#[derive(ScheduleLabel, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct FluidSubstep;

/// The seed's stages of one substep, chained in this order inside [`FluidSubstep`]:
/// 1. `BuildHash`: sort particles into the neighbour grid (and reorder the store);
/// 2. `Density`: WCSPH density and pressure; for PBF the constraint solve in its place (pick
///    the substep, predict, iterate the density constraint);
/// 3. `Forces`: WCSPH pressure, viscosity, surface tension, gravity; for PBF the velocities
///    from the solved positions, XSPH viscosity and vorticity confinement;
/// 4. `Integrate`: WCSPH picks the substep within the stable bound, symplectic Euler (PBF has
///    moved the particles already);
/// 5. `Collide`: swept collision against walls and the domain.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FluidSystems {
    /// Stage 1: neighbour grid.
    BuildHash,
    /// Stage 2: density and pressure.
    Density,
    /// Stage 3: forces.
    Forces,
    /// Stage 4: integration.
    Integrate,
    /// Stage 5: wall collision.
    Collide,
}

/// The fixed-step work of the fluid, in `FixedUpdate`: wall sync, then the substep loop.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct FluidStep;

/// Solver settings, editable at run time. Changing it rebuilds the derived parameters.
#[derive(Resource, Reflect, Clone, Debug, PartialEq)]
#[reflect(Resource)]
pub struct FluidConfig {
    /// The solver. Default: `Wcsph`.
    pub solver: Solver,
    /// PBF constraint iterations per substep (0..=100). Default: `4`.
    pub iterations: u32,
    /// PBF relaxation ε as a fraction of a full lattice's Σ|∇C|² (1, 1e-6..=10). Default: `0.01`.
    pub relaxation: f32,
    /// PBF XSPH viscosity (1, 0..=1). Default: `0.1`.
    pub xsph: f32,
    /// PBF vorticity confinement (0..=10, 0 = off). Default: `0.0`.
    pub vorticity: f32,
    /// PBF longest substep (s, 1e-5..=0.1). Default: `1/120`.
    pub max_dt: f32,
    /// PBF: most h the fastest particle moves per substep (0.1..=4). Default: `1.0`.
    pub cfl: f32,
    /// Particle spacing dx (m); sets h and the particle mass. Default: `0.025`.
    pub spacing: f32,
    /// Support radius over spacing, h/dx (1). Default: `2.0`.
    pub smoothing_ratio: f32,
    /// Rest density ρ₀ (kg/m³). Default: `1000.0`.
    pub rest_density: f32,
    /// Tait stiffness k_gas (Pa). Default: `5.7e5`.
    pub k_gas: f32,
    /// Tait exponent γ (1). Default: `7.0`.
    pub gamma: f32,
    /// Dynamic viscosity μ (Pa·s), also holding the fluid at walls (no slip). Default: `10.0`.
    pub viscosity: f32,
    /// Surface tension σ (N/m). Default: `0.0`.
    pub surface_tension: f32,
    /// Wall restitution (1, 0..=1). Default: `0.0`.
    pub restitution: f32,
    /// Wall friction (1, 0..=1). Default: `0.0`.
    pub friction: f32,
    /// Fewest substeps per fixed step. Default: `1`.
    pub min_substeps: u32,
    /// Most substeps per fixed step; beyond it simulated time is dropped. Default: `4000`.
    pub max_substeps: u32,
    /// Gravity (m/s²). Default: `(0, −9.81)`.
    pub gravity: Vec2,
    /// Run the passes on rayon's thread pool (results are identical either way). Default: `true`.
    pub parallel: bool,
}

impl Default for FluidConfig {
    fn default() -> Self {
        Self::from_settings(&SolverSettings::default(), 0.025, Vec2::new(0.0, -9.81))
    }
}

impl FluidConfig {
    /// The config a scene's solver settings, spacing and gravity describe.
    pub fn from_settings(s: &SolverSettings, spacing: f32, gravity: Vec2) -> Self {
        Self {
            solver: s.kind.into(),
            iterations: s.iterations,
            relaxation: s.relaxation,
            xsph: s.xsph,
            vorticity: s.vorticity,
            max_dt: s.max_dt,
            cfl: s.cfl,
            spacing,
            smoothing_ratio: s.smoothing_ratio,
            rest_density: s.rest_density,
            k_gas: s.k_gas,
            gamma: s.gamma,
            viscosity: s.viscosity,
            surface_tension: s.surface_tension,
            restitution: s.restitution,
            friction: s.friction,
            min_substeps: s.min_substeps,
            max_substeps: s.max_substeps,
            gravity,
            parallel: true,
        }
    }

    /// This config with every value brought into a safe range; a NaN or infinity falls back to
    /// the default. What the panel or a script sets goes through here before the solver sees it.
    pub fn sanitized(&self) -> Self {
        let d = Self::default();
        let fit = |v: f32, lo: f32, hi: f32, fallback: f32| if v.is_finite() { v.clamp(lo, hi) } else { fallback };
        let max_substeps = self.max_substeps.clamp(1, MAX_SUBSTEPS);
        let gravity = if self.gravity.is_finite() { self.gravity.clamp_length_max(MAX_GRAVITY) } else { d.gravity };
        Self {
            solver: self.solver,
            iterations: self.iterations.min(100),
            relaxation: fit(self.relaxation, 1e-6, 10.0, d.relaxation),
            xsph: fit(self.xsph, 0.0, 1.0, d.xsph),
            vorticity: fit(self.vorticity, 0.0, 10.0, d.vorticity),
            max_dt: fit(self.max_dt, 1e-5, 0.1, d.max_dt),
            cfl: fit(self.cfl, 0.1, 4.0, d.cfl),
            spacing: fit(self.spacing, 1e-3, 1.0, d.spacing),
            smoothing_ratio: fit(self.smoothing_ratio, 1.0, 5.0, d.smoothing_ratio),
            rest_density: fit(self.rest_density, 1.0, 1e5, d.rest_density),
            k_gas: fit(self.k_gas, 0.0, 1e9, d.k_gas),
            gamma: fit(self.gamma, 1.0, 10.0, d.gamma),
            viscosity: fit(self.viscosity, 0.0, 1e5, d.viscosity),
            surface_tension: fit(self.surface_tension, 0.0, 1e3, d.surface_tension),
            restitution: fit(self.restitution, 0.0, 1.0, d.restitution),
            friction: fit(self.friction, 0.0, 1.0, d.friction),
            min_substeps: self.min_substeps.clamp(1, max_substeps),
            max_substeps,
            gravity,
            parallel: self.parallel,
        }
    }

    /// The solver settings part, as the core checks and uses them.
    pub fn settings(&self) -> SolverSettings {
        SolverSettings {
            kind: self.solver.into(),
            iterations: self.iterations,
            relaxation: self.relaxation,
            xsph: self.xsph,
            vorticity: self.vorticity,
            max_dt: self.max_dt,
            cfl: self.cfl,
            smoothing_ratio: self.smoothing_ratio,
            rest_density: self.rest_density,
            k_gas: self.k_gas,
            gamma: self.gamma,
            viscosity: self.viscosity,
            surface_tension: self.surface_tension,
            restitution: self.restitution,
            friction: self.friction,
            min_substeps: self.min_substeps,
            max_substeps: self.max_substeps,
        }
    }
}

/// The solver choice (mirrors the core's [`SolverKind`] for reflection).
#[derive(Reflect, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Solver {
    /// Weakly compressible SPH.
    #[default]
    Wcsph,
    /// Position Based Fluids.
    Pbf,
}

impl From<SolverKind> for Solver {
    fn from(k: SolverKind) -> Self {
        match k {
            SolverKind::Wcsph => Self::Wcsph,
            SolverKind::Pbf => Self::Pbf,
        }
    }
}

impl From<Solver> for SolverKind {
    fn from(s: Solver) -> Self {
        match s {
            Solver::Wcsph => Self::Wcsph,
            Solver::Pbf => Self::Pbf,
        }
    }
}

/// Most substeps per fixed step any config may ask for.
pub const MAX_SUBSTEPS: u32 = 1_000_000;

/// Strongest gravity any config may set (m/s², about 100 g).
pub const MAX_GRAVITY: f32 = 1000.0;

/// The box the fluid lives in (m). Default: 4 × 3 m from the origin.
#[derive(Resource, Reflect, Clone, Copy, Debug, PartialEq)]
#[reflect(Resource)]
pub struct FluidDomain(pub Rect);

impl Default for FluidDomain {
    fn default() -> Self {
        Self(Rect::new(0.0, 0.0, 4.0, 3.0))
    }
}

/// A static wall: an axis-aligned rectangle in world metres (zero thickness allowed).
#[derive(Component, Reflect, Clone, Copy, Debug, PartialEq)]
#[reflect(Component)]
pub struct Wall(pub Rect);

/// Every particle, packed: the core's structure-of-arrays store.
#[derive(Resource, Default, Debug, Deref, DerefMut)]
pub struct Particles(pub ParticleStore);

/// The neighbour grid, laid over the domain with cells of h.
#[derive(Resource, Default, Debug)]
pub struct NeighborGrid {
    /// The grid.
    pub hash: SpatialHash,
    laid_for: Option<(Rect, f32)>,
}

/// Parameters derived from [`FluidConfig`], refreshed whenever it changes.
#[derive(Resource, Clone, Copy, Debug)]
pub struct FluidRuntime {
    /// WCSPH parameters.
    pub params: SphParams,
    /// Wall response.
    pub response: sim::walls::WallResponse,
    /// Threads per pass.
    pub threads: Threads,
    /// The solver.
    pub solver: SolverKind,
    /// PBF settings.
    pub pbf: PbfParams,
}

/// What the last PBF substep measured, and its working memory.
#[derive(Resource, Default, Debug, Clone)]
pub struct LastPbfReport {
    /// Neighbour pairs and their kernel values, reused from the solve by the velocity stage.
    pub scratch: PbfScratch,
    /// Density errors of the last constraint iteration.
    pub report: PbfReport,
    /// Fastest particle after the velocity update (m/s): bounds the next substep.
    pub max_speed: f32,
    /// Times the governor halved a substep, in all.
    pub halvings: u64,
}

/// The walls and domain as the collision stage sees them; rebuilt only when walls change.
#[derive(Resource, Default, Debug)]
pub struct WallCollider(pub Option<WallSet>);

/// What the last force pass measured: the gradient moment and the extremes of the step bound.
#[derive(Resource, Default, Debug, Clone, Copy)]
pub struct LastForceReport(pub ForceReport);

/// The current step's substep clock.
#[derive(Resource, Default, Debug, Deref, DerefMut)]
pub struct FluidClock(pub SubstepClock);

/// Running totals of the simulation.
#[derive(Resource, Reflect, Default, Clone, Copy, Debug, PartialEq)]
#[reflect(Resource)]
pub struct FluidCounters {
    /// Simulated time covered (s).
    pub sim_time: f64,
    /// Fixed steps taken.
    pub steps: u64,
    /// Substeps taken.
    pub substeps: u64,
    /// Σ particles over substeps (the work done).
    pub particle_steps: u64,
    /// Fixed steps whose substep cap bound (time was dropped there).
    pub capped_steps: u64,
    /// Substeps in the last fixed step.
    pub last_substeps: u32,
    /// Times the wall collider was rebuilt.
    pub wall_rebuilds: u64,
    /// Particles moved out of walls that appeared on top of them.
    pub relocated: u64,
    /// Wall-clock time spent in the substep loop (s): the simulation's share of each frame.
    pub wall_seconds: f64,
}

/// The fluid simulation: resources, the substep schedule and its stages.
pub struct FluidPlugin;

impl Plugin for FluidPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<FluidConfig>()
            .init_resource::<FluidDomain>()
            .init_resource::<Particles>()
            .init_resource::<NeighborGrid>()
            .init_resource::<WallCollider>()
            .init_resource::<FluidClock>()
            .init_resource::<LastForceReport>()
            .init_resource::<LastPbfReport>()
            .init_resource::<FluidCounters>()
            .insert_resource(runtime(&FluidConfig::default()))
            // The stages are a strict chain run thousands of times a second: the multi-threaded
            // executor only adds task hand-offs (the passes parallelise inside themselves).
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
            .add_systems(
                FluidSubstep,
                (
                    build_hash.in_set(FluidSystems::BuildHash),
                    density.in_set(FluidSystems::Density),
                    forces.in_set(FluidSystems::Forces),
                    integrate.in_set(FluidSystems::Integrate),
                    collide.in_set(FluidSystems::Collide),
                ),
            )
            .add_systems(FixedUpdate, (prepare, sync_walls, run_substeps).chain().in_set(FluidStep));
    }
}

/// The parameters a config derives (what [`FluidRuntime`] holds until the config changes).
pub fn runtime(config: &FluidConfig) -> FluidRuntime {
    let settings = config.settings();
    FluidRuntime {
        params: settings.sph_params(config.spacing, config.gravity),
        response: settings.wall_response(),
        threads: if config.parallel { Threads::Rayon } else { Threads::Single },
        solver: settings.kind,
        pbf: settings.pbf_params(),
    }
}

/// Refreshes derived parameters and the grid layout when the config or domain changed.
fn prepare(
    mut config: ResMut<FluidConfig>,
    domain: Res<FluidDomain>,
    mut rt: ResMut<FluidRuntime>,
    mut grid: ResMut<NeighborGrid>,
) {
    if config.is_changed() {
        let safe = config.sanitized();
        if safe != *config {
            *config = safe;
        }
        *rt = runtime(&config);
    }
    let layout = (domain.0, rt.params.h);
    if grid.laid_for != Some(layout) {
        grid.hash.configure(to_aabb(domain.0), rt.params.h);
        grid.laid_for = Some(layout);
    }
}

/// Converts a Bevy rectangle to the core's.
pub fn to_aabb(r: Rect) -> Aabb {
    Aabb { min: r.min, max: r.max }
}

/// Rebuilds the collider when walls or the domain changed, and frees particles a new wall covers.
#[allow(clippy::too_many_arguments)]
fn sync_walls(
    walls: Query<&Wall>,
    changed: Query<(), Changed<Wall>>,
    mut removed: RemovedComponents<Wall>,
    domain: Res<FluidDomain>,
    config: Res<FluidConfig>,
    mut collider: ResMut<WallCollider>,
    mut particles: ResMut<Particles>,
    mut counters: ResMut<FluidCounters>,
) {
    let walls_removed = removed.read().count() > 0;
    let stale =
        collider.0.is_none() || !changed.is_empty() || walls_removed || domain.is_changed() || config.is_changed();
    if !stale {
        return;
    }
    let dom = to_aabb(domain.0);
    let rects = walls.iter().map(|w| to_aabb(w.0)).collect();
    let h = config.smoothing_ratio * config.spacing;
    let set = WallSet::new(dom, rects, h, WallSet::default_offset(dom, config.spacing));
    let mut relocated = 0;
    for p in particles.pos.iter_mut() {
        if set.is_blocked(*p) {
            *p = set.nearest_free(*p);
            relocated += 1;
        }
    }
    counters.relocated += relocated;
    counters.wall_rebuilds += 1;
    collider.0 = Some(set);
}

/// Runs [`FluidSubstep`] until the fixed step is covered or the substep cap binds.
fn run_substeps(world: &mut World) {
    let step = world.resource::<Time<Fixed>>().timestep().as_secs_f32();
    let (min, max) = {
        let c = world.resource::<FluidConfig>();
        (c.min_substeps, c.max_substeps)
    };
    world.resource_mut::<FluidClock>().begin(step, min, max);
    let started = std::time::Instant::now();
    let threads = world.resource::<FluidRuntime>().threads;
    let work = threads.run(|| {
        let mut work = 0u64;
        while world.resource::<FluidClock>().wants_more() {
            world.run_schedule(FluidSubstep);
            work += world.resource::<Particles>().len() as u64;
        }
        work
    });
    let clock = world.resource::<FluidClock>().0;
    let mut counters = world.resource_mut::<FluidCounters>();
    counters.sim_time += f64::from(clock.step - clock.remaining);
    counters.steps += 1;
    counters.substeps += u64::from(clock.taken);
    counters.last_substeps = clock.taken;
    counters.particle_steps += work;
    counters.capped_steps += u64::from(clock.capped());
    counters.wall_seconds += started.elapsed().as_secs_f64();
}

fn build_hash(mut particles: ResMut<Particles>, mut grid: ResMut<NeighborGrid>) {
    sim::build_hash(&mut particles.0, &mut grid.hash);
}

/// WCSPH: density and pressure. PBF: takes the substep, predicts and solves the constraint.
fn density(
    rt: Res<FluidRuntime>,
    grid: Res<NeighborGrid>,
    walls: Res<WallCollider>,
    mut particles: ResMut<Particles>,
    mut clock: ResMut<FluidClock>,
    mut pbf: ResMut<LastPbfReport>,
) {
    match rt.solver {
        SolverKind::Wcsph => {
            sim::wcsph::compute_density(rt.threads, &rt.params, &grid.hash, walls.0.as_ref(), &mut particles.0)
        }
        SolverKind::Pbf => {
            let dt = clock.advance(sim::pbf::stable_substep(&rt.params, &rt.pbf, pbf.max_speed));
            let pbf = &mut *pbf;
            pbf.report = sim::pbf::solve(
                rt.threads,
                &rt.params,
                &rt.pbf,
                &grid.hash,
                walls.0.as_ref(),
                &mut particles.0,
                &mut pbf.scratch,
                dt,
            );
            clock.shorten(pbf.report.dt);
            pbf.halvings += u64::from(pbf.report.halvings);
        }
    }
}

/// WCSPH: forces. PBF: velocities from the solved positions, XSPH and vorticity.
fn forces(
    rt: Res<FluidRuntime>,
    grid: Res<NeighborGrid>,
    walls: Res<WallCollider>,
    clock: Res<FluidClock>,
    mut particles: ResMut<Particles>,
    mut report: ResMut<LastForceReport>,
    mut pbf: ResMut<LastPbfReport>,
) {
    match rt.solver {
        SolverKind::Wcsph => {
            report.0 =
                sim::wcsph::compute_forces(rt.threads, &rt.params, &grid.hash, walls.0.as_ref(), &mut particles.0)
        }
        SolverKind::Pbf => {
            let pbf = &mut *pbf;
            pbf.max_speed =
                sim::pbf::update_velocities(rt.threads, &rt.params, &rt.pbf, &pbf.scratch, &mut particles.0, clock.dt)
        }
    }
}

/// WCSPH: takes the substep and integrates. PBF already moved the particles in its solve.
fn integrate(
    mut rt: ResMut<FluidRuntime>,
    report: Res<LastForceReport>,
    mut particles: ResMut<Particles>,
    mut clock: ResMut<FluidClock>,
) {
    if rt.solver == SolverKind::Wcsph {
        let threads = rt.threads;
        sim::integrate(threads, &mut rt.params, &report.0, &mut particles.0, &mut clock.0);
    }
}

fn collide(rt: Res<FluidRuntime>, collider: Res<WallCollider>, mut particles: ResMut<Particles>) {
    if let Some(walls) = &collider.0 {
        sim::collide(rt.threads, &mut particles.0, walls, rt.response);
    }
}

/// Measures the fluid now (densities from the last substep).
pub fn measure(world: &World) -> Option<FluidStats> {
    let walls = world.resource::<WallCollider>().0.as_ref()?;
    let rt = world.resource::<FluidRuntime>();
    Some(FluidStats::measure(&world.resource::<Particles>().0, walls, &rt.params))
}
