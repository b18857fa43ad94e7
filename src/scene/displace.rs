//! Displacement mapping on the CPU: the twin of shaders/displace.tese, and the fallback where
//! the device has no tessellation shaders.
//!
//! Each triangle is cut into level^2 triangles (a uniform barycentric grid), every new vertex
//! moves along its interpolated normal by (height - midlevel) * scale, and its normal is the
//! base normal tilted by the height field's surface gradient (Mikkelsen's formulation), so
//! shading follows the displaced surface. The GPU's tessellator places its vertices in
//! concentric rings instead, so the two agree as the level rises, not vertex for vertex.

use glam::{Vec2, Vec3};

use super::desc::{BorderColor, FilterMode, TextureDesc, WrapMode};
use super::mesh::Mesh;
use super::texture::TextureData;
use crate::gpu::ColorFormat;

/// The highest tessellation level a material may ask for (Vulkan guarantees 64).
pub const MAX_LEVEL: u32 = 64;
/// The most triangles one displaced mesh may have on the CPU path.
pub const MAX_TRIANGLES: usize = 1 << 23;

/// A height map as the tessellation evaluation shader samples it: level 0, the magnification
/// filter, the sampler's wrap mode, red channel.
pub struct HeightMap<'a> {
    pub data: &'a TextureData,
    pub sampling: &'a TextureDesc,
    pub scale: f32,
    pub midlevel: f32,
}

impl HeightMap<'_> {
    fn texel(&self, x: i64, y: i64) -> f32 {
        let (w, h) = (self.data.width as i64, self.data.height as i64);
        let wrap = |i: i64, n: i64| -> Option<i64> {
            match self.sampling.wrap {
                WrapMode::Repeat => Some(i.rem_euclid(n)),
                WrapMode::MirroredRepeat => {
                    let m = i.rem_euclid(2 * n);
                    Some(if m < n { m } else { 2 * n - 1 - m })
                }
                WrapMode::ClampToEdge => Some(i.clamp(0, n - 1)),
                WrapMode::ClampToBorder => (0..n).contains(&i).then_some(i),
            }
        };
        let (Some(x), Some(y)) = (wrap(x, w), wrap(y, h)) else {
            return if self.sampling.border == BorderColor::White { 1.0 } else { 0.0 };
        };
        let i = (y * w + x) as usize;
        match self.data.format {
            ColorFormat::Rgba32F => bytemuck::pod_read_unaligned::<f32>(&self.data.pixels[i * 16..i * 16 + 4]),
            ColorFormat::Rgba8Srgb => crate::color::srgb_to_linear(self.data.pixels[i * 4] as f32 / 255.0),
            _ => self.data.pixels[i * 4] as f32 / 255.0,
        }
    }

    /// The height at mesh texture coordinate `uv` (before the map's own UV scale).
    pub fn sample(&self, uv: Vec2) -> f32 {
        let st = uv * Vec2::from(self.sampling.scale);
        let (w, h) = (self.data.width as f32, self.data.height as f32);
        let (x, y) = (st.x * w - 0.5, st.y * h - 0.5);
        if self.sampling.mag_filter == FilterMode::Nearest {
            return self.texel((x + 0.5).floor() as i64, (y + 0.5).floor() as i64);
        }
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let (x0, y0) = (x0 as i64, y0 as i64);
        let top = self.texel(x0, y0) * (1.0 - fx) + self.texel(x0 + 1, y0) * fx;
        let bottom = self.texel(x0, y0 + 1) * (1.0 - fx) + self.texel(x0 + 1, y0 + 1) * fx;
        top * (1.0 - fy) + bottom * fy
    }

    /// One texel in mesh UV units, the finite-difference step.
    fn step(&self) -> Vec2 {
        Vec2::new(1.0 / (self.data.width as f32 * self.sampling.scale[0]), 1.0 / (self.data.height as f32 * self.sampling.scale[1]))
    }

    /// A point of the base surface moved by the height map, and its new normal. `t` and `b`
    /// are the triangle's dP/du and dP/dv; where they are degenerate the normal is kept.
    pub fn displace(&self, p: Vec3, n: Vec3, uv: Vec2, t: Vec3, b: Vec3) -> (Vec3, Vec3) {
        let moved = p + n * (self.sample(uv) - self.midlevel) * self.scale;
        let d = self.step();
        let dh_du = (self.sample(uv + Vec2::new(d.x, 0.0)) - self.sample(uv - Vec2::new(d.x, 0.0))) / (2.0 * d.x);
        let dh_dv = (self.sample(uv + Vec2::new(0.0, d.y)) - self.sample(uv - Vec2::new(0.0, d.y))) / (2.0 * d.y);
        (moved, tilt(n, t, b, dh_du, dh_dv, self.scale))
    }
}

