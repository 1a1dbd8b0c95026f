//! PBF's neighbour pairs: the store sorted by the predicted positions' cells, per-chunk pair
//! lists padded to whole lanes, and the density sums over them four pairs at a time (glam's
//! `Vec4`, one SSE register).

use super::Consts;
use super::PbfReport;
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
    /// The search's copy of the last cell's candidates.
    pub(super) candidates: Candidates,
}

/// The particles of one cell's 3×3 neighbourhood, copied out once for every particle of the
/// cell (sorted by cell, they come in runs) as whole lanes of x and y: the search then reads
/// plain vectors instead of gathering four positions per lane group.
#[derive(Clone, Debug, Default)]
pub(super) struct Candidates {
    /// The cell the copy is of.
    pub(super) cell: Option<(usize, usize)>,
    /// Slots, increasing (the grid's rows come in order), padded to whole lanes (the
    /// padding's x is infinite, so never within h).
    pub(super) slot: Vec<u32>,
    /// Candidates without the padding.
    pub(super) real: usize,
    /// x of each candidate (m).
    pub(super) x: Vec<f32>,
    /// y of each candidate (m).
    pub(super) y: Vec<f32>,
}

/// The lane factors of a particle's last group when it has `k` real pairs, by k mod 4 (0: the
/// last group is full).
const REAL_LANES: [Vec4; 4] =
    [Vec4::ONE, Vec4::new(1.0, 0.0, 0.0, 0.0), Vec4::new(1.0, 1.0, 0.0, 0.0), Vec4::new(1.0, 1.0, 1.0, 0.0)];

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
    /// Copies out the neighbourhood of the cell holding `xi`, unless it is the one held.
    #[inline(always)]
    pub(super) fn fill(&mut self, grid: &SpatialHash, xi: Vec2, pos: &[Vec2]) {
        let cell = grid.cell_coords(xi);
        if self.cell == Some(cell) {
            return;
        }
        self.cell = Some(cell);
        self.slot.clear();
        self.x.clear();
        self.y.clear();
        for range in grid.neighbor_ranges(xi) {
            // Whole runs at once: a push per candidate and array cost a capacity check each.
            self.slot.extend(range.clone().map(|s| s as u32));
            self.x.extend(pos[range.clone()].iter().map(|p| p.x));
            self.y.extend(pos[range].iter().map(|p| p.y));
        }
        self.real = self.slot.len();
        let lanes = self.real.next_multiple_of(4);
        self.slot.resize(lanes, 0);
        self.x.resize(lanes, f32::INFINITY);
        self.y.resize(lanes, 0.0);
    }

    /// Appends to `list` the candidates within `h2` of slot `i` at `xi`, `i` itself left out.
    #[inline(always)]
    pub(super) fn scan(&self, xi: Vec2, i: usize, h2: f32, list: &mut Vec<u32>) {
        let (px, py, h2) = (Vec4::splat(xi.x), Vec4::splat(xi.y), Vec4::splat(h2));
        // Where `i` itself sits, to leave it out (usize::MAX: not a candidate).
        let own = self.slot[..self.real].binary_search(&(i as u32)).unwrap_or(usize::MAX);
        // Room for every candidate up front, cut back to the hits at the end: extending the
        // list by each group's hits checked its capacity every time.
        let mut len = list.len();
        list.resize(len + self.slot.len(), 0);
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
        list.truncate(len);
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

    /// Caches the kernel terms of the chunk's `n`-th particle (slot `i`) with its neighbours at
    /// `pos`, and returns its density sums. W is cached only when `W` and the lever only when
    /// `LEVER`: between iterations nothing reads W, and after the last nothing reads the lever.
    /// Without `GRAD` only W and the density are computed (no square root or division): after
    /// the last iteration only vorticity reads the gradients, and the λ nothing reads.
    #[inline(always)]
    pub(super) fn evaluate<const W: bool, const LEVER: bool, const GRAD: bool>(
        &mut self,
        c: &Consts,
        n: usize,
        i: usize,
        pos: &[Vec2],
    ) -> DensitySums {
        let xi = pos[i];
        let mut sums = DensitySums::default();
        let range = self.pairs(n);
        // Groups before `full` are all real pairs; the last one may end in padding.
        let real = self.start[n + 1] as usize - range.start;
        let (full, tail) = (real / 4, REAL_LANES[real % 4]);
        // Whole lane groups of each array, zipped, so no group needs a bounds check.
        let groups = self.list[range.clone()].chunks_exact(4).zip(self.gx[range.clone()].chunks_exact_mut(4));
        let groups = groups.zip(self.gy[range.clone()].chunks_exact_mut(4));
        let groups = groups.zip(self.w[range.clone()].chunks_exact_mut(4).zip(self.rg[range].chunks_exact_mut(4)));
        for (k, (((js, gx), gy), (w, rg))) in groups.enumerate() {
            let js = [js[0] as usize, js[1] as usize, js[2] as usize, js[3] as usize];
            let (dx, dy) = offsets(xi, pos, js);
            // Padding is only ever the tail of the last group, so its count comes from `real`
            // with no compare per lane.
            let lanes = if k < full { Vec4::ONE } else { tail };
            if !GRAD {
                let w_ij = PairTerms::poly6(c, dx * dx + dy * dy, lanes);
                if W {
                    w_ij.write_to_slice(w);
                }
                sums.w += w_ij;
                continue;
            }
            let terms = PairTerms::new(c, i, js, lanes, dx, dy);
            terms.gx.write_to_slice(gx);
            terms.gy.write_to_slice(gy);
            if W {
                terms.w.write_to_slice(w);
            }
            if LEVER {
                (dx * terms.gx + dy * terms.gy).write_to_slice(rg);
            }
            sums.add(&terms);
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
        |blk, n, i, pos| {
            let xi = pos[i];
            blk.boundary.push(walls.map_or_else(BoundaryTerms::default, |w| w.boundary_terms(xi, &c.kernels)));
            blk.candidates.fill(grid, xi, pos);
            blk.candidates.scan(xi, i, c.kernels.h2, &mut blk.list);
            // The kernel terms in a second, dense sweep: in the search a third of the lanes would
            // be outside h, and each pair three pushes.
            let real = blk.list.len();
            let pairs = real.next_multiple_of(4);
            blk.list.resize(pairs, i as u32);
            blk.start.push(real as u32);
            // The pair caches only ever grow: every pass writes a pair's terms before any reads
            // them, so what lies past this substep's pairs is never read, and zeroing it anew
            // each substep was 1.5 % of a run.
            if blk.gx.len() < pairs {
                for v in [&mut blk.gx, &mut blk.gy, &mut blk.w, &mut blk.rg] {
                    v.resize(pairs, 0.0);
                }
            }
            blk.evaluate::<true, true, true>(c, n, i, pos)
        },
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
        (false, _) => evaluate_all::<false, true, true>(threads, params, c, blocks, store),
        (true, true) => evaluate_all::<true, false, true>(threads, params, c, blocks, store),
        (true, false) => evaluate_all::<true, false, false>(threads, params, c, blocks, store),
    }
}

/// [`PairBlock::evaluate`] over every particle's pairs, through [`density_pass`]. The closure is
/// `#[inline(always)]`, so the pair loop is built into the pass's AVX path.
fn evaluate_all<const W: bool, const LEVER: bool, const GRAD: bool>(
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
        |blk, n, i, pos| blk.evaluate::<W, LEVER, GRAD>(c, n, i, pos),
    )
}

/// Runs `pairs` (block, index in the block, slot, positions → the particle's sums) for every
/// particle, a block per task, and stores each particle's density and λ; returns the
/// compressions. Each block runs through [`vex!`], so `pairs` should inline into it.
pub(super) fn density_pass(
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
        vex!({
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

#[cfg(test)]
mod tests {
    use super::super::{Consts, PbfParams};
    use super::*;
    use crate::sim::catalog::builtin;
    use crate::sim::geom::Aabb;
    use crate::sim::physics::Physics;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn the_search_finds_exactly_the_pairs_within_h_and_their_density() {
        // A uniform cloud, a clump, coincident twins and a point outside the grid: the lane
        // packing, the padding and leaving each particle out of its own list are checked
        // against brute force, and the density against a plain sum.
        let physics = Physics { spacing: 0.02, ..builtin("dam-break").unwrap().physics };
        let params = physics.sph_params();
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
}
