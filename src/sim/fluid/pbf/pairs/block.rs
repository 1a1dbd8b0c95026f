//! A chunk's neighbour pairs: the flat pair list padded to whole lane groups, each pair's owner,
//! and the per-pair kernel terms every pass after the search reads.

use super::lanes::{DensitySums, PairTerms, offsets};
use super::scan::Candidates;
use crate::sim::fluid::pbf::consts::Consts;
use crate::sim::walls::BoundaryTerms;
use glam::{Vec2, Vec4};
use std::ops::Range;

/// One chunk's neighbour pairs. Every pass runs a chunk of [`CHUNK`] particles per task, so
/// each chunk keeps its own arrays, and the search fills them in parallel with no gather after.
/// The per-pair caches (`gx`, `gy`, `w`, `rg`) only grow: past this substep's pairs they hold
/// stale terms, which nothing reads.
#[derive(Clone, Debug, Default)]
pub(crate) struct PairBlock {
    /// Neighbour slots within h at the predicted positions, the particle itself left out and
    /// standing in as padding to a multiple of four, so every pass reads whole lanes.
    pub(crate) list: Vec<u32>,
    /// Where the chunk's n-th particle's real pairs end is `start[n + 1]`; they begin at
    /// `start[n]` rounded up to a whole group of four, and padding fills out their last group
    /// ([`PairBlock::pairs`]).
    pub(crate) start: Vec<u32>,
    /// Per pair: (m/ρ₀) ∂W_ij/∂x (spiky) from the last density pass that computed gradients
    /// (after the last iteration, only vorticity needs them); 0 for padding.
    pub(crate) gx: Vec<f32>,
    /// Per pair: (m/ρ₀) ∂W_ij/∂y, likewise.
    pub(crate) gy: Vec<f32>,
    /// Per pair: W_ij (poly6) from the search, for s_corr, then from the last iteration's
    /// density pass, for XSPH; 0 for padding.
    pub(crate) w: Vec<f32>,
    /// Per pair: (x_i − x_j)·(m/ρ₀)∇W_ij from the last density pass before a correction pass,
    /// the pair's lever in the virial pressure; 0 for padding.
    pub(crate) rg: Vec<f32>,
    /// Per particle: the walls' terms at the predicted position.
    pub(crate) boundary: Vec<BoundaryTerms>,
    /// Per pair: the slot whose list the pair is in, padding included, so the kernel terms can
    /// run over the chunk's whole list rather than one particle's three or four lane groups.
    pub(crate) owner: Vec<u32>,
    /// The search's copy of the last cell's candidates.
    pub(crate) candidates: Candidates,
}

/// The lane groups a chunk's flat pair list is padded to: AVX-512's sixteen, which the
/// four-lane path's groups divide.
pub(crate) const FLAT_LANES: usize = 16;
impl PairBlock {
    /// The pair range of the chunk's `n`-th particle, padding included.
    #[inline]
    pub(crate) fn pairs(&self, n: usize) -> Range<usize> {
        // Rounded up to whole groups by bits: `next_multiple_of` cost a branch and a remainder.
        let group = |x: u32| ((x + 3) & !3) as usize;
        group(self.start[n])..group(self.start[n + 1])
    }

    /// The cached gradient of pair `p`.
    #[inline]
    pub(crate) fn grad(&self, p: usize) -> Vec2 {
        Vec2::new(self.gx[p], self.gy[p])
    }

    /// Ends slot `i`'s pairs, the list's newest: records where they end, pads them with `i`
    /// itself to a whole lane group and marks them all owned by `i` (those the scan has not
    /// marked already).
    pub(crate) fn close_particle(&mut self, i: usize) {
        let found = self.list.len();
        let pairs = found.next_multiple_of(4);
        self.list.resize(pairs, i as u32);
        self.owner.resize(pairs, i as u32);
        self.start.push(found as u32);
    }

    /// Pads the chunk's list to whole groups of [`FLAT_LANES`] (pairs of the last slot with
    /// itself, which come out zero) and grows the caches to cover it.
    pub(crate) fn close_chunk(&mut self) {
        let last = self.owner.last().copied().unwrap_or(0);
        let len = self.list.len().next_multiple_of(FLAT_LANES);
        self.list.resize(len, last);
        self.owner.resize(len, last);
        // The pair caches only ever grow: every pass writes a pair's terms before any reads
        // them, so what lies past this substep's pairs is never read and need not be zeroed.
        if self.gx.len() < len {
            for v in [&mut self.gx, &mut self.gy, &mut self.w, &mut self.rg] {
                v.resize(len, 0.0);
            }
        }
    }

    /// Caches every pair's kernel terms at `pos` over the chunk's whole list, four pairs at a
    /// time (every lane group belongs to one particle): W always, the gradient only when `GRAD`
    /// (after the last iteration only vorticity reads it) and the lever only when `LEVER` (after
    /// the last iteration nothing reads it).
    #[inline(always)]
    pub(crate) fn terms_in_fours<const LEVER: bool, const GRAD: bool>(&mut self, c: &Consts, pos: &[Vec2]) {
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
    pub(crate) fn sums<const GRAD: bool>(&self, n: usize) -> DensitySums {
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
