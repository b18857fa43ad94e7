//! Bicubic Bezier patches (Newell's teapot format) as a mesh source, evaluated on the CPU at
//! load: `mesh = { patches = "teapot.bpt", patch_level = 8 }`. The file: a line with the patch
//! count, a line of 16 one-based control-point indices per patch (row by row), a line with
//! the point count, a line "x, y, z" per point (the teaset is z-up). Positions and normals
//! come from the Bernstein basis and its derivatives (n = dp/du x dp/dv); at the degenerate
//! corners (a row of coincident control points, the lid's knob, the bottom) the normal is the
//! limit from the neighbouring rows (`parametric::normal`). Every patch is cut on the same
//! (level + 1)^2 grid, so neighbours meet at the same points: no cracks.

use glam::{DVec3, Vec3};

use super::mesh::{Mesh, PatchNet};
use super::parametric::{self, Parametric};
use crate::curves::{Basis, Cubic};

/// One bicubic Bezier patch: control points row by row (p[4 i + j]: i along v, j along u).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BezierPatch(pub [DVec3; 16]);

fn bernstein(t: f64) -> [f64; 4] {
    let s = 1.0 - t;
    [s * s * s, 3.0 * s * s * t, 3.0 * s * t * t, t * t * t]
}

fn bernstein_derivative(t: f64) -> [f64; 4] {
    let s = 1.0 - t;
    [-3.0 * s * s, 3.0 * s * s - 6.0 * s * t, 6.0 * s * t - 3.0 * t * t, 3.0 * t * t]
}

impl BezierPatch {
    fn combine(&self, bu: [f64; 4], bv: [f64; 4]) -> DVec3 {
        let mut p = DVec3::ZERO;
        for (i, wv) in bv.iter().enumerate() {
            for (j, wu) in bu.iter().enumerate() {
                p += self.0[4 * i + j] * (wu * wv);
            }
        }
        p
    }
}

impl Parametric for BezierPatch {
    fn point(&self, u: f64, v: f64) -> DVec3 {
        self.combine(bernstein(u), bernstein(v))
    }
    fn du(&self, u: f64, v: f64) -> DVec3 {
        self.combine(bernstein_derivative(u), bernstein(v))
    }
    fn dv(&self, u: f64, v: f64) -> DVec3 {
        self.combine(bernstein(u), bernstein_derivative(v))
    }
    fn orientation(&self) -> f64 {
        1.0
    }
}

impl BezierPatch {
    /// The uniform bicubic B-spline patch on these 16 points (row by row), as the Bezier
    /// patch of the same surface: each row, then each column, through the B-spline to
    /// Bezier change of basis (exact: the map is linear).
    pub fn from_bspline(g: &[DVec3; 16]) -> BezierPatch {
        let convert = |four: [DVec3; 4]| Cubic::new(Basis::BSpline, four).to_bezier();
        let mut rows = [DVec3::ZERO; 16];
        for i in 0..4 {
            let r = convert([g[4 * i], g[4 * i + 1], g[4 * i + 2], g[4 * i + 3]]);
            rows[4 * i..4 * i + 4].copy_from_slice(&r);
        }
        let mut out = [DVec3::ZERO; 16];
        for j in 0..4 {
            let c = convert([rows[j], rows[4 + j], rows[8 + j], rows[12 + j]]);
            for i in 0..4 {
                out[4 * i + j] = c[i];
            }
        }
        BezierPatch(out)
    }
}

/// Which way patches face (where du x dv points).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PatchOrientation {
    /// Outward: as given when the patches enclose a positive volume (du x dv outward),
    /// flipped when they enclose a negative one. Newell's teacup and teaspoon are wound
    /// the other way from his teapot (measured: the cup's outer wall faces into the
    /// porcelain), so this turns them out.
    #[default]
    Auto,
    AsGiven,
    Flipped,
}

/// The same patches facing the other way: u and v swapped (each 4 x 4 net transposed).
pub fn flipped(patches: &[BezierPatch]) -> Vec<BezierPatch> {
    patches.iter().map(|p| BezierPatch(std::array::from_fn(|k| p.0[4 * (k % 4) + k / 4]))).collect()
}

