//! `RenderPlugin`: the water look, the debug particle view, crisp walls and a camera that keeps
//! the domain in view.
//!
//! Water is drawn in two steps (the shaders are under `assets/shaders/`):
//! 1. every particle is splatted additively into a half-resolution field on the CPU
//!    ([`splat::WaterField`]) and uploaded as an `Rg8Unorm` image: red is the density field,
//!    green the same weighted by speed (foam);
//! 2. the main camera thresholds that field in a composite under the wall sprites, drawn only
//!    in the window tiles some particle's splat reaches: under software Vulkan every composite
//!    fragment costs a texture sample, and most of a maze holds no water.
//!
//! The debug view draws the particles as dots coloured by speed, density or pressure: one mesh
//! entity whose quads read their positions from a storage buffer rewritten each frame, so there
//! is one draw call however many particles.

pub mod splat;

use crate::fluid::{FluidConfig, FluidDomain, Particles, Wall};
use bevy::asset::{RenderAssetUsages, load_internal_asset, uuid_handle};
use bevy::camera::ScalingMode;
use bevy::camera::visibility::NoFrustumCulling;
use bevy::mesh::{Indices, PrimitiveTopology};
use bevy::prelude::*;
use bevy::render::render_resource::{AsBindGroup, Extent3d, ShaderType, TextureDimension, TextureFormat};
use bevy::render::storage::ShaderBuffer;
use bevy::shader::ShaderRef;
use bevy::sprite_render::{AlphaMode2d, Material2d, Material2dPlugin};
use bevy::window::PrimaryWindow;
use splat::{FIELD_RANGE, Splat, WaterField};

/// World-units margin kept around the domain when fitting the camera (fraction of its size).
const MARGIN: f32 = 0.04;

/// Thinnest a wall is drawn (m), so zero-thickness walls stay visible.
const MIN_WALL_DRAW: f32 = 0.01;

/// Particles the first buffer holds; it doubles whenever the fluid outgrows it.
const INITIAL_CAPACITY: usize = 8192;

/// Where unused quads are parked (m): far outside any view, so they cost no fragments.
const PARKED: f32 = 1.0e7;

/// Colour of the walls (sRGB).
pub const WALL_COLOR: Color = Color::srgb(0.80, 0.75, 0.66);

/// Colour of the background (sRGB).
pub const BACKGROUND_COLOR: Color = Color::srgb(0.06, 0.07, 0.09);

const PARTICLE_SHADER: Handle<Shader> = uuid_handle!("5b3c3f0e-6d0c-4f3e-9a51-1f7a2b0c9d11");
const WATER_SHADER: Handle<Shader> = uuid_handle!("0c1e9a77-2b7d-4c55-8e0f-6a4d3b2c1e22");

/// What the particles look like.
#[derive(Resource, Reflect, Clone, Copy, Debug, Default, PartialEq, Eq)]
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

    /// A short name for the panel and the CLI.
    pub fn name(self) -> &'static str {
        match self {
            Self::Water => "water",
            Self::Speed => "speed",
            Self::Density => "density",
            Self::Pressure => "pressure",
        }
    }

    /// The mode called `name` (as [`Self::name`] gives it).
    pub fn parse(name: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|m| m.name() == name)
            .ok_or_else(|| format!("unknown view `{name}` (expected water, speed, density or pressure)"))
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

/// The camera that shows the world (and hosts the egui panel).
#[derive(Component, Debug)]
pub struct MainCamera;

/// The particle views' handles, and the water field they upload.
#[derive(Resource, Debug)]
struct ParticleView {
    capacity: usize,
    buffer: Handle<ShaderBuffer>,
    dot_material: Handle<ParticleMaterial>,
    water_material: Handle<WaterMaterial>,
    /// The splatted field and the image it is uploaded to.
    field: WaterField,
    field_image: Handle<Image>,
    dots_entity: Entity,
    surface_entity: Entity,
    /// The composite's tile mesh and the tiles it covers (row-major from the top left).
    surface_mesh: Handle<Mesh>,
    covered: Vec<bool>,
}

