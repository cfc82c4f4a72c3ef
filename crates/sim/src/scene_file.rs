//! Reading and checking scene files: every error names its origin (file or embedded scene),
//! the field or the line and column, and what is allowed. Nothing is built from a scene that
//! fails a check.

use std::path::Path;

use crate::material::Blend;
use crate::obstacle::ObstacleSpec;
use crate::scene::{Scene, DT_RANGE, MAX_PRIMITIVES, RADIUS_RANGE, SEEDS_RANGE, SIZE_RANGE};

/// Why a scene could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error("{path}: cannot read the file: {source}")]
    Io { path: String, source: std::io::Error },
    #[error("{origin}:{line}:{col}: {msg}")]
    Parse { origin: String, line: usize, col: usize, msg: String },
    #[error("{origin}: {field}: {msg}")]
    Invalid { origin: String, field: String, msg: String },
    #[error("unknown scene '{name}': no such file, and no embedded scene of that name (embedded: {known})")]
    Unknown { name: String, known: String },
}

/// Parses a scene from RON text; `origin` names it in errors. The scene is also checked.
pub fn parse_scene(text: &str, origin: &str) -> Result<Scene, SceneError> {
    let scene: Scene = ron::Options::default()
        .with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
        .from_str(text)
        .map_err(|e| SceneError::Parse {
            origin: origin.to_string(),
            line: e.position.line,
            col: e.position.col,
            msg: e.code.to_string(),
        })?;
    validate(&scene, origin)?;
    Ok(scene)
}

/// Reads and parses a scene file.
pub fn load_scene_file(path: &Path) -> Result<Scene, SceneError> {
    let shown = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| SceneError::Io { path: shown.clone(), source })?;
    parse_scene(&text, &shown)
}

/// Writes a scene as RON text (what `parse_scene` reads back).
pub fn scene_to_ron(scene: &Scene) -> String {
    ron::ser::to_string_pretty(scene, ron::ser::PrettyConfig::default().struct_names(true))
        .expect("a scene always serialises")
}

