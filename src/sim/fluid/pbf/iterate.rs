//! One PBF solve: the prediction, the Jacobi rounds of the density constraint with Chebyshev's
//! acceleration and the coarse correction after the first, and the virial pressure.

use super::coarse::CoarseFluid;
use super::consts::{CHEBYSHEV_DELAY, MAX_CORRECTION, TOTAL_CORRECTION};
use super::pairs::{Iterate, PbfScratch, lambdas, lane_sums, search};
use super::{Ctx, PbfReport};
use crate::sim::fluid::particles::ParticleStore;
use crate::sim::fluid::threads::{CHUNK, Exec, for_chunks2};
use crate::sim::physics::MAX_CHEBYSHEV;
use glam::{Vec2, Vec4};

/// One prediction over `dt`, the velocities first taking `kick` (m/s), and the constraint solve.
pub(super) fn solve_once(
    ctx: &Ctx,
    store: &mut ParticleStore,
    scratch: &mut PbfScratch,
    dt: f32,
    kick: Vec2,
) -> PbfReport {
    let Ctx { exec, params, physics: pbf, c, grid: hash, walls } = *ctx;
    predict(exec, store, kick, dt);
    // Neighbours and wall terms once per substep, at the predicted positions, as the paper
    // does: corrections are capped at a fraction of h, so the sets barely change over the
    // iterations, and finding them is most of a pass's cost.
    scratch.sort_predicted(hash, store);
    let mut report = search(ctx, scratch, store);
    scratch.iterates.clear();
    scratch.iterates.resize(store.len(), Iterate::default());
    let mut omega = Chebyshev::new(pbf.chebyshev);
    // The coarse correction needs the domain, which the walls carry.
    let coarse = walls.filter(|_| pbf.coarse.is_finite() && pbf.coarse > 0.0);
    let mut rounds = pbf.iterations;
    let mut iteration = 0;
    while iteration < rounds {
        corrections(ctx, scratch, store, iteration == 0, omega.next(iteration), dt);
        report = lambdas(ctx, scratch, store, iteration + 1 == rounds);
        if let Some(w) = coarse.filter(|_| iteration == 0) {
            // After the first round, whose corrections are the substep's fresh local ones; the
            // density pass after it gives the next round λs for where the water now is.
            let cap = MAX_CORRECTION * c.kernels.h;
            let (h, rho0, weight) = (c.kernels.h, params.rest_density, pbf.coarse.min(1.0));
            let fluid = CoarseFluid { h, volume: c.volume, rest_density: rho0, weight, cap };
            let reach = scratch.coarse.correct(exec, store, w, &fluid);
            // The water it missed (walls cross its cells, or no surface) needs the rounds.
            let more = pbf.unreached_iterations.saturating_sub(rounds) as f32 * (1.0 - reach).clamp(0.0, 1.0);
            rounds += more.round() as u32;
            report = lambdas(ctx, scratch, store, iteration + 1 == rounds);
        }
        iteration += 1;
    }
    // The pressure is the virial of the forces the corrections were, F_ij = m c_ij ∇W_ij V / Δt²
    // (V = m/ρ₀): p_i = (n_i / 2d) Σ_j (x_i − x_j)·F_ij with n_i = ρ_i/m and d = 2. At rest those
    // forces carry the fluid's weight whether or not the iterations converged, so the tank
    // reads ρ₀ g d. It is summed per iteration because each iteration's gradients are its own,
    // and a packing compressed at depth would make a reading from the λs alone fall short.
    let to_pressure = if dt > 0.0 { 0.25 / (dt * dt) } else { 0.0 };
    for ((p, it), &rho) in store.pressure.iter_mut().zip(&scratch.iterates).zip(&store.density) {
        *p = rho * it.virial * to_pressure;
    }
    if coarse.is_some() && pbf.iterations > 0 && dt > 0.0 {
        // The coarse move u = w ∇φ is the one a pressure −ρ₀ w φ / Δt² makes in Δt.
        let scale = -params.rest_density / (dt * dt);
        for (p, &phi) in store.pressure.iter_mut().zip(&scratch.coarse.at) {
            *p += scale * phi;
        }
    }
    report
}

/// v ← v + `kick`, x ← x + Δt v, keeping the old position in `prev`.
fn predict(exec: Exec, store: &mut ParticleStore, kick: Vec2, dt: f32) {
    let ParticleStore { pos, vel, prev, .. } = store;
    prev.copy_from_slice(pos);
    for_chunks2(exec, &mut pos[..], &mut vel[..], |_, x, v| {
        for (x, v) in x.iter_mut().zip(v.iter_mut()) {
            *v += kick;
            *x += *v * dt;
        }
    });
}

