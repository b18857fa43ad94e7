//! Two levels: one bottom-level structure per mesh in object space (a BVH, a sphere tree or
//! a grid), and a top-level BVH over the instances' world boxes. A ray reaching an instance
//! is moved into its object space (the direction is not renormalized, so t stays the same),
//! so a thousand instances of a mesh cost one mesh's structure.

use glam::{Affine3A, Vec3};

use super::bvh::{self, Bvh, Hit};
use super::grid::{self, Grid};
use super::spheres::{self, Spheres};
use super::triangle::Ray;
use crate::scene::Acceleration;

/// A mesh's bottom-level structure.
#[derive(Debug, Clone)]
pub enum Blas {
    Bvh(Bvh),
    Spheres(Spheres),
    Grid(Grid),
}

impl Blas {
    pub fn build(kind: Acceleration, triangles: &[[Vec3; 3]]) -> Blas {
        match kind {
            Acceleration::Bvh => Blas::Bvh(bvh::build(triangles)),
            Acceleration::Spheres => Blas::Spheres(spheres::build(triangles, bvh::build(triangles))),
            Acceleration::Grid => Blas::Grid(grid::build(triangles)),
        }
    }

    pub fn closest(&self, triangles: &[[Vec3; 3]], ray: &Ray, t_min: f32, t_max: f32) -> Option<Hit> {
        match self {
            Blas::Bvh(b) => b.closest(triangles, ray, t_min, t_max),
            Blas::Spheres(s) => s.closest(triangles, ray, t_min, t_max),
            Blas::Grid(g) => g.closest(triangles, ray, t_min, t_max),
        }
    }

    pub fn any_hit(&self, triangles: &[[Vec3; 3]], ray: &Ray, t_min: f32, t_max: f32) -> bool {
        match self {
            Blas::Bvh(b) => b.any_hit(triangles, ray, t_min, t_max),
            Blas::Spheres(s) => s.any_hit(triangles, ray, t_min, t_max),
            Blas::Grid(g) => g.any_hit(triangles, ray, t_min, t_max),
        }
    }

    /// Bytes the structure takes on the GPU (nodes or cells and their lists, not triangles).
    pub fn bytes(&self) -> u64 {
        match self {
            Blas::Bvh(b) => (b.nodes.len() * 32) as u64,
            Blas::Spheres(s) => (s.nodes.len() * 32) as u64,
            Blas::Grid(g) => ((g.cell_start.len() + g.items.len()) * 4) as u64,
        }
    }

    /// The triangle order the GPU stores them in (leaf order for trees, input order for grids).
    pub fn order(&self) -> Option<&[u32]> {
        match self {
            Blas::Bvh(b) => Some(&b.order),
            Blas::Spheres(s) => Some(&s.order),
            Blas::Grid(_) => None,
        }
    }
}

/// A mesh: its triangles (object space) and their structure.
#[derive(Debug, Clone)]
pub struct MeshAccel {
    pub triangles: Vec<[Vec3; 3]>,
    pub blas: Blas,
}

/// A placed mesh: object to (camera-relative) world, and back.
#[derive(Debug, Clone, Copy)]
pub struct Instance {
    pub mesh: u32,
    pub to_world: Affine3A,
    pub to_object: Affine3A,
}

/// A ray's closest hit in the scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SceneHit {
    pub instance: u32,
    pub hit: Hit,
}

#[derive(Debug, Clone)]
pub struct TwoLevel {
    pub meshes: Vec<MeshAccel>,
    pub instances: Vec<Instance>,
    pub top: Bvh,
}

/// An instance's world box: its mesh's object box through the transform.
fn world_box(mesh: &MeshAccel, to_world: &Affine3A) -> (Vec3, Vec3) {
    let (lo, hi) = mesh
        .triangles
        .iter()
        .flatten()
        .filter(|v| v.is_finite())
        .fold((Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)), |(lo, hi), v| (lo.min(*v), hi.max(*v)));
    if !(lo.cmple(hi).all()) {
        return (Vec3::NAN, Vec3::NAN);
    }
    // The eight corners, transformed.
    (0..8).fold((Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)), |(a, b), i| {
        let corner =
            Vec3::new(if i & 1 == 0 { lo.x } else { hi.x }, if i & 2 == 0 { lo.y } else { hi.y }, if i & 4 == 0 { lo.z } else { hi.z });
        let p = to_world.transform_point3(corner);
        (a.min(p), b.max(p))
    })
}

impl TwoLevel {
    pub fn new(meshes: Vec<MeshAccel>, instances: Vec<Instance>) -> TwoLevel {
        let top = Self::top_level(&meshes, &instances);
        TwoLevel { meshes, instances, top }
    }

    /// The top level over instances; rebuilt when only transforms change (the meshes'
    /// structures stay).
    pub fn top_level(meshes: &[MeshAccel], instances: &[Instance]) -> Bvh {
        let boxes: Vec<(Vec3, Vec3)> = instances.iter().map(|i| world_box(&meshes[i.mesh as usize], &i.to_world)).collect();
        bvh::build_boxes(&boxes)
    }

    fn local(ray: &Ray, inst: &Instance) -> Option<Ray> {
        Ray::new(inst.to_object.transform_point3(ray.origin), inst.to_object.transform_vector3(ray.dir))
    }

    pub fn closest(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<SceneHit> {
        let mut best = None;
        let mut limit = t_max;
        self.top.walk(ray, t_min, &mut limit, |i, limit| {
            let inst = &self.instances[i as usize];
            let mesh = &self.meshes[inst.mesh as usize];
            if let Some(hit) = Self::local(ray, inst).and_then(|r| mesh.blas.closest(&mesh.triangles, &r, t_min, *limit)) {
                *limit = hit.t;
                best = Some(SceneHit { instance: i, hit });
            }
            false
        });
        best
    }

    pub fn any_hit(&self, ray: &Ray, t_min: f32, t_max: f32) -> bool {
        let mut found = false;
        let mut limit = t_max;
        self.top.walk(ray, t_min, &mut limit, |i, _| {
            let inst = &self.instances[i as usize];
            let mesh = &self.meshes[inst.mesh as usize];
            found = Self::local(ray, inst).is_some_and(|r| mesh.blas.any_hit(&mesh.triangles, &r, t_min, t_max));
            found
        });
        found
    }
}
