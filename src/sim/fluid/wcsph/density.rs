//! WCSPH's density pass: poly6 over the neighbours (the particle itself included), the short
//! core, the walls' hidden share at the rest density, and the Tait pressure.

use super::Pass;
use crate::sim::fluid::particles::ParticleStore;
use crate::sim::fluid::threads::{CHUNK, map_tasks};
use glam::Vec2;

/// What the density pass writes for one chunk of slots.
pub struct DensityOut<'a> {
    /// Density ρ (kg/m³).
    pub density: &'a mut [f32],
    /// Pressure p (Pa).
    pub pressure: &'a mut [f32],
    /// 1/ρ (m³/kg).
    pub inv_density: &'a mut [f32],
    /// p/ρ² (m⁵/(kg·s²)).
    pub pressure_term: &'a mut [f32],
}

/// Density and pressure (and 1/ρ, p/ρ² for the force pass) of the particles in slots
/// `start..start + out.density.len()`. With `walls`, the walls lend the density of the kernel
/// share they hide (fluid at rest behind them), so particles near a wall are not under-dense
/// and do not pile up against it.
#[inline(always)]
pub fn density_chunk(pass: &Pass, pos: &[Vec2], start: usize, out: DensityOut) {
    let Pass { params, kernels, grid: hash, walls, .. } = *pass;
    let kernels = &kernels;
    let c = kernels.poly6(0.0) / (kernels.h2 * kernels.h2 * kernels.h2);
    let core = params.core;
    // The core leaves the particle itself out: its own term, r = 0, is taken off after the sum.
    let own_core = core.cube(0.0);
    for k in 0..out.density.len() {
        let xi = pos[start + k];
        let (mut sum, mut near) = (0.0, 0.0);
        // The self term is included through the loop (j = i at r = 0).
        for range in hash.neighbor_ranges(xi) {
            // Branch-free: max(h² − r², 0) zeroes everything beyond the support, and likewise
            // for the core.
            for &xj in &pos[range] {
                let r2 = (xi - xj).length_squared();
                let d = (kernels.h2 - r2).max(0.0);
                sum += d * d * d;
                near += core.cube(r2);
            }
        }
        sum = sum * c + core.strength * (near - own_core);
        let wall = walls.map_or(0.0, |w| w.boundary_terms(xi, kernels).share);
        let rho = params.mass * sum + params.rest_density * wall;
        let p = params.pressure(rho);
        // The self term keeps ρ ≥ m W(0) > 0, so 1/ρ is safe.
        let inv = 1.0 / rho;
        out.density[k] = rho;
        out.pressure[k] = p;
        out.inv_density[k] = inv;
        out.pressure_term[k] = p * inv * inv;
    }
}

/// The density pass over the whole store.
pub fn compute_density(pass: &Pass, store: &mut ParticleStore) {
    let ParticleStore { pos, density, pressure, inv_density, pressure_term, .. } = store;
    let chunks = density
        .chunks_mut(CHUNK)
        .zip(pressure.chunks_mut(CHUNK))
        .zip(inv_density.chunks_mut(CHUNK).zip(pressure_term.chunks_mut(CHUNK)));
    map_tasks(
        pass.exec,
        chunks,
        #[inline(always)]
        |c, ((density, pressure), (inv_density, pressure_term))| {
            density_chunk(pass, pos, c * CHUNK, DensityOut { density, pressure, inv_density, pressure_term })
        },
    );
}
