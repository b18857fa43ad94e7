//! The radiosity side of `SceneRenderer`: the scene solved once on the CPU when the renderer
//! is made (`gi::radiosity`), its vertex radiances uploaded as a coloured mesh, and each frame
//! that mesh drawn from the scene's camera by the rasterizer, which interpolates the colours
//! across each patch (Gouraud), through the frame graph the rasterizer's frames use (the
//! display pass, resolve, supersampling blits, the copy out), then read back and encoded
//! like a traced frame.

use std::time::Instant;

use glam::{DMat4, DVec3};

use super::frame_graph::{Around, Declare, FrameGraph, FrameKind, FramePass, Over, Rec};
use super::graph::Split;
use super::integrator::Integrator;
use super::made_for::MadeFor;
use super::passes::colored_mesh::{MeshDraw, MeshDrawDesc, Vertex};
use super::plan::{FramePlan, PassKind};
use super::stats::{RadiosityStats, RenderStats};
use super::Target;
use crate::error::{Error, Result};
use crate::gi::radiosity::Solver;
use crate::gpu::shader;
use crate::gpu::{Commands, Context, CullMode, DepthTest};
use crate::output::Pixels;
use crate::scene::{Projection, Scene};

/// Field order is drop order: the command buffer (which waits for its frame), the mesh and
/// the target before the context.
pub(crate) struct RadiosityRenderer {
    commands: Commands,
    draw: MeshDraw,
    frame: FrameGraph<Radiosity>,
    target: Target,
    /// The display mesh's positions are relative to this point (f32 near it is finest).
    origin: DVec3,
    made: MadeFor,
    plan: FramePlan,
    stats: RenderStats,
    /// A frame drawn by `render_sequence`'s submit, waiting to be taken.
    pub pending: Option<Pixels>,
    /// Float pixels on their way to 8 bits.
    encode_scratch: Option<image::Rgba32FImage>,
    ctx: Context,
}

impl RadiosityRenderer {
    pub fn new(ctx: &Context, scene: &Scene) -> Result<RadiosityRenderer> {
        let plan = FramePlan::new(scene);
        let scene_err = |(key, problem): (String, String)| Error::Scene { file: scene.source.clone(), key, problem };
        let mut solver = Solver::new(scene, &scene.radiosity).map_err(scene_err)?;
        solver.solve(scene.radiosity.tolerance, scene.radiosity.max_iterations);
        let t = Instant::now();
        let radiance = solver.vertex_radiance();
        let origin = solver.origin;
        let vertices: Vec<Vertex> = solver
            .mesh
            .positions
            .iter()
            .zip(&radiance)
            .map(|(p, l)| Vertex { position: (*p - origin).as_vec3().to_array(), color: l.map(|c| c as f32), uv: [0.0; 2] })
            .collect();
        let indices: Vec<u32> = solver.mesh.patches.iter().flat_map(|p| p.corners).collect();
        let target = Target::for_graph(ctx, plan.target)?;
        let commands = Commands::new(ctx.device(), "radiosity frame")?;
        let over = Over { ctx, plan: &plan, slots: 1, target: Some(&target), staged: Vec::new(), pixels: Vec::new() };
        let frame = FrameGraph::build(&over, vec![Box::new(Display)])?;
        let draw = MeshDraw::new(
            ctx,
            &plan.target,
            MeshDrawDesc {
                name: "radiosity",
                fragment: shader::COLOR_FRAG,
                // Patches face the way their surfaces do, not their winding.
                cull: CullMode::None,
                depth: DepthTest::ReverseZ { write: true },
                vertices: &vertices,
                indices: &indices,
                texture: None,
                lines: None,
            },
        )?;
        let mut stats = RenderStats {
            load: scene.load_time,
            upload: t.elapsed(),
            pipelines: vec![format!("radiosity display ({} + {})", shader::MESH_VERT, shader::COLOR_FRAG)],
            passes: plan.passes.iter().map(|p| p.name()).collect(),
            resources: vec![
                ("radiosity vertices".into(), (vertices.len() * std::mem::size_of::<Vertex>()) as u64),
                ("radiosity indices".into(), (indices.len() * 4) as u64),
            ],
            radiosity: Some(RadiosityStats { report: solver.report.clone(), frames: 0 }),
            ..Default::default()
        };
        stats.resources.extend(target.resources());
        frame.report(&mut stats);
        Ok(RadiosityRenderer {
            commands,
            draw,
            frame,
            target,
            origin,
            made: MadeFor::radiosity(scene),
            plan,
            stats,
            pending: None,
            encode_scratch: None,
            ctx: ctx.clone(),
        })
    }
}

