//! Ray tracing on compute shaders: the scene's acceleration structures built on the CPU
//! (`accel`) and packed into the storage buffers the shaders walk (`scene_data`). The pass
//! that traces them is `render::passes::trace`, the renderer that runs it `render::tracer`.

pub mod emitters;
pub mod query;
pub mod scene_data;

pub use emitters::Emitters;
pub use query::{QueryHit, QueryRay, RayQuery};
pub use scene_data::{GpuArrays, TraceScene};

/// The trace shaders' `accel` variant for a scene's structures.
pub fn accel_variant(a: crate::scene::Acceleration) -> crate::gpu::shader::Accel {
    use crate::gpu::shader::Accel;
    match a {
        crate::scene::Acceleration::Bvh => Accel::Bvh,
        crate::scene::Acceleration::Spheres => Accel::Spheres,
        crate::scene::Acceleration::Grid => Accel::Grid,
    }
}
