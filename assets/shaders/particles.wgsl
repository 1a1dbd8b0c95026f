// One quad per particle, positioned from a storage buffer. With FIELD defined the quads are
// splatted additively into the water field (r: density, g: density x foam); without it they are
// drawn as opaque debug dots coloured by a per-particle scalar.
#import bevy_sprite::mesh2d_functions as mesh_functions

struct ParticleParams {
    // Quad radius in world metres.
    radius: f32,
    // Field weight per splat, so that the inside of the water reads about 1.
    weight: f32,
    // Speed (m/s) at which the water is all foam.
    foam_speed: f32,
    // Unused; keeps the struct 16 bytes.
    pad: f32,
}

@group(#{MATERIAL_BIND_GROUP}) @binding(0) var<uniform> params: ParticleParams;
// Per particle: x, y (m), speed (m/s), debug scalar in 0..1.
@group(#{MATERIAL_BIND_GROUP}) @binding(1) var<storage, read> particles: array<vec4<f32>>;

struct Vertex {
    // xy: the quad corner in -1..1, z: the particle index.
    @location(0) position: vec3<f32>,
}

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) corner: vec2<f32>,
    @location(1) data: vec2<f32>,
}

@vertex
fn vertex(v: Vertex) -> VertexOut {
    let p = particles[u32(v.position.z)];
    var out: VertexOut;
    let world = vec4<f32>(p.xy + v.position.xy * params.radius, 0.0, 1.0);
    out.clip = mesh_functions::mesh2d_position_world_to_clip(world);
    out.corner = v.position.xy;
    out.data = p.zw;
    return out;
}

// A perceptual blue-to-yellow ramp for the debug view.
fn ramp(t: f32) -> vec3<f32> {
    let x = clamp(t, 0.0, 1.0);
    let c0 = vec3<f32>(0.05, 0.10, 0.45);
    let c1 = vec3<f32>(0.05, 0.60, 0.75);
    let c2 = vec3<f32>(0.95, 0.85, 0.15);
    if x < 0.5 {
        return mix(c0, c1, x * 2.0);
    }
    return mix(c1, c2, x * 2.0 - 1.0);
}

@fragment
fn fragment(in: VertexOut) -> @location(0) vec4<f32> {
    let r2 = dot(in.corner, in.corner);
    if r2 >= 1.0 {
        discard;
    }
#ifdef FIELD
    // The poly6 profile: smooth at the rim, so neighbouring splats merge without seams.
    let w = 1.0 - r2;
    let k = w * w * w * params.weight;
    let foam = clamp(in.data.x / params.foam_speed, 0.0, 1.0);
    return vec4<f32>(k, k * foam, 0.0, 1.0);
#else
    return vec4<f32>(ramp(in.data.y), 1.0);
#endif
}
