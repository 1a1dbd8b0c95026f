//! WCSPH's force pass: the pressure force (the exact gradient of the compression energy),
//! viscosity, the line tension along the outline, the walls' push and drag, and gravity; and the
//! virial pressure the force implies.

use super::Pass;
use crate::sim::fluid::params::{SCALE_BAND, SphParams};
use crate::sim::fluid::particles::ParticleStore;
use crate::sim::fluid::threads::map_chunks;
use crate::sim::kernels::{COINCIDENT_FRACTION, Kernels};
use glam::Vec2;
use std::ops::Range;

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
#[inline(always)]
pub fn force_chunk<const VISCOUS: bool, const TENSION: bool>(
    pass: &Pass,
    store: ForceInputs,
    start: usize,
    acc: &mut [Vec2],
) -> ForceReport {
    let Pass { params, kernels, grid: hash, walls, .. } = *pass;
    let kernels = &kernels;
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

/// The force pass over the whole store: writes `acc` and returns the gradient moment measured
/// on the way, for the next substep's `pressure_scale`.
pub fn compute_forces(pass: &Pass, store: &mut ParticleStore) -> ForceReport {
    let ParticleStore { pos, vel, acc, density, inv_density, pressure_term, .. } = store;
    let view = ForceInputs { pos, vel, density, inv_density, pressure_term };
    let viscous = pass.params.viscosity > 0.0;
    let tension = pass.params.surface_tension > 0.0;
    let acc = &mut acc[..];
    match (viscous, tension) {
        (false, false) => forces::<false, false>(pass, view, acc),
        (true, false) => forces::<true, false>(pass, view, acc),
        (false, true) => forces::<false, true>(pass, view, acc),
        (true, true) => forces::<true, true>(pass, view, acc),
    }
}

/// [`force_chunk`] over every chunk, its moments summed in chunk order. Generic rather than a
/// function pointer, so each chunk's loop inlines into the AVX path of [`map_chunks`].
fn forces<const VISCOUS: bool, const TENSION: bool>(pass: &Pass, view: ForceInputs, acc: &mut [Vec2]) -> ForceReport {
    map_chunks(
        pass.exec,
        acc,
        #[inline(always)]
        |start, a| force_chunk::<VISCOUS, TENSION>(pass, view, start, a),
    )
    .into_iter()
    .fold(ForceReport::default(), ForceReport::add)
}
