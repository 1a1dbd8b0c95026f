//! `UiPlugin`: the demo's controls. The egui panel ([`panel`], its sandbox sections in
//! [`world_panel`]), the keys and the panel's buttons as actions ([`actions`]), the toolbar's
//! tools ([`tools`]), the pointer as tool and world messages ([`pointer`]), saved scenes
//! ([`storage`]) and a frame meter. Pointer tools run after egui has read the frame's input, and
//! not at all while the pointer is over the panel.

pub mod actions;
pub mod level_panel;
pub mod panel;
pub mod pointer;
pub mod storage;
pub mod tools;
pub mod world_panel;

use crate::plugins::fluid_plugin::{FluidCounters, measure};
use crate::plugins::sandbox_plugin::SandboxSystems;
use crate::plugins::tool_plugin::ToolSystems;
use crate::sim::fluid::stats::FluidStats;
use actions::{DemoAction, OpenScene};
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
            .init_resource::<tools::ActiveTool>()
            .init_resource::<world_panel::Notice>()
            .insert_resource(level_panel::PlayerProgress { progress: storage::progress(), message: None })
            .add_message::<DemoAction>()
            .add_message::<OpenScene>()
            .add_systems(Update, (actions::keys, actions::pan_keys, meter))
            .add_systems(EguiPrimaryContextPass, (panel::panel, tool_label, level_panel::level_screens))
            .add_systems(Update, (level_panel::keep_progress, level_panel::draw_regions))
            .add_systems(
                PostUpdate,
                (
                    // Egui's view of this frame's input is complete only after it processed it.
                    pointer::pointer
                        .run_if(not(egui_wants_any_pointer_input))
                        .before(ToolSystems)
                        .before(SandboxSystems),
                    actions::apply_actions,
                    actions::open_scenes,
                )
                    .chain()
                    .after(EguiPostUpdateSet::ProcessOutput),
            );
    }
}

/// The active tool's name beside the pointer, where it is over the world.
fn tool_label(
    mut cx: bevy_egui::EguiContexts,
    tool: Res<tools::ActiveTool>,
    window: Single<&Window, With<bevy::window::PrimaryWindow>>,
) -> Result {
    let ctx = cx.ctx_mut()?;
    let Some(at) = window.cursor_position() else { return Ok(()) };
    if ctx.is_pointer_over_egui() {
        return Ok(());
    }
    let pos = bevy_egui::egui::pos2(at.x + 16.0, at.y + 12.0);
    bevy_egui::egui::Area::new("tool label".into()).fixed_pos(pos).interactable(false).show(ctx, |ui| {
        ui.label(bevy_egui::egui::RichText::new(tool.0.name()).small().color(bevy_egui::egui::Color32::from_gray(220)));
    });
    Ok(())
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
