//! A scene as the ray tracer sees it: one bottom-level structure per mesh that an object
//! uses (object space, built once), the instances placed camera-relative (f64 world space
//! minus the eye, then f32, as the rasterizer does), and the top level over them, rebuilt
//! when only transforms change. `GpuArrays` is the same data as the shaders' buffers hold.

use std::time::{Duration, Instant};

use glam::{Affine3A, DMat4, Vec3};

use super::accel::{Blas, Bvh, Instance, MeshAccel, TwoLevel};
use crate::scene::{Acceleration, Scene, ShadingModel};

/// `TraceInstance` in `trace.glsl`: 112 bytes.
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub struct InstanceGpu {
    pub to_world: [[f32; 4]; 3],
    pub to_object: [[f32; 4]; 3],
    /// Mesh, material, shading model, 0.
    pub info: [u32; 4],
}

/// `TraceMesh` in `trace.glsl`: 64 bytes.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub struct MeshGpu {
    /// First node, first triangle, first grid word, 0.
    pub offsets: [u32; 4],
    pub grid_min: [f32; 4],
    pub grid_cell: [f32; 4],
    pub grid_dims: [u32; 4],
}

/// The buffers uploaded once: bottom-level nodes (32 bytes each), triangles (3 x vec4) and
/// their vertex normals (3 x vec4) in the structures' order, the meshes, the grid words.
#[derive(Debug, Default)]
pub struct GpuArrays {
    pub nodes: Vec<[f32; 8]>,
    pub triangles: Vec<[[f32; 4]; 3]>,
    pub shading: Vec<[[f32; 4]; 3]>,
    pub meshes: Vec<MeshGpu>,
    pub grid: Vec<u32>,
}

pub struct TraceScene {
    pub accel: TwoLevel,
    /// Scene mesh index -> structure index (`None` for meshes no object uses).
    pub mesh_of: Vec<Option<u32>>,
    /// Per instance (scene order): material and shading model.
    pub materials: Vec<(u32, u32)>,
    pub kind: Acceleration,
    pub build_time: Duration,
}

/// The shading model the tracer evaluates: Gouraud lights vertices, which a ray hit does not
/// have, so it is Phong per hit.
fn traced_model(m: ShadingModel) -> u32 {
    match m {
        ShadingModel::Gouraud => ShadingModel::Phong.id(),
        m => m.id(),
    }
}

fn affine(m: &DMat4) -> Affine3A {
    Affine3A::from_mat4(m.as_mat4())
}

impl TraceScene {
    pub fn build(scene: &Scene, kind: Acceleration) -> TraceScene {
        let t = Instant::now();
        let mut mesh_of = vec![None; scene.meshes.len()];
        let mut meshes = Vec::new();
        for o in &scene.objects {
            if mesh_of[o.mesh].is_none() {
                let m = &scene.meshes[o.mesh];
                let triangles: Vec<[Vec3; 3]> =
                    m.indices.chunks_exact(3).map(|t| [0, 1, 2].map(|k| Vec3::from(m.positions[t[k] as usize]))).collect();
                meshes.push(MeshAccel { blas: Blas::build(kind, &triangles), triangles });
                mesh_of[o.mesh] = Some(meshes.len() as u32 - 1);
            }
        }
        let materials = scene
            .objects
            .iter()
            .flat_map(|o| {
                std::iter::repeat_n((o.material as u32, traced_model(scene.materials[o.material].desc.model)), o.transforms.len())
            })
            .collect();
        let mut s = TraceScene { accel: TwoLevel::new(meshes, Vec::new()), mesh_of, materials, kind, build_time: Duration::ZERO };
        s.place(scene);
        s.build_time = t.elapsed();
        s
    }

    /// Places the instances for `scene`'s camera and transforms and rebuilds the top level
    /// (the meshes' structures stay).
    pub fn place(&mut self, scene: &Scene) {
        let to_rel = DMat4::from_translation(-scene.camera.eye);
        self.accel.instances.clear();
        for o in &scene.objects {
            let mesh = self.mesh_of[o.mesh].unwrap_or(0);
            for t in &o.transforms {
                let m = to_rel * *t;
                // The inverse in f64, then f32: exact to f32 rounding even for far-off scenes.
                self.accel.instances.push(Instance { mesh, to_world: affine(&m), to_object: affine(&m.inverse()) });
            }
        }
        self.accel.top = TwoLevel::top_level(&self.accel.meshes, &self.accel.instances);
    }

    pub fn top(&self) -> &Bvh {
        &self.accel.top
    }