/// Draws particle quads from the storage buffer as debug dots.
#[derive(Asset, TypePath, AsBindGroup, Clone, Debug)]
struct ParticleMaterial {
    /// Dot radius (m).
    #[uniform(0)]
    radius: f32,
    #[storage(1, read_only)]
    particles: Handle<ShaderBuffer>,
}

impl Material2d for ParticleMaterial {
    fn vertex_shader() -> ShaderRef {
        PARTICLE_SHADER.into()
    }

    fn fragment_shader() -> ShaderRef {
        PARTICLE_SHADER.into()
    }
}

/// The uniform of [`WaterMaterial`].
#[derive(ShaderType, Clone, Copy, Debug, PartialEq)]
struct WaterParams {
    deep: LinearRgba,
    surface: LinearRgba,
    foam: LinearRgba,
    threshold: f32,
    band: f32,
    aa: f32,
    opacity: f32,
    range: f32,
}

/// Thresholds the field into water (full screen, under the walls).
#[derive(Asset, TypePath, AsBindGroup, Clone, Debug)]
struct WaterMaterial {
    #[uniform(0)]
    params: WaterParams,
    #[texture(1)]
    #[sampler(2)]
    field: Handle<Image>,
}

impl Material2d for WaterMaterial {
    fn vertex_shader() -> ShaderRef {
        WATER_SHADER.into()
    }

    fn fragment_shader() -> ShaderRef {
        WATER_SHADER.into()
    }

    fn alpha_mode(&self) -> AlphaMode2d {
        AlphaMode2d::Blend
    }
}

/// Camera, walls, water and the debug view.
pub struct RenderPlugin;

impl Plugin for RenderPlugin {
    fn build(&self, app: &mut App) {
        load_internal_asset!(app, PARTICLE_SHADER, "../assets/shaders/particles.wgsl", Shader::from_wgsl);
        load_internal_asset!(app, WATER_SHADER, "../assets/shaders/water.wgsl", Shader::from_wgsl);
        app.add_plugins((
            Material2dPlugin::<ParticleMaterial>::default(),
            Material2dPlugin::<WaterMaterial>::default(),
        ))
        .insert_resource(ClearColor(BACKGROUND_COLOR))
        .init_resource::<ViewMode>()
        .init_resource::<WaterLook>()
        .init_resource::<ViewInset>()
        .add_systems(Startup, setup)
        .add_systems(
            Update,
            (
                fit_camera,
                resize_field,
                draw_walls,
                upload_dots.run_if(not(resource_equals(ViewMode::Water))),
                draw_water.run_if(resource_equals(ViewMode::Water)),
                apply_view,
            )
                .chain(),
        );
    }
}

/// Field texels per logical window pixel along each axis.
const FIELD_SCALE: f32 = 0.5;

