//! PBF's neighbour pairs: the store sorted by the predicted positions' cells, per-chunk pair
//! lists padded to whole lanes, each pair's kernel terms computed over a chunk's whole list, and
//! the density sums over them four pairs at a time (glam's `Vec4`, one SSE register). Where the
//! CPU has AVX-512, the search and the kernel terms run sixteen pairs at a time
//! ([`avx512`]); the results are the same bits as the four-lane path's, which the browser runs.

use super::Consts;
use super::PbfReport;
use super::coarse::CoarseGrid;
use crate::sim::fluid::grid::SpatialHash;
use crate::sim::fluid::kernels::COINCIDENT_FRACTION;
use crate::sim::fluid::particles::{ParticleStore, permute};
use crate::sim::fluid::threads::{CHUNK, Threads, vex};
use crate::sim::fluid::wcsph::SphParams;
use crate::sim::walls::{BoundaryTerms, WallSet};
use glam::{Mat4, Vec2, Vec4};
use rayon::prelude::*;
use std::ops::Range;

/// One chunk's neighbour pairs. Every pass runs a chunk of [`CHUNK`] particles per task, so
/// each chunk keeps its own arrays, and the search fills them in parallel with no gather after.
/// The per-pair caches (`gx`, `gy`, `w`, `rg`) only grow: past this substep's pairs they hold
/// stale terms, which nothing reads.
#[derive(Clone, Debug, Default)]
pub(super) struct PairBlock {
    /// Neighbour slots within h at the predicted positions, the particle itself left out and
    /// standing in as padding to a multiple of four, so every pass reads whole lanes.
    pub(super) list: Vec<u32>,
    /// Where the chunk's n-th particle's real pairs end is `start[n + 1]`; they begin at
    /// `start[n]` rounded up to a whole group of four, and padding fills out their last group
    /// ([`PairBlock::pairs`]).
    pub(super) start: Vec<u32>,
    /// Per pair: (m/ρ₀) ∂W_ij/∂x (spiky) from the last density pass that computed gradients
    /// (after the last iteration, only vorticity needs them); 0 for padding.
    pub(super) gx: Vec<f32>,
    /// Per pair: (m/ρ₀) ∂W_ij/∂y, likewise.
    pub(super) gy: Vec<f32>,
    /// Per pair: W_ij (poly6) from the search, for s_corr, then from the last iteration's
    /// density pass, for XSPH; 0 for padding.
    pub(super) w: Vec<f32>,
    /// Per pair: (x_i − x_j)·(m/ρ₀)∇W_ij from the last density pass before a correction pass,
    /// the pair's lever in the virial pressure; 0 for padding.
    pub(super) rg: Vec<f32>,
    /// Per particle: the walls' terms at the predicted position.
    pub(super) boundary: Vec<BoundaryTerms>,
    /// Per pair: the slot whose list the pair is in, padding included, so the kernel terms can
    /// run over the chunk's whole list rather than one particle's three or four lane groups.
    pub(super) owner: Vec<u32>,
    /// The search's copy of the last cell's candidates.
    pub(super) candidates: Candidates,
}

/// The particles of one cell's 3×3 neighbourhood, found once for every particle of the cell
/// (sorted by cell, they come in runs): the slot runs, one per grid row, which the sixteen-lane
/// scan reads in place, and for the four-lane scan a copy of them as whole lanes of x and y, so
/// it reads plain vectors instead of gathering four positions per lane group.
#[derive(Clone, Debug, Default)]
pub(super) struct Candidates {
    /// The cell the runs are of.
    pub(super) cell: Option<(usize, usize)>,
    /// The neighbourhood's slot runs, in order: the grid's rows, each a run of consecutive
    /// slots.
    pub(super) runs: Vec<Range<usize>>,
    /// The copy's slots, increasing, padded to whole groups of four, the four-lane scan's (the
    /// padding's x is infinite, so never within h).
    pub(super) slot: Vec<u32>,
    /// Candidates in the copy without the padding.
    pub(super) real: usize,
    /// The copy's index of slot 0's place in the run holding the cell: a particle of the cell
    /// in slot `i` is candidate `i + own_base` (wrapping), since the cell's slots are
    /// consecutive within one run.
    pub(super) own_base: usize,
    /// x of each candidate in the copy (m).
    pub(super) x: Vec<f32>,
    /// y of each candidate in the copy (m).
    pub(super) y: Vec<f32>,
}

/// The lane groups a chunk's flat pair list is padded to: AVX-512's sixteen, which the
/// four-lane path's groups divide.
const FLAT_LANES: usize = 16;

