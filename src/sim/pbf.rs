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
//! The λs summed over a substep's iterations, Λ, are kept as a pressure in pascals, so the
//! pressure view and the hydrostatic check read PBF as they read WCSPH. They are not used to
//! warm-start the next substep: Λ holds the correction of leftover compression as well as the
//! balance of gravity, and carried over it fed back like an integrator winding up (a tank at
//! rest splashed to 5 m/s; a third or half of it made the dam break's front faster).
//!
//! Slot use in [`ParticleStore`]: `prev` holds x, `pos` x*, `acc` scratch (for the sort by
//! x*, then the velocities XSPH and vorticity write), `density` ρ, `pressure` λ during the
//! solve and p after it, `inv_density` 1/ρ and `pressure_term` the vorticity ω.
//!
//! Speed: every pair pass runs four pairs at a time in glam's `Vec4` (one SSE register), over
//! pair lists padded to whole lanes and sorted with the store by x*; the search packs its hits
//! through a lane table; and the whole substep runs inside rayon's pool ([`Threads::run`]).
//! Together they took the 5k dam break from 1.6–2.2 s to 0.8–1.2 s of wall time to t = 3 s on
//! two cores.

use super::grid::SpatialHash;
use super::kernels::{COINCIDENT_FRACTION, Kernels};
use super::particles::{ParticleStore, permute};
use super::walls::{BoundaryTerms, WallSet};
use super::wcsph::{CHUNK, SphParams, Threads, for_chunks2, map_chunks};
use glam::{BVec4A, Vec2, Vec4};
use rayon::prelude::*;
use std::ops::Range;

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
    /// recovers (1; 1 in the continuum): converts Λ to pressure so that a tank at rest reads
    /// ρ₀ g d.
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

/// One chunk's neighbour pairs. Every pass runs a chunk of [`CHUNK`] particles per task, so
/// each chunk keeps its own arrays, and the search fills them in parallel with no gather after.
#[derive(Clone, Debug, Default)]
struct PairBlock {
    /// Neighbour slots within h at the predicted positions, the particle itself left out and
    /// standing in as padding to a multiple of four, so every pass reads whole lanes.
    list: Vec<u32>,
    /// The chunk's n-th particle has the pairs `start[n]..start[n + 1]`.
    start: Vec<u32>,
    /// Per pair: (m/ρ₀) ∂W_ij/∂x (spiky) from the last density pass; 0 for padding.
    gx: Vec<f32>,
    /// Per pair: (m/ρ₀) ∂W_ij/∂y, likewise.
    gy: Vec<f32>,
    /// Per pair: W_ij (poly6) from the last density pass; 0 for padding.
    w: Vec<f32>,
    /// Per particle: the walls' terms at the predicted position.
    boundary: Vec<BoundaryTerms>,
    /// The search's copy of the last cell's candidates.
    candidates: Candidates,
}

/// The particles of one cell's 3×3 neighbourhood, copied out once for every particle of the
/// cell (sorted by cell, they come in runs) as whole lanes of x and y: the search then reads
/// plain vectors instead of gathering four positions per lane group.
#[derive(Clone, Debug, Default)]
struct Candidates {
    /// The cell the copy is of.
    cell: Option<(usize, usize)>,
    /// Slots, increasing (the grid's rows come in order), padded to whole lanes (the
    /// padding's x is infinite, so never within h).
    slot: Vec<u32>,
    /// Candidates without the padding.
    real: usize,
    /// x of each candidate (m).
    x: Vec<f32>,
    /// y of each candidate (m).
    y: Vec<f32>,
}

/// For each 4-lane mask, its set lanes in order (then zeros): packs a lane group's hits with
/// no branch on which lanes hit, which the search mispredicted once a group.
const PACK: [[u8; 4]; 16] = {
    let mut table = [[0u8; 4]; 16];
    let mut mask = 0;
    while mask < 16 {
        let (mut lane, mut k) = (0, 0);
        while lane < 4 {
            if mask & (1 << lane) != 0 {
                table[mask][k] = lane as u8;
                k += 1;
            }
            lane += 1;
        }
        mask += 1;
    }
    table
};

