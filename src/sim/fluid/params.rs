//! What the solvers compute with, derived from the settings: the support radius, the particle
//! mass calibrated to the lattice, the kernels' lattice moments and the WCSPH state law. Built
//! from [`Physics`] field by field (no defaults fill in), and rebuilt whenever the settings change.

use super::tension::Outline;
use crate::sim::kernels::{DensityCore, Kernels};
use crate::sim::physics::Physics;
use glam::Vec2;

/// The parameters both solvers derive from the settings, in SI units (WCSPH reads them all, PBF
/// the kernel, mass, density and gravity).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SphParams {
    /// Kernel support radius h (m).
    pub h: f32,
    /// Mass of one particle (kg, per metre of depth).
    pub mass: f32,
    /// Rest density ρ₀ (kg/m³).
    pub rest_density: f32,
    /// Tait stiffness k_gas = B (Pa).
    pub k_gas: f32,
    /// Tait exponent γ (1).
    pub gamma: f32,
    /// Dynamic viscosity μ (Pa·s).
    pub viscosity: f32,
    /// Surface tension σ (N/m).
    pub surface_tension: f32,
    /// Gravity (m/s²).
    pub gravity: Vec2,
    /// Factor on the viscosity term between particles, [`lattice_scale`] of
    /// [`Kernels::lattice_viscosity_moment`] (1): so a lattice recovers the Laplacian of the
    /// velocity it is meant to.
    pub viscosity_scale: f32,
    /// The outline the surface tension pulls along.
    pub outline: Outline,
    /// The short-range core of the density ([`DensityCore`]), which keeps particles from
    /// pairing up under pressure.
    pub core: DensityCore,
    /// Factor on the pressure force, 1/M̄: the discrete sum recovers M̄ of a pressure gradient,
    /// with M̄ the mean moment ½ Σ V_j (x_j − x_i)·∇W of interior particles. It starts at the
    /// lattice value and follows the one the force pass measures (see [`ForceReport`]): a settled
    /// tank packs tighter than a lattice, which would otherwise leave its pressure short of
    /// ρ₀ g d. One global factor keeps momentum conserved.
    pub pressure_scale: f32,
}

impl SphParams {
    /// The parameters of `physics`: h = ratio · dx, the particle mass calibrated so a filled
    /// lattice sits exactly at the rest density, and the pressure force so the lattice recovers a
    /// pressure gradient exactly.
    pub fn new(physics: &Physics) -> Self {
        let (dx, h) = (physics.spacing, physics.h());
        let kernels = Kernels::new(h);
        Self {
            h,
            mass: physics.rest_density * dx * dx / kernels.lattice_density_sum(dx),
            rest_density: physics.rest_density,
            k_gas: physics.k_gas,
            gamma: physics.gamma,
            viscosity: physics.viscosity,
            surface_tension: physics.surface_tension,
            gravity: physics.gravity,
            outline: Outline::new(dx),
            viscosity_scale: lattice_scale(kernels.lattice_viscosity_moment(dx)),
            core: DensityCore::new(&kernels, dx),
            pressure_scale: lattice_scale(kernels.lattice_poly6_moment(dx)),
        }
    }

    /// Speed of sound c_s = √(γB/ρ₀) (m/s) of the Tait law at rest.
    pub fn sound_speed(&self) -> f32 {
        self.sound_speed_at(self.rest_density)
    }

    /// Speed of sound at density `rho` (m/s): c² = dp/dρ · pressure_scale = γB/ρ₀ (ρ/ρ₀)^(γ−1),
    /// scaled as the pressure force is. The Tait law stiffens fast (γ = 7: 2× at 28 %
    /// compression), so the time step must follow the densest particle, not the rest value.
    pub fn sound_speed_at(&self, rho: f32) -> f32 {
        let ratio = (rho / self.rest_density).max(1.0);
        (self.gamma * self.k_gas / self.rest_density * ratio.powf(self.gamma - 1.0) * self.pressure_scale)
            .max(0.0)
            .sqrt()
    }