/// For each 4-lane mask, its set lanes in order (then zeros): packs a lane group's hits with
/// no branch on which lanes hit, which the search mispredicted once a group.
pub(super) const PACK: [[u8; 4]; 16] = {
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
    /// Finds the neighbourhood of the cell holding `xi`, the position of slot `i`, unless it
    /// is the one held, and copies it out for the four-lane scan where that is the one to run.
    #[inline(always)]
    pub(super) fn fill(&mut self, grid: &SpatialHash, xi: Vec2, i: usize, pos: &[Vec2]) {
        let cell = grid.cell_coords(xi);
        if self.cell == Some(cell) {
            return;
        }
        self.cell = Some(cell);
        self.runs.clear();
        self.runs.extend(grid.neighbor_ranges(xi));
        // The sixteen-lane scan reads the runs in place, and copying them cost it more than its
        // own tests (`docs/measurements.md`, 2026-12-24, later).
        #[cfg(target_arch = "x86_64")]
        if avx512::available() {
            return;
        }
        self.copy(i, pos);
    }

    /// Copies the runs' slots and positions out as whole lanes, for the four-lane scan.
    #[inline(always)]
    fn copy(&mut self, i: usize, pos: &[Vec2]) {
        self.slot.clear();
        self.x.clear();
        self.y.clear();
        for range in &self.runs {
            if range.contains(&i) {
                self.own_base = self.slot.len().wrapping_sub(range.start);
            }
            // Whole runs at once: a push per candidate and array cost a capacity check each.
            self.slot.extend(range.clone().map(|s| s as u32));
            self.x.extend(pos[range.clone()].iter().map(|p| p.x));
            self.y.extend(pos[range.clone()].iter().map(|p| p.y));
        }
        self.real = self.slot.len();
        let lanes = self.real.next_multiple_of(4);
        self.slot.resize(lanes, 0);
        self.x.resize(lanes, f32::INFINITY);
        self.y.resize(lanes, 0.0);
    }

    /// Where slot `i` sits in the copy (usize::MAX: not a candidate). Sorted by the grid's
    /// cells, it is where `copy` found the cell's run; the search is the fallback for slots not
    /// in cell order.
    #[inline(always)]
    fn own(&self, i: usize) -> usize {
        let at = i.wrapping_add(self.own_base);
        if self.slot[..self.real].get(at) == Some(&(i as u32)) {
            at
        } else {
            self.slot[..self.real].binary_search(&(i as u32)).unwrap_or(usize::MAX)
        }
    }

    /// Appends to `list` the candidates within `h2` of slot `i` at `xi`, `i` itself left out;
    /// the sixteen-lane path appends `i` to `owner` for each of them on the way, which
    /// [`PairBlock::close_particle`] does otherwise.
    #[inline(always)]
    pub(super) fn scan(&self, xi: Vec2, i: usize, h2: f32, pos: &[Vec2], list: &mut Vec<u32>, owner: &mut Vec<u32>) {
        #[cfg(target_arch = "x86_64")]
        if avx512::available() {
            // SAFETY: the CPU has AVX-512F, checked just above.
            unsafe { avx512::scan(&self.runs, pos, xi, i, h2, list, owner) };
            return;
        }
        // The four-lane scan reads `fill`'s copy, and `close_particle` marks the owners.
        let _ = (pos, owner);
        // Room for every candidate up front, cut back to the hits at the end: extending the
        // list by each group's hits checked its capacity every time.
        let len = list.len();
        list.resize(len + self.slot.len(), 0);
        let len = self.scan_in_fours(xi, self.own(i), h2, list, len);
        list.truncate(len);
    }

    /// [`Candidates::scan`]'s sweep four candidates at a time: writes to `list`, from `len` on,
    /// the slots of the candidates within `h2` of `xi` but the one at index `own`, and returns
    /// the new length. `list` has room for every candidate past `len`.
    #[inline(always)]
    fn scan_in_fours(&self, xi: Vec2, own: usize, h2: f32, list: &mut [u32], mut len: usize) -> usize {
        let (px, py, h2) = (Vec4::splat(xi.x), Vec4::splat(xi.y), Vec4::splat(h2));
        let groups = self.x.chunks_exact(4).zip(self.y.chunks_exact(4)).zip(self.slot.chunks_exact(4));
        for (g, ((x, y), s)) in groups.enumerate() {
            let dx = px - Vec4::from_slice(x);
            let dy = py - Vec4::from_slice(y);
            let mut inside = (dx * dx + dy * dy).cmplt(h2).bitmask() as usize;
            if own >> 2 == g {
                inside &= !(1 << (own & 3));
            }
            // Spelled out: `array::map` here was not always inlined, and then cost a third of
            // the scan.
            let l = PACK[inside];
            let k = [s[l[0] as usize], s[l[1] as usize], s[l[2] as usize], s[l[3] as usize]];
            // The group's hits, then lanes past them that the next group overwrites (the list
            // has room for every candidate, so whole groups always fit).
            list[len..len + 4].copy_from_slice(&k);
            len += inside.count_ones() as usize;
        }
        len
    }
}

impl PairBlock {
    /// The pair range of the chunk's `n`-th particle, padding included.
    #[inline]
    pub(super) fn pairs(&self, n: usize) -> Range<usize> {
        // Rounded up to whole groups by bits: `next_multiple_of` cost a branch and a remainder.
        let group = |x: u32| ((x + 3) & !3) as usize;
        group(self.start[n])..group(self.start[n + 1])
    }

    /// The cached gradient of pair `p`.
    #[inline]
    pub(super) fn grad(&self, p: usize) -> Vec2 {
        Vec2::new(self.gx[p], self.gy[p])
    }

    /// Ends slot `i`'s pairs, the list's newest: records where they end, pads them with `i`
    /// itself to a whole lane group and marks them all owned by `i`.
    fn close_particle(&mut self, i: usize) {
        let found = self.list.len();
        let pairs = found.next_multiple_of(4);
        self.list.resize(pairs, i as u32);
        self.owner.resize(pairs, i as u32);
        self.start.push(found as u32);
    }

