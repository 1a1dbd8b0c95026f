//! Position Based Fluids (Macklin & Müller 2013) on the same store, grid and walls as WCSPH.
//!
//! One substep: predict x* = x + Δt(v + Δt g); then `iterations` Jacobi rounds of the density
//! constraint C_i = max(ρ_i/ρ₀ − 1, 0) (unilateral, so the free surface does not clump):
//! λ_i = −C_i / (Σ_k |∇_k C_i|² + ε) and Δx_i = (1/ρ₀) Σ_j m (λ_i + λ_j + s_corr) ∇W_ij; then
//! v = (x* − x)/Δt, XSPH viscosity and (in 2D, a scalar) vorticity confinement. Density uses
//! poly6, gradients the spiky kernel, as the paper does. Walls take part as in WCSPH: they lend
//! the density of the kernel share they hide, and that share's gradient pushes back through the
//! particle's own λ. Swept collision afterwards is still the guarantee nothing crosses a wall.
//!
//! Slot use in [`ParticleStore`]: `prev` holds x, `pos` x*, `acc` the correction scratch,
//! `density` ρ, `pressure` λ, `inv_density` 1/ρ and `pressure_term` the vorticity ω.

use super::grid::SpatialHash;
use super::kernels::Kernels;
use super::particles::ParticleStore;
use super::walls::{BoundaryTerms, WallSet};
use super::wcsph::{SphParams, Threads, for_chunks2, map_chunks};
use glam::Vec2;

/// The PBF settings of a substep.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PbfParams {
    /// Constraint iterations per substep (0 = none: free fall with collisions).
    pub iterations: u32,
    /// Relaxation ε as a fraction of a full lattice's Σ|∇C|² (1): softens the constraint.
    pub relaxation: f32,
    /// Tensile-instability strength k of s_corr (1).
    pub scorr_k: f32,
    /// XSPH viscosity c (1, 0..=1).
    pub xsph: f32,
    /// Vorticity-confinement strength ε_ω (m², scaled by the kernel gradient; 0 = off).
    pub vorticity: f32,
    /// Longest substep (s).
    pub max_dt: f32,
    /// CFL number: a particle moves at most this many h per substep.
    pub cfl: f32,
    /// Largest correction per iteration, in h (1): the governor's hard cap on a jump.
    pub max_correction: f32,
}

impl Default for PbfParams {
    fn default() -> Self {
        Self {
            iterations: 4,
            relaxation: 0.01,
            scorr_k: 0.1,
            xsph: 0.05,
            vorticity: 0.0,
            max_dt: 1.0 / 120.0,
            cfl: 1.0,
            max_correction: 0.25,
        }
    }
}

/// What a PBF substep measured.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PbfReport {
    /// Fastest particle after the velocity update (m/s).
    pub max_speed: f32,
    /// Mean compression max(ρ/ρ₀ − 1, 0) in the last iteration (1).
    pub mean_error: f32,
    /// Largest compression in the last iteration (1).
    pub max_error: f32,
}

/// The constants every pass needs, derived once per substep.
#[derive(Clone, Copy)]
struct Consts {
    kernels: Kernels,
    /// m/ρ₀ (m²).
    volume: f32,
    /// ε (1/m²).
    epsilon: f32,
    /// 1/W(Δq) for s_corr.
    inv_wq: f32,
    /// s_corr's scale: k over a full lattice's Σ|∇C|², so k compares with λ = −C/Σ|∇C|² as a
    /// density error does (k = 0.1 acts like a 10 % compression at r = Δq).
    scorr: f32,
}

impl Consts {
    fn new(params: &SphParams, pbf: &PbfParams) -> Self {
        let kernels = Kernels::new(params.h);
        let volume = params.mass / params.rest_density;
        // Σ|∇C|² of a full lattice (spacing from the mass: m = ρ₀ dx² / lattice sum ≈ ρ₀ dx²).
        let dx = volume.sqrt();
        let mut full = 0.0;
        let reach = (params.h / dx).ceil() as i32;
        let mut own = Vec2::ZERO;
        for a in -reach..=reach {
            for b in -reach..=reach {
                let r = Vec2::new(a as f32, b as f32) * dx;
                let g = kernels.spiky_grad(r, r.length()) * volume;
                full += g.length_squared();
                own += g;
            }
        }
        full += own.length_squared();
        let wq = kernels.poly6((0.2 * params.h).powi(2));
        Self {
            kernels,
            volume,
            epsilon: pbf.relaxation.max(1e-6) * full.max(1e-12),
            inv_wq: if wq > 0.0 { 1.0 / wq } else { 0.0 },
            scorr: pbf.scorr_k.max(0.0) / full.max(1e-12),
        }
    }
}

