//! Uniform-grid spatial hash (the seed's `SHhash`), rebuilt every substep by a counting sort.
//!
//! The seed keys cells by `x / cell + 1000 · (y / cell)` with truncation, which aliases rows and
//! folds negative coordinates onto positive cells. Here cells are `floor`ed and clamped onto a
//! dense grid over the domain: clamping is 1-Lipschitz on cell coordinates, so two particles
//! within one cell of each other stay so, and a particle far outside the domain still finds every
//! neighbour (it merely shares a border cell). The build is O(N + cells) into flat arrays, with
//! no per-cell allocation.

use crate::sim::geom::{Aabb, clamped_cell};
use glam::Vec2;
use std::ops::Range;

/// The most cells a grid may have; beyond this the cell size grows (it only ever exceeds h).
pub const MAX_CELLS: usize = 1 << 22;

/// A dense grid of square cells and the particle order sorted by cell.
#[derive(Clone, Debug, Default)]
pub struct SpatialHash {
    origin: Vec2,
    inv_cell: f32,
    cell: f32,
    nx: usize,
    ny: usize,
    /// `cell_start[c]..cell_start[c + 1]` are the sorted slots of cell `c`.
    cell_start: Vec<u32>,
    /// Cell of each particle in input order.
    keys: Vec<u32>,
    /// `order[slot]` is the input index of the particle sorted into `slot`.
    order: Vec<u32>,
}

impl SpatialHash {
    /// A grid covering `bounds` with cells of at least `cell` metres.
    pub fn new(bounds: Aabb, cell: f32) -> Self {
        let mut hash = Self::default();
        hash.configure(bounds, cell);
        hash
    }

    /// Re-lays the grid over `bounds` with cells of at least `cell` metres.
    pub fn configure(&mut self, bounds: Aabb, cell: f32) {
        let size = bounds.size().max(Vec2::splat(cell));
        let mut cell = cell;
        loop {
            let nx = (size.x / cell).ceil() as usize + 1;
            let ny = (size.y / cell).ceil() as usize + 1;
            if nx.saturating_mul(ny) <= MAX_CELLS {
                self.nx = nx;
                self.ny = ny;
                break;
            }
            cell *= 1.5;
        }
        self.cell = cell;
        self.inv_cell = 1.0 / cell;
        self.origin = bounds.min;
        self.cell_start.clear();
        self.cell_start.resize(self.nx * self.ny + 1, 0);
    }

    /// Takes `other`'s layout but not its contents, for a second sort on the same grid.
    pub fn copy_layout(&mut self, other: &Self) {
        (self.origin, self.inv_cell, self.cell, self.nx, self.ny) =
            (other.origin, other.inv_cell, other.cell, other.nx, other.ny);
        self.cell_start.resize(other.cell_start.len(), 0);
    }

    /// Cell edge length (m), never below the size asked for.
    pub fn cell_size(&self) -> f32 {
        self.cell
    }

    /// Clamped integer cell coordinates of `p` (NaN lands in cell 0).
    #[inline]
    pub fn cell_coords(&self, p: Vec2) -> (usize, usize) {
        clamped_cell(p, self.origin, self.inv_cell, (self.nx, self.ny))
    }

    /// Sorts `positions` by cell. Afterwards `order()` maps sorted slot → input index.
    pub fn build(&mut self, positions: &[Vec2]) {
        let n = positions.len();
        let mut keys = std::mem::take(&mut self.keys);
        keys.clear();
        keys.extend(positions.iter().map(|&p| {
            let (cx, cy) = self.cell_coords(p);
            (cy * self.nx + cx) as u32
        }));
        self.keys = keys;
        let counts = &mut self.cell_start;
        counts.fill(0);
        for &k in &self.keys {
            counts[k as usize + 1] += 1;
        }
        for c in 1..counts.len() {
            counts[c] += counts[c - 1];
        }
        // Scatter with a running cursor per cell: reuse cell_start shifted by one as the cursor
        // so no second array is needed, then restore it.
        self.order.clear();
        self.order.resize(n, 0);
        for (i, &k) in self.keys.iter().enumerate() {
            let slot = &mut counts[k as usize];
            self.order[*slot as usize] = i as u32;
            *slot += 1;
        }
        // Each cell's cursor now sits at the next cell's start: shift right by one.
        for c in (1..counts.len()).rev() {
            counts[c] = counts[c - 1];
        }
        counts[0] = 0;
    }

    /// Sorted slot → input index, valid after `build`.
    pub fn order(&self) -> &[u32] {
        &self.order
    }