/// The volume the triangles enclose, by the divergence theorem (sum of p0 . (p1 x p2) / 6):
/// positive when they face outward; near zero for an open sheet.
pub fn signed_volume(m: &Mesh) -> f64 {
    let p = |i: u32| DVec3::from(m.positions[i as usize].map(f64::from));
    m.indices.chunks_exact(3).map(|t| p(t[0]).dot(p(t[1]).cross(p(t[2])))).sum::<f64>() / 6.0
}

/// Tessellates at `level`, facing as `orientation` says.
pub fn oriented_mesh(patches: Vec<BezierPatch>, level: u32, orientation: PatchOrientation) -> Mesh {
    match orientation {
        PatchOrientation::AsGiven => tessellate(&patches, level),
        PatchOrientation::Flipped => tessellate(&flipped(&patches), level),
        PatchOrientation::Auto => {
            let m = tessellate(&patches, level);
            if signed_volume(&m) < 0.0 {
                tessellate(&flipped(&patches), level)
            } else {
                m
            }
        }
    }
}

/// How a patch's 16 points (or a grid's) are read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PatchBasis {
    /// Bicubic Bezier: a grid of 3k + 1 by 3m + 1 points is k x m patches sharing borders
    /// (C0; G1 where the points either side of a border are collinear).
    #[default]
    Bezier,
    /// Uniform bicubic B-spline: an r x c grid (r, c >= 4) is (r - 3) x (c - 3) patches,
    /// C2 across every border; the surface passes through none of the points.
    Bspline,
}

/// The patches of a grid of control points (rows of points): errors say which row, point
/// or count is wrong.
pub fn from_grid(grid: &[Vec<[f64; 3]>], basis: PatchBasis) -> Result<Vec<BezierPatch>, String> {
    let rows = grid.len();
    let cols = grid.first().map_or(0, |r| r.len());
    if let Some(i) = grid.iter().position(|r| r.len() != cols) {
        return Err(format!("row {i} has {} points, row 0 has {cols}", grid[i].len()));
    }
    for (i, r) in grid.iter().enumerate() {
        if let Some(j) = r.iter().position(|p| !p.iter().all(|c| c.is_finite())) {
            return Err(format!("point [{i}][{j}] is not finite"));
        }
    }
    let at = |i: usize, j: usize| DVec3::from(grid[i][j]);
    let window = |i0: usize, j0: usize| {
        let mut g = [DVec3::ZERO; 16];
        for i in 0..4 {
            for j in 0..4 {
                g[4 * i + j] = at(i0 + i, j0 + j);
            }
        }
        g
    };
    match basis {
        PatchBasis::Bezier => {
            if rows < 4 || cols < 4 || (rows - 1) % 3 != 0 || (cols - 1) % 3 != 0 {
                return Err(format!("a Bezier grid needs 3k + 1 rows and 3m + 1 points a row (k, m >= 1), found {rows} x {cols}"));
            }
            Ok((0..(rows - 1) / 3).flat_map(|pi| (0..(cols - 1) / 3).map(move |pj| BezierPatch(window(3 * pi, 3 * pj)))).collect())
        }
        PatchBasis::Bspline => {
            if rows < 4 || cols < 4 {
                return Err(format!("a B-spline grid needs at least 4 x 4 points, found {rows} x {cols}"));
            }
            Ok((0..rows - 3).flat_map(|i| (0..cols - 3).map(move |j| BezierPatch::from_bspline(&window(i, j)))).collect())
        }
    }
}

/// A line of comma-separated values; the error names the line and the value.
fn list<T: std::str::FromStr>(n: usize, line: &str, what: &str) -> Result<Vec<T>, String> {
    line.split(',').map(|s| s.trim().parse::<T>().map_err(|_| format!("line {n}: {:?} is not {what}", s.trim()))).collect()
}

