//! The exported state (`isoblob run --export-state FILE`): a JSON document a reader can check
//! against, listing every primitive and every object.

use serde::Serialize;

use crate::kernel::ISO;
use crate::state::NONE;
use crate::world::World;

#[derive(Clone, Debug, Serialize)]
pub struct ExportedPrimitive {
    pub id: u32,
    pub x: f64,
    pub y: f64,
    pub vx: f64,
    pub vy: f64,
    /// Radius of influence.
    pub radius: f64,
    pub strength: f64,
    pub object: u32,
    /// Material name.
    pub material: String,
    /// `null` for body primitives; the parent's id for a bulge.
    pub bulge_of: Option<u32>,
}

#[derive(Clone, Debug, Serialize)]
pub struct ExportedObject {
    pub id: u32,
    /// Area of the object: the seed estimate from `ExportedState::of`; `isoblob run
    /// --export-state` replaces it with the reference quadrature.
    pub area: f64,
    pub primitives: Vec<u32>,
}

#[derive(Clone, Debug, Serialize)]
pub struct ExportedState {
    pub iso: f64,
    pub step: u64,
    pub time: f64,
    pub primitives: Vec<ExportedPrimitive>,
    pub objects: Vec<ExportedObject>,
}

impl ExportedState {
    pub fn of(world: &World) -> ExportedState {
        let f = world.frame();
        let p = f.primitives;
        let primitives = (0..p.len())
            .map(|i| ExportedPrimitive {
                id: p.id[i],
                x: p.pos[i].x,
                y: p.pos[i].y,
                vx: p.vel[i].x,
                vy: p.vel[i].y,
                radius: p.radius[i],
                strength: p.strength[i],
                object: p.object[i],
                material: f.materials[p.material[i] as usize].name.clone(),
                bulge_of: (p.bulge_of[i] != NONE).then(|| p.id[p.bulge_of[i] as usize]),
            })
            .collect();
        let objects = f
            .objects
            .iter()
            .map(|o| ExportedObject { id: o.id, area: o.area, primitives: o.bodies.iter().map(|&i| p.id[i as usize]).collect() })
            .collect();
        ExportedState { iso: ISO, step: f.step, time: f.time, primitives, objects }
    }
}
