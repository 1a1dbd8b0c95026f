//! The pour scene: a generated maze laid out in the world with an emitter above its entry and a
//! sink below its exit, the water drained there poured in again. [`PourMaze`] is what describes
//! one, the player's edits and moved source and drain included: a scene file's `maze:` block,
//! what a share code encodes, what undo steps through. [`pour_scene`] builds the scene.

use super::{Emitter, Scene, Sink};
use crate::sim::geom::Aabb;
use crate::sim::maze::edits::{Edit, on_grid, paint};
use crate::sim::maze::layout::MazeLayout;
use crate::sim::maze::{Maze, MazeSettings};
use crate::sim::physics::{Physics, SolverKind};
use glam::Vec2;
use serde::{Deserialize, Serialize};

/// The name of the pour scene through a generated maze.
pub const POUR: &str = "maze";

/// Particles the pour scene keeps live unless asked otherwise.
pub const POUR_PARTICLES: usize = 3000;

/// Cell edge of the pour scene (m).
pub const POUR_CELL: f32 = 0.25;

/// Particle spacing of the pour scene (m): walls are 2 dx thick, the kernel support at the
/// default h/dx = 2, so no pressure reaches through a wall. Drawn walls snap to a grid of it.
pub const POUR_SPACING: f32 = 0.025;

/// Free space above the maze for the emitter (m).
const POUR_TOP: f32 = 0.75;

/// Free space below the maze for the sink (m).
const POUR_BOTTOM: f32 = 0.5;

/// A gap along an edge at least this wide (m) counts as a passage of the maze as built: two
/// particle spacings, room for water to run through.
pub const PASSAGE: f32 = 2.0 * POUR_SPACING;

/// A drain a player has moved: a box this size (m) around its handle. The scene's own drain is
/// the whole floor below the maze.
pub const DRAIN_SIZE: Vec2 = Vec2::new(0.5, 0.2);

/// A pour scene as a player left it: the maze's settings, the edits over it, where the source
/// and drain were moved to, and how many particles stay live.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PourMaze {
    /// What generates the maze.
    pub settings: MazeSettings,
    /// The player's edits, in order.
    #[serde(default)]
    pub edits: Vec<Edit>,
    /// The source's centre (m); `None`: above the entry.
    #[serde(default)]
    pub source: Option<Vec2>,
    /// The drain's centre (m); `None`: the whole floor below the maze.
    #[serde(default)]
    pub drain: Option<Vec2>,
    /// Particles kept live (the emitter's cap).
    #[serde(default = "pour_particles")]
    pub particles: usize,
}

fn pour_particles() -> usize {
    POUR_PARTICLES
}

impl PourMaze {
    /// The maze `settings` generate, as generated: no edits, the source and drain where the scene
    /// puts them.
    pub fn new(settings: MazeSettings, particles: usize) -> Self {
        Self { settings, edits: Vec::new(), source: None, drain: None, particles }
    }

    /// Checks every value; the message names the first bad one as `maze.field`.
    pub fn validate(&self) -> Result<(), String> {
        // The settings name their fields as the maze flags do; in a file they sit in `settings`.
        self.settings.validate().map_err(|e| e.replacen("maze.", "maze.settings.", 1))?;
        if !super::PARTICLE_COUNT.contains(&self.particles) {
            return Err(format!("maze.particles must be within 1..={}, got {}", super::MAX_PARTICLES, self.particles));
        }
        if self.edits.len() > super::MAX_EDITS {
            return Err(format!(
                "maze.edits holds {} edits, more than the {} a maze may carry",
                self.edits.len(),
                super::MAX_EDITS
            ));
        }
        let maze = Maze::generate(&self.settings);
        let domain = pour_scene(&maze, self.particles).domain;
        for (k, edit) in self.edits.iter().enumerate() {
            match edit {
                Edit::Toggle(e) => {
                    if maze.edge_index(*e).is_none() {
                        return Err(format!(
                            "maze.edits[{k}]: {e:?} is not an edge of a {}x{} maze",
                            maze.width, maze.height
                        ));
                    }
                }
                Edit::Draw(r) => {
                    if !(r.is_valid() && domain.contains(r.min) && domain.contains(r.max)) {
                        return Err(format!(
                            "maze.edits[{k}]: the wall {r} must have finite corners inside the domain {domain}"
                        ));
                    }
                }
                Edit::Erase(r) => {
                    if !(r.is_valid() && r.size().max_element() <= 2.0 * domain.size().max_element()) {
                        return Err(format!(
                            "maze.edits[{k}]: the erased rectangle {r} must be finite and no larger than the domain"
                        ));
                    }
                }
            }
        }
        for (what, at) in [("source", self.source), ("drain", self.drain)] {
            if at.is_some_and(|p| !p.is_finite()) {
                return Err(format!("maze.{what} must be a finite position, got {:?}", at));
            }
        }
        Ok(())
    }

    /// The same maze with every drawn and erased rectangle, the source and the drain on the
    /// grid of [`POUR_SPACING`] from the domain's corner and inside the domain: the form a share
    /// code holds exactly, which a loaded file and the sandbox's edits take.
    pub fn canonical(&self) -> Self {
        let domain = pour_scene(&Maze::generate(&self.settings), self.particles).domain;
        let grid = |p: Vec2| on_grid(p, domain, POUR_SPACING);
        let rect = |r: Aabb| Aabb::from_corners(grid(r.min), grid(r.max));
        let edits = self
            .edits
            .iter()
            .map(|e| match *e {
                Edit::Draw(r) => Edit::Draw(rect(r)),
                Edit::Erase(r) => Edit::Erase(rect(r)),
                toggle => toggle,
            })
            .collect();
        Self { edits, source: self.source.map(grid), drain: self.drain.map(grid), ..self.clone() }
    }

