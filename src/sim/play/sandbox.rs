//! The sandbox: the world a player edits (not the water), every change one step undo can take
//! back. A scene with a maze ([`PourMaze`]) is edited as the maze: its toggles, drawn and erased
//! walls, moved source and drain are the maze's, so it saves and shares as one. Any other scene
//! is edited as its walls.

use crate::sim::geom::{Aabb, fingerprint, sorted};
use crate::sim::maze::edits::{Edge, Edit, cut, on_grid};
use crate::sim::maze::layout::MazeLayout;
use crate::sim::maze::stats::MazeStats;
use crate::sim::maze::{Maze, MazeSettings};
pub use crate::sim::scene::pour::PASSAGE;
use crate::sim::scene::pour::{self, POUR_SPACING, PourMaze, pour_layout};
use crate::sim::scene::{MAX_EDITS, MAX_WALLS, Scene};
use glam::Vec2;
use serde::{Deserialize, Serialize};

/// Steps undo keeps; older ones are forgotten.
pub const UNDO_STEPS: usize = 256;

/// The grid drawn walls, erasures and moved sources snap to (m): the pour scene's particle
/// spacing, so every position a player makes is a whole number of steps from the domain's
/// corner and a share code holds it exactly.
pub const GRID: f32 = POUR_SPACING;

/// One thing a player does to the world: each is one step of undo.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Change {
    /// Toggles a maze wall, or draws or erases a wall rectangle (snapped to [`GRID`]).
    Edit(Edit),
    /// Moves the source's centre here (m, snapped).
    MoveSource(Vec2),
    /// Moves the drain's centre here (m, snapped).
    MoveDrain(Vec2),
    /// A new maze from these settings: the edits and moves start over.
    Regenerate(MazeSettings),
    /// Back to the world as generated or loaded: every edit and move undone, as one step.
    Revert,
}

/// A player's input to the sandbox, as the panel, the keys and the pointer send it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Input {
    /// A change, one new step of undo.
    Change(Change),
    /// A change that continues the last one (a drag's next moment): the same step of undo.
    Stroke(Change),
    /// Takes the last step back.
    Undo,
    /// Makes the last undone step again.
    Redo,
}

/// What a change touched, for whoever lays the world out anew.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Touched {
    /// The walls changed.
    pub walls: bool,
    /// The domain changed (a new maze's size).
    pub domain: bool,
    /// An emitter or sink moved.
    pub sources: bool,
}

/// The world's layout: a maze and its edits, or plain walls with the sources' rectangles.
#[derive(Clone, Debug, PartialEq)]
enum Layout {
    Maze(PourMaze),
    Walls { walls: Vec<Aabb>, emitters: Vec<Aabb>, sinks: Vec<Aabb> },
}

/// A maze as it stands, with what the water faces in it.
#[derive(Clone, Debug, PartialEq)]
pub struct MazeView {
    /// The maze's grid with the toggles applied.
    pub maze: Maze,
    /// The grid as the walls really build it: drawn walls close edges, erasures open them.
    pub built: Maze,
    /// Where it sits in the world.
    pub layout: MazeLayout,
    /// The statistics of the maze as built.
    pub stats: MazeStats,
}

/// The world a player edits, with undo and redo.
#[derive(Clone, Debug)]
pub struct Sandbox {
    /// The scene the layout was loaded from or generated as (its physics, name and fluid).
    base: Scene,
    /// The layout as it stands.
    layout: Layout,
    /// The layout as generated or loaded, for [`Change::Revert`].
    original: Layout,
    undo: Vec<Layout>,
    redo: Vec<Layout>,
    /// The scene the layout lays out now.
    scene: Scene,
    view: Option<MazeView>,
}

impl Sandbox {
    /// The sandbox of `scene`: its maze, if it has one, else its walls.
    pub fn new(scene: &Scene) -> Self {
        let layout = match &scene.maze {
            Some(spec) => Layout::Maze(spec.clone()),
            None => Layout::Walls {
                walls: scene.walls.clone(),
                emitters: scene.emitters.iter().map(|e| e.area).collect(),
                sinks: scene.sinks.iter().map(|s| s.area).collect(),
            },
        };
        let view = Self::view_of(&layout, scene);
        Self {
            base: scene.clone(),
            original: layout.clone(),
            layout,
            undo: Vec::new(),
            redo: Vec::new(),
            scene: scene.clone(),
            view,
        }
    }

    /// The scene as it stands: its walls, domain and sources laid out from the edits.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The maze as it stands, if the world is one.
    pub fn maze(&self) -> Option<&MazeView> {
        self.view.as_ref()
    }

