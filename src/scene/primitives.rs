//! Built-in meshes, unit-sized and centred on the origin, counter-clockwise outside.
//! Plane: 2x2 in xz facing +y. Cube: side 2. Sphere: radius 1. Cylinder and cone: radius 1,
//! height 2 along y. Torus: ring radius 1 about y, tube radius `minor`.

use std::f32::consts::{PI, TAU};

use glam::Vec3;

use super::mesh::Mesh;
use super::mesh_desc::Primitive;

pub fn build(p: Primitive, segments: u32, rings: u32, minor: f32) -> Mesh {
    let (s, r) = (segments.max(3), rings.max(2));
    match p {
        Primitive::Plane => plane(),
        Primitive::Disc => disc(s),
        Primitive::Cube => cube(),
        Primitive::Sphere => sphere(s, r),
        Primitive::Cylinder => lathe(&[(1.0, -1.0), (1.0, 1.0)], s, true, true),
        Primitive::Cone => lathe(&[(1.0, -1.0), (0.0, 1.0)], s, true, false),
        Primitive::Torus => torus(s, r, minor),
    }
}

fn push(m: &mut Mesh, p: Vec3, n: Vec3, uv: [f32; 2]) -> u32 {
    m.positions.push(p.to_array());
    m.normals.push(n.to_array());
    m.uvs.push(uv);
    m.positions.len() as u32 - 1
}

/// A quad from four corners, counter-clockwise seen from where `n` points.
fn quad(m: &mut Mesh, corners: [Vec3; 4], n: Vec3) {
    let uvs = [[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]];
    let i: Vec<u32> = corners.iter().zip(uvs).map(|(c, uv)| push(m, *c, n, uv)).collect();
    m.indices.extend([i[0], i[1], i[2], i[0], i[2], i[3]]);
}

fn plane() -> Mesh {
    let mut m = Mesh::default();
    quad(&mut m, [Vec3::new(-1.0, 0.0, 1.0), Vec3::new(1.0, 0.0, 1.0), Vec3::new(1.0, 0.0, -1.0), Vec3::new(-1.0, 0.0, -1.0)], Vec3::Y);
    m
}

fn disc(segments: u32) -> Mesh {
    let mut m = Mesh::default();
    let centre = push(&mut m, Vec3::ZERO, Vec3::Y, [0.5, 0.5]);
    for i in 0..segments {
        let a = TAU * i as f32 / segments as f32;
        let (s, c) = a.sin_cos();
        push(&mut m, Vec3::new(c, 0.0, -s), Vec3::Y, [0.5 + 0.5 * c, 0.5 + 0.5 * s]);
    }
    for i in 0..segments {
        // Counter-clockwise seen from +y: angle grows from +x towards -z.
        m.indices.extend([centre, 1 + i, 1 + (i + 1) % segments]);
    }
    m
}

/// Planar convex polygons as triangle fans with flat normals; the error names the first
/// polygon with fewer than 3 corners, a non-finite corner or no area.
pub fn polygons(polys: &[Vec<[f64; 3]>]) -> Result<Mesh, String> {
    let mut m = Mesh::default();
    for (i, p) in polys.iter().enumerate() {
        if p.len() < 3 || p.iter().flatten().any(|c| !c.is_finite()) {
            return Err(format!("polygon {i} needs at least 3 finite corners"));
        }
        let v: Vec<glam::DVec3> = p.iter().map(|c| glam::DVec3::from(*c)).collect();
        // Newell's normal: robust for any planar polygon, its length twice the area.
        let mut n = glam::DVec3::ZERO;
        for k in 0..v.len() {
            n += v[k].cross(v[(k + 1) % v.len()]);
        }
        let n = n.try_normalize().ok_or_else(|| format!("polygon {i} has no area"))?.as_vec3();
        let first = m.positions.len() as u32;
        for c in &v {
            push(&mut m, c.as_vec3(), n, [0.0, 0.0]);
        }
        for k in 1..v.len() as u32 - 1 {
            m.indices.extend([first, first + k, first + k + 1]);
        }
    }
    Ok(m)
}

fn cube() -> Mesh {
    let mut m = Mesh::default();
    for (n, u, v) in [
        (Vec3::X, Vec3::NEG_Z, Vec3::Y),
        (Vec3::NEG_X, Vec3::Z, Vec3::Y),
        (Vec3::Y, Vec3::X, Vec3::NEG_Z),
        (Vec3::NEG_Y, Vec3::X, Vec3::Z),
        (Vec3::Z, Vec3::X, Vec3::Y),
        (Vec3::NEG_Z, Vec3::NEG_X, Vec3::Y),
    ] {
        quad(&mut m, [n - u - v, n + u - v, n + u + v, n - u + v], n);
    }
    m
}

fn sphere(segments: u32, rings: u32) -> Mesh {
    let mut m = Mesh::default();
    for ring in 0..=rings {
        let v = ring as f32 / rings as f32;
        let theta = v * PI;
        for seg in 0..=segments {
            let u = seg as f32 / segments as f32;
            let phi = u * TAU;
            let p = Vec3::new(theta.sin() * phi.sin(), theta.cos(), theta.sin() * phi.cos());
            // The normal from the partial derivatives (the limit at the poles).
            let n = super::parametric::normal(&super::parametric::Sphere, u as f64, v as f64).as_vec3();
            push(&mut m, p, n, [u, v]);
        }
    }
    let row = segments + 1;
    for ring in 0..rings {
        for seg in 0..segments {
            let (a, b) = (ring * row + seg, (ring + 1) * row + seg);
            // The pole rows collapse to a point: skip their zero-area triangles.
            if ring != 0 {
                m.indices.extend([a, b, a + 1]);
            }
            if ring != rings - 1 {
                m.indices.extend([a + 1, b, b + 1]);
            }
        }
    }
    m
}

