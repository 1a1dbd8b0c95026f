//! The density passes over the pairs: the search, which finds every particle's pairs and its
//! first density and λ, and the passes after each correction, which recompute them.

use super::block::PairBlock;
use super::lanes::DensitySums;
use super::{PbfScratch, Probe, Wide, with_wide};
use crate::sim::fluid::particles::ParticleStore;
use crate::sim::fluid::pbf::{Ctx, PbfReport};
use crate::sim::fluid::threads::{CHUNK, map_tasks};
use crate::sim::walls::BoundaryTerms;
use glam::Vec2;
use std::ops::Range;

/// Finds every particle's neighbours at the predicted positions (the store sorted by
/// [`PbfScratch::sort_predicted`]) and, on the way, its density, constraint and λ.
pub(crate) fn search(ctx: &Ctx, scratch: &mut PbfScratch, store: &mut ParticleStore) -> PbfReport {
    with_wide!(ctx.exec.lanes, search_with, (ctx, scratch, store))
}

/// [`search`] with the pair lanes `wide`.
fn search_with<W: Wide>(wide: W, ctx: &Ctx, scratch: &mut PbfScratch, store: &mut ParticleStore) -> PbfReport {
    let (c, walls) = (ctx.c, ctx.walls);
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
    let grid = &*grid;
    density_pass(
        ctx,
        blocks,
        store,
        #[inline(always)]
        |blk, slots, pos| {
            for i in slots {
                let xi = pos[i];
                blk.boundary.push(walls.map_or_else(BoundaryTerms::default, |w| w.boundary_terms(xi, &c.kernels)));
                blk.candidates.fill(grid, xi, i, pos, W::COPIES);
                let probe = Probe { i, xi, h2: c.kernels.h2 };
                wide.scan(&blk.candidates, probe, pos, &mut blk.list, &mut blk.owner);
                blk.close_particle(i);
            }
            // The kernel terms in a second, dense sweep: in the search a third of the lanes
            // would be outside h, and each pair three pushes.
            blk.close_chunk();
            wide.terms::<true, true>(blk, c, pos);
        },
        #[inline(always)]
        |blk, n| blk.sums::<true>(n),
    )
}

/// Density, constraint and λ of every particle over the pairs found by [`search`], caching
/// each pair's kernel terms for the next correction pass or, after the `last` iteration, for
/// XSPH and (with vorticity confinement on) vorticity.
pub(crate) fn lambdas(ctx: &Ctx, scratch: &mut PbfScratch, store: &mut ParticleStore, last: bool) -> PbfReport {
    let gradients = ctx.physics.vorticity > 0.0;
    let blocks = &mut scratch.blocks;
    match (last, gradients) {
        (false, _) => with_wide!(ctx.exec.lanes, evaluate_all::<_, true, true>, (ctx, blocks, store)),
        (true, true) => with_wide!(ctx.exec.lanes, evaluate_all::<_, false, true>, (ctx, blocks, store)),
        (true, false) => with_wide!(ctx.exec.lanes, evaluate_all::<_, false, false>, (ctx, blocks, store)),
    }
}

/// The kernel terms and [`PairBlock::sums`] over every chunk, through [`density_pass`]. The
/// closures are `#[inline(always)]`, so the four-lane loops are built into the pass's AVX path.
fn evaluate_all<W: Wide, const LEVER: bool, const GRAD: bool>(
    wide: W,
    ctx: &Ctx,
    blocks: &mut [PairBlock],
    store: &mut ParticleStore,
) -> PbfReport {
    density_pass(
        ctx,
        blocks,
        store,
        #[inline(always)]
        |blk, _, pos| wide.terms::<LEVER, GRAD>(blk, ctx.c, pos),
        #[inline(always)]
        |blk, n| blk.sums::<GRAD>(n),
    )
}

/// Runs `terms` (block, its slots, positions) on every block, a block per task, then `sums`
/// (block, index in the block → the particle's sums) for each of its particles, and stores each
/// particle's density and λ; returns the compressions. Each block runs built with the lanes'
/// encodings ([`map_tasks`]), so both closures should inline into it.
pub(crate) fn density_pass(
    ctx: &Ctx,
    blocks: &mut [PairBlock],
    store: &mut ParticleStore,
    terms: impl Fn(&mut PairBlock, Range<usize>, &[Vec2]) + Sync,
    sums: impl Fn(&PairBlock, usize) -> DensitySums + Sync,
) -> PbfReport {
    let (params, c) = (ctx.params, ctx.c);
    let ParticleStore { pos, density, pressure, .. } = store;
    let pos = &pos[..];
    let tasks = blocks.iter_mut().zip(density.chunks_mut(CHUNK).zip(pressure.chunks_mut(CHUNK)));
    let parts = map_tasks(
        ctx.exec,
        tasks,
        #[inline(always)]
        |b, (blk, (density, lambda))| {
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
        },
    );
    let mut report = PbfReport::default();
    let mut sum = 0.0;
    for (s, m) in parts {
        sum += s;
        report.max_error = report.max_error.max(m);
    }
    report.mean_error = (sum / pos.len().max(1) as f64) as f32;
    report
}
