//! The seed's procedural maze: a W × H grid of cells with a fixed outer frame, an entry carved in
//! the top border and an exit in the bottom one, and inner walls drawn in a loop where a random
//! draw below the threshold leaves a wall out (horizontal walls get a bias, to encourage the water
//! downward). Two perfect-maze algorithms stand beside it for comparison.
//!
//! Reproducible on every machine: a `u64` seed, ChaCha8, integer comparisons and a fixed wall
//! order. Rows count from the top (row 0) and columns from the left.

use super::geom::Aabb;
use super::scene::{Emitter, Scene, Sink, SolverKind, SolverSettings};
use glam::Vec2;
use rand::{Rng, RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use std::collections::VecDeque;
use std::fmt;

/// Smallest and largest grid side, in cells.
pub const SIZE_RANGE: std::ops::RangeInclusive<u32> = 2..=200;

/// How the inner walls are chosen.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum MazeAlgorithm {
    /// The seed's: each inner wall is left out when a draw falls below the threshold.
    #[default]
    Threshold,
    /// A perfect maze by randomised depth-first search; the threshold then opens extra walls.
    Backtracker,
    /// A perfect maze by Kruskal's algorithm with the walls between vertically adjacent cells
    /// taken first (vertical passages); the threshold then opens extra walls.
    Kruskal,
}

impl MazeAlgorithm {
    /// Every algorithm, by name.
    pub const ALL: [(&'static str, MazeAlgorithm); 3] =
        [("threshold", Self::Threshold), ("backtracker", Self::Backtracker), ("kruskal", Self::Kruskal)];

    /// The algorithm called `name`, or a one-line error.
    pub fn parse(name: &str) -> Result<Self, String> {
        Self::ALL.iter().find(|(n, _)| *n == name).map(|(_, a)| *a).ok_or_else(|| {
            let names: Vec<&str> = Self::ALL.iter().map(|(n, _)| *n).collect();
            format!("unknown maze algorithm '{name}' (expected one of {})", names.join(", "))
        })
    }
}

/// What to generate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MazeSettings {
    /// How inner walls are chosen. Default: threshold.
    pub algorithm: MazeAlgorithm,
    /// Cells across (2..=200). Default: 12.
    pub width: u32,
    /// Cells down (2..=200). Default: 12.
    pub height: u32,
    /// Chance (0..=1) that an inner wall is left out (opened). Default: 0.35.
    pub threshold: f32,
    /// Added to the threshold of horizontal walls to encourage down-flow (−1..=1). Default: 0.15.
    pub bias: f32,
    /// Random seed. Default: 1.
    pub seed: u64,
    /// Remove the fewest walls needed to join entry and exit. Default: true.
    pub guarantee_path: bool,
}

impl Default for MazeSettings {
    fn default() -> Self {
        Self {
            algorithm: MazeAlgorithm::Threshold,
            width: 12,
            height: 12,
            threshold: 0.35,
            bias: 0.15,
            seed: 1,
            guarantee_path: true,
        }
    }
}

impl MazeSettings {
    /// Checks every value; the message names the first bad one.
    pub fn validate(&self) -> Result<(), String> {
        for (name, v) in [("width", self.width), ("height", self.height)] {
            if !SIZE_RANGE.contains(&v) {
                return Err(format!(
                    "maze {name} must be within {}..={}, got {v}",
                    SIZE_RANGE.start(),
                    SIZE_RANGE.end()
                ));
            }
        }
        if !(0.0..=1.0).contains(&self.threshold) {
            return Err(format!("maze threshold must be within 0..=1, got {}", self.threshold));
        }
        if !(-1.0..=1.0).contains(&self.bias) {
            return Err(format!("maze bias must be within -1..=1, got {}", self.bias));
        }
        Ok(())
    }
}

/// A generated maze: which cell edges hold a wall.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Maze {
    /// Cells across.
    pub width: usize,
    /// Cells down.
    pub height: usize,
    /// `horizontal[row * width + col]`: a wall on the top edge of cell (col, row); row `height`
    /// is the bottom border.
    pub horizontal: Vec<bool>,
    /// `vertical[row * (width + 1) + col]`: a wall on the left edge of cell (col, row); column
    /// `width` is the right border.
    pub vertical: Vec<bool>,
    /// Column of the opening in the top border.
    pub entry: usize,
    /// Column of the opening in the bottom border.
    pub exit: usize,
}

