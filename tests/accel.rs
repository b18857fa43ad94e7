//! The CPU BVH and watertight intersection: the tree finds what testing every triangle finds,
//! rays from inside closed meshes never escape, and degenerate input is harmless. No device
//! is needed.

use ashlar::scene::Acceleration;
use ashlar::scene::{obj, primitives, Mesh, Primitive};
use ashlar::trace::accel::{self, Blas, Instance, MeshAccel, Ray, TwoLevel};
use glam::Vec3;

/// A small deterministic generator (PCG-style), so failures reproduce.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f32 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((self.0 >> 40) as f32) / (1u64 << 24) as f32
    }
    fn vec(&mut self, scale: f32) -> Vec3 {
        Vec3::new(self.next() - 0.5, self.next() - 0.5, self.next() - 0.5) * 2.0 * scale
    }
    fn dir(&mut self) -> Vec3 {
        loop {
            let v = self.vec(1.0);
            if v.length_squared() > 1e-4 && v.length_squared() <= 1.0 {
                return v.normalize();
            }
        }
    }
}

fn triangles(m: &Mesh) -> Vec<[Vec3; 3]> {
    m.indices.chunks(3).map(|t| [0, 1, 2].map(|k| Vec3::from(m.positions[t[k] as usize]))).collect()
}

/// The closest hit by testing every triangle.
fn brute(tris: &[[Vec3; 3]], ray: &Ray) -> Option<(u32, f32)> {
    let mut best: Option<(u32, f32)> = None;
    for (i, [a, b, c]) in tris.iter().enumerate() {
        let limit = best.map_or(f32::INFINITY, |(_, t)| t);
        if let Some(h) = accel::triangle::intersect(ray, *a, *b, *c, 0.0, limit) {
            best = Some((i as u32, h.t));
        }
    }
    best
}

const KINDS: [Acceleration; 3] = [Acceleration::Bvh, Acceleration::Spheres, Acceleration::Grid];

/// Every structure's closest hit against testing every triangle: the same triangle (ties at
/// the same t, on a shared edge, may go either way) and t within 1e-6 relative.
fn check_against_brute(tris: &[[Vec3; 3]], rays: &[Ray]) -> usize {
    let structures: Vec<Blas> = KINDS.iter().map(|k| Blas::build(*k, tris)).collect();
    let mut hits = 0;
    for (r, ray) in rays.iter().enumerate() {
        let want = brute(tris, ray);
        for (kind, s) in KINDS.iter().zip(&structures) {
            let got = s.closest(tris, ray, 0.0, f32::INFINITY).map(|h| (h.triangle, h.t));
            match (want, got) {
                (None, None) => {}
                (Some((wi, wt)), Some((gi, gt))) => {
                    let close = (wt - gt).abs() <= 1e-6 * wt.abs().max(1.0);
                    assert!(close, "{kind:?}, ray {r}: t {gt} against {wt}");
                    let tie = accel::triangle::intersect(
                        ray,
                        tris[gi as usize][0],
                        tris[gi as usize][1],
                        tris[gi as usize][2],
                        0.0,
                        f32::INFINITY,
                    )
                    .is_some_and(|h| h.t == gt);
                    assert!(wi == gi || tie, "{kind:?}, ray {r}: triangle {gi} against {wi}");
                }
                (w, g) => panic!("{kind:?}, ray {r}: the structure says {g:?}, every triangle says {w:?}"),
            }
            assert_eq!(s.any_hit(tris, ray, 0.0, f32::INFINITY), want.is_some(), "{kind:?}, ray {r}: any_hit");
        }
        hits += want.is_some() as usize;
    }
    hits
}