impl Candidates {
    /// Copies out the neighbourhood of the cell holding `xi`, unless it is the one held.
    fn fill(&mut self, grid: &SpatialHash, xi: Vec2, pos: &[Vec2]) {
        let cell = grid.cell_coords(xi);
        if self.cell == Some(cell) {
            return;
        }
        self.cell = Some(cell);
        self.slot.clear();
        self.x.clear();
        self.y.clear();
        for range in grid.neighbor_ranges(xi) {
            for s in range {
                self.slot.push(s as u32);
                self.x.push(pos[s].x);
                self.y.push(pos[s].y);
            }
        }
        self.real = self.slot.len();
        let lanes = self.real.next_multiple_of(4);
        self.slot.resize(lanes, 0);
        self.x.resize(lanes, f32::INFINITY);
        self.y.resize(lanes, 0.0);
    }

    /// Appends to `list` the candidates within `h2` of slot `i` at `xi`, `i` itself left out.
    fn scan(&self, xi: Vec2, i: usize, h2: f32, list: &mut Vec<u32>) {
        let (px, py, h2) = (Vec4::splat(xi.x), Vec4::splat(xi.y), Vec4::splat(h2));
        // Where `i` itself sits, to leave it out (usize::MAX: not a candidate).
        let own = self.slot[..self.real].binary_search(&(i as u32)).unwrap_or(usize::MAX);
        list.reserve(self.slot.len());
        for g in (0..self.slot.len()).step_by(4) {
            let dx = px - Vec4::from_slice(&self.x[g..g + 4]);
            let dy = py - Vec4::from_slice(&self.y[g..g + 4]);
            let mut inside = (dx * dx + dy * dy).cmplt(h2).bitmask() as usize;
            if own & !3 == g {
                inside &= !(1 << (own & 3));
            }
            let k = PACK[inside].map(|l| self.slot[g + l as usize]);
            let len = list.len();
            list.extend_from_slice(&k);
            list.truncate(len + inside.count_ones() as usize);
        }
    }
}

impl PairBlock {
    /// The pair range of the chunk's `n`-th particle.
    #[inline]
    fn pairs(&self, n: usize) -> Range<usize> {
        self.start[n] as usize..self.start[n + 1] as usize
    }

    /// The four neighbour slots from pair `p` on.
    #[inline]
    fn slots(&self, p: usize) -> [usize; 4] {
        let l = &self.list[p..p + 4];
        [l[0] as usize, l[1] as usize, l[2] as usize, l[3] as usize]
    }

    /// The cached gradient of pair `p`.
    #[inline]
    fn grad(&self, p: usize) -> Vec2 {
        Vec2::new(self.gx[p], self.gy[p])
    }

    /// Caches the kernel terms of the chunk's `n`-th particle (slot `i`) with its neighbours at
    /// `pos`, and returns its density sums.
    #[inline]
    fn evaluate(&mut self, c: &Consts, n: usize, i: usize, pos: &[Vec2]) -> DensitySums {
        let xi = pos[i];
        let mut sums = DensitySums::default();
        for p in self.pairs(n).step_by(4) {
            let js = self.slots(p);
            let (dx, dy) = offsets(xi, pos, js);
            let terms = PairTerms::new(c, i, js, dx, dy);
            terms.gx.write_to_slice(&mut self.gx[p..p + 4]);
            terms.gy.write_to_slice(&mut self.gy[p..p + 4]);
            terms.w.write_to_slice(&mut self.w[p..p + 4]);
            sums.add(&terms);
        }
        sums
    }
}

/// Per-substep working memory of PBF, kept between substeps so nothing is reallocated.
#[derive(Clone, Debug, Default)]
pub struct PbfScratch {
    /// The pairs of particles `CHUNK b..CHUNK (b + 1)` are `blocks[b]`.
    blocks: Vec<PairBlock>,
    /// Particles the blocks were built for.
    particles: usize,
    /// Velocities before the prediction, for the governor to roll back to.
    vel0: Vec<Vec2>,
    /// Per particle: Λ, the λ accumulated over this substep's iterations (≤ 0).
    total: Vec<f32>,
    /// The cell sort of the predicted positions.
    grid: SpatialHash,
}

impl PbfScratch {
    /// The pair block of the chunk starting at particle `first`.
    #[inline]
    fn block(&self, first: usize) -> &PairBlock {
        &self.blocks[first / CHUNK]
    }

