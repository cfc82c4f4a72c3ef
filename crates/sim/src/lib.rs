//! isoblob-sim: soft objects in 2D modelled as implicit surfaces, after the paper in
//! `shared/paper` (volume preservation with bulge primitives, unwanted blending through an
//! influence graph built from seed invalidation). No GPU or window dependency: a scene goes in,
//! `World::step()` advances it, and `World::frame()` gives a read-only view of the result.

pub mod area;
mod awake;
pub mod boundary;
pub mod closing;
pub mod cohesion;
pub mod contact;
pub mod core;
pub mod embedded;
pub mod experiment;
pub mod field;
pub mod field_pair;
pub mod frame;
pub mod grid;
pub mod guard;
pub mod hash;
pub mod implicit;
pub mod influence;
pub mod jacobian;
pub mod kernel;
pub mod material;
pub mod migrate;
pub mod obstacle;
pub mod root;
pub mod scene;
pub mod scene_file;
pub mod sector;
pub mod state;
pub mod state_file;
mod tasks;
pub mod volume;
pub mod world;

pub use frame::{Contact, Frame, ObjectInfo, PhaseTimes, StepMetrics, SubstepBounds};
pub use kernel::ISO;
pub use material::{Blend, Material};
pub use contact::Touching;
pub use scene::{PrimitiveSpec, Scene};
pub use scene_file::{load_scene_file, parse_scene, SceneError};
pub use state::{flags, Primitive, Seed};
pub use world::{World, WorldOptions};
