//! The sandbox in a headless App, driven by the messages the panel, the keys and the pointer
//! send: toggling, drawing and erasing walls, moving the source and the drain, undo and redo,
//! saving and loading, share codes. After every edit the walls the fluid collides with are the
//! sandbox's, the maze's statistics say what is true, no particle is lost or crosses a wall, and
//! the water keeps flowing.

mod common;

use bevy::prelude::*;
use common::*;
use mazeflow::plugins::fluid_plugin::{FluidCounters, FluidDomain, Particles, Wall};
use mazeflow::plugins::sandbox_plugin::{MazeConfig, RegenerateMaze, SandboxState, WorldInput};
use mazeflow::plugins::scene_plugin::{SceneSources, load_scene};
use mazeflow::sim::geom::Aabb;
use mazeflow::sim::maze::MazeSettings;
use mazeflow::sim::maze::edits::{Edge, Edit};
use mazeflow::sim::play::code;
use mazeflow::sim::play::sandbox::{Change, Input, walls_fingerprint};
use mazeflow::sim::scene::Scene;
use mazeflow::sim::scene::pour::{self, PASSAGE, PourMaze, pour_layout};
use mazeflow::sim::simulation::Simulation;

/// Writes `input` as the pointer or a key would, and runs a frame.
fn send(app: &mut App, input: Input) {
    app.world_mut().write_message(WorldInput(input));
    app.update();
}

/// The sandbox now.
fn state(app: &App) -> &SandboxState {
    app.world().resource::<SandboxState>()
}

/// The walls the fluid collides with are the sandbox's, and the health and counts hold.
fn assert_consistent(app: &mut App, what: &str) {
    let mut walls: Vec<Aabb> = app.world_mut().query::<&Wall>().iter(app.world()).map(|w| w.0).collect();
    let sandbox = state(app).sandbox.scene().clone();
    assert_eq!(walls_fingerprint(&walls), walls_fingerprint(&sandbox.walls), "{what}: the wall entities");
    walls.clear();
    assert_eq!(app.world().resource::<FluidDomain>().0, sandbox.domain, "{what}: the domain");
    assert_healthy(&summary(app), what);
    assert_counted(app, what);
    assert_eq!(app.world().resource::<FluidCounters>().crossed, 0, "{what}: a path crossed a wall");
}

fn small() -> MazeSettings {
    MazeSettings { width: 6, height: 6, threshold: 0.4, ..MazeSettings::default() }
}

#[test]
fn toggles_draws_and_erasures_reach_the_fluid_and_the_statistics() {
    let mut app = pour_app(small(), 800);
    run_for(&mut app, 1.0);
    assert!(state(&app).sandbox.maze().unwrap().stats.solvable);
    // Close the entry: the maze says so.
    let entry = state(&app).sandbox.maze().unwrap().maze.entry as u32;
    send(&mut app, Input::Change(Change::Edit(Edit::Toggle(Edge::Horizontal { col: entry, row: 0 }))));
    assert!(!state(&app).sandbox.maze().unwrap().stats.solvable, "the entry is closed");
    assert_consistent(&mut app, "after closing the entry");
    // Reopen it, and draw a wall across the water's path: particles under it move out.
    send(&mut app, Input::Undo);
    assert!(state(&app).sandbox.maze().unwrap().stats.solvable);
    let block = Aabb::from_corners(Vec2::new(0.0, 1.2), Vec2::new(1.55, 1.35));
    let relocated = app.world().resource::<FluidCounters>().relocated;
    send(&mut app, Input::Change(Change::Edit(Edit::Draw(block))));
    assert_consistent(&mut app, "after drawing a wall");
    run_for(&mut app, 1.0);
    assert_consistent(&mut app, "a second after drawing a wall");
    // Erase a square out of the middle of the maze, then undo and redo it.
    let walls_before = state(&app).sandbox.walls_fingerprint();
    let hole = Aabb::from_corners(Vec2::new(0.55, 1.3), Vec2::new(1.05, 1.8));
    send(&mut app, Input::Change(Change::Edit(Edit::Erase(hole))));
    let cut = state(&app).sandbox.walls_fingerprint();
    assert_ne!(cut, walls_before);
    assert_consistent(&mut app, "after erasing");
    send(&mut app, Input::Undo);
    assert_eq!(state(&app).sandbox.walls_fingerprint(), walls_before);
    send(&mut app, Input::Redo);
    assert_eq!(state(&app).sandbox.walls_fingerprint(), cut);
    run_for(&mut app, 1.0);
    assert_consistent(&mut app, "a second after the redo");
    let c = app.world().resource::<FluidCounters>();
    println!("relocated by the edits: {}", c.relocated - relocated);
}

