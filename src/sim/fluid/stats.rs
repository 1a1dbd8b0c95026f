//! Whole-fluid measurements: density error, speed, energy, escapes and non-finite state.

use super::particles::ParticleStore;
use super::wcsph::SphParams;
use crate::sim::walls::WallSet;
use serde::Serialize;

/// A snapshot of the fluid's health.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct FluidStats {
    /// Particles measured.
    pub particles: usize,
    /// Mean compression max(ρ/ρ₀ − 1, 0) over particles (1). Free-surface particles have
    /// naturally low density, so only compression counts as error.
    pub mean_density_error: f32,
    /// Largest compression over particles (1).
    pub max_density_error: f32,
    /// Fastest particle (m/s).
    pub max_speed: f32,
    /// Total kinetic energy ½ Σ m v² (J per metre of depth).
    pub kinetic_energy: f64,
    /// Energy stored in compression, Σ m e(ρ) scaled as the pressure force is (J per metre of
    /// depth): with kinetic and potential energy, what the fluid can never exceed.
    pub compression_energy: f64,
    /// Particles inside a wall or outside the domain.
    pub escaped: usize,
    /// Particles with a NaN or infinite position, velocity or density.
    pub nonfinite: usize,
}

impl FluidStats {
    /// Measures `store` (densities from the last density pass) against `walls`.
    pub fn measure(store: &ParticleStore, walls: &WallSet, params: &SphParams) -> Self {
        let (rest_density, mass) = (params.rest_density, params.mass);
        let mut s = FluidStats { particles: store.len(), ..Default::default() };
        let mut err_sum = 0.0f64;
        for i in 0..store.len() {
            let (p, v, rho) = (store.pos[i], store.vel[i], store.density[i]);
            if !(p.is_finite() && v.is_finite() && rho.is_finite()) {
                s.nonfinite += 1;
            }
            if walls.is_blocked(p) {
                s.escaped += 1;
            }
            let e = (rho / rest_density - 1.0).max(0.0);
            err_sum += f64::from(e);
            s.max_density_error = s.max_density_error.max(e);
            s.max_speed = s.max_speed.max(v.length());
            s.kinetic_energy += 0.5 * f64::from(mass) * f64::from(v.length_squared());
            s.compression_energy += f64::from(mass * params.pressure_scale) * params.compression_energy(rho);
        }
        if !store.is_empty() {
            s.mean_density_error = (err_sum / store.len() as f64) as f32;
        }
        s
    }
}
