//! Environments as cube maps, made on the CPU: from six face images, from an
//! equirectangular (longitude-latitude) image, or a procedural sky.

use std::f32::consts::{PI, TAU};
use std::path::Path;

use glam::Vec3;
use image::Rgba32FImage;

use super::texture;
use super::texture::ColorSpace;

/// Linear float RGBA faces in Vulkan's cube order: +x, -x, +y, -y, +z, -z.
#[derive(Debug, Clone, PartialEq)]
pub struct CubeMap {
    pub size: u32,
    pub faces: [Rgba32FImage; 6],
}

/// The world direction through texel (u, v) in 0..1 of `face`, per the Vulkan spec's cube
/// face selection table (s = u, t = v, both down and right on the face).
pub fn face_direction(face: usize, u: f32, v: f32) -> Vec3 {
    let (s, t) = (2.0 * u - 1.0, 2.0 * v - 1.0);
    let d = match face {
        0 => Vec3::new(1.0, -t, -s),
        1 => Vec3::new(-1.0, -t, s),
        2 => Vec3::new(s, 1.0, t),
        3 => Vec3::new(s, -1.0, -t),
        4 => Vec3::new(s, -t, 1.0),
        _ => Vec3::new(-s, -t, -1.0),
    };
    d.normalize()
}

fn build(size: u32, f: impl Fn(Vec3) -> [f32; 4]) -> CubeMap {
    let face = |i: usize| {
        Rgba32FImage::from_fn(size, size, |x, y| {
            image::Rgba(f(face_direction(i, (x as f32 + 0.5) / size as f32, (y as f32 + 0.5) / size as f32)))
        })
    };
    CubeMap { size, faces: [face(0), face(1), face(2), face(3), face(4), face(5)] }
}

/// An environment image as linear radiance: float files as they are, 8-bit ones decoded
/// from sRGB.
fn linear_image(path: &Path) -> Result<Rgba32FImage, String> {
    let t = texture::load(path, ColorSpace::Srgb)?;
    match t.format {
        crate::gpu::ColorFormat::Rgba32F => Rgba32FImage::from_raw(t.width, t.height, bytemuck::pod_collect_to_vec(&t.pixels)),
        _ => image::RgbaImage::from_raw(t.width, t.height, t.pixels).map(|i| crate::color::srgb8_to_linear(&i)),
    }
    .ok_or_else(|| format!("{}: unexpected size", path.display()))
}

/// Six square images of one size, in the order +x, -x, +y, -y, +z, -z.
pub fn from_faces(paths: &[&Path; 6]) -> Result<CubeMap, String> {
    let mut faces = Vec::new();
    for p in paths {
        let img = linear_image(p).map_err(|e| format!("cube face {e}"))?;
        faces.push((p, img));
    }
    let size = faces[0].1.width();
    for (p, f) in &faces {
        if f.width() != f.height() || f.width() != size {
            return Err(format!("cube face {} is {}x{}; all six must be square and {size}x{size}", p.display(), f.width(), f.height()));
        }
    }
    let mut it = faces.into_iter().map(|(_, f)| f);
    let mut next = || it.next().unwrap_or_default();
    Ok(CubeMap { size, faces: [next(), next(), next(), next(), next(), next()] })
}

/// Resamples a longitude-latitude image (u = angle about y, v = polar angle from +y).
pub fn from_equirect(path: &Path, size: u32) -> Result<CubeMap, String> {
    let img = linear_image(path).map_err(|e| format!("environment {e}"))?;
    let (w, h) = (img.width(), img.height());
    Ok(build(size, |d| {
        let u = 0.5 + d.x.atan2(-d.z) / TAU;
        let v = d.y.clamp(-1.0, 1.0).acos() / PI;
        let x = ((u * w as f32) as u32).min(w - 1);
        let y = ((v * h as f32) as u32).min(h - 1);
        img.get_pixel(x, y).0
    }))
}

/// A clear sky: horizon to zenith gradient, a darker ground, and a sun.
pub fn procedural_sky(size: u32, sun_direction: Vec3) -> CubeMap {
    let sun = (-sun_direction).try_normalize().unwrap_or(Vec3::Y);
    build(size, |d| {
        let up = d.y;
        let sky = if up >= 0.0 {
            Vec3::new(0.75, 0.85, 1.0).lerp(Vec3::new(0.2, 0.4, 0.85), up.powf(0.5))
        } else {
            Vec3::new(0.35, 0.32, 0.3).lerp(Vec3::new(0.15, 0.13, 0.12), (-up).powf(0.5))
        };
        let glow = d.dot(sun).max(0.0).powf(600.0) * 20.0;
        let c = sky + Vec3::splat(glow);
        [c.x, c.y, c.z, 1.0]
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn face_centres_point_along_the_axes() {
        let axes = [Vec3::X, Vec3::NEG_X, Vec3::Y, Vec3::NEG_Y, Vec3::Z, Vec3::NEG_Z];
        for (f, a) in axes.iter().enumerate() {
            assert!((face_direction(f, 0.5, 0.5) - *a).length() < 1e-6, "face {f}");
        }
        // +y's top row (v = 0) looks towards -z, per the spec's table.
        assert!(face_direction(2, 0.5, 0.0).z < -0.5);
    }

    #[test]
    fn the_sky_is_bright_above_and_dark_below() {
        let sky = procedural_sky(16, Vec3::new(0.0, -1.0, 0.3));
        let top = sky.faces[2].get_pixel(8, 8).0[2];
        let bottom = sky.faces[3].get_pixel(8, 8).0[2];
        assert!(top > bottom && sky.faces.iter().all(|f| f.pixels().all(|p| p.0.iter().all(|c| c.is_finite()))));
    }
}
