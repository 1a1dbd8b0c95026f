//! Position Based Fluids (Macklin & Müller 2013) on the same store, grid and walls as WCSPH.
//!
//! One substep: predict x* = x + Δt(v + Δt g); then `iterations` Jacobi rounds of the density
//! constraint C_i = max(ρ_i/ρ₀ − 1, 0) (unilateral, so the free surface does not clump):
//! λ_i = −C_i / (Σ_k |∇_k C_i|² + ε) and Δx_i = (1/ρ₀) Σ_j m (λ_i + λ_j + s_corr) ∇W_ij, with
//! the [`coarse`] correction of the large-scale compression after the first when it is on; then
//! v = (x* − x)/Δt, XSPH viscosity and (in 2D, a scalar) vorticity confinement. Density uses
//! poly6, gradients the spiky kernel, as the paper does. Walls take part as in WCSPH: they lend
//! the density of the kernel share they hide, and that share's gradient pushes back through the
//! particle's own λ. Swept collision afterwards is still the guarantee nothing crosses a wall.
//!
//! The corrections are pair forces, and their virial over a substep's iterations is kept as a
//! pressure in pascals, so the pressure view and the hydrostatic check read PBF as they read
//! WCSPH. The λs are not used to warm-start the next substep: they hold the correction of
//! leftover compression as well as the balance of gravity, and carried over they feed back
//! like an integrator winding up (`docs/design.md`).
//!
//! Slot use in [`ParticleStore`]: `prev` holds x, `pos` x*, `acc` scratch (for the sort by
//! x*, then the velocities XSPH and vorticity write), `density` ρ, `pressure` λ during the
//! solve and p after it, `inv_density` 1/ρ and `pressure_term` the vorticity ω.
//!
//! Speed: every pair pass runs four pairs at a time in glam's `Vec4` (one SSE register), over
//! pair lists padded to whole lanes and sorted with the store by x* ([`pairs`]); the search
//! packs its hits through a lane table; and the whole substep runs inside rayon's pool
//! ([`Threads::run`]).

pub mod coarse;
mod pairs;
mod velocity;

pub use pairs::PbfScratch;
pub use velocity::update_velocities;

use super::grid::SpatialHash;
use super::kernels::Kernels;
use super::particles::ParticleStore;
use super::threads::{CHUNK, Threads, for_chunks2};
use super::wcsph::SphParams;
use crate::sim::walls::WallSet;
use glam::{Vec2, Vec4};
use pairs::{Iterate, lambdas, lane_sums, search};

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
    /// How much of XSPH the walls get, taken as fluid at rest (1, 0..=1; 0 = free slip).
    pub wall_drag: f32,
    /// Vorticity-confinement strength ε_ω (m², scaled by the kernel gradient; 0 = off).
    pub vorticity: f32,
    /// Chebyshev acceleration: the spectral radius ρ assumed of a Jacobi round (1, clamped to
    /// 0..=[`MAX_CHEBYSHEV`]; 0 = plain Jacobi).
    pub chebyshev: f32,
    /// Weight of the coarse-grid correction (1, 0..=1; 0 = off): [`coarse`].
    pub coarse: f32,
    /// With the coarse correction on, the iterations when it reaches none of the water; with
    /// a share s reached, `iterations` + (1 − s) of the difference, rounded (0 = none more).
    pub unreached_iterations: u32,
    /// Longest substep (s).
    pub max_dt: f32,
    /// CFL number: a particle moves at most this many h per substep.
    pub cfl: f32,
    /// Largest correction per iteration, in h (1): a hard cap on any jump.
    pub max_correction: f32,
    /// Governor: a solve that leaves a particle compressed past this (1) is redone at half the
    /// step. Default 1 (twice the rest density).
    pub error_bound: f32,
}

impl PbfParams {
    /// `max_dt` (s), or the default's when it is not a positive number.
    fn max_dt_or_default(&self) -> f32 {
        if self.max_dt.is_finite() && self.max_dt > 0.0 { self.max_dt } else { Self::default().max_dt }
    }

    /// `cfl`, or the default's when it is not a positive number.
    fn cfl_or_default(&self) -> f32 {
        if self.cfl.is_finite() && self.cfl > 0.0 { self.cfl } else { Self::default().cfl }
    }
}

