//! The scenes of `assets/scenes`, embedded in the binary so it runs from anywhere. Tests,
//! benchmarks, reports and the app all load scenes from here.

use std::path::Path;

use crate::scene::Scene;
use crate::scene_file::{load_scene_file, parse_scene, SceneError};

macro_rules! scenes {
    ($($name:literal),* $(,)?) => {
        /// `(name, RON text)` of every embedded scene.
        pub const SCENES: &[(&str, &str)] = &[
            $(($name, include_str!(concat!("../../../assets/scenes/", $name, ".ron")))),*
        ];
    };
}

scenes!(
    "drop-blob",
    "oil-water",
    "clay",
    "funnel-4-low",
    "funnel-4-medium",
    "funnel-4-high",
    "funnel-18-low",
    "funnel-18-medium",
    "funnel-18-high",
    "funnel-36-low",
    "funnel-36-medium",
    "funnel-36-high",
);

/// The scaling scenes, built in code by `experiment::rain_scene` (thousands of primitives are
/// better made than listed): `(name, primitives)`. They run with volume preservation
/// `controlled`.
pub const GENERATED: &[(&str, usize)] = &[("rain-250", 250), ("rain-1000", 1000), ("rain-4000", 4000)];

/// Names of the embedded scenes (the RON files, then the generated ones), in menu order.
pub fn names() -> impl Iterator<Item = &'static str> {
    SCENES.iter().map(|(n, _)| *n).chain(GENERATED.iter().map(|(n, _)| *n))
}

/// An embedded scene by name.
pub fn embedded(name: &str) -> Option<Result<Scene, SceneError>> {
    if let Some(&(_, n)) = GENERATED.iter().find(|(g, _)| *g == name) {
        let mut s = crate::experiment::rain_scene(n, 1);
        s.volume.mode = crate::scene::VolumeMode::Controlled;
        return Some(Ok(s));
    }
    SCENES.iter().find(|(n, _)| *n == name).map(|(n, text)| parse_scene(text, &format!("embedded scene {n}")))
}

/// A scene from a name (embedded) or a path to a `.ron` file.
pub fn resolve(name_or_path: &str) -> Result<Scene, SceneError> {
    if let Some(s) = embedded(name_or_path) {
        return s;
    }
    let path = Path::new(name_or_path);
    if path.exists() || name_or_path.ends_with(".ron") || name_or_path.contains('/') {
        return load_scene_file(path);
    }
    Err(SceneError::Unknown { name: name_or_path.to_string(), known: names().collect::<Vec<_>>().join(", ") })
}
