//! One pipeline: the path the demo and `mazeflow headless` run (the Bevy stage systems in a
//! headless App) and the path the sweep and the benchmarks time (the core's `Simulation`, no Bevy
//! around it) give bit-identical particle states, for both solvers and the `open` preset, over a
//! second of the dam break and of the pour scene, with pointer tools, a change of settings, the
//! sandbox's edits, undo and redo, and a maze regenerated on the way.

mod common;

use bevy::prelude::*;
use common::*;
use mazeflow::plugins::fluid_plugin::{FluidConfig, FluidCounters, Particles};
use mazeflow::plugins::sandbox_plugin::{MazeConfig, RegenerateMaze, WorldInput};
use mazeflow::plugins::scene_plugin::SceneSources;
use mazeflow::plugins::tool_plugin::UseTool;
use mazeflow::sim::catalog::POUR_PARTICLES;
use mazeflow::sim::geom::Aabb;
use mazeflow::sim::maze::MazeSettings;
use mazeflow::sim::maze::edits::{Edge, Edit};
use mazeflow::sim::physics::{Physics, Preset, SolverKind};
use mazeflow::sim::play::sandbox::{Change, Input, Sandbox};
use mazeflow::sim::scene::Scene;
use mazeflow::sim::scene::pour::{self, PourMaze};
use mazeflow::sim::simulation::Simulation;
use mazeflow::sim::tools::Tool;

/// The frame the App's fixed step covers, as the systems see it.
fn frame(app: &App) -> f32 {
    app.world().resource::<Time<Fixed>>().timestep().as_secs_f32()
}

/// What happens to both runs before a frame.
enum Event {
    /// A pointer tool, as the demo's pointer sends it.
    Tool(Tool),
    /// New settings, as the panel writes them.
    Settings(fn(&mut Physics)),
    /// A new maze.
    Regenerate(MazeSettings),
    /// A change to the world, as the pointer and the panel send it.
    World(Input),
}

/// Steps the App and the core side by side for `frames` frames, comparing the particles, the
/// substeps and the sources after every frame; each event happens to both before its frame.
fn lockstep(scene: &Scene, frames: usize, events: &[(usize, Event)]) {
    let mut app = app_for(scene);
    let mut sim = Simulation::from_scene(scene);
    let mut sandbox = Sandbox::new(scene);
    assert_eq!(app.world().resource::<Particles>().0, sim.fluid.store, "{}: the same start", scene.name);
    let dt = frame(&app);
    for k in 0..frames {
        for (_, event) in events.iter().filter(|(at, _)| *at == k) {
            match event {
                Event::Tool(tool) => {
                    app.world_mut().write_message(UseTool(*tool));
                    sim.apply_tool(*tool);
                }
                Event::Settings(edit) => {
                    let mut physics = app.world().resource::<FluidConfig>().0;
                    edit(&mut physics);
                    app.world_mut().resource_mut::<FluidConfig>().0 = physics;
                    sim.fluid.configure(&physics);
                }
                Event::Regenerate(maze) => {
                    app.insert_resource(MazeConfig(*maze));
                    app.world_mut().write_message(RegenerateMaze);
                    sandbox.apply(Change::Regenerate(*maze)).unwrap();
                    sim.relayout(sandbox.scene());
                }
                Event::World(input) => {
                    app.world_mut().write_message(WorldInput(*input));
                    if sandbox.input(*input).unwrap() != Default::default() {
                        sim.relayout(sandbox.scene());
                    }
                }
            }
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

/// Tools in the dam-break tank: a push across the column, a pour beside it, an erase.
fn dam_break_tools() -> Vec<(usize, Event)> {
    let at = bevy::math::Vec2::new(0.5, 0.6);
    vec![
        (10, Event::Tool(Tool::Push { at, radius: 0.3, velocity: bevy::math::Vec2::new(3.0, 1.0) })),
        (
            20,
            Event::Tool(Tool::Pour {
                at: bevy::math::Vec2::new(2.5, 2.0),
                radius: 0.2,
                rate: 900.0,
                seconds: 1.0 / 60.0,
            }),
        ),
        (
            21,
            Event::Tool(Tool::Pour {
                at: bevy::math::Vec2::new(2.5, 2.0),
                radius: 0.2,
                rate: 900.0,
                seconds: 1.0 / 60.0,
            }),
        ),
        (30, Event::Tool(Tool::Erase { at, radius: 0.15 })),
        (40, Event::Tool(Tool::Pull { at: bevy::math::Vec2::new(1.5, 0.3), radius: 0.4 })),
    ]
}

#[test]
fn the_dam_break_steps_identically_in_the_app_and_the_core() {
    for solver in [SolverKind::Wcsph, SolverKind::Pbf] {
        let s = scene("dam-break", Some(1200), |s| s.physics.solver = solver);
        lockstep(&s, 60, &dam_break_tools());
    }
}

#[test]
fn the_open_preset_with_tools_and_a_change_of_settings_steps_identically() {
    let s = scene("dam-break", Some(1200), |s| Preset::Open.apply(&mut s.physics));
    let mut events = dam_break_tools();
    // Halfway, a switch to `balanced`, then a finer CFL and a new gravity: the solver keeps its
    // history through the first, and both take the same clamp.
    events.push((25, Event::Settings(|p| Preset::Balanced.apply(p))));
    events.push((35, Event::Settings(|p| (p.cfl, p.gravity) = (0.7, bevy::math::Vec2::new(2.0, -9.0)))));
    events.push((45, Event::Settings(|p| p.xsph = f32::NAN)));
    lockstep(&s, 60, &events);
}

#[test]
fn the_pour_scene_with_a_regeneration_steps_identically_in_the_app_and_the_core() {
    let first = MazeSettings { width: 6, height: 6, threshold: 0.5, ..MazeSettings::default() };
    let second = MazeSettings { seed: 7, ..first };
    for (solver, preset) in [(SolverKind::Wcsph, None), (SolverKind::Pbf, None), (SolverKind::Pbf, Some(Preset::Open))]
    {
        let mut s = pour::build(&PourMaze::new(first, POUR_PARTICLES));
        s.physics.solver = solver;
        if let Some(p) = preset {
            p.apply(&mut s.physics);
        }
        let at = |x, y| bevy::math::Vec2::new(x, y);
        let events = [
            (15, Event::Tool(Tool::Erase { at: at(0.8, 2.6), radius: 0.3 })),
            (20, Event::World(Input::Change(Change::Edit(Edit::Toggle(Edge::Vertical { col: 3, row: 2 }))))),
            (
                22,
                Event::World(Input::Change(Change::Edit(Edit::Draw(Aabb::from_corners(at(0.3, 1.5), at(1.0, 1.55)))))),
            ),
            (
                24,
                Event::World(Input::Change(Change::Edit(Edit::Erase(Aabb::from_corners(at(0.5, 1.0), at(0.8, 1.3)))))),
            ),
            (26, Event::World(Input::Change(Change::MoveSource(at(1.1, 2.3))))),
            (27, Event::World(Input::Stroke(Change::MoveSource(at(1.2, 2.3))))),
            (28, Event::World(Input::Undo)),
            (29, Event::World(Input::Redo)),
            (30, Event::Regenerate(second)),
            (40, Event::Settings(|p| p.spacing = 0.03)),
        ];
        lockstep(&s, 60, &events);
    }
}
