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
//!   particles close in, so under pressure they paired up, and a tank at rest read 8 % under
//!   ρ₀ g d. The core's gradient joins the pressure force, so it too is conservative.
//! - The viscosity term between particles is scaled by the lattice's Laplacian moment
//!   ([`SphParams::viscosity_scale`]), which at h/dx = 2 recovers only 0.86 of a Laplacian:
//!   without it, water between walls flowed as if 14 % less viscous than set.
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
//! Each pass is a chunk kernel (`*_chunk`) over a contiguous slot range, so one thread, rayon
//! or Bevy's task pool can drive it with the same per-particle arithmetic and order.

use super::grid::SpatialHash;
use super::kernels::{COINCIDENT_FRACTION, DensityCore, Kernels};
use super::particles::ParticleStore;
use super::tension::Outline;
use super::threads::{CHUNK, Threads, for_chunks2, map_chunks, vex};
use crate::sim::walls::WallSet;
use glam::Vec2;
use rayon::prelude::*;
use std::ops::Range;

/// Physical parameters of a WCSPH step, in SI units.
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
    /// lattice value and follows the measured one (see [`ForceReport`]): flowing water sits
    /// near the lattice's 1.01, a settled tank packs to about 1.2, which would otherwise leave
    /// its pressure 20 % under ρ₀ g d. One global factor keeps momentum conserved.
    pub pressure_scale: f32,
}

impl SphParams {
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

/// What the force pass measures on the way: the pressure-gradient moment over interior
/// particles (compressed, no wall within h) and the extremes the time-step bound needs.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ForceReport {
    /// Σ of ½ Σ_j V_j (x_j − x_i)·∇W over the counted particles.
    pub sum: f64,
    /// Particles counted.
    pub count: u32,
    /// Largest speed (m/s).
    pub max_speed: f32,
    /// Largest acceleration (m/s²).
    pub max_accel: f32,
    /// Largest density (kg/m³).
    pub max_density: f32,
}

impl ForceReport {
    /// 1/M̄ within [`SCALE_BAND`], or `fallback` when no particle counted.
    pub fn scale_or(&self, fallback: f32) -> f32 {
        if self.count == 0 {
            return fallback;
        }
        (self.count as f64 / self.sum).clamp(f64::from(SCALE_BAND.0), f64::from(SCALE_BAND.1)) as f32
    }

    fn add(self, other: Self) -> Self {
        Self {
            sum: self.sum + other.sum,
            count: self.count + other.count,
            max_speed: self.max_speed.max(other.max_speed),
            max_accel: self.max_accel.max(other.max_accel),
            max_density: self.max_density.max(other.max_density),
        }
    }
}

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
pub fn density_chunk(
    params: &SphParams,
    kernels: &Kernels,
    hash: &SpatialHash,
    walls: Option<&WallSet>,
    pos: &[Vec2],
    start: usize,
    out: DensityOut,
) {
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

/// What the force pass reads from the store, per slot.
#[derive(Clone, Copy)]
pub struct ForceInputs<'a> {
    /// Positions (m).
    pub pos: &'a [Vec2],
    /// Velocities (m/s).
    pub vel: &'a [Vec2],
    /// Densities (kg/m³).
    pub density: &'a [f32],
    /// 1/ρ (m³/kg).
    pub inv_density: &'a [f32],
    /// p/ρ² (m⁵/(kg·s²)).
    pub pressure_term: &'a [f32],
}

