//! Radiosity on the CPU: every triangle cut into patches no larger than `max_patch_area`,
//! light shot from patch to patch by progressive refinement (Cohen, Chen, Wallace and
//! Greenberg 1988: the patch with the most unshot power shoots next), form factors by ray
//! casting through a BVH of the scene (Wallace, Elmquist and Haines 1989: the shooter as
//! `shadow_rays` small discs, each seen from the receiver's centre with a shadow ray). The
//! unknowns are radiances of Lambertian surfaces (radiosity / pi), so emission is the
//! material's `emissive` as it is for the path tracer:
//!
//!   L_j = E_j + rho_j sum_i F_ji L_i,   F_ji ~ sum_s (A_i / k) cos_i cos_j / (pi r^2 + A_i / k) V
//!
//! Ray-cast form factors rather than hemicubes: they need no rasterization per shooter (a
//! hemicube is five renders), they are visibility-correct at any patch size without
//! hemicube aliasing, and the BVH and its watertight intersection are already here. The
//! solution is view-independent: patch radiances are averaged (by area) onto the vertices
//! they share, which the rasterizer interpolates across each triangle (Gouraud).

use std::collections::HashMap;
use std::time::{Duration, Instant};

use glam::{DVec3, Vec3};

use crate::color::luminance;
use crate::scene::{RadiosityDesc, Scene};
use crate::trace::accel::{bvh, Bvh, Ray};

/// A patch: a triangle of the subdivided scene, facing `normal`.
#[derive(Debug, Clone)]
pub struct Patch {
    /// Indices into `PatchMesh::positions`.
    pub corners: [u32; 3],
    pub centroid: DVec3,
    pub normal: DVec3,
    pub area: f64,
    pub reflectance: [f64; 3],
    pub emission: [f64; 3],
    /// A double-sided material: it shoots and receives on both sides (with one radiance for
    /// both: right for thin surfaces lit from one side and for closed ones seen from inside).
    pub two_sided: bool,
}

/// The scene cut into patches, in world space; vertices shared by the patches of a surface.
#[derive(Debug, Clone, Default)]
pub struct PatchMesh {
    pub positions: Vec<DVec3>,
    pub patches: Vec<Patch>,
}

/// One shooting step: the unshot fraction of the emitted power after it, and the time since
/// the solve began.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    pub unshot: f64,
    pub elapsed: Duration,
}

/// What a solve did.
#[derive(Debug, Clone, Default)]
pub struct Report {
    pub patches: usize,
    pub vertices: usize,
    /// After each shooting step.
    pub steps: Vec<Step>,
    pub mesh_time: Duration,
    pub solve_time: Duration,
    pub shadow_rays: u64,
}

impl Report {
    pub fn unshot(&self) -> f64 {
        self.steps.last().map_or(1.0, |s| s.unshot)
    }
}

/// A drawn triangle in world space: its object index, corners and vertex normals.
type WorldTriangle = (usize, [DVec3; 3], [DVec3; 3]);

fn area(t: &WorldTriangle) -> f64 {
    let [a, b, c] = t.1;
    0.5 * (b - a).cross(c - a).length()
}

/// Every drawn triangle in world space, transformed once for meshing, sizes and visibility.
fn world_triangles(scene: &Scene) -> Vec<WorldTriangle> {
    scene
        .objects
        .iter()
        .enumerate()
        .flat_map(move |(oi, o)| {
            let mesh = &scene.meshes[o.mesh];
            o.transforms.iter().flat_map(move |m| {
                let normal_matrix = m.inverse().transpose();
                mesh.indices.chunks_exact(3).map(move |t| {
                    let p = [0, 1, 2].map(|k| m.transform_point3(DVec3::from(mesh.positions[t[k] as usize].map(f64::from))));
                    let n = [0, 1, 2].map(|k| normal_matrix.transform_vector3(DVec3::from(mesh.normals[t[k] as usize].map(f64::from))));
                    (oi, p, n)
                })
            })
        })
        .collect()
}

