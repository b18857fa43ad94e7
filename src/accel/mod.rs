//! Acceleration structures for tracing rays, built on the CPU: a bounding volume hierarchy
//! (binned SAH, 32-byte nodes flattened depth-first) and watertight ray-triangle
//! intersection. The CPU traversal here is the twin that compute-shader traversal is
//! tested against.

pub mod bvh;
pub mod triangle;

pub use bvh::{build, Bvh, Hit, Node};
pub use triangle::{Ray, TriangleHit};
