//! PBF's velocity stage: v = (x* − x)/Δt from the solved positions, then vorticity confinement
//! and XSPH viscosity over the solve's neighbour pairs.

use super::pairs::{PairBlock, PbfScratch};
use crate::sim::fluid::params::SphParams;
use crate::sim::fluid::particles::ParticleStore;
use crate::sim::fluid::threads::{Exec, for_chunks2, map_chunks};
use crate::sim::physics::Physics;
use glam::Vec2;

/// Stage 3 for PBF: v = (x* − x)/Δt, then XSPH viscosity and vorticity confinement over the
/// solve's neighbour pairs. Returns the fastest particle's speed.
pub fn update_velocities(
    exec: Exec,
    params: &SphParams,
    pbf: &Physics,
    scratch: &PbfScratch,
    store: &mut ParticleStore,
    dt: f32,
) -> f32 {
    if dt <= 0.0 || scratch.particles != store.len() {
        return store.vel.iter().map(|v| v.length_squared()).fold(0.0, f32::max).sqrt();
    }
    let inv_dt = 1.0 / dt;
    {
        let ParticleStore { pos, vel, prev, density, inv_density, .. } = store;
        let (pos, prev, density) = (&pos[..], &prev[..], &density[..]);
        for_chunks2(exec, &mut vel[..], &mut inv_density[..], |first, v, inv| {
            for (n, (v, inv)) in v.iter_mut().zip(inv.iter_mut()).enumerate() {
                let i = first + n;
                *v = (pos[i] - prev[i]) * inv_dt;
                // ρ ≥ m W(0) > 0 from the self term, so this is safe.
                *inv = 1.0 / density[i];
            }
        });
    }
    let (m, rho0) = (params.mass, params.rest_density);
    let s = scratch;
    if pbf.vorticity > 0.0 {
        let ParticleStore { vel, inv_density, pressure_term, acc, .. } = store;
        let (vel_ro, inv) = (&vel[..], &inv_density[..]);
        // ω_i = Σ_j (m/ρ_j) ∇W_ij × (v_j − v_i), a scalar in 2D (grad holds (m/ρ₀)∇W).
        per_particle(
            exec,
            s,
            &mut pressure_term[..],
            #[inline(always)]
            |blk, n, i| {
                let mut omega = 0.0;
                for p in blk.pairs(n) {
                    let j = blk.list[p] as usize;
                    // ∂v_y/∂x − ∂v_x/∂y: the gradient crossed with the velocity difference.
                    omega += blk.grad(p).perp_dot(vel_ro[j] - vel_ro[i]) * (rho0 * inv[j]);
                }
                omega
            },
        );
        let omega = &pressure_term[..];
        let strength = pbf.vorticity;
        // The new velocities go to `acc`, which then trades places with `vel`.
        per_particle(
            exec,
            s,
            &mut acc[..],
            #[inline(always)]
            |blk, n, i| {
                let mut eta = Vec2::ZERO;
                for p in blk.pairs(n) {
                    let j = blk.list[p] as usize;
                    eta += blk.grad(p) * (omega[j].abs() * rho0 * inv[j]);
                }
                let n_hat = eta.normalize_or_zero();
                // N × ω ẑ in the plane.
                vel_ro[i] + Vec2::new(n_hat.y, -n_hat.x) * (strength * omega[i] * dt)
            },
        );
        std::mem::swap(vel, acc);
    }
    if pbf.xsph > 0.0 {
        let c = pbf.xsph.clamp(0.0, 1.0);
        let wall_drag = pbf.wall_xsph.clamp(0.0, 1.0);
        let ParticleStore { vel, inv_density, acc, .. } = store;
        let (vel_ro, inv) = (&vel[..], &inv_density[..]);
        per_particle(
            exec,
            s,
            &mut acc[..],
            #[inline(always)]
            |blk, n, i| {
                let mut sum = Vec2::ZERO;
                for p in blk.pairs(n) {
                    let j = blk.list[p] as usize;
                    sum += (vel_ro[j] - vel_ro[i]) * (blk.w[p] * m * inv[j]);
                }
                // The walls' kernel share counts as fluid at rest: a no-slip drag.
                sum -= vel_ro[i] * (blk.boundary[n].share * wall_drag);
                vel_ro[i] + sum * c
            },
        );
        std::mem::swap(vel, acc);
    }
    store.vel.iter().map(|v| v.length_squared()).fold(0.0, f32::max).sqrt()
}

/// Writes `f(block, index in the block, slot)` for every particle into `out`, a block per task
/// through the AVX path ([`map_chunks`]); `f` should be `#[inline(always)]` to be built into it.
fn per_particle<T: Send>(
    exec: Exec,
    scratch: &PbfScratch,
    out: &mut [T],
    f: impl Fn(&PairBlock, usize, usize) -> T + Sync,
) {
    map_chunks(
        exec,
        out,
        #[inline(always)]
        |first, out| {
            let blk = scratch.block(first);
            for (n, o) in out.iter_mut().enumerate() {
                *o = f(blk, n, first + n);
            }
        },
    );
}
