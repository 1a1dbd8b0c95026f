//! The debug view: the particles as dots coloured by speed, density or pressure. One mesh entity
//! whose quads read their particles from a float texture rewritten each frame, so there is one
//! draw call however many particles. A texture rather than a storage buffer because WebGL2, the
//! browser build's backend, has no storage buffers but does fetch texels in a vertex shader.

use super::{ViewMode, ViewSystems, WaterLook, shown};
use crate::plugins::fluid_plugin::{FluidConfig, FluidDomain, Particles};
use bevy::asset::{RenderAssetUsages, load_internal_asset, uuid_handle};
use bevy::camera::visibility::NoFrustumCulling;
use bevy::mesh::{Indices, PrimitiveTopology};
use bevy::prelude::*;
use bevy::render::render_resource::{AsBindGroup, Extent3d, TextureDimension, TextureFormat};
use bevy::shader::ShaderRef;
use bevy::sprite_render::{Material2d, Material2dPlugin};

/// Particles the first texture holds; it doubles whenever the fluid outgrows it.
const INITIAL_CAPACITY: usize = 8192;

/// Texels per row of the particle texture: the capacity, a power of two from 8192 on, fills
/// whole rows, and 2M particles take 2048 rows, WebGL2's least maximum texture size. The
/// shader's `ROW` must match.
const ROW: usize = 1024;

/// Where unused quads are parked (m): far outside any view, so they cost no fragments.
const PARKED: f32 = 1.0e7;

const PARTICLE_SHADER: Handle<Shader> = uuid_handle!("5b3c3f0e-6d0c-4f3e-9a51-1f7a2b0c9d11");

/// Draws particle quads from the particle texture as debug dots.
#[derive(Asset, TypePath, AsBindGroup, Clone, Debug)]
struct ParticleMaterial {
    /// Dot radius (m) in x; y, z and w unused: WebGL2 binds uniforms in whole 16-byte units.
    #[uniform(0)]
    radius: Vec4,
    /// Per particle one RGBA32F texel: x, y (m), speed (m/s), debug scalar in 0..1.
    #[texture(1, sample_type = "float", filterable = false)]
    particles: Handle<Image>,
}

impl Material2d for ParticleMaterial {
    fn vertex_shader() -> ShaderRef {
        PARTICLE_SHADER.into()
    }

    fn fragment_shader() -> ShaderRef {
        PARTICLE_SHADER.into()
    }
}

/// The dots' handles.
#[derive(Resource, Debug)]
struct DotsView {
    capacity: usize,
    texture: Handle<Image>,
    material: Handle<ParticleMaterial>,
    entity: Entity,
}

/// The debug dots.
pub(super) fn plugin(app: &mut App) {
    load_internal_asset!(app, PARTICLE_SHADER, "../../assets/shaders/particles.wgsl", Shader::from_wgsl);
    app.add_plugins(Material2dPlugin::<ParticleMaterial>::default()).add_systems(Startup, setup).add_systems(
        Update,
        (upload_dots.run_if(not(resource_equals(ViewMode::Water))), show_dots).in_set(ViewSystems::Draw),
    );
}

/// The static quad mesh: four corners per particle, each carrying its particle's index in z.
fn quad_mesh(capacity: usize) -> Mesh {
    let corners = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]];
    let mut positions = Vec::with_capacity(4 * capacity);
    let mut indices = Vec::with_capacity(6 * capacity);
    for i in 0..capacity {
        // f32 holds every index below 2^24 exactly, far more particles than the view will see.
        positions.extend(corners.iter().map(|c: &[f32; 2]| [c[0], c[1], i as f32]));
        let base = 4 * i as u32;
        indices.extend([base, base + 1, base + 2, base, base + 2, base + 3]);
    }
    Mesh::new(PrimitiveTopology::TriangleList, RenderAssetUsages::RENDER_WORLD)
        .with_inserted_attribute(Mesh::ATTRIBUTE_POSITION, positions)
        .with_inserted_indices(Indices::U32(indices))
}

