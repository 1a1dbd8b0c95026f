//! One pipeline: the path the demo and `mazeflow headless` run (the Bevy stage systems in a
//! headless App) and the path the sweep and the benchmarks time (the core's `Simulation`, no Bevy
//! around it) give bit-identical particle states, for both solvers, over a second of the dam
//! break and of the pour scene with a maze regenerated halfway.

mod common;

use bevy::prelude::*;
use common::*;
use mazeflow::plugins::fluid_plugin::{FluidCounters, Particles};
use mazeflow::plugins::maze_plugin::{MazeConfig, RegenerateMaze};
use mazeflow::plugins::scene_plugin::SceneSources;
use mazeflow::sim::catalog::{POUR_PARTICLES, pour_scene};
use mazeflow::sim::maze::{Maze, MazeSettings};
use mazeflow::sim::physics::SolverKind;
use mazeflow::sim::scene::Scene;
use mazeflow::sim::simulation::Simulation;

/// The frame the App's fixed step covers, as the systems see it.
fn frame(app: &App) -> f32 {
    app.world().resource::<Time<Fixed>>().timestep().as_secs_f32()
}

/// Steps the App and the core side by side for `frames` frames, comparing the particles after
/// every frame; `regenerate` is called on both once, before frame `at`.
fn lockstep(scene: &Scene, frames: usize, at: usize, mut regenerate: impl FnMut(&mut App, &mut Simulation)) {
    let mut app = app_for(scene);
    let mut sim = Simulation::from_scene(scene);
    assert_eq!(app.world().resource::<Particles>().0, sim.fluid.store, "{}: the same start", scene.name);
    let dt = frame(&app);
    for k in 0..frames {
        if k == at {
            regenerate(&mut app, &mut sim);
        }
        app.update();
        sim.step(dt);
        let what = format!("{} ({}), frame {k}", scene.name, scene.physics.solver);
        assert_eq!(app.world().resource::<Particles>().0, sim.fluid.store, "{what}");
        let counters = app.world().resource::<FluidCounters>();
        assert_eq!(counters.substeps, sim.fluid.counters.substeps, "{what}");
        assert_eq!(app.world().resource::<SceneSources>().0, sim.sources, "{what}");
    }
    assert!(sim.fluid.counters.sim_time > 0.99, "covered {} s", sim.fluid.counters.sim_time);
}

#[test]
fn the_dam_break_steps_identically_in_the_app_and_the_core() {
    for solver in [SolverKind::Wcsph, SolverKind::Pbf] {
        let s = scene("dam-break", Some(1200), |s| s.physics.solver = solver);
        lockstep(&s, 60, usize::MAX, |_, _| {});
    }
}

#[test]
fn the_pour_scene_with_a_regeneration_steps_identically_in_the_app_and_the_core() {
    let first = MazeSettings { width: 6, height: 6, threshold: 0.5, ..MazeSettings::default() };
    let second = MazeSettings { seed: 7, ..first };
    for solver in [SolverKind::Wcsph, SolverKind::Pbf] {
        let mut s = pour_scene(&Maze::generate(&first), POUR_PARTICLES);
        s.physics.solver = solver;
        lockstep(&s, 60, 30, |app, sim| {
            app.insert_resource(MazeConfig(second));
            app.world_mut().write_message(RegenerateMaze);
            sim.relayout(&pour_scene(&Maze::generate(&second), POUR_PARTICLES));
        });
    }
}
