//! Weakly compressible SPH as the seed lays it out: density (self term included), Tait
//! pressure clamped at 0, symmetric pressure force, viscosity-kernel viscosity, surface
//! tension, then symplectic Euler ("leap-frog" in the seed). Five departures, all measured
//! (`docs/design.md`):
//!
//! - The pressure force is the seed's equation −Σ m_i m_j (p_i/ρ_i² + p_j/ρ_j²) ∇W rather than
//!   its pseudocode line 9, −V_i V_j (P_i + P_j)/2 ∇W: with the ½ the pressure gradient comes out
//!   at half its value (Σ_j V_j P_i ∇W ≈ 0), so a tank at rest would carry twice ρ₀ g d.
//! - Its ∇W is the gradient of the density kernel (poly6), not the spiky kernel. Only then is the
//!   force the exact gradient of the fluid's compression energy Σ m e(ρ_i): with the seed's mix
//!   the scheme creates energy, and at low viscosity a dam break boils. Coincident particles,
//!   where every kernel gradient vanishes, are pushed apart along the spiky gradient's finite
//!   limit instead.
//! - The density carries a short-range core ([`DensityCore`]): poly6's gradient vanishes as two
//!   particles close in, so under pressure they paired up, and a tank at rest read well under
//!   ρ₀ g d. The core's gradient joins the pressure force, so it too is conservative.
//! - The viscosity term between particles is scaled by the lattice's Laplacian moment
//!   ([`SphParams::viscosity_scale`]), which at h/dx = 2 recovers only 0.86 of a Laplacian:
//!   without it, water between walls flowed as if less viscous than set.
//! - Surface tension is a line tension σ along the water's outline ([`Outline`]), not the
//!   seed's colour-field force −σ ∇²C n̂ (its lines 11–14): that one pushes the outermost
//!   particles outwards, where ∇²C > 0, and pulls a drop apart. The line tension keeps
//!   momentum, pulls a square drop round and gives a drop Laplace's pressure σ/R.
//!
//! Walls take part as fluid at rest filling the space behind them (their kernel share comes
//! from [`WallSet::boundary_terms`]): they lend density, push back with the particle's pressure
//! and, through the viscosity term, hold the fluid with a no-slip drag. Swept collision stays
//! the hard guarantee that nothing crosses them.
//!
//! Each pass is a chunk kernel (`*_chunk`) over a contiguous slot range, so one thread or rayon
//! can drive it with the same per-particle arithmetic and order. [`density`] holds the density
//! pass, [`forces`] the force pass and the virial pressure, this module the pass context and
//! the integration.

pub mod density;
pub mod forces;

pub use density::{DensityOut, compute_density, density_chunk};
pub use forces::{ForceReport, compute_forces, pressure_virial};

use super::grid::SpatialHash;
use super::params::SphParams;
use super::particles::ParticleStore;
use super::threads::{Exec, for_chunks2};
use crate::sim::kernels::Kernels;
use crate::sim::walls::WallSet;

/// What a WCSPH pass reads besides the store.
#[derive(Clone, Copy)]
pub struct Pass<'a> {
    /// Threads and lanes.
    pub exec: Exec,
    /// The parameters.
    pub params: &'a SphParams,
    /// The kernels at the parameters' h.
    pub kernels: Kernels,
    /// The neighbour grid, built this substep.
    pub grid: &'a SpatialHash,
    /// Walls and domain, whose hidden kernel share is fluid at rest (none: no boundary terms).
    pub walls: Option<&'a WallSet>,
}

impl<'a> Pass<'a> {
    /// The context of a pass with `params` over `grid` among `walls`.
    pub fn new(exec: Exec, params: &'a SphParams, grid: &'a SpatialHash, walls: Option<&'a WallSet>) -> Self {
        Self { exec, params, kernels: Kernels::new(params.h), grid, walls }
    }
}

