//! What a renderer built and what a frame cost.

use std::fmt;
use std::time::Duration;

#[derive(Debug, Clone, Default)]
pub struct RenderStats {
    /// Every graphics pipeline created, by name.
    pub pipelines: Vec<String>,
    /// The passes each frame records, in order.
    pub passes: Vec<String>,
    /// The frame graph: each pass with the resources it uses and how,
    /// and the passes left out.
    pub graph: Vec<String>,
    /// Barriers the graph derived for the last frame.
    pub barriers_per_frame: usize,
    /// The last frame's auto exposure (`output.auto_exposure`), measured on the GPU.
    pub auto_exposure: Option<super::passes::exposure::AutoExposure>,
    /// Bytes of the frame graph's transients one by one, and of the memory blocks that hold
    /// them.
    pub transient_memory: (u64, u64),
    /// Every buffer and image created for the scene, by name and the bytes of memory it holds.
    pub resources: Vec<(String, u64)>,
    /// The lights that emitters added as their far-field spots (rasterizer, Whitted), each as
    /// "lights[i] from OBJECT".
    pub lights_from_emitters: Vec<String>,
    pub instances_drawn: usize,
    pub instances_culled: usize,
    pub triangles_drawn: u64,
    /// Base triangles drawn as tessellation patches (displacement), counted once each in
    /// `triangles_drawn` too, before subdivision.
    pub patches_tessellated: u64,
    /// Bicubic patches tessellated on the GPU in the last frame: drawn, culled by the view
    /// volume, and the triangles the tessellator made of them (by `patch_levels`, the CPU
    /// mirror of patch.tesc; counted in `triangles_drawn`).
    pub bezier_patches: [u64; 3],
    /// Portal culling in the last frame (a scene with cells, `render.portal_culling` on).
    pub portals: Option<super::portals::PortalStats>,
    /// Line segments the last frame drew (curves and control polygons, flattened for it).
    pub line_segments: u64,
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
    /// Ray-traced scenes: the structures and the last frame's rays.
    pub trace: Option<TraceStats>,
    /// Radiosity: the patches, the solve's steps and times.
    pub radiosity: Option<RadiosityStats>,
}

/// The ray tracer's structures and the last frame's work.
#[derive(Debug, Clone, Default)]
pub struct TraceStats {
    pub acceleration: crate::scene::Acceleration,
    /// Building every bottom level and the first top level on the CPU.
    pub build: Duration,
    /// Tree nodes (or grid cells) of the bottom levels plus the top level's nodes.
    pub nodes: usize,
    /// The bottom levels' SAH cost, summed (0 for grids).
    pub sah_cost: f32,
    /// Bytes of nodes, cells and cell lists on the GPU (not the triangles).
    pub structure_bytes: u64,
    pub triangles: usize,
    pub instances: usize,
    /// Submissions per frame.
    pub tiles: usize,
    pub primary_rays: u64,
    pub shadow_rays: u64,
    pub secondary_rays: u64,
    /// Per ray: nodes (or cells) visited and triangles tested, mean and most.
    pub nodes_per_ray: f64,
    pub max_nodes_per_ray: u32,
    pub tests_per_ray: f64,
    pub max_tests_per_ray: u32,
    /// Rays of every kind per second of the frame's GPU time (tiles, submissions and waits).
    pub mrays_per_s: f64,
    /// The last frame rebuilt the top level (a transform or the eye moved), and how long it took.
    pub top_level_rebuilt: bool,
    pub top_level_time: Duration,
    /// Samples per pixel per submission, and the tiles traced again in smaller batches
    /// because a batch ran into the device's loop budget.
    pub batch: u32,
    pub batches_redone: usize,
    /// Samples whose radiance came out infinite or NaN, left out of the picture.
    pub non_finite_samples: u64,
    /// The picture's own error estimate (per-pixel variance) and samples per pixel.
    pub error: crate::gi::PictureError,
    /// Rounds of adaptive sampling (`render.target_error`) after the first pass.
    pub adaptive_rounds: u32,
}

impl TraceStats {
    /// Sums the per-tile counters of a frame (see `whitted.comp`).
    pub fn add_frame(&mut self, counters: &[u32], words: usize, render: Duration, top: Duration, rebuilt: bool) {
        let sum = |k: usize| counters.chunks_exact(words).map(|c| c[k] as u64).sum::<u64>();
        let most = |k: usize| counters.chunks_exact(words).map(|c| c[k]).max().unwrap_or(0);
        self.primary_rays = sum(0);
        self.shadow_rays = sum(1);
        self.secondary_rays = sum(2);
        let rays = (self.primary_rays + self.shadow_rays + self.secondary_rays).max(1);
        self.nodes_per_ray = sum(3) as f64 / rays as f64;
        self.tests_per_ray = sum(4) as f64 / rays as f64;
        self.max_nodes_per_ray = most(5);
        self.max_tests_per_ray = most(6);
        self.non_finite_samples = sum(8);
        self.mrays_per_s = rays as f64 / render.as_secs_f64().max(1e-9) / 1e6;
        self.top_level_rebuilt = rebuilt;
        self.top_level_time = top;
    }
}

