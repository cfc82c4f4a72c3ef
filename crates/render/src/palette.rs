//! Colours: each object is drawn in its material's colour with a shade that depends only on
//! the object's id, so an object keeps its colour from frame to frame.

/// Linear-light-agnostic sRGB colour in 0..1.
pub type Rgb = [f32; 3];

/// The fill colour of object `id` made of a material of colour `base`: the base colour
/// lightened or darkened by up to 18% by a hash of the id (stable across frames and runs).
pub fn object_shade(base: (f32, f32, f32), id: u32) -> Rgb {
    let mut h = id.wrapping_mul(0x9E37_79B9);
    h ^= h >> 15;
    h = h.wrapping_mul(0x85EB_CA6B);
    h ^= h >> 13;
    let t = (h & 0xffff) as f32 / 65535.0; // 0..1
    let k = 0.82 + 0.36 * t;
    [(base.0 * k).clamp(0.0, 1.0), (base.1 * k).clamp(0.0, 1.0), (base.2 * k).clamp(0.0, 1.0)]
}

/// Inside the box: the paper white the objects are drawn on.
pub const BACKGROUND: Rgb = [0.965, 0.961, 0.945];
/// Outside the box: the bars that letterbox the world into a target of another aspect.
pub const LETTERBOX: Rgb = [0.16, 0.17, 0.19];
/// Box walls and funnel segments.
pub const OBSTACLE: Rgb = [0.30, 0.31, 0.34];
/// Overlay: a valid seed (drawn on the surface).
pub const SEED_VALID: Rgb = [0.05, 0.35, 0.10];
/// Overlay: an invalid seed (another primitive of its object dominates there, eq. [3]).
pub const SEED_INVALID: Rgb = [0.85, 0.12, 0.12];
/// Overlay: a squashed seed (under a contraction field or clamped by an obstacle, `c < 0`).
pub const SEED_SQUASHED: Rgb = [0.98, 0.55, 0.0];
/// Overlay: seed axes.
pub const AXIS: Rgb = [0.35, 0.35, 0.40];
/// Overlay: bulge primitives.
pub const BULGE: Rgb = [0.75, 0.10, 0.65];
/// Overlay: influence-graph edges.
pub const GRAPH_EDGE: Rgb = [0.10, 0.10, 0.10];

/// The outline colour drawn around an object of fill colour `fill`: the same hue, darker.
pub fn outline_of(fill: Rgb) -> Rgb {
    fill.map(|c| c * 0.45)
}

/// One sRGB-encoded channel (0..1) in linear light, as a `*Srgb` texture format stores it
/// after decoding (the exact IEC 61966-2-1 curve).
pub fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shades_are_stable_and_distinct() {
        let base = (0.5, 0.5, 0.5);
        assert_eq!(object_shade(base, 7), object_shade(base, 7));
        assert_ne!(object_shade(base, 7), object_shade(base, 8));
        for id in 0..1000 {
            let c = object_shade(base, id);
            assert!(c.iter().all(|&x| (0.41..=0.59).contains(&x)), "{c:?}");
        }
    }

    #[test]
    fn srgb_decoding_pins_its_ends() {
        assert_eq!(srgb_to_linear(0.0), 0.0);
        assert!((srgb_to_linear(1.0) - 1.0).abs() < 1e-6);
        assert!((srgb_to_linear(0.5) - 0.214).abs() < 1e-3);
    }
}