#[test]
fn the_source_and_the_drain_move_where_they_are_dragged() {
    let mut app = pour_app(small(), 600);
    run_for(&mut app, 0.5);
    let to = Vec2::new(1.0, 2.3);
    send(&mut app, Input::Change(Change::MoveSource(to)));
    // A drag goes on in the same step of undo.
    send(&mut app, Input::Stroke(Change::MoveSource(to + Vec2::new(0.25, 0.0))));
    assert_eq!(state(&app).sandbox.history().0, 1, "one step for the whole drag");
    let area = app.world().resource::<SceneSources>().emitters[0].emitter.area;
    assert!((area.center() - (to + Vec2::new(0.25, 0.0))).length() < 0.03, "{}", area.center());
    send(&mut app, Input::Change(Change::MoveDrain(Vec2::new(0.8, 0.3))));
    let sink = app.world().resource::<SceneSources>().sinks[0];
    assert!(sink.contains(Vec2::new(0.8, 0.3)) && sink.size().x < 1.0, "{sink}");
    run_for(&mut app, 1.0);
    assert_consistent(&mut app, "after moving the source and drain");
}

#[test]
fn edits_while_paused_show_at_once_and_the_water_waits() {
    let mut app = pour_app(small(), 600);
    run_for(&mut app, 0.5);
    app.world_mut().resource_mut::<Time<Virtual>>().pause();
    let steps = app.world().resource::<FluidCounters>().steps;
    let before = state(&app).sandbox.walls_fingerprint();
    send(
        &mut app,
        Input::Change(Change::Edit(Edit::Draw(Aabb::from_corners(Vec2::new(0.3, 1.0), Vec2::new(1.0, 1.05))))),
    );
    assert_ne!(state(&app).sandbox.walls_fingerprint(), before, "the wall stands at once");
    assert_consistent(&mut app, "while paused");
    assert_eq!(app.world().resource::<FluidCounters>().steps, steps, "no step ran");
}

#[test]
fn a_scene_saved_and_loaded_and_a_code_opened_give_the_same_walls() {
    let mut app = pour_app(small(), 700);
    for input in [
        Input::Change(Change::Edit(Edit::Toggle(Edge::Vertical { col: 2, row: 3 }))),
        Input::Change(Change::Edit(Edit::Draw(Aabb::from_corners(Vec2::new(0.3, 1.0), Vec2::new(1.0, 1.05))))),
        Input::Change(Change::Edit(Edit::Erase(Aabb::from_corners(Vec2::new(1.2, 1.5), Vec2::new(1.4, 1.7))))),
        Input::Change(Change::MoveSource(Vec2::new(0.9, 2.3))),
    ] {
        send(&mut app, input);
    }
    let scene = state(&app).sandbox.scene().clone();
    let fingerprint = walls_fingerprint(&scene.walls);
    // Saved as RON and loaded back.
    let text = scene.to_ron();
    let loaded = Scene::from_ron(&text, "saved.ron").unwrap();
    assert_eq!(walls_fingerprint(&loaded.walls), fingerprint);
    assert_eq!(loaded.emitters, scene.emitters);
    let mut other = app_for(&loaded);
    assert_consistent(&mut other, "the loaded scene");
    assert_eq!(state(&other).sandbox.walls_fingerprint(), fingerprint);
    // Its share code, opened.
    let spec = state(&app).sandbox.spec().unwrap().clone();
    let shared = code::decode(&code::shortest(&spec, &scene.physics)).unwrap();
    let opened = shared.scene().unwrap();
    assert_eq!(walls_fingerprint(&opened.walls), fingerprint);
    load_scene(other.world_mut(), &opened);
    other.update();
    assert_consistent(&mut other, "the opened code");
}

