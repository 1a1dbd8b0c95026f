//! The control panel: stats, the controls, the maze, the fluid and the view. Every widget's
//! range is the setting's own bounds ([`Physics::BOUNDS`], [`MazeSettings::BOUNDS`]): egui
//! clamps a value to its widget's range, so a narrower range would rewrite what a scene set.

use super::actions::{DemoAction, KEYS, OpenScene};
use super::level_panel::{self, PlayerProgress};
use super::pointer::POINTER;
use super::tools::ActiveTool;
use super::world_panel::{self, Notice, WorldFields};
use super::{FrameMeter, PANEL_WIDTH, PanelState};
use crate::plugins::fluid_plugin::{FluidConfig, FluidCounters};
use crate::plugins::level_plugin::LevelState;
use crate::plugins::sandbox_plugin::{MazeConfig, SandboxState};
use crate::plugins::scene_plugin::SceneSources;
use crate::sim::maze::{MazeAlgorithm, MazeSettings};
use crate::sim::physics::{Material, Physics, Preset, SolverKind};
use crate::sim::scene::sources::EmitterState;
use crate::sim::scene::{EMITTER_RATE, PARTICLE_COUNT};
use crate::sim::settings::Choice;
use crate::view::{MAX_INSET_SHARE, ViewInset, ViewMode, WaterLook};
use bevy::ecs::system::SystemParam;
use bevy::prelude::*;
use bevy_egui::{EguiContexts, egui};

#[derive(SystemParam)]
pub(super) struct PanelParams<'w> {
    panel: ResMut<'w, PanelState>,
    inset: ResMut<'w, ViewInset>,
    maze: ResMut<'w, MazeConfig>,
    sandbox: Option<Res<'w, SandboxState>>,
    tool: ResMut<'w, ActiveTool>,
    level: Option<Res<'w, LevelState>>,
    progress: Res<'w, PlayerProgress>,
    notice: ResMut<'w, Notice>,
    open: MessageWriter<'w, OpenScene>,
    fluid: ResMut<'w, FluidConfig>,
    sources: ResMut<'w, SceneSources>,
    look: ResMut<'w, WaterLook>,
    mode: ResMut<'w, ViewMode>,
    meter: Res<'w, FrameMeter>,
    counters: Res<'w, FluidCounters>,
    time: Res<'w, Time<Virtual>>,
    actions: MessageWriter<'w, DemoAction>,
}

/// A flat look: square corners, bar-shaped slider handles and no feathering, so every shape is
/// an axis-aligned rectangle, which software rasterisers draw fastest (`docs/measurements.md`).
fn flat_style(ctx: &egui::Context) {
    ctx.all_styles_mut(|s| {
        let w = &mut s.visuals.widgets;
        for state in [&mut w.noninteractive, &mut w.inactive, &mut w.hovered, &mut w.active, &mut w.open] {
            state.corner_radius = egui::CornerRadius::ZERO;
        }
        s.visuals.handle_shape = egui::style::HandleShape::Rect { aspect_ratio: 0.5 };
    });
    ctx.tessellation_options_mut(|o| o.feathering = false);
}

/// A window narrower than this (logical px) starts with the panel hidden, as a phone's does: the
/// maze fills the screen and the Panel button brings the panel over it.
pub const SMALL_SCREEN: f32 = 600.0;

