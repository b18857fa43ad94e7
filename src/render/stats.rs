//! What a renderer built and what a frame cost.

use std::fmt;
use std::time::Duration;

#[derive(Debug, Clone, Default)]
pub struct RenderStats {
    /// Every graphics pipeline created, by name.
    pub pipelines: Vec<String>,
    /// The passes each frame records, in order.
    pub passes: Vec<String>,
    /// Every buffer and image created for the scene, by name and the bytes of memory it holds.
    pub resources: Vec<(String, u64)>,
    pub instances_drawn: usize,
    pub instances_culled: usize,
    pub triangles_drawn: u64,
    /// Base triangles drawn as tessellation patches (displacement), counted once each in
    /// `triangles_drawn` too, before subdivision.
    pub patches_tessellated: u64,
    /// The last frame's shadow maps: texels per unit length at distance 1 from a spot, or per
    /// world unit for a directional light (each map fitted to what the camera sees).
    pub shadow_texels_per_unit: Vec<f64>,
    /// Particle simulation steps the last frame ran.
    pub simulation_steps: u64,
    /// The last frame's camera, lights and placements were the frame before's, so its CPU
    /// work and buffer writes were reused, not redone.
    pub frame_data_reused: bool,
    /// Reading files and building meshes.
    pub load: Duration,
    /// Creating buffers and images and filling them.
    pub upload: Duration,
    pub pipeline_creation: Duration,
    /// The last frame: culling, sorting, camera-relative transforms, buffer writes (CPU).
    pub prepare: Duration,
    /// The last frame: recording, submission and the GPU's work, up to the fence.
    pub render: Duration,
    /// The last frame: host copy and any CPU post-processing (tone mapping).
    pub readback: Duration,
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

impl fmt::Display for RenderStats {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "pipelines built ({}): {}", self.pipelines.len(), self.pipelines.join(", "))?;
        writeln!(f, "passes per frame: {}", self.passes.join(" -> "))?;
        let total: u64 = self.resources.iter().map(|(_, b)| b).sum();
        writeln!(f, "resources ({}, {:.1} MiB of memory in all):", self.resources.len(), total as f64 / (1 << 20) as f64)?;
        for (name, bytes) in &self.resources {
            writeln!(f, "  {name}: {bytes} bytes")?;
        }
        writeln!(
            f,
            "instances drawn {}, culled {}; triangles drawn {} ({} of them tessellated patches); particle steps {}",
            self.instances_drawn, self.instances_culled, self.triangles_drawn, self.patches_tessellated, self.simulation_steps
        )?;
        if !self.shadow_texels_per_unit.is_empty() {
            let d: Vec<String> = self.shadow_texels_per_unit.iter().map(|t| format!("{t:.1}")).collect();
            writeln!(f, "shadow map texels per unit (at distance 1 for spots): {}", d.join(", "))?;
        }
        write!(
            f,
            "time: load {:.2} ms, upload {:.2} ms, pipelines {:.2} ms, prepare {:.2} ms, render {:.2} ms, readback {:.2} ms",
            ms(self.load),
            ms(self.upload),
            ms(self.pipeline_creation),
            ms(self.prepare),
            ms(self.render),
            ms(self.readback)
        )
    }
}
