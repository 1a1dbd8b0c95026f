//! The seed's procedural maze: a W × H grid of cells with a fixed outer frame, an entry carved in
//! the top border and an exit in the bottom one, and inner walls drawn in a loop where a random
//! draw below the threshold leaves a wall out (horizontal walls get a bias, to encourage the water
//! downward). Two perfect-maze algorithms stand beside it for comparison.
//!
//! Reproducible on every machine: a `u64` seed, ChaCha8, integer comparisons and a fixed wall
//! order. Rows count from the top (row 0) and columns from the left.

pub mod edits;
pub mod layout;
pub mod stats;

use crate::sim::settings::{ANY, Choice, choice_setting, settings};
use rand::{Rng, RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;
use std::fmt;

/// How the inner walls are chosen.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "app", derive(bevy::reflect::Reflect, clap::ValueEnum))]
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

impl Choice for MazeAlgorithm {
    const ALL: &'static [Self] = &[Self::Threshold, Self::Backtracker, Self::Kruskal];

    fn name(self) -> &'static str {
        match self {
            Self::Threshold => "threshold",
            Self::Backtracker => "backtracker",
            Self::Kruskal => "kruskal",
        }
    }
}

choice_setting!(MazeAlgorithm);

settings! {
    /// What to generate: the command line's maze flags and the panel's maze section.
    #[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
    #[serde(default, deny_unknown_fields)]
    #[cfg_attr(feature = "app", derive(bevy::reflect::Reflect))]
    pub struct MazeSettings / MazeBounds / MazePatch, section "maze" {
        /// How inner walls are chosen.
        pub algorithm: MazeAlgorithm = MazeAlgorithm::Threshold, bounds ANY;
        /// Cells across.
        pub width: u32 = 12, bounds 2..=200;
        /// Cells down.
        pub height: u32 = 12, bounds 2..=200;
        /// Chance that an inner wall is left out (opened).
        pub threshold: f32 = 0.35, bounds 0.0..=1.0;
        /// Added to the threshold of horizontal walls to encourage down-flow.
        pub bias: f32 = 0.15, bounds -1.0..=1.0;
        /// Random seed.
        pub seed: u64 = 1, bounds 0..=(u32::MAX as u64);
        /// Remove the fewest walls needed to join entry and exit.
        pub guarantee_path: bool = true, bounds ANY;
    }
}

impl MazeSettings {
    /// Checks every value against its bounds; the message names the first that is not.
    pub fn validate(&self) -> Result<(), String> {
        self.check_bounds()
    }

    /// These settings brought into their bounds (a NaN: the default); what [`Self::validate`]
    /// accepts comes back unchanged.
    pub fn clamped(&self) -> Self {
        self.clamp_bounds()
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
    /// A maze by `settings`, brought into their bounds first.
    pub fn generate(settings: &MazeSettings) -> Self {
        let settings = &settings.clamped();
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
pub(crate) mod tests {
    use super::*;

    fn settings(algorithm: MazeAlgorithm, seed: u64, threshold: f32) -> MazeSettings {
        MazeSettings { algorithm, seed, threshold, ..MazeSettings::default() }
    }

    /// A maze from ASCII art in the [`Maze`] `Display` format, entry and exit found in the borders.
    pub(crate) fn from_ascii(art: &str) -> Maze {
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
        for &algorithm in MazeAlgorithm::ALL {
            let name = algorithm.name();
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
            // Whatever is out of bounds generates as the clamped settings do, never panics.
            assert_eq!(Maze::generate(&s), Maze::generate(&s.clamped()));
        }
    }

    #[test]
    fn largest_grids_generate() {
        for &algorithm in MazeAlgorithm::ALL {
            let m = Maze::generate(&MazeSettings { algorithm, width: 200, height: 200, ..MazeSettings::default() });
            assert!(m.stats().solvable);
        }
    }
}
