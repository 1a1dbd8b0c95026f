//! Scene files: the domain, walls, fluid blocks, emitters, sinks and physics of a run, or a maze
//! the pour scene lays out ([`pour`]).
//!
//! Scenes are RON (`docs/scenes.md`), versioned ([`SCENE_VERSION`]). Every value is checked when
//! a scene loads, and a bad one is reported in one line naming the field. The built-in scenes
//! are in [`crate::sim::catalog`].

pub mod pockets;
pub mod pour;
pub mod sources;

use super::geom::Aabb;
use super::physics::{Physics, Preset};
use glam::Vec2;
use pour::PourMaze;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::ops::RangeInclusive;

/// The most particles a scene may fill in or keep live; beyond this a run would not fit a toy's
/// budget.
pub const MAX_PARTICLES: usize = 2_000_000;

/// The bounds of a particle count: `--particles`, an emitter's `max_live`, the panel's cap.
pub const PARTICLE_COUNT: RangeInclusive<usize> = 1..=MAX_PARTICLES;

/// The bounds of an emitter's rate (particles/s).
pub const EMITTER_RATE: RangeInclusive<f32> = 0.0..=1e7;

/// The scene format this build writes, and the newest it reads.
pub const SCENE_VERSION: u32 = 1;

/// Most walls a scene may hold, drawn ones included: a 200 × 200 maze lays out about 120 000.
pub const MAX_WALLS: usize = 250_000;

/// Most edits a maze may carry.
pub const MAX_EDITS: usize = 10_000;

/// Largest side of a domain (m): a toy's world, and far inside f32's exact range.
pub const MAX_DOMAIN: f32 = 1000.0;

/// Most bytes of scene text read: far more than any scene within the other bounds needs.
pub const MAX_SCENE_BYTES: usize = 16 << 20;

/// Why a scene could not be used: one line for the user.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SceneError(pub String);

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for SceneError {}

impl From<String> for SceneError {
    fn from(msg: String) -> Self {
        Self(msg)
    }
}

fn err<T>(msg: impl Into<String>) -> Result<T, SceneError> {
    Err(SceneError(msg.into()))
}

/// A source of particles: fills its rectangle's lattice sites at `rate` particles per second.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Emitter {
    /// Where particles appear (m).
    pub area: Aabb,
    /// Particles per second (1/s, within [`EMITTER_RATE`]).
    pub rate: f32,
    /// Initial velocity (m/s).
    #[serde(default)]
    pub velocity: Vec2,
    /// Emit only while fewer particles than this are live (within [`PARTICLE_COUNT`]), so drained
    /// water is poured in again and the count stays bounded. Default: no limit.
    #[serde(default)]
    pub max_live: Option<usize>,
}

/// A drain: particles inside its rectangle are removed and counted.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sink {
    /// Where particles are removed (m).
    pub area: Aabb,
}

/// A whole scene as a file describes it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// The format's version (1 when a file leaves it out).
    #[serde(default = "first_version")]
    pub version: u32,
    /// Name shown in summaries.
    pub name: String,
    /// The box particles live in (m); a scene with a `maze` takes the maze's.
    #[serde(default)]
    pub domain: Aabb,
    /// Rectangles filled with particles at the spacing at the start.
    #[serde(default)]
    pub fluid: Vec<Aabb>,
    /// Static walls (m); zero thickness allowed.
    #[serde(default)]
    pub walls: Vec<Aabb>,
    /// Particle sources.
    #[serde(default)]
    pub emitters: Vec<Emitter>,
    /// Particle drains.
    #[serde(default)]
    pub sinks: Vec<Sink>,
    /// Everything the solver reads (spacing and gravity included); unset fields take defaults.
    #[serde(default)]
    pub physics: Physics,
    /// A named trade of speed for accuracy, applied over `physics` when the scene loads.
    #[serde(default)]
    pub preset: Option<Preset>,
    /// A maze the pour scene lays out, with a player's edits: the domain, walls, emitter and sink
    /// come from it, so a file that has one sets none of those.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub maze: Option<PourMaze>,
}

fn first_version() -> u32 {
    1
}

