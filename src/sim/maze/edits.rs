//! What a player does to a laid-out maze: toggle one of its walls (the border's too, entry and
//! exit included), draw a wall rectangle, or cut away whatever wall lies under a rectangle; and
//! the maze as built, the passages the walls really leave, which its statistics are taken on.
//!
//! Toggles change the maze's grid; draws and erasures are painted, in order, over the walls the
//! grid lays out. So a toggle after an erasure restores the wall the grid gives, and the earlier
//! erasure still cuts it: every edit is a pure function of the ones before.

use super::Maze;
use super::layout::MazeLayout;
use crate::sim::geom::Aabb;
use glam::Vec2;
use serde::{Deserialize, Serialize};

/// An edge of a maze's grid, the border included: a slot a wall may stand in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Edge {
    /// The top edge of cell (col, row); row `height` is the bottom border.
    Horizontal {
        /// Column, from the left.
        col: u32,
        /// Row, from the top.
        row: u32,
    },
    /// The left edge of cell (col, row); column `width` is the right border.
    Vertical {
        /// Column, from the left.
        col: u32,
        /// Row, from the top.
        row: u32,
    },
}

/// A change a player makes to a laid-out maze.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Edit {
    /// Removes the wall on this edge, or restores it.
    Toggle(Edge),
    /// Adds a wall rectangle (m); zero thickness allowed.
    Draw(Aabb),
    /// Cuts away whatever wall lies under this rectangle (m); a wall cut through leaves the
    /// pieces around it.
    Erase(Aabb),
}

impl Maze {
    /// Edges in all, the border included.
    pub fn edge_count(&self) -> usize {
        (self.height + 1) * self.width + self.height * (self.width + 1)
    }

    /// The edge's index among [`Self::edge_count`]: horizontal edges row by row, then vertical
    /// ones (`None` for an edge outside this maze).
    pub fn edge_index(&self, e: Edge) -> Option<usize> {
        let (w, h) = (self.width, self.height);
        match e {
            Edge::Horizontal { col, row } if (col as usize) < w && (row as usize) <= h => {
                Some(row as usize * w + col as usize)
            }
            Edge::Vertical { col, row } if (col as usize) <= w && (row as usize) < h => {
                Some((h + 1) * w + row as usize * (w + 1) + col as usize)
            }
            _ => None,
        }
    }

    /// The edge of index `k` (see [`Self::edge_index`]).
    pub fn edge_at(&self, k: usize) -> Option<Edge> {
        let (w, h) = (self.width, self.height);
        let horizontal = (h + 1) * w;
        if k < horizontal {
            return Some(Edge::Horizontal { col: (k % w) as u32, row: (k / w) as u32 });
        }
        let k = k - horizontal;
        (k < h * (w + 1)).then(|| Edge::Vertical { col: (k % (w + 1)) as u32, row: (k / (w + 1)) as u32 })
    }

    /// Whether a wall stands on edge `e` (false for an edge outside the maze).
    pub fn wall(&self, e: Edge) -> bool {
        match (e, self.edge_index(e)) {
            (Edge::Horizontal { .. }, Some(k)) => self.horizontal[k],
            (Edge::Vertical { .. }, Some(k)) => self.vertical[k - (self.height + 1) * self.width],
            _ => false,
        }
    }

    /// Removes the wall on `e` or restores it; false (and no change) for an edge outside.
    pub fn toggle(&mut self, e: Edge) -> bool {
        let horizontal = (self.height + 1) * self.width;
        match (e, self.edge_index(e)) {
            (Edge::Horizontal { .. }, Some(k)) => self.horizontal[k] = !self.horizontal[k],
            (Edge::Vertical { .. }, Some(k)) => self.vertical[k - horizontal] = !self.vertical[k - horizontal],
            _ => return false,
        }
        true
    }

    /// The cells an edge lies between, as indices row * width + col (`None` on the border side).
    pub fn edge_cells(&self, e: Edge) -> (Option<usize>, Option<usize>) {
        let (w, h) = (self.width, self.height);
        match e {
            Edge::Horizontal { col, row } => {
                let (c, r) = (col as usize, row as usize);
                ((r > 0).then(|| (r - 1) * w + c), (r < h).then(|| r * w + c))
            }
            Edge::Vertical { col, row } => {
                let (c, r) = (col as usize, row as usize);
                ((c > 0).then(|| r * w + c - 1), (c < w).then(|| r * w + c))
            }
        }
    }