    /// The maze with its toggles applied (draws and erasures are the walls', not the grid's).
    pub fn maze(&self) -> Maze {
        self.toggled(Maze::generate(&self.settings))
    }

    /// `maze`, the one the settings generate, with this spec's toggles made.
    fn toggled(&self, mut maze: Maze) -> Maze {
        for edit in &self.edits {
            if let Edit::Toggle(e) = edit {
                maze.toggle(*e);
            }
        }
        maze
    }
}

/// Where the pour scene lays a maze out: centred in its domain with room above and below, the
/// outer frame flush against the domain's sides (so overflowing water cannot run down beside it).
pub fn pour_layout(maze: &Maze) -> MazeLayout {
    let t = 2.0 * POUR_SPACING;
    MazeLayout {
        cell_size: POUR_CELL,
        wall_thickness: t,
        origin: Vec2::new(t / 2.0, POUR_BOTTOM + maze.height as f32 * POUR_CELL),
    }
}

/// The pour scene through a generated maze: water poured from above the entry, winding down the
/// maze, drained below the exit and poured in again, so about `particles` particles stay live.
pub fn pour_scene(maze: &Maze, particles: usize) -> Scene {
    let layout = pour_layout(maze);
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
        version: super::SCENE_VERSION,
        name: POUR.into(),
        domain,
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
        physics: pour_physics(),
        preset: None,
        maze: None,
    }
}

/// The pour scene's own physics.
pub fn pour_physics() -> Physics {
    Physics { solver: SolverKind::Pbf, spacing: POUR_SPACING, k_gas: 3.0e5, viscosity: 5.0, ..Physics::default() }
}

/// The pour scene as `spec` describes it: the generated maze, its toggles, its walls with the
/// draws and erasures painted over them, and the source and drain where they were moved (each
/// kept inside the domain). The physics are the pour scene's own; the spec rides along in
/// [`Scene::maze`], so the scene can be edited, saved and shared as a maze.
pub fn build(spec: &PourMaze) -> Scene {
    let generated = Maze::generate(&spec.settings);
    let mut scene = pour_scene(&generated, spec.particles);
    let maze = spec.toggled(generated);
    scene.walls = paint(maze.wall_rects(&pour_layout(&maze)), &spec.edits, POUR_CELL);
    let inside = |p: Vec2, half: Vec2| p.clamp(scene.domain.min + half, scene.domain.max - half);
    if let (Some(at), Some(e)) = (spec.source, scene.emitters.first_mut()) {
        let half = e.area.size() / 2.0;
        let c = inside(at, half);
        e.area = Aabb { min: c - half, max: c + half };
    }
    if let (Some(at), Some(s)) = (spec.drain, scene.sinks.first_mut()) {
        let half = (DRAIN_SIZE / 2.0).min(scene.domain.size() / 2.0);
        let c = inside(at, half);
        s.area = Aabb { min: c - half, max: c + half };
    }
    scene.maze = Some(spec.clone());
    scene
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::maze::edits::Edge;

    #[test]
    fn the_pour_scene_frame_is_flush_with_the_domain_and_the_sources_sit_outside_the_maze() {
        let maze = Maze::generate(&MazeSettings { width: 6, height: 4, ..MazeSettings::default() });
        let scene = pour_scene(&maze, 500);
        scene.validate().unwrap();
        let left = scene.walls.iter().map(|w| w.min.x).fold(f32::INFINITY, f32::min);
        let right = scene.walls.iter().map(|w| w.max.x).fold(f32::NEG_INFINITY, f32::max);
        assert!((left - scene.domain.min.x).abs() < 1e-6 && (right - scene.domain.max.x).abs() < 1e-5);
        let layout = pour_layout(&maze);
        let (top, bottom) = (layout.origin.y, layout.origin.y - 4.0 * layout.cell_size);
        assert!(scene.emitters[0].area.min.y > top, "the emitter pours from above the maze");
        assert!(scene.sinks[0].area.max.y < bottom, "the sink drains below it");
        let entry = layout.cell(maze.entry, 0);
        assert!(scene.emitters[0].area.min.x > entry.min.x && scene.emitters[0].area.max.x < entry.max.x);
    }

    #[test]
    fn an_unedited_spec_builds_the_pour_scene_and_edits_change_only_what_they_name() {
        let settings = MazeSettings { width: 6, height: 5, ..MazeSettings::default() };
        let spec = PourMaze::new(settings, 800);
        let plain = pour_scene(&Maze::generate(&settings), 800);
        let built = build(&spec);
        assert_eq!(Scene { maze: None, ..built.clone() }, plain);
        // A toggle, a drawn wall, a moved source and a drain far outside (kept in the domain).
        let e = Edge::Horizontal { col: 2, row: 3 };
        let drawn = Aabb::from_corners(Vec2::new(0.5, 1.0), Vec2::new(0.7, 1.05));
        let edited = PourMaze {
            edits: vec![Edit::Toggle(e), Edit::Draw(drawn)],
            source: Some(Vec2::new(1.0, 1.6)),
            drain: Some(Vec2::new(-50.0, 0.1)),
            ..spec
        };
        let scene = build(&edited);
        scene.validate().unwrap();
        assert!(scene.walls.contains(&drawn));
        assert_ne!(edited.maze().wall(e), Maze::generate(&settings).wall(e));
        assert_eq!(scene.emitters[0].area.center(), Vec2::new(1.0, 1.6));
        assert!(scene.domain.contains(scene.sinks[0].area.min) && scene.sinks[0].area.min.x == 0.0);
        assert_eq!(scene.domain, plain.domain);
    }
}
