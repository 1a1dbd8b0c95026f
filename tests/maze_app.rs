//! The maze plugin in a headless App: water poured into the maze drains, and regenerating the
//! maze while it flows loses nothing and leaves nothing inside a wall.

mod common;

use bevy::prelude::*;
use common::*;
use mazeflow::plugins::fluid_plugin::{FluidCounters, Particles};
use mazeflow::plugins::sandbox_plugin::{MazeConfig, RegenerateMaze};
use mazeflow::plugins::scene_plugin::SceneSources;
use mazeflow::sim::maze::MazeSettings;

#[test]
fn water_poured_into_the_default_maze_drains_at_the_exit() {
    let mut app = pour_app(MazeSettings::default(), 500);
    let mut guard = 0;
    while app.world().resource::<SceneSources>().first_drain.is_none() {
        app.update();
        guard += 1;
        assert!(guard < 20 * 60, "nothing drained within 20 simulated seconds");
    }
    let first = app.world().resource::<SceneSources>().first_drain.unwrap();
    println!("first drain after {first:.2} s");
    assert_healthy(&summary(&app), "pouring");
    assert_counted(&app, "pouring");
    // Poured water keeps coming and keeps draining: the count stays bounded by the cap.
    run_for(&mut app, 1.0);
    // The cap, and at most as much again resting in pockets, which the cap does not count.
    assert!(app.world().resource::<Particles>().len() <= 2 * 500);
    assert_counted(&app, "after a second more");
    assert!(app.world().resource::<SceneSources>().flow_rate > 0.0, "water flows out of the exit");
}

#[test]
fn a_hundred_regenerations_while_water_flows() {
    let small = MazeSettings { width: 5, height: 5, threshold: 0.5, ..MazeSettings::default() };
    let mut app = pour_app(small, 400);
    run_for(&mut app, 0.8);
    let rebuilds_before = app.world().resource::<FluidCounters>().wall_rebuilds;
    for seed in 0..100u64 {
        app.world_mut().resource_mut::<MazeConfig>().seed = seed;
        app.world_mut().write_message(RegenerateMaze);
        app.update();
        let s = summary(&app);
        assert_healthy(&s, &format!("regeneration {seed}"));
        assert_counted(&app, &format!("regeneration {seed}"));
    }
    let c = app.world().resource::<FluidCounters>();
    assert!(c.wall_rebuilds >= rebuilds_before + 100, "the collider followed every new maze");
    assert!(c.relocated > 0, "new walls landed on water and moved it out");
}

#[test]
fn a_regeneration_moves_the_sources_and_keeps_what_the_user_set_on_them() {
    let mut app = pour_app(MazeSettings::default(), 800);
    run_for(&mut app, 0.3);
    {
        let mut sources = app.world_mut().resource_mut::<SceneSources>();
        sources.emitters[0].emitter.rate = 1234.0;
        sources.emitters[0].emitter.max_live = Some(777);
    }
    let area = app.world().resource::<SceneSources>().emitters[0].emitter.area;
    let emitted = app.world().resource::<SceneSources>().emitted;
    // A seed whose entry is in another column moves the emitter above it.
    let moved = (2..200u64).find(|&seed| {
        let maze = mazeflow::sim::maze::Maze::generate(&MazeSettings { seed, ..MazeSettings::default() });
        maze.entry != mazeflow::sim::maze::Maze::generate(&MazeSettings::default()).entry
    });
    app.world_mut().resource_mut::<MazeConfig>().seed = moved.unwrap();
    app.world_mut().write_message(RegenerateMaze);
    app.update();
    let s = app.world().resource::<SceneSources>();
    let e = &s.emitters[0].emitter;
    assert_eq!((e.rate, e.max_live), (1234.0, Some(777)), "the user's rate and cap survive");
    assert_ne!(e.area, area, "the emitter follows the entry");
    assert!(s.emitted >= emitted, "the counts go on");
    assert_counted(&app, "after the regeneration");
}
