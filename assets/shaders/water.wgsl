// The composite: thresholds the splatted field into water with a lighter surface band and foam
// where the water is fast.

struct WaterParams {
    deep: vec4<f32>,
    surface: vec4<f32>,
    foam: vec4<f32>,
    // Field value at the water's surface (the inside reads about 1).
    threshold: f32,
    // Width of the lighter surface band, in field units.
    band: f32,
    // Half-width of the anti-aliased rim, in field units.
    aa: f32,
    // Opacity of the water.
    opacity: f32,
    // Field value a texel's 1 stands for (the field is stored in 8 bits per channel).
    range: f32,
}

@group(#{MATERIAL_BIND_GROUP}) @binding(0) var<uniform> params: WaterParams;
@group(#{MATERIAL_BIND_GROUP}) @binding(1) var field_texture: texture_2d<f32>;
@group(#{MATERIAL_BIND_GROUP}) @binding(2) var field_sampler: sampler;

struct Vertex {
    // A 2 x 2 rectangle: its corners are the clip-space corners.
    @location(0) position: vec3<f32>,
    @location(2) uv: vec2<f32>,
}

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) uv: vec2<f32>,
}

@vertex
fn vertex(v: Vertex) -> VertexOut {
    var out: VertexOut;
    out.clip = vec4<f32>(v.position.xy, 0.0, 1.0);
    out.uv = v.uv;
    return out;
}

@fragment
fn fragment(in: VertexOut) -> @location(0) vec4<f32> {
    let s = textureSample(field_texture, field_sampler, in.uv).rg * params.range;
    let f = s.r;
    let t = params.threshold;
    let alpha = smoothstep(t - params.aa, t + params.aa, f);
    if alpha <= 0.0 {
        discard;
    }
    let depth = smoothstep(t, t + params.band, f);
    var rgb = mix(params.surface.rgb, params.deep.rgb, depth);
    let foam = clamp(s.g / max(f, 1e-4), 0.0, 1.0);
    rgb = mix(rgb, params.foam.rgb, foam * foam);
    return vec4<f32>(rgb, alpha * params.opacity);
}