impl fmt::Display for TraceStats {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "ray tracing ({:?}): built in {:.2} ms, {} nodes or cells, SAH cost {:.1}, {:.2} MiB, {} triangles, {} instances, {} tiles",
            self.acceleration,
            ms(self.build),
            self.nodes,
            self.sah_cost,
            self.structure_bytes as f64 / (1 << 20) as f64,
            self.triangles,
            self.instances,
            self.tiles
        )?;
        writeln!(
            f,
            "rays: {} primary, {} shadow, {} secondary; per ray {:.1} nodes (most {}), {:.1} triangle tests (most {}); {:.2} Mrays/s; {} non-finite samples left out",
            self.primary_rays,
            self.shadow_rays,
            self.secondary_rays,
            self.nodes_per_ray,
            self.max_nodes_per_ray,
            self.tests_per_ray,
            self.max_tests_per_ray,
            self.mrays_per_s,
            self.non_finite_samples
        )?;
        write!(
            f,
            "top level: {} ({:.3} ms); {} samples per pixel per dispatch, {} dispatches redone in smaller steps",
            if self.top_level_rebuilt { "rebuilt" } else { "kept" },
            ms(self.top_level_time),
            self.batch,
            self.batches_redone
        )?;
        let e = &self.error;
        write!(
            f,
            "\nsamples per pixel: mean {:.1} (least {}, most {}), {} adaptive rounds; estimated relative MSE {:.3e} (eps {}); \
             relMSE 1e-2 needs about {:.0} samples per pixel, 1e-3 about {:.0}",
            e.mean_samples,
            e.min_samples,
            e.max_samples,
            self.adaptive_rounds,
            e.rel_mse,
            crate::scene::render_settings::REL_MSE_EPSILON,
            e.samples_for(1e-2),
            e.samples_for(1e-3)
        )
    }
}

/// What a radiosity renderer solved (once, when it was made) and drew.
#[derive(Debug, Clone, Default)]
pub struct RadiosityStats {
    pub report: crate::gi::radiosity::Report,
    /// Frames drawn from the one solution.
    pub frames: u64,
}

impl fmt::Display for RadiosityStats {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let r = &self.report;
        let per_step = r.solve_time.as_secs_f64() * 1e3 / r.steps.len().max(1) as f64;
        write!(
            f,
            "radiosity: {} patches, {} vertices (meshed in {:.2} ms); {} shooting steps in {:.1} ms ({per_step:.3} ms a step, {} shadow rays), \
             unshot energy {:.3e} of the emitted; solved once, {} frames drawn from it",
            r.patches,
            r.vertices,
            ms(r.mesh_time),
            r.steps.len(),
            ms(r.solve_time),
            r.shadow_rays,
            r.unshot(),
            self.frames
        )
    }
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

impl fmt::Display for RenderStats {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "pipelines built ({}): {}", self.pipelines.len(), self.pipelines.join(", "))?;
        writeln!(f, "passes per frame: {}", self.passes.join(" -> "))?;
        if !self.graph.is_empty() {
            writeln!(f, "frame graph ({} barriers derived last frame):", self.barriers_per_frame)?;
            for line in &self.graph {
                writeln!(f, "  {line}")?;
            }
        }
        if let Some(a) = self.auto_exposure {
            writeln!(f, "auto exposure {:.4} (mean log2 luminance {:.3} over {} pixels)", a.exposure, a.mean_ev, a.counted)?;
        }
        // The frame graph's transients are listed one by one; those that share bytes count once.
        let (alone, held) = self.transient_memory;
        let total = (self.resources.iter().map(|(_, b)| b).sum::<u64>() + held).saturating_sub(alone);
        let mib = |b: u64| b as f64 / (1 << 20) as f64;
        write!(f, "resources ({}, {:.1} MiB of memory in all", self.resources.len(), mib(total))?;
        match alone.saturating_sub(held) {
            0 => writeln!(f, "):")?,
            saved => writeln!(f, ", {:.1} MiB less than listed: transients that share bytes count once):", mib(saved))?,
        }
        for (name, bytes) in &self.resources {
            writeln!(f, "  {name}: {bytes} bytes")?;
        }
        if !self.lights_from_emitters.is_empty() {
            writeln!(f, "lights added by emitters (their far-field spots): {}", self.lights_from_emitters.join(", "))?;
        }
        // What the rasterizer drew; a ray-traced frame reports its rays below instead.
        if self.trace.is_none() {
            writeln!(
                f,
                "instances drawn {}, culled {}; triangles drawn {} ({} of them tessellated patches); particle steps {}",
                self.instances_drawn, self.instances_culled, self.triangles_drawn, self.patches_tessellated, self.simulation_steps
            )?;
            let [drawn, culled, tris] = self.bezier_patches;
            if drawn + culled > 0 {
                writeln!(f, "bicubic patches on the GPU: {drawn} drawn, {culled} culled, {tris} triangles")?;
            }
            if self.line_segments > 0 {
                writeln!(f, "line segments {}", self.line_segments)?;
            }
            if let Some(p) = &self.portals {
                writeln!(f, "{p}")?;
            }
        }
        if !self.shadow_texels_per_unit.is_empty() {
            let d: Vec<String> = self.shadow_texels_per_unit.iter().map(|t| format!("{t:.1}")).collect();
            writeln!(f, "shadow map texels per unit (at distance 1 for spots): {}", d.join(", "))?;
        }
        if let Some(t) = &self.trace {
            writeln!(f, "{t}")?;
        }
        if let Some(r) = &self.radiosity {
            writeln!(f, "{r}")?;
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

impl RenderStats {
    /// `RenderStats` of a renderer of `scene`, before it builds anything.
    pub(crate) fn for_scene(scene: &crate::scene::Scene) -> RenderStats {
        let lights_from_emitters = scene.emitter_lights.iter().map(|e| format!("lights[{}] from {:?}", e.light, e.object)).collect();
        RenderStats { load: scene.load_time, lights_from_emitters, ..Default::default() }
    }
}