/// The normal of the surface p + n * scale * h(u, v): n minus scale times the surface
/// gradient of h, from the tangent-plane projections of dP/du and dP/dv.
pub fn tilt(n: Vec3, t: Vec3, b: Vec3, dh_du: f32, dh_dv: f32, scale: f32) -> Vec3 {
    let t = t - n * n.dot(t);
    let b = b - n * n.dot(b);
    let (r1, r2) = (b.cross(n), n.cross(t));
    let det = t.dot(r1);
    if !(det.abs() > 1e-12 * t.length() * b.length()) || !det.is_finite() {
        return n;
    }
    let grad = (r1 * dh_du + r2 * dh_dv) / det;
    (n - grad * scale).try_normalize().unwrap_or(n)
}

/// dP/du and dP/dv of a triangle from its corners and texture coordinates; zero where the
/// UVs are degenerate.
pub fn triangle_frame(p: [Vec3; 3], uv: [Vec2; 3]) -> (Vec3, Vec3) {
    let (e1, e2) = (p[1] - p[0], p[2] - p[0]);
    let (d1, d2) = (uv[1] - uv[0], uv[2] - uv[0]);
    let r = d1.x * d2.y - d2.x * d1.y;
    if !(r.abs() > 1e-20) {
        return (Vec3::ZERO, Vec3::ZERO);
    }
    ((e1 * d2.y - e2 * d1.y) / r, (e2 * d1.x - e1 * d2.x) / r)
}

/// Subdivides every triangle of `mesh` `level` times along each edge and displaces the new
/// vertices. `mesh` must have texture coordinates.
pub fn subdivide(mesh: &Mesh, map: &HeightMap<'_>, level: u32) -> Result<Mesh, String> {
    if mesh.uvs.len() != mesh.positions.len() {
        return Err("displacement needs texture coordinates on the mesh".into());
    }
    let l = level.clamp(1, MAX_LEVEL) as usize;
    let triangles = mesh.indices.len() / 3 * l * l;
    if triangles > MAX_TRIANGLES {
        return Err(format!("{triangles} triangles after subdivision at level {l}; at most {MAX_TRIANGLES} (lower the tessellation)"));
    }
    let per_patch = (l + 1) * (l + 2) / 2;
    let mut out = Mesh {
        positions: Vec::with_capacity(mesh.indices.len() / 3 * per_patch),
        normals: Vec::with_capacity(mesh.indices.len() / 3 * per_patch),
        uvs: Vec::with_capacity(mesh.indices.len() / 3 * per_patch),
        indices: Vec::with_capacity(triangles * 3),
        patches: None,
    };
    let idx = |i: usize, j: usize| -> usize { i * (l + 1) - i * (i.saturating_sub(1)) / 2 + j };
    for tri in mesh.indices.chunks_exact(3) {
        let at = |k: usize| tri[k] as usize;
        let p = [0, 1, 2].map(|k| Vec3::from(mesh.positions[at(k)]));
        let n = [0, 1, 2].map(|k| Vec3::from(mesh.normals[at(k)]));
        let uv = [0, 1, 2].map(|k| Vec2::from(mesh.uvs[at(k)]));
        let (t, b) = triangle_frame(p, uv);
        let base = out.positions.len() as u32;
        for i in 0..=l {
            for j in 0..=(l - i) {
                let (wb, wc) = (i as f32 / l as f32, j as f32 / l as f32);
                let wa = 1.0 - wb - wc;
                let pos = p[0] * wa + p[1] * wb + p[2] * wc;
                let nor = (n[0] * wa + n[1] * wb + n[2] * wc).try_normalize().unwrap_or(Vec3::Y);
                let st = uv[0] * wa + uv[1] * wb + uv[2] * wc;
                let (moved, normal) = map.displace(pos, nor, st, t, b);
                out.positions.push(moved.to_array());
                out.normals.push(normal.to_array());
                out.uvs.push(st.to_array());
            }
        }
        debug_assert_eq!(idx(l, 0) + 1, per_patch);
        for i in 0..l {
            for j in 0..(l - i) {
                let v = |i: usize, j: usize| base + idx(i, j) as u32;
                out.indices.extend([v(i, j), v(i + 1, j), v(i, j + 1)]);
                if j + 1 < l - i {
                    out.indices.extend([v(i + 1, j), v(i + 1, j + 1), v(i, j + 1)]);
                }
            }
        }
    }
    Ok(out)
}