    /// The instances in the top level's leaf order (the order the shader reads them in).
    pub fn instances_gpu(&self) -> Vec<InstanceGpu> {
        let rows = |a: &Affine3A| {
            let m = glam::Mat4::from(*a).transpose();
            [m.x_axis.to_array(), m.y_axis.to_array(), m.z_axis.to_array()]
        };
        let mut out: Vec<InstanceGpu> = self
            .accel
            .top
            .order
            .iter()
            .map(|&i| {
                let inst = &self.accel.instances[i as usize];
                let (material, model) = self.materials[i as usize];
                InstanceGpu { to_world: rows(&inst.to_world), to_object: rows(&inst.to_object), info: [inst.mesh, material, model, 0] }
            })
            .collect();
        if out.is_empty() {
            out.push(bytemuck::Zeroable::zeroed());
        }
        out
    }

    /// The top-level nodes as the shader reads them.
    pub fn top_nodes(&self) -> Vec<[f32; 8]> {
        self.accel.top.nodes.iter().map(|n| bytemuck::cast(*n)).collect()
    }

    /// Instance `slot` of the shader's order -> scene instance index (for tests).
    pub fn instance_of_slot(&self, slot: u32) -> Option<u32> {
        self.accel.top.order.get(slot as usize).copied()
    }

    /// The scene mesh that structure `structure` was built from.
    pub fn source_mesh(&self, structure: u32) -> usize {
        self.mesh_of.iter().position(|s| *s == Some(structure)).unwrap_or(0)
    }

    /// The bottom levels, triangles, normals and grids, packed.
    pub fn arrays(&self, scene: &Scene) -> GpuArrays {
        let mut a = GpuArrays::default();
        for (mi, m) in self.accel.meshes.iter().enumerate() {
            let mesh = &scene.meshes[self.source_mesh(mi as u32)];
            let mut g = MeshGpu { offsets: [a.nodes.len() as u32, a.triangles.len() as u32, a.grid.len() as u32, 0], ..Default::default() };
            match &m.blas {
                Blas::Bvh(b) => a.nodes.extend(b.nodes.iter().map(|n| bytemuck::cast::<_, [f32; 8]>(*n))),
                Blas::Spheres(s) => a.nodes.extend(s.nodes.iter().map(|n| bytemuck::cast::<_, [f32; 8]>(*n))),
                Blas::Grid(grid) => {
                    g.grid_min = grid.min.extend(0.0).to_array();
                    g.grid_cell = grid.cell.extend(0.0).to_array();
                    g.grid_dims = [grid.dims.x, grid.dims.y, grid.dims.z, 0];
                    a.grid.extend(&grid.cell_start);
                    a.grid.extend(&grid.items);
                }
            }
            let order: Vec<u32> = match m.blas.order() {
                Some(o) => o.to_vec(),
                None => (0..m.triangles.len() as u32).collect(),
            };
            for &t in &order {
                let tri = m.triangles[t as usize];
                a.triangles.push(tri.map(|v| v.extend(0.0).to_array()));
                let idx = &mesh.indices[3 * t as usize..3 * t as usize + 3];
                a.shading.push([0, 1, 2].map(|k| {
                    let n = mesh.normals.get(idx[k] as usize).copied().unwrap_or([0.0; 3]);
                    [n[0], n[1], n[2], 0.0]
                }));
            }
            a.meshes.push(g);
        }
        if a.nodes.is_empty() {
            a.nodes.push([0.0; 8]);
        }
        if a.grid.is_empty() {
            a.grid.push(0);
        }
        if a.triangles.is_empty() {
            a.triangles.push([[0.0; 4]; 3]);
            a.shading.push([[0.0; 4]; 3]);
        }
        a
    }

    /// Bytes of the structures on the GPU (nodes or grids, not triangles).
    pub fn structure_bytes(&self) -> u64 {
        self.accel.meshes.iter().map(|m| m.blas.bytes()).sum::<u64>() + (self.accel.top.nodes.len() * 32) as u64
    }

    pub fn node_count(&self) -> usize {
        self.accel
            .meshes
            .iter()
            .map(|m| match &m.blas {
                Blas::Bvh(b) => b.nodes.len(),
                Blas::Spheres(s) => s.nodes.len(),
                Blas::Grid(g) => (g.dims.x * g.dims.y * g.dims.z) as usize,
            })
            .sum::<usize>()
            + self.accel.top.nodes.len()
    }

    /// The bottom levels' SAH cost, summed (0 for grids).
    pub fn sah_cost(&self) -> f32 {
        self.accel
            .meshes
            .iter()
            .map(|m| match &m.blas {
                Blas::Bvh(b) => b.sah_cost,
                Blas::Spheres(s) => s.sah_cost,
                Blas::Grid(_) => 0.0,
            })
            .sum()
    }

    pub fn triangle_count(&self) -> usize {
        self.accel.meshes.iter().map(|m| m.triangles.len()).sum()
    }
}
