//! Ray tracing on compute shaders, all of it: the scene's acceleration structures built on
//! the CPU (`accel`), packed into the storage buffers the shaders walk (`scene_data`) and
//! uploaded (`buffers`); the pass that traces them and the frame's graph (`pass`), the
//! tiles it is split into (`tile_run`), and the renderer that runs it for `SceneRenderer`
//! (`renderer`); ray queries on the same structures (`query`). It builds on the render
//! core (the graph, the uploaded scene's materials, the frame slots' data, `post`), never
//! the other way, but for `SceneRenderer` choosing it.

pub mod accel;
pub mod buffers;
pub mod emitters;
mod nodes;
pub mod pass;
pub mod query;
pub(crate) mod renderer;
pub mod scene_data;
mod tile_run;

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
