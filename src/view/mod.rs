//! `ViewPlugin`: what the demo draws. A camera that keeps the domain in view beside the panel,
//! crisp wall sprites, the water ([`water`]) and the debug dots ([`dots`]); the shaders are
//! under `assets/shaders/`.

mod dots;
pub mod splat;
mod water;

use crate::plugins::fluid_plugin::{FluidDomain, Wall};
use bevy::camera::ScalingMode;
use bevy::prelude::*;
use bevy::window::PrimaryWindow;

/// World-units margin kept around the domain when fitting the camera (fraction of its size).
const MARGIN: f32 = 0.04;

/// Thinnest a wall is drawn (m), so zero-thickness walls stay visible.
const MIN_WALL_DRAW: f32 = 0.01;

/// Colour of the walls (sRGB).
pub const WALL_COLOR: Color = Color::srgb(0.80, 0.75, 0.66);

/// Colour of the background (sRGB).
pub const BACKGROUND_COLOR: Color = Color::srgb(0.06, 0.07, 0.09);

/// What the particles look like.
#[derive(Resource, Reflect, Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
#[reflect(Resource)]
pub enum ViewMode {
    /// Continuous water with a surface band and foam. The default.
    #[default]
    Water,
    /// Dots coloured by speed (0 to 4 m/s).
    Speed,
    /// Dots coloured by density error (−5 % to +5 %).
    Density,
    /// Dots coloured by pressure (0 to ρ₀·|g|·domain height).
    Pressure,
}

impl ViewMode {
    /// Every mode, in the order the view key cycles through them.
    pub const ALL: [ViewMode; 4] = [Self::Water, Self::Speed, Self::Density, Self::Pressure];

    /// The next mode in [`Self::ALL`].
    pub fn next(self) -> Self {
        let i = Self::ALL.iter().position(|&m| m == self).unwrap_or(0);
        Self::ALL[(i + 1) % Self::ALL.len()]
    }

    /// A short name for the panel.
    pub fn name(self) -> &'static str {
        match self {
            Self::Water => "water",
            Self::Speed => "speed",
            Self::Density => "density",
            Self::Pressure => "pressure",
        }
    }
}

/// How the water is drawn; values are clamped when used.
#[derive(Resource, Reflect, Clone, Copy, Debug, PartialEq)]
#[reflect(Resource)]
pub struct WaterLook {
    /// Splat radius over particle spacing (1, 1..=4). Default: `2.0`.
    pub radius: f32,
    /// Field value of the surface, the inside reading about 1 (1, 0.05..=0.95). Default: `0.4`.
    pub threshold: f32,
    /// Speed at which the water turns to foam (m/s, 0.1..=50). Default: `4.0`.
    pub foam_speed: f32,
    /// Debug dot radius over particle spacing (1, 0.2..=2). Default: `0.6`.
    pub dot_radius: f32,
}

impl Default for WaterLook {
    fn default() -> Self {
        Self { radius: 2.0, threshold: 0.4, foam_speed: 4.0, dot_radius: 0.6 }
    }
}

/// Most of the window's width the view keeps clear for the panel (1).
pub const MAX_INSET_SHARE: f32 = 0.5;

/// Logical pixels on the left of the window the view keeps clear (the panel's width, up to
/// [`MAX_INSET_SHARE`] of the window).
#[derive(Resource, Default, Clone, Copy, Debug, PartialEq)]
pub struct ViewInset(pub f32);

/// The most the view zooms in over the fitted view (1): a 200-cell maze's cells still fill a
/// good part of a phone's screen.
pub const MAX_ZOOM: f32 = 32.0;

/// How far the player zoomed and panned from the view that fits the whole domain beside the
/// panel. Default: the fitted view.
#[derive(Resource, Clone, Copy, Debug, PartialEq)]
pub struct ViewZoom {
    /// Magnification over the fitted view (1, 1..=[`MAX_ZOOM`]).
    pub zoom: f32,
    /// The view's centre less the fitted view's (m).
    pub pan: Vec2,
    /// The fitted view's centre (m) and world metres per logical pixel, as the camera last fitted
    /// them.
    fitted: (Vec2, f32),
    /// The domain, which the view's centre stays in.
    domain: crate::sim::geom::Aabb,
}

impl Default for ViewZoom {
    fn default() -> Self {
        Self { zoom: 1.0, pan: Vec2::ZERO, fitted: (Vec2::ZERO, 1.0), domain: crate::sim::geom::Aabb::default() }
    }
}

impl ViewZoom {
    /// Zooms by `factor` keeping the world point `at` where it is on the screen.
    pub fn zoom_about(&mut self, factor: f32, at: Vec2) {
        if !(factor.is_finite() && factor > 0.0 && at.is_finite()) {
            return;
        }
        let zoom = (self.zoom * factor).clamp(1.0, MAX_ZOOM);
        let ratio = zoom / self.zoom;
        let centre = self.fitted.0 + self.pan;
        self.zoom = zoom;
        self.pan = at + (centre - at) / ratio - self.fitted.0;
        self.keep_in();
    }

