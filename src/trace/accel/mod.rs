//! Acceleration structures for tracing rays, built on the CPU: a bounding volume hierarchy
//! (binned SAH, 32-byte nodes flattened depth-first), a hierarchy of bounding spheres on the
//! same tree, a uniform grid walked by 3D-DDA, two levels (meshes, instances) over any of
//! them, and watertight ray-triangle intersection. The CPU traversal here is the twin that
//! the compute-shader traversal (`shaders/include/trace.glsl`) is tested against.

pub mod bvh;
pub mod grid;
pub mod spheres;
pub mod triangle;
pub mod two_level;

pub use bvh::{build, build_boxes, Bvh, Hit, Node};
pub use grid::Grid;
pub use spheres::{SphereNode, Spheres};
pub use triangle::{Ray, TriangleHit};
pub use two_level::{Blas, Instance, MeshAccel, SceneHit, TwoLevel};
