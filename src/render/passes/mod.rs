//! The passes of a scene frame, one module each, each owning its GPU resources and
//! recording itself. `plan::PassKind` lists them in order; the renderer walks that list.

pub mod billboards;
pub mod draws;
pub mod forward;
pub mod particles;
pub mod shadow;
pub mod skybox;
mod sprite;

pub use draws::{DrawTarget, Geometry, MeshRange};
