//! Scenes: what a world starts from, as RON files (assets/scenes) or built in code.
//!
//! A scene lists only what it needs; every omitted field takes the default documented on it,
//! and the step does no work for a feature a scene does not use (no obstacles: no clamping;
//! no pair that may fuse: no fusion checks; zero gravity: no gravity pass).

use serde::{Deserialize, Serialize};

use crate::material::{Material, PairRule};
use crate::obstacle::ObstacleSpec;

/// Most primitives a scene may hold (body primitives; bulges come on top of these).
pub const MAX_PRIMITIVES: usize = 20_000;
/// Seeds per primitive, allowed range.
pub const SEEDS_RANGE: std::ops::RangeInclusive<u32> = 8..=720;
/// Frame time step, allowed range in seconds.
pub const DT_RANGE: std::ops::RangeInclusive<f64> = 1e-4..=0.1;
/// Radius of influence, allowed range.
pub const RADIUS_RANGE: std::ops::RangeInclusive<f64> = 2.0..=2000.0;
/// Box side, allowed range.
pub const SIZE_RANGE: std::ops::RangeInclusive<f64> = 50.0..=100_000.0;

/// A whole scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Name shown in the app and in reports (default: empty).
    #[serde(default)]
    pub name: String,
    #[serde(default)]
    pub description: String,
    /// Size of the box `[0, w] x [0, h]` (default 700 x 700, the paper's). Primitive centres
    /// must start inside it; a centre that leaves it has escaped.
    #[serde(default = "default_size")]
    pub size: (f64, f64),
    /// Static colliders (default: none). `Box` puts walls on the box's four sides.
    #[serde(default)]
    pub obstacles: Vec<ObstacleSpec>,
    /// Gravity in units/s^2 (default (0, -500): y is up).
    #[serde(default = "default_gravity")]
    pub gravity: (f64, f64),
    /// Simulated time of one step (one frame), default 1/60 s.
    #[serde(default = "default_dt")]
    pub dt: f64,
    /// Substeps per step; `None` (default) chooses them from the stability bound each step.
    #[serde(default)]
    pub substeps: Option<u32>,
    /// Seeds per body primitive (default 60, allowed 8..=720).
    #[serde(default = "default_seeds")]
    pub seeds: u32,
    /// Materials (default: one blendable "water").
    #[serde(default)]
    pub materials: Vec<Material>,
    /// Blending rules for pairs of different materials (default: they never blend).
    #[serde(default)]
    pub rules: Vec<PairRule>,
    #[serde(default)]
    pub contact: ContactParams,
    #[serde(default)]
    pub solver: SolverParams,
    #[serde(default)]
    pub volume: VolumeParams,
    pub primitives: Vec<PrimitiveSpec>,
}

/// One body primitive as a scene lists it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PrimitiveSpec {
    /// Centre.
    pub pos: (f64, f64),
    /// Initial velocity (default at rest).
    #[serde(default)]
    pub vel: (f64, f64),
    /// Radius of influence `R` (default 80: a lone blob's surface at radius 40).
    #[serde(default = "default_radius")]
    pub radius: f64,
    /// Material name (default: the scene's first material).
    #[serde(default)]
    pub material: Option<String>,
}

/// Contact through the contraction field (paper eqs. [4]-[6]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ContactParams {
    /// `k_c` in the reaction `R = k_c (-c) (1 - damping v_n) N w` of each squashed seed.
    pub stiffness: f64,
    /// Hunt-Crossley damping `lambda` (s/unit): the reaction grows while surfaces approach and
    /// falls while they separate, never pulling.
    pub damping: f64,
}

impl Default for ContactParams {
    fn default() -> Self {
        ContactParams { stiffness: 2000.0, damping: 0.004 }
    }
}

/// Numerical parameters of the step.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SolverParams {
    /// Root-finder tolerance on `|G - Iso|`.
    pub tolerance: f64,
    /// Largest `omega h` a substep may take (symplectic Euler is stable below 2).
    pub omega_h: f64,
    /// Largest distance a centre may travel in one substep relative to any primitive it can
    /// touch, as a fraction of its visible radius.
    pub cfl: f64,
    /// The same toward an obstacle, where the bound takes the smaller of this and `cfl` (the
    /// closing speed holds the obstacles' approach too). An obstacle does not give way, and a
    /// wall at an angle to a seed's axis compresses the seed by the approach over the cosine, so
    /// it takes the tighter fraction by default (session 18 took `cfl` from 0.25 to 0.5: a blob
    /// thrown into a funnel wall at 20,000 units/s then lost 10% of its area in one step, and
    /// bounced twice as high, with 0.5 here too; with 0.25 here it keeps 0.2%, as before).
    pub cfl_obstacle: f64,
    /// Most substeps in one step.
    pub max_substeps: u32,
    /// Root-finding method of seed migration (default `Safeguarded`).
    pub root: crate::root::Method,
    /// Within a step, a `Safeguarded` Newton step shorter than this fraction of the radius of
    /// influence is taken without evaluating its end (see `root::migrate_with`); 0 turns
    /// it off. `World::relax` always converges to `tolerance`.
    pub track: f64,
    /// In a substep, a seed whose last root was one of its own primitive's field and bulges
    /// alone, and that nothing else reaches, keeps it instead of migrating (see `migrate`);
    /// false migrates every seed every substep.
    pub keep_rigid_roots: bool,
    /// Experimental, off by default: between the step's first substep and its bulge update
    /// (the last), a primitive migrates its seeds again only when it may have come near
    /// something it can touch, and its contact pieces are carried by their first-order change
    /// meanwhile (see `World::surface_moving`, `contact`). About twice as fast in a pile at rest,
    /// but a stiff undamped contact gains energy from it (the report's stiffness sweep grows
    /// from `omega h` 0.74 a frame: the seeds that start touching between two migrations push
    /// only from the next), so every seed migrates in every substep unless this is set.
    pub reuse_surface: bool,
    /// The stiff forces (contact pieces, the contact core, cohesion) by one linearly implicit
    /// Euler step a substep (see `implicit`), so the substeps are the CFL bound's alone; false
    /// integrates them explicitly, with the stiffness and damping bounds.
    pub implicit: bool,
}

