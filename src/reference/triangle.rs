//! Triangles as the Vulkan rules draw them: clipped in clip space (Sutherland-Hodgman
//! against the view volume), divided, mapped by the viewport (y down), snapped to the
//! sub-pixel grid (8 bits, lavapipe's subPixelPrecisionBits), then every sample tested
//! against three integer edge functions. A sample exactly on an edge is covered only if the
//! edge is a top edge (horizontal, the triangle below it) or a left edge (the triangle to its
//! right): of two triangles sharing the edge exactly one covers it. Depth is interpolated
//! linearly in screen space, attributes perspective-correctly (by 1 / w).

use glam::{DVec2, DVec3};

use super::clip::{sutherland_hodgman, ClipVertex, VIEW_VOLUME};

pub const SUBPIXEL_BITS: u32 = 8;
const ONE: i64 = 1 << SUBPIXEL_BITS;

/// The standard 4x sample positions (Vulkan's for VK_SAMPLE_COUNT_4_BIT), in a pixel.
pub const SAMPLES_4X: [(f64, f64); 4] = [(0.375, 0.125), (0.875, 0.375), (0.125, 0.625), (0.625, 0.875)];

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cull {
    None,
    /// Drop clockwise triangles (counter-clockwise is front, as the renderer sets it).
    Back,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DepthCompare {
    /// Reverse-Z: nearer is larger; the buffer starts at 0.
    Greater,
    /// Nearer is smaller; the buffer starts at 1.
    Less,
}

/// A target of `samples` (1 or 4) samples a pixel: which triangle covers each (0: none,
/// else its id), its depth and its attribute.
pub struct Target {
    pub width: u32,
    pub height: u32,
    pub samples: usize,
    pub id: Vec<u32>,
    pub depth: Vec<f32>,
    pub attribute: Vec<DVec3>,
    pub compare: DepthCompare,
}

impl Target {
    pub fn new(width: u32, height: u32, samples: usize, compare: DepthCompare) -> Target {
        let n = (width * height) as usize * samples;
        let clear = if compare == DepthCompare::Greater { 0.0 } else { 1.0 };
        Target { width, height, samples, id: vec![0; n], depth: vec![clear; n], attribute: vec![DVec3::ZERO; n], compare }
    }

    fn positions(&self) -> Vec<(f64, f64)> {
        if self.samples == 4 {
            SAMPLES_4X.to_vec()
        } else {
            vec![(0.5, 0.5)]
        }
    }

    /// Draws one clip-space triangle with id `id` (> 0); returns the samples it covered
    /// (before the depth test).
    pub fn draw(&mut self, tri: [ClipVertex; 3], id: u32, cull: Cull) -> usize {
        let poly = sutherland_hodgman(&tri, &VIEW_VOLUME);
        let mut covered = 0;
        // The clipped polygon is convex and keeps the winding: a fan.
        for i in 1..poly.len().saturating_sub(1) {
            covered += self.draw_clipped([poly[0], poly[i], poly[i + 1]], id, cull);
        }
        covered
    }

    /// Draws a triangle already inside the view volume (or one the caller wants rasterized
    /// without clipping, its vertices in front of the eye).
    pub fn draw_clipped(&mut self, tri: [ClipVertex; 3], id: u32, cull: Cull) -> usize {
        let (w, h) = (self.width as f64, self.height as f64);
        let screen = tri.map(|v| {
            let p = v.position;
            let ndc = p.truncate() / p.w;
            (DVec2::new((ndc.x * 0.5 + 0.5) * w, (ndc.y * 0.5 + 0.5) * h), ndc.z, 1.0 / p.w, v.attribute / p.w)
        });
        let fixed = screen.map(|(s, ..)| [(s.x * ONE as f64).round() as i64, (s.y * ONE as f64).round() as i64]);
        // Vulkan's area: a = -1/2 sum(x_i y_{i+1} - x_{i+1} y_i) in framebuffer coordinates
        // (y down); a > 0 is counter-clockwise, the front face.
        let twice_a = -(0..3).map(|i| fixed[i][0] * fixed[(i + 1) % 3][1] - fixed[(i + 1) % 3][0] * fixed[i][1]).sum::<i64>();
        if twice_a == 0 || (cull == Cull::Back && twice_a < 0) {
            return 0;
        }
        // Edge functions positive inside: for a > 0 the order (0, 2, 1) makes
        // E(p) = (b - a) x (p - a) positive inside in y-down coordinates.
        let order = if twice_a > 0 { [0, 2, 1] } else { [0, 1, 2] };
        let v = order.map(|i| fixed[i]);
        let attrs = order.map(|i| screen[i]);
        let edges: [(i64, i64, i64); 3] = std::array::from_fn(|k| {
            let (a, b) = (v[k], v[(k + 1) % 3]);
            // E(p) = A x + B y + C = (b.x - a.x)(p.y - a.y) - (b.y - a.y)(p.x - a.x)
            let (ea, eb) = (a[1] - b[1], b[0] - a[0]);
            (ea, eb, -(ea * a[0] + eb * a[1]))
        });
        let area2 = edges[0].0 * v[2][0] + edges[0].1 * v[2][1] + edges[0].2;
        debug_assert!(area2 > 0);
        let lo = |c: usize| v.iter().map(|p| p[c]).min().unwrap_or(0);
        let hi = |c: usize| v.iter().map(|p| p[c]).max().unwrap_or(0);
        let (x0, x1) = ((lo(0) >> SUBPIXEL_BITS).max(0), ((hi(0) >> SUBPIXEL_BITS) + 1).min(self.width as i64 - 1));
        let (y0, y1) = ((lo(1) >> SUBPIXEL_BITS).max(0), ((hi(1) >> SUBPIXEL_BITS) + 1).min(self.height as i64 - 1));
        let positions = self.positions();
        // The unsnapped triangle, for interpolating depth and attributes (below).
        let (a, b, c) = (attrs[0].0, attrs[1].0, attrs[2].0);
        let area = (b - a).perp_dot(c - a);
        let mut covered = 0;
        for py in y0..=y1 {
            for px in x0..=x1 {
                for (s, (sx, sy)) in positions.iter().enumerate() {
                    let p = [px * ONE + (sx * ONE as f64) as i64, py * ONE + (sy * ONE as f64) as i64];
                    let e = edges.map(|(a, b, c)| a * p[0] + b * p[1] + c);
                    let inside = (0..3).all(|k| e[k] > 0 || (e[k] == 0 && (edges[k].0 > 0 || (edges[k].0 == 0 && edges[k].1 > 0))));
                    if !inside {
                        continue;
                    }
                    covered += 1;
                    // Coverage is decided on the snapped positions; depth and attributes are
                    // interpolated on the unsnapped ones, as lavapipe does (with snapped ones a
                    // sliver's plane tilts: 1e-4 off in depth at a teapot's edge). Snapped
                    // barycentrics (edge k is opposite vertex (k + 2) % 3) where the
                    // unsnapped triangle has no area.
                    let q = DVec2::new(px as f64 + sx, py as f64 + sy);
                    let l = if area.abs() > 1e-12 {
                        let (l1, l2) = ((q - a).perp_dot(c - a) / area, (b - a).perp_dot(q - a) / area);
                        [1.0 - l1 - l2, l1, l2]
                    } else {
                        [e[1] as f64 / area2 as f64, e[2] as f64 / area2 as f64, e[0] as f64 / area2 as f64]
                    };
                    let z = (0..3).map(|i| l[i] * attrs[i].1).sum::<f64>() as f32;
                    let at = ((py as u32 * self.width + px as u32) as usize) * self.samples + s;
                    let nearer = match self.compare {
                        DepthCompare::Greater => z > self.depth[at],
                        DepthCompare::Less => z < self.depth[at],
                    };
                    if nearer {
                        let inv_w: f64 = (0..3).map(|i| l[i] * attrs[i].2).sum();
                        let a: DVec3 = (0..3).map(|i| attrs[i].3 * l[i]).sum::<DVec3>() / inv_w;
                        self.depth[at] = z;
                        self.id[at] = id;
                        self.attribute[at] = a;
                    }
                }
            }
        }
        covered
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec4;

    fn vtx(x: f64, y: f64) -> ClipVertex {
        ClipVertex { position: DVec4::new(x, y, 0.5, 1.0), attribute: DVec3::ZERO }
    }

    fn rng(seed: &mut u64) -> f64 {
        *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (*seed >> 11) as f64 / (1u64 << 53) as f64
    }

    /// A closed fan about a point inside a convex polygon, and a perturbed grid of quads
    /// split into triangles: every sample is covered by exactly one triangle (no gaps, no
    /// double coverage), whatever the sub-pixel positions, with 1 and 4 samples.
    #[test]
    fn shared_edges_cover_each_sample_exactly_once() {
        let mut seed = 11;
        for samples in [1, 4] {
            for trial in 0..20 {
                let (w, h) = (48, 40);
                let mut t = Target::new(w, h, samples, DepthCompare::Greater);
                // Count coverage: no depth test interference (all at the same depth and
                // Greater would keep the first), so count covered samples per triangle.
                let mut count = vec![0u32; (w * h) as usize * samples];
                let c = DVec2::new(rng(&mut seed) * 0.4 - 0.2, rng(&mut seed) * 0.4 - 0.2);
                let n = 5 + trial % 7;
                let ring: Vec<DVec2> = (0..n)
                    .map(|k| {
                        let a = k as f64 / n as f64 * std::f64::consts::TAU + rng(&mut seed) * 0.3;
                        DVec2::new(a.cos(), a.sin()) * (0.6 + 0.3 * rng(&mut seed))
                    })
                    .collect();
                for k in 0..n {
                    let (a, b) = (ring[k], ring[(k + 1) % n]);
                    let mut one = Target::new(w, h, samples, DepthCompare::Greater);
                    one.draw([vtx(c.x, c.y), vtx(a.x, a.y), vtx(b.x, b.y)], 1, Cull::None);
                    for (i, id) in one.id.iter().enumerate() {
                        count[i] += (*id != 0) as u32;
                    }
                    t.draw([vtx(c.x, c.y), vtx(a.x, a.y), vtx(b.x, b.y)], 1, Cull::None);
                }
                assert!(count.iter().all(|c| *c <= 1), "a sample covered twice (fan {trial})");
                // Inside the ring, well away from its boundary, no sample is missed.
                let positions = t.positions();
                for py in 0..h {
                    for px in 0..w {
                        for (s, (sx, sy)) in positions.iter().enumerate() {
                            let p = DVec2::new((px as f64 + sx) / w as f64 * 2.0 - 1.0, (py as f64 + sy) / h as f64 * 2.0 - 1.0);
                            let inside = (0..n).all(|k| (ring[(k + 1) % n] - ring[k]).perp_dot(p - ring[k]) > 0.05);
                            if inside {
                                assert_eq!(count[((py * w + px) as usize) * samples + s], 1, "gap at {px}, {py} (fan {trial})");
                            }
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn a_perturbed_grid_covers_each_sample_once() {
        let mut seed = 5;
        let (w, h, n) = (40u32, 40u32, 6usize);
        let mut grid = vec![DVec2::ZERO; (n + 1) * (n + 1)];
        for j in 0..=n {
            for i in 0..=n {
                let jitter = if i > 0 && i < n && j > 0 && j < n { 0.1 } else { 0.0 };
                let p = DVec2::new(i as f64 / n as f64 * 1.6 - 0.8, j as f64 / n as f64 * 1.6 - 0.8);
                grid[j * (n + 1) + i] = p + DVec2::new(rng(&mut seed) - 0.5, rng(&mut seed) - 0.5) * jitter;
            }
        }
        let mut count = vec![0u32; (w * h) as usize];
        for j in 0..n {
            for i in 0..n {
                let q = |a: usize, b: usize| grid[(j + b) * (n + 1) + i + a];
                for tri in [[q(0, 0), q(1, 0), q(1, 1)], [q(0, 0), q(1, 1), q(0, 1)]] {
                    let mut one = Target::new(w, h, 1, DepthCompare::Greater);
                    one.draw(tri.map(|p| vtx(p.x, p.y)), 1, Cull::None);
                    one.id.iter().enumerate().for_each(|(k, id)| count[k] += (*id != 0) as u32);
                }
            }
        }
        // Pixel centres strictly inside the outer square (-0.8, 0.8)^2: exactly once.
        for py in 0..h {
            for px in 0..w {
                let p = DVec2::new((px as f64 + 0.5) / w as f64 * 2.0 - 1.0, (py as f64 + 0.5) / h as f64 * 2.0 - 1.0);
                let c = count[(py * w + px) as usize];
                if p.x.abs() < 0.79 && p.y.abs() < 0.79 {
                    assert_eq!(c, 1, "{px}, {py}");
                } else {
                    assert!(c <= 1);
                }
            }
        }
    }

    /// Attributes are perspective-correct: a plane z = -2 - x (view space) seen through a
    /// perspective projection, its attribute the view-space x; at each covered pixel the
    /// attribute is the x where that pixel's ray meets the plane.
    #[test]
    fn attributes_are_perspective_correct() {
        let (w, h) = (32u32, 32u32);
        let f = 1.0 / (30f64.to_radians()).tan();
        // Reverse-Z infinite projection: clip = (f x, f y, near, -z) with near = 0.1.
        let project = |p: DVec3| ClipVertex { position: DVec4::new(f * p.x, f * p.y, 0.1, -p.z), attribute: DVec3::new(p.x, 0.0, 0.0) };
        let plane = |x: f64, y: f64| DVec3::new(x, y, -2.0 - x);
        let quad = [plane(-1.0, -1.0), plane(1.0, -1.0), plane(1.0, 1.0), plane(-1.0, 1.0)];
        let mut t = Target::new(w, h, 1, DepthCompare::Greater);
        t.draw([project(quad[0]), project(quad[1]), project(quad[2])], 1, Cull::None);
        t.draw([project(quad[0]), project(quad[2]), project(quad[3])], 2, Cull::None);
        let mut checked = 0;
        for py in 0..h {
            for px in 0..w {
                let k = (py * w + px) as usize;
                if t.id[k] == 0 {
                    continue;
                }
                // The ray through the pixel centre: (nx / f, ny / f, -1) s.
                let (nx, ny) = ((px as f64 + 0.5) / w as f64 * 2.0 - 1.0, (py as f64 + 0.5) / h as f64 * 2.0 - 1.0);
                let (dx, dz) = (nx / f, -1.0);
                // x = dx s, z = dz s on z = -2 - x, dz = -1: -s = -2 - dx s, s = 2 / (1 - dx).
                let s = 2.0 / (1.0 - dx) * (-dz);
                let x = dx * s;
                let _ = ny;
                // Vertices snapped to 1/256 px move the triangle by up to 1/512 px, and x
                // changes by about 0.06 a pixel here: 1.2e-4 at most (measured: 1e-5 at
                // worst); affine interpolation would be off by about 0.05 across this plane.
                assert!((t.attribute[k].x - x).abs() < 2e-4, "{px}, {py}: {} vs {x}", t.attribute[k].x);
                checked += 1;
            }
        }
        assert!(checked > 100, "{checked}");
    }

    #[test]
    fn depth_test_and_back_face_culling() {
        let at = |x: f64, y: f64, z: f64| ClipVertex { position: DVec4::new(x, y, z, 1.0), attribute: DVec3::ZERO };
        let near = [at(-0.8, -0.8, 0.7), at(0.8, -0.8, 0.7), at(0.0, 0.8, 0.7)];
        let far = [at(-0.8, 0.8, 0.3), at(0.0, -0.8, 0.3), at(0.8, 0.8, 0.3)];
        for order in [[1u32, 2], [2, 1]] {
            let mut t = Target::new(16, 16, 1, DepthCompare::Greater);
            for id in order {
                t.draw(if id == 1 { near } else { far }, id, Cull::None);
            }
            // Reverse-Z: z 0.7 is nearer than 0.3; the centre shows the near triangle.
            assert_eq!(t.id[8 * 16 + 8], 1);
        }
        // Exactly one of the two windings is a back face.
        let mut a = Target::new(16, 16, 1, DepthCompare::Greater);
        let mut b = Target::new(16, 16, 1, DepthCompare::Greater);
        let (fa, fb) = (a.draw(near, 1, Cull::Back), b.draw([near[0], near[2], near[1]], 1, Cull::Back));
        assert!((fa == 0) != (fb == 0), "{fa} {fb}");
    }

    /// Clipping to the viewport's sides changes no sample: a triangle far larger than the
    /// view covers the same samples whether clipped first or rasterized whole (in front of
    /// the eye, as a guard band would).
    #[test]
    fn clipping_to_the_sides_changes_no_sample() {
        let at = |x: f64, y: f64| ClipVertex { position: DVec4::new(x, y, 0.5, 1.0), attribute: DVec3::ZERO };
        for tri in [[at(-5.0, -3.0), at(7.0, -1.0), at(0.2, 6.0)], [at(-0.3, -0.9), at(3.0, 0.1), at(0.1, 0.95)]] {
            let mut clipped = Target::new(24, 20, 4, DepthCompare::Greater);
            let mut whole = Target::new(24, 20, 4, DepthCompare::Greater);
            clipped.draw(tri, 1, Cull::None);
            whole.draw_clipped(tri, 1, Cull::None);
            let differ = clipped.id.iter().zip(&whole.id).filter(|(a, b)| a != b).count();
            // Cut edges pass through snapped points that round: at most a sample or two on
            // the new inner edges of the fan (none of which is on the triangle's own edges).
            assert!(differ <= 2, "{differ} samples differ");
        }
    }
}