/// Cuts the scene into patches: each triangle into 4^d on a regular grid, d the least with
/// area / 4^d <= `max_area`. Errors with the patch count when it would pass `max_patches`.
fn mesh(scene: &Scene, triangles: &[WorldTriangle], max_area: f64, max_patches: u32) -> Result<PatchMesh, String> {
    let levels: Vec<u32> = triangles
        .iter()
        .map(|t| {
            let area = area(t);
            let mut n = 1u32;
            while area / (n as f64 * n as f64) > max_area && n < 1 << 12 {
                n *= 2;
            }
            n
        })
        .collect();
    let count: u64 = levels.iter().map(|n| *n as u64 * *n as u64).sum();
    if count > max_patches as u64 {
        return Err(format!("the scene needs {count} patches at this max_patch_area ({max_area}), more than max_patches ({max_patches})"));
    }
    // Vertices are shared between triangles of one object that meet at a point with the same
    // vertex normal (interpolated from the mesh's: the two halves of a quad, the facets of a
    // smooth sphere, but not the faces of a cube), so the display is smooth across seams.
    let quantum = diagonal(triangles) * 1e-7;
    let mut shared: HashMap<(usize, [i64; 3], [i32; 3]), u32> = HashMap::new();
    let mut pm = PatchMesh::default();
    for (&(object, [a, b, c], [na, nb, nc]), n) in triangles.iter().zip(levels) {
        let o = &scene.objects[object];
        let d = &scene.materials[o.material].desc;
        let cross = (b - a).cross(c - a);
        let Some(mut normal) = cross.try_normalize() else { continue };
        if normal.dot(na + nb + nc) < 0.0 {
            normal = -normal;
        }
        let mut vertex = |p: DVec3, vn: DVec3| {
            let key_n = (vn.normalize_or_zero() * 64.0).round().as_ivec3().to_array();
            let key = (object, (p / quantum).round().as_i64vec3().to_array(), key_n);
            *shared.entry(key).or_insert_with(|| {
                pm.positions.push(p);
                pm.positions.len() as u32 - 1
            })
        };
        let nf = n as f64;
        let mut grid = HashMap::new();
        for i in 0..=n {
            for j in 0..=n - i {
                let (u, v) = (i as f64 / nf, j as f64 / nf);
                grid.insert((i, j), vertex(a + (b - a) * u + (c - a) * v, na * (1.0 - u - v) + nb * u + nc * v));
            }
        }
        let reflectance = d.diffuse.map(f64::from);
        let two_sided = d.double_sided;
        let emission = d.emission().map(f64::from);
        let push = |v: [u32; 3], pm: &mut PatchMesh| {
            let [p0, p1, p2] = v.map(|k| pm.positions[k as usize]);
            let area = 0.5 * (p1 - p0).cross(p2 - p0).length();
            pm.patches.push(Patch { corners: v, centroid: (p0 + p1 + p2) / 3.0, normal, area, reflectance, emission, two_sided });
        };
        for i in 0..n {
            for j in 0..n - i {
                push([grid[&(i, j)], grid[&(i + 1, j)], grid[&(i, j + 1)]], &mut pm);
                if i + j + 1 < n {
                    push([grid[&(i + 1, j)], grid[&(i + 1, j + 1)], grid[&(i, j + 1)]], &mut pm);
                }
            }
        }
    }
    Ok(pm)
}

/// The diagonal of the triangles' bounding box.
fn diagonal(triangles: &[WorldTriangle]) -> f64 {
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for (_, tri, _) in triangles {
        for &p in tri {
            lo = lo.min(p);
            hi = hi.max(p);
        }
    }
    (hi - lo).length().max(f64::MIN_POSITIVE)
}

/// Points on the unit triangle (barycentric u, v) for a shooter's `k` discs: stratified
/// along a Hammersley set, so k points cover the patch evenly.
fn shooter_points(k: u32) -> Vec<(f64, f64)> {
    (0..k)
        .map(|i| {
            let (x, y) = ((i as f64 + 0.5) / k as f64, (i.reverse_bits() as f64 + 0.5 * 2f64.powi(-32)) / 2f64.powi(32));
            // Square to triangle, area-preserving.
            let s = x.sqrt();
            (s * (1.0 - y), s * y)
        })
        .collect()
}