    /// This maze as `walls` (laid out by `layout`) really build it: an edge holds a wall unless
    /// the walls leave a gap of at least `gap` metres along it, where water can pass. What the
    /// statistics of an edited maze are taken on.
    pub fn as_built(&self, layout: &MazeLayout, walls: &[Aabb], gap: f32) -> Maze {
        let buckets = Buckets::new(self, layout, walls);
        self.built_from(layout, walls, gap, |e| buckets.near(e))
    }

    /// `as_built`, testing each edge against the walls `near` names for it (any that may touch
    /// its line; more, or repeated, change nothing but the time).
    fn built_from<I: Iterator<Item = usize>>(
        &self,
        layout: &MazeLayout,
        walls: &[Aabb],
        gap: f32,
        near: impl Fn(Edge) -> I,
    ) -> Maze {
        let mut built = self.clone();
        // One buffer for every edge's intervals: this runs after every edit, within the frame.
        let mut covered: Vec<(f32, f32)> = Vec::new();
        for k in 0..self.edge_count() {
            let Some(e) = self.edge_at(k) else { continue };
            let (line, along) = layout.edge_line(e);
            covered.clear();
            for w in near(e).map(|i| &walls[i]) {
                let (lo, hi, across) = if along == 0 {
                    (w.min.x, w.max.x, (w.min.y, w.max.y))
                } else {
                    (w.min.y, w.max.y, (w.min.x, w.max.x))
                };
                if across.0 <= line.0 && line.0 <= across.1 {
                    let (a, b) = (lo.max(line.1), hi.min(line.2));
                    if a < b {
                        covered.push((a, b));
                    }
                }
            }
            let open = widest_gap(line.1, line.2, &mut covered) >= gap;
            if built.wall(e) == open {
                built.toggle(e);
            }
        }
        built
    }
}

/// The longest stretch of `lo..hi` no interval of `covered` covers.
fn widest_gap(lo: f32, hi: f32, covered: &mut [(f32, f32)]) -> f32 {
    covered.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (mut reach, mut widest) = (lo, 0.0f32);
    for &(a, b) in covered.iter() {
        widest = widest.max(a - reach);
        reach = reach.max(b);
    }
    widest.max(hi - reach)
}

/// The walls near each maze cell, so testing an edge visits only the walls around it.
struct Buckets {
    width: usize,
    height: usize,
    start: Vec<u32>,
    items: Vec<u32>,
}

impl Buckets {
    fn new(maze: &Maze, layout: &MazeLayout, walls: &[Aabb]) -> Self {
        let (w, h) = (maze.width + 2, maze.height + 2);
        // A cell one beyond the grid on each side holds what lies outside it.
        let bucket = |p: Vec2| {
            let c = ((p.x - layout.origin.x) / layout.cell_size).floor() + 1.0;
            let r = ((layout.origin.y - p.y) / layout.cell_size).floor() + 1.0;
            let clamp = |v: f32, n: usize| if v.is_finite() { v.clamp(0.0, (n - 1) as f32) as usize } else { 0 };
            (clamp(c, w), clamp(r, h))
        };
        let cells = |r: &Aabb| {
            let (c0, r0) = bucket(Vec2::new(r.min.x, r.max.y));
            let (c1, r1) = bucket(Vec2::new(r.max.x, r.min.y));
            (c0..=c1, r0..=r1)
        };
        let mut count = vec![0u32; w * h + 1];
        for r in walls {
            let (cs, rs) = cells(r);
            for row in rs {
                for col in cs.clone() {
                    count[row * w + col + 1] += 1;
                }
            }
        }
        for k in 1..count.len() {
            count[k] += count[k - 1];
        }
        let mut cursor = count.clone();
        let mut items = vec![0u32; *count.last().unwrap_or(&0) as usize];
        for (i, r) in walls.iter().enumerate() {
            let (cs, rs) = cells(r);
            for row in rs {
                for col in cs.clone() {
                    items[cursor[row * w + col] as usize] = i as u32;
                    cursor[row * w + col] += 1;
                }
            }
        }
        Self { width: w, height: h, start: count, items }
    }

    /// The walls in the buckets edge `e`'s line can touch (a wall may come more than once): the
    /// line lies on a bucket boundary, so the buckets on both sides of it, along its cell and
    /// one beyond each end, where a wall touching the line's end sits.
    fn near(&self, e: Edge) -> impl Iterator<Item = usize> + '_ {
        let (w, h) = (self.width, self.height);
        let (rows, cols) = match e {
            // Bucket coordinates: one more than the maze's, for the outside row and column.
            Edge::Horizontal { col, row } => {
                let (c, r) = (col as usize + 1, row as usize + 1);
                (r - 1..=r.min(h - 1), c - 1..=(c + 1).min(w - 1))
            }
            Edge::Vertical { col, row } => {
                let (c, r) = (col as usize + 1, row as usize + 1);
                (r - 1..=(r + 1).min(h - 1), c - 1..=c.min(w - 1))
            }
        };
        rows.flat_map(move |r| {
            let span = self.start[r * w + cols.start()] as usize..self.start[r * w + cols.end() + 1] as usize;
            self.items[span].iter().map(|&i| i as usize)
        })
    }
}

