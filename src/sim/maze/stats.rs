//! What the water faces in a maze: whether it can get through, how far, how much it has to
//! climb, and how many dead ends and loops it meets.

use super::{DisjointSets, Edge, Maze};
use serde::Serialize;
use std::collections::VecDeque;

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

impl Maze {
    /// Open neighbours of a cell.
    fn passages(&self, cell: usize) -> impl Iterator<Item = usize> + '_ {
        self.around(cell).filter(|&(e, _)| !self.has(e)).map(|(_, n)| n)
    }

    /// Per cell, whether water there is off every way from an entry to an exit: in a dead-end
    /// branch (pruning cells with a single opening, over and over, removes it) or in a part of
    /// the maze no entry or no exit joins. Water that comes to rest there never leaves.
    pub fn off_the_way(&self) -> Vec<bool> {
        let (w, h) = (self.width, self.height);
        let n = w * h;
        let entry = |c: usize| c < w && !self.horizontal[c];
        let exit = |c: usize| c >= (h - 1) * w && !self.horizontal[h * w + c % w];
        // Parts with an entry and an exit.
        let mut sets = DisjointSets::new(n);
        for c in 0..n {
            for m in self.passages(c) {
                sets.union(c, m);
            }
        }
        let mut has = vec![(false, false); n];
        for c in 0..n {
            let r = sets.find(c);
            has[r].0 |= entry(c);
            has[r].1 |= exit(c);
        }
        let mut off: Vec<bool> = (0..n).map(|c| has[sets.find(c)] != (true, true)).collect();
        // Prune the dead ends of the rest: a cell whose openings (passages to cells still on the
        // way, and its entry or exit) number one at most.
        let openings = |c: usize, off: &[bool]| {
            self.passages(c).filter(|&m| !off[m]).count() + usize::from(entry(c)) + usize::from(exit(c))
        };
        let mut queue: VecDeque<usize> = (0..n).filter(|&c| !off[c] && openings(c, &off) <= 1).collect();
        while let Some(c) = queue.pop_front() {
            if off[c] || openings(c, &off) > 1 {
                continue;
            }
            off[c] = true;
            queue.extend(self.passages(c).filter(|&m| !off[m]));
        }
        off
    }

    /// Statistics of the maze as water sees it. Water comes in through every opening in the top
    /// border (the entry, and any a player opened) and leaves through every one in the bottom
    /// border; the side borders lead nowhere.
    pub fn stats(&self) -> MazeStats {
        let n = self.width * self.height;
        let entries: Vec<usize> = (0..self.width).filter(|&c| !self.horizontal[c]).collect();
        let exits: Vec<usize> = (0..self.width)
            .filter(|&c| !self.horizontal[self.height * self.width + c])
            .map(|c| (self.height - 1) * self.width + c)
            .collect();
        // Breadth-first search from the entries through open passages.
        let mut dist = vec![usize::MAX; n];
        let mut parent = vec![usize::MAX; n];
        let mut queue = VecDeque::new();
        for &start in &entries {
            dist[start] = 0;
            queue.push_back(start);
        }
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
        // The nearest exit, the leftmost of equals.
        let goal = exits.iter().copied().filter(|&g| dist[g] != usize::MAX).min_by_key(|&g| dist[g]);
        let solvable = goal.is_some();
        let (path_cells, uphill) = match goal {
            Some(goal) => {
                let mut uphill = 0;
                let mut cell = goal;
                while dist[cell] != 0 {
                    let prev = parent[cell];
                    uphill += usize::from(cell / self.width < prev / self.width);
                    cell = prev;
                }
                (dist[goal] + 1, uphill)
            }
            None => (0, 0),
        };
        // Openings per cell: inner passages plus the openings in the top and bottom borders.
        let openings = |cell: usize| {
            self.passages(cell).count() + usize::from(entries.contains(&cell)) + usize::from(exits.contains(&cell))
        };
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
}

#[cfg(test)]
mod tests {
    use super::super::tests::from_ascii;

    #[test]
    fn dead_ends_and_closed_parts_are_off_the_way() {
        // Down column 0 to the exit; column 1 a dead end off the bottom cell, column 2 closed off.
        let maze = from_ascii(
            "
+  +--+--+
|  |  |  |
+  +  +--+
|  |  |  |
+  +  +--+
|     |  |
+  +--+--+",
        );
        let off = maze.off_the_way();
        let col = |c: usize| (0..3).map(|r| off[r * 3 + c]).collect::<Vec<_>>();
        assert_eq!(col(0), [false, false, false], "the way through");
        assert_eq!(col(1), [true, true, true], "the dead end");
        assert_eq!(col(2), [true, true, true], "the closed part");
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
}
