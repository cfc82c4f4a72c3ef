//! The materials the spawn palette offers: the running scene's own, then those of the
//! embedded scenes it does not list (by name), so oil and clay can be dropped into any scene.

use isoblob_sim::Material;

/// The running scene's materials (`scene` as the world resolved them: never empty), followed by
/// every material of an embedded scene whose name is not taken yet, in menu order.
pub fn palette(scene: &[Material]) -> Vec<Material> {
    let mut out: Vec<Material> = scene.to_vec();
    for name in isoblob_sim::embedded::names() {
        let Some(Ok(s)) = isoblob_sim::embedded::embedded(name) else { continue };
        for m in s.materials {
            if !out.iter().any(|o| o.name == m.name) {
                out.push(m);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_palette_starts_with_the_scene_and_adds_oil_and_clay() {
        let water = Material::default_water();
        let names: Vec<String> = palette(std::slice::from_ref(&water)).into_iter().map(|m| m.name).collect();
        assert_eq!(names[0], "water");
        assert!(names.iter().any(|n| n == "oil") && names.iter().any(|n| n == "clay"), "{names:?}");
        assert_eq!(names.iter().filter(|n| *n == "water").count(), 1);
    }
}
