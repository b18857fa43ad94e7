//! Implicit surfaces f(x, y, z) = 0 (inside where f < 0) from a fixed set of functions,
//! polygonized by surface nets (dual contouring without the quadric fit): one vertex per grid
//! cell the surface crosses, at the mean of its edge crossings, then moved onto the surface by
//! Newton steps along the gradient; one quad per grid edge the surface crosses, joining the
//! four cells around it, turned so that it faces along the gradient. Normals are the
//! normalized gradient. `surface_error` measures the result against the exact surface.

use glam::DVec3;
use serde::{Deserialize, Serialize};

use super::mesh::Mesh;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ImplicitFunction {
    /// The unit sphere, |p| - 1.
    #[default]
    Sphere,
    /// Ring radius 1 about y, tube radius `minor_radius`.
    Torus,
    /// Blinn's blobs: 1 - sum r_i^2 / |p - c_i|^2 over `balls` [x, y, z, r].
    Metaballs,
}

/// `mesh = { implicit = { function = "metaballs", balls = [[...]], resolution = 48 } }`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ImplicitDesc {
    pub function: ImplicitFunction,
    pub balls: Vec<[f64; 4]>,
    pub minor_radius: f64,
    /// Grid cells along the longest side of the bounds, 4..=256.
    pub resolution: u32,
}

impl Default for ImplicitDesc {
    fn default() -> Self {
        ImplicitDesc { function: ImplicitFunction::Sphere, balls: Vec::new(), minor_radius: 0.25, resolution: 48 }
    }
}

/// A checked implicit function with its value and gradient.
#[derive(Debug, Clone, PartialEq)]
pub struct Implicit {
    pub function: ImplicitFunction,
    pub balls: Vec<(DVec3, f64)>,
    pub minor: f64,
}

impl Implicit {
    pub fn from_desc(d: &ImplicitDesc) -> Result<Implicit, (String, String)> {
        let fail = |k: &str, p: String| Err((k.to_string(), p));
        if !(4..=256).contains(&d.resolution) {
            return fail("resolution", format!("{} is not in 4..=256", d.resolution));
        }
        if d.function == ImplicitFunction::Torus && !(d.minor_radius > 0.0 && d.minor_radius < 1.0) {
            return fail("minor_radius", format!("{} is not in (0, 1)", d.minor_radius));
        }
        if d.function == ImplicitFunction::Metaballs {
            if d.balls.is_empty() || d.balls.len() > 64 {
                return fail("balls", format!("metaballs need 1 to 64 balls [x, y, z, r], found {}", d.balls.len()));
            }
            if let Some(i) = d.balls.iter().position(|b| !b.iter().all(|x| x.is_finite()) || !(b[3] > 0.0)) {
                return fail("balls", format!("ball {i} needs finite coordinates and a positive radius"));
            }
        }
        let balls = d.balls.iter().map(|b| (DVec3::new(b[0], b[1], b[2]), b[3])).collect();
        Ok(Implicit { function: d.function, balls, minor: d.minor_radius })
    }

    pub fn value(&self, p: DVec3) -> f64 {
        match self.function {
            ImplicitFunction::Sphere => p.length() - 1.0,
            ImplicitFunction::Torus => {
                let q = (p.x * p.x + p.z * p.z).sqrt() - 1.0;
                (q * q + p.y * p.y).sqrt() - self.minor
            }
            ImplicitFunction::Metaballs => 1.0 - self.balls.iter().map(|(c, r)| r * r / (p - *c).length_squared().max(1e-24)).sum::<f64>(),
        }
    }

    /// The exact gradient.
    pub fn gradient(&self, p: DVec3) -> DVec3 {
        match self.function {
            ImplicitFunction::Sphere => p.normalize_or_zero(),
            ImplicitFunction::Torus => {
                let ring = (p.x * p.x + p.z * p.z).sqrt();
                let c = if ring > 0.0 { DVec3::new(p.x / ring, 0.0, p.z / ring) } else { DVec3::X };
                (p - c).normalize_or_zero()
            }
            ImplicitFunction::Metaballs => {
                self.balls.iter().map(|(c, r)| (p - *c) * (2.0 * r * r / (p - *c).length_squared().max(1e-24).powi(2))).sum()
            }
        }
    }

    /// A box holding the surface, with a margin of a few cells.
    pub fn bounds(&self) -> (DVec3, DVec3) {
        match self.function {
            ImplicitFunction::Sphere => (DVec3::splat(-1.2), DVec3::splat(1.2)),
            ImplicitFunction::Torus => {
                let r = 1.0 + self.minor;
                (DVec3::new(-r, -self.minor, -r) * 1.15, DVec3::new(r, self.minor, r) * 1.15)
            }
            ImplicitFunction::Metaballs => {
                // Outside every ball's sqrt(n) r the sum is below 1: the surface lies within.
                let k = (self.balls.len() as f64).sqrt() * 1.1;
                let lo = self.balls.iter().map(|(c, r)| *c - DVec3::splat(r * k)).fold(DVec3::splat(f64::MAX), DVec3::min);
                let hi = self.balls.iter().map(|(c, r)| *c + DVec3::splat(r * k)).fold(DVec3::splat(f64::MIN), DVec3::max);
                (lo, hi)
            }
        }
    }

