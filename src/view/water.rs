//! The water view. Every particle is splatted additively into a half-resolution field on the
//! CPU ([`WaterField`]) and uploaded as an `Rg8Unorm` image (red the density field, green the
//! same weighted by speed, for foam); the main camera then thresholds that field in a composite
//! under the wall sprites (`assets/shaders/water.wgsl`), drawn only in the window tiles some
//! particle's splat reaches: under software Vulkan every composite fragment costs a texture
//! sample, and most of a maze holds no water.

use super::splat::{FIELD_RANGE, Splat, WaterField};
use super::{MainCamera, ViewMode, ViewSystems, WaterLook, shown};
use crate::plugins::fluid_plugin::{FluidConfig, Particles};
use bevy::asset::{RenderAssetUsages, load_internal_asset, uuid_handle};
use bevy::camera::ScalingMode;
use bevy::camera::visibility::NoFrustumCulling;
use bevy::mesh::{Indices, PrimitiveTopology};
use bevy::prelude::*;
use bevy::render::render_resource::{AsBindGroup, Extent3d, ShaderType, TextureDimension, TextureFormat};
use bevy::shader::ShaderRef;
use bevy::sprite_render::{AlphaMode2d, Material2d, Material2dPlugin};
use bevy::window::PrimaryWindow;

const WATER_SHADER: Handle<Shader> = uuid_handle!("0c1e9a77-2b7d-4c55-8e0f-6a4d3b2c1e22");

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

/// Field texels per logical window pixel along each axis.
const FIELD_SCALE: f32 = 0.5;

fn field_image(size: UVec2) -> Image {
    let size = Extent3d { width: size.x, height: size.y, depth_or_array_layers: 1 };
    Image::new_fill(size, TextureDimension::D2, &[0, 0], TextureFormat::Rg8Unorm, RenderAssetUsages::default())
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

/// The composite's handles, and the field it uploads.
#[derive(Resource, Debug)]
struct WaterView {
    material: Handle<WaterMaterial>,
    /// The splatted field and the image it is uploaded to.
    field: WaterField,
    field_image: Handle<Image>,
    entity: Entity,
    /// The composite's tile mesh and the tiles it covers (row-major from the top left).
    mesh: Handle<Mesh>,
    covered: Vec<bool>,
}

/// The water view.
pub(super) fn plugin(app: &mut App) {
    load_internal_asset!(app, WATER_SHADER, "../../assets/shaders/water.wgsl", Shader::from_wgsl);
    app.add_plugins(Material2dPlugin::<WaterMaterial>::default()).add_systems(Startup, setup).add_systems(
        Update,
        (resize_field, draw_water.run_if(resource_equals(ViewMode::Water)), show_water)
            .chain()
            .in_set(ViewSystems::Draw),
    );
}

fn setup(
    mut commands: Commands,
    mut meshes: ResMut<Assets<Mesh>>,
    mut images: ResMut<Assets<Image>>,
    mut materials: ResMut<Assets<WaterMaterial>>,
    look: Res<WaterLook>,
) {
    // `resize_field` sizes the field to the window on the first frame.
    let field = WaterField::new(UVec2::ONE);
    let field_image = images.add(field_image(field.size()));
    let material = materials.add(WaterMaterial { params: water_params(&look), field: field_image.clone() });
    let mesh = meshes.add(tile_mesh(&[], UVec2::ONE));
    let entity = commands
        .spawn((
            Name::new("water surface"),
            Mesh2d(mesh.clone()),
            MeshMaterial2d(material.clone()),
            NoFrustumCulling,
            Transform::from_xyz(0.0, 0.0, 0.5),
        ))
        .id();
    commands.insert_resource(WaterView { material, field, field_image, entity, mesh, covered: Vec::new() });
}

/// Shows the composite in the water view only.
fn show_water(mode: Res<ViewMode>, view: Res<WaterView>, mut visibility: Query<&mut Visibility>) {
    if mode.is_changed()
        && let Ok(mut v) = visibility.get_mut(view.entity)
    {
        *v = shown(*mode == ViewMode::Water);
    }
}

/// Keeps the field at half the window's resolution; a new image is made when the window resizes.
fn resize_field(
    window: Single<&Window, With<PrimaryWindow>>,
    mut view: ResMut<WaterView>,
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
    if let Some(mut m) = water_materials.get_mut(&view.material) {
        m.field = view.field_image.clone();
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
    mut view: ResMut<WaterView>,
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
    if water_materials.get(&view.material).is_some_and(|m| m.params != water)
        && let Some(mut m) = water_materials.get_mut(&view.material)
    {
        m.params = water;
    }
    let tiles = (win / TILE_PX).ceil().as_uvec2().max(UVec2::ONE);
    let pad = 2.0 / FIELD_SCALE * size.x / win.x;
    let covered = covered_tiles(&particles.pos, radius + pad, rect, tiles);
    if covered != view.covered {
        if let Some(mut mesh) = meshes.get_mut(&view.mesh) {
            *mesh = tile_mesh(&covered, tiles);
        }
        view.covered = covered;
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
