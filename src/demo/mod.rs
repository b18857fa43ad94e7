//! The first pictures: a triangle, a cube with a colour per face, and a textured quad; and
//! a generated building of many rooms for portal culling.
//! Used by `ashlar render --demo`, the tests and the benchmark.

pub mod building;
mod cube;
mod textured;
mod triangle;

pub use cube::{Cube, CubeOptions, FACE_COLORS};
pub use textured::{texels, TexturedQuad};
pub use triangle::Triangle;

pub use crate::render::passes::colored_mesh::{Transform, Vertex};
