//! PBF's neighbour pairs: the store sorted by the predicted positions' cells, per-chunk pair
//! lists padded to whole lane groups ([`block`]), found by a scan over each cell's candidates
//! ([`scan`]), each pair's kernel terms over a chunk's whole list and the density sums over them
//! four pairs at a time ([`lanes`]), and the density passes built on them ([`density`]). Where
//! the lanes handed in include AVX-512, the scan and the kernel terms run sixteen pairs at a time
//! ([`avx512`]); the results are the same bits as the four-lane path's, which the browser runs.
//! The choice is made once per pass ([`Wide`]).

pub mod block;
pub mod density;
pub mod lanes;
pub mod scan;

#[cfg(target_arch = "x86_64")]
pub mod avx512;

pub(crate) use block::PairBlock;
pub(crate) use density::{lambdas, search};
pub(crate) use lanes::lane_sums;

use super::coarse::CoarseGrid;
use super::consts::Consts;
use crate::sim::fluid::grid::SpatialHash;
use crate::sim::fluid::particles::{ParticleStore, permute};
use crate::sim::fluid::threads::CHUNK;
use glam::Vec2;
use scan::Candidates;

/// How a pass runs the search's scan and the kernel terms: [`Four`] lanes, or [`Sixteen`] with
/// AVX-512. A pass picks one from the lanes it is handed, once, and runs monomorphised on it, so
/// no particle asks again and the search's fill and scan cannot disagree.
pub(crate) trait Wide: Copy + Send + Sync {
    /// Whether the scan reads a copy of the candidates as whole lanes (the four-lane one does).
    const COPIES: bool;

    /// Appends to `list` the candidates within h (`probe.h2`) of slot `probe.i`, the slot itself
    /// left out; a scan may append the slot to `owner` for each on the way (`close_particle`
    /// marks the rest).
    fn scan(self, candidates: &Candidates, probe: Probe, pos: &[Vec2], list: &mut Vec<u32>, owner: &mut Vec<u32>);

    /// Caches every pair's kernel terms of `blk` at `pos` (see [`PairBlock::terms_in_fours`]).
    fn terms<const LEVER: bool, const GRAD: bool>(self, blk: &mut PairBlock, c: &Consts, pos: &[Vec2]);
}

/// The particle a scan looks around: its slot, position and the squared support (m²).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Probe {
    /// Slot.
    pub(crate) i: usize,
    /// Position (m).
    pub(crate) xi: Vec2,
    /// h² (m²).
    pub(crate) h2: f32,
}

/// Four pairs at a time in glam's `Vec4`: every CPU and the browser.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Four;

impl Wide for Four {
    const COPIES: bool = true;

    #[inline(always)]
    fn scan(self, candidates: &Candidates, probe: Probe, _: &[Vec2], list: &mut Vec<u32>, _: &mut Vec<u32>) {
        candidates.scan_copy(probe.xi, probe.i, probe.h2, list);
    }

    #[inline(always)]
    fn terms<const LEVER: bool, const GRAD: bool>(self, blk: &mut PairBlock, c: &Consts, pos: &[Vec2]) {
        blk.terms_in_fours::<LEVER, GRAD>(c, pos);
    }
}

/// Sixteen pairs at a time with AVX-512F, which the token proves the CPU has.
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy, Debug)]
pub(crate) struct Sixteen(pub(crate) crate::sim::fluid::simd::Avx512);

#[cfg(target_arch = "x86_64")]
impl Wide for Sixteen {
    const COPIES: bool = false;

    #[inline(always)]
    fn scan(self, candidates: &Candidates, probe: Probe, pos: &[Vec2], list: &mut Vec<u32>, owner: &mut Vec<u32>) {
        // SAFETY: a `Sixteen` holds an `Avx512`, which only detection makes.
        unsafe { avx512::scan(&candidates.runs, pos, probe.xi, probe.i, probe.h2, list, owner) };
    }

    #[inline(always)]
    fn terms<const LEVER: bool, const GRAD: bool>(self, blk: &mut PairBlock, c: &Consts, pos: &[Vec2]) {
        // SAFETY: as above.
        unsafe { avx512::terms::<LEVER, GRAD>(blk, c, pos) };
    }
}

/// Calls `$run` with the widest [`Wide`] the lanes `$lanes` allow: `$run` names a generic
/// function whose first argument is the `Wide`, `$args` (in parentheses) the rest.
macro_rules! with_wide {
    ($lanes:expr, $run:path, ($($args:expr),* $(,)?)) => {{
        #[cfg(target_arch = "x86_64")]
        let wide = $lanes.avx512();
        #[cfg(not(target_arch = "x86_64"))]
        let wide: Option<()> = None;
        match wide {
            #[cfg(target_arch = "x86_64")]
            Some(t) => $run($crate::sim::fluid::pbf::pairs::Sixteen(t), $($args),*),
            _ => $run($crate::sim::fluid::pbf::pairs::Four, $($args),*),
        }
    }};
}
pub(crate) use with_wide;

