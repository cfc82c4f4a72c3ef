//! Materials and the pair blending rules that rule out unwanted blending (paper, section 3.5).

use serde::{Deserialize, Serialize};

/// When two objects whose surfaces touch may fuse into one blended object.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Blend {
    /// Fuse on contact (water with water).
    Always,
    /// Never fuse: contact through the contraction field only, forever (oil with water).
    Never,
    /// "Compression before blending" (paper, section 2.4): fuse only once the contraction
    /// `-c` at a contact seed exceeds `threshold` (modelling clay).
    UnderPressure(f64),
}

impl Blend {
    /// The compression `-c` a contact seed must exceed for the pair to fuse, or `None`.
    pub fn fusion_threshold(self) -> Option<f64> {
        match self {
            Blend::Always => Some(0.0),
            Blend::Never => None,
            Blend::UnderPressure(t) => Some(t),
        }
    }
}

/// Cohesion inside one object: a bounded pair force between its primitives, in the spirit of
/// Desbrun & Gascuel 1995, so a blended object holds together, squashes, and tears apart.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Cohesion {
    /// Spring stiffness `k` (force per unit length) about the rest distance.
    pub stiffness: f64,
    /// Largest attractive force: a pull stronger than this tears the object apart.
    pub max_force: f64,
    /// Rest distance as a fraction of the sum of the two visible radii.
    pub rest: f64,
    /// Distance, as a fraction of the sum of the visible radii, beyond which there is no pull.
    pub cutoff: f64,
    /// Damping of the relative velocity along the pair axis (force per unit speed).
    pub damping: f64,
}

impl Default for Cohesion {
    fn default() -> Self {
        Cohesion { stiffness: 150.0, max_force: 700.0, rest: 0.75, cutoff: 1.3, damping: 3.0 }
    }
}

/// A material as a scene file lists it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Material {
    pub name: String,
    /// Display colour (sRGB, 0..1). The simulation does not read it.
    #[serde(default = "default_color")]
    pub color: (f32, f32, f32),
    /// Mass per unit visible area, relative to the default blob (mass 1 for visible radius 40).
    #[serde(default = "one")]
    pub density: f64,
    /// How two objects of this material blend (default `Always`).
    #[serde(default = "always")]
    pub blend_self: Blend,
    #[serde(default)]
    pub cohesion: Cohesion,
}

fn default_color() -> (f32, f32, f32) {
    (0.25, 0.55, 0.9)
}
fn one() -> f64 {
    1.0
}
fn always() -> Blend {
    Blend::Always
}

impl Material {
    /// The material a scene gets when it lists none: blendable water.
    pub fn default_water() -> Material {
        Material {
            name: "water".into(),
            color: default_color(),
            density: 1.0,
            blend_self: Blend::Always,
            cohesion: Cohesion::default(),
        }
    }
}

/// A rule for a pair of different materials; pairs with no rule never blend.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PairRule {
    pub a: String,
    pub b: String,
    pub blend: Blend,
}

/// The resolved blending table, indexed by material index.
#[derive(Clone, Debug)]
pub struct BlendTable {
    n: usize,
    rules: Vec<Blend>,
}

impl BlendTable {
    /// Builds the symmetric table: the diagonal from each material's `blend_self`, the listed
    /// pairs from `pairs` (material indices), every other pair `Never`.
    pub fn new(materials: &[Material], pairs: &[(usize, usize, Blend)]) -> BlendTable {
        let n = materials.len();
        let mut rules = vec![Blend::Never; n * n];
        for (i, m) in materials.iter().enumerate() {
            rules[i * n + i] = m.blend_self;
        }
        for &(a, b, r) in pairs {
            rules[a * n + b] = r;
            rules[b * n + a] = r;
        }
        BlendTable { n, rules }
    }

    #[inline]
    pub fn rule(&self, a: u16, b: u16) -> Blend {
        self.rules[a as usize * self.n + b as usize]
    }

    /// True when some pair of materials may fuse: otherwise the step skips fusion checks.
    pub fn any_fusion(&self) -> bool {
        self.rules.iter().any(|r| r.fusion_threshold().is_some())
    }
}