    /// Moves the view by `delta` world metres.
    pub fn pan_by(&mut self, delta: Vec2) {
        if delta.is_finite() {
            self.pan += delta;
            self.keep_in();
        }
    }

    /// World metres per logical pixel now.
    pub fn metres_per_px(&self) -> f32 {
        self.fitted.1 / self.zoom
    }

    /// Back to the fitted view.
    pub fn reset(&mut self) {
        (self.zoom, self.pan) = (1.0, Vec2::ZERO);
    }

    /// Keeps the view's centre over the domain, and the fitted view unpanned.
    fn keep_in(&mut self) {
        if self.zoom <= 1.0 {
            self.pan = Vec2::ZERO;
            return;
        }
        let (lo, hi) = (self.domain.min - self.fitted.0, self.domain.max - self.fitted.0);
        if lo.x <= hi.x && lo.y <= hi.y {
            self.pan = self.pan.clamp(lo, hi);
        }
    }
}

/// The camera that shows the world (and hosts the egui panel).
#[derive(Component, Debug)]
pub struct MainCamera;

/// The view's work each frame, chained: the camera is fitted before anything reads it.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ViewSystems {
    /// Fit the camera, give new walls their sprites.
    Camera,
    /// Draw the particles (water or dots).
    Draw,
}

/// Camera, walls, water and the debug view.
pub struct ViewPlugin;

impl Plugin for ViewPlugin {
    fn build(&self, app: &mut App) {
        app.insert_resource(ClearColor(BACKGROUND_COLOR))
            .init_resource::<ViewMode>()
            .init_resource::<WaterLook>()
            .init_resource::<ViewInset>()
            .init_resource::<ViewZoom>()
            .configure_sets(Update, (ViewSystems::Camera, ViewSystems::Draw).chain())
            .add_systems(Startup, spawn_camera)
            .add_systems(Update, (fit_camera, draw_walls).in_set(ViewSystems::Camera))
            .add_plugins((water::plugin, dots::plugin));
    }
}

/// Visible when `on`.
fn shown(on: bool) -> Visibility {
    if on { Visibility::Inherited } else { Visibility::Hidden }
}

fn spawn_camera(mut commands: Commands) {
    commands.spawn((Name::new("main camera"), Camera2d, MainCamera, Msaa::Off, bevy_egui::PrimaryEguiContext));
}

/// Fits the domain into the window right of the panel, then zooms and pans as the player asked.
fn fit_camera(
    domain: Res<FluidDomain>,
    inset: Res<ViewInset>,
    mut zoom: ResMut<ViewZoom>,
    window: Single<&Window, With<PrimaryWindow>>,
    main: Single<(&mut Transform, &mut Projection), With<MainCamera>>,
) {
    let (mut transform, mut projection) = main.into_inner();
    let win = Vec2::new(window.width(), window.height()).max(Vec2::ONE);
    let inset = inset.0.clamp(0.0, win.x * MAX_INSET_SHARE);
    let avail = Vec2::new(win.x - inset, win.y).max(Vec2::ONE);
    let size = (domain.size() * (1.0 + 2.0 * MARGIN)).max(Vec2::splat(1e-3));
    let fitted = (size / avail).max_element();
    let fitted_centre = domain.center() - Vec2::X * (0.5 * inset * fitted);
    if zoom.fitted != (fitted_centre, fitted) || zoom.domain != domain.0 {
        (zoom.fitted, zoom.domain) = ((fitted_centre, fitted), domain.0);
        zoom.keep_in();
    }
    let metres_per_px = zoom.metres_per_px();
    let center = fitted_centre + zoom.pan;
    let target = center.extend(transform.translation.z);
    if transform.translation != target {
        transform.translation = target;
    }
    let view = win * metres_per_px;
    // Read first, write only on a change: a write would re-trigger the camera update.
    let stale = matches!(&*projection, Projection::Orthographic(o)
        if !matches!(o.scaling_mode, ScalingMode::Fixed { width, height } if width == view.x && height == view.y));
    if stale && let Projection::Orthographic(ortho) = &mut *projection {
        ortho.scaling_mode = ScalingMode::Fixed { width: view.x, height: view.y };
    }
}

/// Gives every new or changed wall a sprite of its rectangle, drawn over the water.
fn draw_walls(mut commands: Commands, walls: Query<(Entity, &Wall), Changed<Wall>>) {
    for (e, wall) in &walls {
        let size = wall.size().max(Vec2::splat(MIN_WALL_DRAW));
        commands
            .entity(e)
            .insert((Sprite::from_color(WALL_COLOR, size), Transform::from_translation(wall.center().extend(1.0))));
    }
}
