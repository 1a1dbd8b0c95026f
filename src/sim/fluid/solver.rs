//! The one solver interface: [`Solver`] owns the settings it was configured with, the
//! parameters derived from them and the state it carries from substep to substep, and runs
//! stages 2–4 of a substep for whichever method the settings choose. The core driver
//! ([`super::Fluid`]) and the Bevy stage systems both call it through [`super::StageParts`].

use super::grid::SpatialHash;
use super::params::SphParams;
use super::particles::ParticleStore;
use super::pbf::{self, PbfReport, PbfScratch};
use super::threads::Exec;
use super::timestep::{SubstepClock, capillary_dt, stable_dt};
use super::wcsph::{self, ForceReport, Pass};
use crate::sim::physics::{Physics, SolverKind};
use crate::sim::walls::WallSet;

/// What a stage reads besides the store: how passes run, the neighbour grid and the walls.
#[derive(Clone, Copy)]
pub struct Env<'a> {
    /// Threads and lanes each pass runs on.
    pub exec: Exec,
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
#[derive(Clone, Debug, Default)]
struct PbfState {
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
    /// The last substep's length (s), 0 before a run's first. Both methods are leapfrog, their
    /// velocities the substeps' middle ones, so a substep's kick is the mean of its length and
    /// the last one's: a full first kick would put every position ahead by ½ a Δt t for good, and
    /// a kick of the new length alone loses ground whenever the substep shrinks.
    last_dt: f32,
}

impl Solver {
    /// A solver for `physics` (brought into bounds first), with no history.
    pub fn new(physics: &Physics) -> Self {
        let physics = physics.clamped();
        Self { params: SphParams::new(&physics), method: Self::method(&physics), physics, last_dt: 0.0 }
    }

    fn method(physics: &Physics) -> Method {
        match physics.solver {
            SolverKind::Wcsph => Method::Wcsph { report: ForceReport::default() },
            SolverKind::Pbf => Method::Pbf(Box::default()),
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
        self.params = SphParams::new(&physics);
        if physics.solver != self.physics.solver {
            self.method = Self::method(&physics);
        }
        self.physics = physics;
        true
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
        match &mut self.method {
            Method::Wcsph { .. } => {
                wcsph::compute_density(&Pass::new(env.exec, &self.params, env.grid, Some(env.walls)), store);
                0
            }
            Method::Pbf(state) => {
                let dt = clock.advance(pbf::stable_substep(&self.params, &self.physics, state.max_speed));
                let (params, physics, last_dt) = (&self.params, &self.physics, self.last_dt);
                state.report = pbf::with_ctx(env.exec, params, physics, env.grid, Some(env.walls), |ctx| {
                    pbf::solve(ctx, store, &mut state.scratch, dt, last_dt)
                });
                clock.shorten(state.report.dt);
                self.last_dt = state.report.dt;
                state.report.halvings
            }
        }
    }

    /// Stage 3. WCSPH: pressure, viscosity, surface tension and gravity as accelerations. PBF:
    /// velocities from the solved positions, then vorticity confinement and XSPH.
    pub fn forces(&mut self, env: Env, store: &mut ParticleStore, clock: &SubstepClock) {
        match &mut self.method {
            Method::Wcsph { report } => {
                *report = wcsph::compute_forces(&Pass::new(env.exec, &self.params, env.grid, Some(env.walls)), store);
            }
            Method::Pbf(state) => {
                state.max_speed =
                    pbf::update_velocities(env.exec, &self.params, &self.physics, &state.scratch, store, clock.dt);
            }
        }
    }

    /// Stage 4. WCSPH: takes the substep from `clock` within the stable bound the force pass
    /// measured, integrates it (leapfrog, the kick the mean of this substep and the last) and
    /// takes the measured pressure scale for the next substep. PBF: nothing, its solve moved the
    /// particles.
    pub fn integrate(&mut self, env: Env, store: &mut ParticleStore, clock: &mut SubstepClock) {
        if let Method::Wcsph { report } = &self.method {
            let p = &self.params;
            let nu = p.viscosity / p.rest_density;
            let dx = (p.mass / p.rest_density.max(1e-6)).sqrt();
            let bound = stable_dt(p.h, p.sound_speed_at(report.max_density), report.max_speed, nu, report.max_accel)
                .min(capillary_dt(p.rest_density, dx, p.surface_tension));
            let dt = clock.advance(bound);
            wcsph::integrate(env.exec, store, dt, 0.5 * (self.last_dt + dt));
            self.last_dt = dt;
            self.params.pressure_scale = report.scale_or(self.params.pressure_scale);
        }
    }
}