    /// Tait pressure k_gas((ρ/ρ₀)^γ − 1), clamped at 0 so free surfaces do not clump.
    #[inline]
    pub fn pressure(&self, density: f32) -> f32 {
        let ratio = density / self.rest_density;
        let pow = if self.gamma == 7.0 {
            let r2 = ratio * ratio;
            r2 * r2 * r2 * ratio
        } else {
            ratio.powf(self.gamma)
        };
        (self.k_gas * (pow - 1.0)).max(0.0)
    }
}

impl SphParams {
    /// The factor g of the density's gradient, poly6's and its core's: ∇_i of W_ij and the core
    /// term is r g for the offset r = x_i − x_j at squared distance `r2` < h² (a neighbour; the
    /// pair loops have tested that already). The pressure force is built on it, and so is
    /// anything that measures that force's virial.
    #[inline]
    pub fn density_grad_factor(&self, kernels: &Kernels, r2: f32) -> f32 {
        debug_assert!(r2 < kernels.h2, "not a neighbour: r² = {r2}");
        let d = kernels.h2 - r2;
        kernels.poly6_grad_factor() * d * d + self.core.grad_factor(r2)
    }

    /// Compression energy per unit mass e(ρ) = ∫_ρ₀^ρ p/ρ'² dρ' (J/kg) of the clamped Tait law:
    /// what a compressed particle can give back as motion.
    pub fn compression_energy(&self, rho: f32) -> f64 {
        let (rho, rho0, b, g) =
            (f64::from(rho), f64::from(self.rest_density), f64::from(self.k_gas), f64::from(self.gamma));
        if rho <= rho0 {
            return 0.0;
        }
        b / rho0.powf(g) * (rho.powf(g - 1.0) - rho0.powf(g - 1.0)) / (g - 1.0) + b * (1.0 / rho - 1.0 / rho0)
    }
}

/// The band a correction factor 1/M is kept in (1): a lattice moment M outside 0.5..2 means
/// too few neighbours to measure anything (none at all at h = dx).
pub const SCALE_BAND: (f32, f32) = (0.5, 2.0);

/// 1/`moment` within [`SCALE_BAND`]: the factor that makes a discrete sum recover what its
/// lattice moment says it falls short of, finite even when the moment is 0.
pub fn lattice_scale(moment: f32) -> f32 {
    (1.0 / moment).clamp(SCALE_BAND.0, SCALE_BAND.1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::fluid::grid::SpatialHash;
    use crate::sim::fluid::particles::ParticleStore;
    use crate::sim::fluid::threads::Exec;
    use crate::sim::fluid::wcsph::{Pass, compute_density};
    use crate::sim::geom::Aabb;

    #[test]
    fn the_calibrated_mass_puts_an_interior_lattice_at_the_rest_density() {
        // Measured by the density pass itself, not by the formula that set the mass.
        for ratio in [1.5, 2.0, 3.0] {
            let p = Physics { spacing: 0.02, smoothing_ratio: ratio, ..Physics::default() };
            let params = SphParams::new(&p);
            let mut store = ParticleStore::default();
            for j in 0..30 {
                for i in 0..30 {
                    store.push(Vec2::new(i as f32 + 0.5, j as f32 + 0.5) * p.spacing, Vec2::ZERO);
                }
            }
            let bounds = Aabb { min: Vec2::ZERO, max: Vec2::splat(30.0 * p.spacing) };
            let mut grid = SpatialHash::new(bounds, params.h);
            grid.build(&store.pos);
            store.reorder(grid.order());
            compute_density(&Pass::new(Exec::default(), &params, &grid, None), &mut store);
            let centre = bounds.center();
            let inner: Vec<f32> = (0..store.len())
                .filter(|&i| (store.pos[i] - centre).abs().max_element() < 0.2)
                .map(|i| store.density[i])
                .collect();
            assert!(inner.len() > 100);
            for rho in inner {
                assert!((rho - p.rest_density).abs() < 1e-3 * p.rest_density, "h/dx = {ratio}: ρ = {rho}");
            }
        }
    }
}
