//! A hierarchy of bounding spheres: the BVH's tree with each node's box replaced by a sphere
//! around every vertex below it. A sphere test is cheaper than a slab test but bounds worse;
//! the statistics and benchmarks show which wins. Same 32-byte nodes, same traversal.

use glam::Vec3;

use super::bvh::{self, Bvh, Hit, TreeNode};
use super::triangle::Ray;

/// One node, 32 bytes: the sphere, and children or triangles as in `bvh::Node`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct SphereNode {
    pub center: [f32; 3],
    pub index: u32,
    pub radius: f32,
    pub count: u32,
    pub pad: [u32; 2],
}

const _: () = assert!(std::mem::size_of::<SphereNode>() == 32);

#[derive(Debug, Clone)]
pub struct Spheres {
    pub nodes: Vec<SphereNode>,
    pub order: Vec<u32>,
    /// The SAH cost of the box tree the spheres were fitted to.
    pub sah_cost: f32,
}

impl TreeNode for SphereNode {
    fn index(&self) -> u32 {
        self.index
    }
    fn count(&self) -> u32 {
        self.count
    }
    fn enter(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<f32> {
        hit_sphere(ray, Vec3::from(self.center), self.radius, t_min, t_max)
    }
}

/// Where the ray enters the sphere (clamped to t_min), if it meets it within (t_min, t_max).
/// The closest approach is found first and the chord from there, which keeps the
/// cancellation of the textbook quadratic out of rays that start far away.
pub fn hit_sphere(ray: &Ray, center: Vec3, radius: f32, t_min: f32, t_max: f32) -> Option<f32> {
    let oc = center - ray.origin;
    let dd = ray.dir.dot(ray.dir);
    let b = oc.dot(ray.dir) / dd;
    let q = oc - ray.dir * b;
    let miss2 = radius * radius - q.dot(q);
    if !(miss2 >= 0.0) {
        return None;
    }
    let h = (miss2 / dd).sqrt();
    let (t0, t1) = (b - h, b + h);
    (t1 >= t_min && t0 <= t_max).then_some(t0.max(t_min))
}

/// Builds the sphere tree on the BVH's topology over the same triangles (taking its order).
pub fn build(triangles: &[[Vec3; 3]], tree: Bvh) -> Spheres {
    let n = tree.nodes.len();
    // Each subtree's triangles are contiguous in the order: find each node's range bottom-up
    // (children come after their parent).
    let mut range = vec![(0u32, 0u32); n];
    for i in (0..n).rev() {
        let node = &tree.nodes[i];
        range[i] = if node.count > 0 || tree.order.is_empty() {
            (node.index, node.index + node.count)
        } else {
            let (a, b) = (range[i + 1], range[node.index as usize]);
            (a.0.min(b.0), a.1.max(b.1))
        };
    }
    let nodes = tree
        .nodes
        .iter()
        .zip(&range)
        .map(|(node, &(lo, hi))| {
            let center = (Vec3::from(node.min) + Vec3::from(node.max)) * 0.5;
            let far = tree.order[lo as usize..hi as usize]
                .iter()
                .flat_map(|&t| triangles[t as usize])
                .map(|v| v.distance(center))
                .fold(0.0f32, f32::max);
            // Padded by a few ulps of the distances involved, as the boxes are.
            let radius = far * (1.0 + 8.0 * f32::EPSILON) + center.abs().max_element() * 4.0 * f32::EPSILON;
            SphereNode { center: center.to_array(), index: node.index, radius, count: node.count, pad: [0; 2] }
        })
        .collect();
    Spheres { nodes, order: tree.order, sah_cost: tree.sah_cost }
}

impl Spheres {
    pub fn closest(&self, triangles: &[[Vec3; 3]], ray: &Ray, t_min: f32, t_max: f32) -> Option<Hit> {
        bvh::closest_in(&self.nodes, &self.order, triangles, ray, t_min, t_max)
    }

    pub fn any_hit(&self, triangles: &[[Vec3; 3]], ray: &Ray, t_min: f32, t_max: f32) -> bool {
        bvh::any_hit_in(&self.nodes, &self.order, triangles, ray, t_min, t_max)
    }
}
