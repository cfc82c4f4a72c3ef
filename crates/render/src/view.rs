//! What to draw and where: the overlay switches, the target size, and the letterbox that maps
//! the world's box into the target keeping its aspect.

use glam::DVec2;

/// Overlays drawn on top of (or, for the heat map, under) the objects. All off by default.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Overlays {
    /// Seeds as small squares: valid, invalid and squashed in distinct colours (see `palette`).
    pub seeds: bool,
    /// Seed axes: a line from each body primitive's centre to each of its seeds.
    pub axes: bool,
    /// Bulge primitives: a dot at the centre and a circle at half the radius of influence.
    pub bulges: bool,
    /// Influence-graph edges: a line between each invalid seed's primitive and the primitive
    /// that dominates it (eq. [3]), one line per pair.
    pub graph: bool,
    /// The field `sum_i s_i f(|P - x_i|^2 / R_i^2)` as a heat map, computed per pixel in WGSL.
    pub heat: bool,
}

impl Overlays {
    /// Names accepted by [`Overlays::parse`], in order.
    pub const NAMES: [&'static str; 5] = ["seeds", "axes", "bulges", "graph", "heat"];

    /// Parses a comma-separated list of overlay names (`"seeds,heat"`); `""` or `"none"` turn all
    /// off and `"all"` turns all on.
    pub fn parse(list: &str) -> Result<Overlays, String> {
        let mut o = Overlays::default();
        for name in list.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            match name {
                "none" => o = Overlays::default(),
                "all" => o = Overlays { seeds: true, axes: true, bulges: true, graph: true, heat: true },
                "seeds" => o.seeds = true,
                "axes" => o.axes = true,
                "bulges" => o.bulges = true,
                "graph" => o.graph = true,
                "heat" => o.heat = true,
                other => {
                    return Err(format!(
                        "unknown overlay `{other}` (expected a comma-separated list of {}, or all, none)",
                        Overlays::NAMES.join(", ")
                    ))
                }
            }
        }
        Ok(o)
    }
}

/// A rectangle of the target in pixels, origin at the top left, y down.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PxRect {
    pub x: f32,
    pub y: f32,
    pub w: f32,
    pub h: f32,
}

/// How to draw one frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct View {
    /// Size of the target texture in pixels (width, height).
    pub size_px: [u32; 2],
    /// The part of the target the world is letterboxed into; `None`: the whole target.
    pub area: Option<PxRect>,
    pub overlays: Overlays,
}

impl View {
    /// The whole target of `size_px`, no overlays.
    pub fn new(size_px: [u32; 2]) -> View {
        View { size_px, area: None, overlays: Overlays::default() }
    }

    /// The letterbox of a world of size `world` in this view.
    pub fn letterbox(&self, world: DVec2) -> Letterbox {
        let area = self.area.unwrap_or(PxRect { x: 0.0, y: 0.0, w: self.size_px[0] as f32, h: self.size_px[1] as f32 });
        Letterbox::fit(world, area)
    }
}

/// Pixels of margin kept around the box so that its walls, drawn outside it, stay visible.
pub const MARGIN_PX: f64 = 6.0;

/// The map from world coordinates (box `[0, W] x [0, H]`, y up) to target pixels (y down):
/// `px = offset + (x, H - y) * scale`, the largest uniform scale that fits the box and a margin
/// of [`MARGIN_PX`] into the area, centred.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Letterbox {
    /// Pixels per world unit.
    pub scale: f64,
    /// Pixel position of the box's top-left corner `(0, H)`.
    pub offset: DVec2,
    /// The world's box size `(W, H)`.
    pub world: DVec2,
}

impl Letterbox {
    /// Fits a world of size `world` into the pixel rectangle `area`.
    pub fn fit(world: DVec2, area: PxRect) -> Letterbox {
        let avail = DVec2::new(area.w as f64 - 2.0 * MARGIN_PX, area.h as f64 - 2.0 * MARGIN_PX).max(DVec2::ONE);
        let world = world.max(DVec2::splat(1e-9));
        let scale = (avail.x / world.x).min(avail.y / world.y);
        let used = world * scale;
        let offset = DVec2::new(area.x as f64, area.y as f64) + (DVec2::new(area.w as f64, area.h as f64) - used) * 0.5;
        Letterbox { scale, offset, world }
    }

    /// Target pixel position of world point `p`.
    pub fn to_px(&self, p: DVec2) -> DVec2 {
        self.offset + DVec2::new(p.x, self.world.y - p.y) * self.scale
    }

    /// World point at target pixel position `px`.
    pub fn to_world(&self, px: DVec2) -> DVec2 {
        let d = (px - self.offset) / self.scale;
        DVec2::new(d.x, self.world.y - d.y)
    }

    /// World length of `px` pixels.
    pub fn px(&self, px: f64) -> f64 {
        px / self.scale
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn letterbox_keeps_aspect_and_centres() {
        let v = View::new([1012, 712]);
        let lb = v.letterbox(DVec2::new(700.0, 700.0));
        assert!((lb.scale - 1.0).abs() < 1e-12);
        assert_eq!(lb.to_px(DVec2::new(0.0, 700.0)), DVec2::new(156.0, 6.0));
        assert_eq!(lb.to_px(DVec2::new(700.0, 0.0)), DVec2::new(856.0, 706.0));
        let p = DVec2::new(123.0, 456.0);
        assert!((lb.to_world(lb.to_px(p)) - p).length() < 1e-12);
    }

    #[test]
    fn overlay_lists_parse() {
        let o = Overlays::parse("seeds, heat").unwrap();
        assert!(o.seeds && o.heat && !o.axes && !o.bulges && !o.graph);
        assert_eq!(Overlays::parse("").unwrap(), Overlays::default());
        assert!(Overlays::parse("all").unwrap().graph);
        assert!(Overlays::parse("seeds,bogus").unwrap_err().contains("bogus"));
    }
}
