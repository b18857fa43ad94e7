//! The first pictures: a triangle, a cube with a colour per face, and a textured quad.
//! Used by `ashlar render --demo`, the tests and the benchmark.

mod cube;
mod textured;
mod triangle;

pub use cube::{Cube, CubeOptions, FACE_COLORS};
pub use textured::{texels, TexturedQuad};
pub use triangle::Triangle;

pub use crate::render::passes::colored_mesh::{Transform, Vertex};