/// Draws the panel, and writes back only what the user changed, so an idle panel triggers no
/// rebuilds. The button in the corner hides and shows it.
pub(super) fn panel(
    mut cx: EguiContexts,
    mut p: PanelParams,
    mut styled: Local<bool>,
    mut fields: Local<WorldFields>,
) -> Result {
    let ctx = cx.ctx_mut()?;
    if !*styled {
        flat_style(ctx);
        *styled = true;
        if ctx.viewport_rect().width() < SMALL_SCREEN {
            p.panel.visible = false;
        }
    }
    // Big enough for a finger, clear of the panel when it is shown.
    let corner = if p.panel.visible {
        egui::pos2(PANEL_WIDTH.min(ctx.viewport_rect().width() - 90.0), 4.0)
    } else {
        egui::pos2(4.0, 4.0)
    };
    egui::Area::new("panel button".into()).fixed_pos(corner).show(ctx, |ui| {
        let label = if p.panel.visible { "Hide" } else { "Panel" };
        if ui.add(egui::Button::new(label).min_size(egui::vec2(80.0, 36.0))).on_hover_text("H").clicked() {
            p.panel.visible = !p.panel.visible;
        }
    });
    if !p.panel.visible {
        if p.inset.0 != 0.0 {
            p.inset.0 = 0.0;
        }
        return Ok(());
    }
    let mut maze = p.maze.0;
    let mut fluid = p.fluid.0;
    let mut look = *p.look;
    let mut mode = *p.mode;
    let mut emitters: Vec<EmitterState> = p.sources.emitters.clone();
    let mut actions = Vec::new();
    let mut tool = *p.tool;
    let mut notice = p.notice.clone();
    let mut open = Vec::new();
    let mut root = egui::Ui::new(
        ctx.clone(),
        "root".into(),
        egui::UiBuilder::new().layer_id(egui::LayerId::background()).max_rect(ctx.viewport_rect()),
    );
    // No fill where the view keeps clear of the panel: the window's clear colour is its
    // background, and the fill cost software Vulkan as much as all the widgets. A window too
    // narrow to keep the panel clear gets the fill, which hides the maze under it.
    let mut frame = egui::Frame::side_top_panel(&ctx.global_style());
    if ctx.viewport_rect().width() * MAX_INSET_SHARE >= PANEL_WIDTH {
        frame = frame.fill(egui::Color32::TRANSPARENT);
    }
    let shown =
        egui::Panel::left("controls").exact_size(PANEL_WIDTH).resizable(false).frame(frame).show(&mut root, |ui| {
            egui::ScrollArea::vertical().show(ui, |ui| {
                ui.heading("mazeflow");
                let level = p.level.as_deref();
                level_panel::levels_section(ui, &p.progress.progress, level, &mut actions);
                let allowed = level.and_then(|l| l.run.level.limits.tools.as_deref());
                world_panel::tools_section(ui, &mut tool, allowed, level.is_some(), p.sandbox.as_deref(), &mut actions);
                stats_section(ui, &p.meter, &p.counters, &p.sources, &p.time);
                controls_section(ui, p.time.is_paused(), &mut actions);
                match level {
                    None => maze_section(ui, &mut maze, p.sandbox.as_deref(), &mut actions),
                    Some(l) => level_panel::level_maze_section(ui, &mut maze, &l.run.level, &mut actions),
                }
                world_panel::world_section(ui, p.sandbox.as_deref(), &p.fluid, &mut fields, &mut notice, &mut open);
                // A level fixes its water: the emitter's sliders are the sandbox's. A level that
                // names a preset fixes the physics too.
                if level.is_some_and(|l| l.run.level.limits.preset.is_some()) {
                    ui.label("This level fixes the physics (its preset).");
                } else {
                    fluid_section(ui, &mut fluid, &mut emitters, p.level.is_none());
                }
                view_section(ui, &mut mode, &mut look);
                help_section(ui);
            });
        });
    let width = shown.response.rect.width();
    if p.inset.0 != width {
        p.inset.0 = width;
    }
    if maze != p.maze.0 {
        p.maze.0 = maze;
    }
    if fluid != p.fluid.0 {
        p.fluid.0 = fluid;
    }
    if look != *p.look {
        *p.look = look;
    }
    if mode != *p.mode {
        *p.mode = mode;
    }
    if emitters != p.sources.emitters {
        p.sources.emitters = emitters;
    }
    if tool != *p.tool {
        *p.tool = tool;
    }
    if notice != *p.notice {
        *p.notice = notice;
    }
    p.open.write_batch(open);
    p.actions.write_batch(actions);
    Ok(())
}

fn stats_section(ui: &mut egui::Ui, m: &FrameMeter, c: &FluidCounters, s: &SceneSources, time: &Time<Virtual>) {
    egui::CollapsingHeader::new("Stats").default_open(true).show(ui, |ui| {
        egui::Grid::new("stats").num_columns(2).show(ui, |ui| {
            let mut row = |name: &str, value: String| {
                ui.label(name);
                ui.label(value);
                ui.end_row();
            };
            row("frames/s", format!("{:.0}", m.fps));
            row("simulation", format!("{:.1} ms/frame", m.sim_ms));
            row("substeps", format!("{} per step", c.last_substeps));
            row("particles", format!("{}", m.stats.particles));
            row(
                "density error",
                format!(
                    "{:.2} % mean, {:.1} % max",
                    100.0 * m.stats.mean_density_error,
                    100.0 * m.stats.max_density_error
                ),
            );
            row("max speed", format!("{:.2} m/s", m.stats.max_speed));
            row("escaped / crossed", format!("{} / {}", m.stats.escaped, c.crossed));
            row("exit flow", format!("{:.0} particles/s", s.flow_rate));
            row("emitted / drained", format!("{} / {}", s.emitted, s.drained));
            row("simulated", format!("{:.1} s{}", c.sim_time, if time.is_paused() { " (paused)" } else { "" }));
        });
        ui.label(format!("recycled from pockets: {}", s.recycled)).on_hover_text(
            "Water resting where it can never leave (a dead end below the way through, a closed-off \
             part) does not count toward the particle cap, so the source keeps pouring. Only when \
             such pockets hold as much as the cap again is the stillest of their water taken back \
             to the source.",
        );
    });
}