/// Newell's teapot (`assets/teapot.bpt`), each bicubic Bezier patch cut into n x n quads:
/// the patch data has degenerate rows, so some triangles have zero area.
fn teapot(n: usize) -> Vec<[Vec3; 3]> {
    let text = std::fs::read_to_string(std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/teapot.bpt")).unwrap();
    let mut lines = text.lines().map(str::trim).filter(|l| !l.is_empty());
    let patches: usize = lines.next().unwrap().parse().unwrap();
    let index: Vec<Vec<usize>> =
        (0..patches).map(|_| lines.next().unwrap().split(',').map(|v| v.trim().parse().unwrap()).collect()).collect();
    let points: usize = lines.next().unwrap().parse().unwrap();
    let p: Vec<Vec3> = (0..points)
        .map(|_| {
            let c: Vec<f32> = lines.next().unwrap().split(',').map(|v| v.trim().parse().unwrap()).collect();
            Vec3::new(c[0], c[1], c[2])
        })
        .collect();
    let bernstein = |t: f32| [(1.0 - t).powi(3), 3.0 * t * (1.0 - t).powi(2), 3.0 * t * t * (1.0 - t), t.powi(3)];
    let eval = |patch: &[usize], u: f32, v: f32| {
        let (bu, bv) = (bernstein(u), bernstein(v));
        let mut s = Vec3::ZERO;
        for i in 0..4 {
            for j in 0..4 {
                s += p[patch[i * 4 + j] - 1] * bu[i] * bv[j];
            }
        }
        s
    };
    let mut tris = Vec::new();
    for patch in &index {
        let at = |i: usize, j: usize| eval(patch, i as f32 / n as f32, j as f32 / n as f32);
        for i in 0..n {
            for j in 0..n {
                let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
                tris.push([a, b, c]);
                tris.push([a, c, d]);
            }
        }
    }
    tris
}

#[test]
fn the_tree_finds_the_closest_hit_that_every_triangle_finds() {
    for seed in 1..4u64 {
        let mut rng = Rng(seed);
        // A soup of random triangles, small and large, some far off.
        let tris: Vec<[Vec3; 3]> = (0..1500)
            .map(|i| {
                let c = rng.vec(if i % 7 == 0 { 50.0 } else { 5.0 });
                let s = if i % 11 == 0 { 3.0 } else { 0.4 };
                [c + rng.vec(s), c + rng.vec(s), c + rng.vec(s)]
            })
            .collect();
        let mut rays: Vec<Ray> = (0..1500).filter_map(|_| Ray::new(rng.vec(8.0), rng.dir())).collect();
        // Rays parallel to the slabs and grid walls, some along a triangle's corner plane.
        for i in 0..300 {
            let axis = [Vec3::X, Vec3::Y, Vec3::Z][i % 3] * if i % 2 == 0 { 1.0 } else { -1.0 };
            let mut o = rng.vec(8.0);
            if i % 5 == 0 {
                o[(i + 1) % 3] = tris[i][0][(i + 1) % 3];
            }
            rays.extend(Ray::new(o, axis));
        }
        let hits = check_against_brute(&tris, &rays);
        assert!(hits > 300, "seed {seed}: enough rays hit something ({hits})");
    }
    // The bunny: 69,451 triangles, rays from around it towards it.
    let bunny = obj::load(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/stanford-bunny.obj")).unwrap();
    let tris = triangles(&bunny);
    let bvh = accel::build(&tris);
    println!("bunny: {} nodes, depth {}, SAH cost {:.1}", bvh.nodes.len(), bvh.depth, bvh.sah_cost);
    assert!(bvh.order.len() == tris.len() && bvh.nodes.len() < tris.len(), "every triangle once, in few nodes");
    let mut rng = Rng(7);
    let center = Vec3::new(-0.02, 0.11, 0.0);
    let rays: Vec<Ray> = (0..150)
        .filter_map(|_| {
            let from = center + rng.dir() * 0.3;
            Ray::new(from, (center + rng.vec(0.05) - from).normalize())
        })
        .collect();
    assert!(check_against_brute(&tris, &rays) > 100);
    // The teapot, its degenerate patch rows included, from all around.
    let tris = teapot(8);
    let mut rng = Rng(5);
    let rays: Vec<Ray> = (0..400)
        .filter_map(|_| {
            let from = rng.dir() * 6.0 + Vec3::Z * 1.5;
            Ray::new(from, (Vec3::Z * 1.5 + rng.vec(1.5) - from).normalize())
        })
        .collect();
    assert!(check_against_brute(&tris, &rays) > 250);
}

/// Two levels: instances of two meshes, rotated, scaled unevenly and mirrored, find the hit
/// that testing every world-space triangle finds. (t agrees to 1e-4 relative: the world
/// triangles were transformed in f32, the rays are moved into object space instead.)
#[test]
fn instances_find_what_their_world_triangles_find() {
    let meshes = [primitives::build(Primitive::Sphere, 24, 12, 0.25), primitives::build(Primitive::Torus, 24, 12, 0.3)];
    let mut rng = Rng(3);
    let transforms: Vec<(u32, glam::Affine3A)> = (0..40)
        .map(|i| {
            let scale = Vec3::new(0.3 + rng.next(), 0.3 + rng.next(), 0.3 + rng.next()) * if i % 5 == 0 { -1.0 } else { 1.0 };
            let rot = glam::Quat::from_axis_angle(rng.dir(), rng.next() * 6.0);
            ((i % 2) as u32, glam::Affine3A::from_scale_rotation_translation(scale, rot, rng.vec(6.0)))
        })
        .collect();
    let world: Vec<[Vec3; 3]> = transforms
        .iter()
        .flat_map(|(m, x)| triangles(&meshes[*m as usize]).into_iter().map(move |t| t.map(|v| x.transform_point3(v))))
        .collect();
    for kind in KINDS {
        let accels: Vec<MeshAccel> = meshes
            .iter()
            .map(|m| {
                let triangles = triangles(m);
                MeshAccel { blas: Blas::build(kind, &triangles), triangles }
            })
            .collect();
        let instances = transforms.iter().map(|(m, x)| Instance { mesh: *m, to_world: *x, to_object: x.inverse() }).collect();
        let scene = TwoLevel::new(accels, instances);
        let mut rng = Rng(9);
        let mut hits = 0;
        for r in 0..2000 {
            let ray = Ray::new(rng.vec(9.0), rng.dir()).unwrap();
            let want = brute(&world, &ray);
            let got = scene.closest(&ray, 0.0, f32::INFINITY);
            match (want, got) {
                (None, None) => {}
                (Some((_, wt)), Some(g)) => {
                    assert!((wt - g.hit.t).abs() <= 1e-4 * wt.max(1.0), "{kind:?}, ray {r}: t {} against {wt}", g.hit.t);
                    hits += 1;
                }
                (w, g) => panic!("{kind:?}, ray {r}: two levels say {g:?}, the world triangles {w:?}"),
            }
            assert_eq!(scene.any_hit(&ray, 0.0, f32::INFINITY), want.is_some(), "{kind:?}, ray {r}: any_hit");
        }
        assert!(hits > 200, "{kind:?}: enough rays hit ({hits})");
    }
}

/// Rays from inside a closed mesh always hit it: no ray slips through a shared edge or
/// vertex, including rays aimed exactly at vertices.
#[test]
fn rays_from_inside_closed_meshes_never_escape() {
    for (name, mesh) in
        [("sphere", primitives::build(Primitive::Sphere, 48, 24, 0.25)), ("cube", primitives::build(Primitive::Cube, 1, 1, 0.25))]
    {
        let tris = triangles(&mesh);
        for kind in KINDS {
            let s = Blas::build(kind, &tris);
            let mut rng = Rng(11);
            let mut escaped = 0;
            let n = 20_000;
            for i in 0..n {
                let origin = rng.vec(0.3);
                // Every fourth ray aims straight at a vertex, where several triangles meet.
                let dir = if i % 4 == 0 {
                    let v = Vec3::from(mesh.positions[(i / 4) % mesh.positions.len()]);
                    (v - origin).normalize()
                } else {
                    rng.dir()
                };
                let ray = Ray::new(origin, dir).unwrap();
                if s.closest(&tris, &ray, 0.0, f32::INFINITY).is_none() {
                    escaped += 1;
                }
            }
            assert_eq!(escaped, 0, "{name}, {kind:?}: {escaped} of {n} rays from inside escaped");
        }
    }
}

/// Zero-area and non-finite triangles, zero and non-finite rays, rays along the axes (parallel
/// to every slab): no panic, no NaN, and degenerate triangles are never hit.
#[test]
fn degenerate_input_is_harmless() {
    let good = [Vec3::new(-1.0, -1.0, 2.0), Vec3::new(1.0, -1.0, 2.0), Vec3::new(0.0, 1.0, 2.0)];
    let line = [Vec3::ZERO, Vec3::X, Vec3::X * 2.0];
    let point = [Vec3::ONE; 3];
    let broken = [Vec3::new(f32::NAN, 0.0, 0.0), Vec3::ZERO, Vec3::X];
    let tris = vec![line, point, broken, good];
    let bvh = accel::build(&tris);
    assert_eq!(bvh.order.len(), 3, "the non-finite triangle is left out");
    for dir in [Vec3::Z, Vec3::X, Vec3::Y, -Vec3::Z, Vec3::new(0.0, 0.0, 1e-30)] {
        let ray = Ray::new(Vec3::ZERO, dir).unwrap();
        if let Some(h) = bvh.closest(&tris, &ray, 0.0, f32::INFINITY) {
            assert_eq!(h.triangle, 3, "only the real triangle is hit ({dir})");
            assert!(h.t.is_finite() && h.u.is_finite() && h.v.is_finite());
        }
    }
    let hit = bvh.closest(&tris, &Ray::new(Vec3::ZERO, Vec3::Z).unwrap(), 0.0, f32::INFINITY).expect("straight ahead");
    assert!((hit.t - 2.0).abs() < 1e-6 && hit.triangle == 3);
    assert!(Ray::new(Vec3::ZERO, Vec3::ZERO).is_none() && Ray::new(Vec3::splat(f32::NAN), Vec3::Z).is_none());
    // An empty scene: nothing to hit, nothing to panic about.
    let empty = accel::build(&[]);
    assert!(empty.closest(&[], &Ray::new(Vec3::ZERO, Vec3::Z).unwrap(), 0.0, f32::INFINITY).is_none());
}
