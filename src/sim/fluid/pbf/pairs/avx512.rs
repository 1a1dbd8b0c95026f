//! The search's scan and the kernel terms sixteen lanes wide, for CPUs with AVX-512F. Every lane
//! does the four-lane path's IEEE operations in the same order, so the results are the same bits
//! (the pair tests, and the end-to-end fingerprints of `tests/determinism.rs`). Gathers were slower than plain loads on
//! the CPU measured, so each neighbour is loaded as one 64-bit (x, y) and the loads are split into
//! x and y lanes, and a group's owners, which come in runs, are permuted out of one load of
//! consecutive positions (`docs/measurements.md`). Only [`super::Sixteen`], which holds the
//! token detection makes, calls in here.

use super::block::{FLAT_LANES, PairBlock};
use super::lanes::PairTerms;
use crate::sim::fluid::pbf::consts::Consts;
use crate::sim::kernels::COINCIDENT_FRACTION;
use glam::Vec2;
use std::arch::x86_64::*;
use std::ops::Range;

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

/// [`Candidates::scan_copy`](super::scan::Candidates::scan_copy)'s sweep over the runs in place, sixteen slots at a time (the
/// four-lane scan's operations, in the same order, so the same pairs in the same order):
/// appends to `list` the slots within `h2` of `xi` but `own`, and `own` to `owner` for each
/// (the two are as long on entry). Written straight into spare capacity: zeroing the room
/// first, to cut most of it off after, was a memset per particle.
///
/// # Safety
/// The CPU must have AVX-512F (an [`Avx512`](crate::sim::fluid::simd::Avx512) was detected).
#[target_feature(enable = "avx512f")]
pub(crate) unsafe fn scan(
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
/// The CPU must have AVX-512F (an [`Avx512`](crate::sim::fluid::simd::Avx512) was detected).
#[target_feature(enable = "avx512f")]
pub(crate) unsafe fn terms<const LEVER: bool, const GRAD: bool>(blk: &mut PairBlock, c: &Consts, pos: &[Vec2]) {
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
            let at = |l: usize| base.add(2 * *blk.list.get_unchecked(p + l) as usize).cast::<i64>().read_unaligned();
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
                (_mm512_permutexvar_ps(ix, run), _mm512_permutexvar_ps(_mm512_add_epi32(ix, _mm512_set1_epi32(1)), run))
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