    /// The distance to the surface to first order, |f| / |grad f|.
    pub fn distance(&self, p: DVec3) -> f64 {
        self.value(p).abs() / self.gradient(p).length().max(1e-300)
    }
}

/// Polygonizes `f` on a grid of `resolution` cells along the longest side of its bounds.
pub fn polygonize(f: &Implicit, resolution: u32) -> Mesh {
    let (lo, hi) = f.bounds();
    let h = (hi - lo).max_element() / resolution as f64;
    let n = ((hi - lo) / h).ceil().as_uvec3() + glam::UVec3::ONE;
    let (nx, ny, nz) = (n.x as usize + 1, n.y as usize + 1, n.z as usize + 1);
    let at = |i: usize, j: usize, k: usize| lo + DVec3::new(i as f64, j as f64, k as f64) * h;
    let idx = |i: usize, j: usize, k: usize| (k * ny + j) * nx + i;
    let mut value = vec![0.0; nx * ny * nz];
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                value[idx(i, j, k)] = f.value(at(i, j, k));
            }
        }
    }
    let inside = |v: f64| v < 0.0;
    // One vertex per crossed cell (cells indexed by their lowest corner).
    let mut cell_vertex = vec![u32::MAX; nx * ny * nz];
    let mut m = Mesh::default();
    const CORNERS: [(usize, usize, usize); 8] = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (1, 1, 0), (0, 0, 1), (1, 0, 1), (0, 1, 1), (1, 1, 1)];
    const EDGES: [(usize, usize); 12] = [(0, 1), (2, 3), (4, 5), (6, 7), (0, 2), (1, 3), (4, 6), (5, 7), (0, 4), (1, 5), (2, 6), (3, 7)];
    for k in 0..nz - 1 {
        for j in 0..ny - 1 {
            for i in 0..nx - 1 {
                let v = CORNERS.map(|(a, b, c)| value[idx(i + a, j + b, k + c)]);
                if v.iter().all(|x| inside(*x)) || v.iter().all(|x| !inside(*x)) {
                    continue;
                }
                let (mut sum, mut count) = (DVec3::ZERO, 0.0);
                for (a, b) in EDGES {
                    if inside(v[a]) != inside(v[b]) {
                        let t = v[a] / (v[a] - v[b]);
                        let (ca, cb) = (CORNERS[a], CORNERS[b]);
                        let pa = at(i + ca.0, j + ca.1, k + ca.2);
                        let pb = at(i + cb.0, j + cb.1, k + cb.2);
                        sum += pa + (pb - pa) * t;
                        count += 1.0;
                    }
                }
                let mut p = sum / count;
                // Newton along the gradient, each step kept to a cell.
                for _ in 0..4 {
                    let g = f.gradient(p);
                    let step = g * (f.value(p) / g.length_squared().max(1e-300));
                    p -= if step.length() > h { step * (h / step.length()) } else { step };
                }
                cell_vertex[idx(i, j, k)] = m.positions.len() as u32;
                m.positions.push(p.as_vec3().to_array());
                let g = f.gradient(p).try_normalize().unwrap_or(DVec3::Y);
                m.normals.push(g.as_vec3().to_array());
            }
        }
    }
    // A quad per crossed grid edge, from the four cells around it; edge along axis a, the
    // other two axes (b, c) cyclic, cells (b-1, c-1), (b, c-1), (b, c), (b-1, c) face a.
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let here = value[idx(i, j, k)];
                for axis in 0..3 {
                    let (di, dj, dk) = [(1, 0, 0), (0, 1, 0), (0, 0, 1)][axis];
                    let (ei, ej, ek) = (i + di, j + dj, k + dk);
                    if ei >= nx || ej >= ny || ek >= nz {
                        continue;
                    }
                    let there = value[idx(ei, ej, ek)];
                    if inside(here) == inside(there) {
                        continue;
                    }
                    let p = [i as isize, j as isize, k as isize];
                    let (b, c) = ((axis + 1) % 3, (axis + 2) % 3);
                    let cell = |db: isize, dc: isize| -> Option<u32> {
                        let mut q = p;
                        q[b] += db;
                        q[c] += dc;
                        if q.iter().any(|x| *x < 0) || q[0] as usize >= nx - 1 || q[1] as usize >= ny - 1 || q[2] as usize >= nz - 1 {
                            return None;
                        }
                        let v = cell_vertex[idx(q[0] as usize, q[1] as usize, q[2] as usize)];
                        (v != u32::MAX).then_some(v)
                    };
                    let (Some(q0), Some(q1), Some(q2), Some(q3)) = (cell(-1, -1), cell(0, -1), cell(0, 0), cell(-1, 0)) else { continue };
                    // Inside first: the gradient points along +axis, the quad faces it.
                    if inside(here) {
                        m.indices.extend([q0, q1, q2, q0, q2, q3]);
                    } else {
                        m.indices.extend([q0, q2, q1, q0, q3, q2]);
                    }
                }
            }
        }
    }
    m
}

