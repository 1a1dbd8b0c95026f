//! Shared helpers for the headless-App tests.
#![allow(dead_code)]

use bevy::prelude::*;
use mazeflow::headless::{Summary, create_app, summarize};
use mazeflow::plugins::fluid_plugin::{FluidCounters, Particles};
use mazeflow::plugins::sandbox_plugin::MazeConfig;
use mazeflow::plugins::scene_plugin::{SceneSources, load_scene};
use mazeflow::sim::catalog::builtin;
use mazeflow::sim::maze::MazeSettings;
use mazeflow::sim::scene::Scene;
use mazeflow::sim::scene::pour::{self, PourMaze};

/// A built-in scene, optionally at about `particles` particles, edited and checked.
pub fn scene(name: &str, particles: Option<usize>, edit: impl FnOnce(&mut Scene)) -> Scene {
    let mut s = builtin(name).expect("built-in scene");
    if let Some(n) = particles {
        s.set_particle_count(n).unwrap();
    }
    edit(&mut s);
    s.validate().unwrap();
    s
}

/// A headless App with `scene` loaded.
pub fn app_for(scene: &Scene) -> App {
    let mut app = create_app();
    load_scene(app.world_mut(), scene);
    app
}

/// A headless App with a built-in scene loaded, optionally at about `particles` particles.
pub fn app_with(name: &str, particles: Option<usize>, edit: impl FnOnce(&mut Scene)) -> App {
    app_for(&scene(name, particles, edit))
}

/// Steps until `seconds` of simulated time are covered.
pub fn run_for(app: &mut App, seconds: f64) {
    let target = app.world().resource::<FluidCounters>().sim_time + seconds;
    let mut guard = 0;
    while app.world().resource::<FluidCounters>().sim_time < target - 1e-9 {
        app.update();
        guard += 1;
        assert!(guard < 100_000, "simulated time stalled");
    }
}

/// The run's summary now.
pub fn summary(app: &App) -> Summary {
    summarize(app.world(), "test", 0.0)
}

/// Asserts the state every run must keep: finite, nothing inside a wall or out of the domain.
pub fn assert_healthy(s: &Summary, what: &str) {
    assert_eq!(s.stats.nonfinite, 0, "{what}: non-finite particles");
    assert_eq!(s.stats.escaped, 0, "{what}: escaped particles");
    assert!(s.stats.kinetic_energy.is_finite(), "{what}: kinetic energy {}", s.stats.kinetic_energy);
}

/// The pour scene through the maze `settings` describe, keeping `particles` live: a maze the
/// sandbox edits.
pub fn pour_app(settings: MazeSettings, particles: usize) -> App {
    let mut app = app_for(&pour::build(&PourMaze::new(settings, particles)));
    app.insert_resource(MazeConfig(settings));
    app
}

/// Live particles must equal emitted − drained − erased − recycled, exactly.
pub fn assert_counted(app: &App, what: &str) {
    let live = app.world().resource::<Particles>().len() as u64;
    let s = app.world().resource::<SceneSources>();
    assert_eq!(
        live,
        s.emitted - s.removed(),
        "{what}: live {live}, emitted {}, drained {}, erased {}, recycled {}",
        s.emitted,
        s.drained,
        s.erased,
        s.recycled
    );
}