/// An empty particle texture for `capacity` particles.
fn particle_texture(capacity: usize) -> Image {
    let rows = capacity.div_ceil(ROW) as u32;
    let size = Extent3d { width: ROW as u32, height: rows, depth_or_array_layers: 1 };
    Image::new_fill(size, TextureDimension::D2, &[0; 16], TextureFormat::Rgba32Float, RenderAssetUsages::default())
}

fn setup(
    mut commands: Commands,
    mut meshes: ResMut<Assets<Mesh>>,
    mut images: ResMut<Assets<Image>>,
    mut materials: ResMut<Assets<ParticleMaterial>>,
) {
    let capacity = INITIAL_CAPACITY;
    let texture = images.add(particle_texture(capacity));
    let material = materials.add(ParticleMaterial { radius: Vec4::ZERO, particles: texture.clone() });
    let entity = commands
        .spawn((
            Name::new("particle dots"),
            Mesh2d(meshes.add(quad_mesh(capacity))),
            MeshMaterial2d(material.clone()),
            NoFrustumCulling,
            Transform::from_xyz(0.0, 0.0, 0.5),
            Visibility::Hidden,
        ))
        .id();
    commands.insert_resource(DotsView { capacity, texture, material, entity });
}

/// The debug scalar of one particle in 0..1.
fn debug_scalar(mode: ViewMode, speed: f32, density: f32, pressure: f32, rest: f32, pressure_scale: f32) -> f32 {
    let t = match mode {
        ViewMode::Water | ViewMode::Speed => speed / 4.0,
        ViewMode::Density => 0.5 + 10.0 * (density / rest - 1.0),
        ViewMode::Pressure => pressure / pressure_scale,
    };
    if t.is_finite() { t.clamp(0.0, 1.0) } else { 0.0 }
}

/// Writes the particles into the dots' texture (growing it when needed) and their radius into
/// the material.
#[allow(clippy::too_many_arguments)]
fn upload_dots(
    particles: Res<Particles>,
    config: Res<FluidConfig>,
    domain: Res<FluidDomain>,
    look: Res<WaterLook>,
    mode: Res<ViewMode>,
    mut view: ResMut<DotsView>,
    mut images: ResMut<Assets<Image>>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<ParticleMaterial>>,
    mut dots: Query<&mut Mesh2d>,
) {
    let n = particles.len();
    let view = &mut *view;
    if n > view.capacity {
        view.capacity = n.next_power_of_two();
        if let Ok(mut m) = dots.get_mut(view.entity) {
            m.0 = meshes.add(quad_mesh(view.capacity));
        }
        images.remove(&view.texture);
        view.texture = images.add(particle_texture(view.capacity));
    }
    let rest = config.rest_density.max(1e-3);
    let pressure_scale = (rest * config.gravity.length() * domain.size().y).max(1.0);
    // Written straight into the asset's bytes, reusing their allocation frame after frame.
    if let Some(mut b) = images.get_mut(&view.texture) {
        let bytes = b.data.get_or_insert_default();
        bytes.clear();
        bytes.reserve(view.capacity * 16);
        for i in 0..view.capacity {
            let v = if i < n {
                let speed = particles.vel[i].length();
                let s = debug_scalar(*mode, speed, particles.density[i], particles.pressure[i], rest, pressure_scale);
                [particles.pos[i].x, particles.pos[i].y, speed, s]
            } else {
                [PARKED, PARKED, 0.0, 0.0]
            };
            for x in v {
                bytes.extend_from_slice(&x.to_le_bytes());
            }
        }
    }
    let radius = Vec4::new(look.dot_radius.clamp(0.2, 2.0) * config.spacing.max(1e-4), 0.0, 0.0, 0.0);
    let stale = materials.get(&view.material).is_some_and(|m| m.particles != view.texture || m.radius != radius);
    if stale && let Some(mut m) = materials.get_mut(&view.material) {
        m.radius = radius;
        m.particles = view.texture.clone();
    }
}

/// Shows the dots in every view but the water.
fn show_dots(mode: Res<ViewMode>, view: Res<DotsView>, mut visibility: Query<&mut Visibility>) {
    if mode.is_changed()
        && let Ok(mut v) = visibility.get_mut(view.entity)
    {
        *v = shown(*mode != ViewMode::Water);
    }
}
