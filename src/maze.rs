//! `MazePlugin`: the maze as wall entities, regenerated on request while the water flows.
//!
//! A [`RegenerateMaze`] message rebuilds the pour scene's layout from [`MazeConfig`]: the old
//! wall entities are despawned and new ones spawned, the domain, emitter and sink follow, and
//! the particles stay. The fluid's wall sync rebuilds its collider and moves any particle that a
//! new wall covers to the nearest free spot, so none is lost or left inside.

use crate::fluid::{FluidDomain, FluidStep, Wall};
use crate::scene::{ScenePlugin, SceneSources};
use crate::sim::maze::{
    Maze, MazeAlgorithm, MazeLayout, MazeSettings, MazeStats, POUR_PARTICLE_RANGE, POUR_PARTICLES, SIZE_RANGE,
    pour_scene,
};
use crate::sim::sources::EmitterState;
use bevy::prelude::*;

/// Which generator the maze uses (mirrors the core's [`MazeAlgorithm`] for reflection).
#[derive(Reflect, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum MazeKind {
    /// The seed's threshold algorithm.
    #[default]
    Threshold,
    /// Recursive backtracker plus threshold loops.
    Backtracker,
    /// Kruskal toward vertical passages plus threshold loops.
    Kruskal,
}

impl From<MazeKind> for MazeAlgorithm {
    fn from(k: MazeKind) -> Self {
        match k {
            MazeKind::Threshold => Self::Threshold,
            MazeKind::Backtracker => Self::Backtracker,
            MazeKind::Kruskal => Self::Kruskal,
        }
    }
}

/// The maze to build, editable at run time; values are clamped to safe ranges when used.
#[derive(Resource, Reflect, Clone, Debug, PartialEq)]
#[reflect(Resource)]
pub struct MazeConfig {
    /// Generator. Default: `Threshold`.
    pub algorithm: MazeKind,
    /// Cells across (2..=200). Default: `12`.
    pub width: u32,
    /// Cells down (2..=200). Default: `12`.
    pub height: u32,
    /// Chance an inner wall is left out (0..=1). Default: `0.35`.
    pub threshold: f32,
    /// Extra threshold for horizontal walls, toward down-flow (−1..=1). Default: `0.15`.
    pub bias: f32,
    /// Random seed. Default: `1`.
    pub seed: u64,
    /// Open the fewest walls that join entry and exit. Default: `true`.
    pub guarantee_path: bool,
    /// Particles kept live by the emitter (1..=200000). Default: `3000`.
    pub particles: usize,
}

impl Default for MazeConfig {
    fn default() -> Self {
        let s = MazeSettings::default();
        Self {
            algorithm: MazeKind::Threshold,
            width: s.width,
            height: s.height,
            threshold: s.threshold,
            bias: s.bias,
            seed: s.seed,
            guarantee_path: s.guarantee_path,
            particles: POUR_PARTICLES,
        }
    }
}

impl MazeConfig {
    /// The generator settings, every value clamped (a NaN falls back to the default).
    pub fn settings(&self) -> MazeSettings {
        let d = MazeSettings::default();
        let unit = |v: f32, lo: f32, fallback: f32| if v.is_finite() { v.clamp(lo, 1.0) } else { fallback };
        MazeSettings {
            algorithm: self.algorithm.into(),
            width: self.width.clamp(*SIZE_RANGE.start(), *SIZE_RANGE.end()),
            height: self.height.clamp(*SIZE_RANGE.start(), *SIZE_RANGE.end()),
            threshold: unit(self.threshold, 0.0, d.threshold),
            bias: unit(self.bias, -1.0, d.bias),
            seed: self.seed,
            guarantee_path: self.guarantee_path,
        }
    }
}

/// Asks for the maze to be rebuilt from [`MazeConfig`].
#[derive(Message, Debug, Clone, Copy, Default)]
pub struct RegenerateMaze;

/// The maze standing now, with its layout and statistics.
#[derive(Resource, Debug, Clone)]
pub struct CurrentMaze {
    /// The grid.
    pub maze: Maze,
    /// Where it sits in the world.
    pub layout: MazeLayout,
    /// What the water faces.
    pub stats: MazeStats,
}

/// Maze generation and regeneration (needs [`ScenePlugin`] and the fluid plugin).
pub struct MazePlugin;

impl Plugin for MazePlugin {
    fn build(&self, app: &mut App) {
        if !app.is_plugin_added::<ScenePlugin>() {
            app.add_plugins(ScenePlugin);
        }
        app.init_resource::<MazeConfig>()
            .add_message::<RegenerateMaze>()
            .add_systems(FixedUpdate, regenerate.before(FluidStep).before(crate::scene::SourceSystems));
    }
}

/// Rebuilds walls, domain and sources from the config when asked; particles are left alone.
fn regenerate(
    mut requests: MessageReader<RegenerateMaze>,
    config: Res<MazeConfig>,
    walls: Query<Entity, With<Wall>>,
    mut commands: Commands,
    mut domain: ResMut<FluidDomain>,
    mut sources: ResMut<SceneSources>,
) {
    if requests.read().count() == 0 {
        return;
    }
    let maze = Maze::generate(&config.settings());
    let scene = pour_scene(&maze, config.particles.clamp(*POUR_PARTICLE_RANGE.start(), *POUR_PARTICLE_RANGE.end()));
    for e in &walls {
        commands.entity(e).despawn();
    }
    for w in &scene.walls {
        commands.spawn((Name::new("maze wall"), Wall(Rect::from_corners(w.min, w.max))));
    }
    let rect = Rect::from_corners(scene.domain.min, scene.domain.max);
    if domain.0 != rect {
        domain.0 = rect;
    }
    sources.emitters = scene.emitters.iter().cloned().map(EmitterState::new).collect();
    sources.sinks = scene.sinks.iter().map(|s| s.area).collect();
    let layout = MazeLayout::pour(&maze);
    let stats = maze.stats();
    commands.insert_resource(CurrentMaze { maze, layout, stats });
}