    /// Pads the chunk's list to whole groups of [`FLAT_LANES`] (pairs of the last slot with
    /// itself, which come out zero) and grows the caches to cover it.
    fn close_chunk(&mut self) {
        let last = self.owner.last().copied().unwrap_or(0);
        let len = self.list.len().next_multiple_of(FLAT_LANES);
        self.list.resize(len, last);
        self.owner.resize(len, last);
        // The pair caches only ever grow: every pass writes a pair's terms before any reads
        // them, so what lies past this substep's pairs is never read, and zeroing it anew
        // each substep was 1.5 % of a run.
        if self.gx.len() < len {
            for v in [&mut self.gx, &mut self.gy, &mut self.w, &mut self.rg] {
                v.resize(len, 0.0);
            }
        }
    }

    /// Caches every pair's kernel terms at `pos` over the chunk's whole list: W always, the
    /// gradient only when `GRAD` (after the last iteration only vorticity reads it) and the
    /// lever only when `LEVER` (after the last iteration nothing reads it).
    #[inline(always)]
    pub(super) fn terms<const LEVER: bool, const GRAD: bool>(&mut self, c: &Consts, pos: &[Vec2]) {
        #[cfg(target_arch = "x86_64")]
        if avx512::available() {
            // SAFETY: the CPU has AVX-512F, checked just above.
            return unsafe { avx512::terms::<LEVER, GRAD>(self, c, pos) };
        }
        self.terms_in_fours::<LEVER, GRAD>(c, pos);
    }

    /// [`PairBlock::terms`] four pairs at a time: every lane group belongs to one particle.
    #[inline(always)]
    fn terms_in_fours<const LEVER: bool, const GRAD: bool>(&mut self, c: &Consts, pos: &[Vec2]) {
        let len = self.list.len();
        let groups = self.list.chunks_exact(4).zip(self.owner.chunks_exact(4));
        let groups = groups.zip(self.gx[..len].chunks_exact_mut(4).zip(self.gy[..len].chunks_exact_mut(4)));
        let groups = groups.zip(self.w[..len].chunks_exact_mut(4).zip(self.rg[..len].chunks_exact_mut(4)));
        for (((js, owner), (gx, gy)), (w, rg)) in groups {
            let i = owner[0] as usize;
            let js = [js[0] as usize, js[1] as usize, js[2] as usize, js[3] as usize];
            let (dx, dy) = offsets(pos[i], pos, js);
            // Padding is the particle itself, which no real pair is.
            let real = |j: usize| if j == i { 0.0 } else { 1.0 };
            let lanes = Vec4::new(real(js[0]), real(js[1]), real(js[2]), real(js[3]));
            if !GRAD {
                PairTerms::poly6(c, dx * dx + dy * dy, lanes).write_to_slice(w);
                continue;
            }
            let terms = PairTerms::new(c, i, js, lanes, dx, dy);
            terms.gx.write_to_slice(gx);
            terms.gy.write_to_slice(gy);
            terms.w.write_to_slice(w);
            if LEVER {
                (dx * terms.gx + dy * terms.gy).write_to_slice(rg);
            }
        }
    }

    /// The density sums of the chunk's `n`-th particle from the cached terms (without `GRAD`,
    /// W's alone).
    #[inline(always)]
    pub(super) fn sums<const GRAD: bool>(&self, n: usize) -> DensitySums {
        let mut sums = DensitySums::default();
        let r = self.pairs(n);
        if !GRAD {
            for w in self.w[r].chunks_exact(4) {
                sums.w += Vec4::from_slice(w);
            }
            return sums;
        }
        let groups = self.w[r.clone()].chunks_exact(4).zip(self.gx[r.clone()].chunks_exact(4));
        for ((w, gx), gy) in groups.zip(self.gy[r].chunks_exact(4)) {
            sums.add(&PairTerms { gx: Vec4::from_slice(gx), gy: Vec4::from_slice(gy), w: Vec4::from_slice(w) });
        }
        sums
    }
}

/// Per-substep working memory of PBF, kept between substeps so nothing is reallocated.
#[derive(Clone, Debug, Default)]
pub struct PbfScratch {
    /// The pairs of particles `CHUNK b..CHUNK (b + 1)` are `blocks[b]`.
    pub(super) blocks: Vec<PairBlock>,
    /// Particles the blocks were built for.
    pub(super) particles: usize,
    /// Velocities before the prediction, for the governor to roll back to.
    pub(super) vel0: Vec<Vec2>,
    /// Per particle: the solve's state across this substep's iterations.
    pub(super) iterates: Vec<Iterate>,
    /// The cell sort of the predicted positions.
    pub(super) grid: SpatialHash,
    /// The coarse-grid correction's grid and buffers.
    pub(super) coarse: CoarseGrid,
}

/// One particle's state across a substep's iterations.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Iterate {
    /// Σ over the iterations of Σ_j c_ij (x_i − x_j)·(m/ρ₀)∇W_ij, c_ij the pair's correction
    /// coefficient (λ_i + λ_j, less s_corr) (m²): the virial of the forces the corrections
    /// applied, which [`super::solve`] turns into a pressure.
    pub(super) virial: f32,
    /// The position before the last iteration (m), which Chebyshev's step extrapolates from.
    pub(super) last_x: Vec2,
    /// The virial before the last iteration (m²), extrapolated alike.
    pub(super) last_virial: f32,
}

