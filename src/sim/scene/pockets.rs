//! Where water can never leave. On a fine grid over the domain, the cells from which no path
//! that never climbs leads to a sink; in a maze, of those only the ones in its dead ends and in
//! the parts no entry and exit join, since water pooled in a bend of the way through is pushed
//! on by the water behind it. Water at rest in a pocket (a dead end below the path, the old
//! maze's water a new maze closed in) stays for good, so a capped source does not count it and
//! pours on; only past a second cap's worth of it is the stillest recycled
//! ([`super::sources::Sources::run`]).

use crate::sim::geom::{Aabb, clamped_cell};
use crate::sim::maze::Maze;
use crate::sim::maze::layout::MazeLayout;
use crate::sim::walls::WallSet;
use glam::Vec2;
use std::collections::VecDeque;

/// The most cells the map may have; the cells grow beyond that.
const MAX_CELLS: usize = 1 << 20;

/// The drainage map of one set of walls and sinks.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Pockets {
    origin: Vec2,
    inv_cell: f32,
    nx: usize,
    ny: usize,
    /// Per cell: whether water there can flow to a sink without climbing.
    drains: Vec<bool>,
    /// The maze the domain holds, if it is one: its cells off every way through, and where it
    /// lies.
    maze: Option<(Vec<bool>, MazeLayout, usize, usize)>,
    /// What it was built for: the walls' fingerprint and the sinks.
    key: (u64, Vec<Aabb>),
}

impl Pockets {
    /// The map of `walls` and `sinks` on cells of about `cell` metres (the particle spacing), in
    /// the maze `maze` (as built) laid out by its layout, if the domain is one.
    pub fn build(walls: &WallSet, sinks: &[Aabb], cell: f32, maze: Option<(&Maze, &MazeLayout)>) -> Self {
        let domain = walls.domain();
        let size = domain.size().max(Vec2::splat(1e-6));
        let mut cell = if cell.is_finite() && cell > 0.0 { cell } else { size.max_element() };
        while (size.x / cell).ceil() * (size.y / cell).ceil() > MAX_CELLS as f32 {
            cell *= 1.5;
        }
        let (nx, ny) = ((size.x / cell).ceil().max(1.0) as usize, (size.y / cell).ceil().max(1.0) as usize);
        let centre = |x: usize, y: usize| domain.min + (Vec2::new(x as f32, y as f32) + 0.5) * cell;
        let free: Vec<bool> = (0..nx * ny).map(|c| walls.is_free(centre(c % nx, c / nx))).collect();
        // Breadth-first from the sinks' cells: water flows into a draining cell from the cell
        // above it and from those beside it, never from below.
        let mut drains = vec![false; nx * ny];
        let mut queue = VecDeque::new();
        for (c, d) in drains.iter_mut().enumerate() {
            let p = centre(c % nx, c / nx);
            if free[c] && sinks.iter().any(|s| s.contains(p)) {
                *d = true;
                queue.push_back(c);
            }
        }
        while let Some(c) = queue.pop_front() {
            let (x, y) = (c % nx, c / nx);
            let feeders = [(x > 0).then(|| c - 1), (x + 1 < nx).then(|| c + 1), (y + 1 < ny).then(|| c + nx)];
            for n in feeders.into_iter().flatten() {
                if free[n] && !drains[n] {
                    drains[n] = true;
                    queue.push_back(n);
                }
            }
        }
        let maze = maze.map(|(m, layout)| (m.off_the_way(), *layout, m.width, m.height));
        Self {
            origin: domain.min,
            inv_cell: 1.0 / cell,
            nx,
            ny,
            drains,
            maze,
            key: (walls.fingerprint(), sinks.to_vec()),
        }
    }

    /// Whether this map was built for `walls` and `sinks`.
    pub fn is_for(&self, walls: &WallSet, sinks: &[Aabb]) -> bool {
        self.key.0 == walls.fingerprint() && self.key.1 == sinks
    }