    /// Sorts the store by the cells of its predicted positions, on a grid laid out as `layout`
    /// (the substep's). The predicted positions get their own sort: a particle can move more
    /// than a cell in a long step, and a search around where it was would miss neighbours,
    /// even itself. Sorted, a cell's neighbours are runs of consecutive slots, read four at a
    /// time with no index in between.
    fn sort_predicted(&mut self, layout: &SpatialHash, store: &mut ParticleStore) {
        self.grid.copy_layout(layout);
        self.grid.build(&store.pos);
        let order = self.grid.order();
        let ParticleStore { pos, prev, vel, acc, .. } = store;
        for v in [pos, prev, vel, &mut self.vel0] {
            permute(v, acc, order);
        }
    }
}

/// Four pairs' kernel terms: glam's Vec4 is one SSE register, and the kernels' sqrt and
/// division chain bounded the density pass one pair at a time.
struct PairTerms {
    /// (m/ρ₀) ∂W/∂x (spiky).
    gx: Vec4,
    /// (m/ρ₀) ∂W/∂y (spiky).
    gy: Vec4,
    /// W (poly6).
    w: Vec4,
}

impl PairTerms {
    /// The terms of particle `i` with the neighbours in slots `js` at offsets (`dx`, `dy`) =
    /// x_i − x_j; lanes of `i` itself (padding) come out zero.
    #[inline]
    fn new(c: &Consts, i: usize, js: [usize; 4], dx: Vec4, dy: Vec4) -> Self {
        let k = &c.kernels;
        let valid = BVec4A::new(js[0] != i, js[1] != i, js[2] != i, js[3] != i);
        let r2 = dx * dx + dy * dy;
        let len = r2.sqrt();
        let d = (Vec4::splat(k.h2) - r2).max(Vec4::ZERO);
        let w = Vec4::select(valid, Vec4::splat(k.poly6_factor()) * d * d * d, Vec4::ZERO);
        let near = len.cmple(Vec4::splat(COINCIDENT_FRACTION * k.h));
        let e = (Vec4::splat(k.h) - len).max(Vec4::ZERO);
        let f = Vec4::select(near | !valid, Vec4::ZERO, Vec4::splat(c.grad_factor) * e * e / len);
        let (mut gx, mut gy) = (dx * f, dy * f);
        if (near & valid).any() {
            // Coincident particles have no direction: push them apart along the spiky
            // gradient's finite limit, oppositely for the two, as WCSPH does.
            for (l, &j) in js.iter().enumerate() {
                if near.test(l) && valid.test(l) {
                    let g = k.spiky_grad_limit(if i < j { -Vec2::X } else { Vec2::X }) * c.volume;
                    (gx[l], gy[l]) = (g.x, g.y);
                }
            }
        }
        Self { gx, gy, w }
    }
}

/// One particle's density sums, four lanes wide.
#[derive(Default)]
struct DensitySums {
    /// Σ W.
    w: Vec4,
    /// Σ ∇_i C_i (x, y), without the walls.
    own_x: Vec4,
    own_y: Vec4,
    /// Σ |∇_j C_i|².
    grad2: Vec4,
}

impl DensitySums {
    #[inline]
    fn add(&mut self, t: &PairTerms) {
        self.w += t.w;
        self.own_x += t.gx;
        self.own_y += t.gy;
        self.grad2 += t.gx * t.gx + t.gy * t.gy;
    }