fn controls_section(ui: &mut egui::Ui, paused: bool, actions: &mut Vec<DemoAction>) {
    ui.horizontal(|ui| {
        if ui.button(if paused { "Resume" } else { "Pause" }).clicked() {
            actions.push(DemoAction::TogglePause);
        }
        if ui.add_enabled(paused, egui::Button::new("Step")).clicked() {
            actions.push(DemoAction::Step);
        }
        if ui.button("Remove water").on_hover_text("C: the source pours again").clicked() {
            actions.push(DemoAction::ResetWater);
        }
    });
}

fn maze_section(
    ui: &mut egui::Ui,
    maze: &mut MazeSettings,
    current: Option<&SandboxState>,
    actions: &mut Vec<DemoAction>,
) {
    let b = MazeSettings::BOUNDS;
    egui::CollapsingHeader::new("Maze").default_open(true).show(ui, |ui| {
        egui::ComboBox::from_label("algorithm").selected_text(maze.algorithm.name()).show_ui(ui, |ui| {
            for &kind in MazeAlgorithm::ALL {
                ui.selectable_value(&mut maze.algorithm, kind, kind.name());
            }
        });
        ui.add(egui::Slider::new(&mut maze.width, b.width).logarithmic(true).text("width (cells)"));
        ui.add(egui::Slider::new(&mut maze.height, b.height).logarithmic(true).text("height (cells)"));
        ui.add(egui::Slider::new(&mut maze.threshold, b.threshold).text("threshold"));
        ui.add(egui::Slider::new(&mut maze.bias, b.bias).text("down bias"));
        ui.horizontal(|ui| {
            ui.label("seed");
            ui.add(egui::DragValue::new(&mut maze.seed).range(b.seed));
            if ui.button("Randomise").clicked() {
                actions.push(DemoAction::NewSeed);
            }
        });
        ui.checkbox(&mut maze.guarantee_path, "guarantee a path");
        if ui.button("Regenerate").clicked() {
            actions.push(DemoAction::Regenerate);
        }
        if let Some(view) = current.and_then(|c| c.sandbox.maze()) {
            let s = &view.stats;
            ui.label(format!(
                "{}: path {} cells, tortuosity {:.2}, {} uphill\ndead ends {:.0} %, reachable {:.0} %, loops {}",
                if s.solvable { "solvable" } else { "unsolvable" },
                s.path_length,
                s.tortuosity,
                s.uphill_steps,
                s.dead_ends_percent,
                s.reachable_percent,
                s.loops
            ));
        }
    });
}

fn fluid_section(ui: &mut egui::Ui, fluid: &mut Physics, emitters: &mut [EmitterState], sources: bool) {
    let b = Physics::BOUNDS;
    egui::CollapsingHeader::new("Fluid").default_open(true).show(ui, |ui| {
        ui.horizontal(|ui| {
            ui.label("solver");
            ui.selectable_value(&mut fluid.solver, SolverKind::Wcsph, "WCSPH");
            ui.selectable_value(&mut fluid.solver, SolverKind::Pbf, "PBF");
        });
        ui.horizontal(|ui| {
            ui.label("preset");
            for &preset in Preset::ALL {
                if ui.button(preset.name()).clicked() {
                    preset.apply(fluid);
                }
            }
        });
        ui.horizontal(|ui| {
            for m in Material::ALL {
                if ui.button(m.name).clicked() {
                    m.apply(fluid);
                }
            }
        });
        if let Some(cap) = emitters.first().and_then(|e| e.emitter.max_live).filter(|_| sources) {
            let mut live = cap;
            ui.add(egui::Slider::new(&mut live, PARTICLE_COUNT).logarithmic(true).text("particles (max)"));
            if live != cap {
                emitters.iter_mut().for_each(|e| e.emitter.max_live = Some(live));
            }
        }
        if let Some(first) = emitters.first().filter(|_| sources) {
            let mut rate = first.emitter.rate;
            ui.add(egui::Slider::new(&mut rate, EMITTER_RATE).logarithmic(true).text("emitter (particles/s)"));
            if rate != first.emitter.rate {
                emitters.iter_mut().for_each(|e| e.emitter.rate = rate);
            }
        }
        // Only what the running solver reads: the other's settings would do nothing.
        if fluid.solver == SolverKind::Pbf {
            ui.add(egui::Slider::new(&mut fluid.iterations, b.iterations).logarithmic(true).text("iterations"));
            ui.add(egui::Slider::new(&mut fluid.chebyshev, b.chebyshev).text("Chebyshev ρ"));
            ui.add(egui::Slider::new(&mut fluid.max_dt, b.max_dt).logarithmic(true).text("max step (s)"));
            ui.add(egui::Slider::new(&mut fluid.cfl, b.cfl).text("CFL (h/step)"));
            ui.add(egui::Slider::new(&mut fluid.xsph, b.xsph).text("XSPH viscosity"));
            ui.add(egui::Slider::new(&mut fluid.coarse, b.coarse).text("coarse correction"));
            if fluid.coarse > 0.0 {
                ui.add(
                    egui::Slider::new(&mut fluid.unreached_iterations, b.unreached_iterations)
                        .logarithmic(true)
                        .text("iterations it misses"),
                );
            }
            ui.add(egui::Slider::new(&mut fluid.relaxation, b.relaxation).logarithmic(true).text("softness ε"));
            ui.add(
                egui::Slider::new(&mut fluid.vorticity, b.vorticity)
                    .logarithmic(true)
                    .max_decimals(3)
                    .text("vorticity"),
            );
        } else {
            ui.add(egui::Slider::new(&mut fluid.viscosity, b.viscosity).logarithmic(true).text("viscosity (Pa·s)"));
            ui.add(egui::Slider::new(&mut fluid.k_gas, b.k_gas).logarithmic(true).text("stiffness (Pa)"));
            ui.add(
                egui::Slider::new(&mut fluid.surface_tension, b.surface_tension)
                    .logarithmic(true)
                    .text("tension (N/m)"),
            );
        }
        ui.add(egui::Slider::new(&mut fluid.friction, b.friction).text("wall friction"));
        ui.add(egui::Slider::new(&mut fluid.restitution, b.restitution).text("wall bounce"));
        ui.add(egui::Slider::new(&mut fluid.min_substeps, b.min_substeps).logarithmic(true).text("min substeps"));
        ui.add(egui::Slider::new(&mut fluid.max_substeps, b.max_substeps).logarithmic(true).text("max substeps"));
        gravity_widgets(ui, fluid, b.gravity);
    });
}