    /// Whether water at rest at `p` stays there for good: it cannot reach a sink without
    /// climbing and, in a maze, lies off every way through.
    pub fn trapped(&self, p: Vec2) -> bool {
        if self.drains.is_empty() {
            return false;
        }
        let (x, y) = clamped_cell(p, self.origin, self.inv_cell, (self.nx, self.ny));
        if self.drains[y * self.nx + x] {
            return false;
        }
        let Some((off, layout, w, h)) = &self.maze else { return true };
        let q = Vec2::new(p.x - layout.origin.x, layout.origin.y - p.y) / layout.cell_size;
        let inside = q.x >= 0.0 && q.y >= 0.0 && (q.x as usize) < *w && (q.y as usize) < *h;
        inside && off[q.y as usize * w + q.x as usize]
    }

    /// Whether water poured at `from` can reach a sink, climbing where it must (a source's water
    /// fills what it falls into and rises): any free path at all.
    pub fn reachable(walls: &WallSet, sinks: &[Aabb], from: Vec2, cell: f32) -> bool {
        let map = Self::build(walls, sinks, cell, None);
        let domain = walls.domain();
        let (nx, ny) = (map.nx, map.ny);
        let cell = 1.0 / map.inv_cell;
        let centre = |c: usize| domain.min + (Vec2::new((c % nx) as f32, (c / nx) as f32) + 0.5) * cell;
        let free = |c: usize| walls.is_free(centre(c));
        let (x, y) = clamped_cell(from, map.origin, map.inv_cell, (nx, ny));
        let start = y * nx + x;
        let mut seen = vec![false; nx * ny];
        let mut queue = VecDeque::from([start]);
        seen[start] = true;
        while let Some(c) = queue.pop_front() {
            if map.drains[c] && sinks.iter().any(|s| s.contains(centre(c))) {
                return true;
            }
            let (x, y) = (c % nx, c / nx);
            let around = [
                (x > 0).then(|| c - 1),
                (x + 1 < nx).then(|| c + 1),
                (y > 0).then(|| c - nx),
                (y + 1 < ny).then(|| c + nx),
            ];
            for n in around.into_iter().flatten() {
                if !seen[n] && free(n) {
                    seen[n] = true;
                    queue.push_back(n);
                }
            }
        }
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bottom_of_a_u_bend_is_a_pocket_and_its_outlet_drains() {
        // A U: two posts on a floor shelf, the sink below the shelf's right end.
        let domain = Aabb::from_corners(Vec2::ZERO, Vec2::new(2.0, 2.0));
        let walls = vec![
            Aabb::from_corners(Vec2::new(0.0, 0.8), Vec2::new(1.6, 0.85)),
            Aabb::from_corners(Vec2::new(0.3, 0.85), Vec2::new(0.35, 1.5)),
            Aabb::from_corners(Vec2::new(1.0, 0.85), Vec2::new(1.05, 1.5)),
        ];
        let set = WallSet::new(domain, walls, 0.05, 0.0125);
        let sink = [Aabb::from_corners(Vec2::new(0.0, 0.0), Vec2::new(2.0, 0.2))];
        let map = Pockets::build(&set, &sink, 0.025, None);
        assert!(map.is_for(&set, &sink));
        assert!(map.trapped(Vec2::new(0.6, 0.9)), "the bottom of the U");
        assert!(!map.trapped(Vec2::new(0.6, 1.7)), "above the U's rim water spills over");
        assert!(!map.trapped(Vec2::new(1.8, 1.0)), "beside the shelf it falls to the sink");
        assert!(!map.trapped(Vec2::new(1.2, 0.9)), "right of the U it runs off the shelf's end");
        assert!(Pockets::reachable(&set, &sink, Vec2::new(0.6, 1.2), 0.025), "filled up, it spills out");
        // Sealed in a box: neither.
        let boxed = vec![
            Aabb::from_corners(Vec2::new(0.5, 1.0), Vec2::new(1.5, 1.05)),
            Aabb::from_corners(Vec2::new(0.5, 1.5), Vec2::new(1.5, 1.55)),
            Aabb::from_corners(Vec2::new(0.5, 1.0), Vec2::new(0.55, 1.55)),
            Aabb::from_corners(Vec2::new(1.45, 1.0), Vec2::new(1.5, 1.55)),
        ];
        let set = WallSet::new(domain, boxed, 0.05, 0.0125);
        assert!(!Pockets::reachable(&set, &sink, Vec2::new(1.0, 1.25), 0.025));
        assert!(Pockets::build(&set, &sink, 0.025, None).trapped(Vec2::new(1.0, 1.25)));
    }
}
