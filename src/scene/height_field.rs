//! Explicit surfaces y = height * f(x, z) over a rectangle, from a built-in function (with
//! its exact derivatives: normals (-dy/dx, 1, -dy/dz)) or from an image's brightness (normals
//! by central differences): a grid of triangles facing +y, texture coordinates over the
//! rectangle. `height_error` measures the grid against the exact function.

use std::path::{Path, PathBuf};

use glam::DVec3;
use serde::{Deserialize, Serialize};

use super::mesh::Mesh;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HeightFunction {
    /// sin(3x) cos(3z) / 4.
    Waves,
    /// (x^2 - z^2) / 4.
    Saddle,
    /// exp(-4 (x^2 + z^2)) / 2.
    Gaussian,
}

impl HeightFunction {
    /// (f, df/dx, df/dz).
    pub fn eval(self, x: f64, z: f64) -> (f64, f64, f64) {
        match self {
            HeightFunction::Waves => {
                let (s, c) = ((3.0 * x).sin(), (3.0 * z).cos());
                (s * c / 4.0, 0.75 * (3.0 * x).cos() * c, -0.75 * s * (3.0 * z).sin())
            }
            HeightFunction::Saddle => ((x * x - z * z) / 4.0, x / 2.0, -z / 2.0),
            HeightFunction::Gaussian => {
                let e = (-4.0 * (x * x + z * z)).exp() / 2.0;
                (e, -8.0 * x * e, -8.0 * z * e)
            }
        }
    }
}

/// `mesh = { height_field = { function = "waves", size = [2, 2], resolution = [128, 128] } }`
/// or `{ image = "terrain.png" }`: exactly one of `function` and `image`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HeightFieldDesc {
    pub function: Option<HeightFunction>,
    /// Brightness 0..1 (the first channel); relative to the scene file's folder.
    pub image: Option<PathBuf>,
    /// Extent in x and z, centred on the origin.
    pub size: [f64; 2],
    /// y = height * f.
    pub height: f64,
    /// Grid cells in x and z (1..=2048 each); images default to one a pixel.
    pub resolution: Option<[u32; 2]>,
}

impl Default for HeightFieldDesc {
    fn default() -> Self {
        HeightFieldDesc { function: None, image: None, size: [2.0, 2.0], height: 1.0, resolution: None }
    }
}

/// The grid; errors are (key under `height_field.`, problem).
pub fn build(d: &HeightFieldDesc, base: &Path) -> Result<Mesh, (String, String)> {
    let fail = |k: &str, p: String| Err((k.to_string(), p));
    if !(d.size.iter().all(|s| *s > 0.0 && s.is_finite())) {
        return fail("size", format!("{:?} must be positive and finite", d.size));
    }
    if !d.height.is_finite() {
        return fail("height", format!("{} is not finite", d.height));
    }
    let sample: Box<dyn Fn(f64, f64) -> (f64, f64, f64)>;
    let default_res;
    match (&d.function, &d.image) {
        (Some(f), None) => {
            let f = *f;
            sample = Box::new(move |x, z| f.eval(x, z));
            default_res = [128, 128];
        }
        (None, Some(path)) => {
            let full = if path.is_absolute() { path.clone() } else { base.join(path) };
            let name = full.display().to_string();
            let bytes = crate::files::read_input(&full, super::texture::MAX_FILE_BYTES)
                .map_err(|e| ("image".to_string(), format!("{name} {e}")))?;
            let img = super::texture::decode_image(&bytes, &name).map_err(|e| ("image".to_string(), e))?.to_luma32f();
            let (w, h) = img.dimensions();
            if w < 2 || h < 2 {
                return fail("image", format!("{}: {w} x {h} is too small for a grid", full.display()));
            }
            let [sx, sz] = d.size;
            // Bilinear in the image, pixel centres at the grid's ends; slopes by central
            // differences half a pixel either way.
            let at = move |x: f64, z: f64| -> f64 {
                let u = ((x / sx + 0.5) * (w - 1) as f64).clamp(0.0, (w - 1) as f64);
                let v = ((z / sz + 0.5) * (h - 1) as f64).clamp(0.0, (h - 1) as f64);
                let (i, j) = ((u.floor() as u32).min(w - 2), (v.floor() as u32).min(h - 2));
                let (fu, fv) = (u - i as f64, v - j as f64);
                let p = |a: u32, b: u32| img.get_pixel(a, b).0[0] as f64;
                let top = p(i, j) * (1.0 - fu) + p(i + 1, j) * fu;
                let bottom = p(i, j + 1) * (1.0 - fu) + p(i + 1, j + 1) * fu;
                top * (1.0 - fv) + bottom * fv
            };
            let (hx, hz) = (sx / (w - 1) as f64 / 2.0, sz / (h - 1) as f64 / 2.0);
            sample = Box::new(move |x, z| {
                (at(x, z), (at(x + hx, z) - at(x - hx, z)) / (2.0 * hx), (at(x, z + hz) - at(x, z - hz)) / (2.0 * hz))
            });
            default_res = [w - 1, h - 1];
        }
        _ => return fail("function", "give exactly one of function and image".into()),
    }
    let [nx, nz] = d.resolution.unwrap_or(default_res);
    if !(1..=2048).contains(&nx) || !(1..=2048).contains(&nz) {
        return fail("resolution", format!("[{nx}, {nz}]: each must be in 1..=2048"));
    }
    Ok(grid(&*sample, d.size, d.height, nx, nz))
}

