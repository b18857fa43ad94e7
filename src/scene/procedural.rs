//! Procedural textures on the CPU: the same gradient noise, fBm, marble, wood and filtered
//! checkerboard as `shaders/include/noise.glsl`, for tests and for tools that need the
//! pattern without a GPU. The lattice hash is integer-only, so both sides agree exactly on
//! it; the float arithmetic agrees to rounding.

use glam::Vec3;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ProceduralKind {
    /// A 3D checkerboard, box-filtered by its screen footprint.
    Checker,
    /// fBm of gradient noise.
    Noise,
    /// Stripes along x, bent by fBm turbulence.
    Marble,
    /// Rings about z (grain along z on a floor, across a log standing on y), bent by fBm.
    Wood,
}

impl ProceduralKind {
    /// The value the shader's `PROC_*` constants give it.
    pub fn id(self) -> u32 {
        use crate::shader_ids::*;
        match self {
            ProceduralKind::Checker => PROC_CHECKER,
            ProceduralKind::Noise => PROC_NOISE,
            ProceduralKind::Marble => PROC_MARBLE,
            ProceduralKind::Wood => PROC_WOOD,
        }
    }
}

pub fn lattice_hash(x: i32, y: i32, z: i32) -> u32 {
    let mut h = (x as u32).wrapping_mul(0x8da6_b343) ^ (y as u32).wrapping_mul(0xd816_3841) ^ (z as u32).wrapping_mul(0xcb1a_b31f);
    h ^= h >> 16;
    h = h.wrapping_mul(0x7feb_352d);
    h ^= h >> 15;
    h = h.wrapping_mul(0x846c_a68b);
    h ^= h >> 16;
    h
}

const GRADIENTS: [[f32; 3]; 12] = [
    [1.0, 1.0, 0.0],
    [-1.0, 1.0, 0.0],
    [1.0, -1.0, 0.0],
    [-1.0, -1.0, 0.0],
    [1.0, 0.0, 1.0],
    [-1.0, 0.0, 1.0],
    [1.0, 0.0, -1.0],
    [-1.0, 0.0, -1.0],
    [0.0, 1.0, 1.0],
    [0.0, -1.0, 1.0],
    [0.0, 1.0, -1.0],
    [0.0, -1.0, -1.0],
];

fn mix(a: f32, b: f32, t: f32) -> f32 {
    a * (1.0 - t) + b * t
}

pub fn gradient_noise(p: Vec3) -> f32 {
    let fl = p.floor();
    let i = fl.as_ivec3();
    let f = p - fl;
    let u = f * f * f * (f * (f * 6.0 - 15.0) + 10.0);
    let mut n = [0f32; 8];
    for (c, v) in n.iter_mut().enumerate() {
        let o = glam::IVec3::new((c & 1) as i32, ((c >> 1) & 1) as i32, ((c >> 2) & 1) as i32);
        let g = Vec3::from(GRADIENTS[(lattice_hash(i.x + o.x, i.y + o.y, i.z + o.z) % 12) as usize]);
        *v = g.dot(f - o.as_vec3());
    }
    let (x00, x10) = (mix(n[0], n[1], u.x), mix(n[2], n[3], u.x));
    let (x01, x11) = (mix(n[4], n[5], u.x), mix(n[6], n[7], u.x));
    mix(mix(x00, x10, u.y), mix(x01, x11, u.y), u.z)
}

pub fn fbm(p: Vec3, octaves: u32) -> f32 {
    let (mut sum, mut amplitude, mut frequency) = (0.0, 0.5, 1.0);
    for _ in 0..octaves {
        sum += amplitude * gradient_noise(p * frequency);
        frequency *= 2.0;
        amplitude *= 0.5;
    }
    sum
}

fn fract(v: Vec3) -> Vec3 {
    v - v.floor()
}

/// Cells are centred on integers, so a plane through the origin is not on a cell boundary.
pub fn filtered_checker(p: Vec3, w: Vec3) -> f32 {
    let p = p + 0.5;
    let w = w.max(Vec3::splat(1e-6));
    let tri = |x: Vec3| (fract(x * 0.5) - 0.5).abs();
    let i = 2.0 * (tri(p - 0.5 * w) - tri(p + 0.5 * w)) / w;
    0.5 - 0.5 * i.x * i.y * i.z
}

/// Which of the two colours, 0..1, at object-space point `p` (already scaled), with screen
/// footprint `w` (for the checker).
pub fn procedural_mix(kind: ProceduralKind, p: Vec3, w: Vec3, octaves: u32, turbulence: f32) -> f32 {
    match kind {
        ProceduralKind::Checker => filtered_checker(p, w),
        ProceduralKind::Noise => (0.5 + 0.5 * fbm(p, octaves)).clamp(0.0, 1.0),
        ProceduralKind::Marble => 0.5 + 0.5 * (p.x * 3.0 + turbulence * fbm(p, octaves) * 6.0).sin(),
        ProceduralKind::Wood => {
            let r = Vec3::new(p.x, p.y, 0.0).length() * 4.0 + turbulence * fbm(p, octaves);
            r - r.floor()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_is_zero_on_the_lattice_and_bounded_between() {
        assert_eq!(gradient_noise(Vec3::new(3.0, -2.0, 7.0)), 0.0);
        let mut max = 0f32;
        for i in 0..2000 {
            let p = Vec3::new(i as f32 * 0.173, i as f32 * 0.071, i as f32 * 0.029);
            let n = gradient_noise(p);
            assert!(n.is_finite());
            max = max.max(n.abs());
        }
        assert!(max > 0.3 && max < 1.2, "{max}");
    }

    #[test]
    fn the_filtered_checker_is_sharp_when_small_and_grey_when_large() {
        let tiny = Vec3::splat(1e-4);
        let (a, b) = (filtered_checker(Vec3::new(0.25, 0.0, 0.25), tiny), filtered_checker(Vec3::new(1.25, 0.0, 0.25), tiny));
        assert!((a - b).abs() > 0.99, "neighbouring cells on y = 0 are black and white: {a} {b}");
        let wide = Vec3::splat(20.0);
        assert!((filtered_checker(Vec3::new(0.3, 0.7, 0.1), wide) - 0.5).abs() < 0.05);
    }
}