/// The progressive-refinement solver over a patch mesh.
pub struct Solver {
    pub mesh: PatchMesh,
    /// Radiance of each patch (emission plus everything received).
    pub radiance: Vec<[f64; 3]>,
    unshot: Vec<[f64; 3]>,
    bvh: Bvh,
    triangles: Vec<[Vec3; 3]>,
    /// The patches' mean vertex: visibility runs in f32 relative to it (and the display too).
    pub origin: DVec3,
    offset: f64,
    points: Vec<(f64, f64)>,
    emitted: f64,
    pub report: Report,
}

impl Solver {
    pub fn new(scene: &Scene, settings: &RadiosityDesc) -> Result<Solver, (String, String)> {
        let t = Instant::now();
        let world = world_triangles(scene);
        // Absent, 1/1000 of the scene's total area.
        let max_area = settings.max_patch_area.unwrap_or_else(|| world.iter().map(area).sum::<f64>() / 1000.0);
        let mesh = mesh(scene, &world, max_area, settings.max_patches).map_err(|e| ("radiosity.max_patches".to_string(), e))?;
        // Visibility in f32 about the scene's centre, where f32 is finest.
        let diag = diagonal(&world);
        let origin = mesh.positions.iter().fold(DVec3::ZERO, |s, p| s + *p) / mesh.positions.len().max(1) as f64;
        let triangles: Vec<[Vec3; 3]> = world.iter().map(|(_, t, _)| t.map(|p| (p - origin).as_vec3())).collect();
        let bvh = bvh::build(&triangles);
        let radiance: Vec<[f64; 3]> = mesh.patches.iter().map(|p| p.emission).collect();
        let emitted: f64 = mesh.patches.iter().map(|p| luminance(p.emission) * p.area).sum();
        if !(emitted > 0.0) {
            return Err(("render.integrator".into(), "radiosity needs an emitter with area: no patch emits".into()));
        }
        let report = Report { patches: mesh.patches.len(), vertices: mesh.positions.len(), mesh_time: t.elapsed(), ..Default::default() };
        Ok(Solver {
            unshot: radiance.clone(),
            radiance,
            mesh,
            bvh,
            triangles,
            origin,
            offset: diag * 1e-5,
            points: shooter_points(settings.shadow_rays),
            emitted,
            report,
        })
    }

    /// The unshot fraction of the emitted power.
    pub fn unshot_fraction(&self) -> f64 {
        self.mesh.patches.iter().zip(&self.unshot).map(|(p, u)| luminance(*u) * p.area).sum::<f64>() / self.emitted
    }

    /// Shoots until the unshot fraction is at most `tolerance` or `max_iterations` steps.
    pub fn solve(&mut self, tolerance: f64, max_iterations: u32) {
        let t = Instant::now();
        for _ in 0..max_iterations {
            if self.unshot_fraction() <= tolerance {
                break;
            }
            self.shoot();
            let unshot = self.unshot_fraction();
            self.report.steps.push(Step { unshot, elapsed: t.elapsed() });
        }
        self.report.solve_time += t.elapsed();
    }

