//! `SandboxPlugin`: the world a player edits, as the core's [`Sandbox`]: toggled, drawn and
//! erased walls, a moved source and drain, a regenerated maze, undo and redo.
//!
//! Inputs are messages ([`WorldInput`], [`RegenerateMaze`]) the next fixed step carries out
//! first of all ([`SimulationSystems::Edit`]); while the simulation is paused they are carried
//! out at once in [`SandboxSystems`], so an edit shows as soon as it is made. A change that
//! touched the walls replaces the [`Wall`] entities (the fluid's sync then rebuilds its collider
//! and moves out any particle a new wall covers), one that touched the domain or the sources
//! moves them; the water is never rewound and no particle is lost.

use super::EditSystems;
use super::fluid_plugin::{FluidDomain, Wall};
use super::level_plugin::{admit, record};
use super::scene_plugin::SceneSources;
use super::tool_plugin::ToolSystems;
use crate::sim::maze::MazeSettings;
use crate::sim::play::level::PlayInput;
use crate::sim::play::sandbox::{Change, Input, Sandbox, Touched};
use crate::sim::scene::Scene;
use bevy::prelude::*;

/// The maze to build when asked: the core's [`MazeSettings`], unchanged, as the panel edits
/// them. Values outside their bounds are refused when the maze is generated.
#[derive(Resource, Reflect, Clone, Copy, Debug, Default, PartialEq, Deref, DerefMut)]
#[reflect(Resource)]
pub struct MazeConfig(pub MazeSettings);

/// Asks for a new maze from [`MazeConfig`]: one step of undo, like any other change.
#[derive(Message, Debug, Clone, Copy, Default)]
pub struct RegenerateMaze;

/// One input to the sandbox, from the panel, the keys or the pointer.
#[derive(Message, Debug, Clone, Copy, PartialEq)]
pub struct WorldInput(pub Input);

/// The sandbox, what the last input that could not be carried out said, and how many changes
/// have been laid out (the view and the page follow it).
#[derive(Resource, Debug, Clone)]
pub struct SandboxState {
    /// The world as the player left it, with its undo.
    pub sandbox: Sandbox,
    /// Why the last refused input was refused, for the panel.
    pub message: Option<String>,
    /// Changes laid out so far.
    pub changes: u64,
}

impl SandboxState {
    /// The sandbox of `scene`.
    pub fn new(scene: &Scene) -> Self {
        Self { sandbox: Sandbox::new(scene), message: None, changes: 0 }
    }
}

/// The system that carries out sandbox inputs while the simulation is paused, in `PostUpdate`;
/// whatever writes them runs before it.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct SandboxSystems;

super::scheduled_plugin!(
    /// The sandbox: edits, undo, regeneration.
    SandboxPlugin
);

impl Plugin for SandboxPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<MazeConfig>()
            .add_message::<RegenerateMaze>()
            .add_message::<WorldInput>()
            .add_systems(self.schedule, apply_inputs.in_set(EditSystems::World))
            .add_systems(PostUpdate, apply_inputs.in_set(SandboxSystems).run_if(paused).before(ToolSystems));
    }
}

/// Whether the virtual clock stands still, so no fixed step will carry out this frame's inputs.
fn paused(time: Res<Time<Virtual>>) -> bool {
    time.is_paused()
}

/// Carries out every input written so far, each once (they are drained), and lays the world out
/// anew where a change touched it.
fn apply_inputs(world: &mut World) {
    let mut inputs: Vec<Input> = Vec::new();
    let regenerate = world.resource_mut::<Messages<RegenerateMaze>>().drain().count();
    if regenerate > 0 {
        inputs.push(Input::Change(Change::Regenerate(world.resource::<MazeConfig>().0)));
    }
    inputs.extend(world.resource_mut::<Messages<WorldInput>>().drain().map(|w| w.0));
    if inputs.is_empty() || !world.contains_resource::<SandboxState>() {
        return;
    }
    for input in inputs {
        let play = PlayInput::World(input);
        let result = admit(world, &play).and_then(|()| world.resource_mut::<SandboxState>().sandbox.input(input));
        match result {
            Ok(touched) => {
                record(world, play);
                lay_out(world, touched);
            }
            Err(why) => world.resource_mut::<SandboxState>().message = Some(why),
        }
    }
}

/// Moves the world's walls, domain and sources to where the sandbox's scene has them.
fn lay_out(world: &mut World, touched: Touched) {
    if touched == Touched::default() {
        return;
    }
    let scene = {
        let mut state = world.resource_mut::<SandboxState>();
        state.changes += 1;
        state.message = None;
        state.sandbox.scene().clone()
    };
    if touched.walls {
        let old: Vec<Entity> = world.query_filtered::<Entity, With<Wall>>().iter(world).collect();
        for e in old {
            world.despawn(e);
        }
        world.spawn_batch(scene.walls.iter().map(|w| (Name::new("wall"), Wall(*w))));
    }
    if touched.domain && world.resource::<FluidDomain>().0 != scene.domain {
        world.resource_mut::<FluidDomain>().0 = scene.domain;
    }
    // The sources follow every change: they hold the maze, whose pockets recycling reads.
    world.resource_mut::<SceneSources>().relayout(&scene);
}