fn field_image(size: UVec2) -> Image {
    let size = Extent3d { width: size.x, height: size.y, depth_or_array_layers: 1 };
    Image::new_fill(size, TextureDimension::D2, &[0, 0], TextureFormat::Rg8Unorm, RenderAssetUsages::default())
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

fn water_params(look: &WaterLook) -> WaterParams {
    WaterParams {
        deep: Color::srgb(0.04, 0.22, 0.55).to_linear(),
        surface: Color::srgb(0.30, 0.62, 0.92).to_linear(),
        foam: Color::srgb(0.92, 0.97, 1.0).to_linear(),
        threshold: look.threshold.clamp(0.05, 0.95),
        band: 0.5,
        aa: 0.06,
        opacity: 0.94,
        range: FIELD_RANGE,
    }
}

fn setup(
    mut commands: Commands,
    mut meshes: ResMut<Assets<Mesh>>,
    mut images: ResMut<Assets<Image>>,
    mut buffers: ResMut<Assets<ShaderBuffer>>,
    mut particle_materials: ResMut<Assets<ParticleMaterial>>,
    mut water_materials: ResMut<Assets<WaterMaterial>>,
    look: Res<WaterLook>,
) {
    // `resize_field` sizes the field to the window on the first frame.
    let field = WaterField::new(UVec2::ONE);
    let field_image = images.add(field_image(field.size()));
    commands.spawn((Name::new("main camera"), Camera2d, MainCamera, Msaa::Off, bevy_egui::PrimaryEguiContext));
    let capacity = INITIAL_CAPACITY;
    let buffer = buffers.add(ShaderBuffer::new(&vec![0u8; capacity * 16], RenderAssetUsages::default()));
    let dot_material = particle_materials.add(ParticleMaterial { radius: 0.0, particles: buffer.clone() });
    let dots_entity = commands
        .spawn((
            Name::new("particle dots"),
            Mesh2d(meshes.add(quad_mesh(capacity))),
            MeshMaterial2d(dot_material.clone()),
            NoFrustumCulling,
            Transform::from_xyz(0.0, 0.0, 0.5),
            Visibility::Hidden,
        ))
        .id();
    let water_material = water_materials.add(WaterMaterial { params: water_params(&look), field: field_image.clone() });
    let surface_mesh = meshes.add(tile_mesh(&[], UVec2::ONE));
    let surface_entity = commands
        .spawn((
            Name::new("water surface"),
            Mesh2d(surface_mesh.clone()),
            MeshMaterial2d(water_material.clone()),
            NoFrustumCulling,
            Transform::from_xyz(0.0, 0.0, 0.5),
        ))
        .id();
    commands.insert_resource(ParticleView {
        capacity,
        buffer,
        dot_material,
        water_material,
        field,
        field_image,
        dots_entity,
        surface_entity,
        surface_mesh,
        covered: Vec::new(),
    });
}

/// Fits the domain into the window right of the panel; both cameras see the same world box.
fn fit_camera(
    domain: Res<FluidDomain>,
    inset: Res<ViewInset>,
    window: Single<&Window, With<PrimaryWindow>>,
    mut main: Single<&mut Transform, With<MainCamera>>,
    mut projections: Query<&mut Projection, With<Camera2d>>,
) {
    let win = Vec2::new(window.width(), window.height()).max(Vec2::ONE);
    let inset = inset.0.clamp(0.0, win.x * MAX_INSET_SHARE);
    let avail = Vec2::new(win.x - inset, win.y).max(Vec2::ONE);
    let r = domain.0;
    let size = (r.size() * (1.0 + 2.0 * MARGIN)).max(Vec2::splat(1e-3));
    let metres_per_px = (size / avail).max_element();
    let center = r.center() - Vec2::X * (0.5 * inset * metres_per_px);
    let target = center.extend(main.translation.z);
    if main.translation != target {
        main.translation = target;
    }
    let view = win * metres_per_px;
    for mut projection in &mut projections {
        // Read first, write only on a change: a write would re-trigger the camera update.
        let stale = matches!(&*projection, Projection::Orthographic(o)
            if !matches!(o.scaling_mode, ScalingMode::Fixed { width, height } if width == view.x && height == view.y));
        if stale && let Projection::Orthographic(ortho) = &mut *projection {
            ortho.scaling_mode = ScalingMode::Fixed { width: view.x, height: view.y };
        }
    }
}

/// Keeps the field at half the window's resolution; a new image is made when the window resizes.
fn resize_field(
    window: Single<&Window, With<PrimaryWindow>>,
    mut view: ResMut<ParticleView>,
    mut images: ResMut<Assets<Image>>,
    mut water_materials: ResMut<Assets<WaterMaterial>>,
) {
    let size = (Vec2::new(window.width(), window.height()) * FIELD_SCALE).max(Vec2::ONE).as_uvec2();
    if size == view.field.size() {
        return;
    }
    images.remove(&view.field_image);
    view.field = WaterField::new(size);
    view.field_image = images.add(field_image(size));
    if let Some(mut m) = water_materials.get_mut(&view.water_material) {
        m.field = view.field_image.clone();
    }
}

/// Gives every new or changed wall a sprite of its rectangle, drawn over the water.
fn draw_walls(mut commands: Commands, walls: Query<(Entity, &Wall), Changed<Wall>>) {
    for (e, wall) in &walls {
        let size = wall.0.size().max(Vec2::splat(MIN_WALL_DRAW));
        commands
            .entity(e)
            .insert((Sprite::from_color(WALL_COLOR, size), Transform::from_translation(wall.0.center().extend(1.0))));
    }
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

/// Writes the particles into the dots' storage buffer (growing it when needed) and their
/// radius into the material.
#[allow(clippy::too_many_arguments)]
fn upload_dots(
    particles: Res<Particles>,
    config: Res<FluidConfig>,
    domain: Res<FluidDomain>,
    look: Res<WaterLook>,
    mode: Res<ViewMode>,
    mut view: ResMut<ParticleView>,
    mut buffers: ResMut<Assets<ShaderBuffer>>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut particle_materials: ResMut<Assets<ParticleMaterial>>,
    mut dots: Query<&mut Mesh2d>,
) {
    let n = particles.len();
    let view = &mut *view;
    if n > view.capacity {
        view.capacity = n.next_power_of_two();
        if let Ok(mut m) = dots.get_mut(view.dots_entity) {
            m.0 = meshes.add(quad_mesh(view.capacity));
        }
        buffers.remove(&view.buffer);
        view.buffer = buffers.add(ShaderBuffer::new(&vec![0u8; view.capacity * 16], RenderAssetUsages::default()));
    }
    let rest = config.rest_density.max(1e-3);
    let pressure_scale = (rest * config.gravity.length() * domain.0.height()).max(1.0);
    // Written straight into the asset's bytes, reusing their allocation frame after frame.
    if let Some(mut b) = buffers.get_mut(&view.buffer) {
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
    let radius = look.dot_radius.clamp(0.2, 2.0) * config.spacing.max(1e-4);
    let stale =
        particle_materials.get(&view.dot_material).is_some_and(|m| m.particles != view.buffer || m.radius != radius);
    if stale && let Some(mut m) = particle_materials.get_mut(&view.dot_material) {
        m.radius = radius;
        m.particles = view.buffer.clone();
    }
}

/// The field splat's radius (m).
fn splat_radius(look: &WaterLook, config: &FluidConfig) -> f32 {
    look.radius.clamp(1.0, 4.0) * config.spacing.max(1e-4)
}

/// Window tile edge (logical px) of the composite's coverage.
const TILE_PX: f32 = 32.0;

/// Which tiles of a `tiles` grid over the view (`view`, in metres) a disc of `radius` around any
/// of `points` reaches, row-major from the top left as texture coordinates run.
fn covered_tiles(points: &[Vec2], radius: f32, view: Rect, tiles: UVec2) -> Vec<bool> {
    let (nx, ny) = (tiles.x.max(1) as usize, tiles.y.max(1) as usize);
    let mut covered = vec![false; nx * ny];
    let size = view.size().max(Vec2::splat(1e-6));
    // Tile coordinates of a point, as floats: x from the left edge, y down from the top.
    let to_tile = |p: Vec2| Vec2::new((p.x - view.min.x) / size.x * nx as f32, (view.max.y - p.y) / size.y * ny as f32);
    let (wide, tall) = (nx as f32, ny as f32);
    for &p in points {
        // The disc's box from its top-left corner `a` to its bottom-right `b`.
        let (a, b) = (to_tile(p + Vec2::new(-radius, radius)), to_tile(p + Vec2::new(radius, -radius)));
        // NaN fails every test, so a non-finite particle marks nothing.
        if !(b.x >= 0.0 && b.y >= 0.0 && a.x < wide && a.y < tall) {
            continue;
        }
        // `as usize` floors the non-negative values.
        let (x0, x1) = (a.x.max(0.0) as usize, (b.x as usize).min(nx - 1));
        let (y0, y1) = (a.y.max(0.0) as usize, (b.y as usize).min(ny - 1));
        for y in y0..=y1 {
            covered[y * nx + x0..=y * nx + x1].fill(true);
        }
    }
    covered
}

/// One clip-space quad per covered tile, with the field's texture coordinates; a single empty
/// quad when none is, so the mesh is never without vertices.
fn tile_mesh(covered: &[bool], tiles: UVec2) -> Mesh {
    let nx = tiles.x.max(1) as usize;
    let (mut positions, mut uvs, mut indices) = (Vec::new(), Vec::new(), Vec::new());
    let step = Vec2::ONE / tiles.max(UVec2::ONE).as_vec2();
    for (k, _) in covered.iter().enumerate().filter(|(_, c)| **c) {
        let uv0 = Vec2::new((k % nx) as f32, (k / nx) as f32) * step;
        let base = positions.len() as u32;
        for corner in [Vec2::ZERO, Vec2::X, Vec2::ONE, Vec2::Y] {
            let uv = uv0 + corner * step;
            positions.push([uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0, 0.0]);
            uvs.push([uv.x, uv.y]);
        }
        indices.extend([base, base + 1, base + 2, base, base + 2, base + 3]);
    }
    if positions.is_empty() {
        positions = vec![[0.0; 3]; 3];
        uvs = vec![[0.0; 2]; 3];
        indices = vec![0, 1, 2];
    }
    Mesh::new(PrimitiveTopology::TriangleList, RenderAssetUsages::default())
        .with_inserted_attribute(Mesh::ATTRIBUTE_POSITION, positions)
        .with_inserted_attribute(Mesh::ATTRIBUTE_UV_0, uvs)
        .with_inserted_indices(Indices::U32(indices))
}

/// Splats the particles into the field and uploads it, writes the look into the composite,
/// then rebuilds the composite's tiles where the splats reach, padded by two field texels for
/// the texture filter.
#[allow(clippy::too_many_arguments)]
fn draw_water(
    particles: Res<Particles>,
    config: Res<FluidConfig>,
    look: Res<WaterLook>,
    window: Single<&Window, With<PrimaryWindow>>,
    camera: Single<(&Transform, &Projection), With<MainCamera>>,
    mut view: ResMut<ParticleView>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut images: ResMut<Assets<Image>>,
    mut water_materials: ResMut<Assets<WaterMaterial>>,
) {
    let (transform, projection) = *camera;
    let Projection::Orthographic(ortho) = projection else { return };
    let ScalingMode::Fixed { width, height } = ortho.scaling_mode else { return };
    let win = Vec2::new(window.width(), window.height()).max(Vec2::ONE);
    let size = Vec2::new(width, height);
    let rect = Rect::from_center_size(transform.translation.truncate(), size);
    let radius = splat_radius(&look, &config);
    let splat = Splat::normalised(config.spacing.max(1e-4), radius, look.foam_speed.clamp(0.1, 50.0));
    let view = &mut *view;
    view.field.splat(rect, &particles.pos, &particles.vel, splat);
    if let Some(mut image) = images.get_mut(&view.field_image) {
        view.field.write_rg8(FIELD_RANGE, image.data.get_or_insert_default());
    }
    let water = water_params(&look);
    if water_materials.get(&view.water_material).is_some_and(|m| m.params != water)
        && let Some(mut m) = water_materials.get_mut(&view.water_material)
    {
        m.params = water;
    }
    let tiles = (win / TILE_PX).ceil().as_uvec2().max(UVec2::ONE);
    let pad = 2.0 / FIELD_SCALE * size.x / win.x;
    let covered = covered_tiles(&particles.pos, radius + pad, rect, tiles);
    if covered != view.covered {
        if let Some(mut mesh) = meshes.get_mut(&view.surface_mesh) {
            *mesh = tile_mesh(&covered, tiles);
        }
        view.covered = covered;
    }
}

/// Shows the water or the dots.
fn apply_view(mode: Res<ViewMode>, view: Res<ParticleView>, mut visibility: Query<&mut Visibility>) {
    if !mode.is_changed() {
        return;
    }
    let water = *mode == ViewMode::Water;
    let shown = |on: bool| if on { Visibility::Inherited } else { Visibility::Hidden };
    for (entity, on) in [(view.surface_entity, water), (view.dots_entity, !water)] {
        if let Ok(mut v) = visibility.get_mut(entity) {
            *v = shown(on);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The tile `(x, y)` of a `tiles` grid over `view`, in metres.
    fn tile_rect(view: Rect, tiles: UVec2, x: u32, y: u32) -> Rect {
        let step = view.size() / tiles.as_vec2();
        let min = Vec2::new(view.min.x + x as f32 * step.x, view.max.y - (y + 1) as f32 * step.y);
        Rect::from_corners(min, min + step)
    }

    #[test]
    fn tiles_cover_exactly_the_boxes_of_the_splats() {
        let view = Rect::new(-1.0, -0.5, 3.0, 2.5);
        let tiles = UVec2::new(13, 9);
        // A spread of points, some on and beyond the edges.
        let points: Vec<Vec2> =
            (0..60).map(|k| Vec2::new(-1.3 + 0.079 * k as f32, -0.7 + 0.057 * ((k * 7) % 60) as f32)).collect();
        let radius = 0.11;
        let covered = covered_tiles(&points, radius, view, tiles);
        for y in 0..tiles.y {
            for x in 0..tiles.x {
                let t = tile_rect(view, tiles, x, y);
                // Boxes that only touch a tile's edge may go either way (rounding); none do here.
                let reached = points.iter().any(|p| {
                    let b = Rect::from_center_half_size(*p, Vec2::splat(radius));
                    b.min.x < t.max.x && b.max.x > t.min.x && b.min.y < t.max.y && b.max.y > t.min.y
                });
                assert_eq!(covered[(y * tiles.x + x) as usize], reached, "tile ({x}, {y})");
            }
        }
        assert!(covered.iter().any(|c| *c) && !covered.iter().all(|c| *c));
    }

    #[test]
    fn points_outside_the_view_or_not_finite_cover_nothing() {
        let view = Rect::new(0.0, 0.0, 1.0, 1.0);
        let points = [Vec2::new(-5.0, 0.5), Vec2::new(0.5, 9.0), Vec2::NAN, Vec2::new(f32::INFINITY, 0.5)];
        assert!(covered_tiles(&points, 0.1, view, UVec2::new(4, 4)).iter().all(|c| !c));
        // A zero-sized grid is one tile; a zero-sized view holds nothing. Neither panics.
        assert_eq!(covered_tiles(&[Vec2::splat(0.5)], 0.1, view, UVec2::ZERO), [true]);
        assert_eq!(covered_tiles(&[Vec2::splat(0.5)], 0.1, Rect::new(0.0, 0.0, 0.0, 0.0), UVec2::ZERO), [false]);
    }

    #[test]
    fn the_tile_mesh_maps_tiles_to_clip_space_and_the_field() {
        let covered = [false, true, false, false, false, true];
        let mesh = tile_mesh(&covered, UVec2::new(3, 2));
        let Some(bevy::mesh::VertexAttributeValues::Float32x2(uvs)) = mesh.attribute(Mesh::ATTRIBUTE_UV_0) else {
            panic!("uvs")
        };
        assert_eq!(uvs.len(), 8);
        // Tile 1 is the top row's middle: u from 1/3 to 2/3, v from 0 to 1/2.
        assert_eq!(uvs[0], [1.0 / 3.0, 0.0]);
        assert_eq!(uvs[2], [2.0 / 3.0, 0.5]);
        let Some(bevy::mesh::VertexAttributeValues::Float32x3(pos)) = mesh.attribute(Mesh::ATTRIBUTE_POSITION) else {
            panic!("positions")
        };
        // The top of clip space is +1.
        assert_eq!(pos[0], [2.0 / 3.0 - 1.0, 1.0, 0.0]);
        assert_eq!(tile_mesh(&[false; 4], UVec2::new(2, 2)).count_vertices(), 3);
    }
}
