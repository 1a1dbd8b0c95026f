//! The one solver interface: [`Solver`] owns the settings it was configured with, the
//! parameters derived from them and the state it carries from substep to substep, and runs
//! stages 2–4 of a substep for whichever method the settings choose. The core driver
//! ([`super::Fluid`]) and the Bevy stage systems both call it through [`super::StageParts`].

use super::grid::SpatialHash;
use super::particles::ParticleStore;
use super::pbf::{self, PbfParams, PbfReport, PbfScratch};
use super::threads::Threads;
use super::timestep::{SubstepClock, capillary_dt, stable_dt};
use super::wcsph::{self, ForceReport, SphParams};
use crate::sim::physics::{Physics, SolverKind};
use crate::sim::walls::WallSet;

/// What a stage reads besides the store: the threads, the neighbour grid and the walls.
#[derive(Clone, Copy)]
pub struct Env<'a> {
    /// Threads each pass runs on.
    pub threads: Threads,
    /// The neighbour grid, built this substep.
    pub grid: &'a SpatialHash,
    /// Walls and domain.
    pub walls: &'a WallSet,
}

/// The state each method carries between substeps.
#[derive(Clone, Debug)]
enum Method {
    /// WCSPH: what the last force pass measured (it bounds the next substep and sets the
    /// pressure scale).
    Wcsph { report: ForceReport },
    /// PBF (boxed: its pair lists make it much the larger).
    Pbf(Box<PbfState>),
}

/// PBF's state between substeps.
#[derive(Clone, Debug)]
struct PbfState {
    params: PbfParams,
    /// Neighbour pairs and their kernel terms, from the solve, reused by the velocity stage.
    scratch: PbfScratch,
    /// The fastest particle after the last velocity update (m/s): bounds the next substep.
    max_speed: f32,
    /// What the last constraint solve measured.
    report: PbfReport,
}

/// A configured solver and its running state.
#[derive(Clone, Debug)]
pub struct Solver {
    physics: Physics,
    params: SphParams,
    method: Method,
    /// Whether the next substep is the run's first, which takes half the acceleration: both
    /// methods are leapfrog, their velocities half a substep behind the positions, and a full
    /// first kick would put every position ahead by ½ a Δt t for good (2 % of the dam break's
    /// early front at 1/60 s substeps). Started at the half step, free fall is exact.
    first: bool,
}

impl Solver {
    /// A solver for `physics` (brought into bounds first), with no history.
    pub fn new(physics: &Physics) -> Self {
        let physics = physics.clamped();
        Self { params: physics.sph_params(), method: Self::method(&physics), physics, first: true }
    }

    fn method(physics: &Physics) -> Method {
        match physics.solver {
            SolverKind::Wcsph => Method::Wcsph { report: ForceReport::default() },
            SolverKind::Pbf => Method::Pbf(Box::new(PbfState {
                params: physics.pbf_params(),
                scratch: PbfScratch::default(),
                max_speed: 0.0,
                report: PbfReport::default(),
            })),
        }
    }

    /// Takes new settings (brought into bounds first). The derived parameters are rebuilt; a
    /// change of method starts the new one without history, and PBF keeps its pairs and speed
    /// across other changes. Returns whether anything changed.
    pub fn configure(&mut self, physics: &Physics) -> bool {
        let physics = physics.clamped();
        if physics == self.physics {
            return false;
        }
        self.params = physics.sph_params();
        match (&mut self.method, physics.solver) {
            (Method::Pbf(state), SolverKind::Pbf) => state.params = physics.pbf_params(),
            (Method::Wcsph { .. }, SolverKind::Wcsph) => {}
            (method, _) => *method = Self::method(&physics),
        }
        self.physics = physics;
        true
    }

    /// The share of the acceleration this substep's kick takes: ½ on the run's first.
    fn kick(&self) -> f32 {
        if self.first { 0.5 } else { 1.0 }
    }

    /// The settings in use (within their bounds).
    pub fn physics(&self) -> &Physics {
        &self.physics
    }

    /// The SPH parameters in use (the pressure scale as WCSPH last measured it).
    pub fn params(&self) -> &SphParams {
        &self.params
    }

    /// What PBF's last constraint solve measured (`None` under WCSPH).
    pub fn pbf_report(&self) -> Option<PbfReport> {
        match &self.method {
            Method::Pbf(state) => Some(state.report),
            Method::Wcsph { .. } => None,
        }
    }

    /// Stage 2. WCSPH: density and pressure. PBF: takes the substep from `clock`, predicts the
    /// positions and solves the density constraint on them (the governor may take a shorter
    /// step, which `clock` books). Returns the governor's halvings (0 under WCSPH).
    pub fn density(&mut self, env: Env, store: &mut ParticleStore, clock: &mut SubstepClock) -> u32 {
        let kick = self.kick();
        match &mut self.method {
            Method::Wcsph { .. } => {
                wcsph::compute_density(env.threads, &self.params, env.grid, Some(env.walls), store);
                0
            }
            Method::Pbf(state) => {
                let dt = clock.advance(pbf::stable_substep(&self.params, &state.params, state.max_speed));
                let params = SphParams { gravity: self.params.gravity * kick, ..self.params };
                state.report = pbf::solve(
                    env.threads,
                    &params,
                    &state.params,
                    env.grid,
                    Some(env.walls),
                    store,
                    &mut state.scratch,
                    dt,
                );
                clock.shorten(state.report.dt);
                self.first = false;
                state.report.halvings
            }
        }
    }

    /// Stage 3. WCSPH: pressure, viscosity, surface tension and gravity as accelerations. PBF:
    /// velocities from the solved positions, then vorticity confinement and XSPH.
    pub fn forces(&mut self, env: Env, store: &mut ParticleStore, clock: &SubstepClock) {
        match &mut self.method {
            Method::Wcsph { report } => {
                *report = wcsph::compute_forces(env.threads, &self.params, env.grid, Some(env.walls), store);
            }
            Method::Pbf(state) => {
                state.max_speed =
                    pbf::update_velocities(env.threads, &self.params, &state.params, &state.scratch, store, clock.dt);
            }
        }
    }

    /// Stage 4. WCSPH: takes the substep from `clock` within the stable bound the force pass
    /// measured, integrates it (symplectic Euler, the first kick halved) and takes the measured
    /// pressure scale for the next substep. PBF: nothing, its solve moved the particles.
    pub fn integrate(&mut self, env: Env, store: &mut ParticleStore, clock: &mut SubstepClock) {
        if let Method::Wcsph { report } = &self.method {
            let p = &self.params;
            let nu = p.viscosity / p.rest_density;
            let dx = (p.mass / p.rest_density.max(1e-6)).sqrt();
            let bound = stable_dt(p.h, p.sound_speed_at(report.max_density), report.max_speed, nu, report.max_accel)
                .min(capillary_dt(p.rest_density, dx, p.surface_tension));
            let dt = clock.advance(bound);
            wcsph::integrate(env.threads, store, dt, self.kick());
            self.first = false;
            self.params.pressure_scale = report.scale_or(self.params.pressure_scale);
        }
    }
}
