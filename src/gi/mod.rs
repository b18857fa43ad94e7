//! Global illumination: the pieces a path tracer is built from, on the CPU first. `bsdf`
//! holds each shading model's BSDF with importance sampling and its pdf: the CPU twin that
//! the path-tracing shaders will share, tested for correct sampling by chi-square tests
//! (tests/bsdf.rs).

pub mod bsdf;
pub mod check;
pub mod estimate;
pub mod radiosity;

pub use bsdf::{Bsdf, BsdfSample};
pub use estimate::{PictureError, PixelSums};