    /// (ρ, λ, compression) with the walls' terms `b`.
    fn constraint(&self, params: &SphParams, c: &Consts, b: &BoundaryTerms) -> (f32, f32, f32) {
        let rho0 = params.rest_density;
        // The share grows toward a wall; `push` is its negative gradient.
        let rho = params.mass * (self.w.element_sum() + c.self_w) + rho0 * b.share;
        let own = Vec2::new(self.own_x.element_sum(), self.own_y.element_sum()) - b.push;
        let err = (rho / rho0 - 1.0).max(0.0);
        (rho, -err / (self.grad2.element_sum() + own.length_squared() + c.epsilon), err)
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
    // iterations, and both were most of the cost when recomputed every pass.
    scratch.sort_predicted(hash, store);
    let mut report = search(threads, params, c, walls, scratch, store);
    scratch.total.clear();
    scratch.total.resize(store.len(), 0.0);
    for iteration in 0..pbf.iterations {
        corrections(threads, pbf, c, scratch, store, iteration == 0, dt);
        report = lambdas(threads, params, c, scratch, store);
    }
    // Λ as a pressure: at rest the corrections cancel gravity's g Δt² a substep, M̄ ∇Λ = −g Δt²,
    // and ∇p = −ρ₀ g, so p = −ρ₀ M̄ Λ / Δt². That holds whether or not the iterations converge:
    // a steady compression needs no correction of its own.
    let to_pressure = if dt > 0.0 { -params.rest_density * c.moment / (dt * dt) } else { 0.0 };
    for (p, &total) in store.pressure.iter_mut().zip(&scratch.total) {
        *p = total * to_pressure;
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

/// x_i − x_j for the four slots `js`, as x and y lanes.
#[inline]
fn offsets(xi: Vec2, pos: &[Vec2], js: [usize; 4]) -> (Vec4, Vec4) {
    // Four plain loads: built through an array, the lanes went via the stack.
    let (a, b, c, d) = (pos[js[0]], pos[js[1]], pos[js[2]], pos[js[3]]);
    (Vec4::splat(xi.x) - Vec4::new(a.x, b.x, c.x, d.x), Vec4::splat(xi.y) - Vec4::new(a.y, b.y, c.y, d.y))
}

/// Finds every particle's neighbours at the predicted positions (the store sorted by
/// [`PbfScratch::sort_predicted`]) and, on the way, its density, constraint and λ.
fn search(
    threads: Threads,
    params: &SphParams,
    c: &Consts,
    walls: Option<&WallSet>,
    scratch: &mut PbfScratch,
    store: &mut ParticleStore,
) -> PbfReport {
    let PbfScratch { blocks, particles, grid, .. } = scratch;
    *particles = store.len();
    blocks.resize_with(store.len().div_ceil(CHUNK), PairBlock::default);
    for b in blocks.iter_mut() {
        b.list.clear();
        b.gx.clear();
        b.gy.clear();
        b.w.clear();
        b.start.clear();
        b.start.push(0);
        b.boundary.clear();
        b.candidates.cell = None;
    }
    density_pass(threads, params, c, blocks, store, |blk, n, i, pos| {
        let xi = pos[i];
        blk.boundary.push(walls.map_or_else(BoundaryTerms::default, |w| w.boundary_terms(xi, &c.kernels)));
        blk.candidates.fill(grid, xi, pos);
        blk.candidates.scan(xi, i, c.kernels.h2, &mut blk.list);
        // The kernel terms in a second, dense sweep: evaluated in the search, a third of the
        // lanes were outside h and each pair was three pushes.
        let pairs = blk.list.len().next_multiple_of(4);
        blk.list.resize(pairs, i as u32);
        blk.start.push(pairs as u32);
        blk.gx.resize(pairs, 0.0);
        blk.gy.resize(pairs, 0.0);
        blk.w.resize(pairs, 0.0);
        blk.evaluate(c, n, i, pos)
    })
}

/// Density, constraint and λ of every particle over the pairs found by [`search`], caching
/// each pair's kernel terms for the correction pass, XSPH and vorticity.
fn lambdas(
    threads: Threads,
    params: &SphParams,
    c: &Consts,
    scratch: &mut PbfScratch,
    store: &mut ParticleStore,
) -> PbfReport {
    density_pass(threads, params, c, &mut scratch.blocks, store, |blk, n, i, pos| blk.evaluate(c, n, i, pos))
}

/// Runs `pairs` (block, index in the block, slot, positions → the particle's sums) for every
/// particle, a block per task, and stores each particle's density and λ; returns the
/// compressions.
fn density_pass(
    threads: Threads,
    params: &SphParams,
    c: &Consts,
    blocks: &mut [PairBlock],
    store: &mut ParticleStore,
    pairs: impl Fn(&mut PairBlock, usize, usize, &[Vec2]) -> DensitySums + Sync,
) -> PbfReport {
    let ParticleStore { pos, density, pressure, .. } = store;
    let pos = &pos[..];
    type Task<'a> = (usize, (&'a mut PairBlock, (&'a mut [f32], &'a mut [f32])));
    let run = |(b, (blk, (density, lambda))): Task| -> (f64, f32) {
        let (mut sum, mut max) = (0.0f64, 0.0f32);
        for n in 0..density.len() {
            let i = b * CHUNK + n;
            let sums = pairs(blk, n, i, pos);
            let (rho, l, err) = sums.constraint(params, c, &blk.boundary[n]);
            density[n] = rho;
            lambda[n] = l;
            sum += f64::from(err);
            max = max.max(err);
        }
        (sum, max)
    };
    let parts: Vec<(f64, f32)> = match threads {
        Threads::Single => blocks
            .iter_mut()
            .zip(density.chunks_mut(CHUNK).zip(pressure.chunks_mut(CHUNK)))
            .enumerate()
            .map(run)
            .collect(),
        Threads::Rayon => blocks
            .par_iter_mut()
            .zip(density.par_chunks_mut(CHUNK).zip(pressure.par_chunks_mut(CHUNK)))
            .enumerate()
            .map(run)
            .collect(),
    };
    let mut report = PbfReport::default();
    let mut sum = 0.0;
    for (s, m) in parts {
        sum += s;
        report.max_error = report.max_error.max(m);
    }
    report.mean_error = (sum / pos.len().max(1) as f64) as f32;
    report
}

/// Position corrections from the λs (Jacobi: all computed, then all applied), adding each λ
/// to the substep's Λ on the way.
///
/// s_corr is not a constraint but a fixed repulsion, so it is applied in the first iteration
/// only: applied in every one, a hundred iterations pushed a hundred times and the dam break
/// gained 170× its energy.
fn corrections(
    threads: Threads,
    pbf: &PbfParams,
    c: &Consts,
    scratch: &mut PbfScratch,
    store: &mut ParticleStore,
    with_scorr: bool,
    dt: f32,
) {
    let ParticleStore { pos, pressure, prev, vel, .. } = store;
    let (lambda, prev, vel) = (&pressure[..], &prev[..], &vel[..]);
    let cap = pbf.max_correction.max(0.0) * c.kernels.h;
    // The corrections of all iterations together stay within a total cap of the predicted
    // position, so no number of iterations turns into unbounded speed: Jacobi moves each pair
    // by both λs, overshoots below ρ₀ where the one-sided constraint cannot pull back, and
    // without the cap 8 iterations gave 15 m/s in the dam break's first 0.3 s, 100 gave 214.
    // The cap shrinks with the step, so the speed corrections can add is the same at any step:
    // a governor halving must not turn the same correction into twice the speed.
    let total = TOTAL_CORRECTION * c.kernels.h * (dt / c.max_dt).min(1.0);
    // A correction reads only λs and the pair cache, never a position, so each particle moves
    // as soon as its correction is known and the Jacobi update stays all-at-once.
    let PbfScratch { blocks, total: lambda_sum, .. } = scratch;
    let blocks = &blocks[..];
    for_chunks2(threads, &mut pos[..], &mut lambda_sum[..], |first, out, lambda_sum| {
        let blk = &blocks[first / CHUNK];
        for (n, (x, sum)) in out.iter_mut().zip(lambda_sum.iter_mut()).enumerate() {
            let i = first + n;
            let li = lambda[i];
            *sum += li;
            let (mut dx, mut dy) = (Vec4::ZERO, Vec4::ZERO);
            for p in blk.pairs(n).step_by(4) {
                let js = blk.slots(p);
                let mut coef = Vec4::splat(li) + Vec4::new(lambda[js[0]], lambda[js[1]], lambda[js[2]], lambda[js[3]]);
                if with_scorr {
                    let ratio = Vec4::from_slice(&blk.w[p..p + 4]) * c.inv_wq;
                    let r4 = ratio * ratio;
                    coef -= r4 * r4 * c.scorr;
                }
                dx += Vec4::from_slice(&blk.gx[p..p + 4]) * coef;
                dy += Vec4::from_slice(&blk.gy[p..p + 4]) * coef;
            }
            let mut delta = Vec2::new(dx.element_sum(), dy.element_sum());
            // The wall's share of ∇C_i, through the particle's own λ (λ < 0: away).
            delta -= blk.boundary[n].push * li;
            let d = if delta.is_finite() { delta.clamp_length_max(cap) } else { Vec2::ZERO };
            let predicted = prev[i] + vel[i] * dt;
            *x = predicted + (*x + d - predicted).clamp_length_max(total);
        }
    });
}

/// Stage 3 for PBF: v = (x* − x)/Δt, then XSPH viscosity and vorticity confinement over the
/// solve's neighbour pairs. Returns the fastest particle's speed.
pub fn update_velocities(
    threads: Threads,
    params: &SphParams,
    pbf: &PbfParams,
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
        for_chunks2(threads, &mut vel[..], &mut inv_density[..], |first, v, inv| {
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
        // ω_i = Σ_j (m/ρ_j) (v_j − v_i) × ∇W_ij, a scalar in 2D (grad holds (m/ρ₀)∇W).
        map_chunks(threads, &mut pressure_term[..], |first, out| {
            let blk = s.block(first);
            for (n, w) in out.iter_mut().enumerate() {
                let i = first + n;
                let mut omega = 0.0;
                for p in blk.pairs(n) {
                    let j = blk.list[p] as usize;
                    omega += (vel_ro[j] - vel_ro[i]).perp_dot(blk.grad(p)) * (rho0 * inv[j]);
                }
                *w = omega;
            }
        });
        let omega = &pressure_term[..];
        let strength = pbf.vorticity;
        // The new velocities go to `acc`, which then trades places with `vel`.
        map_chunks(threads, &mut acc[..], |first, out| {
            let blk = s.block(first);
            for (n, v) in out.iter_mut().enumerate() {
                let i = first + n;
                let mut eta = Vec2::ZERO;
                for p in blk.pairs(n) {
                    let j = blk.list[p] as usize;
                    eta += blk.grad(p) * (omega[j].abs() * rho0 * inv[j]);
                }
                let n_hat = eta.normalize_or_zero();
                // N × ω ẑ in the plane.
                *v = vel_ro[i] + Vec2::new(n_hat.y, -n_hat.x) * (strength * omega[i] * dt);
            }
        });
        std::mem::swap(vel, acc);
    }
    if pbf.xsph > 0.0 {
        let c = pbf.xsph.clamp(0.0, 1.0);
        let wall_drag = pbf.wall_drag.clamp(0.0, 1.0);
        let ParticleStore { vel, inv_density, acc, .. } = store;
        let (vel_ro, inv) = (&vel[..], &inv_density[..]);
        map_chunks(threads, &mut acc[..], |first, out| {
            let blk = s.block(first);
            for (n, v) in out.iter_mut().enumerate() {
                let i = first + n;
                let mut sum = Vec2::ZERO;
                for p in blk.pairs(n) {
                    let j = blk.list[p] as usize;
                    sum += (vel_ro[j] - vel_ro[i]) * (blk.w[p] * m * inv[j]);
                }
                // The walls' kernel share counts as fluid at rest: a no-slip drag.
                sum -= vel_ro[i] * (blk.boundary[n].share * wall_drag);
                *v = vel_ro[i] + sum * c;
            }
        });
        std::mem::swap(vel, acc);
    }
    store.vel.iter().map(|v| v.length_squared()).fold(0.0, f32::max).sqrt()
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
    use super::{CHUNK, Consts, PbfParams, PbfScratch, Threads, search};
    use crate::sim::Simulation;
    use crate::sim::geom::Aabb;
    use crate::sim::grid::SpatialHash;
    use crate::sim::particles::ParticleStore;
    use crate::sim::scene::{Scene, SolverKind};
    use glam::Vec2;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn the_search_finds_exactly_the_pairs_within_h_and_their_density() {
        // A uniform cloud, a clump, coincident twins and a point outside the grid: the lane
        // packing, the padding and leaving each particle out of its own list are checked
        // against brute force, and the density against a plain sum.
        let params = Scene::load("dam-break").unwrap().solver.sph_params(0.02, Vec2::new(0.0, -9.81));
        let (h, h2) = (params.h, params.h * params.h);
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut store = ParticleStore::default();
        for _ in 0..1500 {
            store.push(Vec2::new(rng.random::<f32>(), rng.random::<f32>()), Vec2::ZERO);
        }
        for _ in 0..300 {
            store.push(Vec2::new(0.5, 0.5) + Vec2::new(rng.random::<f32>(), rng.random::<f32>()) * h, Vec2::ZERO);
        }
        for p in [Vec2::new(0.25, 0.75), Vec2::new(0.25, 0.75), Vec2::new(-3.0, 0.5)] {
            store.push(p, Vec2::ZERO);
        }
        let grid = SpatialHash::new(Aabb { min: Vec2::ZERO, max: Vec2::ONE }, h);
        let c = Consts::new(&params, &PbfParams::default());
        let mut scratch = PbfScratch { vel0: store.vel.clone(), ..Default::default() };
        scratch.sort_predicted(&grid, &mut store);
        search(Threads::Rayon, &params, &c, None, &mut scratch, &mut store);
        let pos = &store.pos;
        for i in 0..pos.len() {
            let blk = &scratch.blocks[i / CHUNK];
            let pairs = blk.pairs(i % CHUNK);
            assert_eq!(pairs.len() % 4, 0, "particle {i}: pairs come in whole lanes");
            let mut found = Vec::new();
            for p in pairs {
                let j = blk.list[p] as usize;
                if j == i {
                    assert_eq!((blk.w[p], blk.gx[p], blk.gy[p]), (0.0, 0.0, 0.0), "padding of {i} adds nothing");
                } else {
                    found.push(j);
                }
            }
            found.sort_unstable();
            let brute: Vec<usize> =
                (0..pos.len()).filter(|&j| j != i && (pos[i] - pos[j]).length_squared() < h2).collect();
            assert_eq!(found, brute, "particle {i} at {}", pos[i]);
            let sum: f32 = brute.iter().map(|&j| c.kernels.poly6((pos[i] - pos[j]).length_squared())).sum();
            let rho = params.mass * (c.kernels.poly6(0.0) + sum);
            assert!((store.density[i] - rho).abs() <= 1e-4 * rho, "particle {i}: ρ {} against {rho}", store.density[i]);
        }
    }

    #[test]
    fn the_lattice_recovers_most_of_a_gradient_at_any_smoothing_ratio() {
        // The continuum recovers all of it (M̄ = 1); the lattice sum falls short, by a margin
        // that shrinks as the kernel covers more neighbours. Λ → p divides by it.
        let mut solver = Scene::load("hydrostatic").unwrap().solver;
        let mut last = 0.0;
        for ratio in [1.5, 2.0, 3.0, 4.0] {
            solver.smoothing_ratio = ratio;
            let params = solver.sph_params(0.02, glam::Vec2::new(0.0, -9.81));
            let m = Consts::new(&params, &PbfParams::default()).moment;
            assert!((0.6..=1.05).contains(&m), "ratio {ratio}: M̄ = {m}");
            assert!(m >= last - 0.02, "ratio {ratio}: M̄ = {m} after {last}");
            last = m;
        }
    }

    #[test]
    fn a_tank_at_rest_stays_calm_at_high_resolution() {
        // Before the correction cap scaled with the step, governor halvings turned corrections
        // into speed: this tank reached 8 m/s at 6000 particles, 27 m/s at 24000.
        let mut scene = Scene::load("hydrostatic").unwrap();
        scene.set_particle_count(6000).unwrap();
        scene.solver.kind = SolverKind::Pbf;
        let mut sim = Simulation::from_scene(&scene);
        for _ in 0..60 {
            sim.step(1.0 / 60.0);
        }
        // The fastest splash is chaotic: builds that differ only in summation order gave
        // 1.1–2.5 m/s here; the bound is for the blow-up, not for the splash.
        let fastest = sim.store.vel.iter().map(|v| v.length()).fold(0.0, f32::max);
        assert!(fastest < 3.5, "fastest particle {fastest} m/s in a tank at rest");
    }

    #[test]
    fn densities_stay_positive_and_finite_without_iterations() {
        let mut scene = Scene::load("dam-break").unwrap();
        scene.set_particle_count(300).unwrap();
        scene.solver.kind = SolverKind::Pbf;
        scene.solver.iterations = 0;
        let mut sim = Simulation::from_scene(&scene);
        for frame in 0..30 {
            sim.step(1.0 / 60.0);
            let s = &sim.store;
            assert!(
                s.density.iter().all(|&d| d > 0.0 && d.is_finite()),
                "frame {frame}: {:?} halvings {} n {}",
                &s.density[..5],
                sim.halvings,
                s.len()
            );
            assert!(s.vel.iter().all(|v| v.is_finite()), "frame {frame}");
        }
    }
}
