// Field heat map: per pixel of the box, F(P) = sum_i s_i f(|P - x_i|^2 / R_i^2) with the
// Wyvill kernel f(q) = 1 - 22/9 q + 17/9 q^2 - 4/9 q^3 for q < 1 (the paper's eq. [2]),
// coloured by value, with the iso contour F = 0.5 and faint contours every 0.25. Contours are
// drawn about one pixel wide from the analytic gradient (|F - level| / |grad F| is the distance
// to the contour), not from screen-space derivatives, which software rasterisers get wrong
// along triangle edges.

struct Globals {
    scale: vec2<f32>,
    offset: vec2<f32>,
    world: vec2<f32>,
    count: u32,
    linear_out: u32,
    px_per_unit: f32,   // pixels per world unit
    pad0: f32,
    pad1: vec2<f32>,
};

// One primitive: centre (x, y), radius of influence R, strength s.
struct Primitive {
    pos: vec2<f32>,
    radius: f32,
    strength: f32,
};

@group(0) @binding(0) var<uniform> globals: Globals;
@group(1) @binding(0) var<storage, read> primitives: array<Primitive>;

const ISO: f32 = 0.5;

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec2<f32>,
};

// One triangle covering the box [0, W] x [0, H]; fragments outside the box are discarded.
@vertex
fn vs_main(@builtin(vertex_index) i: u32) -> VertexOut {
    var corners = array<vec2<f32>, 3>(vec2<f32>(0.0, 0.0), vec2<f32>(2.0, 0.0), vec2<f32>(0.0, 2.0));
    let w = corners[i] * globals.world;
    var out: VertexOut;
    out.clip = vec4<f32>(w * globals.scale + globals.offset, 0.0, 1.0);
    out.world = w;
    return out;
}

// The field and its gradient at p: (F, dF/dx, dF/dy), with
// grad F = sum_i s_i f'(q) 2 (p - x_i) / R_i^2 and f'(q) = -22/9 + 34/9 q - 4/3 q^2.
fn field(p: vec2<f32>) -> vec3<f32> {
    var acc = vec3<f32>(0.0);
    for (var i = 0u; i < globals.count; i++) {
        let pr = primitives[i];
        let d = p - pr.pos;
        let inv_r2 = 1.0 / (pr.radius * pr.radius);
        let q = dot(d, d) * inv_r2;
        if q < 1.0 {
            let f = 1.0 + q * (-22.0 / 9.0 + q * (17.0 / 9.0 - q * (4.0 / 9.0)));
            let df = -22.0 / 9.0 + q * (34.0 / 9.0 - q * (4.0 / 3.0));
            acc += pr.strength * vec3<f32>(f, d * (df * 2.0 * inv_r2));
        }
    }
    return acc;
}

// sRGB colour ramp from the background (F = 0) through warm tones to deep purple (F >= 2).
fn ramp(f: f32) -> vec3<f32> {
    let c0 = vec3<f32>(0.965, 0.961, 0.945);
    let c1 = vec3<f32>(0.99, 0.86, 0.55);
    let c2 = vec3<f32>(0.95, 0.52, 0.24);
    let c3 = vec3<f32>(0.74, 0.20, 0.32);
    let c4 = vec3<f32>(0.33, 0.06, 0.36);
    if f < 0.25 {
        return mix(c0, c1, f / 0.25);
    } else if f < 0.5 {
        return mix(c1, c2, (f - 0.25) / 0.25);
    } else if f < 1.0 {
        return mix(c2, c3, (f - 0.5) / 0.5);
    }
    return mix(c3, c4, clamp((f - 1.0) / 1.0, 0.0, 1.0));
}

fn srgb_to_linear(c: vec3<f32>) -> vec3<f32> {
    let lo = c / 12.92;
    let hi = pow((c + 0.055) / 1.055, vec3<f32>(2.4));
    return select(hi, lo, c <= vec3<f32>(0.04045));
}

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    let fg = field(in.world);
    let f = fg.x;
    // Field change across one pixel.
    let per_px = max(length(fg.yz) / globals.px_per_unit, 1e-6);
    // Distance to the nearest contour F = 0.25 k (k >= 1) and to the iso contour, in pixels.
    let k = round(f / 0.25);
    let band = select(abs(f - k * 0.25) / per_px, 1e9, k < 1.0);
    let iso = abs(f - ISO) / per_px;
    var c = ramp(f);
    c = mix(c * 0.8, c, smoothstep(0.0, 1.0, band));
    c = mix(vec3<f32>(0.1, 0.1, 0.12), c, smoothstep(0.5, 1.5, iso));
    if any(in.world > globals.world) {
        discard;
    }
    if globals.linear_out != 0u {
        c = srgb_to_linear(c);
    }
    return vec4<f32>(c, 1.0);
}
