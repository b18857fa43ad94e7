//! The rule `shaders/patch.tesc` cuts bicubic patches by, on the CPU: what the statistics
//! report (patches drawn and culled, triangles made) and what the tests and benchmarks hold
//! the GPU to. Pure functions, f32 as on the GPU.

use glam::{Mat4, Vec2, Vec3, Vec4};

/// The frame's settings, as `Frame.tessellation` carries them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LevelRule {
    /// The most a cut edge may stray from the patch on screen, pixels; `None`: each mesh's
    /// uniform level.
    pub target_px: Option<f32>,
    pub max_level: f32,
    pub viewport: Vec2,
    pub cull: bool,
}

/// Outer levels (Vulkan's edge order: u = 0, v = 0, u = 1, v = 1) and inner (u, v).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PatchLevels {
    pub outer: [f32; 4],
    pub inner: [f32; 2],
}

fn pixels(c: Vec4, viewport: Vec2) -> Vec2 {
    (Vec2::new(c.x, c.y) / c.w * 0.5 + 0.5) * viewport
}

fn edge_level(e: [Vec4; 4], uniform: f32, rule: &LevelRule) -> f32 {
    let Some(target) = rule.target_px else { return uniform.clamp(1.0, rule.max_level) };
    if e.iter().map(|c| c.w).fold(f32::INFINITY, f32::min) <= 1e-6 {
        return rule.max_level;
    }
    let p = e.map(|c| pixels(c, rule.viewport));
    let d2 = ((p[0] + p[2]) - 2.0 * p[1]).length().max(((p[1] + p[3]) - 2.0 * p[2]).length());
    (0.75 * d2 / target).sqrt().ceil().clamp(1.0, rule.max_level)
}

/// The levels of one patch, its 16 control points in clip space; `None` when culled.
pub fn levels(clip: &[Vec4; 16], uniform: f32, rule: &LevelRule) -> Option<PatchLevels> {
    let all = |f: &dyn Fn(&Vec4) -> bool| clip.iter().all(f);
    let outside = all(&|c| c.x < -c.w)
        || all(&|c| c.x > c.w)
        || all(&|c| c.y < -c.w)
        || all(&|c| c.y > c.w)
        || all(&|c| c.z < 0.0)
        || all(&|c| c.z > c.w);
    if rule.cull && outside {
        return None;
    }
    let e = |a: usize, b: usize, c: usize, d: usize| edge_level([clip[a], clip[b], clip[c], clip[d]], uniform, rule);
    let outer = [e(0, 4, 8, 12), e(0, 1, 2, 3), e(3, 7, 11, 15), e(12, 13, 14, 15)];
    let rows = e(4, 5, 6, 7).max(e(8, 9, 10, 11));
    let columns = e(1, 5, 9, 13).max(e(2, 6, 10, 14));
    Some(PatchLevels { outer, inner: [outer[1].max(outer[3]).max(rows), outer[0].max(outer[2]).max(columns)] })
}

/// Triangles the tessellator makes of a quad at these (integer, equal-spacing) levels, by
/// the Vulkan rule: all ones is two triangles; else an inner level of 1 counts as 2, the
/// inner (a - 2) x (b - 2) grid is two triangles a cell, and the ring between each outer
/// edge (n pieces) and the inner edge facing it (m pieces) is n + m triangles.
pub fn triangles(l: &PatchLevels) -> u64 {
    if l.outer.iter().chain(&l.inner).all(|x| *x <= 1.0) {
        return 2;
    }
    let (a, b) = (l.inner[0].max(2.0) as u64, l.inner[1].max(2.0) as u64);
    let o = l.outer.map(|x| x as u64);
    2 * (a - 2) * (b - 2) + (o[1] + o[3] + 2 * (a - 2)) + (o[0] + o[2] + 2 * (b - 2))
}

