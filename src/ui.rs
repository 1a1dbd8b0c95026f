//! `UiPlugin`: the egui control panel, the keys and the pointer tools of the windowed demo.
//!
//! Panel buttons and keys both write [`DemoAction`] messages, which one exclusive system
//! carries out, so every control has one implementation. Every value the panel edits goes
//! through a slider with a safe range, and [`FluidConfig::sanitized`] clamps again before the
//! solver sees it. Pointer tools run after egui has read the frame's input, and not at all while
//! the pointer is over the panel.

use crate::fluid::{FluidConfig, FluidCounters, FluidRuntime, Particles, Solver, WallCollider};
use crate::maze::{CurrentMaze, MazeConfig, MazeKind, RegenerateMaze};
use crate::render::{MAX_INSET_SHARE, MainCamera, ViewInset, ViewMode, WaterLook};
use crate::scene::SceneSources;
use crate::sim::geom::Aabb;
use crate::sim::maze::POUR_PARTICLE_RANGE;
use crate::sim::scene::{Emitter, Preset};
use crate::sim::sources::EmitterState;
use crate::sim::stats::FluidStats;
use crate::sim::tools::{self, Stir};
use bevy::app::FixedMain;
use bevy::ecs::system::SystemParam;
use bevy::input::mouse::AccumulatedMouseScroll;
use bevy::prelude::*;
use bevy::window::PrimaryWindow;
use bevy_egui::input::{EguiWantsInput, egui_wants_any_pointer_input};
use bevy_egui::{EguiContexts, EguiGlobalSettings, EguiPlugin, EguiPostUpdateSet, EguiPrimaryContextPass, egui};
use std::collections::VecDeque;
use std::time::{Duration, Instant};

/// Width of the control panel (logical px).
pub const PANEL_WIDTH: f32 = 300.0;

/// The keys, as the panel and the README list them.
pub const KEYS: [(&str, &str); 7] = [
    ("Space", "pause / resume"),
    ("S", "single step (while paused)"),
    ("C", "reset water"),
    ("R", "regenerate the maze"),
    ("N", "new seed and regenerate"),
    ("V", "next view: water, speed, density, pressure"),
    ("H", "hide / show this panel"),
];

/// The pointer, as the panel lists it.
pub const POINTER: [(&str, &str); 5] = [
    ("left drag", "push the water along"),
    ("shift + left", "pull water to the pointer"),
    ("right button", "pour water"),
    ("middle / ctrl + left", "erase water"),
    ("wheel", "brush size"),
];

/// Something the user asked the demo to do, from a key or a panel button.
#[derive(Message, Clone, Copy, Debug, PartialEq, Eq)]
pub enum DemoAction {
    /// Pause or resume the simulation.
    TogglePause,
    /// Advance one fixed step (while paused).
    Step,
    /// Remove all water and restart the counts.
    ResetWater,
    /// Rebuild the maze from the current settings.
    Regenerate,
    /// Pick a fresh seed, then rebuild the maze.
    NewSeed,
    /// Show or hide the panel.
    TogglePanel,
    /// Cycle the particle view.
    NextView,
}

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

/// Frame timing, counted rather than averaged from 1/dt.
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

/// The pointer brush.
#[derive(Resource, Debug)]
pub struct Brush {
    /// Radius (m, 0.02..=1). Default: `0.12`.
    pub radius: f32,
    /// Water poured per second while the right button is held (particles/s). Default: `1500`.
    pub pour_rate: f32,
    last: Option<Vec2>,
    pour: EmitterState,
}

impl Default for Brush {
    fn default() -> Self {
        Self {
            radius: 0.12,
            pour_rate: 1500.0,
            last: None,
            pour: EmitterState::new(pour_emitter(Vec2::ZERO, 0.1, 0.0)),
        }
    }
}

/// Most particles the pointer may pour in.
pub const POUR_CAP: usize = *POUR_PARTICLE_RANGE.end() / 10;

fn pour_emitter(center: Vec2, radius: f32, rate: f32) -> Emitter {
    let half = Vec2::splat(0.5 * radius);
    Emitter {
        area: Aabb { min: center - half, max: center + half },
        rate,
        velocity: Vec2::ZERO,
        max_live: Some(POUR_CAP),
    }
}

/// The control panel, keys and pointer tools (needs the render plugin's camera).
pub struct UiPlugin;

