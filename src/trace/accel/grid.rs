//! A uniform grid over a mesh's triangles (space partitioning), walked cell by cell along the
//! ray with 3D-DDA (Amanatides and Woo 1987). A triangle is listed in every cell its padded
//! box overlaps; a hit counts only once the walk has reached the cell it lies in, so the
//! first one accepted is the closest.

use glam::{UVec3, Vec3};

use super::bvh::Hit;
use super::triangle::{self, Ray, TriangleHit};

/// Triangles per cell the resolution aims at (Cleary and Wyvill's density).
const DENSITY: f32 = 2.0;
/// Cells along one axis at most.
const MAX_CELLS: u32 = 256;

#[derive(Debug, Clone)]
pub struct Grid {
    pub min: Vec3,
    pub cell: Vec3,
    pub dims: UVec3,
    /// Cell c's triangles are `items[cell_start[c]..cell_start[c + 1]]`; cells x fastest.
    pub cell_start: Vec<u32>,
    pub items: Vec<u32>,
}

fn padded_box(t: &[Vec3; 3], pad: f32) -> (Vec3, Vec3) {
    (t[0].min(t[1]).min(t[2]) - pad, t[0].max(t[1]).max(t[2]) + pad)
}

pub fn build(triangles: &[[Vec3; 3]]) -> Grid {
    let finite: Vec<u32> = (0..triangles.len() as u32).filter(|&i| triangles[i as usize].iter().all(|v| v.is_finite())).collect();
    let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    for &i in &finite {
        let (a, b) = padded_box(&triangles[i as usize], 0.0);
        (lo, hi) = (lo.min(a), hi.max(b));
    }
    if finite.is_empty() {
        return Grid { min: Vec3::ZERO, cell: Vec3::ONE, dims: UVec3::ONE, cell_start: vec![0, 0], items: Vec::new() };
    }
    let extent = hi - lo;
    // A pad of a few ulps of the scene's size: a triangle on a cell wall is listed on both
    // sides, and a flat mesh still has cells of non-zero size.
    let pad = extent.max_element().max(lo.abs().max(hi.abs()).max_element()) * 1e-6 + f32::MIN_POSITIVE;
    let (lo, hi) = (lo - pad, hi + pad);
    let extent = hi - lo;
    let volume = extent.x * extent.y * extent.z;
    let k = (DENSITY * finite.len() as f32 / volume).cbrt();
    let dims = (extent * k).ceil().as_uvec3().clamp(UVec3::ONE, UVec3::splat(MAX_CELLS));
    let cell = extent / dims.as_vec3();
    let cell_of = |p: Vec3| ((p - lo) / cell).floor().as_ivec3().clamp(glam::IVec3::ZERO, dims.as_ivec3() - 1).as_uvec3();
    let index = |c: UVec3| (c.x + dims.x * (c.y + dims.y * c.z)) as usize;
    let cells = (dims.x * dims.y * dims.z) as usize;
    let mut counts = vec![0u32; cells + 1];
    let each_cell = |t: u32, f: &mut dyn FnMut(usize)| {
        let (a, b) = padded_box(&triangles[t as usize], pad);
        let (c0, c1) = (cell_of(a), cell_of(b));
        for z in c0.z..=c1.z {
            for y in c0.y..=c1.y {
                for x in c0.x..=c1.x {
                    f(index(UVec3::new(x, y, z)));
                }
            }
        }
    };
    for &t in &finite {
        each_cell(t, &mut |c| counts[c + 1] += 1);
    }
    for c in 0..cells {
        counts[c + 1] += counts[c];
    }
    let mut items = vec![0u32; counts[cells] as usize];
    let mut fill = counts.clone();
    for &t in &finite {
        each_cell(t, &mut |c| {
            items[fill[c] as usize] = t;
            fill[c] += 1;
        });
    }
    Grid { min: lo, cell, dims, cell_start: counts, items }
}

impl Grid {
    pub fn max(&self) -> Vec3 {
        self.min + self.cell * self.dims.as_vec3()
    }

    /// Walks the cells the ray crosses within (t_min, t_max); `visit(cell, exit)` gets each
    /// cell's index and the t where the ray leaves it, and returns true to stop.
    fn walk(&self, ray: &Ray, t_min: f32, t_max: f32, mut visit: impl FnMut(usize, f32) -> bool) {
        let Some(enter) = triangle::hit_box(ray, self.min, self.max(), t_min, t_max) else { return };
        let p = ray.at(enter);
        let dims = self.dims.as_ivec3();
        let mut c = ((p - self.min) / self.cell).floor().as_ivec3().clamp(glam::IVec3::ZERO, dims - 1);
        let step = glam::IVec3::new(sign(ray.dir.x), sign(ray.dir.y), sign(ray.dir.z));
        let next_wall = |c: glam::IVec3, axis: usize| {
            let wall = self.min[axis] + self.cell[axis] * (c[axis] + (step[axis] > 0) as i32) as f32;
            if step[axis] == 0 {
                f32::INFINITY
            } else {
                (wall - ray.origin[axis]) * ray.inv_dir[axis]
            }
        };
        let mut t_next = Vec3::new(next_wall(c, 0), next_wall(c, 1), next_wall(c, 2));
        let delta = (self.cell * ray.inv_dir).abs();
        loop {
            let axis = if t_next.x <= t_next.y && t_next.x <= t_next.z {
                0
            } else if t_next.y <= t_next.z {
                1
            } else {
                2
            };
            let exit = t_next[axis];
            let cell = (c.x + dims.x * (c.y + dims.y * c.z)) as usize;
            if visit(cell, exit) || exit >= t_max {
                return;
            }
            c[axis] += step[axis];
            if c[axis] < 0 || c[axis] >= dims[axis] {
                return;
            }
            t_next[axis] += delta[axis];
        }
    }

    fn cell_items(&self, cell: usize) -> &[u32] {
        &self.items[self.cell_start[cell] as usize..self.cell_start[cell + 1] as usize]
    }

    pub fn closest(&self, triangles: &[[Vec3; 3]], ray: &Ray, t_min: f32, t_max: f32) -> Option<Hit> {
        let mut best: Option<Hit> = None;
        self.walk(ray, t_min, t_max, |cell, exit| {
            for &i in self.cell_items(cell) {
                let [a, b, c] = triangles[i as usize];
                let limit = best.map_or(t_max, |h| h.t);
                if let Some(TriangleHit { t, u, v }) = triangle::intersect(ray, a, b, c, t_min, limit) {
                    best = Some(Hit { triangle: i, t, u, v });
                }
            }
            // A hit beyond this cell's exit may be passed by a nearer one in a later cell.
            best.is_some_and(|h| h.t <= exit * (1.0 + 4.0 * f32::EPSILON))
        });
        best
    }

    pub fn any_hit(&self, triangles: &[[Vec3; 3]], ray: &Ray, t_min: f32, t_max: f32) -> bool {
        let mut found = false;
        self.walk(ray, t_min, t_max, |cell, _| {
            found = self.cell_items(cell).iter().any(|&i| {
                let [a, b, c] = triangles[i as usize];
                triangle::intersect(ray, a, b, c, t_min, t_max).is_some()
            });
            found
        });
        found
    }
}

fn sign(x: f32) -> i32 {
    if x > 0.0 {
        1
    } else if x < 0.0 {
        -1
    } else {
        0
    }
}
