// The debug view: one opaque dot per particle, positioned from a storage buffer and coloured by
// a per-particle scalar.
#import bevy_sprite::mesh2d_functions as mesh_functions

// Dot radius in world metres.
@group(#{MATERIAL_BIND_GROUP}) @binding(0) var<uniform> radius: f32;
// Per particle: x, y (m), speed (m/s), debug scalar in 0..1.
@group(#{MATERIAL_BIND_GROUP}) @binding(1) var<storage, read> particles: array<vec4<f32>>;

struct Vertex {
    // xy: the quad corner in -1..1, z: the particle index.
    @location(0) position: vec3<f32>,
}

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) corner: vec2<f32>,
    @location(1) scalar: f32,
}

@vertex
fn vertex(v: Vertex) -> VertexOut {
    let p = particles[u32(v.position.z)];
    var out: VertexOut;
    let world = vec4<f32>(p.xy + v.position.xy * radius, 0.0, 1.0);
    out.clip = mesh_functions::mesh2d_position_world_to_clip(world);
    out.corner = v.position.xy;
    out.scalar = p.w;
    return out;
}

// A perceptual blue-to-yellow ramp.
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
    if dot(in.corner, in.corner) >= 1.0 {
        discard;
    }
    return vec4<f32>(ramp(in.scalar), 1.0);
}
