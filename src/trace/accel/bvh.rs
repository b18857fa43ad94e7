//! A bounding volume hierarchy over triangles, built on the CPU with a binned surface-area
//! heuristic and flattened depth-first into 32-byte nodes: the layout a compute shader walks.
//! `closest` and `any_hit` are the CPU traversal, the twin the GPU path is tested against.

use glam::Vec3;

use super::triangle::{self, Ray, TriangleHit};

/// SAH bins per axis.
const BINS: usize = 16;
/// A leaf holds at most this many triangles.
pub const MAX_LEAF: usize = 4;
/// Relative cost of a box test against a triangle test, for the SAH.
const TRAVERSAL_COST: f32 = 1.0;
/// Deep enough for any tree `build` makes (leaves stop splitting at depth 60).
const STACK: usize = 64;

/// One node, 32 bytes: its box, and either its two children (`count == 0`: the first child
/// is the next node, the second at `index`) or its triangles (`count` of them from `index`
/// in `Bvh::order`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Node {
    pub min: [f32; 3],
    pub index: u32,
    pub max: [f32; 3],
    pub count: u32,
}

const _: () = assert!(std::mem::size_of::<Node>() == 32);

#[derive(Debug, Clone)]
pub struct Bvh {
    pub nodes: Vec<Node>,
    /// Triangle indices in leaf order.
    pub order: Vec<u32>,
    /// The SAH cost of the tree (expected triangle tests plus weighted box tests per ray,
    /// relative to the root's area).
    pub sah_cost: f32,
    pub depth: u32,
}

/// A ray's closest hit: the triangle (its index in the input) and where.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    pub triangle: u32,
    pub t: f32,
    pub u: f32,
    pub v: f32,
}

#[derive(Clone, Copy)]
struct Aabb {
    min: Vec3,
    max: Vec3,
}

impl Aabb {
    const EMPTY: Aabb = Aabb { min: Vec3::splat(f32::INFINITY), max: Vec3::splat(f32::NEG_INFINITY) };

    fn union(self, o: Aabb) -> Aabb {
        Aabb { min: self.min.min(o.min), max: self.max.max(o.max) }
    }

    fn area(self) -> f32 {
        let d = (self.max - self.min).max(Vec3::ZERO);
        2.0 * (d.x * d.y + d.y * d.z + d.z * d.x)
    }
}

struct Prim {
    bounds: Aabb,
    centroid: Vec3,
    index: u32,
}

/// Builds the tree over `triangles` (vertex positions, three per triangle). Triangles with
/// non-finite vertices are left out: no ray can hit them.
pub fn build(triangles: &[[Vec3; 3]]) -> Bvh {
    let boxes: Vec<(Vec3, Vec3)> = triangles
        .iter()
        .map(
            |t| if t.iter().all(|v| v.is_finite()) { (t[0].min(t[1]).min(t[2]), t[0].max(t[1]).max(t[2])) } else { (Vec3::NAN, Vec3::NAN) },
        )
        .collect();
    build_boxes(&boxes)
}

/// Builds the tree over boxes (min, max): the top level over instances, and `build`'s
/// triangles. Boxes with non-finite corners are left out.
pub fn build_boxes(boxes: &[(Vec3, Vec3)]) -> Bvh {
    let mut prims: Vec<Prim> = boxes
        .iter()
        .enumerate()
        .filter(|(_, (lo, hi))| lo.is_finite() && hi.is_finite())
        .map(|(i, &(min, max))| {
            let b = Aabb { min, max };
            Prim { bounds: b, centroid: (b.min + b.max) * 0.5, index: i as u32 }
        })
        .collect();
    let mut nodes = Vec::with_capacity(2 * prims.len() / MAX_LEAF + 1);
    let mut depth = 0;
    let n = prims.len();
    split(&mut prims[..], 0, &mut nodes, 0, &mut depth);
    if n == 0 {
        nodes.clear();
        nodes.push(Node { min: [0.0; 3], index: 0, max: [0.0; 3], count: 0 });
    }
    let order = prims.iter().map(|p| p.index).collect();
    let root_area = nodes.first().map_or(1.0, |r| node_box(r).area()).max(f32::MIN_POSITIVE);
    let sah_cost = nodes.iter().map(|n| node_box(n).area() / root_area * if n.count > 0 { n.count as f32 } else { TRAVERSAL_COST }).sum();
    Bvh { nodes, order, sah_cost, depth }
}