    /// The maze's description (settings, edits, source, drain), if the world is one.
    pub fn spec(&self) -> Option<&PourMaze> {
        match &self.layout {
            Layout::Maze(spec) => Some(spec),
            Layout::Walls { .. } => None,
        }
    }

    /// Steps undo can take back, and redo can take again.
    pub fn history(&self) -> (usize, usize) {
        (self.undo.len(), self.redo.len())
    }

    /// A hash of the walls as they stand, the same in every build: what a share code's maze is
    /// pinned by.
    pub fn walls_fingerprint(&self) -> u64 {
        walls_fingerprint(&self.scene.walls)
    }

    /// Carries out `input`; says what it touched (nothing for an undo with no step to take), or
    /// why it cannot be made (and nothing changed).
    pub fn input(&mut self, input: Input) -> Result<Touched, String> {
        match input {
            Input::Change(c) => self.apply(c),
            Input::Stroke(c) => self.continue_with(c),
            Input::Undo => Ok(self.undo().unwrap_or_default()),
            Input::Redo => Ok(self.redo().unwrap_or_default()),
        }
    }

    /// Makes `change` as part of the last step of undo (one with no step before it starts one).
    pub fn continue_with(&mut self, change: Change) -> Result<Touched, String> {
        if self.undo.is_empty() {
            return self.apply(change);
        }
        let next = self.changed(&self.layout, change)?;
        if next == self.layout {
            return Ok(Touched::default());
        }
        self.layout = next;
        self.redo.clear();
        Ok(self.relay())
    }

    /// Makes `change`, one step of undo; says what it touched, or why it cannot be made (and
    /// nothing changed).
    pub fn apply(&mut self, change: Change) -> Result<Touched, String> {
        let next = self.changed(&self.layout, change)?;
        if next == self.layout {
            return Ok(Touched::default());
        }
        let previous = std::mem::replace(&mut self.layout, next);
        self.undo.push(previous);
        if self.undo.len() > UNDO_STEPS {
            self.undo.remove(0);
        }
        self.redo.clear();
        Ok(self.relay())
    }

    /// Takes the last change back; `None` when there is none.
    pub fn undo(&mut self) -> Option<Touched> {
        let previous = self.undo.pop()?;
        self.redo.push(std::mem::replace(&mut self.layout, previous));
        Some(self.relay())
    }

    /// Makes the last undone change again; `None` when there is none.
    pub fn redo(&mut self) -> Option<Touched> {
        let next = self.redo.pop()?;
        self.undo.push(std::mem::replace(&mut self.layout, next));
        Some(self.relay())
    }

    /// Lays the scene out from the layout, and says what differs from before.
    fn relay(&mut self) -> Touched {
        let scene = Self::laid_out(&self.base, &self.layout);
        let touched = Touched {
            walls: scene.walls != self.scene.walls,
            domain: scene.domain != self.scene.domain,
            sources: scene.emitters != self.scene.emitters || scene.sinks != self.scene.sinks,
        };
        self.view = Self::view_of(&self.layout, &scene);
        self.scene = scene;
        touched
    }