impl Scene {
    /// Parses RON text (laying out its maze, applying its preset) and checks it; `origin` names
    /// the text in messages.
    pub fn from_ron(text: &str, origin: &str) -> Result<Self, SceneError> {
        let named = |e: String| SceneError(format!("{origin}: {e}"));
        if text.len() > MAX_SCENE_BYTES {
            return Err(named(format!(
                "the scene is {} bytes, more than the {MAX_SCENE_BYTES} a scene may be",
                text.len()
            )));
        }
        let scene: Scene = ron::from_str(text)
            .map_err(|e| SceneError(format!("{origin}:{}:{}: {}", e.span.start.line, e.span.start.col, e.code)))?;
        scene.finish().map_err(|e| named(e.0))
    }

    /// A scene as a file (or a level holding one) gave it, made whole: its version checked, its
    /// maze laid out, its preset applied, every value checked.
    pub fn finish(mut self) -> Result<Self, SceneError> {
        if self.version == 0 || self.version > SCENE_VERSION {
            return err(format!(
                "version {} is not a scene version this mazeflow reads (1..={SCENE_VERSION}); a newer mazeflow wrote it",
                self.version
            ));
        }
        if let Some(spec) = self.maze.take() {
            self = self.with_maze(spec)?;
        }
        if let Some(preset) = self.preset {
            preset.apply(&mut self.physics);
        }
        self.validate()?;
        Ok(self)
    }

    /// This file's settings over the pour scene `spec` lays out: its name, fluid blocks,
    /// physics and preset, the maze's domain, walls, emitter and sink. A file with a maze that
    /// sets any of those itself is refused.
    fn with_maze(self, spec: PourMaze) -> Result<Self, String> {
        if self.domain != Aabb::default()
            || !self.walls.is_empty()
            || !self.emitters.is_empty()
            || !self.sinks.is_empty()
        {
            return Err(
                "a scene with a maze takes its domain, walls, emitters and sinks from the maze; set none of them"
                    .into(),
            );
        }
        spec.validate()?;
        let mut scene = pour::build(&spec.canonical());
        (scene.name, scene.fluid, scene.physics, scene.preset) = (self.name, self.fluid, self.physics, self.preset);
        Ok(scene)
    }

    /// Reads and checks a RON scene file.
    pub fn from_file(path: &str) -> Result<Self, SceneError> {
        let too_big = |n: u64| {
            SceneError(format!("{path}: the file is {n} bytes, more than the {MAX_SCENE_BYTES} a scene may be"))
        };
        let meta = std::fs::metadata(path).map_err(|e| SceneError(format!("cannot read {path}: {e}")))?;
        if meta.len() > MAX_SCENE_BYTES as u64 {
            return Err(too_big(meta.len()));
        }
        let text = std::fs::read_to_string(path).map_err(|e| SceneError(format!("cannot read {path}: {e}")))?;
        Self::from_ron(&text, path)
    }

    /// The scene as a file says it, in RON, which [`Self::from_ron`] loads to the same scene: a
    /// scene with a maze as its `maze:` block (the walls, domain and sources follow from it),
    /// any other with its walls written out. The preset is not written, as its settings are
    /// already in `physics`.
    pub fn to_ron(&self) -> String {
        let mut file = self.clone();
        file.version = SCENE_VERSION;
        file.preset = None;
        if file.maze.is_some() {
            (file.domain, file.walls, file.emitters, file.sinks) = (Aabb::default(), vec![], vec![], vec![]);
        }
        let config = ron::ser::PrettyConfig::new().depth_limit(3);
        // Plain numbers, strings and enums: serialising cannot fail.
        ron::ser::to_string_pretty(&file, config).unwrap_or_default()
    }

