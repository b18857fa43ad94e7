//! A reference rasterizer in plain Rust, no Vulkan (issue 14, first step): the algorithms
//! a GPU hides, written out so that the harness can hold a driver to them. Clipping of
//! segments (Cohen-Sutherland, Liang-Barsky) and polygons (Sutherland-Hodgman, in clip space
//! against the Vulkan view volume), line drawing (DDA, Bresenham), and triangles: snapped to
//! the device's sub-pixel grid, covered by integer edge functions with the top-left rule,
//! perspective-correct attributes, a float depth test, MSAA sample positions.

pub mod clip;
pub mod lines;
pub mod triangle;
