//! The scenes mazeflow knows by name: the built-in scene files under `assets/scenes/` (compiled
//! in, so the binary runs from any directory) and the pour scene ([`crate::sim::scene::pour`]).

use super::maze::MazeSettings;
use super::scene::pour::{self, PourMaze};
use super::scene::{Scene, SceneError};

/// The scene files compiled into the binary, by name.
pub const BUILTIN_SCENES: [(&str, &str); 2] = [
    ("dam-break", include_str!("../../assets/scenes/dam-break.ron")),
    ("hydrostatic", include_str!("../../assets/scenes/hydrostatic.ron")),
];

pub use super::scene::pour::{POUR, POUR_CELL, POUR_PARTICLES, POUR_SPACING, pour_layout, pour_scene};

/// A built-in scene file by name, checked.
pub fn builtin(name: &str) -> Result<Scene, SceneError> {
    let (_, text) = BUILTIN_SCENES.iter().find(|(n, _)| *n == name).ok_or_else(|| unknown(name))?;
    Scene::from_ron(text, name)
}

/// A scene by name (`maze`: the pour scene through the default maze; a built-in), or a RON file
/// by path.
pub fn load(name_or_path: &str) -> Result<Scene, SceneError> {
    if name_or_path == POUR {
        return Ok(pour::build(&PourMaze::new(MazeSettings::default(), POUR_PARTICLES)));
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

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec2;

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
}