/// `wall` less the open rectangle `hole`: the pieces left around it (none when the hole covers
/// it, the wall itself when they do not overlap). Zero-thickness walls are cut like any other.
pub fn cut(wall: Aabb, hole: Aabb) -> Vec<Aabb> {
    let overlaps = |a0: f32, a1: f32, b0: f32, b1: f32| a0 < b1 && b0 < a1 || (a0 == a1 && b0 < a0 && a0 < b1);
    if !(overlaps(wall.min.x, wall.max.x, hole.min.x, hole.max.x)
        && overlaps(wall.min.y, wall.max.y, hole.min.y, hole.max.y))
    {
        return vec![wall];
    }
    let mut pieces = Vec::new();
    let (x0, x1) = (wall.min.x.max(hole.min.x), wall.max.x.min(hole.max.x));
    if wall.min.x < hole.min.x {
        pieces.push(Aabb { min: wall.min, max: Vec2::new(hole.min.x, wall.max.y) });
    }
    if wall.max.x > hole.max.x {
        pieces.push(Aabb { min: Vec2::new(hole.max.x, wall.min.y), max: wall.max });
    }
    if wall.min.y < hole.min.y {
        pieces.push(Aabb { min: Vec2::new(x0, wall.min.y), max: Vec2::new(x1, hole.min.y) });
    }
    if wall.max.y > hole.max.y {
        pieces.push(Aabb { min: Vec2::new(x0, hole.max.y), max: Vec2::new(x1, wall.max.y) });
    }
    pieces
}

/// `walls` with the draws and erasures among `edits` painted over them in order (toggles are
/// the grid's, and are skipped here). Each erasure visits only the walls near it, through a grid
/// of `cell`-metre buckets, so a long list of edits over a big maze stays quick.
pub fn paint(walls: Vec<Aabb>, edits: &[Edit], cell: f32) -> Vec<Aabb> {
    if !edits.iter().any(|e| matches!(e, Edit::Erase(_))) {
        let mut walls = walls;
        walls.extend(edits.iter().filter_map(|e| if let Edit::Draw(r) = e { Some(*r) } else { None }));
        return walls;
    }
    let mut index = Index::new(cell);
    for w in walls {
        index.insert(w);
    }
    for edit in edits {
        match *edit {
            Edit::Toggle(_) => {}
            Edit::Draw(r) => index.insert(r),
            Edit::Erase(hole) => {
                for k in index.near(hole) {
                    if let Some(w) = index.walls[k] {
                        let pieces = cut(w, hole);
                        if pieces != [w] {
                            index.walls[k] = None;
                            pieces.into_iter().for_each(|p| index.insert(p));
                        }
                    }
                }
            }
        }
    }
    index.walls.into_iter().flatten().collect()
}

/// Walls in buckets of a uniform grid, for [`paint`]: each wall is listed in every bucket its
/// rectangle touches, and a cut-away wall leaves a hole (`None`) where it was.
struct Index {
    inv_cell: f32,
    walls: Vec<Option<Aabb>>,
    buckets: std::collections::HashMap<(i32, i32), Vec<usize>>,
}

impl Index {
    fn new(cell: f32) -> Self {
        let cell = if cell.is_finite() && cell > 0.0 { cell } else { 1.0 };
        Self { inv_cell: 1.0 / cell, walls: Vec::new(), buckets: std::collections::HashMap::new() }
    }

    /// The buckets a rectangle touches (a non-finite one, the bucket at the origin).
    fn span(&self, r: Aabb) -> (std::ops::RangeInclusive<i32>, std::ops::RangeInclusive<i32>) {
        let at = |v: f32| {
            let b = (v * self.inv_cell).floor();
            if b.is_finite() { b.clamp(-1e6, 1e6) as i32 } else { 0 }
        };
        let (x0, x1, y0, y1) = (at(r.min.x), at(r.max.x), at(r.min.y), at(r.max.y));
        (x0.min(x1)..=x1.max(x0), y0.min(y1)..=y1.max(y0))
    }

    fn insert(&mut self, r: Aabb) {
        let k = self.walls.len();
        self.walls.push(Some(r));
        let (xs, ys) = self.span(r);
        for y in ys {
            for x in xs.clone() {
                self.buckets.entry((x, y)).or_default().push(k);
            }
        }
    }