/// An inner wall, by the cell it borders from above or from the left.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Edge {
    /// Top edge of (col, row), row ≥ 1: between (col, row − 1) and (col, row).
    Horizontal(usize, usize),
    /// Left edge of (col, row), col ≥ 1: between (col − 1, row) and (col, row).
    Vertical(usize, usize),
}

/// A threshold in 0..=1 as a bound on a uniform u32 draw: the draw is below it with that chance.
fn draw_bound(p: f32) -> u64 {
    (f64::from(p.clamp(0.0, 1.0)) * 4_294_967_296.0) as u64
}

/// Whether a fresh u32 draw falls below `bound` (see [`draw_bound`]).
fn below(rng: &mut ChaCha8Rng, bound: u64) -> bool {
    u64::from(rng.next_u32()) < bound
}

impl Maze {
    /// A maze by `settings` (which must validate).
    pub fn generate(settings: &MazeSettings) -> Self {
        let (w, h) = (settings.width as usize, settings.height as usize);
        let mut rng = ChaCha8Rng::seed_from_u64(settings.seed);
        let entry = rng.random_range(0..w);
        let exit = rng.random_range(0..w);
        let mut maze = Maze {
            width: w,
            height: h,
            horizontal: vec![true; (h + 1) * w],
            vertical: vec![true; h * (w + 1)],
            entry,
            exit,
        };
        maze.horizontal[entry] = false;
        maze.horizontal[h * w + exit] = false;
        let open_h = draw_bound(settings.threshold + settings.bias);
        let open_v = draw_bound(settings.threshold);
        match settings.algorithm {
            MazeAlgorithm::Threshold => {
                for edge in maze.inner_edges() {
                    let bound = if matches!(edge, Edge::Horizontal(..)) { open_h } else { open_v };
                    if below(&mut rng, bound) {
                        maze.set(edge, false);
                    }
                }
            }
            MazeAlgorithm::Backtracker | MazeAlgorithm::Kruskal => {
                if settings.algorithm == MazeAlgorithm::Backtracker {
                    maze.carve_backtracker(&mut rng);
                } else {
                    maze.carve_kruskal(&mut rng, settings.bias);
                }
                // Loops: open a share of what the perfect maze left standing.
                for edge in maze.inner_edges() {
                    let bound = if matches!(edge, Edge::Horizontal(..)) { open_h } else { open_v };
                    if maze.has(edge) && below(&mut rng, bound) {
                        maze.set(edge, false);
                    }
                }
            }
        }
        if settings.guarantee_path {
            maze.open_path();
        }
        maze
    }

    /// Every inner wall in a fixed order: horizontal rows top to bottom, then vertical columns.
    fn inner_edges(&self) -> Vec<Edge> {
        let (w, h) = (self.width, self.height);
        let horizontal = (1..h).flat_map(move |row| (0..w).map(move |col| Edge::Horizontal(col, row)));
        let vertical = (0..h).flat_map(move |row| (1..w).map(move |col| Edge::Vertical(col, row)));
        horizontal.chain(vertical).collect()
    }

    fn has(&self, e: Edge) -> bool {
        match e {
            Edge::Horizontal(c, r) => self.horizontal[r * self.width + c],
            Edge::Vertical(c, r) => self.vertical[r * (self.width + 1) + c],
        }
    }

    fn set(&mut self, e: Edge, wall: bool) {
        match e {
            Edge::Horizontal(c, r) => self.horizontal[r * self.width + c] = wall,
            Edge::Vertical(c, r) => self.vertical[r * (self.width + 1) + c] = wall,
        }
    }

    /// The cells on either side of an inner wall, as indices row * width + col.
    fn sides(&self, e: Edge) -> (usize, usize) {
        let w = self.width;
        match e {
            Edge::Horizontal(c, r) => ((r - 1) * w + c, r * w + c),
            Edge::Vertical(c, r) => (r * w + c - 1, r * w + c),
        }
    }

