//! The game in a headless App, played through the messages the panel, the keys and the pointer
//! send: the first level opened from the list, its wall toggled while it waits, the water
//! started, the win state reached with its stars, and the replay the App recorded verified by
//! the core to the same result, bit for bit.

mod common;

use bevy::prelude::*;
use common::*;
use mazeflow::plugins::level_plugin::LevelState;
use mazeflow::plugins::sandbox_plugin::{MazeConfig, WorldInput};
use mazeflow::sim::maze::MazeSettings;
use mazeflow::sim::maze::edits::{Edge, Edit};
use mazeflow::sim::play::level::{Outcome, PlayInput};
use mazeflow::sim::play::pack;
use mazeflow::sim::play::replay::Replay;
use mazeflow::sim::play::sandbox::{Change, Input};
use mazeflow::ui::PanelState;
use mazeflow::ui::actions::{DemoAction, apply_actions};
use mazeflow::ui::tools::ActiveTool;
use mazeflow::ui::world_panel::Notice;
use mazeflow::view::{ViewMode, ViewZoom};

/// The sandbox's App with the panel's actions carried out as the demo carries them out.
fn game_app() -> App {
    let mut app = pour_app(MazeSettings { width: 6, height: 6, ..MazeSettings::default() }, 400);
    app.init_resource::<ActiveTool>()
        .init_resource::<ViewZoom>()
        .init_resource::<Notice>()
        .init_resource::<PanelState>()
        .init_resource::<ViewMode>()
        .add_message::<DemoAction>()
        .add_systems(Update, apply_actions);
    app
}

fn level(app: &App) -> &LevelState {
    app.world().resource::<LevelState>()
}

/// Frames until the level ends, at most `seconds` of simulated time.
fn play_out(app: &mut App, seconds: f64) {
    for _ in 0..(seconds * 60.0) as usize {
        if level(app).run.outcome.is_some() {
            return;
        }
        app.update();
    }
}

#[test]
fn the_first_level_is_won_through_the_messages_the_ui_sends_and_its_replay_verifies() {
    let mut app = game_app();
    app.update();
    app.world_mut().write_message(DemoAction::OpenLevel(0));
    app.update();
    assert_eq!(level(&app).run.level.name, pack::pack()[0].name);
    assert!(app.world().resource::<Time<Virtual>>().is_paused(), "a level waits for its start");
    assert_eq!(app.world().resource::<MazeConfig>().0, pack::pack()[0].scene.maze.as_ref().unwrap().settings);
    // A tool the level forbids is refused with a reason; the toggle it allows is made at once.
    app.world_mut().write_message(WorldInput(Input::Change(Change::MoveSource(Vec2::new(0.5, 2.0)))));
    app.update();
    let refused = app.world().resource::<mazeflow::plugins::sandbox_plugin::SandboxState>().message.clone();
    assert!(refused.is_some_and(|m| m.contains("MoveSource")), "the move was refused");
    let toggle = Input::Change(Change::Edit(Edit::Toggle(Edge::Horizontal { col: 0, row: 1 })));
    app.world_mut().write_message(WorldInput(toggle));
    app.update();
    assert_eq!(level(&app).log.len(), 1, "the toggle is logged, the refused move is not");
    app.world_mut().write_message(DemoAction::TogglePause);
    app.update();
    play_out(&mut app, 30.0);
    let state = level(&app);
    assert!(matches!(state.run.outcome, Some(Outcome::Won { stars: 3, .. })), "{:?}", state.run.outcome);
    let result = state.result.clone().unwrap();
    assert!(result.won && result.edits == 1, "{result:?}");
    assert!(state.log.iter().all(|t| !matches!(t.input, PlayInput::World(Input::Change(Change::MoveSource(_))))));
    // The App's replay, through its code, plays back in the core to the App's result.
    let replay = Replay::read(&state.replay.as_ref().unwrap().code()).unwrap();
    assert_eq!(replay.play().unwrap(), result);
    assert_healthy(&summary(&app), "after the win");
    assert_counted(&app, "after the win");
}

#[test]
fn a_lost_level_says_why_and_restarts_from_its_start() {
    let mut app = game_app();
    app.update();
    // Level 5 spills into its basin when nothing is done.
    app.world_mut().write_message(DemoAction::OpenLevel(4));
    app.update();
    app.world_mut().write_message(DemoAction::TogglePause);
    play_out(&mut app, 40.0);
    assert!(matches!(&level(&app).run.outcome, Some(Outcome::Lost { why }) if why.contains("spilled")));
    app.world_mut().write_message(DemoAction::Restart);
    app.update();
    let state = level(&app);
    assert_eq!((state.run.outcome.clone(), state.log.len(), state.run.progress.seconds), (None, 0, 0.0));
    assert_eq!(app.world().resource::<mazeflow::plugins::scene_plugin::SceneSources>().emitted, 0);
}
