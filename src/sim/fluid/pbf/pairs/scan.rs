//! The search's candidates: a cell's 3×3 neighbourhood found once for all its particles, and the
//! scan that keeps those within h, four at a time (sixteen in [`super::avx512`]).

use crate::sim::fluid::grid::SpatialHash;
use glam::{Vec2, Vec4};
use std::ops::Range;

/// The particles of one cell's 3×3 neighbourhood, found once for every particle of the cell
/// (sorted by cell, they come in runs): the slot runs, one per grid row, which the sixteen-lane
/// scan reads in place, and for the four-lane scan a copy of them as whole lanes of x and y, so
/// it reads plain vectors instead of gathering four positions per lane group.
#[derive(Clone, Debug, Default)]
pub(crate) struct Candidates {
    /// The cell the runs are of.
    pub(crate) cell: Option<(usize, usize)>,
    /// The neighbourhood's slot runs, in order: the grid's rows, each a run of consecutive
    /// slots.
    pub(crate) runs: Vec<Range<usize>>,
    /// The copy's slots, increasing, padded to whole groups of four, the four-lane scan's (the
    /// padding's x is infinite, so never within h).
    pub(crate) slot: Vec<u32>,
    /// Candidates in the copy without the padding.
    pub(crate) real: usize,
    /// The copy's index of slot 0's place in the run holding the cell: a particle of the cell
    /// in slot `i` is candidate `i + own_base` (wrapping), since the cell's slots are
    /// consecutive within one run.
    pub(crate) own_base: usize,
    /// x of each candidate in the copy (m).
    pub(crate) x: Vec<f32>,
    /// y of each candidate in the copy (m).
    pub(crate) y: Vec<f32>,
}

/// For each 4-lane mask, its set lanes in order (then zeros): packs a lane group's hits with
/// no branch on which lanes hit, which the search mispredicted once a group.
pub(crate) const PACK: [[u8; 4]; 16] = {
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
    /// is the one held, and with `copy` also copies it out as whole lanes (the four-lane scan
    /// reads the copy; the sixteen-lane one reads the runs in place, and copying them cost it
    /// more than its own tests, `docs/measurements.md`).
    #[inline(always)]
    pub(crate) fn fill(&mut self, grid: &SpatialHash, xi: Vec2, i: usize, pos: &[Vec2], copy: bool) {
        let cell = grid.cell_coords(xi);
        if self.cell == Some(cell) {
            return;
        }
        self.cell = Some(cell);
        self.runs.clear();
        self.runs.extend(grid.neighbor_ranges(xi));
        if copy {
            self.copy(i, pos);
        }
    }

    /// Copies the runs' slots and positions out as whole lanes, for the four-lane scan.
    #[inline(always)]
    pub(crate) fn copy(&mut self, i: usize, pos: &[Vec2]) {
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
    pub(crate) fn own(&self, i: usize) -> usize {
        let at = i.wrapping_add(self.own_base);
        if self.slot[..self.real].get(at) == Some(&(i as u32)) {
            at
        } else {
            self.slot[..self.real].binary_search(&(i as u32)).unwrap_or(usize::MAX)
        }
    }

    /// Appends to `list` the candidates of the copy within `h2` of slot `i` at `xi`, `i` itself
    /// left out, four at a time (`close_particle` marks their owners after).
    #[inline(always)]
    pub(crate) fn scan_copy(&self, xi: Vec2, i: usize, h2: f32, list: &mut Vec<u32>) {
        // Room for every candidate up front, cut back to the hits at the end: extending the
        // list by each group's hits checked its capacity every time.
        let len = list.len();
        list.resize(len + self.slot.len(), 0);
        let len = self.scan_in_fours(xi, self.own(i), h2, list, len);
        list.truncate(len);
    }

    /// [`Candidates::scan_copy`]'s sweep four candidates at a time: writes to `list`, from `len` on,
    /// the slots of the candidates within `h2` of `xi` but the one at index `own`, and returns
    /// the new length. `list` has room for every candidate past `len`.
    #[inline(always)]
    pub(crate) fn scan_in_fours(&self, xi: Vec2, own: usize, h2: f32, list: &mut [u32], mut len: usize) -> usize {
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
