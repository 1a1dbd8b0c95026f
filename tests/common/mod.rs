//! Shared helpers for the headless-App tests.
#![allow(dead_code)]

use bevy::prelude::*;
use mazeflow::fluid::{FluidCounters, Particles};
use mazeflow::headless::{Summary, create_app, summarize};
use mazeflow::maze::MazeConfig;
use mazeflow::scene::{SceneSources, load_scene};
use mazeflow::sim::maze::{Maze, pour_scene};
use mazeflow::sim::scene::Scene;

/// A headless App with `scene` loaded, optionally at about `particles` particles.
pub fn app_with(scene: &str, particles: Option<usize>, edit: impl FnOnce(&mut Scene)) -> App {
    let mut s = Scene::load(scene).expect("built-in scene");
    if let Some(n) = particles {
        s.set_particle_count(n).unwrap();
    }
    edit(&mut s);
    s.validate().unwrap();
    let mut app = create_app();
    load_scene(app.world_mut(), &s);
    app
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

/// The pour scene through the maze `config` describes, keeping `particles` live.
pub fn pour_app(config: MazeConfig, particles: usize) -> App {
    let config = MazeConfig { particles, ..config };
    let mut app = create_app();
    let scene = pour_scene(&Maze::generate(&config.settings()), particles);
    load_scene(app.world_mut(), &scene);
    app.insert_resource(config);
    app
}

/// Live particles must equal emitted − drained − erased, exactly.
pub fn assert_counted(app: &App, what: &str) {
    let live = app.world().resource::<Particles>().len() as u64;
    let s = app.world().resource::<SceneSources>();
    assert_eq!(
        live,
        s.emitted - s.drained - s.erased,
        "{what}: live {live}, emitted {}, drained {}, erased {}",
        s.emitted,
        s.drained,
        s.erased
    );
}
