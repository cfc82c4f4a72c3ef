//! Scenes made from a running world: what "Save scene" writes, and what the app rebuilds the
//! world from when a blob is spawned or removed (the primitives where they are now, moving as
//! they move now, with the scene's settings and the live volume mode).

use glam::DVec2;
use isoblob_sim::{Material, PrimitiveSpec, Scene, World};

/// Radius of influence of a spawned blob (its surface, alone, at half of it).
pub const SPAWN_RADIUS: f64 = 80.0;

/// The scene of `world` as it is now: every body primitive's current centre (kept inside the
/// box, as a scene requires), velocity, radius and material by name, the scene's settings, and
/// the world's current volume mode. Bulges are left out: the world makes them again.
pub fn scene_of(world: &World) -> Scene {
    let f = world.frame();
    let p = f.primitives;
    let mut scene = world.scene().clone();
    let size = DVec2::new(scene.size.0, scene.size.1);
    scene.primitives = (0..f.bodies)
        .map(|i| {
            let pos = p.pos[i].clamp(DVec2::ZERO, size);
            PrimitiveSpec {
                pos: (pos.x, pos.y),
                vel: (p.vel[i].x, p.vel[i].y),
                radius: p.radius[i],
                material: f.materials.get(p.material[i] as usize).map(|m| m.name.clone()),
            }
        })
        .collect();
    scene.volume.mode = world.volume_mode();
    scene
}

/// Makes sure `scene` lists `material` (by name), appending it when missing; a scene that
/// listed none (and so used the default water) gets that water listed first, so its
/// primitives keep their material. Returns the name to give a new primitive.
pub fn ensure_material(scene: &mut Scene, material: &Material) -> String {
    if scene.materials.is_empty() {
        scene.materials.push(Material::default_water());
    }
    if !scene.materials.iter().any(|m| m.name == material.name) {
        scene.materials.push(material.clone());
    }
    material.name.clone()
}

/// A place near the top of the box for a new blob: the first point, scanning rows from the top
/// down and each row from the middle out, that no body primitive's visible disc comes near;
/// the top middle when every one is taken.
pub fn free_spot(scene: &Scene, radius: f64) -> DVec2 {
    let (w, h) = scene.size;
    let r = 0.5 * radius;
    let top_middle = DVec2::new(0.5 * w, (h - 1.5 * r).max(r));
    let clear = |c: DVec2| {
        scene.primitives.iter().all(|p| (DVec2::new(p.pos.0, p.pos.1) - c).length() >= r + 0.5 * p.radius + 2.0)
    };
    let mut y = h - 1.5 * r;
    while y > 0.5 * h {
        let mut dx = 0.0;
        while 0.5 * w + dx <= w - 1.5 * r {
            for x in [0.5 * w + dx, 0.5 * w - dx] {
                let c = DVec2::new(x, y);
                if clear(c) {
                    return c;
                }
            }
            dx += r;
        }
        y -= r;
    }
    top_middle
}

#[cfg(test)]
mod tests {
    use super::*;
    use isoblob_sim::scene::VolumeMode;
    use isoblob_sim::scene_file::{parse_scene, scene_to_ron};
    use isoblob_sim::WorldOptions;

    fn world(name: &str) -> World {
        let scene = isoblob_sim::embedded::resolve(name).unwrap();
        World::new(&scene, WorldOptions { threads: 1, ..Default::default() }).unwrap()
    }

    #[test]
    fn a_snapshot_round_trips_through_ron_and_keeps_the_state() {
        let mut w = world("oil-water");
        for _ in 0..30 {
            w.step();
        }
        w.set_volume_mode(VolumeMode::Controlled);
        let scene = scene_of(&w);
        let back = parse_scene(&scene_to_ron(&scene), "saved").unwrap();
        assert_eq!(back, scene);
        assert_eq!(back.volume.mode, VolumeMode::Controlled);
        let f = w.frame();
        assert_eq!(back.primitives.len(), f.bodies);
        for (i, p) in back.primitives.iter().enumerate() {
            assert_eq!(p.pos, (f.primitives.pos[i].x, f.primitives.pos[i].y));
            assert_eq!(p.vel, (f.primitives.vel[i].x, f.primitives.vel[i].y));
            assert_eq!(p.material.as_deref(), Some(f.materials[f.primitives.material[i] as usize].name.as_str()));
        }
        World::new(&back, WorldOptions::default()).unwrap();
    }

    #[test]
    fn a_scene_without_materials_keeps_its_water_when_one_is_added() {
        let mut scene = scene_of(&world("drop-blob"));
        let oil = Material { name: "oil".into(), ..Material::default_water() };
        assert_eq!(ensure_material(&mut scene, &oil), "oil");
        assert_eq!(ensure_material(&mut scene, &oil), "oil");
        let names: Vec<&str> = scene.materials.iter().map(|m| m.name.as_str()).collect();
        assert_eq!(names, ["water", "oil"]);
    }

    #[test]
    fn free_spots_avoid_blobs() {
        let scene = scene_of(&world("funnel-18-medium"));
        let c = free_spot(&scene, SPAWN_RADIUS);
        for p in &scene.primitives {
            assert!((DVec2::new(p.pos.0, p.pos.1) - c).length() >= 80.0, "{c} near {:?}", p.pos);
        }
        assert!(c.y > 350.0 && c.x > 0.0 && c.x < 700.0);
    }
}
