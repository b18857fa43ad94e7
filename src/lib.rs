//! Ashlar: a headless, low-level Vulkan renderer on `ash`.
//!
//! Data goes one way: a [`Context`] is created once; a [`render::Renderer`] owns an
//! offscreen target; passes record draws into it; pixels come back as `image` buffers
//! ([`output::Pixels`]) and go out as PNG or EXR files.
//!
//! - [`gpu`]: the Vulkan layer, one module per object family.
//! - [`scene`]: the scene model: descriptions, validation, meshes, textures.
//! - [`render`]: the plan, the uploaded scene, the passes and the renderers.
//! - [`demo`]: the built-in first pictures (triangle, cube, textured quad).
//!
//! Image comparison, golden checks, reports and sweeps are the `ashlar-harness` crate; the
//! `ashlar` program is `ashlar-cli`. This crate needs neither.

// `!(x > 0.0)` is how this crate rejects NaN along with the out-of-range values.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod color;
pub mod curves;
pub mod demo;
pub mod error;
pub mod files;
pub mod fuzz_targets;
pub mod gi;
pub mod gpu;
pub mod math;
pub mod output;
pub mod reference;
pub mod render;
pub mod scene;
/// Numbers GLSL and Rust agree on; the shaders get them from a generated header.
pub mod shader_ids;
pub mod trace;

pub use ash;
pub use error::{Error, Failure, Result};
pub use gpu::{Context, ContextOptions};