fn node_box(n: &Node) -> Aabb {
    Aabb { min: Vec3::from(n.min), max: Vec3::from(n.max) }
}

/// Appends the subtree over `prims` (which start at `first` in the final order) and returns
/// its node index.
fn split(prims: &mut [Prim], first: usize, nodes: &mut Vec<Node>, level: u32, depth: &mut u32) -> usize {
    *depth = (*depth).max(level + 1);
    let bounds = prims.iter().fold(Aabb::EMPTY, |b, p| b.union(p.bounds));
    // Pad by a few ulps: a ray grazing a face stays inside (see `triangle::hit_box`).
    let pad = (bounds.max - bounds.min).abs().max(bounds.max.abs().max(bounds.min.abs())) * 4.0 * f32::EPSILON;
    let me = nodes.len();
    nodes.push(Node {
        min: (bounds.min - pad).to_array(),
        index: first as u32,
        max: (bounds.max + pad).to_array(),
        count: prims.len() as u32,
    });
    if prims.len() <= MAX_LEAF || level >= 60 {
        return me;
    }
    let Some((axis, at)) = best_split(prims, bounds) else { return me };
    let (c_min, c_max) = centroid_range(prims);
    let scale = BINS as f32 / (c_max[axis] - c_min[axis]);
    let bin = |p: &Prim| (((p.centroid[axis] - c_min[axis]) * scale) as usize).min(BINS - 1);
    // Partition: bins below `at` go left.
    let mut left = 0;
    for i in 0..prims.len() {
        if bin(&prims[i]) < at {
            prims.swap(i, left);
            left += 1;
        }
    }
    if left == 0 || left == prims.len() {
        return me;
    }
    nodes[me].count = 0;
    let (l, r) = prims.split_at_mut(left);
    split(l, first, nodes, level + 1, depth);
    let right = split(r, first + left, nodes, level + 1, depth);
    nodes[me].index = right as u32;
    me
}

fn centroid_range(prims: &[Prim]) -> (Vec3, Vec3) {
    prims.iter().fold((Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)), |(lo, hi), p| (lo.min(p.centroid), hi.max(p.centroid)))
}

/// The (axis, first right bin) of the cheapest binned split, if one beats a leaf.
fn best_split(prims: &[Prim], bounds: Aabb) -> Option<(usize, usize)> {
    let (c_min, c_max) = centroid_range(prims);
    let mut best: Option<(f32, usize, usize)> = None;
    for axis in 0..3 {
        let extent = c_max[axis] - c_min[axis];
        if !(extent > 0.0) {
            continue;
        }
        let scale = BINS as f32 / extent;
        let mut counts = [0u32; BINS];
        let mut boxes = [Aabb::EMPTY; BINS];
        for p in prims {
            let b = (((p.centroid[axis] - c_min[axis]) * scale) as usize).min(BINS - 1);
            counts[b] += 1;
            boxes[b] = boxes[b].union(p.bounds);
        }
        // Sweep from the right to know each suffix's area and count.
        let mut right_area = [0.0f32; BINS];
        let mut right_count = [0u32; BINS];
        let (mut acc, mut cnt) = (Aabb::EMPTY, 0);
        for b in (1..BINS).rev() {
            acc = acc.union(boxes[b]);
            cnt += counts[b];
            right_area[b] = acc.area();
            right_count[b] = cnt;
        }
        let (mut acc, mut cnt) = (Aabb::EMPTY, 0);
        for at in 1..BINS {
            acc = acc.union(boxes[at - 1]);
            cnt += counts[at - 1];
            if cnt == 0 || right_count[at] == 0 {
                continue;
            }
            let cost = acc.area() * cnt as f32 + right_area[at] * right_count[at] as f32;
            if best.is_none_or(|(c, _, _)| cost < c) {
                best = Some((cost, axis, at));
            }
        }
    }
    let (cost, axis, at) = best?;
    // A leaf costs its triangle tests; a split, a box test plus its children's expected tests.
    let leaf = prims.len() as f32;
    let split = TRAVERSAL_COST + cost / bounds.area().max(f32::MIN_POSITIVE);
    (split < leaf || prims.len() > 4 * MAX_LEAF).then_some((axis, at))
}

impl Bvh {
    /// The closest hit within (t_min, t_max) of `ray` among `triangles` (the ones built from).
    pub fn closest(&self, triangles: &[[Vec3; 3]], ray: &Ray, t_min: f32, t_max: f32) -> Option<Hit> {
        closest_in(&self.nodes, &self.order, triangles, ray, t_min, t_max)
    }