impl PbfScratch {
    /// The pair block of the chunk starting at particle `first`.
    #[inline]
    pub(super) fn block(&self, first: usize) -> &PairBlock {
        &self.blocks[first / CHUNK]
    }

    /// Sorts the store by the cells of its predicted positions, on a grid laid out as `layout`
    /// (the substep's). The predicted positions get their own sort: a particle can move more
    /// than a cell in a long step, and a search around where it was would miss neighbours,
    /// even itself. Sorted, a cell's neighbours are runs of consecutive slots, read four at a
    /// time with no index in between.
    pub(super) fn sort_predicted(&mut self, layout: &SpatialHash, store: &mut ParticleStore) {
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
pub(super) struct PairTerms {
    /// (m/ρ₀) ∂W/∂x (spiky).
    pub(super) gx: Vec4,
    /// (m/ρ₀) ∂W/∂y (spiky).
    pub(super) gy: Vec4,
    /// W (poly6).
    pub(super) w: Vec4,
}

impl PairTerms {
    /// The terms of particle `i` with the neighbours in slots `js` at offsets (`dx`, `dy`) =
    /// x_i − x_j, `lanes` 1 for real pairs and 0 for padding (`i` itself), whose terms come
    /// out zero.
    #[inline]
    pub(super) fn new(c: &Consts, i: usize, js: [usize; 4], lanes: Vec4, dx: Vec4, dy: Vec4) -> Self {
        let k = &c.kernels;
        let r2 = dx * dx + dy * dy;
        let len = r2.sqrt();
        let w = Self::poly6(c, r2, lanes);
        // Padding is also within the coincident distance, so its gradient is zero already.
        let near = len.cmple(Vec4::splat(COINCIDENT_FRACTION * k.h));
        let e = (Vec4::splat(k.h) - len).max(Vec4::ZERO);
        let f = Vec4::select(near, Vec4::ZERO, Vec4::splat(c.grad_factor) * e * e / len);
        let (mut gx, mut gy) = (dx * f, dy * f);
        let valid = lanes.cmpgt(Vec4::ZERO);
        if (near & valid).any() {
            for (l, &j) in js.iter().enumerate() {
                if near.test(l) && valid.test(l) {
                    let g = Self::coincident(c, i, j);
                    (gx[l], gy[l]) = (g.x, g.y);
                }
            }
        }
        Self { gx, gy, w }
    }

    /// (m/ρ₀)∇W_ij of slots `i` and `j` at the same place. Coincident particles have no
    /// direction: they are pushed apart along the spiky gradient's finite limit, oppositely
    /// for the two, as WCSPH does.
    pub(super) fn coincident(c: &Consts, i: usize, j: usize) -> Vec2 {
        c.kernels.spiky_grad_limit(if i < j { -Vec2::X } else { Vec2::X }) * c.volume
    }

    /// W (poly6) at squared distances `r2`, times `lanes`. Padding sits at r = 0, where W is
    /// largest: its lane factor 0 zeroes it (exactly; W is finite, and ×1 leaves the real
    /// lanes as they are).
    #[inline]
    pub(super) fn poly6(c: &Consts, r2: Vec4, lanes: Vec4) -> Vec4 {
        let d = (Vec4::splat(c.kernels.h2) - r2).max(Vec4::ZERO);
        Vec4::splat(c.kernels.poly6_factor()) * d * d * d * lanes
    }
}

/// One particle's density sums, four lanes wide.
#[derive(Default)]
pub(super) struct DensitySums {
    /// Σ W.
    pub(super) w: Vec4,
    /// Σ ∇_i C_i (x, y), without the walls.
    pub(super) own_x: Vec4,
    pub(super) own_y: Vec4,
    /// Σ |∇_j C_i|².
    pub(super) grad2: Vec4,
}

impl DensitySums {
    #[inline]
    pub(super) fn add(&mut self, t: &PairTerms) {
        self.w += t.w;
        self.own_x += t.gx;
        self.own_y += t.gy;
        self.grad2 += t.gx * t.gx + t.gy * t.gy;
    }

    /// (ρ, λ, compression) with the walls' terms `b`.
    pub(super) fn constraint(&self, params: &SphParams, c: &Consts, b: &BoundaryTerms) -> (f32, f32, f32) {
        let rho0 = params.rest_density;
        // The share grows toward a wall; `push` is its negative gradient.
        let [w, own_x, own_y, grad2] = lane_sums([self.w, self.own_x, self.own_y, self.grad2]).to_array();
        let rho = params.mass * (w + c.self_w) + rho0 * b.share;
        let own = Vec2::new(own_x, own_y) - b.push;
        let err = (rho / rho0 - 1.0).max(0.0);
        (rho, -err / (grad2 + own.length_squared() + c.epsilon), err)
    }
}

/// Each vector's lane sum, (x + y) + (z + w), lane k holding the k-th's. glam's `element_sum`
/// adds lanes in the order of the target's registers (SSE natively, scalar in the browser), so
/// it rounds differently across targets; this fixed order keeps the browser build
/// bit-identical to the native one. Four at once: a 4×4 transpose (eight shuffles) and three
/// adds, where four single sums took twelve shuffles and twelve adds.
#[inline]
pub(super) fn lane_sums(v: [Vec4; 4]) -> Vec4 {
    let t = Mat4::from_cols(v[0], v[1], v[2], v[3]).transpose();
    (t.x_axis + t.y_axis) + (t.z_axis + t.w_axis)
}

/// x_i − x_j for the four slots `js`, as x and y lanes.
#[inline]
pub(super) fn offsets(xi: Vec2, pos: &[Vec2], js: [usize; 4]) -> (Vec4, Vec4) {
    // Four plain loads: built through an array, the lanes went via the stack.
    let (a, b, c, d) = (pos[js[0]], pos[js[1]], pos[js[2]], pos[js[3]]);
    (Vec4::splat(xi.x) - Vec4::new(a.x, b.x, c.x, d.x), Vec4::splat(xi.y) - Vec4::new(a.y, b.y, c.y, d.y))
}

/// Finds every particle's neighbours at the predicted positions (the store sorted by
/// [`PbfScratch::sort_predicted`]) and, on the way, its density, constraint and λ.
pub(super) fn search(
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
        b.owner.clear();
        b.start.clear();
        b.start.push(0);
        b.boundary.clear();
        b.candidates.cell = None;
    }
    density_pass(
        threads,
        params,
        c,
        blocks,
        store,
        #[inline(always)]
        |blk, slots, pos| {
            for i in slots {
                let xi = pos[i];
                blk.boundary.push(walls.map_or_else(BoundaryTerms::default, |w| w.boundary_terms(xi, &c.kernels)));
                blk.candidates.fill(grid, xi, i, pos);
                blk.candidates.scan(xi, i, c.kernels.h2, pos, &mut blk.list, &mut blk.owner);
                blk.close_particle(i);
            }
            // The kernel terms in a second, dense sweep: in the search a third of the lanes
            // would be outside h, and each pair three pushes.
            blk.close_chunk();
            blk.terms::<true, true>(c, pos);
        },
        #[inline(always)]
        |blk, n| blk.sums::<true>(n),
    )
}

/// Density, constraint and λ of every particle over the pairs found by [`search`], caching
/// each pair's kernel terms for the next correction pass or, after the `last` iteration, for
/// XSPH and (with `gradients`) vorticity.
pub(super) fn lambdas(
    threads: Threads,
    params: &SphParams,
    c: &Consts,
    scratch: &mut PbfScratch,
    store: &mut ParticleStore,
    last: bool,
    gradients: bool,
) -> PbfReport {
    let blocks = &mut scratch.blocks;
    match (last, gradients) {
        (false, _) => evaluate_all::<true, true>(threads, params, c, blocks, store),
        (true, true) => evaluate_all::<false, true>(threads, params, c, blocks, store),
        (true, false) => evaluate_all::<false, false>(threads, params, c, blocks, store),
    }
}

/// [`PairBlock::terms`] and [`PairBlock::sums`] over every chunk, through [`density_pass`]. The
/// closures are `#[inline(always)]`, so the four-lane loops are built into the pass's AVX path.
fn evaluate_all<const LEVER: bool, const GRAD: bool>(
    threads: Threads,
    params: &SphParams,
    c: &Consts,
    blocks: &mut [PairBlock],
    store: &mut ParticleStore,
) -> PbfReport {
    density_pass(
        threads,
        params,
        c,
        blocks,
        store,
        #[inline(always)]
        |blk, _, pos| blk.terms::<LEVER, GRAD>(c, pos),
        #[inline(always)]
        |blk, n| blk.sums::<GRAD>(n),
    )
}

/// Runs `terms` (block, its slots, positions) on every block, a block per task, then `sums`
/// (block, index in the block → the particle's sums) for each of its particles, and stores each
/// particle's density and λ; returns the compressions. Each block runs through [`vex!`], so
/// both closures should inline into it.
pub(super) fn density_pass(
    threads: Threads,
    params: &SphParams,
    c: &Consts,
    blocks: &mut [PairBlock],
    store: &mut ParticleStore,
    terms: impl Fn(&mut PairBlock, Range<usize>, &[Vec2]) + Sync,
    sums: impl Fn(&PairBlock, usize) -> DensitySums + Sync,
) -> PbfReport {
    let ParticleStore { pos, density, pressure, .. } = store;
    let pos = &pos[..];
    type Task<'a> = (usize, (&'a mut PairBlock, (&'a mut [f32], &'a mut [f32])));
    let run = |(b, (blk, (density, lambda))): Task| -> (f64, f32) {
        vex!({
            let (mut sum, mut max) = (0.0f64, 0.0f32);
            terms(blk, b * CHUNK..b * CHUNK + density.len(), pos);
            for n in 0..density.len() {
                let (rho, l, err) = sums(blk, n).constraint(params, c, &blk.boundary[n]);
                density[n] = rho;
                lambda[n] = l;
                sum += f64::from(err);
                max = max.max(err);
            }
            (sum, max)
        })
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

/// The search's scan and the kernel terms sixteen lanes wide, for CPUs with AVX-512F. Every lane
/// does the four-lane path's IEEE operations in the same order, so the results are the same bits
/// (`the_sixteen_lane_path_gives_the_four_lane_bits`). Gathers were slower than plain loads on
/// the CPU measured, so each neighbour is loaded as one 64-bit (x, y) and the loads are split into
/// x and y lanes, and a group's owners, which come in runs, are permuted out of one load of
/// consecutive positions (`docs/measurements.md`, 2026-12-24).
#[cfg(target_arch = "x86_64")]
pub(super) mod avx512 {
    use super::{Consts, FLAT_LANES, PairBlock, PairTerms};
    use crate::sim::fluid::kernels::COINCIDENT_FRACTION;
    use glam::Vec2;
    use std::arch::x86_64::*;
    use std::ops::Range;

    /// Whether the CPU has what this module's functions are built for (checked once and cached
    /// by the standard library).
    #[inline(always)]
    pub(in crate::sim::fluid::pbf) fn available() -> bool {
        std::arch::is_x86_feature_detected!("avx512f")
    }

    /// The lanes [`scan`] may write past the list's end: whole groups of each run.
    fn room(runs: &[Range<usize>]) -> usize {
        runs.iter().map(|r| r.len().next_multiple_of(FLAT_LANES)).sum()
    }

    /// The x and y lanes of sixteen (x, y) pairs held as two registers of eight.
    #[inline]
    #[target_feature(enable = "avx512f")]
    fn split_xy(lo: __m512, hi: __m512) -> (__m512, __m512) {
        // Lane indices that take x (even) and y (odd) out of the two.
        let xs = _mm512_setr_epi32(0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22, 24, 26, 28, 30);
        let ys = _mm512_add_epi32(xs, _mm512_set1_epi32(1));
        (_mm512_permutex2var_ps(lo, xs, hi), _mm512_permutex2var_ps(lo, ys, hi))
    }

    /// [`Candidates::scan`]'s sweep over the runs in place, sixteen slots at a time (the
    /// four-lane scan's operations, in the same order, so the same pairs in the same order):
    /// appends to `list` the slots within `h2` of `xi` but `own`, and `own` to `owner` for each
    /// (the two are as long on entry). Written straight into spare capacity: zeroing the room
    /// first, to cut most of it off after, was a memset per particle.
    ///
    /// # Safety
    /// The CPU must have AVX-512F ([`available`]).
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn scan(
        runs: &[Range<usize>],
        pos: &[Vec2],
        xi: Vec2,
        own: usize,
        h2: f32,
        list: &mut Vec<u32>,
        owner: &mut Vec<u32>,
    ) {
        let mut len = list.len();
        assert!(owner.len() == len, "an owner for every pair");
        assert!(runs.iter().all(|r| r.end <= pos.len()) && pos.len() <= i32::MAX as usize, "runs within the store");
        let room = room(runs);
        list.reserve(room);
        owner.reserve(room);
        let (out, owners) = (list.as_mut_ptr(), owner.as_mut_ptr());
        let base = pos.as_ptr().cast::<f32>();
        let (px, py, h2) = (_mm512_set1_ps(xi.x), _mm512_set1_ps(xi.y), _mm512_set1_ps(h2));
        let iota = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
        let owns = _mm512_set1_epi32(own as i32);
        // The first `n` of 16 lanes.
        let first = |n: usize| if n >= 16 { u16::MAX } else { (1u16 << n) - 1 };
        for r in runs {
            for s in r.clone().step_by(FLAT_LANES) {
                let n = (r.end - s).min(FLAT_LANES);
                // SAFETY: a masked load reads only its set lanes, here the 2n floats of slots
                // s..s + n < `pos.len()` (asserted above), so the address past them is formed
                // with `wrapping_add` and never read. At most the groups so far hits come after
                // the entry length, so this group's 16 stores end within the room reserved.
                unsafe {
                    let lo = _mm512_maskz_loadu_ps(first(2 * n), base.wrapping_add(2 * s));
                    let hi = _mm512_maskz_loadu_ps(first((2 * n).saturating_sub(16)), base.wrapping_add(2 * s + 16));
                    let (xj, yj) = split_xy(lo, hi);
                    let (dx, dy) = (_mm512_sub_ps(px, xj), _mm512_sub_ps(py, yj));
                    let r2 = _mm512_add_ps(_mm512_mul_ps(dx, dx), _mm512_mul_ps(dy, dy));
                    let mut inside = _mm512_mask_cmplt_ps_mask(first(n), r2, h2);
                    if (s..s + n).contains(&own) {
                        inside &= !(1 << (own - s));
                    }
                    let slots = _mm512_add_epi32(_mm512_set1_epi32(s as i32), iota);
                    // The hits packed to the front, in order; the lanes past them are
                    // overwritten by the next group's or left past the length.
                    _mm512_storeu_si512(out.add(len).cast(), _mm512_maskz_compress_epi32(inside, slots));
                    _mm512_storeu_si512(owners.add(len).cast(), owns);
                    len += inside.count_ones() as usize;
                }
            }
        }
        // SAFETY: within the capacity reserved, and every element up to `len` was stored above
        // or was there on entry.
        unsafe {
            list.set_len(len);
            owner.set_len(len);
        }
    }

    /// [`PairBlock::terms`], sixteen pairs at a time.
    ///
    /// # Safety
    /// The CPU must have AVX-512F ([`available`]).
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn terms<const LEVER: bool, const GRAD: bool>(blk: &mut PairBlock, c: &Consts, pos: &[Vec2]) {
        let len = blk.list.len();
        assert!(len.is_multiple_of(FLAT_LANES) && blk.owner.len() == len, "whole groups of pairs, each with its owner");
        assert!(blk.gx.len() >= len && blk.gy.len() >= len && blk.w.len() >= len && blk.rg.len() >= len);
        assert!(pos.len() <= i32::MAX as usize);
        let k = &c.kernels;
        let base = pos.as_ptr().cast::<f32>();
        let (h, h2, poly6) = (_mm512_set1_ps(k.h), _mm512_set1_ps(k.h2), _mm512_set1_ps(k.poly6_factor()));
        let (grad, near_r) = (_mm512_set1_ps(c.grad_factor), _mm512_set1_ps(COINCIDENT_FRACTION * k.h));
        let (zero, one) = (_mm512_setzero_ps(), _mm512_set1_ps(1.0));
        let slots = _mm512_set1_epi32(pos.len() as i32);
        for p in (0..len).step_by(FLAT_LANES) {
            // SAFETY: p + 16 ≤ `len` ≤ every per-pair array's length (asserted above), and
            // every slot read from `pos` is checked below to be below its length before it is
            // read.
            unsafe {
                let js = _mm512_loadu_si512(blk.list.as_ptr().add(p).cast());
                let is = _mm512_loadu_si512(blk.owner.as_ptr().add(p).cast());
                let outside = _mm512_cmpge_epu32_mask(js, slots) | _mm512_cmpge_epu32_mask(is, slots);
                assert!(outside == 0, "a pair names a slot past the store");
                // Neighbours: each (x, y) as one 64-bit load, two to a 128-bit lane.
                let at =
                    |l: usize| base.add(2 * *blk.list.get_unchecked(p + l) as usize).cast::<i64>().read_unaligned();
                let two = |l: usize| _mm_insert_epi64::<1>(_mm_cvtsi64_si128(at(l)), at(l + 1));
                let eight = |l: usize| {
                    let v = _mm512_castsi128_si512(two(l));
                    let v = _mm512_inserti32x4::<1>(v, two(l + 2));
                    let v = _mm512_inserti32x4::<2>(v, two(l + 4));
                    _mm512_castsi512_ps(_mm512_inserti32x4::<3>(v, two(l + 6)))
                };
                let (xj, yj) = split_xy(eight(0), eight(8));
                // Owners: sixteen pairs belong to at most eight consecutive slots unless
                // particles have under two pairs each; then they are gathered.
                let first = *blk.owner.get_unchecked(p) as usize;
                let rel = _mm512_sub_epi32(is, _mm512_set1_epi32(first as i32));
                let (xi, yi) = if first + 8 <= pos.len() && _mm512_cmpgt_epu32_mask(rel, _mm512_set1_epi32(7)) == 0 {
                    let run = _mm512_loadu_ps(base.add(2 * first));
                    let ix = _mm512_slli_epi32::<1>(rel);
                    (
                        _mm512_permutexvar_ps(ix, run),
                        _mm512_permutexvar_ps(_mm512_add_epi32(ix, _mm512_set1_epi32(1)), run),
                    )
                } else {
                    (_mm512_i32gather_ps::<8>(is, base), _mm512_i32gather_ps::<8>(is, base.add(1)))
                };
                // Padding is the particle itself, which no real pair is.
                let real = _mm512_cmpneq_epi32_mask(js, is);
                let lanes = _mm512_maskz_mov_ps(real, one);
                let (dx, dy) = (_mm512_sub_ps(xi, xj), _mm512_sub_ps(yi, yj));
                // PairTerms::poly6 and PairTerms::new, operation for operation.
                let r2 = _mm512_add_ps(_mm512_mul_ps(dx, dx), _mm512_mul_ps(dy, dy));
                let d = _mm512_max_ps(_mm512_sub_ps(h2, r2), zero);
                let w = _mm512_mul_ps(_mm512_mul_ps(_mm512_mul_ps(_mm512_mul_ps(poly6, d), d), d), lanes);
                _mm512_storeu_ps(blk.w.as_mut_ptr().add(p), w);
                if !GRAD {
                    continue;
                }
                let r = _mm512_sqrt_ps(r2);
                let near = _mm512_cmple_ps_mask(r, near_r);
                let e = _mm512_max_ps(_mm512_sub_ps(h, r), zero);
                let f = _mm512_maskz_mov_ps(!near, _mm512_div_ps(_mm512_mul_ps(_mm512_mul_ps(grad, e), e), r));
                let (mut gx, mut gy) = (_mm512_mul_ps(dx, f), _mm512_mul_ps(dy, f));
                _mm512_storeu_ps(blk.gx.as_mut_ptr().add(p), gx);
                _mm512_storeu_ps(blk.gy.as_mut_ptr().add(p), gy);
                let coincident = near & real;
                if coincident != 0 {
                    for l in (0..FLAT_LANES).filter(|l| coincident & (1 << l) != 0) {
                        let (i, j) = (blk.owner[p + l] as usize, blk.list[p + l] as usize);
                        let g = PairTerms::coincident(c, i, j);
                        (blk.gx[p + l], blk.gy[p + l]) = (g.x, g.y);
                    }
                    (gx, gy) = (_mm512_loadu_ps(blk.gx.as_ptr().add(p)), _mm512_loadu_ps(blk.gy.as_ptr().add(p)));
                }
                if LEVER {
                    let lever = _mm512_add_ps(_mm512_mul_ps(dx, gx), _mm512_mul_ps(dy, gy));
                    _mm512_storeu_ps(blk.rg.as_mut_ptr().add(p), lever);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::{Consts, PbfParams};
    use super::*;
    use crate::sim::catalog::builtin;
    use crate::sim::geom::Aabb;
    use crate::sim::physics::Physics;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// A uniform cloud, a clump, coincident twins and a point outside the grid, searched.
    fn searched_cloud() -> (SphParams, Consts, PbfScratch, ParticleStore) {
        let physics = Physics { spacing: 0.02, ..builtin("dam-break").unwrap().physics };
        let params = physics.sph_params();
        let h = params.h;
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
        (params, c, scratch, store)
    }

    #[test]
    fn the_search_finds_exactly_the_pairs_within_h_and_their_density() {
        // The lane packing, the padding and leaving each particle out of its own list are
        // checked against brute force, and the density against a plain sum.
        let (params, c, scratch, store) = searched_cloud();
        let h2 = params.h * params.h;
        let pos = &store.pos;
        for i in 0..pos.len() {
            let blk = &scratch.blocks[i / CHUNK];
            let pairs = blk.pairs(i % CHUNK);
            assert_eq!(pairs.len() % 4, 0, "particle {i}: pairs come in whole lanes");
            let mut found = Vec::new();
            for p in pairs {
                let j = blk.list[p] as usize;
                if j == i {
                    assert_eq!(
                        (blk.w[p], blk.gx[p], blk.gy[p], blk.rg[p]),
                        (0.0, 0.0, 0.0, 0.0),
                        "padding of {i} adds nothing"
                    );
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

    /// The bits of a block's per-pair caches.
    fn cache_bits(blk: &PairBlock) -> Vec<[u32; 4]> {
        (0..blk.list.len()).map(|p| [blk.gx[p], blk.gy[p], blk.w[p], blk.rg[p]].map(f32::to_bits)).collect()
    }

    #[test]
    fn the_sixteen_lane_path_gives_the_four_lane_bits() {
        #[cfg(target_arch = "x86_64")]
        {
            if !avx512::available() {
                println!("this CPU has no AVX-512F: only the four-lane path runs here");
                return;
            }
            let (params, c, scratch, store) = searched_cloud();
            let pos = &store.pos;
            // Beside the cloud's blocks (coincident twins, padding), one made by hand whose
            // sixteen-pair groups span more than eight owners, so their positions are gathered.
            let mut rng = ChaCha8Rng::seed_from_u64(5);
            let mut sparse = PairBlock::default();
            for owner in [3, 20, 41, 60, 150, pos.len() - 1] {
                for _ in 0..3 {
                    sparse.list.push(rng.random_range(0..pos.len() as u32));
                }
                sparse.close_particle(owner);
            }
            sparse.close_chunk();
            type Fours = fn(&mut PairBlock, &Consts, &[Vec2]);
            type Sixteens = unsafe fn(&mut PairBlock, &Consts, &[Vec2]);
            let variants: [(&str, Fours, Sixteens); 3] = [
                ("with the lever", PairBlock::terms_in_fours::<true, true>, avx512::terms::<true, true>),
                ("gradients", PairBlock::terms_in_fours::<false, true>, avx512::terms::<false, true>),
                ("W alone", PairBlock::terms_in_fours::<false, false>, avx512::terms::<false, false>),
            ];
            for (b, blk) in scratch.blocks.iter().chain([&sparse]).enumerate() {
                for (what, fours, sixteens) in variants {
                    let (mut a, mut b16) = (blk.clone(), blk.clone());
                    fours(&mut a, &c, pos);
                    // SAFETY: the CPU has AVX-512F, checked above.
                    unsafe { sixteens(&mut b16, &c, pos) };
                    assert_eq!(cache_bits(&a), cache_bits(&b16), "block {b}, terms {what}");
                }
            }
            // The scan, particle by particle, from every cell's candidates.
            let mut grid = SpatialHash::new(Aabb { min: Vec2::ZERO, max: Vec2::ONE }, params.h);
            grid.build(pos);
            let mut candidates = Candidates::default();
            for (i, &xi) in pos.iter().enumerate() {
                candidates.fill(&grid, xi, i, pos);
                candidates.copy(i, pos);
                // Found from where the cell's run starts, not by the fallback's search.
                let own = candidates.own(i);
                assert_eq!(candidates.slot.get(i.wrapping_add(candidates.own_base)), Some(&(i as u32)), "particle {i}");
                let mut a = vec![7; candidates.slot.len() + 3];
                let na = candidates.scan_in_fours(xi, own, params.h * params.h, &mut a, 3);
                let (mut b, mut owners) = (vec![7; 3], vec![9; 3]);
                // SAFETY: the CPU has AVX-512F, checked above.
                unsafe { avx512::scan(&candidates.runs, pos, xi, i, params.h * params.h, &mut b, &mut owners) };
                assert_eq!(a[..na], b, "particle {i}");
                assert!(owners.len() == b.len() && owners[3..].iter().all(|&o| o == i as u32), "particle {i}");
            }
        }
    }
}