impl Plugin for UiPlugin {
    fn build(&self, app: &mut App) {
        app.add_plugins(EguiPlugin::default())
            // The panel belongs on the main camera, not on whichever camera comes first.
            .insert_resource(EguiGlobalSettings { auto_create_primary_context: false, ..default() })
            .init_resource::<PanelState>()
            .init_resource::<FrameMeter>()
            .init_resource::<Brush>()
            .add_message::<DemoAction>()
            .add_systems(Update, (keys, meter))
            .add_systems(EguiPrimaryContextPass, panel)
            .add_systems(
                PostUpdate,
                (
                    // Egui's view of this frame's input is complete only after it processed it.
                    pointer.after(EguiPostUpdateSet::ProcessOutput).run_if(not(egui_wants_any_pointer_input)),
                    apply_actions,
                )
                    .chain()
                    .after(EguiPostUpdateSet::ProcessOutput),
            );
    }
}

fn keys(keys: Res<ButtonInput<KeyCode>>, egui: Res<EguiWantsInput>, mut actions: MessageWriter<DemoAction>) {
    if egui.wants_any_keyboard_input() {
        return;
    }
    let map = [
        (KeyCode::Space, DemoAction::TogglePause),
        (KeyCode::KeyS, DemoAction::Step),
        (KeyCode::KeyC, DemoAction::ResetWater),
        (KeyCode::KeyR, DemoAction::Regenerate),
        (KeyCode::KeyN, DemoAction::NewSeed),
        (KeyCode::KeyH, DemoAction::TogglePanel),
        (KeyCode::KeyV, DemoAction::NextView),
    ];
    for (key, action) in map {
        if keys.just_pressed(key) {
            actions.write(action);
        }
    }
}

/// Carries out the frame's actions; a single step runs one fixed step of the whole simulation.
fn apply_actions(world: &mut World) {
    let actions: Vec<DemoAction> = world.resource_mut::<Messages<DemoAction>>().drain().collect();
    for action in actions {
        match action {
            DemoAction::TogglePause => {
                let mut time = world.resource_mut::<Time<Virtual>>();
                if time.is_paused() { time.unpause() } else { time.pause() }
            }
            DemoAction::Step => {
                if world.resource::<Time<Virtual>>().is_paused() {
                    step_once(world);
                }
            }
            DemoAction::ResetWater => reset_water(world),
            DemoAction::Regenerate => {
                world.write_message(RegenerateMaze);
            }
            DemoAction::NewSeed => {
                let nanos =
                    std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.subsec_nanos());
                let mut config = world.resource_mut::<MazeConfig>();
                // Short seeds are easy to read off the panel and type back in.
                config.seed = (config.seed.wrapping_mul(6_364_136_223_846_793_005) ^ u64::from(nanos)) % 1_000_000;
                world.write_message(RegenerateMaze);
            }
            DemoAction::TogglePanel => {
                let mut panel = world.resource_mut::<PanelState>();
                panel.visible = !panel.visible;
            }
            DemoAction::NextView => {
                let mut mode = world.resource_mut::<ViewMode>();
                *mode = mode.next();
            }
        }
    }
}

/// Runs one fixed step with the fixed clock standing in for the paused virtual one, as Bevy's
/// own fixed loop does.
pub fn step_once(world: &mut World) {
    let saved = *world.resource::<Time>();
    let fixed = world.resource::<Time<Fixed>>().as_generic();
    *world.resource_mut::<Time>() = fixed;
    world.run_schedule(FixedMain);
    *world.resource_mut::<Time>() = saved;
}

/// Removes every particle and restarts the source counts, so live = emitted − drained − erased
/// keeps holding.
pub fn reset_water(world: &mut World) {
    world.resource_mut::<Particles>().remove_where(|_| true);
    let mut s = world.resource_mut::<SceneSources>();
    s.emitted = 0;
    s.drained = 0;
    s.erased = 0;
    s.first_drain = None;
    s.flow_rate = 0.0;
}

/// Counts frames over the last second and measures the fluid.
fn meter(
    mut meter: ResMut<FrameMeter>,
    counters: Res<FluidCounters>,
    particles: Res<Particles>,
    walls: Res<WallCollider>,
    rt: Res<FluidRuntime>,
) {
    let now = Instant::now();
    meter.frames.push_back(now);
    while meter.frames.front().is_some_and(|t| now.duration_since(*t) > Duration::from_secs(1)) {
        meter.frames.pop_front();
    }
    meter.fps = meter.frames.len() as f32;
    let sim_ms = ((counters.wall_seconds - meter.last_sim_seconds) * 1000.0) as f32;
    meter.last_sim_seconds = counters.wall_seconds;
    meter.sim_ms += (sim_ms - meter.sim_ms) * 0.1;
    if let Some(w) = &walls.0 {
        meter.stats = FluidStats::measure(&particles.0, w, &rt.params);
    }
}