/// Stage 2 for PBF: takes the substep from `bound` (already clamped by the caller's clock),
/// predicts positions, and runs the constraint iterations. Returns the density errors of the
/// last iteration.
#[allow(clippy::too_many_arguments)]
pub fn solve(
    threads: Threads,
    params: &SphParams,
    pbf: &PbfParams,
    hash: &SpatialHash,
    walls: Option<&WallSet>,
    store: &mut ParticleStore,
    dt: f32,
) -> PbfReport {
    let c = Consts::new(params, pbf);
    predict(threads, store, params.gravity, dt);
    // Neighbours and wall terms once per substep, at the predicted positions, as the paper
    // does: corrections are capped at a fraction of h, so the sets barely change over the
    // iterations, and both were most of the cost when recomputed every pass.
    let near = Neighbors::find(threads, hash, &store.pos, c.kernels.h2);
    let boundary: Vec<BoundaryTerms> = match walls {
        Some(w) => map_chunks(threads, &mut store.acc[..], |start, a| {
            (start..start + a.len()).map(|i| w.boundary_terms(store.pos[i], &c.kernels)).collect::<Vec<_>>()
        })
        .into_iter()
        .flatten()
        .collect(),
        None => vec![BoundaryTerms::default(); store.len()],
    };
    let mut report = PbfReport::default();
    for _ in 0..pbf.iterations {
        report = lambdas(threads, params, &c, &near, &boundary, store);
        corrections(threads, pbf, &c, &near, &boundary, store);
    }
    if pbf.iterations == 0 {
        report = lambdas(threads, params, &c, &near, &boundary, store);
    }
    report
}

/// Every particle's neighbours within h (itself included), flattened.
struct Neighbors {
    list: Vec<u32>,
    /// Particle i's neighbours are `list[start[i]..start[i + 1]]`.
    start: Vec<u32>,
}

impl Neighbors {
    fn find(threads: Threads, hash: &SpatialHash, pos: &[Vec2], h2: f32) -> Self {
        let mut scratch = vec![(); pos.len()];
        let parts = map_chunks(threads, &mut scratch[..], |first, chunk| {
            let mut list = Vec::with_capacity(chunk.len() * 16);
            let mut counts = Vec::with_capacity(chunk.len());
            for i in first..first + chunk.len() {
                let xi = pos[i];
                let before = list.len();
                for range in hash.neighbor_ranges(xi) {
                    let base = range.start;
                    for (off, &xj) in pos[range].iter().enumerate() {
                        if (xi - xj).length_squared() < h2 {
                            list.push((base + off) as u32);
                        }
                    }
                }
                counts.push((list.len() - before) as u32);
            }
            (list, counts)
        });
        let mut out = Self { list: Vec::new(), start: Vec::with_capacity(pos.len() + 1) };
        out.start.push(0);
        for (list, counts) in parts {
            out.list.extend_from_slice(&list);
            for n in counts {
                let last = *out.start.last().expect("starts with 0");
                out.start.push(last + n);
            }
        }
        out
    }

    #[inline]
    fn of(&self, i: usize) -> &[u32] {
        &self.list[self.start[i] as usize..self.start[i + 1] as usize]
    }
}

/// x ← x + Δt(v + Δt g), keeping the old position in `prev`.
fn predict(threads: Threads, store: &mut ParticleStore, gravity: Vec2, dt: f32) {
    let ParticleStore { pos, vel, prev, .. } = store;
    prev.copy_from_slice(pos);
    for_chunks2(threads, &mut pos[..], &mut vel[..], |_, x, v| {
        for (x, v) in x.iter_mut().zip(v.iter_mut()) {
            *v += gravity * dt;
            *x += *v * dt;
        }
    });
}

