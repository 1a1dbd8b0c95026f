//! `LevelPlugin`: a level's rules in the App. Inputs a level forbids are refused before they
//! take effect ([`admit`]); every input that does is logged with its fixed step ([`record`]),
//! settings the panel changed among them; after every fixed step the core's judgement runs
//! ([`SimulationSystems::Judge`]), and the run that ends becomes a result and a replay. Without a
//! [`LevelState`] (the sandbox) nothing is refused or logged.

use super::fluid_plugin::{FluidConfig, FluidCounters, FluidSolver, Particles};
use super::sandbox_plugin::SandboxState;
use super::scene_plugin::{SceneSources, load_scene};
use super::{EditSystems, SimulationSystems};
use crate::sim::physics::PhysicsPatch;
use crate::sim::play::level::{Level, LevelRun, PlayInput, Timed};
use crate::sim::play::replay::{LevelRef, Replay};
use crate::sim::play::session::RunResult;
use bevy::prelude::*;

/// The level being played: its run, where it came from, its inputs so far, and how it ended.
#[derive(Resource, Debug, Clone)]
pub struct LevelState {
    /// The rules and where the run stands.
    pub run: LevelRun,
    /// The pack's or the day's level it is, for a replay to name.
    pub level_ref: Option<LevelRef>,
    /// Every input that took effect, with its step.
    pub log: Vec<Timed>,
    /// What the run came to, once it ended.
    pub result: Option<RunResult>,
    /// The run as a replay, once it ended (for a level a replay can name).
    pub replay: Option<Replay>,
}

super::scheduled_plugin!(
    /// Levels: rules, log and judgement.
    LevelPlugin
);

impl Plugin for LevelPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(self.schedule, log_settings.in_set(EditSystems::Settings))
            .add_systems(self.schedule, judge.in_set(SimulationSystems::Judge));
    }
}

/// Replaces whatever the world holds with `level` from its start: its scene, its water budget,
/// its rules.
pub fn load_level(world: &mut World, level: &Level, level_ref: Option<LevelRef>) {
    load_scene(world, &level.scene);
    world.resource_mut::<SceneSources>().budget = level.limits.water.map(u64::from);
    let run = LevelRun::new(level.clone());
    world.insert_resource(LevelState { run, level_ref, log: Vec::new(), result: None, replay: None });
}

/// Whether the level being played (if any) lets `input` be made now; why not if not.
pub fn admit(world: &World, input: &PlayInput) -> Result<(), String> {
    let Some(state) = world.get_resource::<LevelState>() else { return Ok(()) };
    let Some(sandbox) = world.get_resource::<SandboxState>() else { return Ok(()) };
    state.run.level.allows(input, &sandbox.sandbox)
}

/// Logs `input`, which took effect before the next fixed step, if a level is being played.
pub fn record(world: &mut World, input: PlayInput) {
    let step = world.resource::<FluidCounters>().steps;
    if let Some(mut state) = world.get_resource_mut::<LevelState>() {
        state.log.push(Timed { step, input });
    }
}

/// Logs the settings the panel changed since the solver last took them (the fluid's sync takes
/// them next), as the core applies them in a replay.
fn log_settings(world: &mut World) {
    // The sync makes the two equal every step, so a difference is a change not yet taken.
    if !world.contains_resource::<LevelState>() {
        return;
    }
    let (now, asked) = (*world.resource::<FluidSolver>().physics(), world.resource::<FluidConfig>().0);
    let patch = PhysicsPatch::diff(&now, &asked);
    if patch == PhysicsPatch::NONE {
        return;
    }
    let input = PlayInput::Settings(patch);
    match admit(world, &input) {
        Ok(()) => record(world, input),
        // Refused: the panel's values go back to the solver's.
        Err(_) => world.resource_mut::<FluidConfig>().0 = now,
    }
}

/// Judges the level after the step; the run that ends becomes its result and replay.
fn judge(world: &mut World) {
    if !world.contains_resource::<LevelState>() {
        return;
    }
    let dt = world.resource::<Time>().delta_secs();
    let seconds = world.resource::<FluidCounters>().sim_time;
    let edits = world.get_resource::<SandboxState>().map_or(0, |s| s.sandbox.history().0);
    world.resource_scope(|world, mut state: Mut<LevelState>| {
        let (store, sources) = (&world.resource::<Particles>().0, &world.resource::<SceneSources>().0);
        let was = state.run.outcome.is_some();
        state.run.judge(store, sources, seconds, dt, edits);
        if !was && state.run.outcome.is_some() {
            let result = RunResult::of(&state.run, seconds, store, sources, edits);
            state.replay =
                state.level_ref.clone().map(|r| Replay::new(r, &state.run.level, state.log.clone(), result.clone()));
            state.result = Some(result);
        }
    });
}
