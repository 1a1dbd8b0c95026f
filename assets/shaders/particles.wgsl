// The debug view: one opaque dot per particle, positioned from a float texture and coloured by
// a per-particle scalar.
#import bevy_sprite::mesh2d_functions as mesh_functions

// x: the dot radius in world metres (a vec4: WebGL2 binds uniforms in 16-byte units).
@group(#{MATERIAL_BIND_GROUP}) @binding(0) var<uniform> radius: vec4<f32>;
// Per particle one texel, row after row: x, y (m), speed (m/s), debug scalar in 0..1.
@group(#{MATERIAL_BIND_GROUP}) @binding(1) var particles: texture_2d<f32>;

// Texels per row: `ROW` in src/view/dots.rs.
const ROW: u32 = 1024u;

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
    let i = u32(v.position.z);
    let p = textureLoad(particles, vec2<i32>(i32(i % ROW), i32(i / ROW)), 0);
    var out: VertexOut;
    let world = vec4<f32>(p.xy + v.position.xy * radius.x, 0.0, 1.0);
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