    /// The layout `change` makes of `layout`.
    fn changed(&self, layout: &Layout, change: Change) -> Result<Layout, String> {
        let domain = self.scene.domain;
        let grid = |p: Vec2| on_grid(p, domain, GRID);
        let rect = |r: Aabb| -> Result<Aabb, String> {
            if !r.is_valid() {
                return Err(format!("a wall needs finite corners, got {r}"));
            }
            Ok(Aabb::from_corners(grid(r.min), grid(r.max)))
        };
        let point = |p: Vec2, what: &str| -> Result<Vec2, String> {
            if !p.is_finite() {
                return Err(format!("the {what} needs a finite position, got {p}"));
            }
            Ok(grid(p))
        };
        let mut next = layout.clone();
        match (&mut next, change) {
            (Layout::Maze(spec), Change::Edit(edit)) => {
                let edit = match edit {
                    Edit::Toggle(e) => {
                        let maze = spec.maze();
                        if maze.edge_index(e).is_none() {
                            return Err(format!("{e:?} is not an edge of this {}x{} maze", maze.width, maze.height));
                        }
                        Edit::Toggle(e)
                    }
                    Edit::Draw(r) => Edit::Draw(rect(r)?),
                    Edit::Erase(r) => Edit::Erase(rect(r)?),
                };
                // A toggle that undoes the edit before it leaves no trace: the list stays short.
                if matches!(edit, Edit::Toggle(_)) && spec.edits.last() == Some(&edit) {
                    spec.edits.pop();
                } else if spec.edits.len() >= MAX_EDITS {
                    return Err(format!(
                        "this maze holds {MAX_EDITS} edits already, the most it may; revert it or start a new one"
                    ));
                } else {
                    spec.edits.push(edit);
                }
            }
            (Layout::Walls { walls, .. }, Change::Edit(edit)) => match edit {
                Edit::Toggle(_) => return Err("this scene has no maze to toggle walls of".into()),
                Edit::Draw(r) => {
                    if walls.len() >= MAX_WALLS {
                        return Err(format!("this scene holds {MAX_WALLS} walls already, the most it may"));
                    }
                    walls.push(rect(r)?);
                }
                Edit::Erase(r) => {
                    let hole = rect(r)?;
                    *walls = walls.iter().flat_map(|w| cut(*w, hole)).collect();
                    if walls.len() > MAX_WALLS {
                        return Err(format!("that cut would leave more than {MAX_WALLS} wall pieces"));
                    }
                }
            },
            (Layout::Maze(spec), Change::MoveSource(p)) => spec.source = Some(point(p, "source")?),
            (Layout::Maze(spec), Change::MoveDrain(p)) => spec.drain = Some(point(p, "drain")?),
            (Layout::Walls { emitters, .. }, Change::MoveSource(p)) => {
                let p = point(p, "source")?;
                let e = emitters.first_mut().ok_or("this scene has no source to move")?;
                *e = moved(*e, p, domain);
            }
            (Layout::Walls { sinks, .. }, Change::MoveDrain(p)) => {
                let p = point(p, "drain")?;
                let s = sinks.first_mut().ok_or("this scene has no drain to move")?;
                *s = moved(*s, p, domain);
            }
            (_, Change::Regenerate(settings)) => {
                settings.validate()?;
                let particles = self.spec().map_or(pour::POUR_PARTICLES, |s| s.particles);
                next = Layout::Maze(PourMaze::new(settings, particles));
            }
            (_, Change::Revert) => next = self.original.clone(),
        }
        Ok(next)
    }

    /// The scene `layout` lays out, with `base`'s name, fluid and physics.
    fn laid_out(base: &Scene, layout: &Layout) -> Scene {
        match layout {
            Layout::Maze(spec) => {
                let mut scene = pour::build(spec);
                // A maze made here from a plain scene keeps the pour scene's own physics.
                if base.maze.is_some() {
                    (scene.name, scene.fluid, scene.physics, scene.preset) =
                        (base.name.clone(), base.fluid.clone(), base.physics, base.preset);
                }
                scene
            }
            Layout::Walls { walls, emitters, sinks } => {
                let mut scene = base.clone();
                scene.walls = walls.clone();
                for (e, area) in scene.emitters.iter_mut().zip(emitters) {
                    e.area = *area;
                }
                for (s, area) in scene.sinks.iter_mut().zip(sinks) {
                    s.area = *area;
                }
                scene
            }
        }
    }

    fn view_of(layout: &Layout, scene: &Scene) -> Option<MazeView> {
        let Layout::Maze(spec) = layout else { return None };
        let maze = spec.maze();
        let layout = pour_layout(&maze);
        let built = maze.as_built(&layout, &scene.walls, PASSAGE);
        let stats = built.stats();
        Some(MazeView { maze, built, layout, stats })
    }

    /// The edge a toggle at `p` would take: the maze edge nearest `p`, within half a cell.
    pub fn edge_at(&self, p: Vec2) -> Option<Edge> {
        let view = self.view.as_ref()?;
        let (e, d) = view.layout.nearest_edge(view.maze.width, view.maze.height, p)?;
        (d <= 0.5 * view.layout.cell_size).then_some(e)
    }
}

/// `r` moved so its centre is `p`, kept inside `domain`.
fn moved(r: Aabb, p: Vec2, domain: Aabb) -> Aabb {
    let half = (r.size() / 2.0).min(domain.size() / 2.0);
    let c = p.clamp(domain.min + half, domain.max - half);
    Aabb { min: c - half, max: c + half }
}

