//! The scene model: what the user wrote (`desc`, serde), checked and loaded (`Scene`).
//! Data goes one way: file -> SceneDesc -> Scene -> (render) GPU scene.

pub mod camera;
pub mod cells;
mod curve_meshes;
pub mod desc;
pub mod displace;
pub mod environment;
mod far_field;
pub mod height_field;
pub mod implicit;
pub mod load;
pub mod mesh;
pub mod mesh_desc;
mod mesh_sources;
pub mod obj;
pub mod parametric;
pub mod particles;
pub mod patches;
pub mod primitives;
pub mod procedural;
pub mod render_settings;
pub mod surface;
pub mod texture;
pub mod transform;
mod validate;

pub use camera::Camera;
pub use cells::{Cell, CellDesc, Cells, Portal, PortalDesc};
pub use desc::*;
pub use mesh::{Bounds, Mesh};
pub use mesh_desc::*;
pub use particles::{Emitter, ParticleBlend, ParticlesDesc, SimulationDesc};
pub use render_settings::{Acceleration, FresnelTerm, Integrator, LightSampling, PixelFilter, RadiosityDesc, RenderDesc, TessellationDesc};
pub use validate::{
    Billboards, EmitterLight, Light, MapRef, Material, Object, Scene, Texture, DISPLACEMENT_SLOT, MAP_SLOTS, MAX_BILLBOARDS,
};