    /// The inner walls around a cell with the neighbour across each, down first so searches
    /// that take the first best option lean downward.
    fn around(&self, cell: usize) -> impl Iterator<Item = (Edge, usize)> + '_ {
        let (w, h) = (self.width, self.height);
        let (c, r) = (cell % w, cell / w);
        let down = (r + 1 < h).then(|| (Edge::Horizontal(c, r + 1), cell + w));
        let left = (c > 0).then(|| (Edge::Vertical(c, r), cell - 1));
        let right = (c + 1 < w).then(|| (Edge::Vertical(c + 1, r), cell + 1));
        let up = (r > 0).then(|| (Edge::Horizontal(c, r), cell - w));
        [down, left, right, up].into_iter().flatten()
    }

    /// Randomised depth-first search from the entry cell (iterative, so 200 × 200 is safe).
    fn carve_backtracker(&mut self, rng: &mut ChaCha8Rng) {
        let mut seen = vec![false; self.width * self.height];
        let mut stack = vec![self.entry];
        seen[self.entry] = true;
        while let Some(&cell) = stack.last() {
            let options: Vec<(Edge, usize)> = self.around(cell).filter(|&(_, n)| !seen[n]).collect();
            if options.is_empty() {
                stack.pop();
                continue;
            }
            let (edge, next) = options[rng.random_range(0..options.len())];
            self.set(edge, false);
            seen[next] = true;
            stack.push(next);
        }
    }

    /// Kruskal's algorithm over randomly weighted walls; walls between vertically adjacent cells
    /// weigh `bias` less, so vertical passages are carved first.
    fn carve_kruskal(&mut self, rng: &mut ChaCha8Rng, bias: f32) {
        let lift = draw_bound(bias.abs()) as i64 * i64::from(bias.signum() as i32);
        let mut edges: Vec<(i64, Edge)> = self
            .inner_edges()
            .into_iter()
            .map(|e| {
                let weight = i64::from(rng.next_u32());
                (if matches!(e, Edge::Horizontal(..)) { weight - lift } else { weight }, e)
            })
            .collect();
        // Integer keys and a stable sort keep the order identical on every machine.
        edges.sort_by_key(|&(weight, _)| weight);
        let mut sets = DisjointSets::new(self.width * self.height);
        for (_, e) in edges {
            let (a, b) = self.sides(e);
            if sets.union(a, b) {
                self.set(e, false);
            }
        }
    }

    /// Removes the fewest walls that join the entry to the exit: a 0–1 breadth-first search in
    /// which crossing a wall costs one, exploring downward moves first so ties keep the flow
    /// going down. Leaves a maze that already connects them unchanged.
    fn open_path(&mut self) {
        let n = self.width * self.height;
        let (start, goal) = (self.entry, (self.height - 1) * self.width + self.exit);
        let mut cost = vec![usize::MAX; n];
        let mut via: Vec<Option<(Edge, usize)>> = vec![None; n];
        let mut queue = VecDeque::from([start]);
        cost[start] = 0;
        while let Some(cell) = queue.pop_front() {
            for (edge, next) in self.around(cell) {
                let step = usize::from(self.has(edge));
                if cost[cell] + step < cost[next] {
                    cost[next] = cost[cell] + step;
                    via[next] = Some((edge, cell));
                    if step == 0 { queue.push_front(next) } else { queue.push_back(next) }
                }
            }
        }
        let mut cell = goal;
        while let Some((edge, prev)) = via[cell] {
            self.set(edge, false);
            cell = prev;
        }
    }

    /// Open neighbours of a cell.
    fn passages(&self, cell: usize) -> impl Iterator<Item = usize> + '_ {
        self.around(cell).filter(|&(e, _)| !self.has(e)).map(|(_, n)| n)
    }

    /// Statistics of the maze as water sees it.
    pub fn stats(&self) -> MazeStats {
        let n = self.width * self.height;
        let (start, goal) = (self.entry, (self.height - 1) * self.width + self.exit);
        // Breadth-first search from the entry through open passages.
        let mut dist = vec![usize::MAX; n];
        let mut parent = vec![usize::MAX; n];
        let mut queue = VecDeque::from([start]);
        dist[start] = 0;
        while let Some(cell) = queue.pop_front() {
            for next in self.passages(cell) {
                if dist[next] == usize::MAX {
                    dist[next] = dist[cell] + 1;
                    parent[next] = cell;
                    queue.push_back(next);
                }
            }
        }
        let reachable = dist.iter().filter(|&&d| d != usize::MAX).count();
        let solvable = dist[goal] != usize::MAX;
        let (path_cells, uphill) = if solvable {
            let mut uphill = 0;
            let mut cell = goal;
            while cell != start {
                let prev = parent[cell];
                uphill += usize::from(cell / self.width < prev / self.width);
                cell = prev;
            }
            (dist[goal] + 1, uphill)
        } else {
            (0, 0)
        };
        // Openings per cell: inner passages plus the entry and exit in the border.
        let openings =
            |cell: usize| self.passages(cell).count() + usize::from(cell == start) + usize::from(cell == goal);
        let dead_ends = (0..n).filter(|&c| openings(c) == 1).count();
        let open: Vec<Edge> = self.inner_edges().into_iter().filter(|&e| !self.has(e)).collect();
        let passages = open.len();
        let mut sets = DisjointSets::new(n);
        for &e in &open {
            let (a, b) = self.sides(e);
            sets.union(a, b);
        }
        let components = (0..n).filter(|&c| sets.find(c) == c).count();
        MazeStats {
            solvable,
            path_length: path_cells,
            tortuosity: if solvable { path_cells as f32 / self.height as f32 } else { 0.0 },
            uphill_steps: uphill,
            dead_ends_percent: 100.0 * dead_ends as f32 / n as f32,
            reachable_percent: 100.0 * reachable as f32 / n as f32,
            // The cycle count of the passage graph: E − V + C.
            loops: passages + components - n,
        }
    }

    /// A 64-bit FNV-1a hash of the layout: pins the generator's output in tests.
    pub fn layout_hash(&self) -> u64 {
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        let bytes = [self.width as u64, self.height as u64, self.entry as u64, self.exit as u64];
        for b in bytes
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .chain(self.horizontal.iter().chain(&self.vertical).map(|&w| u8::from(w)))
        {
            h = (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
        }
        h
    }
}