impl Default for SolverParams {
    fn default() -> Self {
        SolverParams { tolerance: 1e-10, omega_h: 0.7, cfl: 0.5, cfl_obstacle: 0.25, max_substeps: 64, root: crate::root::Method::Safeguarded, track: 0.005, keep_rigid_roots: true, reuse_surface: false, implicit: false }
    }
}

/// How lost area is put back (paper, sections 3.1-3.4).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum VolumeMode {
    /// No bulges: squashed objects lose area as the geometry says.
    #[default]
    Off,
    /// The paper's bulges, strength `alpha f(x) + d^beta` (eq. [8]).
    Paper,
    /// Bulge strengths set by feedback so each object's area tracks its rest area.
    Controlled,
}

impl VolumeMode {
    pub const ALL: [VolumeMode; 3] = [VolumeMode::Off, VolumeMode::Paper, VolumeMode::Controlled];

    pub fn name(self) -> &'static str {
        match self {
            VolumeMode::Off => "off",
            VolumeMode::Paper => "paper",
            VolumeMode::Controlled => "controlled",
        }
    }

    pub fn parse(s: &str) -> Option<VolumeMode> {
        VolumeMode::ALL.into_iter().find(|m| m.name() == s)
    }
}

/// Volume (area) preservation by bulge primitives.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VolumeParams {
    /// Mode at load (default `Off`); it can be switched at any step.
    pub mode: VolumeMode,
    /// `alpha` of eq. [8]: the strength a bulge needs to reach the surface at all.
    pub alpha: f64,
    /// `beta` of eq. [8]: the power of the loss metric `d`.
    pub beta: f64,
    /// Bulges sit on the seed axis at this fraction of the seed's distance (inside the surface).
    pub placement: f64,
    /// Bulge radius of influence as a fraction of its parent's.
    pub reach: f64,
    /// Seconds over which a mode switch fades bulges in or out.
    pub fade_time: f64,
    /// Most bulges one object may carry (the largest losses win).
    pub max_bulges_per_object: u32,
    /// `controlled`: relative area error below which no correction pass is run.
    pub tolerance: f64,
}

impl Default for VolumeParams {
    fn default() -> Self {
        VolumeParams {
            mode: VolumeMode::Off,
            alpha: 0.02,
            beta: 1.0,
            placement: 0.7,
            reach: 0.75,
            fade_time: 0.4,
            max_bulges_per_object: 32,
            tolerance: 0.002,
        }
    }
}

fn default_size() -> (f64, f64) {
    (700.0, 700.0)
}
fn default_gravity() -> (f64, f64) {
    (0.0, -500.0)
}
fn default_dt() -> f64 {
    1.0 / 60.0
}
fn default_seeds() -> u32 {
    60
}
fn default_radius() -> f64 {
    80.0
}

impl Default for Scene {
    fn default() -> Self {
        Scene {
            name: String::new(),
            description: String::new(),
            size: default_size(),
            obstacles: Vec::new(),
            gravity: default_gravity(),
            dt: default_dt(),
            substeps: None,
            seeds: default_seeds(),
            materials: Vec::new(),
            rules: Vec::new(),
            contact: ContactParams::default(),
            solver: SolverParams::default(),
            volume: VolumeParams::default(),
            primitives: Vec::new(),
        }
    }
}

impl Scene {
    /// The materials the scene's primitives are made of: those listed, or the default water when
    /// it lists none.
    pub fn resolved_materials(&self) -> Vec<Material> {
        if self.materials.is_empty() {
            vec![Material::default_water()]
        } else {
            self.materials.clone()
        }
    }
}

impl PrimitiveSpec {
    pub fn at(x: f64, y: f64) -> PrimitiveSpec {
        PrimitiveSpec { pos: (x, y), vel: (0.0, 0.0), radius: default_radius(), material: None }
    }
}