    /// The walls listed in the buckets `r` touches, each once, in the order they were added.
    fn near(&self, r: Aabb) -> Vec<usize> {
        let (xs, ys) = self.span(r);
        let mut found: Vec<usize> = ys
            .flat_map(|y| xs.clone().map(move |x| (x, y)))
            .filter_map(|b| self.buckets.get(&b))
            .flatten()
            .copied()
            .collect();
        found.sort_unstable();
        found.dedup();
        found
    }
}

/// The point of the grid of `step` metres from `domain`'s lower corner nearest `p`, among those
/// inside `domain`: always a whole number of steps from the corner, computed the same way every
/// time, so a position snapped once snaps to itself. A non-finite `p` lands on the corner.
pub fn on_grid(p: Vec2, domain: Aabb, step: f32) -> Vec2 {
    if !(step > 0.0 && step.is_finite()) {
        return p.clamp(domain.min, domain.max);
    }
    let last = (domain.size() / step).floor().max(Vec2::ZERO);
    let k = ((p - domain.min) / step).round();
    let k = Vec2::new(if k.x.is_finite() { k.x } else { 0.0 }, if k.y.is_finite() { k.y } else { 0.0 });
    domain.min + k.clamp(Vec2::ZERO, last) * step
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::maze::MazeSettings;

    fn layout() -> MazeLayout {
        MazeLayout { cell_size: 0.25, wall_thickness: 0.05, origin: Vec2::new(0.025, 1.5) }
    }

    #[test]
    fn edges_number_every_slot_once_and_toggle_both_ways() {
        let mut maze = Maze::generate(&MazeSettings { width: 5, height: 3, ..MazeSettings::default() });
        let n = maze.edge_count();
        assert_eq!(n, 4 * 5 + 3 * 6);
        for k in 0..n {
            let e = maze.edge_at(k).unwrap();
            assert_eq!(maze.edge_index(e), Some(k));
            let before = maze.wall(e);
            assert!(maze.toggle(e));
            assert_eq!(maze.wall(e), !before);
            maze.toggle(e);
        }
        assert_eq!(maze.edge_at(n), None);
        let outside = Edge::Vertical { col: 6, row: 0 };
        assert!(!maze.toggle(outside) && !maze.wall(outside));
        // The entry is a border edge like any other.
        let entry = Edge::Horizontal { col: maze.entry as u32, row: 0 };
        assert!(!maze.wall(entry));
    }

    #[test]
    fn a_cut_leaves_exactly_the_wall_outside_the_hole() {
        let wall = Aabb::from_corners(Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.1));
        let hole = Aabb::from_corners(Vec2::new(0.4, -1.0), Vec2::new(0.6, 1.0));
        let pieces = cut(wall, hole);
        assert_eq!(pieces.len(), 2);
        let area: f32 = pieces.iter().map(Aabb::area).sum();
        assert!((area - 0.08).abs() < 1e-6, "{area}");
        // A hole inside a wall leaves four pieces around it, of the right area.
        let inner = Aabb::from_corners(Vec2::new(0.2, 0.02), Vec2::new(0.3, 0.05));
        let pieces = cut(wall, inner);
        assert_eq!(pieces.len(), 4);
        let area: f32 = pieces.iter().map(Aabb::area).sum();
        assert!((area - (0.1 - 0.003)).abs() < 1e-6, "{area}");
        // Touching is not cutting; a hole over the wall takes it all.
        assert_eq!(cut(wall, Aabb::from_corners(Vec2::new(1.0, 0.0), Vec2::new(2.0, 1.0))), vec![wall]);
        assert!(cut(wall, Aabb::from_corners(Vec2::splat(-1.0), Vec2::splat(2.0))).is_empty());
        // A zero-thickness wall is cut along its length.
        let thin = Aabb::from_corners(Vec2::new(0.5, 0.0), Vec2::new(0.5, 1.0));
        let pieces = cut(thin, Aabb::from_corners(Vec2::new(0.4, 0.3), Vec2::new(0.6, 0.4)));
        assert_eq!(pieces.len(), 2);
        assert!(pieces.iter().all(|p| p.min.x == 0.5 && p.max.x == 0.5));
    }

    #[test]
    fn painting_through_the_index_cuts_what_a_plain_pass_cuts() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
        let maze = Maze::generate(&MazeSettings { width: 8, height: 8, ..MazeSettings::default() });
        let walls = maze.wall_rects(&layout());
        let mut edits = Vec::new();
        for _ in 0..60 {
            let at = Vec2::new(rng.random_range(0.0..2.2), rng.random_range(-0.6..1.6));
            let r = Aabb::from_corners(at, at + Vec2::new(rng.random_range(0.0..0.4), rng.random_range(0.0..0.4)));
            edits.push(if rng.random_bool(0.7) { Edit::Erase(r) } else { Edit::Draw(r) });
        }
        let mut plain = walls.clone();
        for e in &edits {
            match *e {
                Edit::Draw(r) => plain.push(r),
                Edit::Erase(h) => plain = plain.into_iter().flat_map(|w| cut(w, h)).collect(),
                Edit::Toggle(_) => {}
            }
        }
        let key = |v: &mut Vec<Aabb>| {
            v.sort_by(|a, b| {
                a.min
                    .x
                    .total_cmp(&b.min.x)
                    .then(a.min.y.total_cmp(&b.min.y))
                    .then(a.max.x.total_cmp(&b.max.x))
                    .then(a.max.y.total_cmp(&b.max.y))
            })
        };
        let (mut a, mut b) = (paint(walls, &edits, 0.25), plain);
        key(&mut a);
        key(&mut b);
        assert_eq!(a, b);
    }

    #[test]
    fn the_maze_as_built_follows_the_walls_not_the_grid() {
        let maze = Maze::generate(&MazeSettings { width: 6, height: 4, ..MazeSettings::default() });
        let layout = layout();
        let walls = maze.wall_rects(&layout);
        // As laid out, it is the grid.
        assert_eq!(maze.as_built(&layout, &walls, 0.05), maze);
        // Erase the middle of a standing inner wall: the built maze opens it.
        let e = (0..maze.edge_count())
            .filter_map(|k| maze.edge_at(k))
            .find(|&e| maze.wall(e) && matches!(maze.edge_cells(e), (Some(_), Some(_))))
            .unwrap();
        let hole = layout.edge_rect(e).inflate(0.01);
        let built = maze.as_built(&layout, &paint(walls.clone(), &[Edit::Erase(hole)], 0.25), 0.05);
        assert!(!built.wall(e));
        // A wall drawn across an open edge closes it.
        let open = (0..maze.edge_count()).filter_map(|k| maze.edge_at(k)).find(|&e| !maze.wall(e)).unwrap();
        let built = maze.as_built(&layout, &paint(walls, &[Edit::Draw(layout.edge_rect(open))], 0.25), 0.05);
        assert!(built.wall(open));
    }

    #[test]
    fn the_buckets_find_what_every_wall_finds() {
        use rand::{RngExt, SeedableRng};
        // Cells whose edges round (0.1 m has no exact binary form), as the pour scene's do.
        let layout = MazeLayout { cell_size: 0.1, wall_thickness: 0.02, origin: Vec2::new(0.03, 0.47) };
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for seed in 0..200 {
            let maze = Maze::generate(&MazeSettings { width: 6, height: 4, seed, ..MazeSettings::default() });
            let mut walls = maze.wall_rects(&layout);
            walls.retain(|_| rng.random_bool(0.7));
            // Walls touching an edge's line from either side or lying on it, from one of its ends
            // or both, and walls anywhere.
            for _ in 0..rng.random_range(0..12) {
                let e = maze.edge_at(rng.random_range(0..maze.edge_count())).unwrap();
                let ((at, lo, hi), along) = layout.edge_line(e);
                let (t, cut) = ([0.0, 0.005, 0.05][rng.random_range(0..3)], rng.random_range(0.0..0.1));
                let (a0, a1) = match rng.random_range(0..3) {
                    0 => (lo - cut, lo + cut),
                    1 => (hi - cut, hi + cut),
                    _ => (lo + cut * 0.1, hi - cut * 0.1),
                };
                let (b0, b1) = [(at - t, at), (at, at + t), (at, at)][rng.random_range(0..3)];
                let (min, max) = if along == 0 {
                    (Vec2::new(a0, b0), Vec2::new(a1, b1))
                } else {
                    (Vec2::new(b0, a0), Vec2::new(b1, a1))
                };
                walls.push(Aabb { min, max });
            }
            for _ in 0..rng.random_range(0..4) {
                let p = Vec2::new(rng.random_range(-0.2..1.8), rng.random_range(0.3..1.7));
                walls
                    .push(Aabb::from_corners(p, p + Vec2::new(rng.random_range(0.0..0.6), rng.random_range(0.0..0.6))));
            }
            let every = maze.built_from(&layout, &walls, 0.02, |_| 0..walls.len());
            assert_eq!(maze.as_built(&layout, &walls, 0.02), every, "seed {seed}");
        }
    }
}
