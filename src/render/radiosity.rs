//! The radiosity side of `SceneRenderer`: the scene solved once on the CPU when the renderer
//! is made (`gi::radiosity`), its vertex radiances uploaded as a coloured mesh, and each frame
//! that mesh drawn from the scene's camera by the rasterizer, which interpolates the colours
//! across each patch (Gouraud), then read back and encoded like a traced frame.

use std::time::Instant;

use ash::vk;
use glam::{DMat4, DVec3};

use super::passes::colored_mesh::{MeshDraw, MeshDrawDesc, Vertex};
use super::plan::FramePlan;
use super::stats::{RadiosityStats, RenderStats};
use super::{Pass, Renderer};
use crate::error::{Error, Result};
use crate::gi::radiosity::Solver;
use crate::gpu::{Context, CullMode, DepthTest};
use crate::output::Pixels;
use crate::scene::{Projection, Scene};

/// What the solution was made from; a scene that differs here needs another solve.
#[derive(Debug, Clone, PartialEq)]
struct Made {
    parts: Vec<(usize, usize, Vec<DMat4>)>,
    materials: Vec<crate::scene::MaterialDesc>,
    radiosity: crate::scene::RadiosityDesc,
    output: crate::scene::OutputDesc,
}

impl Made {
    fn of(scene: &Scene) -> Made {
        Made {
            parts: scene.objects.iter().map(|o| (o.mesh, o.material, o.transforms.clone())).collect(),
            materials: scene.materials.iter().map(|m| m.desc.clone()).collect(),
            radiosity: scene.radiosity.clone(),
            output: scene.output.clone(),
        }
    }
}

struct Display<'a>(&'a MeshDraw);

impl Pass for Display<'_> {
    fn name(&self) -> &str {
        "radiosity display"
    }
    fn record(&self, dev: &ash::Device, cmd: vk::CommandBuffer) -> Result<()> {
        self.0.record(dev, cmd);
        Ok(())
    }
}

/// Field order is drop order: the mesh and the target before the context.
pub(crate) struct RadiosityRenderer {
    draw: MeshDraw,
    renderer: Renderer,
    /// The display mesh's positions are relative to this point (f32 near it is finest).
    origin: DVec3,
    made: Made,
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
        let renderer = Renderer::new(ctx, plan.target)?;
        let draw = MeshDraw::new(
            ctx,
            &plan.target,
            MeshDrawDesc {
                name: "radiosity",
                fragment: "color.frag",
                // Patches face the way their surfaces do, not their winding.
                cull: CullMode::None,
                depth: DepthTest::ReverseZ { write: true },
                vertices: &vertices,
                indices: &indices,
                texture: None,
                lines: None,
            },
        )?;
        let stats = RenderStats {
            load: scene.load_time,
            upload: t.elapsed(),
            pipelines: vec!["radiosity display (mesh.vert + color.frag)".into()],
            passes: plan.passes.iter().map(|p| p.name()).collect(),
            resources: vec![
                ("radiosity vertices".into(), (vertices.len() * std::mem::size_of::<Vertex>()) as u64),
                ("radiosity indices".into(), (indices.len() * 4) as u64),
            ],
            radiosity: Some(RadiosityStats { report: solver.report.clone(), frames: 0 }),
            ..Default::default()
        };
        Ok(RadiosityRenderer {
            draw,
            renderer,
            origin,
            made: Made::of(scene),
            plan,
            stats,
            pending: None,
            encode_scratch: None,
            ctx: ctx.clone(),
        })
    }

    pub fn stats(&self) -> &RenderStats {
        &self.stats
    }

    pub fn plan(&self) -> &FramePlan {
        &self.plan
    }

    pub fn context(&self) -> &Context {
        &self.ctx
    }

    /// Draws the solution from `scene`'s camera (which may have moved: no new solve).
    pub fn render_into(&mut self, scene: &Scene, out: &mut Pixels) -> Result<()> {
        if Made::of(scene) != self.made {
            return Err(Error::Scene {
                file: scene.source.clone(),
                key: "(scene)".into(),
                problem: "cannot draw this scene from the radiosity solution: its objects, materials, output or radiosity settings \
                          differ from those it was solved for (make a new renderer)"
                    .into(),
            });
        }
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
        self.renderer.clear = [bg[0], bg[1], bg[2], bg.get(3).copied().unwrap_or(1.0)];
        self.stats.prepare = t.elapsed();
        let t = Instant::now();
        self.renderer.render(&[&Display(&self.draw)])?;
        self.stats.render = t.elapsed();
        let t = Instant::now();
        let (w, h) = (self.plan.target.width, self.plan.target.height);
        let src = super::post::Source::Readback(self.renderer.readback());
        super::post::deliver(self.plan.post, (w, h), src, &mut self.encode_scratch, out)?;
        self.stats.readback = t.elapsed();
        if let Some(r) = &mut self.stats.radiosity {
            r.frames += 1;
            self.stats.triangles_drawn = r.report.patches as u64;
            self.stats.instances_drawn = scene.instance_count();
        }
        Ok(())
    }
}
