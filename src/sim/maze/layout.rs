//! Where a maze stands in the world: cells of a given size, walls of a given thickness, and the
//! walls as disjoint rectangles.

use super::Maze;
use crate::sim::geom::Aabb;
use glam::Vec2;
use serde::Serialize;

/// Where a maze sits in the world (m, y up).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct MazeLayout {
    /// Edge of a cell (m).
    pub cell_size: f32,
    /// Thickness of every wall (m).
    pub wall_thickness: f32,
    /// World position of the top-left corner of cell (0, 0) (m).
    pub origin: Vec2,
}

impl MazeLayout {
    /// The world rectangle of cell (col, row).
    pub fn cell(&self, col: usize, row: usize) -> Aabb {
        let c = self.cell_size;
        let min = self.origin + Vec2::new(col as f32 * c, -((row + 1) as f32) * c);
        Aabb { min, max: min + Vec2::splat(c) }
    }
}

impl Maze {
    /// Every wall as rectangles laid out by `layout`, disjoint so the fluid's wall share counts
    /// each bit of wall once: a square at every grid point a wall touches, and each wall as the
    /// segment between its two joint squares.
    pub fn wall_rects(&self, layout: &MazeLayout) -> Vec<Aabb> {
        let (w, h) = (self.width, self.height);
        let half = Vec2::splat(layout.wall_thickness / 2.0);
        let corner = |col: usize, row: usize| layout.origin + Vec2::new(col as f32, -(row as f32)) * layout.cell_size;
        let h_wall = |col: usize, row: usize| col < w && self.horizontal[row * w + col];
        let v_wall = |col: usize, row: usize| row < h && self.vertical[row * (w + 1) + col];
        let mut rects = Vec::new();
        for row in 0..=h {
            for col in 0..=w {
                let touched = h_wall(col, row)
                    || (col > 0 && h_wall(col - 1, row))
                    || v_wall(col, row)
                    || (row > 0 && v_wall(col, row - 1));
                if touched {
                    rects.push(Aabb::from_corners(corner(col, row) - half, corner(col, row) + half));
                }
            }
        }
        for row in 0..=h {
            for col in (0..w).filter(|&c| h_wall(c, row)) {
                let (a, b) = (corner(col, row), corner(col + 1, row));
                rects.push(Aabb::from_corners(
                    Vec2::new(a.x + half.x, a.y - half.y),
                    Vec2::new(b.x - half.x, b.y + half.y),
                ));
            }
        }
        for row in 0..h {
            for col in (0..=w).filter(|&c| v_wall(c, row)) {
                let (a, b) = (corner(col, row), corner(col, row + 1));
                rects.push(Aabb::from_corners(
                    Vec2::new(a.x - half.x, a.y - half.y),
                    Vec2::new(b.x + half.x, b.y + half.y),
                ));
            }
        }
        rects
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::maze::MazeSettings;

    #[test]
    fn walls_are_disjoint_and_cell_zero_sits_at_the_origin() {
        let maze = Maze::generate(&MazeSettings { width: 6, height: 4, ..MazeSettings::default() });
        let layout = MazeLayout { cell_size: 0.25, wall_thickness: 0.05, origin: Vec2::new(0.025, 1.5) };
        // Cell (0, 0) is the top-left cell: its top edge is the layout's origin.
        assert_eq!(layout.cell(0, 0).max.y, layout.origin.y);
        assert_eq!(layout.cell(0, 0).min.x, layout.origin.x);
        // Disjoint: no two rectangles share any area (touching edges is fine).
        let rects = maze.wall_rects(&layout);
        for (i, a) in rects.iter().enumerate() {
            for b in &rects[i + 1..] {
                let overlap = (a.max.min(b.max) - a.min.max(b.min)).max(Vec2::ZERO);
                assert!(overlap.x * overlap.y < 1e-9, "{a} overlaps {b}");
            }
        }
        // The frame spans the grid plus half a wall on each side.
        let left = rects.iter().map(|w| w.min.x).fold(f32::INFINITY, f32::min);
        let right = rects.iter().map(|w| w.max.x).fold(f32::NEG_INFINITY, f32::max);
        assert!((left - 0.0).abs() < 1e-6 && (right - (0.025 + 6.0 * 0.25 + 0.025)).abs() < 1e-5, "{left} {right}");
    }
}