/// Largest total correction per substep over all iterations, in h, at a full `max_dt` step
/// (scaled down with shorter steps).
pub const TOTAL_CORRECTION: f32 = 0.5;

/// Most times the governor halves one substep.
pub const MAX_HALVINGS: u32 = 6;

impl Default for PbfParams {
    fn default() -> Self {
        Self {
            iterations: 4,
            relaxation: 0.01,
            scorr_k: 0.1,
            xsph: 0.1,
            wall_drag: 1.0,
            vorticity: 0.0,
            chebyshev: 0.0,
            coarse: 0.0,
            unreached_iterations: 0,
            max_dt: 1.0 / 120.0,
            cfl: 1.0,
            max_correction: 0.25,
            error_bound: 1.0,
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
    /// Times the governor halved this substep.
    pub halvings: u32,
    /// The substep actually taken (s).
    pub dt: f32,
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
    /// The longest substep (s), sanitised.
    max_dt: f32,
    /// How much of a linear field's gradient the lattice sum Σ_j (f_i + f_j)(m/ρ₀)∇W_ij
    /// recovers (1; 1 in the continuum): −2 M̄ is the lattice's Σ_j (x_i − x_j)·(m/ρ₀)∇W_ij,
    /// which the walls' hidden share lends to the virial.
    moment: f32,
    /// The spiky gradient's constant times m/ρ₀.
    grad_factor: f32,
    /// W(0): a particle's own density term, which no pair list holds.
    self_w: f32,
}

impl Consts {
    fn new(params: &SphParams, pbf: &PbfParams) -> Self {
        let kernels = Kernels::new(params.h);
        let volume = params.mass / params.rest_density;
        // Σ|∇C|² of a full lattice (spacing from the mass: m = ρ₀ dx² / lattice sum ≈ ρ₀ dx²).
        let dx = volume.sqrt();
        let mut full = 0.0;
        let reach = (params.h / dx).ceil() as i32;
        let (mut own, mut moment) = (Vec2::ZERO, 0.0);
        for a in -reach..=reach {
            for b in -reach..=reach {
                let r = Vec2::new(a as f32, b as f32) * dx;
                let g = kernels.spiky_grad(r, r.length()) * volume;
                full += g.length_squared();
                own += g;
                // Isotropic lattice: ½ the trace of −Σ r ⊗ g.
                moment -= 0.5 * r.dot(g);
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
            max_dt: pbf.max_dt_or_default(),
            moment: if moment > 1e-6 { moment } else { 1.0 },
            grad_factor: kernels.spiky_grad_factor() * volume,
            self_w: kernels.poly6(0.0),
        }
    }
}

/// Stage 2 for PBF: predicts positions over `dt` and runs the constraint iterations. The
/// governor halves the step (up to [`MAX_HALVINGS`] times) while it breaks a bound: a particle
/// moving more than `cfl` h in it (a speed jumped since the step was chosen), or one left
/// compressed past `error_bound`. A halving that does not cut the compression by a tenth is
/// undone. Returns the density errors of the last iteration and the step taken, which the
/// caller's clock must book instead of `dt`.
#[allow(clippy::too_many_arguments)]
pub fn solve(
    threads: Threads,
    params: &SphParams,
    pbf: &PbfParams,
    hash: &SpatialHash,
    walls: Option<&WallSet>,
    store: &mut ParticleStore,
    scratch: &mut PbfScratch,
    dt: f32,
) -> PbfReport {
    let c = Consts::new(params, pbf);
    // The CFL floor (the bound at any speed), halved as often as the governor may: the clock
    // hands halved-off time back as the next substep, so without a floor, halving every
    // substep would cover the frame like Zeno, never ending.
    let min_dt = stable_substep(params, pbf, f32::MAX) / (1u32 << MAX_HALVINGS) as f32;
    let cfl = pbf.cfl_or_default();
    scratch.vel0.clone_from(&store.vel);
    let mut dt = dt;
    let mut halvings = 0;
    let mut last_error: Option<f32> = None;
    loop {
        let fastest = scratch.vel0.iter().map(|v| (*v + params.gravity * dt).length_squared()).fold(0.0, f32::max);
        let too_fast = fastest.sqrt() * dt > cfl * c.kernels.h;
        let can_halve = halvings < MAX_HALVINGS && 0.5 * dt >= min_dt;
        if too_fast && can_halve {
            // Cheap: the speed is known before any solve.
            dt *= 0.5;
            halvings += 1;
            continue;
        }
        let mut report = solve_once(threads, params, pbf, &c, hash, walls, store, scratch, dt);
        let futile = last_error.is_some_and(|e| report.max_error > 0.9 * e);
        if futile {
            // Halving did not help (too few iterations to hold the density at any step, say):
            // go back to the longer step.
            dt *= 2.0;
            halvings -= 1;
            roll_back(store, scratch);
            report = solve_once(threads, params, pbf, &c, hash, walls, store, scratch, dt);
        }
        if futile || !can_halve || report.max_error <= pbf.error_bound {
            report.halvings = halvings;
            report.dt = dt;
            return report;
        }
        // Roll back to the start of the substep and try half of it.
        roll_back(store, scratch);
        last_error = Some(report.max_error);
        dt *= 0.5;
        halvings += 1;
    }
}

/// Plain Jacobi rounds before Chebyshev's first step (which is plain too). Extrapolating from
/// the first rounds, whose corrections are mostly the step's fresh compression rather than the
/// error the iteration is shrinking, made a tank at rest boil (`docs/measurements.md`).
pub const CHEBYSHEV_DELAY: u32 = 2;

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

/// The largest Chebyshev ρ (1): at 0.99 a tank at rest boils at 0.3-1 m/s RMS.
pub const MAX_CHEBYSHEV: f32 = 0.95;

/// Restores the positions and velocities the substep started from.
fn roll_back(store: &mut ParticleStore, scratch: &PbfScratch) {
    store.pos.copy_from_slice(&store.prev);
    store.vel.copy_from_slice(&scratch.vel0);
}

/// One prediction and constraint solve over `dt`.
#[allow(clippy::too_many_arguments)]
fn solve_once(
    threads: Threads,
    params: &SphParams,
    pbf: &PbfParams,
    c: &Consts,
    hash: &SpatialHash,
    walls: Option<&WallSet>,
    store: &mut ParticleStore,
    scratch: &mut PbfScratch,
    dt: f32,
) -> PbfReport {
    predict(threads, store, params.gravity, dt);
    // Neighbours and wall terms once per substep, at the predicted positions, as the paper
    // does: corrections are capped at a fraction of h, so the sets barely change over the
    // iterations, and finding them is most of a pass's cost.
    scratch.sort_predicted(hash, store);
    let mut report = search(threads, params, c, walls, scratch, store);
    scratch.iterates.clear();
    scratch.iterates.resize(store.len(), Iterate::default());
    let mut omega = Chebyshev::new(pbf.chebyshev);
    // The coarse correction needs the domain, which the walls carry.
    let coarse = walls.filter(|_| pbf.coarse.is_finite() && pbf.coarse > 0.0);
    let mut rounds = pbf.iterations;
    let mut iteration = 0;
    while iteration < rounds {
        corrections(threads, pbf, c, scratch, store, iteration == 0, omega.next(iteration), dt);
        report = lambdas(threads, params, c, scratch, store, iteration + 1 == rounds, pbf.vorticity > 0.0);
        if let Some(w) = coarse.filter(|_| iteration == 0) {
            // After the first round, whose corrections are the substep's fresh local ones; the
            // density pass after it gives the next round λs for where the water now is.
            let cap = pbf.max_correction.max(0.0) * c.kernels.h;
            let (h, rho0, weight) = (c.kernels.h, params.rest_density, pbf.coarse.min(1.0));
            let reach = scratch.coarse.correct(threads, store, w, h, c.volume, rho0, weight, cap);
            // The water it missed (walls cross its cells, or no surface) needs the rounds.
            let more = pbf.unreached_iterations.saturating_sub(rounds) as f32 * (1.0 - reach).clamp(0.0, 1.0);
            rounds += more.round() as u32;
            report = lambdas(threads, params, c, scratch, store, iteration + 1 == rounds, pbf.vorticity > 0.0);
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

/// Position corrections from the λs (Jacobi: all computed, then all applied), adding their
/// virial to the substep's on the way. With `omega` ≠ 1 the Jacobi result x̂ is extrapolated
/// from the position before the last iteration, x ← x_last + ω (x̂ − x_last) (Chebyshev).
///
/// s_corr is not a constraint but a fixed repulsion, so it is applied in the first iteration
/// only: applied in every one, each iteration would push again and add energy.
#[allow(clippy::too_many_arguments)]
fn corrections(
    threads: Threads,
    pbf: &PbfParams,
    c: &Consts,
    scratch: &mut PbfScratch,
    store: &mut ParticleStore,
    with_scorr: bool,
    omega: f32,
    dt: f32,
) {
    let ParticleStore { pos, pressure, prev, vel, .. } = store;
    let (lambda, prev, vel) = (&pressure[..], &prev[..], &vel[..]);
    let cap = pbf.max_correction.max(0.0) * c.kernels.h;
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
        threads,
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

/// The substep PBF may take: at most `max_dt`, and a particle moving at `max_speed` crosses at
/// most `cfl` h, but never below `max_dt` / [`MIN_DT_FRACTION`]. Never zero, NaN or infinite.
///
/// The floor matters: speeds are measured from position changes, so at tiny steps the
/// rounding of resting positions reads as speed, which shortened the step further, and a tank
/// of water spiralled down to steps of 1e-14 s (then 0/0) without it.
pub fn stable_substep(params: &SphParams, pbf: &PbfParams, max_speed: f32) -> f32 {
    let (max_dt, cfl) = (pbf.max_dt_or_default(), pbf.cfl_or_default());
    let dt = if max_speed.is_finite() && max_speed > 0.0 { max_dt.min(cfl * params.h / max_speed) } else { max_dt };
    dt.max(max_dt / MIN_DT_FRACTION)
}

/// The shortest substep the CFL bound may ask for, as a fraction of `max_dt`; the governor may
/// halve below it at most [`MAX_HALVINGS`] times.
pub const MIN_DT_FRACTION: f32 = 64.0;

#[cfg(test)]
mod tests {
    use super::{CHEBYSHEV_DELAY, Chebyshev, Consts, MAX_CHEBYSHEV, PbfParams};
    use crate::sim::catalog::{POUR_PARTICLES, builtin, pour_scene};
    use crate::sim::maze::{Maze, MazeSettings};
    use crate::sim::physics::{Preset, SolverKind};
    use crate::sim::simulation::Simulation;

    #[test]
    fn water_the_coarse_correction_cannot_reach_gets_the_unreached_iterations() {
        // The pour scene's channels are narrower than the coarse cells, so walls cross nearly
        // all of them: with 2 iterations alone `open` leaves the poured water compressed.
        // Mean compression over 3–5 s (measured: 5.9 % with 2 iterations, 0.07 % with up to 7).
        let compression = |unreached: u32| {
            let mut scene = pour_scene(&Maze::generate(&MazeSettings::default()), POUR_PARTICLES);
            Preset::Open.apply(&mut scene.physics);
            scene.physics.unreached_iterations = unreached;
            let mut sim = Simulation::from_scene(&scene);
            let mut sum = 0.0;
            for frame in 0..300 {
                sim.step(1.0 / 60.0);
                if frame >= 180 {
                    sum += sim.fluid.stats().mean_density_error / 120.0;
                }
            }
            sum
        };
        let (without, with) = (compression(0), compression(7));
        println!("pour scene under open: {without} with 2 iterations, {with} with up to 7");
        assert!(without > 0.02 && with < 0.005, "{without} and {with}");
    }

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

    /// A 1500-particle tank at rest after 3 s with `iterations`, XSPH `xsph` and Chebyshev
    /// `rho`: its mean compression and RMS speed.
    fn tank(iterations: u32, xsph: f32, rho: f32) -> (f32, f64) {
        let mut scene = builtin("hydrostatic").unwrap();
        scene.set_particle_count(1500).unwrap();
        let p = &mut scene.physics;
        (p.solver, p.iterations, p.xsph, p.chebyshev) = (SolverKind::Pbf, iterations, xsph, rho);
        let mut sim = Simulation::from_scene(&scene).fluid;
        for _ in 0..180 {
            sim.step(1.0 / 60.0);
        }
        let s = sim.stats();
        assert_eq!(s.escaped + s.nonfinite, 0, "ρ {rho}, {iterations} iterations, XSPH {xsph}");
        let mass = f64::from(sim.solver.params().mass);
        (s.mean_density_error, (2.0 * s.kinetic_energy / (mass * s.particles as f64)).sqrt())
    }

    #[test]
    fn chebyshev_holds_a_tank_closer_to_rest_density_at_the_same_cost() {
        let (plain, _) = tank(7, 0.3, 0.0);
        let (fast, v_rms) = tank(7, 0.3, 0.9);
        // At the top of its range, with many iterations and no XSPH to damp what it overshoots,
        // the water stirs (plain Jacobi at 2 iterations and no XSPH reaches 2.9 m/s RMS) but
        // stays finite and in the tank.
        let (_, stirred) = tank(100, 0.0, MAX_CHEBYSHEV);
        println!(
            "7 iterations: compression {plain:.4} plain, {fast:.4} at ρ 0.9 ({v_rms:.3} m/s RMS); \
             ρ {MAX_CHEBYSHEV} at 100 and no XSPH: {stirred:.3} m/s RMS"
        );
        assert!(fast < 0.8 * plain, "compression {fast} with Chebyshev, {plain} without");
        assert!(v_rms < 0.1, "RMS speed {v_rms} m/s");
        assert!(stirred < 1.0, "RMS speed {stirred} m/s at the top of the range");
    }

    #[test]
    fn the_lattice_recovers_most_of_a_gradient_at_any_smoothing_ratio() {
        // The continuum recovers all of it (M̄ = 1); the lattice sum falls short, by a margin
        // that shrinks as the kernel covers more neighbours. Λ → p divides by it.
        let mut physics = builtin("hydrostatic").unwrap().physics;
        let mut last = 0.0;
        for ratio in [1.5, 2.0, 3.0, 4.0] {
            physics.smoothing_ratio = ratio;
            let params = physics.sph_params();
            let m = Consts::new(&params, &PbfParams::default()).moment;
            assert!((0.6..=1.05).contains(&m), "ratio {ratio}: M̄ = {m}");
            assert!(m >= last - 0.02, "ratio {ratio}: M̄ = {m} after {last}");
            last = m;
        }
    }

    #[test]
    fn a_tank_at_rest_stays_calm_at_high_resolution() {
        // A correction cap that does not shrink with the step turns governor halvings into
        // speed: a tank at rest then reaches several m/s at this resolution.
        let mut scene = builtin("hydrostatic").unwrap();
        scene.set_particle_count(6000).unwrap();
        scene.physics.solver = SolverKind::Pbf;
        let mut sim = Simulation::from_scene(&scene).fluid;
        for _ in 0..60 {
            sim.step(1.0 / 60.0);
        }
        // The fastest splash is chaotic (summation order alone moves it by a m/s or so): the
        // bound is for a blow-up, not for the splash.
        let fastest = sim.store.vel.iter().map(|v| v.length()).fold(0.0, f32::max);
        assert!(fastest < 3.5, "fastest particle {fastest} m/s in a tank at rest");
    }

    #[test]
    fn densities_stay_positive_and_finite_without_iterations() {
        let mut scene = builtin("dam-break").unwrap();
        scene.set_particle_count(300).unwrap();
        scene.physics.solver = SolverKind::Pbf;
        scene.physics.iterations = 0;
        let mut sim = Simulation::from_scene(&scene).fluid;
        for frame in 0..30 {
            sim.step(1.0 / 60.0);
            let s = &sim.store;
            assert!(
                s.density.iter().all(|&d| d > 0.0 && d.is_finite()),
                "frame {frame}: {:?} halvings {} n {}",
                &s.density[..5],
                sim.counters.halvings,
                s.len()
            );
            assert!(s.vel.iter().all(|v| v.is_finite()), "frame {frame}");
        }
    }
}