/// Density, constraint and λ of every particle.
fn lambdas(
    threads: Threads,
    params: &SphParams,
    c: &Consts,
    near: &Neighbors,
    boundary: &[BoundaryTerms],
    store: &mut ParticleStore,
) -> PbfReport {
    let ParticleStore { pos, density, pressure, .. } = store;
    let pos = &pos[..];
    let k = &c.kernels;
    let rho0 = params.rest_density;
    let parts = map_chunks(threads, &mut density[..], |start, rho_out| {
        let mut sum_err = 0.0f64;
        let mut max_err = 0.0f32;
        let mut lambdas = Vec::with_capacity(rho_out.len());
        for (n, rho_slot) in rho_out.iter_mut().enumerate() {
            let i = start + n;
            let xi = pos[i];
            let mut sum = 0.0;
            let mut own = Vec2::ZERO;
            let mut grad2 = 0.0;
            for &j in near.of(i) {
                let r = xi - pos[j as usize];
                let r2 = r.length_squared();
                sum += k.poly6(r2);
                let g = k.spiky_grad(r, r2.sqrt()) * c.volume;
                own += g;
                grad2 += g.length_squared();
            }
            // The share grows toward a wall; `push` is its negative gradient.
            let b = boundary[i];
            let rho = params.mass * sum + rho0 * b.share;
            own -= b.push;
            let err = (rho / rho0 - 1.0).max(0.0);
            sum_err += f64::from(err);
            max_err = max_err.max(err);
            *rho_slot = rho;
            lambdas.push(-err / (grad2 + own.length_squared() + c.epsilon));
        }
        (lambdas, sum_err, max_err)
    });
    let n = pos.len().max(1);
    let mut report = PbfReport::default();
    let mut sum = 0.0;
    for (chunk, (l, s, m)) in pressure.chunks_mut(super::wcsph::CHUNK).zip(parts) {
        chunk.copy_from_slice(&l);
        sum += s;
        report.max_error = report.max_error.max(m);
    }
    report.mean_error = (sum / n as f64) as f32;
    report
}

/// Position corrections from the λs (Jacobi: all computed, then all applied).
fn corrections(
    threads: Threads,
    pbf: &PbfParams,
    c: &Consts,
    near: &Neighbors,
    boundary: &[BoundaryTerms],
    store: &mut ParticleStore,
) {
    let ParticleStore { pos, acc, pressure, .. } = store;
    let (lambda, k) = (&pressure[..], &c.kernels);
    let cap = pbf.max_correction.max(0.0) * k.h;
    {
        let pos = &pos[..];
        map_chunks(threads, &mut acc[..], |start, out| {
            for (n, d) in out.iter_mut().enumerate() {
                let i = start + n;
                let xi = pos[i];
                let li = lambda[i];
                let mut delta = Vec2::ZERO;
                for &j in near.of(i) {
                    let j = j as usize;
                    let r = xi - pos[j];
                    let r2 = r.length_squared();
                    let ratio = k.poly6(r2) * c.inv_wq;
                    let r4 = ratio * ratio;
                    let scorr = -c.scorr * r4 * r4;
                    delta += k.spiky_grad(r, r2.sqrt()) * (li + lambda[j] + scorr);
                }
                delta *= c.volume;
                // The wall's share of ∇C_i, through the particle's own λ (λ < 0: away).
                delta -= boundary[i].push * li;
                *d = if delta.is_finite() { delta.clamp_length_max(cap) } else { Vec2::ZERO };
            }
        });
    }
    for (x, d) in pos.iter_mut().zip(acc.iter()) {
        *x += *d;
    }
}