/// A surface of revolution about y through the profile points (radius, y), bottom to top,
/// with optional flat caps.
fn lathe(profile: &[(f32, f32)], segments: u32, bottom_cap: bool, top_cap: bool) -> Mesh {
    let mut m = Mesh::default();
    let row = segments + 1;
    for w in profile.windows(2) {
        let ((r0, y0), (r1, y1)) = (w[0], w[1]);
        // The side's normal in the profile plane: perpendicular to the profile edge.
        let (dr, dy) = (r1 - r0, y1 - y0);
        let (nr, ny) = (dy, -dr);
        let len = (nr * nr + ny * ny).sqrt();
        let base = m.positions.len() as u32;
        for (r, y, v) in [(r0, y0, 1.0), (r1, y1, 0.0)] {
            for seg in 0..=segments {
                let u = seg as f32 / segments as f32;
                let (s, c) = (u * TAU).sin_cos();
                let n = Vec3::new(nr / len * s, ny / len, nr / len * c);
                push(&mut m, Vec3::new(r * s, y, r * c), n, [u, v]);
            }
        }
        for seg in 0..segments {
            let (a, b) = (base + seg, base + row + seg);
            m.indices.extend([a, a + 1, b + 1]);
            if r1 > 0.0 {
                m.indices.extend([a, b + 1, b]);
            }
        }
    }
    let mut cap = |r: f32, y: f32, up: bool| {
        let n = if up { Vec3::Y } else { Vec3::NEG_Y };
        let center = push(&mut m, Vec3::new(0.0, y, 0.0), n, [0.5, 0.5]);
        let first = m.positions.len() as u32;
        for seg in 0..=segments {
            let (s, c) = (seg as f32 / segments as f32 * TAU).sin_cos();
            push(&mut m, Vec3::new(r * s, y, r * c), n, [0.5 + 0.5 * s, 0.5 + 0.5 * c]);
        }
        for seg in 0..segments {
            let (a, b) = (first + seg, first + seg + 1);
            m.indices.extend(if up { [center, a, b] } else { [center, b, a] });
        }
    };
    if let (true, Some(&(r, y))) = (bottom_cap, profile.first()) {
        cap(r, y, false);
    }
    if let (true, Some(&(r, y))) = (top_cap, profile.last()) {
        cap(r, y, true);
    }
    m
}

fn torus(segments: u32, rings: u32, minor: f32) -> Mesh {
    let mut m = Mesh::default();
    for seg in 0..=segments {
        let u = seg as f32 / segments as f32;
        let (s, c) = (u * TAU).sin_cos();
        let center = Vec3::new(s, 0.0, c);
        for ring in 0..=rings {
            let v = ring as f32 / rings as f32;
            let (ts, tc) = (v * TAU).sin_cos();
            let offset = center * tc + Vec3::Y * ts;
            let n = super::parametric::normal(&super::parametric::Torus { minor: minor as f64 }, u as f64, v as f64).as_vec3();
            push(&mut m, center + offset * minor, n, [u, v]);
        }
    }
    let row = rings + 1;
    for seg in 0..segments {
        for ring in 0..rings {
            let (a, b) = (seg * row + ring, (seg + 1) * row + ring);
            m.indices.extend([a, b, b + 1, a, b + 1, a + 1]);
        }
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::mesh::face_cross;

    /// Every triangle's winding must agree with the stored normals: outward, CCW outside.
    #[test]
    fn primitives_are_valid_and_wound_outward() {
        for p in
            [Primitive::Plane, Primitive::Disc, Primitive::Cube, Primitive::Sphere, Primitive::Cylinder, Primitive::Cone, Primitive::Torus]
        {
            let m = build(p, 24, 12, 0.3);
            m.check().unwrap_or_else(|e| panic!("{p:?}: {e}"));
            for tri in m.indices.chunks_exact(3) {
                let cross = face_cross(&m.positions, [tri[0], tri[1], tri[2]]);
                let avg: Vec3 = tri.iter().map(|i| Vec3::from(m.normals[*i as usize])).sum();
                assert!(cross.length() > 0.0, "{p:?}: degenerate triangle {tri:?}");
                assert!(cross.dot(avg) > 0.0, "{p:?}: triangle {tri:?} is wound against its normals");
            }
        }
    }

    #[test]
    fn polygons_are_fans_facing_their_winding() {
        let square = vec![[0.0, 1.0, 0.0], [0.0, 1.0, 2.0], [2.0, 1.0, 2.0], [2.0, 1.0, 0.0]];
        let m = polygons(&[square]).unwrap();
        m.check().unwrap();
        assert_eq!(m.indices.len(), 6);
        // Counter-clockwise seen from above (x right, z towards the viewer): the normal is +y.
        assert!(m.normals.iter().all(|n| *n == [0.0, 1.0, 0.0]), "{:?}", m.normals);
        let area: f32 = m.indices.chunks_exact(3).map(|t| 0.5 * face_cross(&m.positions, [t[0], t[1], t[2]]).length()).sum();
        assert!((area - 4.0).abs() < 1e-6);
        assert!(polygons(&[vec![[0.0; 3], [1.0, 0.0, 0.0]]]).unwrap_err().contains("polygon 0"));
        assert!(polygons(&[vec![[0.0; 3], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]]]).unwrap_err().contains("no area"));
        assert!(polygons(&[vec![[0.0; 3], [1.0, f64::NAN, 0.0], [2.0, 0.0, 0.0]]]).is_err());
    }
}