    /// Checks every value; the message names the first bad one.
    pub fn validate(&self) -> Result<(), SceneError> {
        if !self.domain.is_valid() || self.domain.size().min_element() <= 0.0 {
            return err(format!("domain must be a finite box of positive size, got {}", self.domain));
        }
        if self.domain.size().max_element() > MAX_DOMAIN || self.domain.min.abs().max_element() > MAX_DOMAIN {
            return err(format!("domain must lie within {MAX_DOMAIN} m of the origin, got {}", self.domain));
        }
        if self.walls.len() > MAX_WALLS {
            return err(format!(
                "the scene has {} walls, more than the {MAX_WALLS} a scene may hold",
                self.walls.len()
            ));
        }
        for (what, n) in [("fluid", self.fluid.len()), ("emitters", self.emitters.len()), ("sinks", self.sinks.len())] {
            if n > MAX_WALLS {
                return err(format!("the scene has {n} {what}, more than the {MAX_WALLS} a scene may hold"));
            }
        }
        self.physics.validate()?;
        let spacing = self.physics.spacing;
        if spacing > self.domain.size().min_element() {
            return err(format!("physics.spacing {spacing} is larger than the domain"));
        }
        let inside = |what: &str, k: usize, r: &Aabb| -> Result<(), SceneError> {
            if !r.is_valid() {
                return err(format!("{what}[{k}] must have finite corners with min <= max, got {r}"));
            }
            if !(self.domain.contains(r.min) && self.domain.contains(r.max)) {
                return err(format!("{what}[{k}] {r} lies outside the domain {}", self.domain));
            }
            Ok(())
        };
        for (k, r) in self.walls.iter().enumerate() {
            inside("walls", k, r)?;
        }
        for (k, r) in self.fluid.iter().enumerate() {
            inside("fluid", k, r)?;
        }
        for (k, e) in self.emitters.iter().enumerate() {
            inside("emitters", k, &e.area)?;
            if !EMITTER_RATE.contains(&e.rate) {
                let (lo, hi) = (EMITTER_RATE.start(), EMITTER_RATE.end());
                return err(format!("emitters[{k}].rate must be within {lo}..={hi} particles/s, got {}", e.rate));
            }
            if !e.velocity.is_finite() {
                return err(format!("emitters[{k}].velocity must be finite, got {}", e.velocity));
            }
            if let Some(n) = e.max_live.filter(|n| !PARTICLE_COUNT.contains(n)) {
                return err(format!("emitters[{k}].max_live must be within 1..={MAX_PARTICLES}, got {n}"));
            }
        }
        for (k, s) in self.sinks.iter().enumerate() {
            inside("sinks", k, &s.area)?;
        }
        let n = self.fill_count();
        if n > MAX_PARTICLES as f64 {
            return err(format!(
                "the fluid blocks would hold {n:.0} particles (limit {MAX_PARTICLES}); raise physics.spacing"
            ));
        }
        Ok(())
    }

    /// Lattice sites the fluid blocks hold at the current spacing (walls not subtracted).
    fn fill_count(&self) -> f64 {
        self.fluid
            .iter()
            .map(|r| {
                let s = r.size() / self.physics.spacing;
                f64::from(s.x.floor().max(0.0)) * f64::from(s.y.floor().max(0.0))
            })
            .sum()
    }

    /// Sets the spacing so the fluid blocks hold about `n` particles, and checks the result.
    pub fn set_particle_count(&mut self, n: usize) -> Result<(), SceneError> {
        if !PARTICLE_COUNT.contains(&n) {
            return err(format!("--particles must be within 1..={MAX_PARTICLES}, got {n}"));
        }
        let area: f32 = self.fluid.iter().map(Aabb::area).sum();
        if area <= 0.0 {
            return err(format!("scene '{}' has no fluid blocks for --particles to fill", self.name));
        }
        self.physics.spacing = (area / n as f32).sqrt();
        self.validate()
    }

