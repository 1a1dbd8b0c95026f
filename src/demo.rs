//! The windowed demo: the simulation plugins under `DefaultPlugins` with the plain view.
//! Space pauses, R restarts the scene.

use crate::fluid::FluidPlugin;
use crate::maze::MazePlugin;
use crate::render::RenderPlugin;
use crate::scene::{ActiveScene, ScenePlugin, load_scene};
use crate::sim::scene::Scene;
use bevy::prelude::*;
use bevy::window::WindowResolution;

/// Opens the window on `scene` and runs until it is closed.
pub fn run(scene: Scene) {
    let mut app = App::new();
    app.add_plugins(DefaultPlugins.set(WindowPlugin {
        primary_window: Some(Window {
            title: format!("mazeflow: {}", scene.name),
            resolution: WindowResolution::new(1280, 800),
            ..default()
        }),
        ..default()
    }))
    .add_plugins((FluidPlugin, ScenePlugin, MazePlugin, RenderPlugin))
    .add_systems(Update, keys);
    load_scene(app.world_mut(), &scene);
    app.run();
}

fn keys(world: &mut World) {
    let (pause, restart) = {
        let k = world.resource::<ButtonInput<KeyCode>>();
        (k.just_pressed(KeyCode::Space), k.just_pressed(KeyCode::KeyR))
    };
    if pause {
        let mut time = world.resource_mut::<Time<Virtual>>();
        if time.is_paused() { time.unpause() } else { time.pause() }
    }
    if restart {
        let scene = world.resource::<ActiveScene>().0.clone();
        load_scene(world, &scene);
    }
}
