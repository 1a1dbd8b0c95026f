//! The scenes mazeflow knows by name: the built-in scene files under `assets/scenes/` (compiled
//! in, so the binary runs from any directory) and the pour scene, which lays a generated maze
//! out in the world with an emitter above its entry and a sink below its exit. Scenes are built
//! here so that neither the maze generator nor the scene model knows of the other.

use super::geom::Aabb;
use super::maze::layout::MazeLayout;
use super::maze::{Maze, MazeSettings};
use super::physics::{Physics, SolverKind};
use super::scene::{Emitter, Scene, SceneError, Sink};
use glam::Vec2;

/// The scene files compiled into the binary, by name.
pub const BUILTIN_SCENES: [(&str, &str); 2] = [
    ("dam-break", include_str!("../../assets/scenes/dam-break.ron")),
    ("hydrostatic", include_str!("../../assets/scenes/hydrostatic.ron")),
];

/// The name of the pour scene through a generated maze.
pub const POUR: &str = "maze";

/// Particles the pour scene keeps live unless asked otherwise.
pub const POUR_PARTICLES: usize = 3000;

/// Cell edge of the pour scene (m).
pub const POUR_CELL: f32 = 0.25;

/// Particle spacing of the pour scene (m): walls are 2 dx thick, the kernel support at the
/// default h/dx = 2, so no pressure reaches through a wall.
pub const POUR_SPACING: f32 = 0.025;

/// Free space above the maze for the emitter (m).
const POUR_TOP: f32 = 0.75;

/// Free space below the maze for the sink (m).
const POUR_BOTTOM: f32 = 0.5;

/// A built-in scene file by name, checked.
pub fn builtin(name: &str) -> Result<Scene, SceneError> {
    let (_, text) = BUILTIN_SCENES.iter().find(|(n, _)| *n == name).ok_or_else(|| unknown(name))?;
    Scene::from_ron(text, name)
}

/// A scene by name (`maze`: the pour scene through the default maze; a built-in), or a RON file
/// by path.
pub fn load(name_or_path: &str) -> Result<Scene, SceneError> {
    if name_or_path == POUR {
        return Ok(pour_scene(&Maze::generate(&MazeSettings::default()), POUR_PARTICLES));
    }
    if BUILTIN_SCENES.iter().any(|(n, _)| *n == name_or_path) {
        return builtin(name_or_path);
    }
    if !std::path::Path::new(name_or_path).exists() {
        return Err(unknown(name_or_path));
    }
    Scene::from_file(name_or_path)
}

fn unknown(name: &str) -> SceneError {
    let names: Vec<&str> = BUILTIN_SCENES.iter().map(|(n, _)| *n).collect();
    SceneError(format!("unknown scene '{name}': not a built-in ({POUR}, {}) nor a file", names.join(", ")))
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

/// The pour scene: water poured from above the entry, winding down the maze, drained below the
/// exit and poured in again, so about `particles` particles stay live.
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
        physics: Physics {
            solver: SolverKind::Pbf,
            spacing: POUR_SPACING,
            k_gas: 3.0e5,
            viscosity: 5.0,
            ..Physics::default()
        },
        preset: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtins_and_the_pour_scene_load_and_validate() {
        for (name, _) in BUILTIN_SCENES {
            let s = load(name).unwrap();
            assert!(!s.fluid.is_empty(), "{name}");
        }
        let maze = load(POUR).unwrap();
        maze.validate().unwrap();
        assert!(!maze.walls.is_empty() && !maze.emitters.is_empty() && !maze.sinks.is_empty());
        let e = load("no-such-scene").unwrap_err();
        assert!(e.0.contains("unknown scene") && e.0.contains("dam-break") && e.0.contains("maze"), "{e}");
    }

    #[test]
    fn the_dam_break_is_the_martin_moyce_setup() {
        let s = builtin("dam-break").unwrap();
        let a = s.fluid[0].size().x;
        assert_eq!(s.fluid[0].size(), Vec2::new(a, 2.0 * a));
        assert_eq!(s.domain.size(), Vec2::new(4.0 * a, 3.0 * a));
        assert_eq!(s.fluid[0].min, s.domain.min);
    }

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
}