fn grid(f: &dyn Fn(f64, f64) -> (f64, f64, f64), size: [f64; 2], height: f64, nx: u32, nz: u32) -> Mesh {
    let mut m = Mesh::default();
    for j in 0..=nz {
        for i in 0..=nx {
            let (u, v) = (i as f64 / nx as f64, j as f64 / nz as f64);
            let (x, z) = ((u - 0.5) * size[0], (v - 0.5) * size[1]);
            let (y, dx, dz) = f(x, z);
            m.positions.push([x as f32, (height * y) as f32, z as f32]);
            m.normals.push(DVec3::new(-height * dx, 1.0, -height * dz).normalize().as_vec3().to_array());
            m.uvs.push([u as f32, v as f32]);
        }
    }
    let row = nx + 1;
    for j in 0..nz {
        for i in 0..nx {
            let a = j * row + i;
            // Counter-clockwise seen from +y: (x, z), (x, z + 1), (x + 1, z) and so on.
            m.indices.extend([a, a + row, a + 1, a + 1, a + row, a + row + 1]);
        }
    }
    m
}

/// The largest vertical distance between the grid's triangles and the exact function, at
/// each cell's centre and edge midpoints (scaled by `height`).
pub fn height_error(f: HeightFunction, size: [f64; 2], height: f64, nx: u32, nz: u32) -> f64 {
    let m = grid(&|x, z| f.eval(x, z), size, height, nx, nz);
    let p = |i: u32, j: u32| DVec3::from(m.positions[(j * (nx + 1) + i) as usize].map(f64::from));
    let mut worst = 0.0f64;
    for j in 0..nz {
        for i in 0..nx {
            // Midpoints of the cell's edges and of the diagonal the two triangles share.
            for (a, b) in [(p(i, j), p(i + 1, j)), (p(i, j), p(i, j + 1)), (p(i + 1, j), p(i, j + 1))] {
                let mid = (a + b) / 2.0;
                worst = worst.max((height * f.eval(mid.x, mid.z).0 - mid.y).abs());
            }
        }
    }
    worst
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normals_are_the_exact_ones_and_the_grid_faces_up() {
        for f in [HeightFunction::Waves, HeightFunction::Saddle, HeightFunction::Gaussian] {
            let d = HeightFieldDesc { function: Some(f), resolution: Some([32, 24]), height: 1.5, ..Default::default() };
            let m = build(&d, Path::new(".")).unwrap();
            m.check().unwrap();
            assert_eq!(m.indices.len(), 32 * 24 * 6);
            for t in m.indices.chunks_exact(3) {
                let [a, b, c] = [t[0], t[1], t[2]].map(|i| glam::Vec3::from(m.positions[i as usize]));
                assert!((b - a).cross(c - a).y > 0.0, "{f:?}: a triangle faces down");
            }
            // The normal is perpendicular to the surface's two tangents, by finite differences.
            for (p, n) in m.positions.iter().zip(&m.normals).step_by(37) {
                let (x, z) = (p[0] as f64, p[2] as f64);
                let e = 1e-6;
                let tx = DVec3::new(2.0 * e, 1.5 * (f.eval(x + e, z).0 - f.eval(x - e, z).0), 0.0);
                let tz = DVec3::new(0.0, 1.5 * (f.eval(x, z + e).0 - f.eval(x, z - e).0), 2.0 * e);
                let n = DVec3::from(n.map(f64::from));
                assert!(n.dot(tx.normalize()).abs() < 1e-5 && n.dot(tz.normalize()).abs() < 1e-5, "{f:?} at {p:?}");
            }
        }
    }

    /// The grid's error falls as the square of the cell size.
    #[test]
    fn the_height_error_falls_with_the_resolution() {
        let e: Vec<f64> = [16, 32, 64].iter().map(|&n| height_error(HeightFunction::Waves, [2.0, 2.0], 1.0, n, n)).collect();
        for w in e.windows(2) {
            assert!((3.2..4.8).contains(&(w[0] / w[1])), "{e:?}");
        }
    }

    #[test]
    fn bad_height_fields_name_the_key() {
        let e = |d: HeightFieldDesc| build(&d, Path::new(".")).unwrap_err();
        assert_eq!(e(HeightFieldDesc::default()).0, "function");
        assert_eq!(e(HeightFieldDesc { function: Some(HeightFunction::Waves), size: [0.0, 1.0], ..Default::default() }).0, "size");
        assert_eq!(
            e(HeightFieldDesc { function: Some(HeightFunction::Waves), resolution: Some([0, 4]), ..Default::default() }).0,
            "resolution"
        );
        let missing = e(HeightFieldDesc { image: Some("no-such.png".into()), ..Default::default() });
        assert!(missing.0 == "image" && missing.1.contains("no-such.png"), "{missing:?}");
    }
}