#[test]
fn refused_inputs_say_why_and_change_nothing() {
    let mut app = pour_app(small(), 500);
    let before = (state(&app).sandbox.walls_fingerprint(), state(&app).sandbox.history());
    send(&mut app, Input::Change(Change::Edit(Edit::Toggle(Edge::Horizontal { col: 50, row: 50 }))));
    assert!(state(&app).message.as_ref().is_some_and(|m| m.contains("not an edge")), "{:?}", state(&app).message);
    assert_eq!((state(&app).sandbox.walls_fingerprint(), state(&app).sandbox.history()), before);
    app.world_mut().resource_mut::<MazeConfig>().width = 0;
    app.world_mut().write_message(RegenerateMaze);
    app.update();
    assert!(state(&app).message.as_ref().is_some_and(|m| m.contains("maze.width")), "{:?}", state(&app).message);
    assert_eq!(state(&app).sandbox.walls_fingerprint(), before.0);
}

#[test]
fn water_resting_in_pockets_does_not_hold_a_capped_source_back() {
    // The default maze with its cap's worth of water at rest in its cups, dead-end cells open
    // only at the top: held to its cap, the source would pour nothing and the maze would stand
    // still. Water in pockets does not count toward the cap (up to the cap again, past which
    // the stillest of it is recycled), so the source pours on.
    let spec = PourMaze::new(MazeSettings::default(), 3000);
    let mut scene = pour::build(&spec);
    let maze = spec.maze();
    let layout = pour_layout(&maze);
    let off = maze.as_built(&layout, &scene.walls, PASSAGE).off_the_way();
    let cup = |c: usize| {
        let (col, row) = ((c % maze.width) as u32, (c / maze.width) as u32);
        let wall = |e| maze.wall(e);
        !wall(Edge::Horizontal { col, row })
            && wall(Edge::Horizontal { col, row: row + 1 })
            && wall(Edge::Vertical { col, row })
            && wall(Edge::Vertical { col: col + 1, row })
    };
    let half = layout.wall_thickness / 2.0 + 0.01;
    scene.fluid = (0..maze.width * maze.height)
        .filter(|&c| off[c] && cup(c))
        .map(|c| layout.cell(c % maze.width, c / maze.width).inflate(-half))
        .collect();
    let filled = Simulation::from_scene(&scene).fluid.store.len();
    scene.emitters[0].max_live = Some(filled);
    println!("{filled} particles in {} dead-end cells", scene.fluid.len());
    let mut app = app_for(&scene);
    run_for(&mut app, 15.0);
    let s = app.world().resource::<SceneSources>();
    println!("recycled {}, emitted {}, drained {}", s.recycled, s.emitted, s.drained);
    assert!(s.emitted > 1000, "the source poured on: {} emitted", s.emitted);
    assert!(s.drained > 500, "water reached the drain: {}", s.drained);
    assert!(app.world().resource::<Particles>().len() <= 2 * filled, "the live count stays bounded");
    assert!(app.world().resource::<SceneSources>().flow_rate > 10.0, "and it still flows");
    let live = app.world().resource::<Particles>().len() as u64;
    let s = app.world().resource::<SceneSources>();
    assert_eq!(live + s.removed(), filled as u64 + s.emitted, "every particle counted");
    assert_healthy(&summary(&app), "with the pockets recycled");
}