/// Accelerations of the particles in slots `start..start + acc.len()`.
///
/// `VISCOUS` and `TENSION` switch the viscosity and surface-tension terms at compile time, so a
/// force whose coefficient is zero costs nothing per pair.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn force_chunk<const VISCOUS: bool, const TENSION: bool>(
    params: &SphParams,
    kernels: &Kernels,
    hash: &SpatialHash,
    walls: Option<&WallSet>,
    store: ForceInputs,
    start: usize,
    acc: &mut [Vec2],
) -> ForceReport {
    let ForceInputs { pos, vel, density, inv_density, pressure_term } = store;
    let mut moment = ForceReport::default();
    let m = params.mass;
    let coincident2 = (COINCIDENT_FRACTION * kernels.h).powi(2);
    let visc_factor = kernels.visc_lap_factor();
    // Neighbour indices of the particle in hand, reused across the chunk.
    let mut near: Vec<u32> = Vec::with_capacity(64);
    // The surface tension's neighbours within 2α, when that is farther than h: the cells it
    // takes to cover them.
    let reach2 = params.outline.reach().powi(2);
    let wide = (TENSION && reach2 > kernels.h2)
        .then(|| ((reach2.sqrt() / hash.cell_size()).ceil() as usize).clamp(1, MAX_REACH_CELLS));
    let mut around: Vec<u32> = Vec::new();
    for (k, a) in acc.iter_mut().enumerate() {
        let i = start + k;
        let (xi, vi, rho_i) = (pos[i], vel[i], density[i]);
        let p_over_rho2 = pressure_term[i];
        let mut f_press = Vec2::ZERO;
        let mut f_visc = Vec2::ZERO;
        let mut trace = 0.0;
        let mut coincident = 0u32;
        // Two phases: gather the candidates within h, then do the real work on those alone.
        let count = gather(hash.neighbor_ranges(xi), pos, xi, kernels.h2, &mut near);
        for &j in &near[..count] {
            let j = j as usize;
            let r = xi - pos[j];
            let r2 = r.length_squared();
            let w = params.density_grad_factor(kernels, r2);
            let inv_rho_j = inv_density[j];
            f_press -= r * (w * (p_over_rho2 + pressure_term[j]));
            trace -= r2 * w * inv_rho_j;
            coincident += u32::from(r2 <= coincident2);
            if VISCOUS {
                let lap = visc_factor * (kernels.h - r2.sqrt());
                f_visc += (vel[j] - vi) * (lap * inv_rho_j);
            }
        }
        // Beyond itself, a particle sits on top of another: every kernel gradient vanishes there,
        // so push the pair apart along the spiky gradient's finite limit, in opposite directions
        // (antisymmetric, so momentum is kept) instead of letting them stick together forever.
        if coincident > 1 {
            for range in hash.neighbor_ranges(xi) {
                for j in range {
                    if j != i && (xi - pos[j]).length_squared() <= coincident2 {
                        let dir = if i < j { -Vec2::X } else { Vec2::X };
                        f_press -= kernels.spiky_grad_limit(dir) * (p_over_rho2 + pressure_term[j]);
                    }
                }
            }
        }
        let inv_rho = inv_density[i];
        let mut total = params.gravity + f_press * (m * params.pressure_scale);
        let b = walls.map(|w| w.boundary_terms(xi, kernels)).unwrap_or_default();
        if rho_i >= params.rest_density && b.share == 0.0 {
            moment.sum += f64::from(0.5 * m * trace);
            moment.count += 1;
        }
        if walls.is_some() {
            // The wall's part of −∂E/∂x_i: the density it lends, ρ₀ × share, changes with
            // position, so a = −(p_i/ρ_i²) ρ₀ ∇share, scaled as the particle forces are.
            total += b.push * (params.rest_density * p_over_rho2 * params.pressure_scale);
            if VISCOUS {
                // The seed's viscosity term against wall fluid at rest: (μ/ρ_i)(0 − v_i) Λ(d).
                total -= vi * (params.viscosity * b.drag * inv_rho);
            }
        }
        if VISCOUS {
            total += f_visc * (params.viscosity * params.viscosity_scale * m * inv_rho);
        }
        if TENSION {
            let pull = match wide {
                // Below h/dx = 2 the outline reaches past h: its own gather, over more cells.
                Some(cells) => {
                    let n = gather(hash.ranges_around(xi, cells), pos, xi, reach2, &mut around);
                    params.outline.pull(pos, i, &around[..n])
                }
                None => params.outline.pull(pos, i, &near[..count]),
            };
            total += pull * (params.surface_tension / m);
        }
        *a = total;
        moment.max_speed = moment.max_speed.max(vi.length_squared());
        moment.max_accel = moment.max_accel.max(total.length_squared());
        moment.max_density = moment.max_density.max(rho_i);
    }
    moment.max_speed = moment.max_speed.sqrt();
    moment.max_accel = moment.max_accel.sqrt();
    moment
}