/// Where a maze sits in the world (m, y up).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct MazeLayout {
    /// Edge of a cell (m).
    pub cell_size: f32,
    /// Thickness of every wall (m): at least the kernel support, so no pressure reaches through.
    pub wall_thickness: f32,
    /// World position of the top-left corner of cell (0, 0) (m).
    pub origin: Vec2,
}

/// Particles the pour scene keeps live unless asked otherwise.
pub const POUR_PARTICLES: usize = 3000;

/// How many live particles the pour scene may be asked for.
pub const POUR_PARTICLE_RANGE: std::ops::RangeInclusive<usize> = 1..=200_000;

/// Cell edge of the pour scene (m).
pub const POUR_CELL: f32 = 0.25;
/// Particle spacing of the pour scene (m); h = 2 dx equals the wall thickness.
pub const POUR_SPACING: f32 = 0.025;
/// Free space above the maze for the emitter, and below it for the sink (m).
const POUR_TOP: f32 = 0.75;
const POUR_BOTTOM: f32 = 0.5;

impl MazeLayout {
    /// The pour scene's layout for a maze: the maze centred in its domain with room above and
    /// below (see [`pour_scene`]).
    pub fn pour(maze: &Maze) -> Self {
        // Half a thickness in from the domain's side: the frame sits flush against it, leaving no
        // gap for overflowing water to run down beside the maze.
        let t = 2.0 * POUR_SPACING;
        Self {
            cell_size: POUR_CELL,
            wall_thickness: t,
            origin: Vec2::new(t / 2.0, POUR_BOTTOM + maze.height as f32 * POUR_CELL),
        }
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

/// The pour scene: water poured from above the entry, winding down the maze, drained below
/// the exit and poured in again, so about `particles` particles stay live.
pub fn pour_scene(maze: &Maze, particles: usize) -> Scene {
    let layout = MazeLayout::pour(maze);
    let t = layout.wall_thickness;
    // The same float operations as the right frame wall's outer edge, so it ends exactly here.
    let width = layout.origin.x + maze.width as f32 * layout.cell_size + t / 2.0;
    let height = POUR_BOTTOM + maze.height as f32 * layout.cell_size + POUR_TOP;
    let domain = Aabb { min: Vec2::ZERO, max: Vec2::new(width, height) };
    let entry = layout.cell(maze.entry, 0);
    let top = layout.origin.y;
    let emitter = Aabb {
        min: Vec2::new(entry.min.x + t, top + 0.25),
        max: Vec2::new(entry.max.x - t, top + 0.25 + 2.0 * POUR_SPACING),
    };
    Scene {
        name: "maze".into(),
        domain,
        gravity: Vec2::new(0.0, -9.81),
        spacing: POUR_SPACING,
        fluid: vec![],
        walls: maze.wall_rects(&layout),
        // Fast enough that each frame's rows clear the emitter for the next: at 2.5 m/s a row
        // moves 1.7 spacings per frame.
        emitters: vec![Emitter {
            area: emitter,
            rate: 600.0,
            velocity: Vec2::new(0.0, -2.5),
            max_live: Some(particles),
        }],
        sinks: vec![Sink { area: Aabb { min: Vec2::ZERO, max: Vec2::new(width, 0.2) } }],
        // PBF: its long steps keep a few thousand particles real-time in the demo.
        solver: SolverSettings { kind: SolverKind::Pbf, k_gas: 3.0e5, viscosity: 5.0, ..SolverSettings::default() },
        preset: None,
    }
}

/// What the water faces in a maze.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct MazeStats {
    /// Whether the exit can be reached from the entry.
    pub solvable: bool,
    /// Cells on the shortest entry-to-exit path (0 when unsolvable).
    pub path_length: usize,
    /// Path length over height (1 for a straight drop).
    pub tortuosity: f32,
    /// Upward moves along that path, where gravity-driven water has to pool and rise.
    pub uphill_steps: usize,
    /// Cells with a single opening (%).
    pub dead_ends_percent: f32,
    /// Cells reachable from the entry (%).
    pub reachable_percent: f32,
    /// Independent cycles in the passage graph (0 for a perfect maze).
    pub loops: usize,
}

/// Union-find with path halving and union by size.
struct DisjointSets {
    parent: Vec<usize>,
    size: Vec<usize>,
}

impl DisjointSets {
    fn new(n: usize) -> Self {
        Self { parent: (0..n).collect(), size: vec![1; n] }
    }

