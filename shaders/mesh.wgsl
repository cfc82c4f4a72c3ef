// Coloured triangles in world coordinates (objects, outlines, obstacles, overlays).
// Vertex colours arrive already encoded for the target (linear light for an sRGB target).

struct Globals {
    scale: vec2<f32>,   // world -> clip: ndc = world * scale + offset
    offset: vec2<f32>,
    world: vec2<f32>,   // box size (W, H)
    count: u32,         // primitives in the heat map's storage buffer
    linear_out: u32,    // 1: the target is sRGB, write linear colours
    px_per_unit: f32,   // pixels per world unit
    pad0: f32,
    pad1: vec2<f32>,
};

@group(0) @binding(0) var<uniform> globals: Globals;

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) color: vec4<f32>,
};

@vertex
fn vs_main(@location(0) pos: vec2<f32>, @location(1) color: vec4<f32>) -> VertexOut {
    var out: VertexOut;
    out.clip = vec4<f32>(pos * globals.scale + globals.offset, 0.0, 1.0);
    out.color = color;
    return out;
}

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    return in.color;
}