/// Reads the Newell format; the error names the line (1-based) and the problem.
pub fn parse(text: &str) -> Result<Vec<BezierPatch>, String> {
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l.trim())).filter(|(_, l)| !l.is_empty());
    let mut next = |what: &str| lines.next().ok_or_else(|| format!("the file ends before {what}"));
    let count = |(n, l): (usize, &str), what: &str| -> Result<usize, String> {
        l.parse::<usize>().map_err(|_| format!("line {n}: expected the {what} count, found {l:?}"))
    };
    let patches = count(next("the patch count")?, "patch")?;
    if patches == 0 {
        return Err("line 1: the file has no patches".into());
    }
    // Counts are claims: memory grows with the lines really there, not with the claim (a
    // count of 5.5e15 asked for a 178-PB allocation; found by fuzzing).
    let mut indices = Vec::with_capacity(patches.min(text.len() / 32 + 1));
    for k in 0..patches {
        let (n, l) = next(&format!("patch {}", k + 1))?;
        let idx: Vec<usize> = list(n, l, "a control-point index")?;
        if idx.len() != 16 {
            return Err(format!("line {n}: patch {} has {} control-point indices, not 16", k + 1, idx.len()));
        }
        indices.push((n, idx));
    }
    let points = count(next("the point count")?, "point")?;
    let mut p = Vec::with_capacity(points.min(text.len() / 6 + 1));
    for k in 0..points {
        let (n, l) = next(&format!("point {}", k + 1))?;
        let c: Vec<f64> = list(n, l, "a number")?;
        if c.len() != 3 || c.iter().any(|x| !x.is_finite()) {
            return Err(format!("line {n}: point {} needs three finite coordinates, found {l:?}", k + 1));
        }
        p.push(DVec3::new(c[0], c[1], c[2]));
    }
    indices
        .into_iter()
        .map(|(n, idx)| {
            let mut cp = [DVec3::ZERO; 16];
            for (slot, &i) in cp.iter_mut().zip(&idx) {
                if i == 0 || i > points {
                    return Err(format!("line {n}: control-point index {i} is outside 1..={points} (the format is one-based)"));
                }
                *slot = p[i - 1];
            }
            Ok(BezierPatch(cp))
        })
        .collect()
}

/// Every patch on a (level + 1)^2 grid of (u, v): positions, normals from the partial
/// derivatives, texture coordinates (u, v).
pub fn tessellate(patches: &[BezierPatch], level: u32) -> Mesh {
    let n = level.max(1);
    let net = PatchNet { points: patches.iter().flat_map(|p| p.0.map(|q| q.as_vec3().to_array())).collect(), level: n };
    let mut m = Mesh { patches: Some(net), ..Default::default() };
    for patch in patches {
        let base = m.positions.len() as u32;
        for i in 0..=n {
            for j in 0..=n {
                let (u, v) = (j as f64 / n as f64, i as f64 / n as f64);
                m.positions.push(patch.point(u, v).as_vec3().to_array());
                m.normals.push(parametric::normal(patch, u, v).as_vec3().to_array());
                m.uvs.push([u as f32, v as f32]);
            }
        }
        let row = n + 1;
        for i in 0..n {
            for j in 0..n {
                let a = base + i * row + j;
                let quad = [a, a + 1, a + row + 1, a + row];
                // Both halves, unless one collapses (a degenerate corner's triangle).
                for tri in [[quad[0], quad[1], quad[2]], [quad[0], quad[2], quad[3]]] {
                    let [p0, p1, p2] = tri.map(|k| Vec3::from(m.positions[k as usize]));
                    if (p1 - p0).cross(p2 - p0).length_squared() > 0.0 {
                        m.indices.extend(tri);
                    }
                }
            }
        }
    }
    m
}

