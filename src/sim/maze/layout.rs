//! Where a maze stands in the world: cells of a given size, walls of a given thickness, and the
//! walls as disjoint rectangles.

use super::Maze;
use super::edits::Edge;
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
    /// The world position of grid corner (col, row), the centre of a joint.
    pub fn corner(&self, col: usize, row: usize) -> Vec2 {
        self.origin + Vec2::new(col as f32, -(row as f32)) * self.cell_size
    }

    /// The rectangle edge `e`'s wall fills between the joints at its ends (as
    /// [`Maze::wall_rects`] lays it out).
    pub fn edge_rect(&self, e: Edge) -> Aabb {
        let half = self.wall_thickness / 2.0;
        match e {
            Edge::Horizontal { col, row } => {
                let (a, b) = (self.corner(col as usize, row as usize), self.corner(col as usize + 1, row as usize));
                Aabb::from_corners(Vec2::new(a.x + half, a.y - half), Vec2::new(b.x - half, b.y + half))
            }
            Edge::Vertical { col, row } => {
                let (a, b) = (self.corner(col as usize, row as usize), self.corner(col as usize, row as usize + 1));
                Aabb::from_corners(Vec2::new(a.x - half, a.y - half), Vec2::new(b.x + half, b.y + half))
            }
        }
    }

    /// The line through the middle of edge `e`, joint centre to joint centre, as (its fixed
    /// coordinate, from, to) and the axis it runs along (0: x, 1: y).
    pub fn edge_line(&self, e: Edge) -> ((f32, f32, f32), usize) {
        match e {
            Edge::Horizontal { col, row } => {
                let (a, b) = (self.corner(col as usize, row as usize), self.corner(col as usize + 1, row as usize));
                ((a.y, a.x, b.x), 0)
            }
            Edge::Vertical { col, row } => {
                let (a, b) = (self.corner(col as usize, row as usize + 1), self.corner(col as usize, row as usize));
                ((a.x, a.y, b.y), 1)
            }
        }
    }

    /// The edge of a `width` × `height` maze nearest `p`, and how far its middle line is.
    pub fn nearest_edge(&self, width: usize, height: usize, p: Vec2) -> Option<(Edge, f32)> {
        if !(p.is_finite() && width > 0 && height > 0 && self.cell_size > 0.0) {
            return None;
        }
        let q = Vec2::new(p.x - self.origin.x, self.origin.y - p.y) / self.cell_size;
        let clamp = |v: f32, hi: usize| v.clamp(0.0, hi as f32);
        // The nearest horizontal edge: the nearest grid row, the column the point is over.
        let row = clamp(q.y.round(), height) as u32;
        let col = clamp(q.x.floor(), width - 1) as u32;
        let horizontal = Edge::Horizontal { col, row };
        let vcol = clamp(q.x.round(), width) as u32;
        let vrow = clamp(q.y.floor(), height - 1) as u32;
        let vertical = Edge::Vertical { col: vcol, row: vrow };
        let distance = |e: Edge| {
            let ((line, lo, hi), along) = self.edge_line(e);
            let nearest =
                if along == 0 { Vec2::new(p.x.clamp(lo, hi), line) } else { Vec2::new(line, p.y.clamp(lo, hi)) };
            nearest.distance(p)
        };
        let (dh, dv) = (distance(horizontal), distance(vertical));
        Some(if dh <= dv { (horizontal, dh) } else { (vertical, dv) })
    }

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