/// A hash of wall rectangles in any order, the same in every build.
pub fn walls_fingerprint(walls: &[Aabb]) -> u64 {
    fingerprint(&sorted(walls.to_vec()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::catalog::builtin;

    fn sandbox() -> Sandbox {
        let settings = MazeSettings { width: 6, height: 5, ..MazeSettings::default() };
        Sandbox::new(&pour::build(&PourMaze::new(settings, 1000)))
    }

    #[test]
    fn every_change_is_one_step_of_undo_and_redo_brings_it_back() {
        let mut s = sandbox();
        let start = s.scene().clone();
        let e = Edge::Horizontal { col: 1, row: 2 };
        let before = s.maze().unwrap().maze.wall(e);
        assert!(s.apply(Change::Edit(Edit::Toggle(e))).unwrap().walls);
        assert_eq!(s.maze().unwrap().maze.wall(e), !before);
        let drawn = Aabb::from_corners(Vec2::new(0.51, 1.0), Vec2::new(0.74, 1.04));
        s.apply(Change::Edit(Edit::Draw(drawn))).unwrap();
        // Snapped to the grid.
        let on_grid = |x: f32, y: f32| Vec2::new(x, y) * GRID;
        assert!(s.scene().walls.contains(&Aabb { min: on_grid(20.0, 40.0), max: on_grid(30.0, 42.0) }));
        assert!(s.apply(Change::MoveSource(Vec2::new(0.8, 1.7))).unwrap().sources);
        assert_eq!(s.history(), (3, 0));
        let after = s.scene().clone();
        while s.undo().is_some() {}
        assert_eq!(s.scene(), &start);
        while s.redo().is_some() {}
        assert_eq!(s.scene(), &after);
        // Revert is one step, and undoing it restores the edits.
        s.apply(Change::Revert).unwrap();
        assert_eq!(s.scene().walls, start.walls);
        s.undo();
        assert_eq!(s.scene(), &after);
    }

    #[test]
    fn closing_the_entry_makes_the_maze_unsolvable_and_erasing_opens_walls() {
        let mut s = sandbox();
        assert!(s.maze().unwrap().stats.solvable);
        let entry = s.maze().unwrap().maze.entry as u32;
        s.apply(Change::Edit(Edit::Toggle(Edge::Horizontal { col: entry, row: 0 }))).unwrap();
        assert!(!s.maze().unwrap().stats.solvable, "no way in");
        s.undo();
        // Erase a band across the whole maze: every wall it crosses opens.
        let band = Aabb::from_corners(Vec2::new(0.0, 1.0), Vec2::new(2.0, 1.2));
        s.apply(Change::Edit(Edit::Erase(band))).unwrap();
        let view = s.maze().unwrap();
        assert!(view.built != view.maze, "the built maze follows the cut");
        let domain = s.scene().domain;
        let hole = Aabb { min: on_grid(band.min, domain, GRID), max: on_grid(band.max, domain, GRID) };
        let inside =
            |w: &Aabb| w.min.x < hole.max.x && w.max.x > hole.min.x && w.min.y < hole.max.y && w.max.y > hole.min.y;
        assert!(!s.scene().walls.iter().any(inside), "no wall is left in the cut");
    }

    #[test]
    fn bad_changes_say_why_and_change_nothing() {
        let mut s = sandbox();
        let before = (s.scene().clone(), s.history());
        assert!(s.apply(Change::Edit(Edit::Toggle(Edge::Vertical { col: 99, row: 0 }))).is_err());
        assert!(s.apply(Change::Edit(Edit::Draw(Aabb { min: Vec2::NAN, max: Vec2::ONE }))).is_err());
        assert!(s.apply(Change::MoveSource(Vec2::splat(f32::INFINITY))).is_err());
        assert!(s.apply(Change::Regenerate(MazeSettings { width: 0, ..MazeSettings::default() })).is_err());
        assert_eq!((s.scene().clone(), s.history()), before);
        // A plain scene has walls to draw and erase but no maze to toggle.
        let mut plain = Sandbox::new(&builtin("dam-break").unwrap());
        assert!(plain.apply(Change::Edit(Edit::Toggle(Edge::Horizontal { col: 0, row: 0 }))).is_err());
        let wall = Aabb::from_corners(Vec2::new(2.0, 0.0), Vec2::new(2.05, 0.5));
        plain.apply(Change::Edit(Edit::Draw(wall))).unwrap();
        assert_eq!(plain.scene().walls, vec![wall]);
        plain.apply(Change::Edit(Edit::Erase(Aabb::from_corners(Vec2::new(1.9, 0.2), Vec2::new(2.1, 0.3))))).unwrap();
        assert_eq!(plain.scene().walls.len(), 2);
    }

    #[test]
    fn undo_keeps_at_least_two_hundred_steps() {
        let mut s = sandbox();
        for k in 0..300 {
            let x = 0.1 + (k % 50) as f32 * 0.025;
            s.apply(Change::Edit(Edit::Draw(Aabb::from_corners(Vec2::new(x, 1.0), Vec2::new(x, 1.1))))).unwrap();
        }
        let mut undone = 0;
        while s.undo().is_some() {
            undone += 1;
        }
        assert!(undone >= 200 && undone == UNDO_STEPS, "{undone}");
    }
}