/// Radiosity's kind of frame graph: a recording lends the display mesh.
struct Radiosity;

impl FrameKind for Radiosity {
    type Frame<'a> = &'a MeshDraw;
    type Bindings<'a> = ();
}

/// The display pass: the solution's mesh, into the target.
struct Display;

impl FramePass<Radiosity> for Display {
    fn draws(&self, kind: PassKind) -> bool {
        kind == PassKind::RadiosityDisplay
    }

    fn declare(&mut self, kind: PassKind, d: &mut Declare<'_>) -> Result<()> {
        d.draw_in_target(0, kind.name(), |_| {});
        Ok(())
    }

    fn record(&mut self, _step: u32, r: &Rec<'_>, mesh: &mut &MeshDraw) -> Result<Split> {
        mesh.record(r.dev, r.cmd);
        Ok(Split::Done)
    }
}

/// Radiosity draws the solution whole in `submit_frame`; the pixels wait for `finish_frame`.
impl Integrator for RadiosityRenderer {
    fn stats(&self) -> &RenderStats {
        &self.stats
    }

    fn plan(&self) -> &FramePlan {
        &self.plan
    }

    fn context(&self) -> &Context {
        &self.ctx
    }

    /// Draws the solution from `scene`'s camera (which may have moved: no new solve).
    fn render_into(&mut self, scene: &Scene, out: &mut Pixels) -> Result<()> {
        self.made.check(scene)?;
        let t = Instant::now();
        let cam = &scene.camera;
        let aspect = self.plan.target.width as f64 / self.plan.target.height as f64;
        // The target clears depth to 0: reverse-Z whatever the camera's own mapping.
        let proj = match cam.projection {
            Projection::Perspective => crate::math::perspective(cam.fov_y_degrees.to_radians(), aspect, cam.near, cam.far, true),
            Projection::Orthographic => crate::math::orthographic(cam.height, aspect, cam.near, cam.far.unwrap_or(cam.near + 1.0), true),
        };
        let view = cam.view_relative() * DMat4::from_translation(self.origin - cam.eye);
        self.draw.set_transform(proj * view.as_mat4())?;
        let bg = &scene.output.background;
        let clear = [bg[0], bg[1], bg[2], bg.get(3).copied().unwrap_or(1.0)];
        self.stats.prepare = t.elapsed();
        let t = Instant::now();
        // Reverse-Z, whatever the camera's own mapping (see the projection above).
        let around = Around { target: Some(&self.target), clear, depth_clear: 0.0, copies: None };
        let (frame, mut draw) = (&mut self.frame, &self.draw);
        self.commands.run(|dev, cmd| frame.record(&Rec { dev, cmd, slot: 0 }, &mut draw, &around))?;
        self.stats.barriers_per_frame = self.frame.graph.barriers_last();
        self.stats.render = t.elapsed();
        let t = Instant::now();
        let (w, h) = (self.plan.target.width, self.plan.target.height);
        let src = super::post::Source::Readback(self.target.readback(0));
        let post = self.frame.post(0, self.plan.post, &mut self.stats)?;
        super::post::deliver(post, (w, h), src, &mut self.encode_scratch, out)?;
        self.stats.readback = t.elapsed();
        if let Some(r) = &mut self.stats.radiosity {
            r.frames += 1;
            self.stats.triangles_drawn = r.report.patches as u64;
            self.stats.instances_drawn = scene.instance_count();
        }
        Ok(())
    }

    fn submit_frame(&mut self, scene: &Scene, _slot: usize) -> Result<()> {
        let mut px = Pixels::Hdr(image::Rgba32FImage::new(0, 0));
        self.render_into(scene, &mut px)?;
        self.pending = Some(px);
        Ok(())
    }

    fn finish_frame(&mut self, _slot: usize, out: &mut Pixels) -> Result<()> {
        *out = self.pending.take().ok_or_else(|| Error::invalid("radiosity frame", "no frame was submitted"))?;
        Ok(())
    }

    fn slot_pending(&self, slot: usize) -> bool {
        slot == 0 && self.pending.is_some()
    }

    fn finish_all(&mut self) -> Result<()> {
        self.pending = None;
        Ok(())
    }
}