    /// Whether anything lies along `ray` within (t_min, t_max): shadow rays stop at the first.
    pub fn any_hit(&self, triangles: &[[Vec3; 3]], ray: &Ray, t_min: f32, t_max: f32) -> bool {
        any_hit_in(&self.nodes, &self.order, triangles, ray, t_min, t_max)
    }

    /// Visits the leaves' primitives that the ray may hit, nearer child first; `visit`
    /// returns true to stop, and may shorten `limit`.
    pub(crate) fn walk(&self, ray: &Ray, t_min: f32, limit: &mut f32, visit: impl FnMut(u32, &mut f32) -> bool) {
        walk(&self.nodes, &self.order, ray, t_min, limit, visit);
    }
}

/// A node of a flattened binary tree: its bounding volume, and either two children (the
/// first next, the second at `index`) or `count` primitives from `index` in the order.
pub(crate) trait TreeNode {
    fn index(&self) -> u32;
    fn count(&self) -> u32;
    /// Where the ray enters the volume, if within (t_min, t_max).
    fn enter(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<f32>;
}

impl TreeNode for Node {
    fn index(&self) -> u32 {
        self.index
    }
    fn count(&self) -> u32 {
        self.count
    }
    fn enter(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<f32> {
        triangle::hit_box(ray, Vec3::from(self.min), Vec3::from(self.max), t_min, t_max)
    }
}

/// The traversal every tree shares (boxes or spheres), as the compute shader does it: a
/// short stack, the nearer child first, and a popped subtree skipped when the ray can no
/// longer reach it.
pub(crate) fn walk<N: TreeNode>(
    nodes: &[N],
    order: &[u32],
    ray: &Ray,
    t_min: f32,
    limit: &mut f32,
    mut visit: impl FnMut(u32, &mut f32) -> bool,
) {
    if order.is_empty() {
        return;
    }
    let mut stack = [0u32; STACK];
    let mut top = 0;
    let mut node = 0usize;
    loop {
        let n = &nodes[node];
        if n.count() > 0 {
            for &prim in &order[n.index() as usize..(n.index() + n.count()) as usize] {
                if visit(prim, limit) {
                    return;
                }
            }
        } else {
            let (a, b) = (node + 1, n.index() as usize);
            match (nodes[a].enter(ray, t_min, *limit), nodes[b].enter(ray, t_min, *limit)) {
                (Some(ta), Some(tb)) => {
                    let (near, far) = if ta <= tb { (a, b) } else { (b, a) };
                    stack[top] = far as u32;
                    top += 1;
                    node = near;
                    continue;
                }
                (Some(_), None) => {
                    node = a;
                    continue;
                }
                (None, Some(_)) => {
                    node = b;
                    continue;
                }
                (None, None) => {}
            }
        }
        // Pop the next subtree that the ray can still reach.
        loop {
            if top == 0 {
                return;
            }
            top -= 1;
            let i = stack[top] as usize;
            if nodes[i].enter(ray, t_min, *limit).is_some() {
                node = i;
                break;
            }
        }
    }
}

/// The closest triangle hit in a tree of any node kind.
pub(crate) fn closest_in<N: TreeNode>(
    nodes: &[N],
    order: &[u32],
    triangles: &[[Vec3; 3]],
    ray: &Ray,
    t_min: f32,
    t_max: f32,
) -> Option<Hit> {
    let mut best: Option<Hit> = None;
    let mut limit = t_max;
    walk(nodes, order, ray, t_min, &mut limit, |i, limit| {
        let [a, b, c] = triangles[i as usize];
        if let Some(TriangleHit { t, u, v }) = triangle::intersect(ray, a, b, c, t_min, *limit) {
            *limit = t;
            best = Some(Hit { triangle: i, t, u, v });
        }
        false
    });
    best
}

/// Whether any triangle of a tree lies along the ray: stops at the first.
pub(crate) fn any_hit_in<N: TreeNode>(nodes: &[N], order: &[u32], triangles: &[[Vec3; 3]], ray: &Ray, t_min: f32, t_max: f32) -> bool {
    let mut found = false;
    let mut limit = t_max;
    walk(nodes, order, ray, t_min, &mut limit, |i, limit| {
        let [a, b, c] = triangles[i as usize];
        found = triangle::intersect(ray, a, b, c, t_min, *limit).is_some();
        found
    });
    found
}