#[derive(SystemParam)]
struct PanelParams<'w> {
    panel: Res<'w, PanelState>,
    inset: ResMut<'w, ViewInset>,
    maze: ResMut<'w, MazeConfig>,
    current: Option<Res<'w, CurrentMaze>>,
    fluid: ResMut<'w, FluidConfig>,
    sources: ResMut<'w, SceneSources>,
    look: ResMut<'w, WaterLook>,
    mode: ResMut<'w, ViewMode>,
    meter: Res<'w, FrameMeter>,
    counters: Res<'w, FluidCounters>,
    time: Res<'w, Time<Virtual>>,
    actions: MessageWriter<'w, DemoAction>,
}

/// A named fluid for the panel: what each solver needs to look like it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FluidPreset {
    /// Shown on the button.
    pub name: &'static str,
    /// WCSPH stiffness k_gas (Pa).
    pub k_gas: f32,
    /// WCSPH viscosity μ (Pa·s).
    pub viscosity: f32,
    /// PBF XSPH viscosity (1).
    pub xsph: f32,
    /// PBF relaxation (1): larger is softer.
    pub relaxation: f32,
}

/// The panel's fluid presets.
pub const FLUID_PRESETS: [FluidPreset; 3] = [
    FluidPreset { name: "water", k_gas: 3.0e5, viscosity: 5.0, xsph: 0.1, relaxation: 0.01 },
    FluidPreset { name: "honey", k_gas: 3.0e5, viscosity: 150.0, xsph: 0.6, relaxation: 0.01 },
    FluidPreset { name: "soft", k_gas: 1.0e5, viscosity: 5.0, xsph: 0.1, relaxation: 0.2 },
];

/// A flat look for the panel: square corners, bar-shaped slider handles and no feathering, so
/// every shape is an axis-aligned rectangle. Under lavapipe the panel costs its widgets (the
/// Fluid section's sliders alone took 5 frames/s off at 100 particles) and its fill (see
/// `panel`); flat, the whole panel ran 1.4–2.4 frames/s faster in three interleaved runs.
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

fn panel(mut cx: EguiContexts, mut p: PanelParams, mut styled: Local<bool>) -> Result {
    let ctx = cx.ctx_mut()?;
    if !*styled {
        flat_style(ctx);
        *styled = true;
    }
    if !p.panel.visible {
        if p.inset.0 != 0.0 {
            p.inset.0 = 0.0;
        }
        return Ok(());
    }
    // Edit copies and write back only what changed, so an idle panel triggers no rebuilds.
    let mut maze = p.maze.clone();
    let mut fluid = p.fluid.clone();
    let mut look = *p.look;
    let mut mode = *p.mode;
    let mut emitters: Vec<EmitterState> = p.sources.emitters.clone();
    let mut actions = Vec::new();
    let mut root = egui::Ui::new(
        ctx.clone(),
        "root".into(),
        egui::UiBuilder::new().layer_id(egui::LayerId::background()).max_rect(ctx.viewport_rect()),
    );
    // No fill where the view keeps clear of the panel: the window's clear colour is its
    // background. Under lavapipe the fill cost 3.6–5.6 ms of rasteriser time a frame at 5k
    // particles, as much as all the widgets on it (one process, alternating every 60 frames).
    // A window too narrow to keep the panel clear gets the fill, which hides the maze under it.
    let mut frame = egui::Frame::side_top_panel(&ctx.global_style());
    if ctx.viewport_rect().width() * MAX_INSET_SHARE >= PANEL_WIDTH {
        frame = frame.fill(egui::Color32::TRANSPARENT);
    }
    let shown =
        egui::Panel::left("controls").exact_size(PANEL_WIDTH).resizable(false).frame(frame).show(&mut root, |ui| {
            egui::ScrollArea::vertical().show(ui, |ui| {
                ui.heading("mazeflow");
                stats_section(ui, &p.meter, &p.counters, &p.sources, &p.time);
                controls_section(ui, p.time.is_paused(), &mut actions);
                maze_section(ui, &mut maze, p.current.as_deref(), &mut actions);
                fluid_section(ui, &mut fluid, &mut maze, &mut emitters);
                view_section(ui, &mut mode, &mut look);
                help_section(ui);
            });
        });
    let width = shown.response.rect.width();
    if p.inset.0 != width {
        p.inset.0 = width;
    }
    if maze != *p.maze {
        *p.maze = maze;
    }
    if fluid != *p.fluid {
        *p.fluid = fluid.sanitized();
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
            row("exit flow", format!("{:.0} particles/s", s.flow_rate));
            row("emitted / drained", format!("{} / {}", s.emitted, s.drained));
            row("simulated", format!("{:.1} s{}", c.sim_time, if time.is_paused() { " (paused)" } else { "" }));
        });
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
        if ui.button("Reset water").clicked() {
            actions.push(DemoAction::ResetWater);
        }
    });
}