/// Checks every range and reference of a parsed scene.
pub fn validate(scene: &Scene, origin: &str) -> Result<(), SceneError> {
    let bad = |field: String, msg: String| Err(SceneError::Invalid { origin: origin.to_string(), field, msg });
    let finite2 = |v: (f64, f64)| v.0.is_finite() && v.1.is_finite();

    let (w, h) = scene.size;
    if !(SIZE_RANGE.contains(&w) && SIZE_RANGE.contains(&h)) {
        return bad("size".into(), format!("({w}, {h}) is out of range: each side must be a finite number in {SIZE_RANGE:?}"));
    }
    if !finite2(scene.gravity) || scene.gravity.0.hypot(scene.gravity.1) > 1e6 {
        return bad("gravity".into(), format!("{:?} must be finite with magnitude at most 1e6", scene.gravity));
    }
    if !DT_RANGE.contains(&scene.dt) {
        return bad("dt".into(), format!("{} is out of range: allowed {DT_RANGE:?} seconds", scene.dt));
    }
    if let Some(n) = scene.substeps {
        if !(1..=1024).contains(&n) {
            return bad("substeps".into(), format!("{n} is out of range: allowed 1..=1024"));
        }
    }
    if !SEEDS_RANGE.contains(&scene.seeds) {
        return bad("seeds".into(), format!("{} is out of range: allowed {SEEDS_RANGE:?}", scene.seeds));
    }
    let c = scene.contact;
    if !(c.stiffness.is_finite() && c.stiffness > 0.0 && c.stiffness <= 1e9) {
        return bad("contact.stiffness".into(), format!("{} must be a finite number in (0, 1e9]", c.stiffness));
    }
    if !(c.damping.is_finite() && (0.0..=1.0).contains(&c.damping)) {
        return bad("contact.damping".into(), format!("{} must be a finite number in [0, 1]", c.damping));
    }
    let s = scene.solver;
    if !(s.tolerance.is_finite() && (1e-14..=1e-2).contains(&s.tolerance)) {
        return bad("solver.tolerance".into(), format!("{} must be in [1e-14, 1e-2]", s.tolerance));
    }
    if !(s.omega_h.is_finite() && s.omega_h > 0.0 && s.omega_h < 2.0) {
        return bad("solver.omega_h".into(), format!("{} must be in (0, 2): symplectic Euler is unstable at omega h >= 2", s.omega_h));
    }
    if !(s.cfl.is_finite() && s.cfl > 0.0 && s.cfl <= 1.0) {
        return bad("solver.cfl".into(), format!("{} must be in (0, 1]", s.cfl));
    }
    if !(s.cfl_obstacle.is_finite() && s.cfl_obstacle > 0.0 && s.cfl_obstacle <= 1.0) {
        return bad("solver.cfl_obstacle".into(), format!("{} must be in (0, 1]", s.cfl_obstacle));
    }
    if !(s.track.is_finite() && (0.0..=0.05).contains(&s.track)) {
        return bad("solver.track".into(), format!("{} must be in [0, 0.05] (a fraction of the radius of influence)", s.track));
    }
    if !(1..=1024).contains(&s.max_substeps) {
        return bad("solver.max_substeps".into(), format!("{} must be in 1..=1024", s.max_substeps));
    }
    let v = scene.volume;
    check_ranges(
        origin,
        |name| format!("volume.{name}"),
        &[
            ("alpha", v.alpha, 0.0, 10.0),
            ("beta", v.beta, 0.1, 4.0),
            ("placement", v.placement, 0.1, 0.95),
            ("reach", v.reach, 0.1, 2.0),
            ("fade_time", v.fade_time, 0.0, 10.0),
            ("tolerance", v.tolerance, 1e-5, 0.5),
        ],
    )?;
    if !(1..=1024).contains(&v.max_bulges_per_object) {
        return bad("volume.max_bulges_per_object".into(), format!("{} must be in 1..=1024", v.max_bulges_per_object));
    }
    for (k, o) in scene.obstacles.iter().enumerate() {
        let pts: Vec<(f64, f64)> = match o {
            ObstacleSpec::Box => vec![],
            ObstacleSpec::Funnel(f) => vec![(f.mouth.0, f.mouth_y), (f.mouth.1, f.mouth_y), (f.throat.0, f.throat_y), (f.throat.1, f.throat_y)],
            ObstacleSpec::Segment(a, b) => vec![*a, *b],
        };
        if pts.iter().any(|p| !finite2(*p)) {
            return bad(format!("obstacles[{k}]"), "every coordinate must be finite".into());
        }
        if let ObstacleSpec::Segment(a, b) = o {
            if a == b {
                return bad(format!("obstacles[{k}]"), "a segment needs two different end points".into());
            }
        }
    }
    if scene.obstacles.len() > 4096 {
        return bad("obstacles".into(), format!("{} obstacles: at most 4096", scene.obstacles.len()));
    }

    let mut names: Vec<&str> = Vec::new();
    for (k, m) in scene.materials.iter().enumerate() {
        let f = |x: &str| format!("materials[{k}] ({}).{x}", m.name);
        if m.name.is_empty() {
            return bad(format!("materials[{k}].name"), "must not be empty".into());
        }
        if names.contains(&m.name.as_str()) {
            return bad(format!("materials[{k}].name"), format!("'{}' is listed twice", m.name));
        }
        names.push(&m.name);
        if !(m.density.is_finite() && m.density > 0.0 && m.density <= 1e6) {
            return bad(f("density"), format!("{} must be a finite number in (0, 1e6]", m.density));
        }
        check_blend(m.blend_self).map_err(|msg| SceneError::Invalid { origin: origin.into(), field: f("blend_self"), msg })?;
        let co = m.cohesion;
        check_ranges(
            origin,
            |name| f(&format!("cohesion.{name}")),
            &[
                ("stiffness", co.stiffness, 0.0, 1e9),
                ("max_force", co.max_force, 0.0, 1e12),
                ("rest", co.rest, 0.05, 2.0),
                ("cutoff", co.cutoff, 0.05, 2.0),
                ("damping", co.damping, 0.0, 1e6),
            ],
        )?;
        if co.cutoff <= co.rest {
            return bad(f("cohesion.cutoff"), format!("{} must exceed cohesion.rest ({})", co.cutoff, co.rest));
        }
    }
    let known = |name: &str| scene.materials.is_empty() && name == "water" || names.contains(&name);
    let list = || if names.is_empty() { "water (the default)".to_string() } else { names.join(", ") };
    for (k, r) in scene.rules.iter().enumerate() {
        for (side, n) in [("a", &r.a), ("b", &r.b)] {
            if !known(n) {
                return bad(format!("rules[{k}].{side}"), format!("unknown material '{n}' (materials: {})", list()));
            }
        }
        check_blend(r.blend).map_err(|msg| SceneError::Invalid { origin: origin.into(), field: format!("rules[{k}].blend"), msg })?;
    }

    if scene.primitives.len() > MAX_PRIMITIVES {
        return bad("primitives".into(), format!("{} primitives: at most {MAX_PRIMITIVES}", scene.primitives.len()));
    }
    for (k, p) in scene.primitives.iter().enumerate() {
        if !finite2(p.pos) {
            return bad(format!("primitives[{k}].pos"), format!("{:?} must be finite", p.pos));
        }
        if !(p.pos.0 >= 0.0 && p.pos.0 <= w && p.pos.1 >= 0.0 && p.pos.1 <= h) {
            return bad(format!("primitives[{k}].pos"), format!("{:?} is outside the box [0, {w}] x [0, {h}]", p.pos));
        }
        if !finite2(p.vel) || p.vel.0.hypot(p.vel.1) > 1e6 {
            return bad(format!("primitives[{k}].vel"), format!("{:?} must be finite with speed at most 1e6", p.vel));
        }
        if !RADIUS_RANGE.contains(&p.radius) {
            return bad(format!("primitives[{k}].radius"), format!("{} is out of range: the radius of influence must be in {RADIUS_RANGE:?}", p.radius));
        }
        if let Some(m) = &p.material {
            if !known(m) {
                return bad(format!("primitives[{k}].material"), format!("unknown material '{m}' (materials: {})", list()));
            }
        }
    }
    Ok(())
}

/// Checks `(name, value, lo, hi)` entries: each value finite and in `[lo, hi]`; `field` names
/// the entry in the error.
fn check_ranges(origin: &str, field: impl Fn(&str) -> String, checks: &[(&str, f64, f64, f64)]) -> Result<(), SceneError> {
    for &(name, x, lo, hi) in checks {
        if !(x.is_finite() && x >= lo && x <= hi) {
            return Err(SceneError::Invalid { origin: origin.to_string(), field: field(name), msg: format!("{x} must be a finite number in [{lo}, {hi}]") });
        }
    }
    Ok(())
}

fn check_blend(b: Blend) -> Result<(), String> {
    match b {
        Blend::UnderPressure(t) if !(t.is_finite() && (0.0..=0.5).contains(&t)) => {
            Err(format!("UnderPressure({t}): the threshold is a contraction -c and must be in [0, 0.5]"))
        }
        _ => Ok(()),
    }
}
