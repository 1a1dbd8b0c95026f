//! `UiPlugin`: the demo's controls. The egui panel ([`panel`]), the keys and the panel's buttons
//! as actions ([`actions`]), the pointer as tool messages ([`pointer`]) and a frame meter.
//! Pointer tools run after egui has read the frame's input, and not at all while the pointer is
//! over the panel.

pub mod actions;
pub mod panel;
pub mod pointer;

use crate::plugins::fluid_plugin::{FluidCounters, measure};
use crate::plugins::tool_plugin::ToolSystems;
use crate::sim::fluid::stats::FluidStats;
use actions::DemoAction;
use bevy::platform::time::Instant;
use bevy::prelude::*;
use bevy_egui::input::egui_wants_any_pointer_input;
use bevy_egui::{EguiGlobalSettings, EguiPlugin, EguiPostUpdateSet, EguiPrimaryContextPass};
use std::collections::VecDeque;
use std::time::Duration;

/// Width of the control panel (logical px).
pub const PANEL_WIDTH: f32 = 300.0;

/// The panel's own state.
#[derive(Resource, Debug, Clone)]
pub struct PanelState {
    /// Whether the panel is shown. Default: `true`.
    pub visible: bool,
}

impl Default for PanelState {
    fn default() -> Self {
        Self { visible: true }
    }
}

/// Frame timing, counted rather than averaged from 1/dt, and the fluid's health this frame.
#[derive(Resource, Debug, Default)]
pub struct FrameMeter {
    frames: VecDeque<Instant>,
    last_sim_seconds: f64,
    /// Frames in the last second (1/s).
    pub fps: f32,
    /// Simulation wall time per frame, averaged over about the last half second (ms).
    pub sim_ms: f32,
    /// Fluid measurements of this frame.
    pub stats: FluidStats,
}

/// The control panel, keys and pointer tools (needs the view plugin's camera).
pub struct UiPlugin;

impl Plugin for UiPlugin {
    fn build(&self, app: &mut App) {
        app.add_plugins(EguiPlugin::default())
            // The panel belongs on the main camera, not on whichever camera comes first.
            .insert_resource(EguiGlobalSettings { auto_create_primary_context: false, ..default() })
            .init_resource::<PanelState>()
            .init_resource::<FrameMeter>()
            .init_resource::<pointer::Brush>()
            .add_message::<DemoAction>()
            .add_systems(Update, (actions::keys, meter))
            .add_systems(EguiPrimaryContextPass, panel::panel)
            .add_systems(
                PostUpdate,
                (
                    // Egui's view of this frame's input is complete only after it processed it.
                    pointer::pointer.run_if(not(egui_wants_any_pointer_input)).before(ToolSystems),
                    actions::apply_actions,
                )
                    .chain()
                    .after(EguiPostUpdateSet::ProcessOutput),
            );
    }
}

/// Counts frames over the last second and measures the fluid.
fn meter(world: &mut World) {
    let now = Instant::now();
    let stats = measure(world);
    let wall_seconds = world.resource::<FluidCounters>().wall_seconds;
    let mut meter = world.resource_mut::<FrameMeter>();
    meter.frames.push_back(now);
    while meter.frames.front().is_some_and(|t| now.duration_since(*t) > Duration::from_secs(1)) {
        meter.frames.pop_front();
    }
    meter.fps = meter.frames.len() as f32;
    let sim_ms = ((wall_seconds - meter.last_sim_seconds) * 1000.0) as f32;
    meter.last_sim_seconds = wall_seconds;
    meter.sim_ms += (sim_ms - meter.sim_ms) * 0.1;
    meter.stats = stats;
}