/// Symplectic Euler with a variable step: v += a `kick`, then x += Δt v; the old position is
/// kept for collision. The kick is the mean of this substep and the last, ½(Δt_prev + Δt)
/// (½ Δt on a run's first substep): the velocities live half a substep behind the positions, at
/// the middle of each substep, so a constant acceleration is integrated exactly at any sequence
/// of substeps.
pub fn integrate(exec: Exec, store: &mut ParticleStore, dt: f32, kick: f32) {
    let ParticleStore { pos, vel, prev, acc, .. } = store;
    let (pos, acc) = (&pos[..], &acc[..]);
    // Writes the new position into `prev`, then swaps, so old and new each cost one pass.
    for_chunks2(exec, &mut prev[..], &mut vel[..], |start, x, v| {
        for (k, (x, v)) in x.iter_mut().zip(v.iter_mut()).enumerate() {
            *v += acc[start + k] * kick;
            *x = pos[start + k] + *v * dt;
        }
    });
    std::mem::swap(&mut store.pos, &mut store.prev);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::fluid::tension::Outline;
    use crate::sim::fluid::threads::Threads;
    use crate::sim::geom::Aabb;
    use crate::sim::kernels::DensityCore;
    use glam::Vec2;

    /// One thread, portable lanes: the tests' passes.
    fn single() -> Exec {
        Exec { threads: Threads::Single, lanes: crate::sim::fluid::simd::Lanes::Portable }
    }

    /// The density then the force pass of `p` over `hash`, with no walls.
    fn passes(p: &SphParams, hash: &SpatialHash, store: &mut ParticleStore) -> ForceReport {
        let pass = Pass::new(single(), p, hash, None);
        compute_density(&pass, store);
        compute_forces(&pass, store)
    }

    fn params(h: f32) -> SphParams {
        SphParams {
            h,
            mass: 1.0,
            rest_density: 1000.0,
            k_gas: 1e5,
            gamma: 7.0,
            viscosity: 0.0,
            surface_tension: 0.0,
            gravity: Vec2::ZERO,
            outline: Outline::new(h / 2.0),
            viscosity_scale: 1.0,
            core: DensityCore::new(&Kernels::new(h), h / 2.0),
            pressure_scale: 1.0,
        }
    }

    fn prepared(points: &[Vec2], params: &SphParams) -> (ParticleStore, SpatialHash) {
        let mut store = ParticleStore::default();
        for &p in points {
            store.push(p, Vec2::ZERO);
        }
        let mut hash = SpatialHash::new(Aabb::from_corners(Vec2::splat(-1.0), Vec2::splat(1.0)), params.h);
        hash.build(&store.pos);
        store.reorder(hash.order());
        (store, hash)
    }

    #[test]
    fn two_particles_with_positive_pressure_repel() {
        let h = 0.1;
        let mut p = params(h);
        // Mass large enough that the pair is compressed above ρ₀, so both pressures are positive.
        p.mass = 1000.0 / Kernels::new(h).poly6(0.0) * 0.8;
        let (mut store, hash) = prepared(&[Vec2::ZERO, Vec2::new(h / 2.0, 0.0)], &p);
        compute_density(&Pass::new(single(), &p, &hash, None), &mut store);
        assert!(store.pressure.iter().all(|&p| p > 0.0), "pressures {:?}", store.pressure);
        let _ = passes(&p, &hash, &mut store);
        let (left, right) = if store.pos[0].x < store.pos[1].x { (0, 1) } else { (1, 0) };
        assert!(store.acc[left].x < 0.0 && store.acc[right].x > 0.0, "acc {:?}", store.acc);
        assert!((store.acc[0] + store.acc[1]).length() < 1e-3 * store.acc[0].length(), "momentum is conserved");
    }

    #[test]
    fn coincident_particles_get_finite_opposite_forces() {
        let h = 0.1;
        // Heavy enough that the pair sits above ρ₀, so it has pressure to separate with.
        let p = SphParams { mass: 1000.0 / Kernels::new(h).poly6(0.0) * 0.8, ..params(h) };
        let (mut store, hash) = prepared(&[Vec2::ZERO, Vec2::ZERO], &p);
        let _ = passes(&p, &hash, &mut store);
        assert!(store.acc.iter().all(|a| a.is_finite()));
        assert!(store.acc[0].x * store.acc[1].x < 0.0, "they separate: {:?}", store.acc);
    }

    #[test]
    fn isolated_particle_has_self_density_and_only_gravity() {
        let p = SphParams { gravity: Vec2::new(0.0, -9.81), surface_tension: 0.07, viscosity: 1.0, ..params(0.1) };
        let (mut store, hash) = prepared(&[Vec2::new(0.3, 0.2)], &p);
        let _ = passes(&p, &hash, &mut store);
        assert_eq!(store.density[0], p.mass * Kernels::new(p.h).poly6(0.0));
        assert_eq!(store.acc[0], p.gravity);
    }

    #[test]
    fn gradient_moment_of_a_lattice_matches_the_kernel_value() {
        let h = 0.1;
        let dx = h / 2.0;
        let mut p = params(h);
        p.mass = 1000.0 * dx * dx / Kernels::new(h).lattice_density_sum(dx);
        // A compressed lattice block: the centre particles count as interior.
        let pts: Vec<Vec2> =
            (0..15).flat_map(|j| (0..15).map(move |i| Vec2::new(i as f32, j as f32) * dx * 0.99 - 0.35)).collect();
        let (mut store, hash) = prepared(&pts, &p);
        let m = passes(&p, &hash, &mut store);
        assert!(m.count > 50, "{m:?}");
        let expected = Kernels::new(h).lattice_poly6_moment(dx * 0.99) * (dx * dx) / (dx * dx * 0.99 * 0.99);
        let measured = (m.sum / f64::from(m.count)) as f32;
        assert!((measured - expected).abs() < 0.03 * expected, "{measured} vs {expected}");
        assert!(ForceReport::default().scale_or(0.9) == 0.9);
    }

    #[test]
    fn compression_energy_is_the_integral_of_p_over_rho_squared() {
        let p = params(0.1);
        assert_eq!(p.compression_energy(900.0), 0.0);
        let (a, b) = (1000.0f32, 1050.0f32);
        let n = 10_000;
        let numeric: f64 = (0..n)
            .map(|k| {
                let rho = a + (b - a) * (k as f32 + 0.5) / n as f32;
                f64::from(p.pressure(rho) / (rho * rho)) * f64::from(b - a) / n as f64
            })
            .sum();
        assert!((p.compression_energy(b) - numeric).abs() < 1e-3 * numeric, "{} vs {numeric}", p.compression_energy(b));
    }

    #[test]
    fn pressure_is_clamped_at_zero_and_zero_at_rest() {
        let p = params(0.1);
        assert_eq!(p.pressure(500.0), 0.0);
        assert!(p.pressure(1000.0).abs() < 1e-6 * p.k_gas);
        let q = SphParams { gamma: 1.5, ..p };
        assert!((q.pressure(1100.0) - 1e5 * (1.1f32.powf(1.5) - 1.0)).abs() < 1.0);
    }
}