fn maze_section(
    ui: &mut egui::Ui,
    maze: &mut MazeConfig,
    current: Option<&CurrentMaze>,
    actions: &mut Vec<DemoAction>,
) {
    egui::CollapsingHeader::new("Maze").default_open(true).show(ui, |ui| {
        egui::ComboBox::from_label("algorithm").selected_text(format!("{:?}", maze.algorithm)).show_ui(ui, |ui| {
            for kind in [MazeKind::Threshold, MazeKind::Backtracker, MazeKind::Kruskal] {
                ui.selectable_value(&mut maze.algorithm, kind, format!("{kind:?}"));
            }
        });
        ui.add(egui::Slider::new(&mut maze.width, 2..=60).text("width (cells)"));
        ui.add(egui::Slider::new(&mut maze.height, 2..=60).text("height (cells)"));
        ui.add(egui::Slider::new(&mut maze.threshold, 0.0..=1.0).text("threshold"));
        ui.add(egui::Slider::new(&mut maze.bias, -1.0..=1.0).text("down bias"));
        ui.horizontal(|ui| {
            ui.label("seed");
            ui.add(egui::DragValue::new(&mut maze.seed).range(0..=u32::MAX));
            if ui.button("Randomise").clicked() {
                actions.push(DemoAction::NewSeed);
            }
        });
        ui.checkbox(&mut maze.guarantee_path, "guarantee a path");
        if ui.button("Regenerate").clicked() {
            actions.push(DemoAction::Regenerate);
        }
        if let Some(c) = current {
            let s = &c.stats;
            ui.label(format!(
                "{}: path {} cells, tortuosity {:.2}, {} uphill\ndead ends {:.0} %, reachable {:.0} %, loops {}",
                if s.solvable { "solvable" } else { "blocked" },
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

fn fluid_section(ui: &mut egui::Ui, fluid: &mut FluidConfig, maze: &mut MazeConfig, emitters: &mut [EmitterState]) {
    egui::CollapsingHeader::new("Fluid").default_open(true).show(ui, |ui| {
        ui.horizontal(|ui| {
            ui.label("solver");
            ui.selectable_value(&mut fluid.solver, Solver::Wcsph, "WCSPH");
            ui.selectable_value(&mut fluid.solver, Solver::Pbf, "PBF");
        });
        ui.horizontal(|ui| {
            ui.label("preset");
            for preset in Preset::ALL {
                if ui.button(preset.name()).clicked() {
                    let mut settings = fluid.settings();
                    preset.apply(&mut settings);
                    *fluid = FluidConfig {
                        parallel: fluid.parallel,
                        ..FluidConfig::from_settings(&settings, fluid.spacing, fluid.gravity)
                    };
                }
            }
        });
        if fluid.solver == Solver::Pbf {
            ui.add(egui::Slider::new(&mut fluid.iterations, 0..=20).text("PBF iterations"));
            ui.add(
                egui::Slider::new(&mut fluid.max_dt, 1.0 / 960.0..=1.0 / 30.0)
                    .logarithmic(true)
                    .text("PBF max step (s)"),
            );
            ui.add(egui::Slider::new(&mut fluid.cfl, 0.1..=4.0).text("PBF CFL (h/step)"));
        }
        ui.horizontal(|ui| {
            for preset in FLUID_PRESETS {
                if ui.button(preset.name).clicked() {
                    fluid.k_gas = preset.k_gas;
                    fluid.viscosity = preset.viscosity;
                    fluid.xsph = preset.xsph;
                    fluid.relaxation = preset.relaxation;
                }
            }
        });
        let mut live = maze.particles;
        ui.add(egui::Slider::new(&mut live, 100..=20_000).logarithmic(true).text("particles (max)"));
        if live != maze.particles {
            maze.particles = live;
            for e in emitters.iter_mut() {
                e.emitter.max_live = Some(live);
            }
        }
        if let Some(first) = emitters.first() {
            let mut rate = first.emitter.rate;
            ui.add(egui::Slider::new(&mut rate, 0.0..=5000.0).text("emitter (particles/s)"));
            if rate != first.emitter.rate {
                for e in emitters.iter_mut() {
                    e.emitter.rate = rate;
                }
            }
        }
        // Only what the running solver reads: the other's settings would do nothing.
        if fluid.solver == Solver::Pbf {
            ui.add(egui::Slider::new(&mut fluid.xsph, 0.0..=1.0).text("XSPH viscosity"));
            ui.add(egui::Slider::new(&mut fluid.relaxation, 1e-3..=1.0).logarithmic(true).text("softness ε"));
            ui.add(egui::Slider::new(&mut fluid.vorticity, 0.0..=1.0).text("vorticity"));
        } else {
            ui.add(egui::Slider::new(&mut fluid.viscosity, 0.0..=500.0).logarithmic(true).text("viscosity (Pa·s)"));
            ui.add(egui::Slider::new(&mut fluid.k_gas, 1.0e4..=3.0e6).logarithmic(true).text("stiffness (Pa)"));
            ui.add(egui::Slider::new(&mut fluid.surface_tension, 0.0..=2.0).text("tension (N/m)"));
        }
        ui.add(egui::Slider::new(&mut fluid.min_substeps, 1..=64).text("min substeps"));
        ui.add(egui::Slider::new(&mut fluid.max_substeps, 1..=4000).logarithmic(true).text("max substeps"));
        let mut g = fluid.gravity.length();
        let mut angle = if g > 0.0 { fluid.gravity.to_angle().to_degrees() + 90.0 } else { 0.0 };
        ui.add(egui::Slider::new(&mut g, 0.0..=30.0).text("gravity (m/s²)"));
        ui.add(egui::Slider::new(&mut angle, -90.0..=90.0).text("gravity tilt (°)"));
        let gravity = Vec2::from_angle((angle - 90.0).to_radians()) * g;
        if (gravity - fluid.gravity).length() > 1e-4 {
            fluid.gravity = gravity;
        }
    });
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
        ui.add(egui::Slider::new(&mut look.foam_speed, 0.5..=20.0).text("foam speed (m/s)"));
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

#[derive(SystemParam)]
struct PointerParams<'w, 's> {
    buttons: Res<'w, ButtonInput<MouseButton>>,
    keys: Res<'w, ButtonInput<KeyCode>>,
    scroll: Res<'w, AccumulatedMouseScroll>,
    window: Single<'w, 's, &'static Window, With<PrimaryWindow>>,
    camera: Single<'w, 's, (&'static Camera, &'static GlobalTransform), With<MainCamera>>,
    time: Res<'w, Time<Virtual>>,
    real: Res<'w, Time<Real>>,
    brush: ResMut<'w, Brush>,
    particles: ResMut<'w, Particles>,
    sources: ResMut<'w, SceneSources>,
    walls: Res<'w, WallCollider>,
    gizmos: Gizmos<'w, 's>,
}

/// Left drag pushes, shift+left pulls, right pours, middle or ctrl+left erases; the wheel sizes
/// the brush.
fn pointer(mut p: PointerParams) {
    let (camera, transform) = *p.camera;
    let Some(at) = p.window.cursor_position().and_then(|c| camera.viewport_to_world_2d(transform, c).ok()) else {
        p.brush.last = None;
        return;
    };
    if p.scroll.delta.y != 0.0 {
        p.brush.radius = (p.brush.radius * 1.1f32.powf(p.scroll.delta.y.clamp(-10.0, 10.0))).clamp(0.02, 1.0);
    }
    let radius = p.brush.radius;
    p.gizmos.circle_2d(at, radius, Color::srgba(1.0, 1.0, 1.0, 0.35));
    let shift = p.keys.any_pressed([KeyCode::ShiftLeft, KeyCode::ShiftRight]);
    let ctrl = p.keys.any_pressed([KeyCode::ControlLeft, KeyCode::ControlRight]);
    let left = p.buttons.pressed(MouseButton::Left);
    let last = p.brush.last.replace(at);
    if p.buttons.pressed(MouseButton::Middle) || (left && ctrl) {
        let erased = tools::erase(&mut p.particles.0, at, radius);
        p.sources.erased += erased as u64;
    } else if left && shift {
        tools::stir(&mut p.particles.0, at, radius, Stir::Pull(2.0), 0.3);
    } else if left {
        let dt = p.real.delta_secs();
        if let Some(last) = last.filter(|_| dt > 0.0) {
            tools::stir(&mut p.particles.0, at, radius, Stir::Drag((at - last) / dt), 0.5);
        }
    }
    if p.buttons.pressed(MouseButton::Right)
        && let Some(walls) = &p.walls.0
    {
        let spacing = p.sources.spacing;
        let rate = p.brush.pour_rate;
        let brush = &mut *p.brush;
        brush.pour.emitter = pour_emitter(at, radius, rate);
        let added = brush.pour.emit(p.time.delta_secs(), spacing, &mut p.particles.0, walls);
        p.sources.emitted += added as u64;
    }
}