/// The mechanical pressure at particle `i` (Pa): the virial of the pressure forces on it,
/// (n_i/4) Σ_j r_ij · F_ij with n_i = ρ_i/m, from the store's last density pass. Where no
/// other force acts (inside a drop, away from its outline) this is the pressure that carries
/// the load. Brute force over the store, for tests and measurements.
pub fn pressure_virial(params: &SphParams, store: &ParticleStore, i: usize) -> f32 {
    let kernels = Kernels::new(params.h);
    let (xi, pi) = (store.pos[i], store.pressure_term[i]);
    let mut sum = 0.0;
    for (&xj, &pj) in store.pos.iter().zip(&store.pressure_term) {
        let r = xi - xj;
        let r2 = r.length_squared();
        if r2 < kernels.h2 {
            sum -= (pi + pj) * r2 * params.density_grad_factor(&kernels, r2);
        }
    }
    store.density[i] * params.mass * params.pressure_scale * sum / 4.0
}

/// The most cells each way the surface tension's gather spans: 2α = 2 dx is two cells of h at
/// the smallest smoothing ratio, h = dx.
const MAX_REACH_CELLS: usize = 2;

/// Writes to `list` the slots in `ranges` within `r2` (squared, m²) of `xi` and returns how
/// many. No branch per candidate: each is written and the count advances by the test (about
/// one in three passes); an unpredictable in-or-out branch cost as much as the arithmetic.
#[inline(always)]
fn gather(ranges: impl Iterator<Item = Range<usize>>, pos: &[Vec2], xi: Vec2, r2: f32, list: &mut Vec<u32>) -> usize {
    let mut count = 0;
    for range in ranges {
        if list.len() < count + range.len() {
            list.resize(count + range.len(), 0);
        }
        let first = range.start;
        for (off, &xj) in pos[range].iter().enumerate() {
            list[count] = (first + off) as u32;
            count += usize::from((xi - xj).length_squared() < r2);
        }
    }
    count
}

/// The density pass over the whole store.
pub fn compute_density(
    threads: Threads,
    params: &SphParams,
    hash: &SpatialHash,
    walls: Option<&WallSet>,
    store: &mut ParticleStore,
) {
    let kernels = Kernels::new(params.h);
    let ParticleStore { pos, density, pressure, inv_density, pressure_term, .. } = store;
    let run = |c: usize, ((density, pressure), (inv_density, pressure_term))| {
        let out = DensityOut { density, pressure, inv_density, pressure_term };
        vex!(density_chunk(params, &kernels, hash, walls, pos, c * CHUNK, out));
    };
    match threads {
        Threads::Single => density
            .chunks_mut(CHUNK)
            .zip(pressure.chunks_mut(CHUNK))
            .zip(inv_density.chunks_mut(CHUNK).zip(pressure_term.chunks_mut(CHUNK)))
            .enumerate()
            .for_each(|(c, s)| run(c, s)),
        Threads::Rayon => density
            .par_chunks_mut(CHUNK)
            .zip(pressure.par_chunks_mut(CHUNK))
            .zip(inv_density.par_chunks_mut(CHUNK).zip(pressure_term.par_chunks_mut(CHUNK)))
            .enumerate()
            .for_each(|(c, s)| run(c, s)),
    }
}