    /// Lattice sites of one block at the spacing, cell-centred.
    pub fn lattice(&self, block: &Aabb) -> Vec<Vec2> {
        let dx = self.physics.spacing;
        let nx = (block.size().x / dx).floor() as usize;
        let ny = (block.size().y / dx).floor() as usize;
        let mut sites = Vec::with_capacity(nx * ny);
        for j in 0..ny {
            for i in 0..nx {
                sites.push(block.min + Vec2::new((i as f32 + 0.5) * dx, (j as f32 + 0.5) * dx));
            }
        }
        sites
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::physics::SolverKind;

    fn base() -> Scene {
        Scene::from_ron(
            "(name: \"t\", domain: (min: (0, 0), max: (4, 3)), fluid: [(min: (0, 0), max: (1, 2))])",
            "t.ron",
        )
        .unwrap()
    }

    #[test]
    fn a_preset_in_a_scene_file_is_applied_on_load() {
        let text = r#"(name: "p", domain: (min: (0, 0), max: (1, 1)), physics: (spacing: 0.05), preset: Some(fast))"#;
        let scene = Scene::from_ron(text, "p.ron").unwrap();
        assert_eq!((scene.physics.solver, scene.physics.iterations), (SolverKind::Pbf, 2));
        assert_eq!(scene.physics.spacing, 0.05);
    }

    #[test]
    fn parse_errors_give_line_and_column() {
        let e = Scene::from_ron("(\n  name: \"x\",\n  domain: oops,\n)", "bad.ron").unwrap_err();
        assert!(e.0.starts_with("bad.ron:3:"), "{e}");
        assert!(!e.0.contains('\n'));
        let e = Scene::from_ron("(name: \"x\", domain: (min: (0, 0), max: (1, 1)), spacing: 0.1)", "old.ron");
        assert!(e.unwrap_err().0.contains("spacing"), "a top-level spacing is refused, not ignored");
    }

    #[test]
    fn non_physical_values_are_named() {
        type Edit = Box<dyn Fn(&mut Scene)>;
        let cases: Vec<(Edit, &str)> = vec![
            (Box::new(|s| s.physics.spacing = 0.0), "physics.spacing"),
            (Box::new(|s| s.physics.spacing = -1.0), "physics.spacing"),
            (Box::new(|s| s.physics.spacing = f32::NAN), "physics.spacing"),
            (
                Box::new(|s| {
                    s.domain = Aabb::from_corners(Vec2::ZERO, Vec2::splat(0.5));
                    s.fluid.clear();
                    s.physics.spacing = 0.8;
                }),
                "larger than the domain",
            ),
            (Box::new(|s| s.physics.rest_density = 0.0), "physics.rest_density"),
            (Box::new(|s| s.physics.smoothing_ratio = -2.0), "physics.smoothing_ratio"),
            (Box::new(|s| s.physics.k_gas = f32::NAN), "physics.k_gas"),
            (Box::new(|s| s.physics.friction = 2.0), "physics.friction"),
            (Box::new(|s| s.physics.gravity = Vec2::new(0.0, -2000.0)), "physics.gravity"),
            (
                Box::new(|s| s.walls.push(Aabb::from_corners(Vec2::new(3.0, 1.0), Vec2::new(9.0, 2.0)))),
                "outside the domain",
            ),
            (
                Box::new(|s| {
                    s.fluid[0] = Aabb::from_corners(Vec2::ZERO, Vec2::new(4.0, 3.0));
                    s.physics.spacing = 0.001;
                }),
                "limit",
            ),
            (
                Box::new(|s| {
                    s.emitters.push(Emitter {
                        area: s.fluid[0],
                        rate: f32::INFINITY,
                        velocity: Vec2::ZERO,
                        max_live: None,
                    })
                }),
                "rate",
            ),
            (
                Box::new(|s| {
                    s.emitters.push(Emitter { area: s.fluid[0], rate: 1.0, velocity: Vec2::ZERO, max_live: Some(0) })
                }),
                "max_live",
            ),
        ];
        for (edit, needle) in cases {
            let mut s = base();
            edit(&mut s);
            let e = s.validate().unwrap_err();
            assert!(e.0.contains(needle), "expected '{needle}' in '{e}'");
        }
    }

    #[test]
    fn particle_count_sets_the_spacing() {
        let mut s = base();
        s.set_particle_count(2000).unwrap();
        let n: usize = s.fluid.iter().map(|b| s.lattice(b).len()).sum();
        assert!((1800..=2200).contains(&n), "{n}");
        assert!(s.set_particle_count(0).is_err());
        // Finer than the spacing's bound: refused, not clamped after the fill.
        s.fluid[0] = Aabb::from_corners(Vec2::ZERO, Vec2::splat(0.5));
        assert!(s.set_particle_count(1_000_000).unwrap_err().0.contains("physics.spacing"));
    }
}