/// Position corrections from the λs (Jacobi: all computed, then all applied), adding their
/// virial to the substep's on the way. With `omega` ≠ 1 the Jacobi result x̂ is extrapolated
/// from the position before the last iteration, x ← x_last + ω (x̂ − x_last) (Chebyshev).
///
/// s_corr is not a constraint but a fixed repulsion, so it is applied in the first iteration
/// only: applied in every one, each iteration would push again and add energy.
fn corrections(ctx: &Ctx, scratch: &mut PbfScratch, store: &mut ParticleStore, with_scorr: bool, omega: f32, dt: f32) {
    let c = ctx.c;
    let ParticleStore { pos, pressure, prev, vel, .. } = store;
    let (lambda, prev, vel) = (&pressure[..], &prev[..], &vel[..]);
    let cap = MAX_CORRECTION * c.kernels.h;
    // The corrections of all iterations together stay within a total cap of the predicted
    // position, so no number of iterations turns into unbounded speed: Jacobi moves each pair
    // by both λs and overshoots below ρ₀, where the one-sided constraint cannot pull back.
    // The cap shrinks with the step, so the speed corrections can add is the same at any step:
    // a governor halving must not turn the same correction into twice the speed.
    let total = TOTAL_CORRECTION * c.kernels.h * (dt / c.max_dt).min(1.0);
    // A correction reads only λs and the pair cache, never a position, so each particle moves
    // as soon as its correction is known and the Jacobi update stays all-at-once.
    // The walls' hidden share of the neighbours lends its share of a full lattice's virial
    // lever, −2 M̄, at the particle's own λ on both sides of the pair, as it lends density.
    let wall_lever = -4.0 * c.moment;
    let PbfScratch { blocks, iterates, .. } = scratch;
    let blocks = &blocks[..];
    for_chunks2(
        ctx.exec,
        &mut pos[..],
        &mut iterates[..],
        #[inline(always)]
        |first, out, iterates| {
            let blk = &blocks[first / CHUNK];
            for (n, (x, it)) in out.iter_mut().zip(iterates.iter_mut()).enumerate() {
                let i = first + n;
                let li = lambda[i];
                let (mut dx, mut dy, mut lever) = (Vec4::ZERO, Vec4::ZERO, Vec4::ZERO);
                let r = blk.pairs(n);
                // Whole lane groups of each array, zipped, so no group needs a bounds check.
                let groups = blk.list[r.clone()].chunks_exact(4).zip(blk.w[r.clone()].chunks_exact(4));
                let groups = groups.zip(blk.gx[r.clone()].chunks_exact(4).zip(blk.gy[r.clone()].chunks_exact(4)));
                for (((js, w), (gx, gy)), rg) in groups.zip(blk.rg[r].chunks_exact(4)) {
                    let lj = Vec4::new(
                        lambda[js[0] as usize],
                        lambda[js[1] as usize],
                        lambda[js[2] as usize],
                        lambda[js[3] as usize],
                    );
                    let mut coef = Vec4::splat(li) + lj;
                    if with_scorr {
                        let ratio = Vec4::from_slice(w) * c.inv_wq;
                        let r4 = ratio * ratio;
                        coef -= r4 * r4 * c.scorr;
                    }
                    dx += Vec4::from_slice(gx) * coef;
                    dy += Vec4::from_slice(gy) * coef;
                    lever += Vec4::from_slice(rg) * coef;
                }
                let [dx, dy, lever, _] = lane_sums([dx, dy, lever, Vec4::ZERO]).to_array();
                let virial = it.virial + (lever + wall_lever * li * blk.boundary[n].share);
                let mut delta = Vec2::new(dx, dy);
                // The wall's share of ∇C_i, through the particle's own λ (λ < 0: away).
                delta -= blk.boundary[n].push * li;
                let d = if delta.is_finite() { delta.clamp_length_max(cap) } else { Vec2::ZERO };
                let (mut next, mut next_virial) = (*x + d, virial);
                if omega != 1.0 {
                    next = it.last_x + (next - it.last_x) * omega;
                    next_virial = it.last_virial + (virial - it.last_virial) * omega;
                }
                (it.last_x, it.last_virial, it.virial) = (*x, it.virial, next_virial);
                let predicted = prev[i] + vel[i] * dt;
                *x = predicted + (next - predicted).clamp_length_max(total);
            }
        },
    );
}

/// The weights ω_k of Chebyshev's semi-iterative method (Wang 2015) over a substep's
/// iterations: 1 for the first [`CHEBYSHEV_DELAY`] + 1, then ω = 2/(2 − ρ²), then
/// ω ← 4/(4 − ρ² ω), which tends to 2/(1 + √(1 − ρ²)).
struct Chebyshev {
    /// ρ², clamped below 1 so every ω is finite and below 2.
    rho2: f32,
    /// The last weight.
    omega: f32,
}

impl Chebyshev {
    fn new(rho: f32) -> Self {
        let rho = if rho.is_finite() { rho.clamp(0.0, MAX_CHEBYSHEV) } else { 0.0 };
        Self { rho2: rho * rho, omega: 1.0 }
    }

    /// The weight of iteration `iteration` (from 0, called in order).
    fn next(&mut self, iteration: u32) -> f32 {
        self.omega = match iteration.checked_sub(CHEBYSHEV_DELAY) {
            None | Some(0) => 1.0,
            Some(1) => 2.0 / (2.0 - self.rho2),
            Some(_) => 4.0 / (4.0 - self.rho2 * self.omega),
        };
        self.omega
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chebyshev_weights_start_plain_and_rise_to_the_optimum() {
        for rho in [0.5, 0.9, MAX_CHEBYSHEV, 1.0, 7.0] {
            let mut cheb = Chebyshev::new(rho);
            let omegas: Vec<f32> = (0..40).map(|k| cheb.next(k)).collect();
            let rho = rho.min(MAX_CHEBYSHEV);
            let optimum = 2.0 / (1.0 + (1.0 - rho * rho).sqrt());
            assert!(omegas[..=CHEBYSHEV_DELAY as usize].iter().all(|&w| w == 1.0), "ρ {rho}: {omegas:?}");
            assert!(omegas.windows(2).skip(CHEBYSHEV_DELAY as usize + 1).all(|w| w[1] <= w[0]), "ρ {rho}: {omegas:?}");
            assert!((omegas[39] - optimum).abs() < 1e-4 && optimum < 2.0, "ρ {rho}: {} against {optimum}", omegas[39]);
        }
        // Off, or not a number: plain Jacobi.
        for rho in [0.0, f32::NAN, -1.0] {
            let mut cheb = Chebyshev::new(rho);
            assert!((0..10).all(|k| cheb.next(k) == 1.0), "ρ {rho}");
        }
    }
}