/// Patches drawn, patches culled, triangles made, for control points `points` (16 a
/// patch, object space) placed by `clip_from_object`.
pub fn count(points: &[[f32; 3]], clip_from_object: Mat4, uniform: u32, rule: &LevelRule) -> (u64, u64, u64) {
    let (mut drawn, mut culled, mut tris) = (0, 0, 0);
    for patch in points.chunks_exact(16) {
        let clip: [Vec4; 16] = std::array::from_fn(|i| clip_from_object * Vec3::from(patch[i]).extend(1.0));
        match levels(&clip, uniform as f32, rule) {
            Some(l) => {
                drawn += 1;
                tris += triangles(&l);
            }
            None => culled += 1,
        }
    }
    (drawn, culled, tris)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rule(target: Option<f32>) -> LevelRule {
        LevelRule { target_px: target, max_level: 64.0, viewport: Vec2::new(200.0, 100.0), cull: true }
    }

    /// A square patch facing the camera at depth w = 1, filling x, y in [-0.5, 0.5], its
    /// inner control points of every row pushed up by `bulge` (NDC units).
    fn square(offset: f32, bulge: f32) -> [Vec4; 16] {
        std::array::from_fn(|k| {
            let (i, j) = ((k / 4) as f32, (k % 4) as f32);
            let up = if j == 1.0 || j == 2.0 { bulge } else { 0.0 };
            Vec4::new(-0.5 + j / 3.0 + offset, -0.5 + i / 3.0 + up, 0.5, 1.0)
        })
    }

    #[test]
    fn triangle_counts_follow_the_quad_rule() {
        let at = |o: [f32; 4], i: [f32; 2]| triangles(&PatchLevels { outer: o, inner: i });
        assert_eq!(at([1.0; 4], [1.0; 2]), 2);
        // Uniform level n: the inner (n-2)^2 grid plus rings: 2 n^2 in all.
        for n in [2.0, 3.0, 8.0, 64.0] {
            assert_eq!(at([n; 4], [n; 2]), (2.0 * n * n) as u64, "{n}");
        }
        // Inner 4 x 1 (counted as 4 x 2): no inner grid; rings 4 + 4 + 2 + 2 along u, 1 + 1 along v.
        assert_eq!(at([1.0, 4.0, 1.0, 4.0], [4.0, 1.0]), 14);
    }

    #[test]
    fn adaptive_levels_follow_curvature_on_screen_and_culling_is_by_the_hull() {
        // Flat: one piece is exact. Rows bulged by 0.2 NDC = 10 px (of 100 px height): the
        // second difference is 10 px, so sqrt(0.75 * 10 / 0.5) = 3.87 -> 4 pieces along u,
        // for the outer rows too; the columns stay straight.
        let flat = levels(&square(0.0, 0.0), 8.0, &rule(Some(0.5))).unwrap();
        assert_eq!((flat.outer, flat.inner), ([1.0; 4], [1.0; 2]));
        let l = levels(&square(0.0, 0.2), 8.0, &rule(Some(0.5))).unwrap();
        assert_eq!(l.outer, [1.0, 4.0, 1.0, 4.0]);
        assert_eq!(l.inner, [4.0, 1.0]);
        // A quarter of the tolerance: twice the pieces.
        assert_eq!(levels(&square(0.0, 0.2), 8.0, &rule(Some(0.125))).unwrap().outer[1], 8.0);
        let u = levels(&square(0.0, 0.2), 8.0, &rule(None)).unwrap();
        assert_eq!(u.outer, [8.0; 4]);
        assert!(levels(&square(3.0, 0.0), 8.0, &rule(Some(10.0))).is_none(), "wholly right of the view");
        assert!(levels(&square(1.4, 0.0), 8.0, &rule(Some(10.0))).is_some(), "partly in view");
        assert!(levels(&square(3.0, 0.0), 8.0, &LevelRule { cull: false, ..rule(None) }).is_some());
    }

    /// Shared edges get the same level whichever way round the patch lists them.
    #[test]
    fn an_edge_gets_the_same_level_in_either_direction() {
        let r = rule(Some(0.7));
        for k in 0..50 {
            let f = k as f32 * 0.37;
            let e = [
                Vec4::new(f.sin(), 0.3, 0.5, 1.0),
                Vec4::new(0.1, f.cos(), 0.5, 1.2),
                Vec4::new(-0.4, 0.2 * f, 0.5, 0.9),
                Vec4::new(0.8, -0.5, 0.5, 1.1),
            ];
            let mut rev = e;
            rev.reverse();
            assert_eq!(edge_level(e, 1.0, &r), edge_level(rev, 1.0, &r));
        }
    }
}