/// How far the level-`level` tessellation strays from the exact patches: the largest
/// distance between the surface and the triangles, and the largest angle (degrees) between
/// the interpolated vertex normal and the exact normal, both measured at the midpoints of
/// every cell's edges and diagonal (where a flat triangle is farthest from a smooth patch).
pub fn tessellation_error(patches: &[BezierPatch], level: u32) -> (f64, f64) {
    let n = level.max(1) as f64;
    let (mut dev, mut angle) = (0.0f64, 0.0f64);
    for patch in patches {
        for i in 0..level.max(1) {
            for j in 0..level.max(1) {
                let (u0, v0) = (j as f64 / n, i as f64 / n);
                let h = 1.0 / n;
                // Edge and diagonal midpoints: the segments' ends.
                for ((ua, va), (ub, vb)) in [((u0, v0), (u0 + h, v0)), ((u0, v0), (u0, v0 + h)), ((u0, v0), (u0 + h, v0 + h))] {
                    let mid = patch.point(0.5 * (ua + ub), 0.5 * (va + vb));
                    let chord = 0.5 * (patch.point(ua, va) + patch.point(ub, vb));
                    dev = dev.max((mid - chord).length());
                    let exact = parametric::normal(patch, 0.5 * (ua + ub), 0.5 * (va + vb));
                    let lerp = (parametric::normal(patch, ua, va) + parametric::normal(patch, ub, vb)).normalize_or_zero();
                    angle = angle.max(exact.dot(lerp).clamp(-1.0, 1.0).acos().to_degrees());
                }
            }
        }
    }
    (dev, angle)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn teapot() -> Vec<BezierPatch> {
        let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/assets/teapot.bpt")).unwrap();
        parse(&text).unwrap()
    }

    /// Every normal of the teapot is finite and unit length, and on the axis (the knob's top
    /// and the bottom, where rows of control points coincide) within 1 degree of the axis,
    /// the analytic limit there.
    #[test]
    fn the_teapots_normals_are_finite_and_right_at_its_degenerate_corners() {
        let m = tessellate(&teapot(), 8);
        m.check().unwrap();
        let mut on_axis = 0;
        for (p, n) in m.positions.iter().zip(&m.normals) {
            let (p, n) = (Vec3::from(*p), Vec3::from(*n));
            assert!(n.is_finite() && (n.length() - 1.0).abs() < 1e-5, "{p:?}: {n:?}");
            if p.x.abs() < 1e-6 && p.y.abs() < 1e-6 {
                on_axis += 1;
                assert!(n.z.abs() > 1f32.to_radians().cos(), "on the axis at {p:?}, the normal {n:?} is off the axis");
            }
        }
        assert!(on_axis > 0, "the knob and the bottom lie on the axis");
    }

    /// Neighbouring patches meet: the nearest border vertex of another patch is either at
    /// the same point (within 1e-5: a shared edge) or far (over 1e-2: an open edge, the rim,
    /// the spout's and handle's ends), never in between, which would be a crack.
    #[test]
    fn neighbouring_patches_share_their_borders() {
        let patches = teapot();
        let level = 6;
        let m = tessellate(&patches, level);
        let row = (level + 1) as usize;
        let per = row * row;
        let border = |k: usize| {
            (0..per).filter(move |i| i / row == 0 || i / row == row - 1 || i % row == 0 || i % row == row - 1).map(move |i| k * per + i)
        };
        let (mut shared, mut open, mut cracks) = (0, 0, 0);
        for k in 0..patches.len() {
            for i in border(k) {
                let p = Vec3::from(m.positions[i]);
                let nearest = (0..patches.len())
                    .filter(|&o| o != k)
                    .flat_map(border)
                    .map(|j| (Vec3::from(m.positions[j]) - p).length())
                    .fold(f32::INFINITY, f32::min);
                match nearest {
                    d if d < 1e-5 => shared += 1,
                    d if d > 1e-2 => open += 1,
                    _ => cracks += 1,
                }
            }
        }
        println!("border vertices: {shared} shared, {open} on open edges, {cracks} cracks");
        assert_eq!(cracks, 0);
        assert!(shared > 8 * open, "{shared} shared, {open} open");
    }

    fn wavy_grid(rows: usize, cols: usize) -> Vec<Vec<[f64; 3]>> {
        (0..rows).map(|i| (0..cols).map(|j| [j as f64, ((i * 7 + j * 3) % 5) as f64 * 0.3, i as f64]).collect()).collect()
    }

    /// The converted patch is the B-spline surface: sum of B-spline basis functions times
    /// the points, evaluated directly, at a grid of (u, v); and neighbouring patches of a
    /// grid join C2 (position, both first and second derivatives across the border).
    #[test]
    fn bspline_patches_are_the_bspline_surface_and_join_c2() {
        let grid = wavy_grid(5, 6);
        let patches = from_grid(&grid, PatchBasis::Bspline).unwrap();
        assert_eq!(patches.len(), 2 * 3);
        let b = |t: f64| {
            [
                (1.0 - t).powi(3) / 6.0,
                (3.0 * t.powi(3) - 6.0 * t * t + 4.0) / 6.0,
                (-3.0 * t.powi(3) + 3.0 * t * t + 3.0 * t + 1.0) / 6.0,
                t.powi(3) / 6.0,
            ]
        };
        for (k, patch) in patches.iter().enumerate() {
            let (i0, j0) = (k / 3, k % 3);
            for (u, v) in [(0.0, 0.0), (0.3, 0.7), (1.0, 0.5), (0.25, 1.0)] {
                let (bu, bv) = (b(u), b(v));
                let mut direct = DVec3::ZERO;
                for i in 0..4 {
                    for j in 0..4 {
                        direct += DVec3::from(grid[i0 + i][j0 + j]) * (bv[i] * bu[j]);
                    }
                }
                assert!((patch.point(u, v) - direct).length() < 1e-12, "patch {k} at ({u}, {v})");
            }
        }
        // Patch 0 and its right neighbour 1 meet at u = 1 / u = 0: C2 along the border.
        let (a, c) = (&patches[0], &patches[1]);
        let d2u = |p: &BezierPatch, u: f64, v: f64| {
            let h = 1e-4;
            (p.point(u + h, v) - p.point(u, v) * 2.0 + p.point(u - h, v)) / (h * h)
        };
        for v in [0.0, 0.4, 1.0] {
            assert!((a.point(1.0, v) - c.point(0.0, v)).length() < 1e-12);
            assert!((a.du(1.0, v) - c.du(0.0, v)).length() < 1e-12);
            // Second differences straddling the border from each side (the cubic's own
            // second derivative, continuous across).
            assert!((d2u(a, 1.0 - 1e-3, v) - d2u(c, 1e-3, v)).length() < 1e-2, "{v}");
        }
    }

    #[test]
    fn bezier_grids_share_borders_and_bad_grids_say_why() {
        let patches = from_grid(&wavy_grid(7, 4), PatchBasis::Bezier).unwrap();
        assert_eq!(patches.len(), 2);
        for u in [0.0, 0.3, 1.0] {
            assert!((patches[0].point(u, 1.0) - patches[1].point(u, 0.0)).length() < 1e-12);
        }
        assert!(from_grid(&wavy_grid(6, 4), PatchBasis::Bezier).unwrap_err().contains("3k + 1"));
        assert!(from_grid(&wavy_grid(3, 5), PatchBasis::Bspline).unwrap_err().contains("at least 4 x 4"));
        let mut ragged = wavy_grid(4, 4);
        ragged[2].pop();
        assert!(from_grid(&ragged, PatchBasis::Bspline).unwrap_err().contains("row 2 has 3"));
        let mut nan = wavy_grid(4, 4);
        nan[1][3][0] = f64::NAN;
        assert!(from_grid(&nan, PatchBasis::Bezier).unwrap_err().contains("[1][3]"));
        assert!(from_grid(&[], PatchBasis::Bezier).is_err());
    }

    /// Newell's teapot encloses a positive volume as given; his teacup and teaspoon a
    /// negative one (the cup's outer wall faces inward), and `Auto` turns them out: the
    /// cup's outer wall (radius 0.45) then faces away from the axis.
    #[test]
    fn auto_orientation_turns_the_teaset_outward() {
        let load =
            |name: &str| parse(&std::fs::read_to_string(format!("{}/assets/{name}.bpt", env!("CARGO_MANIFEST_DIR"))).unwrap()).unwrap();
        let v = |name: &str, o| signed_volume(&oriented_mesh(load(name), 6, o));
        for name in ["teapot", "teacup", "teaspoon"] {
            let (given, auto) = (v(name, PatchOrientation::AsGiven), v(name, PatchOrientation::Auto));
            println!("{name}: volume as given {given:.4}, auto {auto:.4}");
            assert!(auto > 0.0 && (auto - given.abs()).abs() < 1e-9 * given.abs().max(1.0), "{name}");
            assert_eq!(given > 0.0, name == "teapot", "{name}");
        }
        let cup = oriented_mesh(load("teacup"), 6, PatchOrientation::Auto);
        let outer = cup.positions.iter().zip(&cup.normals).find(|(p, _)| {
            let r = (p[0] * p[0] + p[2] * p[2]).sqrt();
            (r - 0.45).abs() < 1e-3 && (p[1] - 0.4).abs() < 0.2
        });
        let (p, n) = outer.unwrap();
        assert!(p[0] * n[0] + p[2] * n[2] > 0.0, "the outer wall at {p:?} faces {n:?}");
    }

    /// The teacup and teaspoon load, and their normals are finite and unit length too.
    #[test]
    fn the_teacup_and_teaspoon_load_with_finite_normals() {
        for (name, count) in [("teacup", 26), ("teaspoon", 16)] {
            let text = std::fs::read_to_string(format!("{}/assets/{name}.bpt", env!("CARGO_MANIFEST_DIR"))).unwrap();
            let p = parse(&text).unwrap();
            assert_eq!(p.len(), count, "{name}");
            let m = tessellate(&p, 6);
            m.check().unwrap();
            assert!(m.normals.iter().all(|n| (Vec3::from(*n).length() - 1.0).abs() < 1e-5), "{name}");
            assert_eq!(m.patches.as_ref().unwrap().count(), count);
        }
    }

    #[test]
    fn bad_patch_files_name_the_line() {
        let ok_points = "1\n1,2,3,4,5,6,7,8,9,10,11,12,13,14,15,16\n16\n".to_string() + &"0,0,0\n".repeat(16);
        assert_eq!(parse(&ok_points).unwrap().len(), 1);
        assert!(parse("").unwrap_err().contains("ends before"));
        assert!(parse("x\n").unwrap_err().contains("line 1"));
        assert!(parse("0\n").unwrap_err().contains("no patches"));
        assert!(parse("1\n1,2,3\n").unwrap_err().contains("line 2"));
        let zero = ok_points.replacen("1,2,3", "0,2,3", 1);
        assert!(parse(&zero).unwrap_err().contains("one-based"));
        let high = ok_points.replacen("1,2,3", "17,2,3", 1);
        assert!(parse(&high).unwrap_err().contains("outside 1..=16"));
        let nan = ok_points.replacen("0,0,0\n", "0,NaN,0\n", 1);
        assert!(parse(&nan).unwrap_err().contains("line 4"));
        let short = ok_points.replacen("0,0,0\n", "0,0\n", 1);
        assert!(parse(&short).unwrap_err().contains("three finite"));
        assert!(parse(&ok_points[..ok_points.len() - 6]).unwrap_err().contains("point 16"));
    }

    /// The error falls as the square of the cell size: each doubling of the level divides
    /// the deviation by about 4 and the normal angle by about 2.
    #[test]
    fn the_tessellation_error_falls_with_the_level() {
        let t = teapot();
        let e: Vec<(f64, f64)> = [4, 8, 16].iter().map(|&l| tessellation_error(&t, l)).collect();
        for w in e.windows(2) {
            let (r_dev, r_ang) = (w[0].0 / w[1].0, w[0].1 / w[1].1);
            assert!((3.0..5.0).contains(&r_dev) && (1.6..2.6).contains(&r_ang), "{e:?}");
        }
    }
}