/// Stage 3 for PBF: v = (x* − x)/Δt, then XSPH viscosity and vorticity confinement. Returns the
/// fastest particle's speed.
pub fn update_velocities(
    threads: Threads,
    params: &SphParams,
    pbf: &PbfParams,
    hash: &SpatialHash,
    store: &mut ParticleStore,
    dt: f32,
) -> f32 {
    if dt <= 0.0 {
        return store.vel.iter().map(|v| v.length()).fold(0.0, f32::max);
    }
    let inv_dt = 1.0 / dt;
    {
        let ParticleStore { pos, vel, prev, density, inv_density, .. } = store;
        for ((v, (x, x0)), (rho, inv)) in
            vel.iter_mut().zip(pos.iter().zip(prev.iter())).zip(density.iter().zip(inv_density.iter_mut()))
        {
            *v = (*x - *x0) * inv_dt;
            // ρ ≥ m W(0) > 0 from the self term, so this is safe.
            *inv = 1.0 / *rho;
        }
    }
    let k = Kernels::new(params.h);
    let m = params.mass;
    if pbf.vorticity > 0.0 {
        let ParticleStore { pos, vel, inv_density, pressure_term, acc, .. } = store;
        let (pos, vel, inv) = (&pos[..], &vel[..], &inv_density[..]);
        // ω_i = Σ_j V_j (v_j − v_i) × ∇W_ij, a scalar in 2D.
        map_chunks(threads, &mut pressure_term[..], |start, out| {
            for (n, w) in out.iter_mut().enumerate() {
                let i = start + n;
                let mut omega = 0.0;
                for_neighbors(hash, pos, &k, i, |j, r, len| {
                    omega += (vel[j] - vel[i]).perp_dot(k.spiky_grad(r, len)) * (m * inv[j]);
                });
                *w = omega;
            }
        });
        let omega = &pressure_term[..];
        let strength = pbf.vorticity;
        map_chunks(threads, &mut acc[..], |start, out| {
            for (n, f) in out.iter_mut().enumerate() {
                let i = start + n;
                let mut eta = Vec2::ZERO;
                for_neighbors(hash, pos, &k, i, |j, r, len| {
                    eta += k.spiky_grad(r, len) * (omega[j].abs() * m * inv[j]);
                });
                let n_hat = eta.normalize_or_zero();
                // N × ω ẑ in the plane.
                *f = Vec2::new(n_hat.y, -n_hat.x) * (strength * omega[i]);
            }
        });
        for (v, f) in store.vel.iter_mut().zip(store.acc.iter()) {
            *v += *f * dt;
        }
    }
    if pbf.xsph > 0.0 {
        let c = pbf.xsph.clamp(0.0, 1.0);
        let ParticleStore { pos, vel, inv_density, acc, .. } = store;
        let (pos, vel_ro, inv) = (&pos[..], &vel[..], &inv_density[..]);
        map_chunks(threads, &mut acc[..], |start, out| {
            for (n, dv) in out.iter_mut().enumerate() {
                let i = start + n;
                let mut sum = Vec2::ZERO;
                for_neighbors(hash, pos, &k, i, |j, r, _| {
                    sum += (vel_ro[j] - vel_ro[i]) * (k.poly6(r.length_squared()) * m * inv[j]);
                });
                *dv = sum * c;
            }
        });
        for (v, dv) in vel.iter_mut().zip(acc.iter()) {
            *v += *dv;
        }
    }
    store.vel.iter().map(|v| v.length_squared()).fold(0.0, f32::max).sqrt()
}

/// Calls `f(j, x_i − x_j, |x_i − x_j|)` for every other particle within h of particle `i`.
#[inline]
fn for_neighbors(hash: &SpatialHash, pos: &[Vec2], k: &Kernels, i: usize, mut f: impl FnMut(usize, Vec2, f32)) {
    let xi = pos[i];
    for range in hash.neighbor_ranges(xi) {
        for j in range {
            let r = xi - pos[j];
            let r2 = r.length_squared();
            if j != i && r2 < k.h2 {
                f(j, r, r2.sqrt());
            }
        }
    }
}

/// The substep PBF may take: at most `max_dt`, and a particle moving at `max_speed` crosses at
/// most `cfl` h. Never zero, NaN or infinite.
pub fn stable_substep(params: &SphParams, pbf: &PbfParams, max_speed: f32) -> f32 {
    let max_dt = if pbf.max_dt.is_finite() && pbf.max_dt > 0.0 { pbf.max_dt } else { PbfParams::default().max_dt };
    let cfl = if pbf.cfl.is_finite() && pbf.cfl > 0.0 { pbf.cfl } else { PbfParams::default().cfl };
    if max_speed.is_finite() && max_speed > 0.0 { max_dt.min(cfl * params.h / max_speed) } else { max_dt }
}