/// How far the polygonized surface strays from the exact one: the largest distance of the
/// vertices and of the triangles' centroids (where a flat triangle is farthest from a curved
/// surface) to it, and the largest angle (degrees) between a vertex normal and the exact
/// normal at the nearest surface point.
pub fn surface_error(f: &Implicit, m: &Mesh) -> (f64, f64, f64) {
    let p = |i: u32| DVec3::from(m.positions[i as usize].map(f64::from));
    let vertex = m.positions.iter().map(|q| f.distance(DVec3::from(q.map(f64::from)))).fold(0.0, f64::max);
    let centroid = m.indices.chunks_exact(3).map(|t| f.distance((p(t[0]) + p(t[1]) + p(t[2])) / 3.0)).fold(0.0, f64::max);
    let angle = m
        .positions
        .iter()
        .zip(&m.normals)
        .map(|(q, n)| {
            let exact = f.gradient(DVec3::from(q.map(f64::from))).normalize_or_zero();
            exact.dot(DVec3::from(n.map(f64::from)).normalize_or_zero()).clamp(-1.0, 1.0).acos().to_degrees()
        })
        .fold(0.0, f64::max);
    (vertex, centroid, angle)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn of(d: ImplicitDesc) -> Implicit {
        Implicit::from_desc(&d).unwrap()
    }

    /// The sphere's vertices lie on it (Newton), its centroids within the chord error of
    /// the cell size, which falls as h^2; every triangle faces along the gradient.
    #[test]
    fn the_sphere_polygonizes_onto_itself() {
        let f = of(ImplicitDesc::default());
        let mut last = f64::MAX;
        for res in [16, 32, 64] {
            let m = polygonize(&f, res);
            m.check().unwrap();
            let (v, c, a) = surface_error(&f, &m);
            println!("res {res}: {} triangles, vertex {v:.2e}, centroid {c:.2e}, normal {a:.2e} deg", m.indices.len() / 3);
            // On the surface to f32 rounding of the stored positions.
            assert!(v < 2e-7 && a < 1e-4, "{v} {a}");
            assert!(c < last / 3.0, "{c} after {last}");
            last = c;
            for t in m.indices.chunks_exact(3) {
                let [a, b, c] = [t[0], t[1], t[2]].map(|i| DVec3::from(m.positions[i as usize].map(f64::from)));
                let n = (b - a).cross(c - a);
                assert!(n.dot((a + b + c) / 3.0) > 0.0, "a triangle faces inward");
            }
        }
    }

    /// Closed: every edge is shared by exactly two triangles.
    #[test]
    fn torus_and_metaballs_are_closed_and_near_their_surfaces() {
        let torus = of(ImplicitDesc { function: ImplicitFunction::Torus, minor_radius: 0.3, ..Default::default() });
        let blobs = of(ImplicitDesc {
            function: ImplicitFunction::Metaballs,
            balls: vec![[-0.5, 0.0, 0.0, 0.5], [0.5, 0.1, 0.0, 0.45], [0.0, 0.6, 0.2, 0.35]],
            ..Default::default()
        });
        for f in [torus, blobs] {
            let m = polygonize(&f, 48);
            m.check().unwrap();
            let mut edges = std::collections::HashMap::new();
            for t in m.indices.chunks_exact(3) {
                for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                    *edges.entry((a.min(b), a.max(b))).or_insert(0) += 1;
                }
            }
            assert!(edges.values().all(|c| *c == 2), "{:?}: open or non-manifold edges", f.function);
            let (v, c, _) = surface_error(&f, &m);
            assert!(v < 1e-6 && c < 0.01, "{:?}: {v} {c}", f.function);
        }
    }

    #[test]
    fn bad_implicit_settings_name_the_key() {
        let e = |d: ImplicitDesc| Implicit::from_desc(&d).unwrap_err().0;
        assert_eq!(e(ImplicitDesc { resolution: 2, ..Default::default() }), "resolution");
        assert_eq!(e(ImplicitDesc { function: ImplicitFunction::Metaballs, ..Default::default() }), "balls");
        assert_eq!(
            e(ImplicitDesc { function: ImplicitFunction::Metaballs, balls: vec![[0.0, 0.0, 0.0, -1.0]], ..Default::default() }),
            "balls"
        );
        assert_eq!(e(ImplicitDesc { function: ImplicitFunction::Torus, minor_radius: 1.5, ..Default::default() }), "minor_radius");
    }
}