    /// One step: the patch with the most unshot power gives it to every patch it sees.
    pub fn shoot(&mut self) {
        let Some(i) = (0..self.mesh.patches.len()).max_by(|&a, &b| {
            let p = |k: usize| luminance(self.unshot[k]) * self.mesh.patches[k].area;
            p(a).total_cmp(&p(b))
        }) else {
            return;
        };
        let shooter = &self.mesh.patches[i];
        let delta = std::mem::replace(&mut self.unshot[i], [0.0; 3]);
        let [a, b, c] = shooter.corners.map(|k| self.mesh.positions[k as usize]);
        let k = self.points.len() as f64;
        let sources: Vec<DVec3> = self.points.iter().map(|&(u, v)| a + (b - a) * u + (c - a) * v).collect();
        let (n_i, disc, both_i) = (shooter.normal, shooter.area / k, shooter.two_sided);
        let patches = &self.mesh.patches;
        let gains = {
            let this = &*self;
            let receive = |j: usize| -> (f64, u64) {
                let r = &patches[j];
                if j == i || r.reflectance.iter().all(|x| *x <= 0.0) {
                    return (0.0, 0);
                }
                let (mut f, mut rays) = (0.0, 0);
                for q in &sources {
                    let d = r.centroid - *q;
                    let r2 = d.length_squared();
                    let (mut cos_i, mut cos_j) = (n_i.dot(d), -r.normal.dot(d));
                    // Each end leaves from the side that faces the other.
                    let (side_i, side_j) = (cos_i.signum(), cos_j.signum());
                    if both_i {
                        cos_i = cos_i.abs();
                    }
                    if r.two_sided {
                        cos_j = cos_j.abs();
                    }
                    if cos_i <= 0.0 || cos_j <= 0.0 || r2 <= 0.0 {
                        continue;
                    }
                    rays += 1;
                    if this.visible(r.centroid + r.normal * (side_j * this.offset), *q + n_i * (side_i * this.offset)) {
                        f += disc * (cos_i * cos_j / r2) / (std::f64::consts::PI * r2 + disc);
                    }
                }
                (f, rays)
            };
            parallel_map(patches.len(), receive)
        };
        for (j, (f, rays)) in gains.into_iter().enumerate() {
            self.report.shadow_rays += rays;
            if f > 0.0 {
                let r = &self.mesh.patches[j];
                let got = [0, 1, 2].map(|c| r.reflectance[c] * delta[c] * f);
                for (c, g) in got.iter().enumerate() {
                    self.radiance[j][c] += g;
                    self.unshot[j][c] += g;
                }
            }
        }
    }

    fn visible(&self, from: DVec3, to: DVec3) -> bool {
        let (o, e) = ((from - self.origin).as_vec3(), (to - self.origin).as_vec3());
        match Ray::new(o, e - o) {
            Some(ray) => !self.bvh.any_hit(&self.triangles, &ray, 0.0, 1.0),
            None => true,
        }
    }

    /// Each vertex's radiance: the area-weighted mean of the patches that share it.
    pub fn vertex_radiance(&self) -> Vec<[f64; 3]> {
        let mut sum = vec![([0.0; 3], 0.0); self.mesh.positions.len()];
        for (p, l) in self.mesh.patches.iter().zip(&self.radiance) {
            for &v in &p.corners {
                let s = &mut sum[v as usize];
                for (acc, x) in s.0.iter_mut().zip(l) {
                    *acc += x * p.area;
                }
                s.1 += p.area;
            }
        }
        sum.into_iter().map(|(c, w)| if w > 0.0 { c.map(|x| x / w) } else { [0.0; 3] }).collect()
    }
}

/// `f` over 0..n on every core, results in order.
fn parallel_map<T: Send>(n: usize, f: impl Fn(usize) -> T + Sync) -> Vec<T> {
    let threads = std::thread::available_parallelism().map_or(1, |t| t.get()).min(n.div_ceil(256)).max(1);
    if threads == 1 {
        return (0..n).map(f).collect();
    }
    let chunk = n.div_ceil(threads);
    std::thread::scope(|s| {
        let f = &f;
        let handles: Vec<_> =
            (0..threads).map(|t| s.spawn(move || (t * chunk..((t + 1) * chunk).min(n)).map(f).collect::<Vec<T>>())).collect();
        handles.into_iter().flat_map(|h| h.join().unwrap_or_else(|e| std::panic::resume_unwind(e))).collect()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shooter_points_lie_in_the_triangle_and_spread() {
        let p = shooter_points(16);
        assert!(p.iter().all(|&(u, v)| u >= 0.0 && v >= 0.0 && u + v <= 1.0));
        let (mu, mv) = p.iter().fold((0.0, 0.0), |s, &(u, v)| (s.0 + u / 16.0, s.1 + v / 16.0));
        // The centroid of the unit triangle is (1/3, 1/3).
        assert!((mu - 1.0 / 3.0).abs() < 0.05 && (mv - 1.0 / 3.0).abs() < 0.05, "{mu} {mv}");
    }
}
