//! `RenderPlugin`: a plain view of the simulation (camera fitted to the domain, walls as sprites,
//! particles as speed-coloured dots). The water look of the demo issue replaces the dots.

use crate::fluid::{FluidDomain, Particles, Wall};
use bevy::camera::ScalingMode;
use bevy::prelude::*;

/// World-units margin kept around the domain when fitting the camera (fraction of its size).
const MARGIN: f32 = 0.04;

/// Thinnest a wall is drawn (m), so zero-thickness walls stay visible.
const MIN_WALL_DRAW: f32 = 0.01;

/// Camera, wall sprites and particle dots.
pub struct RenderPlugin;

impl Plugin for RenderPlugin {
    fn build(&self, app: &mut App) {
        app.insert_resource(ClearColor(Color::srgb(0.06, 0.07, 0.09)))
            .add_systems(Startup, spawn_camera)
            .add_systems(Update, (fit_camera, draw_walls, draw_particles));
    }
}

fn spawn_camera(mut commands: Commands) {
    commands.spawn((Name::new("camera"), Camera2d));
}

/// Keeps the whole domain in view; `AutoMin` itself follows window resizes.
fn fit_camera(domain: Res<FluidDomain>, mut cam: Single<(&mut Transform, &mut Projection), With<Camera2d>>) {
    if !domain.is_changed() {
        return;
    }
    let r = domain.0;
    let size = r.size() * (1.0 + 2.0 * MARGIN);
    let (transform, projection) = &mut *cam;
    transform.translation = r.center().extend(transform.translation.z);
    if let Projection::Orthographic(ortho) = &mut **projection {
        ortho.scaling_mode = ScalingMode::AutoMin { min_width: size.x, min_height: size.y };
    }
}

/// Gives every new or changed wall a sprite of its rectangle.
fn draw_walls(mut commands: Commands, walls: Query<(Entity, &Wall), Changed<Wall>>) {
    for (e, wall) in &walls {
        let size = wall.0.size().max(Vec2::splat(MIN_WALL_DRAW));
        commands.entity(e).insert((
            Sprite::from_color(Color::srgb(0.78, 0.74, 0.66), size),
            Transform::from_translation(wall.0.center().extend(1.0)),
        ));
    }
}

/// Dots coloured from deep blue (still) to white (fast); the domain outlined.
fn draw_particles(mut gizmos: Gizmos, particles: Res<Particles>, domain: Res<FluidDomain>) {
    gizmos.rect_2d(domain.0.center(), domain.0.size(), Color::srgb(0.78, 0.74, 0.66));
    let radius = (domain.0.size().max_element() / 400.0).max(0.004);
    for (p, v) in particles.pos.iter().zip(&particles.vel) {
        let t = (v.length() / 4.0).min(1.0);
        let color = Color::srgb(0.1 + 0.8 * t, 0.35 + 0.6 * t, 0.85 + 0.15 * t);
        gizmos.circle_2d(*p, radius, color).resolution(6);
    }
}