/// The force pass over the whole store: writes `acc` and returns the gradient moment measured
/// on the way, for the next substep's `pressure_scale`.
pub fn compute_forces(
    threads: Threads,
    params: &SphParams,
    hash: &SpatialHash,
    walls: Option<&WallSet>,
    store: &mut ParticleStore,
) -> ForceReport {
    let kernels = Kernels::new(params.h);
    let ParticleStore { pos, vel, acc, density, inv_density, pressure_term, .. } = store;
    let view = ForceInputs { pos, vel, density, inv_density, pressure_term };
    let viscous = params.viscosity > 0.0;
    let tension = params.surface_tension > 0.0;
    let (k, acc) = (&kernels, &mut acc[..]);
    match (viscous, tension) {
        (false, false) => forces::<false, false>(threads, params, k, hash, walls, view, acc),
        (true, false) => forces::<true, false>(threads, params, k, hash, walls, view, acc),
        (false, true) => forces::<false, true>(threads, params, k, hash, walls, view, acc),
        (true, true) => forces::<true, true>(threads, params, k, hash, walls, view, acc),
    }
}

/// [`force_chunk`] over every chunk, its moments summed in chunk order. Generic rather than a
/// function pointer, so each chunk's loop inlines into the AVX path of [`map_chunks`].
#[allow(clippy::too_many_arguments)]
fn forces<const VISCOUS: bool, const TENSION: bool>(
    threads: Threads,
    params: &SphParams,
    kernels: &Kernels,
    hash: &SpatialHash,
    walls: Option<&WallSet>,
    view: ForceInputs,
    acc: &mut [Vec2],
) -> ForceReport {
    map_chunks(
        threads,
        acc,
        #[inline(always)]
        |start, a| force_chunk::<VISCOUS, TENSION>(params, kernels, hash, walls, view, start, a),
    )
    .into_iter()
    .fold(ForceReport::default(), ForceReport::add)
}

/// Symplectic Euler: v += `kick` Δt a, then x += Δt v; the old position is kept for collision.
pub fn integrate(threads: Threads, store: &mut ParticleStore, dt: f32, kick: f32) {
    let ParticleStore { pos, vel, prev, acc, .. } = store;
    let (pos, acc) = (&pos[..], &acc[..]);
    // Writes the new position into `prev`, then swaps, so old and new each cost one pass.
    for_chunks2(threads, &mut prev[..], &mut vel[..], |start, x, v| {
        for (k, (x, v)) in x.iter_mut().zip(v.iter_mut()).enumerate() {
            *v += acc[start + k] * (dt * kick);
            *x = pos[start + k] + *v * dt;
        }
    });
    std::mem::swap(&mut store.pos, &mut store.prev);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::geom::Aabb;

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
        compute_density(Threads::Single, &p, &hash, None, &mut store);
        assert!(store.pressure.iter().all(|&p| p > 0.0), "pressures {:?}", store.pressure);
        let _ = compute_forces(Threads::Single, &p, &hash, None, &mut store);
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
        compute_density(Threads::Single, &p, &hash, None, &mut store);
        let _ = compute_forces(Threads::Single, &p, &hash, None, &mut store);
        assert!(store.acc.iter().all(|a| a.is_finite()));
        assert!(store.acc[0].x * store.acc[1].x < 0.0, "they separate: {:?}", store.acc);
    }

    #[test]
    fn isolated_particle_has_self_density_and_only_gravity() {
        let p = SphParams { gravity: Vec2::new(0.0, -9.81), surface_tension: 0.07, viscosity: 1.0, ..params(0.1) };
        let (mut store, hash) = prepared(&[Vec2::new(0.3, 0.2)], &p);
        compute_density(Threads::Single, &p, &hash, None, &mut store);
        assert_eq!(store.density[0], p.mass * Kernels::new(p.h).poly6(0.0));
        let _ = compute_forces(Threads::Single, &p, &hash, None, &mut store);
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
        compute_density(Threads::Single, &p, &hash, None, &mut store);
        let m = compute_forces(Threads::Single, &p, &hash, None, &mut store);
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