/// How far displacement can move a surface from its base, for heights in [0, 1] (8-bit
/// maps; float maps are assumed to stay in that range too): bounds grow by this.
pub fn reach(scale: f32, midlevel: f32) -> f32 {
    scale.abs() * midlevel.abs().max((1.0 - midlevel).abs())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn map_of(w: u32, h: u32, f: impl Fn(u32, u32) -> f32) -> TextureData {
        let mut pixels = Vec::new();
        for y in 0..h {
            for x in 0..w {
                pixels.extend_from_slice(&f(x, y).to_ne_bytes());
                pixels.extend_from_slice(&[0u8; 12]);
            }
        }
        TextureData { width: w, height: h, format: ColorFormat::Rgba32F, pixels }
    }

    fn quad() -> Mesh {
        // The unit square in xz, facing +y, uv = (x, z).
        Mesh {
            positions: vec![[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [1.0, 0.0, 0.0]],
            normals: vec![[0.0, 1.0, 0.0]; 4],
            uvs: vec![[0.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, 0.0]],
            indices: vec![0, 1, 2, 0, 2, 3],
            patches: None,
        }
    }

    #[test]
    fn subdivision_counts_and_winding() {
        let data = map_of(4, 4, |_, _| 0.5);
        let sampling = TextureDesc::default();
        let map = HeightMap { data: &data, sampling: &sampling, scale: 0.2, midlevel: 0.0 };
        for level in [1, 2, 7, 16] {
            let m = subdivide(&quad(), &map, level).unwrap();
            assert_eq!(m.indices.len() / 3, 2 * (level * level) as usize);
            m.check().unwrap();
            for tri in m.indices.chunks_exact(3) {
                // Same facing as the base (+y), and every vertex lifted by 0.5 * 0.2.
                let n = super::super::mesh::face_cross(&m.positions, [tri[0], tri[1], tri[2]]);
                assert!(n.y > 0.0, "level {level}: a flipped triangle");
            }
            assert!(m.positions.iter().all(|p| (p[1] - 0.1).abs() < 1e-6));
            assert!(m.normals.iter().all(|n| (Vec3::from(*n) - Vec3::Y).length() < 1e-5));
        }
    }

    #[test]
    fn a_slope_tilts_normals_as_the_analytic_surface_does() {
        // h = u across 64 texels (clamped): the surface y = s * x has normal (-s, 1, 0).
        let data = map_of(64, 4, |x, _| (x as f32 + 0.5) / 64.0);
        let sampling = TextureDesc { wrap: WrapMode::ClampToEdge, ..Default::default() };
        let s = 0.5;
        let map = HeightMap { data: &data, sampling: &sampling, scale: s, midlevel: 0.0 };
        let m = subdivide(&quad(), &map, 8).unwrap();
        let want = Vec3::new(-s, 1.0, 0.0).normalize();
        for (p, n) in m.positions.iter().zip(&m.normals) {
            // Away from the clamped edges, where the slope is real.
            if p[0] > 0.05 && p[0] < 0.95 {
                assert!((Vec3::from(*n) - want).length() < 1e-3, "{n:?} at {p:?}");
                assert!((p[1] - s * p[0]).abs() < 1e-3, "{p:?}");
            }
        }
    }

    #[test]
    fn degenerate_patches_stay_finite() {
        let data = map_of(8, 8, |x, y| ((x * 7 + y * 3) % 8) as f32 / 8.0);
        let sampling = TextureDesc::default();
        let map = HeightMap { data: &data, sampling: &sampling, scale: 1e3, midlevel: 0.5 };
        // A zero-area triangle, a sliver, and one whose UVs are all the same point.
        let mesh = Mesh {
            positions: vec![[0.0; 3], [0.0; 3], [0.0; 3], [0.0, 0.0, 0.0], [1e-20, 0.0, 0.0], [1.0, 0.0, 1e-30], [1.0, 2.0, 3.0]],
            normals: vec![[0.0, 1.0, 0.0]; 7],
            uvs: vec![[0.5, 0.5]; 7],
            indices: vec![0, 1, 2, 3, 4, 5, 3, 5, 6],
            patches: None,
        };
        let m = subdivide(&mesh, &map, 9).unwrap();
        assert!(m.positions.iter().chain(&m.normals).flatten().all(|c| c.is_finite()));
        assert!(m.normals.iter().all(|n| (Vec3::from(*n).length() - 1.0).abs() < 1e-5));
    }

    #[test]
    fn wrap_modes_sample_like_a_sampler() {
        let data = map_of(4, 1, |x, _| x as f32);
        let at = |wrap, u: f32| {
            let sampling = TextureDesc { wrap, mag_filter: FilterMode::Nearest, ..Default::default() };
            HeightMap { data: &data, sampling: &sampling, scale: 1.0, midlevel: 0.0 }.sample(Vec2::new(u, 0.5))
        };
        assert_eq!(at(WrapMode::Repeat, 1.1), 0.0);
        assert_eq!(at(WrapMode::MirroredRepeat, 1.1), 3.0);
        assert_eq!(at(WrapMode::ClampToEdge, 1.1), 3.0);
        assert_eq!(at(WrapMode::ClampToBorder, 1.1), 0.0);
        assert_eq!(at(WrapMode::Repeat, 0.6), 2.0);
    }

    #[test]
    fn too_many_triangles_is_an_error() {
        let data = map_of(1, 1, |_, _| 0.0);
        let sampling = TextureDesc::default();
        let map = HeightMap { data: &data, sampling: &sampling, scale: 1.0, midlevel: 0.0 };
        let mut big = quad();
        big.indices = big.indices.repeat(2100);
        assert!(subdivide(&big, &map, 64).unwrap_err().contains("at most"));
    }
}