/// Per-substep working memory of PBF, kept between substeps so nothing is reallocated.
#[derive(Clone, Debug, Default)]
pub struct PbfScratch {
    /// The pairs of particles `CHUNK b..CHUNK (b + 1)` are `blocks[b]`.
    pub(crate) blocks: Vec<PairBlock>,
    /// Particles the blocks were built for.
    pub(crate) particles: usize,
    /// Velocities before the prediction, for the governor to roll back to.
    pub(crate) vel0: Vec<Vec2>,
    /// Per particle: the solve's state across this substep's iterations.
    pub(crate) iterates: Vec<Iterate>,
    /// The cell sort of the predicted positions.
    pub(crate) grid: SpatialHash,
    /// The coarse-grid correction's grid and buffers.
    pub(crate) coarse: CoarseGrid,
}

/// One particle's state across a substep's iterations.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Iterate {
    /// Σ over the iterations of Σ_j c_ij (x_i − x_j)·(m/ρ₀)∇W_ij, c_ij the pair's correction
    /// coefficient (λ_i + λ_j, less s_corr) (m²): the virial of the forces the corrections
    /// applied, which [`super::solve`] turns into a pressure.
    pub(crate) virial: f32,
    /// The position before the last iteration (m), which Chebyshev's step extrapolates from.
    pub(crate) last_x: Vec2,
    /// The virial before the last iteration (m²), extrapolated alike.
    pub(crate) last_virial: f32,
}

impl PbfScratch {
    /// The pair block of the chunk starting at particle `first`.
    #[inline]
    pub(crate) fn block(&self, first: usize) -> &PairBlock {
        &self.blocks[first / CHUNK]
    }

    /// Sorts the store by the cells of its predicted positions, on a grid laid out as `layout`
    /// (the substep's). The predicted positions get their own sort: a particle can move more
    /// than a cell in a long step, and a search around where it was would miss neighbours,
    /// even itself. Sorted, a cell's neighbours are runs of consecutive slots, read four at a
    /// time with no index in between.
    pub(crate) fn sort_predicted(&mut self, layout: &SpatialHash, store: &mut ParticleStore) {
        self.grid.copy_layout(layout);
        self.grid.build(&store.pos);
        let order = self.grid.order();
        let ParticleStore { pos, prev, vel, acc, .. } = store;
        for v in [pos, prev, vel, &mut self.vel0] {
            permute(v, acc, order);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::catalog::builtin;
    use crate::sim::fluid::params::SphParams;
    use crate::sim::fluid::pbf::Ctx;
    use crate::sim::fluid::simd::Lanes;
    use crate::sim::fluid::threads::{Exec, Threads};
    use crate::sim::geom::Aabb;
    use crate::sim::physics::Physics;
    use block::PairBlock;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// A uniform cloud, a clump, coincident twins and a point outside the grid, searched with
    /// `lanes`.
    fn searched_cloud(lanes: Lanes) -> (SphParams, Consts, PbfScratch, ParticleStore) {
        let physics = Physics { spacing: 0.02, ..builtin("dam-break").unwrap().physics };
        let params = SphParams::new(&physics);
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
        let c = Consts::new(&params, &physics);
        let mut scratch = PbfScratch { vel0: store.vel.clone(), ..Default::default() };
        scratch.sort_predicted(&grid, &mut store);
        let exec = Exec { threads: Threads::Rayon, lanes };
        let ctx = Ctx { exec, params: &params, physics: &physics, c: &c, grid: &grid, walls: None };
        search(&ctx, &mut scratch, &mut store);
        (params, c, scratch, store)
    }

    #[test]
    fn the_search_finds_exactly_the_pairs_within_h_and_their_density() {
        // The lane packing, the padding and leaving each particle out of its own list are
        // checked against brute force, and the density against a plain sum, on every path.
        for lanes in [Lanes::Portable, Lanes::best()] {
            search_matches_brute_force(lanes);
        }
    }

    fn search_matches_brute_force(lanes: Lanes) {
        let (params, c, scratch, store) = searched_cloud(lanes);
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
            assert_eq!(found, brute, "{}: particle {i} at {}", lanes.name(), pos[i]);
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
            if Lanes::best().avx512().is_none() {
                // CI runs on a CPU with AVX-512: there the sixteen-lane path must be tested.
                assert!(std::env::var_os("CI").is_none(), "CI needs a CPU with AVX-512F to test the sixteen-lane path");
                println!("this CPU has no AVX-512F: only the four-lane path runs here");
                return;
            }
            let (params, c, scratch, store) = searched_cloud(Lanes::Portable);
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
                candidates.fill(&grid, xi, i, pos, true);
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