    /// The (up to three) contiguous slot ranges covering the 3×3 cells around `p`'s cell.
    #[inline]
    pub fn neighbor_ranges(&self, p: Vec2) -> impl Iterator<Item = Range<usize>> + '_ {
        self.ranges_around(p, 1)
    }

    /// The contiguous slot ranges, one per row, covering every cell within `reach` cells of
    /// `p`'s: everything within `reach` cell sizes of `p`.
    #[inline]
    pub fn ranges_around(&self, p: Vec2, reach: usize) -> impl Iterator<Item = Range<usize>> + '_ {
        let (cx, cy) = self.cell_coords(p);
        let x0 = cx.saturating_sub(reach);
        let x1 = (cx + reach).min(self.nx - 1);
        let y0 = cy.saturating_sub(reach);
        let y1 = (cy + reach).min(self.ny - 1);
        (y0..=y1).map(move |y| {
            let row = y * self.nx;
            self.cell_start[row + x0] as usize..self.cell_start[row + x1 + 1] as usize
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn points_outside_the_grid_and_nan_land_in_the_nearest_edge_cell() {
        let cell = |x: f32, y: f32| clamped_cell(Vec2::new(x, y), Vec2::new(1.0, -1.0), 4.0, (8, 3));
        assert_eq!(cell(1.0, -1.0), (0, 0));
        assert_eq!(cell(1.26, -0.76), (1, 0));
        assert_eq!(cell(2.99, -0.26), (7, 2));
        assert_eq!(cell(-50.0, 1e9), (0, 2));
        assert_eq!(cell(f32::INFINITY, f32::NEG_INFINITY), (7, 0));
        assert_eq!(cell(f32::NAN, f32::NAN), (0, 0));
    }

    /// Neighbour lists through the hash (in input indices) against O(N²) brute force.
    fn check_against_brute_force(points: &[Vec2], bounds: Aabb, h: f32) {
        let mut hash = SpatialHash::new(bounds, h);
        hash.build(points);
        let order = hash.order().to_vec();
        let mut sorted: Vec<u32> = order.clone();
        sorted.sort_unstable();
        assert_eq!(sorted, (0..points.len() as u32).collect::<Vec<_>>(), "order is a permutation");
        for (i, &p) in points.iter().enumerate() {
            let mut via_hash: Vec<usize> = hash
                .neighbor_ranges(p)
                .flatten()
                .map(|slot| order[slot] as usize)
                .filter(|&j| (points[j] - p).length_squared() < h * h)
                .collect();
            via_hash.sort_unstable();
            let brute: Vec<usize> = (0..points.len()).filter(|&j| (points[j] - p).length_squared() < h * h).collect();
            assert_eq!(via_hash, brute, "particle {i} at {p}");
        }
    }

    #[test]
    fn matches_brute_force_on_random_clouds() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let bounds = Aabb::from_corners(Vec2::ZERO, Vec2::new(2.0, 1.0));
        for h in [0.05f32, 0.13, 0.5] {
            let pts: Vec<Vec2> =
                (0..600).map(|_| Vec2::new(rng.random_range(0.0..2.0), rng.random_range(0.0..1.0))).collect();
            check_against_brute_force(&pts, bounds, h);
        }
    }

    #[test]
    fn handles_cell_borders_negative_and_far_outside_points() {
        let h = 0.1f32;
        let bounds = Aabb::from_corners(Vec2::new(-1.0, -1.0), Vec2::new(1.0, 1.0));
        let mut pts = Vec::new();
        // Exactly on cell borders, including the domain's own edges and corners.
        for i in -10..=10 {
            for j in -10..=10 {
                pts.push(Vec2::new(i as f32 * h, j as f32 * h));
            }
        }
        // Negative coordinates just off-grid, and clusters far outside on every side.
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for c in [Vec2::new(-50.0, 0.3), Vec2::new(70.0, -90.0), Vec2::new(0.0, 1e4), Vec2::new(-1.05, -1.02)] {
            for _ in 0..30 {
                pts.push(c + Vec2::new(rng.random_range(-0.15..0.15), rng.random_range(-0.15..0.15)));
            }
        }
        check_against_brute_force(&pts, bounds, h);
    }

    #[test]
    fn survives_empty_single_and_non_finite_input() {
        let bounds = Aabb::from_corners(Vec2::ZERO, Vec2::ONE);
        let mut hash = SpatialHash::new(bounds, 0.1);
        hash.build(&[]);
        assert!(hash.order().is_empty());
        hash.build(&[Vec2::splat(0.5)]);
        assert_eq!(hash.neighbor_ranges(Vec2::splat(0.5)).flatten().count(), 1);
        hash.build(&[Vec2::NAN, Vec2::splat(f32::INFINITY), Vec2::splat(0.5)]);
        assert_eq!(hash.order().len(), 3);
    }

    #[test]
    fn huge_domains_cap_the_cell_count_without_losing_neighbours() {
        let bounds = Aabb::from_corners(Vec2::ZERO, Vec2::splat(1e4));
        let h = 1e-2;
        let hash = SpatialHash::new(bounds, h);
        assert!(hash.cell_size() >= h);
        assert!(hash.cell_start.len() <= MAX_CELLS + 1);
        let pts = [Vec2::splat(5.0), Vec2::splat(5.005), Vec2::new(9999.99, 0.0)];
        check_against_brute_force(&pts, bounds, h);
    }
}
