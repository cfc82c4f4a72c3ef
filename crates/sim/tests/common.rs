//! Scene builders shared by the tests.
#![allow(dead_code)]

use isoblob_sim::material::{Blend, Material};
use isoblob_sim::obstacle::ObstacleSpec;
use isoblob_sim::{PrimitiveSpec, Scene, World, WorldOptions};

pub fn material(name: &str, blend_self: Blend) -> Material {
    Material { name: name.into(), blend_self, ..Material::default_water() }
}

pub fn blob(x: f64, y: f64, vx: f64, vy: f64, material: &str) -> PrimitiveSpec {
    PrimitiveSpec { pos: (x, y), vel: (vx, vy), radius: 80.0, material: Some(material.into()) }
}

/// A scene in free space (no obstacles, no gravity) unless the caller adds them.
pub fn free_scene(materials: Vec<Material>, primitives: Vec<PrimitiveSpec>) -> Scene {
    Scene { name: "test".into(), gravity: (0.0, 0.0), materials, primitives, ..Scene::default() }
}

pub fn boxed(mut s: Scene) -> Scene {
    s.obstacles = vec![ObstacleSpec::Box];
    s.gravity = (0.0, -500.0);
    s
}

pub fn world(s: &Scene) -> World {
    World::new(s, WorldOptions::default()).expect("valid test scene")
}

pub fn embedded_world(name: &str) -> World {
    let s = isoblob_sim::embedded::embedded(name).expect("embedded scene").expect("valid");
    world(&s)
}