    fn find(&mut self, mut x: usize) -> usize {
        while self.parent[x] != x {
            self.parent[x] = self.parent[self.parent[x]];
            x = self.parent[x];
        }
        x
    }

    /// Joins the sets of `a` and `b`; false when they were one already.
    fn union(&mut self, a: usize, b: usize) -> bool {
        let (mut a, mut b) = (self.find(a), self.find(b));
        if a == b {
            return false;
        }
        if self.size[a] < self.size[b] {
            std::mem::swap(&mut a, &mut b);
        }
        self.parent[b] = a;
        self.size[a] += self.size[b];
        true
    }
}

impl fmt::Display for Maze {
    /// ASCII art: `+--+` for horizontal walls, `|` for vertical ones.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let w = self.width;
        for row in 0..=self.height {
            let mut line = String::from("+");
            for col in 0..w {
                line.push_str(if self.horizontal[row * w + col] { "--+" } else { "  +" });
            }
            writeln!(f, "{line}")?;
            if row == self.height {
                break;
            }
            let mut line = String::new();
            for col in 0..=w {
                line.push(if self.vertical[row * (w + 1) + col] { '|' } else { ' ' });
                if col < w {
                    line.push_str("  ");
                }
            }
            writeln!(f, "{line}")?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings(algorithm: MazeAlgorithm, seed: u64, threshold: f32) -> MazeSettings {
        MazeSettings { algorithm, seed, threshold, ..MazeSettings::default() }
    }

    /// A maze from ASCII art in the [`Maze`] `Display` format, entry and exit found in the borders.
    fn from_ascii(art: &str) -> Maze {
        let lines: Vec<&str> = art.lines().map(str::trim_end).filter(|l| !l.is_empty()).collect();
        let h = lines.len() / 2;
        let w = (lines[0].len() - 1) / 3;
        let mut m = Maze {
            width: w,
            height: h,
            horizontal: vec![false; (h + 1) * w],
            vertical: vec![false; h * (w + 1)],
            entry: 0,
            exit: 0,
        };
        for row in 0..=h {
            let line = lines[2 * row].as_bytes();
            for col in 0..w {
                m.horizontal[row * w + col] = line[3 * col + 1] == b'-';
            }
            if row < h {
                let line = format!("{:<width$}", lines[2 * row + 1], width = 3 * w + 1);
                for col in 0..=w {
                    m.vertical[row * (w + 1) + col] = line.as_bytes()[3 * col] == b'|';
                }
            }
        }
        m.entry = (0..w).find(|&c| !m.horizontal[c]).unwrap();
        m.exit = (0..w).find(|&c| !m.horizontal[h * w + c]).unwrap();
        m
    }

    #[test]
    fn same_settings_give_the_same_maze_and_seeds_differ() {
        for (name, algorithm) in MazeAlgorithm::ALL {
            let a = Maze::generate(&settings(algorithm, 42, 0.3));
            let b = Maze::generate(&settings(algorithm, 42, 0.3));
            let c = Maze::generate(&settings(algorithm, 43, 0.3));
            assert_eq!(a, b, "{name}");
            assert_ne!(a, c, "{name}");
        }
    }

    #[test]
    fn layout_is_pinned_across_machines() {
        // The default settings' layout, pinned: a change here changes every user's seeds.
        let m = Maze::generate(&MazeSettings::default());
        assert_eq!(m.layout_hash(), PINNED_DEFAULT_HASH, "hash {:#x}\n{m}", m.layout_hash());
    }

    const PINNED_DEFAULT_HASH: u64 = 0xc1c8_a962_4c15_e2bc;

    #[test]
    fn the_frame_is_closed_but_for_entry_and_exit() {
        let m = Maze::generate(&MazeSettings { width: 9, height: 5, ..MazeSettings::default() });
        let (w, h) = (m.width, m.height);
        assert!((0..w).all(|c| m.horizontal[c] == (c != m.entry)));
        assert!((0..w).all(|c| m.horizontal[h * w + c] == (c != m.exit)));
        assert!((0..h).all(|r| m.vertical[r * (w + 1)] && m.vertical[r * (w + 1) + w]));
    }

    #[test]
    fn guarantee_makes_a_thousand_seeds_solvable_and_raw_matches_the_stats() {
        for threshold in [0.0f32, 0.3, 0.6] {
            for seed in 0..1000 {
                let s = MazeSettings { seed, threshold, width: 10, height: 10, ..MazeSettings::default() };
                assert!(Maze::generate(&s).stats().solvable, "seed {seed}, threshold {threshold}");
                let raw = Maze::generate(&MazeSettings { guarantee_path: false, ..s });
                // The raw result is solvable exactly when opening the path would change nothing.
                let mut opened = raw.clone();
                opened.open_path();
                assert_eq!(raw.stats().solvable, opened == raw, "seed {seed}, threshold {threshold}");
            }
        }
    }

    #[test]
    fn perfect_mazes_reach_everything_without_loops() {
        for algorithm in [MazeAlgorithm::Backtracker, MazeAlgorithm::Kruskal] {
            // No threshold and no bias: nothing opens beyond the perfect maze.
            let st = Maze::generate(&MazeSettings { bias: 0.0, ..settings(algorithm, 7, 0.0) }).stats();
            assert!(st.solvable);
            assert_eq!(st.reachable_percent, 100.0);
            assert_eq!(st.loops, 0, "{algorithm:?}");
            let looped = Maze::generate(&settings(algorithm, 7, 0.4)).stats();
            assert!(looped.loops > 0, "{algorithm:?}");
        }
    }

    #[test]
    fn stats_of_hand_made_grids() {
        // A straight drop down column 0 of a 2 × 3 grid; column 1 is a closed-off pocket.
        let straight = from_ascii(
            "
+  +--+
|  |  |
+  +--+
|  |  |
+  +--+
|  |  |
+  +--+",
        );
        let s = straight.stats();
        assert!(s.solvable);
        assert_eq!((s.path_length, s.uphill_steps, s.loops), (3, 0, 0));
        assert_eq!(s.tortuosity, 1.0);
        assert!((s.reachable_percent - 50.0).abs() < 1e-4);
        // The three pocket cells have no opening; the path cells have two each: no dead ends.
        assert_eq!(s.dead_ends_percent, 0.0);

        // A path that has to climb: in at the top of column 0, down to the bottom, across, up
        // column 1 to the top, across, and down column 2 to the exit.
        let climb = from_ascii(
            "
+  +--+--+
|  |  |  |
+  +  +  +
|  |  |  |
+  +  +  +
|     |  |
+--+--+  +",
        );
        let mut climb = climb;
        // Join columns 1 and 2 at the top row.
        climb.vertical[2] = false;
        let s = climb.stats();
        assert!(s.solvable);
        assert_eq!(s.path_length, 9);
        assert_eq!(s.uphill_steps, 2);
        assert_eq!(s.tortuosity, 3.0);
        assert_eq!(s.loops, 0);
        assert_eq!(s.reachable_percent, 100.0);

        // A 2 × 2 grid with every inner wall open has one loop and no dead ends.
        let open = from_ascii(
            "
+  +--+
|     |
+  +  +
|     |
+--+  +",
        );
        let s = open.stats();
        assert_eq!((s.loops, s.path_length), (1, 3));
        assert_eq!(s.dead_ends_percent, 0.0);

        // Unsolvable: the exit column is walled off.
        let blocked = from_ascii(
            "
+  +--+
|  |  |
+  +--+
|  |  |
+--+  +",
        );
        let s = blocked.stats();
        assert!(!s.solvable);
        assert_eq!((s.path_length, s.uphill_steps), (0, 0));
        // Entry column: top cell open above and below (2), bottom cell one opening: a dead end;
        // the exit cell has only its border opening: a dead end too.
        assert_eq!(s.dead_ends_percent, 50.0);
    }

    #[test]
    fn bad_settings_are_named() {
        let bad = [
            (MazeSettings { width: 1, ..MazeSettings::default() }, "width"),
            (MazeSettings { height: 201, ..MazeSettings::default() }, "height"),
            (MazeSettings { threshold: 1.5, ..MazeSettings::default() }, "threshold"),
            (MazeSettings { threshold: f32::NAN, ..MazeSettings::default() }, "threshold"),
            (MazeSettings { bias: -3.0, ..MazeSettings::default() }, "bias"),
        ];
        for (s, needle) in bad {
            let e = s.validate().unwrap_err();
            assert!(e.contains(needle), "{e}");
        }
        assert!(MazeAlgorithm::parse("prim").unwrap_err().contains("threshold, backtracker, kruskal"));
    }

    #[test]
    fn pour_scene_walls_fit_the_domain_and_the_frame_is_flush() {
        let maze = Maze::generate(&MazeSettings { width: 6, height: 4, ..MazeSettings::default() });
        let scene = pour_scene(&maze, 500);
        scene.validate().unwrap();
        let left = scene.walls.iter().map(|w| w.min.x).fold(f32::INFINITY, f32::min);
        let right = scene.walls.iter().map(|w| w.max.x).fold(f32::NEG_INFINITY, f32::max);
        assert!(
            (left - scene.domain.min.x).abs() < 1e-6 && (right - scene.domain.max.x).abs() < 1e-5,
            "{left} {right}"
        );
        // Cell (0, 0) is the top-left cell: its top edge is the layout's origin.
        let layout = MazeLayout::pour(&maze);
        assert_eq!(layout.cell(0, 0).max.y, layout.origin.y);
        // Disjoint: no two rectangles share any area (touching edges is fine).
        let rects = maze.wall_rects(&layout);
        for (i, a) in rects.iter().enumerate() {
            for b in &rects[i + 1..] {
                let overlap = (a.max.min(b.max) - a.min.max(b.min)).max(Vec2::ZERO);
                assert!(overlap.x * overlap.y < 1e-9, "{a} overlaps {b}");
            }
        }
    }

    #[test]
    fn largest_grids_generate() {
        for (_, algorithm) in MazeAlgorithm::ALL {
            let m = Maze::generate(&MazeSettings { algorithm, width: 200, height: 200, ..MazeSettings::default() });
            assert!(m.stats().solvable);
        }
    }
}
