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
}
