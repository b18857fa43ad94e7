//! Ashlar: a headless, low-level Vulkan renderer on `ash`.
//!
//! Data goes one way: a [`Context`] is created once; a [`render::Renderer`] owns an
//! offscreen target; passes record draws into it; pixels come back as `image` buffers
//! ([`output::Pixels`]) and go out as PNG or EXR files.
//!
//! - [`gpu`]: the Vulkan layer, one module per object family.
//! - [`render`]: the offscreen target, passes and the renderer.
//! - [`demo`]: the built-in first pictures (triangle, cube, textured quad).
//! - [`harness`]: image comparison and golden checks.

// `!(x > 0.0)` is how this crate rejects NaN along with the out-of-range values.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod color;
pub mod demo;
pub mod error;
pub mod files;
pub mod gpu;
pub mod harness;
pub mod math;
pub mod output;
pub mod render;
pub mod scene;
/// Numbers GLSL and Rust agree on; the shaders get them from a generated header.
pub mod shader_ids;

pub use ash;
pub use error::{Error, Result};
pub use gpu::{Context, ContextOptions};