/// Gravity as a strength and a tilt from straight down, written back only when the user moved
/// one (the round trip through an angle would change the vector's last bits).
fn gravity_widgets(ui: &mut egui::Ui, fluid: &mut Physics, bounds: std::ops::RangeInclusive<f32>) {
    let (g0, a0) = (fluid.gravity.length(), tilt(fluid.gravity));
    let (mut g, mut angle) = (g0, a0);
    ui.add(egui::Slider::new(&mut g, bounds).logarithmic(true).text("gravity (m/s²)"));
    ui.add(egui::Slider::new(&mut angle, -180.0..=180.0).text("gravity tilt (°)"));
    if g != g0 || angle != a0 {
        fluid.gravity = Vec2::from_angle((angle - 90.0).to_radians()) * g;
    }
}

/// Gravity's tilt from straight down (degrees, −180..=180; 0 with no gravity).
fn tilt(g: Vec2) -> f32 {
    if g == Vec2::ZERO {
        return 0.0;
    }
    let a = g.to_angle().to_degrees() + 90.0;
    if a > 180.0 { a - 360.0 } else { a }
}

fn view_section(ui: &mut egui::Ui, mode: &mut ViewMode, look: &mut WaterLook) {
    egui::CollapsingHeader::new("View").default_open(true).show(ui, |ui| {
        ui.horizontal(|ui| {
            for m in ViewMode::ALL {
                ui.selectable_value(mode, m, m.name());
            }
        });
        ui.add(egui::Slider::new(&mut look.radius, 1.0..=4.0).text("blob radius (× dx)"));
        ui.add(egui::Slider::new(&mut look.threshold, 0.05..=0.95).text("surface threshold"));
        ui.add(egui::Slider::new(&mut look.foam_speed, 0.1..=50.0).logarithmic(true).text("foam speed (m/s)"));
    });
}

fn help_section(ui: &mut egui::Ui) {
    egui::CollapsingHeader::new("Keys and mouse").default_open(false).show(ui, |ui| {
        egui::Grid::new("keys").num_columns(2).show(ui, |ui| {
            for (key, what) in KEYS.iter().chain(POINTER.iter()) {
                ui.label(*key);
                ui.label(*what);
                ui.end_row();
            }
        });
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_tilt_covers_every_direction() {
        for deg in [-179.0f32, -90.0, -30.0, 0.0, 45.0, 90.0, 180.0] {
            let g = Vec2::from_angle((deg - 90.0).to_radians()) * 9.81;
            let back = tilt(g);
            let diff = (back - deg).rem_euclid(360.0);
            assert!(!(1e-3..=360.0 - 1e-3).contains(&diff), "{deg}° came back as {back}°");
            assert!((-180.0..=180.0).contains(&back));
        }
        assert_eq!(tilt(Vec2::new(0.0, -9.81)), 0.0);
        assert_eq!(tilt(Vec2::ZERO), 0.0);
    }
}
